//! The noise floor of the validation error, by Monte Carlo.
//!
//! What mean validation error can a calibration reach with tracker noise σ on *these* poses?
//! Take a model inside the non-parallel family (e.g. the calibrated one) as the truth, simulate
//! the measurements of the same calibration and validation poses with isotropic noise σ,
//! calibrate, validate against the noisy validation poses, and average over trials. The truth's
//! own error on the noisy poses is the floor of any model; its expectation is
//! [`noise_floor_mean`] $= 2\sigma\sqrt{2/\pi}$.

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use rand_distr::StandardNormal;
use serde::Serialize;

use super::data::Measurement;
use super::per_chain::{CalibrationError, CalibrationOptions, calibrate_nonparallel};
use super::validation::{ErrorStats, noise_floor_mean, validate};
use crate::kinematics::chain;
use crate::math::Vec3;
use crate::robot::ChainModel;

/// Options of [`monte_carlo`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct FloorOptions {
    /// Isotropic noise σ, m. Default 25 µm.
    pub sigma: f64,
    /// Trials. Default 20.
    pub trials: usize,
    /// Seed. Default 1.
    pub seed: u64,
}

impl Default for FloorOptions {
    fn default() -> Self {
        Self {
            sigma: 25e-6,
            trials: 20,
            seed: 1,
        }
    }
}

/// Trial-averaged validation statistics, m.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct FloorStats {
    /// Mean of the per-trial mean errors.
    pub mean: f64,
    /// Mean of the per-trial medians.
    pub median: f64,
    /// Mean of the per-trial 95th percentiles.
    pub p95: f64,
    /// Mean of the per-trial maxima.
    pub max: f64,
}

/// The Monte Carlo noise floor.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct NoiseFloor {
    /// The options used.
    pub options: FloorOptions,
    /// The non-parallel model calibrated on simulated noisy data, validated on noisy poses.
    pub calibrated: FloorStats,
    /// The truth itself on the noisy validation poses.
    pub truth: FloorStats,
    /// $2\sigma\sqrt{2/\pi}$, m.
    pub analytic_mean: f64,
}

fn simulate(truth: &ChainModel, q: &[Vec3], sigma: f64, rng: &mut StdRng) -> Vec<Measurement> {
    q.iter()
        .filter_map(|q| chain::forward(truth, q).ok().map(|x| (q, x)))
        .map(|(q, x)| {
            let n = Vec3::from_fn(|_, _| rng.sample::<f64, _>(StandardNormal)) * sigma;
            Measurement::new(*q, x + n)
        })
        .collect()
}

/// The noise floor for calibrating on the cart positions `calibration_q` and validating on
/// `validation_q`, with `truth` (measurement frame, non-parallel family) and the `nominal` model
/// as the initial guess. Seeded and reproducible (independent of the number of threads: the
/// trials run in parallel with rayon, trial $k$ seeded with `seed + k`).
///
/// # Errors
/// [`CalibrationError`] from the calibrations (e.g. too few poses).
pub fn monte_carlo(
    truth: &ChainModel,
    nominal: &ChainModel,
    calibration_q: &[Vec3],
    validation_q: &[Vec3],
    options: &FloorOptions,
    calibration: &CalibrationOptions,
) -> Result<NoiseFloor, CalibrationError> {
    use rayon::prelude::*;
    let trials = options.trials.max(1);
    // Trials run in parallel; trial k draws from its own seeded stream, so the result does not
    // depend on the number of threads.
    let per_trial: Vec<(ErrorStats, ErrorStats)> = (0..trials)
        .into_par_iter()
        .map(|k| {
            let mut rng = StdRng::seed_from_u64(options.seed.wrapping_add(k as u64));
            let c = simulate(truth, calibration_q, options.sigma, &mut rng);
            let v = simulate(truth, validation_q, options.sigma, &mut rng);
            let fit = calibrate_nonparallel(&c, nominal, calibration)?;
            Ok((validate(&fit.model, &v).stats, validate(truth, &v).stats))
        })
        .collect::<Result<_, CalibrationError>>()?;
    let (mut cal, mut tru) = (FloorStats::default(), FloorStats::default());
    let add = |acc: &mut FloorStats, s: &ErrorStats| {
        acc.mean += s.mean / trials as f64;
        acc.median += s.median / trials as f64;
        acc.p95 += s.p95 / trials as f64;
        acc.max += s.max / trials as f64;
    };
    for (c, t) in &per_trial {
        add(&mut cal, c);
        add(&mut tru, t);
    }
    Ok(NoiseFloor {
        options: *options,
        calibrated: cal,
        truth: tru,
        analytic_mean: noise_floor_mean(options.sigma),
    })
}
