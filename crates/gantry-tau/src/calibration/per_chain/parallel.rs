//! The parallel calibration ([`calibrate_parallel`], [`calibrate_both`]) from a non-parallel fit.

use super::ModelCalibration;
use super::chains::{Fitted, MIN_POSES, fit_chains};
use super::error::CalibrationError;
use super::finish::{check_finite, finish, model_of};
use super::joint::{combined_start, fit_joint_n};
use super::nonparallel::{Nonparallel, finish_nonparallel, fit_nonparallel};
use super::options::{CalibrationOptions, ParallelDirection, ScaleMode};
use super::validate::sqrt_weights;
use crate::calibration::closure_fit::{Track, basis};
use crate::calibration::data::Measurement;
use crate::error::ModelError;
use crate::math::Vec3;
use crate::robot::{ChainModel, TrackLayout};

/// The parallel model on the poses and from the start of a non-parallel fit.
fn fit_parallel(
    data: &[Measurement],
    nominal: &ChainModel,
    np: &Nonparallel,
    direction: ParallelDirection,
    options: &CalibrationOptions,
) -> Result<ModelCalibration, CalibrationError> {
    let mean = np.fitted.chains.iter().map(|c| c.c).sum::<Vec3>() / 3.0;
    let poses = &np.poses;
    // The non-parallel fit's chains start the parallel one: closer than the registered nominal.
    let begin = &np.fitted.chains;
    let near = &np.fitted.references;
    let (fitted, words) = match direction {
        ParallelDirection::Fit => {
            let (fitted, words) = match options.scale {
                ScaleMode::Free => (
                    {
                        let (begin, c0) = combined_start(&np.fitted)
                            .filter(|(ch, c)| {
                                c.iter().all(|v| v.is_finite())
                                    && ch.iter().all(|ch| ch.length.is_finite())
                            })
                            .unwrap_or((*begin, mean));
                        fit_joint_n::<15>(poses, &begin, c0, near, Track::Free, &options.lm)
                    },
                    "per chain L, a; the common track vector c (direction and scale) fitted jointly",
                ),
                ScaleMode::Fixed => (
                    fit_joint_n::<14>(
                        poses,
                        begin,
                        mean,
                        near,
                        Track::Angles {
                            basis: basis(&mean),
                            scale: mean.norm(),
                        },
                        &options.lm,
                    ),
                    "per chain L, a; the common direction fitted jointly (two angles), scale fixed",
                ),
            };
            (fitted, words.to_owned())
        }
        ParallelDirection::NonparallelMean | ParallelDirection::Given(_) => {
            let (c, rule) = match direction {
                ParallelDirection::Given(c) => (c, "given"),
                _ => (mean, "the mean of the non-parallel fit"),
            };
            let fitted = fit_chains(poses, begin, Some(near), |_| Track::Given(c), &options.lm);
            let words = format!(
                "per chain L, a; common c = ({:.6}, {:.6}, {:.6}), {rule}",
                c.x, c.y, c.z
            );
            (fitted, words)
        }
    };
    check_finite(&fitted)?;
    let model = model_of(TrackLayout::Parallel, fitted.chains, nominal)?;
    let total = |f: &Fitted| f.reports.iter().map(|r| r.cost).sum::<f64>();
    let noise_ratio = (total(&np.fitted) / total(&fitted)).sqrt().min(1.0);
    finish(
        TrackLayout::Parallel,
        words,
        data,
        &np.use_it,
        nominal,
        &np.start,
        fitted,
        model,
        np.outliers.clone(),
        if noise_ratio.is_finite() {
            noise_ratio
        } else {
            1.0
        },
        options,
    )
}

fn check_direction(direction: ParallelDirection) -> Result<(), CalibrationError> {
    if let ParallelDirection::Given(c) = direction
        && !(c.iter().all(|v| v.is_finite()) && c.norm() > 1e-9 && c.norm() < 1e6)
    {
        return Err(ModelError::Invalid {
            field: "parallel direction".into(),
            reason: "must be finite, non-zero and below 1e6".into(),
        }
        .into());
    }
    Ok(())
}

/// Calibrates the parallel model [Dressler2007, eqs. (1)–(2)]: per chain $L_i, a_i$ with the
/// common track vector chosen by `direction`. Blunders are found with a non-parallel fit (see
/// [`crate::calibration::robust`]), whose mean direction also starts [`ParallelDirection::Fit`].
///
/// # Errors
/// As [`calibrate_nonparallel`](super::calibrate_nonparallel); [`CalibrationError::Model`] for a
/// given direction that is zero or not finite.
pub fn calibrate_parallel(
    data: &[Measurement],
    nominal: &ChainModel,
    direction: ParallelDirection,
    options: &CalibrationOptions,
) -> Result<ModelCalibration, CalibrationError> {
    check_direction(direction)?;
    options.validate()?;
    let s = sqrt_weights(data, MIN_POSES)?;
    let np = fit_nonparallel(data, &s, nominal, options)?;
    fit_parallel(data, nominal, &np, direction, options)
}

/// Calibrates both models on the same poses: first the non-parallel (with blunder detection),
/// then the parallel with the common direction of `direction`. Returns `(nonparallel, parallel)`.
///
/// # Errors
/// As [`calibrate_nonparallel`](super::calibrate_nonparallel) and [`calibrate_parallel`].
pub fn calibrate_both(
    data: &[Measurement],
    nominal: &ChainModel,
    direction: ParallelDirection,
    options: &CalibrationOptions,
) -> Result<(ModelCalibration, ModelCalibration), CalibrationError> {
    check_direction(direction)?;
    options.validate()?;
    let s = sqrt_weights(data, MIN_POSES)?;
    let np = fit_nonparallel(data, &s, nominal, options)?;
    let parallel = fit_parallel(data, nominal, &np, direction, options);
    // The non-parallel model is judged first: its guard failure is the more telling one.
    let nonparallel = finish_nonparallel(data, nominal, np, options)?;
    Ok((nonparallel, parallel?))
}
