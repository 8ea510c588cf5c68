//! Velocity and acceleration maps of the general model.
//!
//! With rows $[\Delta_k^T, (\rho_k\times\Delta_k)^T]$ of the closure matrix $A$ (6×6) and
//! $B_{k,t(k)} = \Delta_k\cdot c_{t(k)}$ (6×3), differentiating $|\Delta_k|^2 = L_k^2$ gives
//! - velocity: $A\,[v;\omega] = B\dot q$;
//! - acceleration: $A\,[a;\alpha] = B\ddot q - |\dot\Delta_k|^2 - \Delta_k\cdot(\omega\times(\omega\times\rho_k))$,
//!   $\dot\Delta_k = v + \omega\times\rho_k - c_t\dot q_t$,
//!
//! where $v, a$ are the plate-origin velocity and acceleration and $\omega, \alpha$ the plate's
//! angular velocity and acceleration, all in the world frame.

use super::general::{PlatePose, closure_matrix, link_vectors};
use super::lu6::{Lu6, PivotHint};
use super::{check_finite, check_result};
use crate::error::KinematicsError;
use crate::math::{Mat3, Mat3x6, Mat6, Mat6x3, Vec3, Vec6, skew};
use crate::robot::Robot;

/// Below this Hadamard ratio $|\det A| / \prod_k |A_{k,:}|$ the closure matrix is reported as
/// singular.
pub const CLOSURE_TOLERANCE: f64 = 1e-10;

/// The linear systems of the general model's differential kinematics at one configuration.
#[derive(Clone, Copy, Debug)]
pub struct ClosureSystem {
    /// $\Delta_k$, world frame, m.
    pub delta: [Vec3; 6],
    /// $\rho_k = R b_k$, world frame, m.
    pub rho: [Vec3; 6],
    /// LU factors of $A$.
    pub lu: nalgebra::LU<f64, nalgebra::U6, nalgebra::U6>,
    /// $B$ (6×3).
    pub b: Mat6x3,
    /// $G = A^{-1}B$: plate twist $[v;\omega]$ per cart velocity.
    pub g: Mat6x3,
}

/// Builds and factors the closure system at (`q`, `pose`), a consistent configuration.
///
/// # Errors
/// [`KinematicsError::NonFinite`] for non-finite inputs (or an overflowing result);
/// [`KinematicsError::ParallelSingularity`] when $A$ is singular.
pub fn closure_system(
    robot: &Robot,
    q: &Vec3,
    pose: &PlatePose,
) -> Result<ClosureSystem, KinematicsError> {
    check_finite(q, "q")?;
    check_finite(&pose.position, "pose.position")?;
    check_result(pose.rotation.matrix(), "pose.rotation")?;
    let (delta, rho) = link_vectors(robot, q, pose);
    let a: Mat6 = closure_matrix(&delta, &rho);
    let mut b = Mat6x3::zeros();
    for (k, l) in robot.links().iter().enumerate() {
        b[(k, l.chain)] = delta[k].dot(&robot.tracks()[l.chain].c);
    }
    let lu = a.lu();
    let rows: f64 = (0..6).map(|k| a.row(k).norm()).product();
    let rcond = lu.determinant().abs() / rows;
    if !(rcond >= CLOSURE_TOLERANCE) {
        // NaN when the configuration overflows (|q| or |x| ~1e308).
        let rcond = if rcond.is_nan() { 0.0 } else { rcond };
        return Err(KinematicsError::ParallelSingularity { rcond });
    }
    let g = lu
        .solve(&b)
        .ok_or(KinematicsError::ParallelSingularity { rcond: 0.0 })?;
    check_result(&g, "q")?;
    Ok(ClosureSystem {
        delta,
        rho,
        lu,
        b,
        g,
    })
}

/// The rows $[\Delta_k^T, (\rho_k\times\Delta_k)^T]$ of the closure matrix $A$.
#[inline]
pub(crate) fn closure_rows(delta: &[Vec3; 6], rho: &[Vec3; 6]) -> [[f64; 6]; 6] {
    std::array::from_fn(|k| {
        let d = &delta[k];
        let m = rho[k].cross(d);
        [d.x, d.y, d.z, m.x, m.y, m.z]
    })
}

