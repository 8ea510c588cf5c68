//! The options of a per-chain calibration ([`CalibrationOptions`], [`ScaleMode`],
//! [`ParallelDirection`]) and their defaults.

use super::error::CalibrationError;
use super::validate::validate_lm;
use crate::calibration::guard::GuardLimits;
use crate::calibration::lm::LmOptions;
use crate::calibration::robust::OutlierOptions;
use crate::math::Vec3;
use serde::Serialize;

/// Whether the track scale $|c_i|$ is estimated.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ScaleMode {
    /// The track vector is free: direction and scale (default; absorbs encoder scale errors as
    /// Table I's non-unit $c_i$ do).
    #[default]
    Free,
    /// Direction by two angles; the scale stays at the initial (nominal) $|c_i|$.
    Fixed,
}

/// The common track vector of the parallel model.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub enum ParallelDirection {
    /// Fitted jointly with the per-chain parameters (the parallel model's least-squares fit;
    /// default), starting from the mean of the non-parallel fit's $c_i$.
    #[default]
    Fit,
    /// The mean of the non-parallel fit's $c_i$, as the paper used the mean of earlier measured
    /// directions.
    NonparallelMean,
    /// A given $c$ (measurement frame; its norm is the scale).
    Given(Vec3),
}

/// Options of the per-chain calibration.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct CalibrationOptions {
    /// Solver options. Default [`LmOptions::default`] with an initial damping of $10^{-7}$.
    pub lm: LmOptions,
    /// Scale of the track vectors. Default [`ScaleMode::Free`].
    pub scale: ScaleMode,
    /// Register the nominal model rigidly to the data for the initial guess. Default `true`
    /// (needed when the measurement frame differs from the nominal model's frame).
    pub register: bool,
    /// Blunder detection. Default [`OutlierOptions::default`] (reject at 5 robust σ).
    pub outliers: OutlierOptions,
    /// Limits of the identifiability guard. Default [`GuardLimits::default`].
    pub guard: GuardLimits,
    /// Fail with [`CalibrationError::NotIdentifiable`] when a check of the guard fails (default
    /// `true`); with `false` the failures are only listed in
    /// [`CalibrationReport::guard`](crate::calibration::report::CalibrationReport::guard).
    pub enforce_guard: bool,
}

impl Default for CalibrationOptions {
    fn default() -> Self {
        Self {
            // The registered nominal starts within ~mm of the solution: with the usual initial
            // damping of 1e-3 the first steps crawl along the weakly determined directions
            // (6–7 iterations per chain); 1e-7 needs 2–3, with the same minimum.
            lm: LmOptions {
                initial_lambda: 1e-7,
                ..LmOptions::default()
            },
            scale: ScaleMode::Free,
            register: true,
            outliers: OutlierOptions::default(),
            guard: GuardLimits::default(),
            enforce_guard: true,
        }
    }
}

/// Largest [`LmOptions::max_iterations`] of a calibration.
pub const MAX_LM_ITERATIONS: usize = 100_000;

impl CalibrationOptions {
    /// Checks every option ([`LmOptions`], [`OutlierOptions`], [`GuardLimits`]; ranges in
    /// their `validate`).
    ///
    /// # Errors
    /// [`CalibrationError::InvalidOption`] naming the first option out of its range.
    pub fn validate(&self) -> Result<(), CalibrationError> {
        validate_lm(&self.lm, "lm")?;
        self.outliers.validate()?;
        self.guard.validate()
    }
}
