//! Why a calibration could not be run or cannot be trusted ([`CalibrationError`]).

use crate::calibration::campaign::CampaignError;
use crate::calibration::guard::GuardFailure;
use crate::error::{KinematicsError, ModelError};
use thiserror::Error;

/// Why a calibration could not be run or cannot be trusted.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum CalibrationError {
    /// Not enough measurements for the number of parameters.
    #[error("{got} measurements, at least {needed} needed")]
    TooFewMeasurements {
        /// Minimum.
        needed: usize,
        /// Given (after outliers are removed).
        got: usize,
    },
    /// A measurement has a non-finite value (cart positions, TCP or orientation), an
    /// orientation component beyond ±[`crate::calibration::data::MAX_COORDINATE`] rad, or a weight
    /// that is not finite and > 0.
    #[error(
        "measurement {} has a non-finite value (q, x,y,z or rx,ry,rz), an orientation beyond \
         ±1e6 rad or a weight that is not finite and > 0",
        .index + 1
    )]
    InvalidMeasurement {
        /// 0-based index into the measurements (the message counts from 1).
        index: usize,
    },
    /// The fitted parameters do not form a valid model (e.g. a diverged fit).
    #[error("the fitted parameters are not a valid model: {0}")]
    Model(#[from] ModelError),
    /// The nominal model cannot be registered to the data (fewer than 3 poses where its forward
    /// kinematics has a solution).
    #[error("cannot register the nominal model to the data")]
    Registration,
    /// The synthetic campaign of an experiment could not be generated.
    #[error("the campaign could not be generated: {0}")]
    Campaign(#[from] CampaignError),
    /// The result failed a check of the identifiability guard (the first failure; all are in
    /// the report when the guard is not enforced).
    #[error(transparent)]
    NotIdentifiable(Box<GuardFailure>),
    /// The solver's cost is not finite (extreme values in the data).
    #[error("the fit cannot be evaluated on these measurements (non-finite cost)")]
    NonFinite,
    /// The fitted model has no forward kinematics at more than half of the poses, so no
    /// robust σ of the residuals exists (a blunder so large that it pulls the whole fit, e.g.
    /// a cart position read as 0).
    #[error(
        "the fitted model has no forward kinematics at {failed} of {of} measurements: a blunder \
         too large for the fit pulls it (check the rows the report lists)"
    )]
    NoForwardKinematics {
        /// Measurements without forward kinematics at the fitted model.
        failed: usize,
        /// Measurements in the fit.
        of: usize,
    },
    /// An option is outside its range.
    #[error("option `{option}` {reason}")]
    InvalidOption {
        /// The option's path, e.g. `outliers.min_sigma_m` or `position_sigma_m`.
        option: String,
        /// Its range and the value given.
        reason: String,
    },
    /// The forward kinematics of the initial model has no solution at a measurement (an
    /// explicit fit cannot start; leave that pose out, e.g. as the blunder the closure fit
    /// found).
    #[error("the initial model has no forward kinematics at measurement {}: {source}", .index + 1)]
    Start {
        /// 0-based index into the measurements (the message counts from 1).
        index: usize,
        /// Why.
        #[source]
        source: KinematicsError,
    },
}

impl CalibrationError {
    /// [`CalibrationError::InvalidOption`] unless `value` is in `range` (NaN never is).
    ///
    /// # Errors
    /// [`CalibrationError::InvalidOption`] naming `option`, its range and `value`.
    pub(crate) fn check_range(
        option: &str,
        value: f64,
        range: std::ops::RangeInclusive<f64>,
    ) -> Result<(), Self> {
        if range.contains(&value) {
            Ok(())
        } else {
            Err(Self::InvalidOption {
                option: option.to_owned(),
                reason: format!(
                    "must be in [{:e}, {:e}] (got {value:e})",
                    range.start(),
                    range.end()
                ),
            })
        }
    }

    /// [`CalibrationError::InvalidOption`] for a validation error of an option struct (e.g.
    /// [`crate::calibration::PriorSigmas::validate`]'s [`ModelError::Invalid`]).
    pub(crate) fn option(e: ModelError) -> Self {
        match e {
            ModelError::Invalid { field, reason } => Self::InvalidOption {
                option: field,
                reason,
            },
            other => Self::Model(other),
        }
    }
}
