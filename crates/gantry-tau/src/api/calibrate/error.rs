//! Why a calibration study has no result.

use thiserror::Error;

use crate::calibration::{CalibrationError, GeneralCalibrationError};
use crate::error::ModelError;

/// Why a calibration study has no result.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum CalibrateError {
    /// An option out of its range (the CLI's usage error).
    #[error("{0}")]
    Usage(String),
    /// An invalid option value or a split that leaves nothing to validate (exit 2).
    #[error("{0}")]
    Invalid(String),
    /// A per-chain calibration, a frame conversion or the noise floor failed.
    #[error(transparent)]
    Calibration(#[from] CalibrationError),
    /// The general model's calibration failed.
    #[error(transparent)]
    General(#[from] GeneralCalibrationError),
    /// The explicit refit of a model could not run (`what` names it).
    #[error("{what}: {source}")]
    Explicit {
        /// `the explicit TCP-residual refit of the <model> model`.
        what: String,
        /// Why.
        source: CalibrationError,
    },
    /// The explicit refit of a model did not converge: no answer.
    #[error("{0}")]
    NotConverged(String),
    /// A calibrated robot is not a valid robot.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// A calibrated robot file does not reload.
    #[error("the calibrated robot file does not reload: {0}")]
    Reload(ModelError),
}

/// Why a priors file (`priors`, TOML) was refused.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum PriorsError {
    /// Not TOML, or a key that is not a prior.
    #[error(transparent)]
    Toml(toml::de::Error),
    /// A σ out of its range.
    #[error(transparent)]
    Invalid(ModelError),
}
