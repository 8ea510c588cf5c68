//! Velocity and acceleration maps of the general model at a [`GeneralState`].
//!
//! From the closure system of [`super::closure`] ($A [v;\omega] = B\dot q$,
//! $A [a;\alpha] = B\ddot q + \gamma$; plate-origin velocity and acceleration $v, a$, angular
//! velocity and acceleration $\omega, \alpha$, world frame) the TCP at $x + Rt$ moves with
//! $\dot p = v + \omega\times Rt$ and $\ddot p = a + \alpha\times Rt + \omega\times(\omega\times Rt)$.

use super::chain_diff::SERIAL_TOLERANCE;
use super::state::GeneralState;
use super::{check_finite, check_result};
use crate::error::KinematicsError;
use crate::math::{Mat3, Mat3x6, Vec3, skew};
use crate::robot::Robot;

/// $[I, -S(R t)]$: maps a plate twist to the TCP velocity.
fn tcp_map(robot: &Robot, state: &GeneralState) -> Mat3x6 {
    let arm = state.pose().rotation * robot.plate().tcp;
    let mut m = Mat3x6::zeros();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&Mat3::identity());
    m.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-skew(&arm)));
    m
}

/// The serial-singularity test of the general model, with the per-chain models' tolerance
/// [`SERIAL_TOLERANCE`]: chain $i$ is serially singular when every link $k$ of its cluster is
/// within that tolerance of perpendicular to the track, $|u_i\cdot\Delta_k| <
/// \varepsilon |\Delta_k|$. Then column $i$ of $B$ (entries $c_i\cdot\Delta_k$) vanishes and
/// $J_{TCP}$ loses rank: cart $i$ moves without moving the plate.
///
/// # Errors
/// [`KinematicsError::SerialSingularity`] with the angle of the cluster's link that is
/// furthest from perpendicular (for a parallelogram cluster, every link's angle).
fn check_serial(robot: &Robot, state: &GeneralState) -> Result<(), KinematicsError> {
    let delta = &state.links().delta;
    for (i, track) in robot.tracks().iter().enumerate() {
        // The signed sine of the angle between link k and the plane normal to the track.
        let sine = |k: usize| track.unit.dot(&delta[k]) / delta[k].norm();
        let worst = robot
            .links()
            .iter()
            .enumerate()
            .filter(|(_, l)| l.chain == i)
            .map(|(k, _)| sine(k))
            .fold(0.0_f64, |m, s| if s.abs() > m.abs() { s } else { m });
        // NaN (a zero link vector) counts as singular.
        if !(worst.abs() >= SERIAL_TOLERANCE) {
            return Err(KinematicsError::SerialSingularity {
                chain: i + 1,
                angle_deg: worst.clamp(-1.0, 1.0).asin().to_degrees(),
            });
        }
    }
    Ok(())
}

/// $J_{TCP} = \partial p_{TCP}/\partial q = [I, -S(Rt)] A^{-1}B$ (3×3).
///
/// # Errors
/// [`KinematicsError::SerialSingularity`] when a chain's links are perpendicular to its track
/// (the test of the per-chain models, [`SERIAL_TOLERANCE`]);
/// [`KinematicsError::ParallelSingularity`] (see [`GeneralState::velocity_map`]).
pub fn tcp_jacobian(robot: &Robot, state: &GeneralState) -> Result<Mat3, KinematicsError> {
    check_serial(robot, state)?;
    Ok(tcp_map(robot, state) * state.velocity_map(robot)?)
}

/// TCP velocity and acceleration (world frame, m/s and m/s²) for cart motion (`qd`, `qdd`):
/// $\dot p = v + \omega\times Rt$, $\ddot p = a + \alpha\times Rt + \omega\times(\omega\times Rt)$.
///
/// # Errors
/// [`KinematicsError::NonFinite`]; as [`GeneralState::motion`].
pub fn tcp_motion(
    robot: &Robot,
    state: &GeneralState,
    qd: &Vec3,
    qdd: &Vec3,
) -> Result<(Vec3, Vec3), KinematicsError> {
    check_finite(qd, "qd")?;
    check_finite(qdd, "qdd")?;
    let motion = state.motion(robot, qd)?;
    let twist = motion.twist();
    let acc = motion.acceleration(qdd);
    let arm = state.pose().rotation * robot.plate().tcp;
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
/// As [`tcp_jacobian`] (a serial or parallel singularity);
/// [`KinematicsError::ParallelSingularity`] when $J_{TCP}$ is singular.
pub fn joint_motion(
    robot: &Robot,
    state: &GeneralState,
    tcp_vel: &Vec3,
    tcp_acc: &Vec3,
) -> Result<(Vec3, Vec3), KinematicsError> {
    check_finite(tcp_vel, "tcp_vel")?;
    check_finite(tcp_acc, "tcp_acc")?;
    let jt = tcp_jacobian(robot, state)?;
    let lu = jt.lu();
    let qd = lu
        .solve(tcp_vel)
        .ok_or(KinematicsError::ParallelSingularity { rcond: 0.0 })?;
    let (_, bias_acc) = tcp_motion(robot, state, &qd, &Vec3::zeros())?;
    let qdd = lu
        .solve(&(tcp_acc - bias_acc))
        .ok_or(KinematicsError::ParallelSingularity { rcond: 0.0 })?;
    check_result(&qd, "tcp_vel")?;
    check_result(&qdd, "tcp_acc")?;
    Ok((qd, qdd))
}
