//! Error types of the model and kinematics layers.
//!
//! Misuse and impossibility are typed errors with structured fields; iterative solvers that stop
//! early report it (see [`KinematicsError::NotConverged`]). No function of this crate returns NaN.

use thiserror::Error;

use crate::branch::IkBranch;

/// `ahead,behind,ahead`: the branch names of the three chains.
fn branch_names(b: &[IkBranch; 3]) -> String {
    b.iter().map(|b| b.name()).collect::<Vec<_>>().join(",")
}

/// A robot description or parameter set that cannot be turned into a model.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum ModelError {
    /// A field has an invalid value; `field` is a path such as `links[3].length`.
    #[error("{field} {reason}")]
    Invalid {
        /// Path of the offending field, e.g. `tracks[1].direction`.
        field: String,
        /// What is wrong, e.g. `must be > 0 (got -1)`.
        reason: String,
    },
    /// The text is not a valid robot file (syntax, missing or unknown field; with line/column).
    #[error("robot file: {message}")]
    Parse {
        /// The parser's message, which names the line, column and field.
        message: String,
    },
    /// No embedded sample has this name.
    #[error("no embedded robot named `{name}` (available: {available})")]
    UnknownSample {
        /// The requested name.
        name: String,
        /// Comma-separated list of the embedded names.
        available: String,
    },
}

impl ModelError {
    /// Shorthand for [`ModelError::Invalid`].
    pub(crate) fn invalid(field: impl Into<String>, reason: impl Into<String>) -> Self {
        Self::Invalid {
            field: field.into(),
            reason: reason.into(),
        }
    }
}

/// Why a kinematic computation has no (unique, finite) answer.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum KinematicsError {
    /// An input is NaN or infinite.
    #[error("input `{what}` is not finite")]
    NonFinite {
        /// Which input.
        what: &'static str,
    },
    /// Chain `chain` (1-based) cannot reach the pose: the link is `shortfall` metres too short.
    #[error("pose unreachable: chain {chain} is {shortfall:.6} m too short to reach it")]
    Unreachable {
        /// 1-based chain number.
        chain: usize,
        /// How much longer the link would have to be, m.
        shortfall: f64,
    },
    /// The three spheres of the forward kinematics do not meet (carts too far apart).
    #[error("no forward-kinematics solution: the links cannot close (gap {gap:.6} m²)")]
    NoAssembly {
        /// How far the closure quadratic is from having a real root (its negative discriminant).
        gap: f64,
    },
    /// Cart `chain` (1-based) would have to leave its stroke.
    #[error("cart {chain} out of stroke: q = {q:.6} m, stroke [{min}, {max}] m")]
    OutOfStroke {
        /// 1-based chain number.
        chain: usize,
        /// The articular coordinate, m.
        q: f64,
        /// Lower stroke limit, m.
        min: f64,
        /// Upper stroke limit, m.
        max: f64,
    },
    /// Serial singularity: link of chain `chain` perpendicular to its track.
    #[error(
        "serial singularity: chain {chain} link is {angle_deg:.4} deg from perpendicular to its track"
    )]
    SerialSingularity {
        /// 1-based chain number.
        chain: usize,
        /// Angle between the link and the plane perpendicular to the track, degrees.
        angle_deg: f64,
    },
    /// Parallel singularity: the link vectors are (nearly) coplanar, or the closure Jacobian of
    /// the general model is singular.
    #[error("parallel singularity: reciprocal condition number {rcond:.3e}")]
    ParallelSingularity {
        /// Reciprocal condition estimate of the link matrix (0 = singular).
        rcond: f64,
    },
    /// The general model's inverse kinematics converged on other IK branches than requested
    /// (see [`crate::kinematics::general::inverse_branch`]).
    #[error(
        "the general model's IK converged on branches {} instead of the requested {}",
        branch_names(.found),
        branch_names(.requested)
    )]
    OtherBranch {
        /// The requested branch per chain.
        requested: [IkBranch; 3],
        /// The branch per chain of the converged solution.
        found: [IkBranch; 3],
    },
    /// Cart positions and a plate pose that do not close the six links of the general model
    /// (see [`crate::kinematics::GeneralState::new`]).
    #[error(
        "cart positions and plate pose do not belong together: closure residual {residual:.3e} m² > tolerance {tolerance:.3e} m²"
    )]
    InconsistentState {
        /// $\max_k \big||\Delta_k|^2 - L_k^2\big|$, m².
        residual: f64,
        /// The tolerance it was checked against, m².
        tolerance: f64,
    },
    /// The Newton iteration of the general model did not converge.
    #[error(
        "general-model solver did not converge after {iterations} iterations (residual {residual:.3e} m²)"
    )]
    NotConverged {
        /// Iterations performed.
        iterations: usize,
        /// Final max-norm of the closure residual $|\Delta_k|^2 - L_k^2$, m².
        residual: f64,
    },
}

/// Slices of a batched kinematics call ([`crate::kinematics::batch`]) whose lengths differ.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Error)]
#[non_exhaustive]
pub enum BatchError {
    /// Slice `what` has `len` entries where the input has `expected` poses.
    #[error("batch length mismatch: `{what}` has {len} entries, the input has {expected} poses")]
    LengthMismatch {
        /// Which slice: `q_out`, `tcp_out`, `status`, or a component such as `tcp.y`.
        what: &'static str,
        /// Its length.
        len: usize,
        /// The number of poses (the length of the input's first component).
        expected: usize,
    },
}