/// The velocity-level closure quantities at link vectors `delta`, lever arms `rho` (a
/// consistent configuration) and cart velocities `qd`: $G = A^{-1}B$, the twist $G\dot q$ and
/// the bias acceleration $A^{-1}\gamma$, from one [`Lu6`] of $A$; the fast path of
/// [`closure_system`] and [`ClosureSystem::motion`] (same checks: Hadamard ratio below
/// [`CLOSURE_TOLERANCE`], non-finite $G$). `pivots` is the pivot order of the caller's
/// previous factorisation (see [`Lu6::with_hint`]).
///
/// # Errors
/// As [`closure_system`] after its input checks.
#[inline(always)]
pub(crate) fn closure_motion(
    robot: &Robot,
    delta: &[Vec3; 6],
    rho: &[Vec3; 6],
    qd: &Vec3,
    pivots: &mut PivotHint,
) -> Result<(Mat6x3, Vec6, Vec6), KinematicsError> {
    let rows = closure_rows(delta, rho);
    // $\prod_k |A_{k,:}|$ with one square root.
    let norms: f64 = rows
        .iter()
        .map(|r| r.iter().map(|v| v * v).sum::<f64>())
        .product::<f64>()
        .sqrt();
    let lu = Lu6::with_hint(rows, pivots);
    let rcond = lu.determinant().abs() / norms;
    if !(rcond >= CLOSURE_TOLERANCE) {
        // NaN when the configuration overflows (|q| or |x| ~1e308).
        let rcond = if rcond.is_nan() { 0.0 } else { rcond };
        return Err(KinematicsError::ParallelSingularity { rcond });
    }
    let tracks = robot.tracks();
    let mut b = [[0.0; 6]; 3];
    for (k, l) in robot.links().iter().enumerate() {
        b[l.chain][k] = delta[k].dot(&tracks[l.chain].c);
    }
    let cols = lu
        .solve_n(b)
        .ok_or(KinematicsError::ParallelSingularity { rcond: 0.0 })?;
    let g = Mat6x3::from_fn(|i, t| cols[t][i]);
    check_result(&g, "q")?;
    let twist = g * qd;
    let gamma = gamma_of(robot, delta, rho, qd, &twist);
    let bias = lu.solve(&gamma).unwrap_or_else(Vec6::zeros);
    Ok((g, twist, bias))
}

/// $\gamma_k = -|\dot\Delta_k|^2 - \Delta_k\cdot(\omega\times(\omega\times\rho_k))$, see
/// [`ClosureSystem::gamma`].
#[inline]
pub(crate) fn gamma_of(
    robot: &Robot,
    delta: &[Vec3; 6],
    rho: &[Vec3; 6],
    qd: &Vec3,
    twist: &Vec6,
) -> Vec6 {
    let v: Vec3 = twist.fixed_rows::<3>(0).into_owned();
    let w: Vec3 = twist.fixed_rows::<3>(3).into_owned();
    let links = robot.links();
    let tracks = robot.tracks();
    Vec6::from_fn(|k, _| {
        let t = links[k].chain;
        let wr = w.cross(&rho[k]);
        let dd = v + wr - tracks[t].c * qd[t];
        -dd.norm_squared() - delta[k].dot(&w.cross(&wr))
    })
}

impl ClosureSystem {
    /// Plate twist $[v;\omega] = G\dot q$.
    #[must_use]
    pub fn twist(&self, qd: &Vec3) -> Vec6 {
        self.g * qd
    }

    /// The velocity-product term $\gamma_k = -|\dot\Delta_k|^2 - \Delta_k\cdot(\omega\times(\omega\times\rho_k))$
    /// for plate twist `twist` and cart velocities `qd`, so that $A[a;\alpha] = B\ddot q + \gamma$.
    #[must_use]
    pub fn gamma(&self, robot: &Robot, qd: &Vec3, twist: &Vec6) -> Vec6 {
        gamma_of(robot, &self.delta, &self.rho, qd, twist)
    }

    /// Plate acceleration $[a;\alpha] = G\ddot q + A^{-1}\gamma$ for cart motion (`qd`, `qdd`),
    /// returned with the twist: `(twist, acceleration)`.
    #[must_use]
    pub fn motion(&self, robot: &Robot, qd: &Vec3, qdd: &Vec3) -> (Vec6, Vec6) {
        let twist = self.twist(qd);
        let bias = self.bias_acceleration(robot, qd, &twist);
        (twist, self.g * qdd + bias)
    }

