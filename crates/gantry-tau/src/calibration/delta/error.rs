//! Errors of the delta tools.

use thiserror::Error;

/// Why a firmware fit, an export or a delta study failed.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum DeltaError {
    /// The robot is not a firmware delta (its towers are not vertical).
    #[error("not a firmware delta: {reason}")]
    NotADelta {
        /// Which track, and how far off.
        reason: String,
    },
    /// Too few cart positions where the robot has forward kinematics.
    #[error(
        "the firmware fit needs at least 4 cart positions where the robot assembles (got {usable})"
    )]
    NoPoints {
        /// How many there were.
        usable: usize,
    },
    /// The fit did not succeed.
    #[error("the firmware fit failed: {reason}")]
    NoFit {
        /// Why.
        reason: String,
    },
    /// An invalid option of a study.
    #[error("delta study option `{option}` {reason}")]
    InvalidOption {
        /// The option.
        option: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// A step of a study failed.
    #[error("delta study: {step}: {reason}")]
    Step {
        /// The step (e.g. `the session`).
        step: &'static str,
        /// The underlying error.
        reason: String,
    },
}
