//! The calibration experiment of [Dressler2007, Sec. III-A] (Table I, Fig. 5) on a synthetic
//! robot: perturb the nominal robot into a "true" one, measure a campaign on it, split the poses,
//! calibrate both per-chain models, validate them and the true robot (the noise floor), and
//! compare the recovered track directions with the true ones.

use serde::Serialize;

use super::campaign::{Campaign, CampaignOptions, TrueRobotErrors, generate, perturb};
use super::data::Measurement;
use super::frame::TrackerFrame;
use super::per_chain::{
    CalibrationError, CalibrationOptions, ModelCalibration, ParallelDirection, calibrate_both,
};
use super::validation::{Split, Validation, split, validate, validate_robot};
use crate::robot::{ChainModel, Robot};

/// Options of [`run_calibration_experiment`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct CalibrationExperiment {
    /// Errors of the true robot relative to the nominal one. Default
    /// [`TrueRobotErrors::default`] (~0.1° track misalignment, 2e-4 track scale, 0.3 mm lengths,
    /// joints and encoder zeros).
    pub errors: TrueRobotErrors,
    /// Seed of the true robot's errors. Default 1.
    pub errors_seed: u64,
    /// The campaign (poses, layers, noise and its seed). Default [`CampaignOptions::default`]
    /// (the paper's 779 poses on 12 layers, 25 µm noise, seed 1).
    pub campaign: CampaignOptions,
    /// The tracker frame relative to the robot frame. Default: the identity (the nominal robot
    /// is expressed in the tracker frame already, as Table I is).
    pub tracker: TrackerFrame,
    /// Calibration/validation split. Default [`Split::Alternate`] (the paper's every second pose).
    pub split: Split,
    /// The parallel model's common direction. Default [`ParallelDirection::NonparallelMean`].
    pub direction: ParallelDirection,
    /// Options of both calibrations. Default [`CalibrationOptions::default`].
    pub calibration: CalibrationOptions,
}

impl CalibrationExperiment {
    /// The default experiment with one `seed` for the true robot's errors and the measurement
    /// noise (what `gantry-tau reproduce --seed` runs).
    #[must_use]
    pub fn seeded(seed: u64) -> Self {
        Self {
            errors_seed: seed,
            campaign: CampaignOptions {
                seed,
                ..CampaignOptions::default()
            },
            ..Self::default()
        }
    }
}

impl Default for CalibrationExperiment {
    fn default() -> Self {
        Self {
            errors: TrueRobotErrors::default(),
            errors_seed: 1,
            campaign: CampaignOptions::default(),
            tracker: TrackerFrame::default(),
            split: Split::Alternate,
            direction: ParallelDirection::NonparallelMean,
            calibration: CalibrationOptions::default(),
        }
    }
}

/// Everything [`run_calibration_experiment`] computed.
#[derive(Clone, Debug, PartialEq)]
pub struct CalibrationExperimentResult {
    /// The true robot (the nominal one with [`CalibrationExperiment::errors`]).
    pub truth: Robot,
    /// The campaign measured on it (all poses, tracker frame).
    pub campaign: Campaign,
    /// The poses that calibrate.
    pub calibration_data: Vec<Measurement>,
    /// The poses that validate.
    pub validation_data: Vec<Measurement>,
    /// The calibrated parallel model.
    pub parallel: ModelCalibration,
    /// The calibrated non-parallel model.
    pub nonparallel: ModelCalibration,
    /// Validation of the parallel model on [`Self::validation_data`].
    pub parallel_validation: Validation,
    /// The parallel model's own least-squares fit (common direction fitted jointly,
    /// [`ParallelDirection::Fit`]) on the same poses, for comparison with [`Self::parallel`]
    /// when that used another direction rule.
    pub parallel_fit: ModelCalibration,
    /// Validation of [`Self::parallel_fit`].
    pub parallel_fit_validation: Validation,
    /// Validation of the non-parallel model on [`Self::validation_data`].
    pub nonparallel_validation: Validation,
    /// Validation of the true robot itself (its general model): the noise floor.
    pub floor: Validation,
    /// Angle between each recovered (non-parallel) and true track direction, degrees.
    pub direction_error_deg: [f64; 3],
}

/// Runs the calibration experiment on `nominal`: [`perturb`] → [`generate`] (commanded by the
/// nominal non-parallel model) → [`split`] → [`calibrate_both`] (nominal non-parallel model as
/// the initial guess) → [`validate`] both models and [`validate_robot`] the truth → the angle
/// $\arccos(\hat c_i \cdot \hat c_i^{\text{true}})$ per track. Deterministic for given options.
///
/// # Errors
/// [`CalibrationError::Model`] when the errors make an invalid robot,
/// [`CalibrationError::Campaign`] when the campaign cannot be generated, and the errors of
/// [`calibrate_both`] (e.g. too few calibration poses).
pub fn run_calibration_experiment(
    nominal: &Robot,
    options: &CalibrationExperiment,
) -> Result<CalibrationExperimentResult, CalibrationError> {
    let truth = perturb(nominal, &options.errors, options.errors_seed)?;
    let commanded = ChainModel::nonparallel(nominal);
    let campaign = generate(&truth, &commanded, &options.tracker, &options.campaign)?;
    let (calibration_data, validation_data) =
        split(&campaign.measurements.measurements, options.split);
    let (nonparallel, parallel) = calibrate_both(
        &calibration_data,
        &commanded,
        options.direction,
        &options.calibration,
    )?;
    let parallel_validation = validate(&parallel.model, &validation_data);
    let parallel_fit = match options.direction {
        ParallelDirection::Fit => parallel.clone(),
        _ => {
            calibrate_both(
                &calibration_data,
                &commanded,
                ParallelDirection::Fit,
                &options.calibration,
            )?
            .1
        }
    };
    let parallel_fit_validation = validate(&parallel_fit.model, &validation_data);
    let nonparallel_validation = validate(&nonparallel.model, &validation_data);
    let floor = validate_robot(&truth, &validation_data);
    let direction_error_deg =
        direction_errors_deg(&nonparallel.model, &ChainModel::nonparallel(&truth));
    Ok(CalibrationExperimentResult {
        truth,
        campaign,
        calibration_data,
        validation_data,
        parallel,
        nonparallel,
        parallel_validation,
        parallel_fit,
        parallel_fit_validation,
        nonparallel_validation,
        floor,
        direction_error_deg,
    })
}

/// Angle between each track direction of `model` and of `truth`, degrees.
fn direction_errors_deg(model: &ChainModel, truth: &ChainModel) -> [f64; 3] {
    std::array::from_fn(|i| {
        let a = model.chains()[i].c.normalize();
        let b = truth.chains()[i].c.normalize();
        a.dot(&b).clamp(-1.0, 1.0).acos().to_degrees()
    })
}
