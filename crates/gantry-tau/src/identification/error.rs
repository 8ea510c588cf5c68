//! Errors of the identification layer.

use thiserror::Error;

use crate::error::{KinematicsError, ModelError};

/// Why an identification (regressor, estimation, excitation design) has no answer.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum IdentificationError {
    /// The kinematics at a sample failed (unreachable, singular, FK not converged).
    #[error("sample {index} (t = {time} s): {reason}")]
    Kinematics {
        /// 0-based sample index.
        index: usize,
        /// Time of the sample, s.
        time: f64,
        /// The kinematic failure.
        reason: KinematicsError,
    },
    /// The kinematics at a sample of exact states failed.
    #[error("sample {index}: {reason}")]
    StateKinematics {
        /// 0-based sample index.
        index: usize,
        /// The kinematic failure.
        reason: KinematicsError,
    },
    /// An option or an input is out of its range; `field` names it.
    #[error("{field}: {message}")]
    Invalid {
        /// The option or input (`filter.position_cutoff`, `data.t[12]`, …).
        field: String,
        /// What is wrong with it.
        message: String,
    },
    /// The data do not excite any parameter (an empty or all-zero regressor).
    #[error("the data excite no parameter (regressor rank 0)")]
    NoExcitation,
    /// A number of the result is not finite (the equations overflow or are singular beyond
    /// what the input checks catch); `what` names it.
    #[error(
        "the identification's {what} is not finite: the data or the options are out of a usable range"
    )]
    NotFinite {
        /// The quantity (`estimate[3]`, `sigma[0]`, `condition_number`, …).
        what: String,
    },
    /// The identified parameters do not make a valid robot.
    #[error("identified robot: {0}")]
    Robot(#[from] ModelError),
}

impl IdentificationError {
    pub(crate) fn invalid(field: impl Into<String>, message: impl Into<String>) -> Self {
        Self::Invalid {
            field: field.into(),
            message: message.into(),
        }
    }
}
