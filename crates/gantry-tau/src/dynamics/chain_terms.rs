//! The per-chain point-mass model in the matrix form of [Dressler2007, eq. (11)], for any track
//! directions $c_i$ (shared by [`super::paper`] and [`super::nonparallel`]).
//!
//! Point masses: cart $i$ ($m_{c,i}$) at $p_i = o_i + c_i q_i$, the link cluster's mass
//! $m_{a,i}$ at the link midpoint (velocity $(\dot x + c_i\dot q_i)/2$), the plate $m_p$ moving
//! with the TCP $x$ (constant orientation). Virtual work gives $\tau = J^T F_x + F_q$ with
//! $$F_x = \mu\ddot x + \textstyle\sum_i \tfrac{m_{a,i}}{4} c_i\ddot q_i - (m_p + \sum_i \tfrac{m_{a,i}}{2})\,g,\quad \mu = m_p + \sum_i \tfrac{m_{a,i}}{4},$$
//! $$F_{q,i} = (m_{c,i} + \tfrac{m_{a,i}}{4})|c_i|^2\ddot q_i + \tfrac{m_{a,i}}{4} c_i\cdot\ddot x - (m_{c,i} + \tfrac{m_{a,i}}{2})\,c_i\cdot g,$$
//! and multiplying by $J^{-T}$ (columns $r_i = \Delta_i / (c_i\cdot\Delta_i)$, eq. (12)) the form
//! $J^{-T}\tau = M_1\ddot q + M_2\ddot x + G$ of eq. (11) with
//! $M_1(:,i) = (m_{c,i} + \tfrac{m_{a,i}}{4})|c_i|^2 r_i + \tfrac{m_{a,i}}{4} c_i$,
//! $M_2 = \mu I + \sum_i \tfrac{m_{a,i}}{4} r_i c_i^T$,
//! $G = -(m_p + \sum_i \tfrac{m_{a,i}}{2})\,g - \sum_i (m_{c,i} + \tfrac{m_{a,i}}{2})(c_i\cdot g)\, r_i$.
//! For $c_i = e_x$, $g = (0, 0, -g)$ these are literally $M_1$, $M_2$ (T3 fixed) and $G$ (T2
//! fixed) of eq. (11). Derivation: `docs/dynamics.md`.

use super::error::{DynamicsError, check_finite};
use crate::kinematics::{chain, chain_diff};
use crate::math::{Mat3, Vec3};
use crate::robot::ChainModel;

/// Which gravity vector $G$ of [Dressler2007, eq. (11)] to use.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum GravityTerm {
    /// $G$ corrected (T2): $g\,(0, 0, m_p + \sum_i m_{a,i}/2)^T$ for $c = e_x$, in general
    /// $-(m_p + \sum_i m_{a,i}/2)\,g - \sum_i (m_{c,i} + m_{a,i}/2)(c_i\cdot g)\,r_i$.
    #[default]
    Corrected,
    /// $G$ as printed in eq. (11): $|g|\,(0,\ m_p + \sum_i m_{a,i}/2,\ 0)^T$, gravity in the
    /// $Y$ row (wrong, T1/T2). Only to show by how much the printed equations are off.
    Printed,
}

/// The matrices of [Dressler2007, eq. (11)] $J^{-T}\tau = M_1\ddot q + M_2\ddot x + G$ at one
/// configuration, world frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChainMatrices {
    /// $M_1$, kg: column $i$ is $(m_{c,i} + m_{a,i}/4)|c_i|^2 r_i + (m_{a,i}/4) c_i$.
    pub m1: Mat3,
    /// $M_2$, kg: $\mu I + \sum_i (m_{a,i}/4)\, r_i c_i^T$.
    pub m2: Mat3,
    /// $G$, N.
    pub g: Vec3,
    /// $J^{-T}$ of eq. (12) (T4 fixed): columns $r_i = \Delta_i/(c_i\cdot\Delta_i)$.
    pub inverse_jacobian_t: Mat3,
    /// $J = A^{-1}\mathrm{diag}(c_i\cdot\Delta_i)$ of eq. (14): TCP velocity per cart velocity.
    pub jacobian: Mat3,
    /// $A^{-1}$, the inverse of the link matrix (rows $\Delta_i^T$), m⁻¹.
    pub link_matrix_inverse: Mat3,
}

/// A consistent state of a chain model: TCP and cart positions, velocities, accelerations.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct ChainState {
    pub x: Vec3,
    pub xd: Vec3,
    pub xdd: Vec3,
    pub q: Vec3,
    pub qd: Vec3,
    pub qdd: Vec3,
}

fn inverse_link_matrix(a: &Mat3) -> Result<Mat3, DynamicsError> {
    a.try_inverse().ok_or(DynamicsError::Kinematics(
        crate::KinematicsError::ParallelSingularity { rcond: 0.0 },
    ))
}

/// $|\dot\Delta_i|^2 = |\dot x - c_i\dot q_i|^2$, the velocity-product term of eq. (13).
fn link_rate_sq(model: &ChainModel, xd: &Vec3, qd: &Vec3) -> Vec3 {
    let ch = model.chains();
    Vec3::from_fn(|i, _| (xd - ch[i].direction * qd[i]).norm_squared())
}

