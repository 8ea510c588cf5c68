//! The point-mass model of [`super::paper`] with each cart on its own track (track vector $c_i$)
//! ([Dressler2007, eq. (3)]), constant plate orientation.
//!
//! Virtual work on the point masses (carts along $c_i$, each cluster's mass at its link midpoint
//! with acceleration $(\ddot x + c_i\ddot q_i)/2$, the plate at the TCP) gives
//! $J^{-T}\tau = M_1\ddot q + M_2\ddot x + G$ with the matrices of [`ChainMatrices`]; it reduces
//! to eq. (11) when all $c_i = e_x$ and is exact for parallelogram clusters on non-parallel
//! tracks (derivation: `docs/dynamics.md`). Works for either [`crate::robot::TrackLayout`].

use super::chain_terms::{self, GravityTerm};
use super::{ChainMatrices, DynamicsError};
use crate::math::Vec3;
use crate::robot::ChainModel;

/// The matrices $M_1$, $M_2$, $G$, $J^{-T}$, $J$ at TCP `x` and cart positions `q` (m).
///
/// # Errors
/// [`DynamicsError::NonFinite`], singularities as [`DynamicsError::Kinematics`].
pub fn matrices(model: &ChainModel, x: &Vec3, q: &Vec3) -> Result<ChainMatrices, DynamicsError> {
    chain_terms::matrices(model, x, q, GravityTerm::Corrected)
}

/// Actuator forces $\tau$ (N) for cart motion $q, \dot q, \ddot q$: $x$ by FK, $\dot x = J\dot q$,
/// $\ddot x = J\ddot q - A^{-1}(|\dot x - c_i\dot q_i|^2)_i$, $\tau = J^T(M_1\ddot q + M_2\ddot x + G)$.
///
/// # Errors
/// [`DynamicsError::NonFinite`], kinematic failures as [`DynamicsError::Kinematics`].
pub fn inverse_joint(
    model: &ChainModel,
    q: &Vec3,
    qd: &Vec3,
    qdd: &Vec3,
) -> Result<Vec3, DynamicsError> {
    chain_terms::inverse_joint(model, q, qd, qdd, GravityTerm::Corrected)
}

/// Actuator forces $\tau$ (N) for TCP motion $x, \dot x, \ddot x$: $q$ by IK (eq. (3)),
/// $\dot q = J^{-1}\dot x$, $\ddot q = B^{-1}(A\ddot x + (|\dot\Delta_i|^2)_i)$, then eq. (11) form.
///
/// # Errors
/// [`DynamicsError::NonFinite`], kinematic failures as [`DynamicsError::Kinematics`].
pub fn inverse_tcp(
    model: &ChainModel,
    x: &Vec3,
    xd: &Vec3,
    xdd: &Vec3,
) -> Result<Vec3, DynamicsError> {
    chain_terms::inverse_tcp(model, x, xd, xdd, GravityTerm::Corrected)
}

/// Forward dynamics: $\ddot q$ (m/s²) for actuator forces `tau` (N) at $q, \dot q$, from
/// $J^T(M_1 + M_2J)\ddot q = \tau - J^T(M_2\beta + G)$.
///
/// # Errors
/// As [`inverse_joint`], plus [`DynamicsError::SingularMassMatrix`].
pub fn forward(model: &ChainModel, q: &Vec3, qd: &Vec3, tau: &Vec3) -> Result<Vec3, DynamicsError> {
    chain_terms::forward(model, q, qd, tau)
}
