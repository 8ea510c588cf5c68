//! The paper's inverse dynamic model [Dressler2007, eqs. (11)–(14)] with the printing errors
//! T1–T4 fixed (see `docs/dynamics.md`).
//!
//! Parallel tracks along the common track vector $c$ of a [`TrackLayout::Parallel`] chain model,
//! constant plate orientation, point masses: carts, one mass per link cluster at the link
//! midpoint, the plate at the TCP. $J^{-T}\tau = M_1\ddot q + M_2\ddot x + G$; for $c = e_x$ and
//! gravity along $-z$ the matrices are literally those of eq. (11) (with $M_2$ and $G$
//! corrected, T2/T3) and $J^{-T}$ that of eq. (12) (T4 fixed). See [`ChainMatrices`].

use super::chain_terms;
pub use super::chain_terms::GravityTerm;
use super::{ChainMatrices, DynamicsError};
use crate::math::Vec3;
use crate::robot::{ChainModel, TrackLayout};

fn check_layout(model: &ChainModel) -> Result<(), DynamicsError> {
    if model.layout() == TrackLayout::Parallel {
        Ok(())
    } else {
        Err(DynamicsError::NotParallel)
    }
}

/// The matrices $M_1$, $M_2$, $G$, $J^{-T}$ and $J$ of eqs. (11), (12), (14) at TCP `x` and cart
/// positions `q` (m, a consistent configuration), with the chosen $G$.
///
/// # Errors
/// [`DynamicsError::NotParallel`], [`DynamicsError::NonFinite`], singularities as
/// [`DynamicsError::Kinematics`].
pub fn matrices(
    model: &ChainModel,
    x: &Vec3,
    q: &Vec3,
    term: GravityTerm,
) -> Result<ChainMatrices, DynamicsError> {
    check_layout(model)?;
    chain_terms::matrices(model, x, q, term)
}

/// Actuator forces $\tau$ (N) for cart motion $q, \dot q, \ddot q$ (m, m/s, m/s²):
/// $x$ by FK, $\dot x$ by eq. (14), $\ddot x$ by eq. (13), $\tau = J^T(M_1\ddot q + M_2\ddot x + G)$
/// (eq. (11)).
///
/// # Errors
/// [`DynamicsError::NotParallel`], [`DynamicsError::NonFinite`], kinematic failures (no
/// assembly, out of stroke, singularities) as [`DynamicsError::Kinematics`].
pub fn inverse_joint(
    model: &ChainModel,
    q: &Vec3,
    qd: &Vec3,
    qdd: &Vec3,
) -> Result<Vec3, DynamicsError> {
    inverse_joint_with(model, q, qd, qdd, GravityTerm::Corrected)
}

/// [`inverse_joint`] with a chosen $G$ ([`GravityTerm::Printed`] evaluates the printed eq. (11)).
///
/// # Errors
/// As [`inverse_joint`].
pub fn inverse_joint_with(
    model: &ChainModel,
    q: &Vec3,
    qd: &Vec3,
    qdd: &Vec3,
    term: GravityTerm,
) -> Result<Vec3, DynamicsError> {
    check_layout(model)?;
    chain_terms::inverse_joint(model, q, qd, qdd, term)
}

/// Actuator forces $\tau$ (N) for TCP motion $x, \dot x, \ddot x$ (m, m/s, m/s², world frame):
/// $q$ by IK (eqs. (1)–(2)), $\dot q = J^{-1}\dot x$ (eq. (12)), $\ddot q$ from eq. (13),
/// $\tau = J^T(M_1\ddot q + M_2\ddot x + G)$ (eq. (11)).
///
/// # Errors
/// [`DynamicsError::NotParallel`], [`DynamicsError::NonFinite`], kinematic failures
/// (unreachable, out of stroke, singularities) as [`DynamicsError::Kinematics`].
pub fn inverse_tcp(
    model: &ChainModel,
    x: &Vec3,
    xd: &Vec3,
    xdd: &Vec3,
) -> Result<Vec3, DynamicsError> {
    inverse_tcp_with(model, x, xd, xdd, GravityTerm::Corrected)
}

/// [`inverse_tcp`] with a chosen $G$.
///
/// # Errors
/// As [`inverse_tcp`].
pub fn inverse_tcp_with(
    model: &ChainModel,
    x: &Vec3,
    xd: &Vec3,
    xdd: &Vec3,
    term: GravityTerm,
) -> Result<Vec3, DynamicsError> {
    check_layout(model)?;
    chain_terms::inverse_tcp(model, x, xd, xdd, term)
}

/// [`inverse_tcp`] evaluated literally as $\tau = J^T(M_1\ddot q + M_2\ddot x + G)$ with the
/// matrices of [`matrices`]. [`inverse_tcp`] computes the same $\tau$ faster from the virtual-work
/// form $\tau = J^TF_x + F_q$ (see [`ChainMatrices`]); this is the reference it is tested against.
///
/// # Errors
/// As [`inverse_tcp`].
pub fn inverse_tcp_matrix_form(
    model: &ChainModel,
    x: &Vec3,
    xd: &Vec3,
    xdd: &Vec3,
) -> Result<Vec3, DynamicsError> {
    check_layout(model)?;
    chain_terms::inverse_tcp_eq11(model, x, xd, xdd)
}

/// Forward dynamics of eq. (11): cart accelerations $\ddot q$ (m/s²) for actuator forces `tau`
/// (N) at $q, \dot q$. With $\ddot x = J\ddot q + \beta$ (eq. (13)) eq. (11) becomes
/// $J^T(M_1 + M_2J)\ddot q = \tau - J^T(M_2\beta + G)$, solved as a positive definite system (the mass matrix is
/// formed as $\mu J^TJ + J^TC + C^TJ + D$, the same matrix, see `docs/dynamics.md`).
///
/// # Errors
/// As [`inverse_joint`], plus [`DynamicsError::SingularMassMatrix`].
pub fn forward(model: &ChainModel, q: &Vec3, qd: &Vec3, tau: &Vec3) -> Result<Vec3, DynamicsError> {
    check_layout(model)?;
    chain_terms::forward(model, q, qd, tau)
}
