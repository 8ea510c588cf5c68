//! Differential kinematics of the per-chain models [Dressler2007, eqs. (12)–(14)].
//!
//! Differentiating $|\Delta_i|^2 = L_i^2$, $\Delta_i = x - a_i - c_i q_i$, gives
//! $A\dot x = B\dot q$ with $A$ the link matrix (rows $\Delta_i^T$) and
//! $B = \mathrm{diag}(c_i\cdot\Delta_i)$, so $J^{-1} = B^{-1}A$ (eq. (12), with T4 fixed;
//! for $c_i = e_x$ its rows are $(1, \Delta Y_i/\Delta X_i, \Delta Z_i/\Delta X_i)$) and
//! $J = A^{-1}B$ (eq. (14)). Once more: $A\ddot x = B\ddot q - (|\dot\Delta_i|^2)_i$ with
//! $\dot\Delta_i = \dot x - c_i\dot q_i$ (eq. (13)).

use super::chain::link_vectors;
use super::{check_finite, check_result};
use crate::error::KinematicsError;
use crate::math::{Mat3, Vec3};
use crate::robot::ChainModel;

/// Below this $|\cos|$ of the angle between a link and the plane normal to its track, the chain is
/// reported as serially singular.
pub const SERIAL_TOLERANCE: f64 = 1e-9;
/// Below this normalised determinant $|\det A| / \prod|\Delta_i|$ the link matrix is reported as
/// singular (parallel singularity).
pub const PARALLEL_TOLERANCE: f64 = 1e-9;

/// The link matrix $A$ (rows $\Delta_i^T$) and the diagonal of $B$ ($c_i\cdot\Delta_i$),
/// checked for a serial singularity only ($B$ invertible; $A$ may be singular), and the
/// squared link lengths $|\Delta_i|^2$.
fn serial_checked(
    model: &ChainModel,
    x: &Vec3,
    q: &Vec3,
) -> Result<(Mat3, Vec3, Vec3), KinematicsError> {
    check_finite(x, "tcp")?;
    check_finite(q, "q")?;
    let d = link_vectors(model, x, q);
    // The tests compare squares (no square roots on the fast path); the angles and the
    // reciprocal condition are computed only for the error.
    let mut nsq = Vec3::zeros();
    let mut b = Vec3::zeros();
    for i in 0..3 {
        nsq[i] = d[i].norm_squared();
        if !nsq[i].is_finite() {
            // |x| or |q| ~1e154 or more: no such configuration exists.
            return Err(KinematicsError::Unreachable {
                chain: i + 1,
                shortfall: f64::MAX,
            });
        }
        let c = &model.chains()[i].c;
        b[i] = c.dot(&d[i]);
        let bound = SERIAL_TOLERANCE * SERIAL_TOLERANCE * c.norm_squared() * nsq[i];
        if !(b[i] * b[i] >= bound && bound.is_finite()) {
            let cos = b[i] / (c.norm() * nsq[i].sqrt());
            if !(cos.abs() >= SERIAL_TOLERANCE) {
                // NaN for a zero link vector (0/0).
                let cos = if cos.is_nan() { 0.0 } else { cos };
                return Err(KinematicsError::SerialSingularity {
                    chain: i + 1,
                    angle_deg: cos.clamp(-1.0, 1.0).asin().to_degrees(),
                });
            }
        }
    }
    let a = Mat3::from_rows(&[d[0].transpose(), d[1].transpose(), d[2].transpose()]);
    Ok((a, b, nsq))
}

/// The link matrix $A$ (rows $\Delta_i^T$) and the diagonal of $B$ ($c_i\cdot\Delta_i$),
/// checked for serial and parallel singularity.
///
/// # Errors
/// [`KinematicsError::NonFinite`] for non-finite inputs,
/// [`KinematicsError::SerialSingularity`], [`KinematicsError::ParallelSingularity`].
pub fn link_matrices(
    model: &ChainModel,
    x: &Vec3,
    q: &Vec3,
) -> Result<(Mat3, Vec3), KinematicsError> {
    let (a, b, nsq) = serial_checked(model, x, q)?;
    let det = a.determinant();
    let nn = nsq[0] * nsq[1] * nsq[2];
    let tol2 = PARALLEL_TOLERANCE * PARALLEL_TOLERANCE;
    if !(det * det >= tol2 * nn && nn.is_finite() && nn > 0.0) {
        // Normalise row by row when the product of the squared norms under- or overflows.
        let rcond = (0..3).fold(det.abs(), |r, i| r / nsq[i].sqrt());
        if !(rcond >= PARALLEL_TOLERANCE && rcond.is_finite()) {
            let rcond = if rcond.is_finite() { rcond } else { 0.0 };
            return Err(KinematicsError::ParallelSingularity { rcond });
        }
    }
    Ok((a, b))
}

