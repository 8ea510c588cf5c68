//! Why an instrument calibration failed.

use thiserror::Error;

use crate::calibration::general_fit::GeneralCalibrationError;
use crate::error::ModelError;

/// Why [`calibrate_instruments`](super::calibrate_instruments) failed.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum InstrumentError {
    /// A sample, contact or session field is invalid.
    #[error("{instrument} {what}: {reason}")]
    Invalid {
        /// `ballbar`, `probe` or `tracker`.
        instrument: &'static str,
        /// The field or the sample (`sample 12`, `sigma_m`, `plate 2`).
        what: String,
        /// What is wrong.
        reason: String,
    },
    /// An option is invalid.
    #[error("option `{option}` {reason}")]
    InvalidOption {
        /// The option.
        option: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// Fewer equations than the parameters the data must determine.
    #[error(
        "{got} measurement equations cannot determine {needed} nuisance parameters and the robot: measure more"
    )]
    TooFewEquations {
        /// Equations (3 per tracker pose, 1 per sample or contact).
        got: usize,
        /// Nuisance parameters.
        needed: usize,
    },
    /// The nuisance parameters have no start (a placement with too few or coplanar samples).
    #[error("{instrument} {what}: {reason}")]
    Start {
        /// `ballbar` or `probe`.
        instrument: &'static str,
        /// `placement 2`, `plate 1`.
        what: String,
        /// Why.
        reason: String,
    },
    /// The model cannot be evaluated at a sample (no forward kinematics there).
    #[error("{instrument} sample {index}: {reason}")]
    Kinematics {
        /// `ballbar`, `probe` or `tracker`.
        instrument: &'static str,
        /// 0-based index of the sample in its session.
        index: usize,
        /// The kinematics' error.
        reason: String,
    },
    /// The data cannot determine a gauge of the robot that no option fixes.
    #[error("the data do not determine {gauge}: {explanation}")]
    NotDetermined {
        /// `the scale`.
        gauge: String,
        /// What the instrument sees, what it does not, and how to fix it.
        explanation: String,
    },
    /// The tracker poses' general calibration (the start of a mixed fit) failed.
    #[error("tracker poses: {0}")]
    Tracker(Box<GeneralCalibrationError>),
    /// The fitted parameters do not form a valid robot.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// The fit produced a non-finite number.
    #[error("the fit produced a non-finite value")]
    NonFinite,
}

impl InstrumentError {
    pub(super) fn invalid(
        instrument: &'static str,
        what: impl Into<String>,
        reason: impl Into<String>,
    ) -> Self {
        Self::Invalid {
            instrument,
            what: what.into(),
            reason: reason.into(),
        }
    }
}
