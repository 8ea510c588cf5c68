//! Step 1 of `reproduce`: the calibration experiment of Sec. III-A (Table I, Fig. 5).

use std::path::Path;

use anyhow::{Context, Result};
use gantry_tau::calibration::{
    CalibrationOptions, CampaignOptions, ModelCalibration, ParallelDirection, TrackerFrame,
    TrueRobotErrors, Validation, calibrate_both, generate, perturb, split, to_csv, validate,
    validate_robot, validation::Split,
};
use gantry_tau::robot::{ChainModel, Robot};
use indicatif::ProgressBar;

use crate::cmd::calibrate::write_validation_plots;

/// The results of the calibration experiment.
pub struct TableOne {
    /// The nominal robot.
    pub nominal: Robot,
    /// Poses measured / used for calibration / for validation.
    pub poses: [usize; 3],
    /// Measurement noise σ, m.
    pub sigma: f64,
    /// The calibrated parallel model.
    pub parallel: ModelCalibration,
    /// The calibrated non-parallel model.
    pub nonparallel: ModelCalibration,
    /// Validation of the parallel model.
    pub parallel_validation: Validation,
    /// Validation of the non-parallel model.
    pub nonparallel_validation: Validation,
    /// Validation of the true robot itself (the noise floor).
    pub floor: Validation,
    /// Angle between each recovered and true track direction, degrees.
    pub direction_error_deg: [f64; 3],
}

/// Runs the campaign on a perturbed copy of `nominal`, calibrates both models on every second
/// pose, validates on the others, writes the data, robot files and Fig. 5 into `out`.
pub fn table_one(nominal: &Robot, seed: u64, out: &Path, bar: &ProgressBar) -> Result<TableOne> {
    // The nominal robot is already expressed in the tracker frame (Table I is), so the tracker
    // adds no further transform; the true robot differs by ~0.1° track errors, 0.3 mm lengths,
    // joint offsets and encoder zeros, and 2e-4 track scales.
    let truth = perturb(nominal, &TrueRobotErrors::default(), seed)?;
    let commanded = ChainModel::nonparallel(nominal);
    let options = CampaignOptions {
        seed,
        ..CampaignOptions::default()
    };
    let campaign = generate(&truth, &commanded, &TrackerFrame::default(), &options)?;
    bar.inc(1);
    let data = &campaign.measurements.measurements;
    let (calib, valid) = split(data, Split::Alternate);
    let (nonparallel, parallel) = calibrate_both(
        &calib,
        &commanded,
        ParallelDirection::NonparallelMean,
        &CalibrationOptions::default(),
    )?;
    let parallel_validation = validate(&parallel.model, &valid);
    let nonparallel_validation = validate(&nonparallel.model, &valid);
    let floor = validate_robot(&truth, &valid);
    let true_chains = ChainModel::nonparallel(&truth);
    let direction_error_deg = std::array::from_fn(|i| {
        let a = nonparallel.model.chains()[i].direction.normalize();
        let b = true_chains.chains()[i].direction.normalize();
        a.dot(&b).clamp(-1.0, 1.0).acos().to_degrees()
    });
    bar.inc(1);

    let dir = out.join("calibration");
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    write(
        &dir.join("measurements.csv"),
        &to_csv(&campaign.measurements),
    )?;
    write(&dir.join("true_robot.toml"), &truth.to_toml_string())?;
    for (name, m) in [("parallel", &parallel), ("nonparallel", &nonparallel)] {
        let robot = m.model.to_robot(nominal, &format!("calibrated-{name}"))?;
        write(
            &dir.join(format!("calibrated_{name}.toml")),
            &robot.to_toml_string(),
        )?;
        write(&dir.join(format!("report_{name}.txt")), &m.report.table())?;
    }
    write_validation_plots(
        &dir,
        &[
            ("parallel model".to_owned(), &parallel_validation),
            ("non-parallel model".to_owned(), &nonparallel_validation),
        ],
    )?;
    bar.inc(1);
    Ok(TableOne {
        nominal: nominal.clone(),
        poses: [data.len(), calib.len(), valid.len()],
        sigma: options.noise.sigma,
        parallel,
        nonparallel,
        parallel_validation,
        nonparallel_validation,
        floor,
        direction_error_deg,
    })
}

/// Writes `text` to `path`.
pub fn write(path: &Path, text: &str) -> Result<()> {
    std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))
}
