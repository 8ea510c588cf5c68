//! `simulate --model-robot calibrated` (the default): the controller model `reproduce` uses,
//! the non-parallel model calibrated on a synthetic measurement campaign of the plant.

use anyhow::{Context, Result};
use gantry_tau::calibration::{
    CalibrationOptions, CampaignOptions, TrackerFrame, calibrate_nonparallel, generate, split,
    validation::Split,
};
use gantry_tau::robot::{ChainModel, Robot};

/// The `--model-robot` value that selects the calibrated model.
pub const CALIBRATED: &str = "calibrated";

/// Seed of the campaign: `reproduce`'s (its default `--seed 1`, plus 1 for the control step).
const SEED: u64 = 2;

/// The non-parallel model of `plant` calibrated as `reproduce` does (default campaign, seed 2,
/// alternate rows for calibration), as a robot named `calibrated-on-plant`.
pub fn calibrated(plant: &Robot) -> Result<Robot> {
    let nominal = ChainModel::nonparallel(plant);
    let options = CampaignOptions {
        seed: SEED,
        ..CampaignOptions::default()
    };
    let campaign = generate(plant, &nominal, &TrackerFrame::default(), &options)
        .context("measurement campaign of the plant")?;
    let (calib, _) = split(&campaign.measurements.measurements, Split::Alternate);
    let fit = calibrate_nonparallel(&calib, &nominal, &CalibrationOptions::default())
        .context("calibrating the controller model")?;
    Ok(fit.model.to_robot(plant, "calibrated-on-plant")?)
}
