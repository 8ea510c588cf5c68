//! Why a plan fails.

use super::path::PathError;
use crate::KinematicsError;
use crate::dynamics::DynamicsError;

/// A plan that cannot be made, with where along the path (arc length $s$, m) and why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    /// The path itself is malformed.
    #[error("path: {0}")]
    Path(#[from] PathError),
    /// A limit is not a positive finite number, or another option is out of range.
    #[error("`{field}`: {reason}")]
    Option {
        /// The option.
        field: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// The kinematics fail at a point of the path (unreachable, singular, out of stroke).
    #[error("at s = {s_m:.6} m along the path: {source}")]
    Kinematics {
        /// Arc length, m.
        s_m: f64,
        /// The failure.
        source: KinematicsError,
    },
    /// The dynamics fail at a point of the path.
    #[error("at s = {s_m:.6} m along the path: {source}")]
    Dynamics {
        /// Arc length, m.
        s_m: f64,
        /// The failure.
        source: DynamicsError,
    },
    /// No motion along the path satisfies the limits: at `s_m` even standing still (or the
    /// slowest admissible motion) needs more than a limit allows, e.g. more force than the
    /// drives have to hold the robot against gravity.
    #[error(
        "no motion along the path within the limits: the limits cannot be met at s = {s_m:.6} m ({reason})"
    )]
    Infeasible {
        /// Arc length, m.
        s_m: f64,
        /// The limit that cannot be met, as far as it is known.
        reason: String,
    },
    /// The check at the control rate still finds a limit exceeded after every refinement round.
    #[error(
        "the plan still exceeds a limit after {rounds} refinement rounds: {what} at {ratio:.6} × its limit at t = {t_s:.4} s"
    )]
    NotConverged {
        /// Rounds done.
        rounds: usize,
        /// Which limit (`force`, `acceleration`, `velocity`, `tcp_speed`) and cart.
        what: String,
        /// Worst value over its limit.
        ratio: f64,
        /// Time of the worst sample, s.
        t_s: f64,
    },
    /// Too many samples or grid points.
    #[error("{what}: {count} exceeds the maximum {max}")]
    TooLarge {
        /// What.
        what: &'static str,
        /// Asked.
        count: usize,
        /// Allowed.
        max: usize,
    },
}