/// $J^{-1} = B^{-1}A$: cart velocities per TCP velocity [Dressler2007, eq. (12), T4 fixed].
///
/// `x`: TCP (m), `q`: cart positions (m) of a consistent configuration. Finite at a parallel
/// singularity (only $J$ needs $A^{-1}$).
///
/// # Errors
/// [`KinematicsError::NonFinite`], [`KinematicsError::SerialSingularity`].
pub fn inverse_jacobian(model: &ChainModel, x: &Vec3, q: &Vec3) -> Result<Mat3, KinematicsError> {
    let (a, b, _) = serial_checked(model, x, q)?;
    let mut j = a;
    for i in 0..3 {
        let inv = 1.0 / b[i];
        j.row_mut(i).scale_mut(inv);
    }
    // Finite without a check: the serial test passed, so |Δ_i / (c_i·Δ_i)| ≤ 1/(tol |c_i|).
    Ok(j)
}

/// $J = A^{-1}B$: TCP velocity per cart velocity [Dressler2007, eq. (14)].
///
/// # Errors
/// As [`link_matrices`].
pub fn jacobian(model: &ChainModel, x: &Vec3, q: &Vec3) -> Result<Mat3, KinematicsError> {
    let (a, b) = link_matrices(model, x, q)?;
    let ainv = a
        .try_inverse()
        .ok_or(KinematicsError::ParallelSingularity { rcond: 0.0 })?;
    let j = ainv * Mat3::from_diagonal(&b);
    check_result(&j, "tcp")?;
    Ok(j)
}

/// $|\dot\Delta_i|^2$ with $\dot\Delta_i = \dot x - c_i \dot q_i$.
fn link_rate_sq(model: &ChainModel, xd: &Vec3, qd: &Vec3) -> Vec3 {
    let ch = model.chains();
    Vec3::from_fn(|i, _| (xd - ch[i].c * qd[i]).norm_squared())
}

/// TCP velocity and acceleration from cart motion:
/// $\dot x = J\dot q$ (eq. (14)), $\ddot x = J\ddot q - A^{-1}(|\dot\Delta_i|^2)_i$ (eq. (13)).
///
/// # Errors
/// As [`link_matrices`].
pub fn tcp_motion(
    model: &ChainModel,
    x: &Vec3,
    q: &Vec3,
    qd: &Vec3,
    qdd: &Vec3,
) -> Result<(Vec3, Vec3), KinematicsError> {
    check_finite(qd, "qd")?;
    check_finite(qdd, "qdd")?;
    let (a, b) = link_matrices(model, x, q)?;
    let lu = a.lu();
    let xd = lu
        .solve(&b.component_mul(qd))
        .ok_or(KinematicsError::ParallelSingularity { rcond: 0.0 })?;
    let rhs = b.component_mul(qdd) - link_rate_sq(model, &xd, qd);
    let xdd = lu
        .solve(&rhs)
        .ok_or(KinematicsError::ParallelSingularity { rcond: 0.0 })?;
    check_result(&xd, "qd")?;
    check_result(&xdd, "qdd")?;
    Ok((xd, xdd))
}

/// Cart velocity and acceleration from TCP motion: $\dot q = J^{-1}\dot x$ (eq. (12)),
/// $\ddot q = B^{-1}(A\ddot x + (|\dot\Delta_i|^2)_i)$ (eq. (13) solved for $\ddot q$).
///
/// Needs only $B^{-1}$, so it is defined at a parallel singularity.
///
/// # Errors
/// [`KinematicsError::NonFinite`], [`KinematicsError::SerialSingularity`].
pub fn joint_motion(
    model: &ChainModel,
    x: &Vec3,
    q: &Vec3,
    xd: &Vec3,
    xdd: &Vec3,
) -> Result<(Vec3, Vec3), KinematicsError> {
    check_finite(xd, "xd")?;
    check_finite(xdd, "xdd")?;
    let (a, b, _) = serial_checked(model, x, q)?;
    let qd = (a * xd).component_div(&b);
    let qdd = (a * xdd + link_rate_sq(model, xd, &qd)).component_div(&b);
    check_result(&qd, "xd")?;
    check_result(&qdd, "xdd")?;
    Ok((qd, qdd))
}