    /// $A^{-1}\gamma$: the plate acceleration at $\ddot q = 0$.
    #[must_use]
    pub fn bias_acceleration(&self, robot: &Robot, qd: &Vec3, twist: &Vec6) -> Vec6 {
        let gamma = self.gamma(robot, qd, twist);
        self.lu.solve(&gamma).unwrap_or_else(Vec6::zeros)
    }
}

/// $[I, -S(R t)]$: maps a plate twist to the TCP velocity.
fn tcp_map(robot: &Robot, pose: &PlatePose) -> Mat3x6 {
    let arm = pose.rotation * robot.plate().tcp;
    let mut m = Mat3x6::zeros();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&Mat3::identity());
    m.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-skew(&arm)));
    m
}

/// $J_{TCP} = \partial p_{TCP}/\partial q = [I, -S(Rt)]\,A^{-1}B$ (3×3).
///
/// # Errors
/// As [`closure_system`].
pub fn tcp_jacobian(robot: &Robot, q: &Vec3, pose: &PlatePose) -> Result<Mat3, KinematicsError> {
    let sys = closure_system(robot, q, pose)?;
    Ok(tcp_map(robot, pose) * sys.g)
}

/// TCP velocity and acceleration (world frame) for cart motion (`qd`, `qdd`):
/// $\dot p = v + \omega\times Rt$, $\ddot p = a + \alpha\times Rt + \omega\times(\omega\times Rt)$.
///
/// # Errors
/// As [`closure_system`].
pub fn tcp_motion(
    robot: &Robot,
    q: &Vec3,
    pose: &PlatePose,
    qd: &Vec3,
    qdd: &Vec3,
) -> Result<(Vec3, Vec3), KinematicsError> {
    check_finite(qd, "qd")?;
    check_finite(qdd, "qdd")?;
    let sys = closure_system(robot, q, pose)?;
    let (twist, acc) = sys.motion(robot, qd, qdd);
    let arm = pose.rotation * robot.plate().tcp;
    let w: Vec3 = twist.fixed_rows::<3>(3).into_owned();
    let vel = twist.fixed_rows::<3>(0) + w.cross(&arm);
    let alpha: Vec3 = acc.fixed_rows::<3>(3).into_owned();
    let a = acc.fixed_rows::<3>(0) + alpha.cross(&arm) + w.cross(&w.cross(&arm));
    check_result(&vel, "qd")?;
    check_result(&a, "qdd")?;
    Ok((vel, a))
}

/// Cart velocity and acceleration that produce TCP velocity `tcp_vel` and acceleration
/// `tcp_acc`: $\dot q = J_{TCP}^{-1}\dot p$, $\ddot q = J_{TCP}^{-1}(\ddot p - \ddot p|_{\ddot q=0})$.
///
/// # Errors
/// As [`closure_system`]; [`KinematicsError::ParallelSingularity`] when $J_{TCP}$ is singular.
pub fn joint_motion(
    robot: &Robot,
    q: &Vec3,
    pose: &PlatePose,
    tcp_vel: &Vec3,
    tcp_acc: &Vec3,
) -> Result<(Vec3, Vec3), KinematicsError> {
    check_finite(tcp_vel, "tcp_vel")?;
    check_finite(tcp_acc, "tcp_acc")?;
    let sys = closure_system(robot, q, pose)?;
    let jt = tcp_map(robot, pose) * sys.g;
    let lu = jt.lu();
    let qd = lu
        .solve(tcp_vel)
        .ok_or(KinematicsError::ParallelSingularity { rcond: 0.0 })?;
    let (_, bias_acc) = tcp_motion(robot, q, pose, &qd, &Vec3::zeros())?;
    let qdd = lu
        .solve(&(tcp_acc - bias_acc))
        .ok_or(KinematicsError::ParallelSingularity { rcond: 0.0 })?;
    check_result(&qd, "tcp_vel")?;
    check_result(&qdd, "tcp_acc")?;
    Ok((qd, qdd))
}