/// The matrices of eq. (11) from the link matrix `a`, the diagonal `b` of $B$ and $A^{-1}$.
fn build(
    model: &ChainModel,
    a: &Mat3,
    b: &Vec3,
    ainv: Mat3,
    gravity: GravityTerm,
) -> ChainMatrices {
    let ch = model.chains();
    let ms = model.masses();
    let g = model.gravity();
    let cluster_sum: f64 = ms.cluster.iter().sum();
    let mu = ms.plate + cluster_sum / 4.0;
    let mut m1 = Mat3::zeros();
    let mut m2 = Mat3::identity() * mu;
    let mut jit = Mat3::zeros();
    let mut gv = -(ms.plate + cluster_sum / 2.0) * g;
    for i in 0..3 {
        let c = ch[i].direction;
        let r: Vec3 = a.row(i).transpose() / b[i];
        let quarter = ms.cluster[i] / 4.0;
        m1.set_column(
            i,
            &(r * ((ms.cart[i] + quarter) * c.norm_squared()) + c * quarter),
        );
        m2 += r * c.transpose() * quarter;
        gv -= r * ((ms.cart[i] + ms.cluster[i] / 2.0) * c.dot(&g));
        jit.set_column(i, &r);
    }
    if gravity == GravityTerm::Printed {
        gv = Vec3::new(0.0, g.norm() * (ms.plate + cluster_sum / 2.0), 0.0);
    }
    ChainMatrices {
        m1,
        m2,
        g: gv,
        inverse_jacobian_t: jit,
        jacobian: ainv * Mat3::from_diagonal(b),
        link_matrix_inverse: ainv,
    }
}

/// The matrices of eq. (11) at TCP `x` and cart positions `q` (a consistent configuration).
pub(crate) fn matrices(
    model: &ChainModel,
    x: &Vec3,
    q: &Vec3,
    gravity: GravityTerm,
) -> Result<ChainMatrices, DynamicsError> {
    check_finite(x, "x")?;
    check_finite(q, "q")?;
    let (a, b) = chain_diff::link_matrices(model, x, q)?;
    let ainv = inverse_link_matrix(&a)?;
    Ok(build(model, &a, &b, ainv, gravity))
}

/// State and matrices from cart motion: $x$ by FK, $\dot x = J\dot q$ (eq. (14)),
/// $\ddot x = J\ddot q - A^{-1}(|\dot\Delta_i|^2)_i$ (eq. (13)).
pub(crate) fn from_joint(
    model: &ChainModel,
    q: &Vec3,
    qd: &Vec3,
    qdd: &Vec3,
    gravity: GravityTerm,
) -> Result<(ChainState, ChainMatrices), DynamicsError> {
    check_finite(q, "q")?;
    check_finite(qd, "qd")?;
    check_finite(qdd, "qdd")?;
    let x = chain::forward(model, q)?;
    let (a, b) = chain_diff::link_matrices(model, &x, q)?;
    let ainv = inverse_link_matrix(&a)?;
    let mats = build(model, &a, &b, ainv, gravity);
    let xd = mats.jacobian * qd;
    let xdd = mats.jacobian * qdd - ainv * link_rate_sq(model, &xd, qd);
    let state = ChainState {
        x,
        xd,
        xdd,
        q: *q,
        qd: *qd,
        qdd: *qdd,
    };
    Ok((state, mats))
}

/// State and matrices from TCP motion: $q$ by IK, $\dot q = J^{-1}\dot x$ (eq. (12)),
/// $\ddot q = B^{-1}(A\ddot x + (|\dot\Delta_i|^2)_i)$ (eq. (13)).
pub(crate) fn from_tcp(
    model: &ChainModel,
    x: &Vec3,
    xd: &Vec3,
    xdd: &Vec3,
    gravity: GravityTerm,
) -> Result<(ChainState, ChainMatrices), DynamicsError> {
    check_finite(x, "x")?;
    check_finite(xd, "xd")?;
    check_finite(xdd, "xdd")?;
    let q = chain::inverse(model, x)?;
    let (a, b) = chain_diff::link_matrices(model, x, &q)?;
    let ainv = inverse_link_matrix(&a)?;
    let mats = build(model, &a, &b, ainv, gravity);
    let qd = (a * xd).component_div(&b);
    let qdd = (a * xdd + link_rate_sq(model, xd, &qd)).component_div(&b);
    let state = ChainState {
        x: *x,
        xd: *xd,
        xdd: *xdd,
        q,
        qd,
        qdd,
    };
    Ok((state, mats))
}

/// $\tau = J^T(M_1\ddot q + M_2\ddot x + G)$, eq. (11) solved for $\tau$ ($(J^{-T})^{-1} = J^T$).
pub(crate) fn tau(state: &ChainState, mats: &ChainMatrices) -> Result<Vec3, DynamicsError> {
    let t = mats.jacobian.transpose() * (mats.m1 * state.qdd + mats.m2 * state.xdd + mats.g);
    check_finite(&t, "tau")?;
    Ok(t)
}

/// Forward dynamics of eq. (11): with $\ddot x = J\ddot q + \beta$,
/// $\beta = -A^{-1}(|\dot\Delta_i|^2)_i$, $\tau = J^T(M_1 + M_2 J)\ddot q + J^T(M_2\beta + G)$.
pub(crate) fn forward(
    model: &ChainModel,
    q: &Vec3,
    qd: &Vec3,
    tau: &Vec3,
    gravity: GravityTerm,
) -> Result<Vec3, DynamicsError> {
    check_finite(tau, "tau")?;
    let (state, mats) = from_joint(model, q, qd, &Vec3::zeros(), gravity)?;
    let jt = mats.jacobian.transpose();
    let mass = jt * (mats.m1 + mats.m2 * mats.jacobian);
    let bias = jt * (mats.m2 * state.xdd + mats.g);
    let sym = (mass + mass.transpose()) * 0.5;
    let qdd = sym
        .cholesky()
        .ok_or(DynamicsError::SingularMassMatrix {
            determinant: mass.determinant(),
        })?
        .solve(&(tau - bias));
    check_finite(&qdd, "qdd")?;
    Ok(qdd)
}
