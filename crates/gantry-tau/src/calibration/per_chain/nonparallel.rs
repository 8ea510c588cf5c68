//! The non-parallel calibration ([`calibrate_nonparallel`]) with blunder detection.

use super::ModelCalibration;
use super::chains::{Fitted, MIN_POSES, fit_chains};
use super::error::CalibrationError;
use super::finish::{check_finite, finish, model_of};
use super::options::{CalibrationOptions, ScaleMode};
use super::start::{Start, start};
use super::validate::sqrt_weights;
use crate::calibration::closure_fit::{Poses, Track, basis};
use crate::calibration::data::Measurement;
use crate::calibration::robust::{
    OutlierPolicy, OutlierReport, inliers, limit, outliers, robust_sigma, tcp_residuals,
};
use crate::robot::{Chain, ChainModel, TrackLayout};

/// The non-parallel fit with blunder detection.
pub(super) struct Nonparallel {
    pub(super) start: Start,
    pub(super) poses: Poses,
    pub(super) use_it: Vec<bool>,
    pub(super) fitted: Fitted,
    model: ChainModel,
    pub(super) outliers: OutlierReport,
}

pub(super) fn fit_nonparallel(
    data: &[Measurement],
    s: &[f64],
    nominal: &ChainModel,
    options: &CalibrationOptions,
) -> Result<Nonparallel, CalibrationError> {
    let start = start(data, s, nominal, options);
    let scale = options.scale;
    let track_of = |ch: &Chain| match scale {
        ScaleMode::Free => Track::Free,
        ScaleMode::Fixed => Track::Angles {
            basis: basis(&ch.c),
            scale: ch.c.norm(),
        },
    };
    let o = options.outliers;
    let mut use_it = start.use_it.clone();
    let mut rounds = 0;
    loop {
        rounds += 1;
        let poses = Poses::new(data, &use_it);
        if poses.len() < MIN_POSES {
            return Err(CalibrationError::TooFewMeasurements {
                needed: MIN_POSES,
                got: poses.len(),
            });
        }
        let fitted = fit_chains(&poses, &start.chains, None, track_of, &options.lm);
        check_finite(&fitted)?;
        let model = model_of(TrackLayout::Nonparallel, fitted.chains, nominal)?;
        let (done, report) = if o.policy == OutlierPolicy::Keep {
            (true, OutlierReport::none(o))
        } else {
            let residuals = tcp_residuals(&model, data, s);
            let sigma = robust_sigma(&residuals, o.min_sigma);
            if !sigma.is_finite() {
                return Err(CalibrationError::NoForwardKinematics {
                    failed: residuals.iter().filter(|e| e.is_none()).count(),
                    of: residuals.len(),
                });
            }
            let (limit_m, systematic) = limit(&residuals, sigma, &o);
            let found = outliers(&residuals, sigma, limit_m);
            let next = inliers(data.len(), &found);
            let usable = next.iter().filter(|u| **u).count() >= MIN_POSES;
            let done = o.policy == OutlierPolicy::Report
                || next == use_it
                || rounds >= o.max_rounds.max(1)
                || !usable;
            if !done {
                use_it = next;
            }
            let report = OutlierReport {
                options: o,
                robust_sigma_m: Some(sigma),
                limit_m: Some(limit_m),
                systematic,
                rounds,
                outliers: found,
            };
            (done, report)
        };
        if done {
            return Ok(Nonparallel {
                start,
                poses,
                use_it,
                fitted,
                model,
                outliers: report,
            });
        }
    }
}

/// Calibrates the non-parallel model [Dressler2007, eq. (3)] per chain by closure residuals.
///
/// `nominal` (e.g. [`ChainModel::nonparallel`] of the nominal robot, robot frame) supplies the
/// initial guess, strokes, masses and assembly mode. The result is in the measurement frame.
/// Blunders are handled by [`CalibrationOptions::outliers`]; a fit that does not converge is
/// reported in [`ChainReport::termination`](crate::calibration::report::ChainReport::termination).
///
/// # Errors
/// [`CalibrationError::InvalidOption`] for an option out of its range
/// ([`CalibrationOptions::validate`]); [`CalibrationError::TooFewMeasurements`] (fewer than 8),
/// [`CalibrationError::InvalidMeasurement`], [`CalibrationError::Model`] when the fitted values
/// are not a valid model, [`CalibrationError::NotIdentifiable`] when the guard fails.
pub fn calibrate_nonparallel(
    data: &[Measurement],
    nominal: &ChainModel,
    options: &CalibrationOptions,
) -> Result<ModelCalibration, CalibrationError> {
    options.validate()?;
    let s = sqrt_weights(data, MIN_POSES)?;
    let np = fit_nonparallel(data, &s, nominal, options)?;
    finish_nonparallel(data, nominal, np, options)
}

/// The report of the non-parallel fit `np`, with the guard's verdict.
pub(super) fn finish_nonparallel(
    data: &[Measurement],
    nominal: &ChainModel,
    np: Nonparallel,
    options: &CalibrationOptions,
) -> Result<ModelCalibration, CalibrationError> {
    let words = match options.scale {
        ScaleMode::Free => "per chain L, a and the track vector c (direction and scale)",
        ScaleMode::Fixed => {
            "per chain L, a, direction by two angles, scale fixed at the nominal |c|"
        }
    };
    finish(
        TrackLayout::Nonparallel,
        words.to_owned(),
        data,
        &np.use_it,
        nominal,
        &np.start,
        np.fitted,
        np.model,
        np.outliers,
        1.0,
        options,
    )
}
