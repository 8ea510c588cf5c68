//! Beyond the paper in `reproduce`: the general model calibrated on a robot whose link clusters
//! are not parallelograms, against the non-parallel model, with the noise-free truth known.
//!
//! Re-implements part of what `api::campaign` and `api::calibrate` (`--model general`) do;
//! switch to them once they exist.

use serde::Serialize;

use super::{ReproduceError, push, step};
use crate::api::OutputFile;
use crate::calibration::{
    CampaignOptions, ErrorStats, GeneralOptions, Split, TrackerFrame, TrueRobotErrors, Validation,
    calibrate_general, generate, perturb, perturb_joints, split_indices, to_csv, validate,
    validate_robot,
};
use crate::kinematics::{Workspace, chain, general};
use crate::robot::{ChainModel, Robot};

/// The directory (in the report directory) of this section's files.
pub const DIR: &str = "general";

/// What the section ran and found (`general_calibration` of the JSON).
#[derive(Debug, Clone, Serialize)]
pub struct GeneralSection {
    /// Poses calibrating.
    pub calibration_poses: usize,
    /// Poses validating.
    pub validation_poses: usize,
    /// Identifiable combinations from the TCP positions.
    pub rank: usize,
    /// Mean |FK − noise-free TCP| over the validation poses of the non-parallel model, m (mm in
    /// the JSON).
    #[serde(
        rename = "truth_error_nonparallel_mm",
        serialize_with = "crate::api::units::mm"
    )]
    pub truth_error_nonparallel: f64,
    /// The same of the general model, m (mm in the JSON).
    #[serde(
        rename = "truth_error_general_mm",
        serialize_with = "crate::api::units::mm"
    )]
    pub truth_error_general: f64,
    /// The general model's error against the truth over the non-parallel model's.
    pub truth_error_ratio: f64,
    /// Validation against the measurements of the non-parallel model.
    #[serde(serialize_with = "crate::api::calibrate::stats_mm")]
    pub nonparallel: ErrorStats,
    /// Of the general model.
    #[serde(serialize_with = "crate::api::calibrate::stats_mm")]
    pub general: ErrorStats,
    /// Of the true robot (the noise floor).
    #[serde(serialize_with = "crate::api::calibrate::stats_mm")]
    pub noise_floor: ErrorStats,
    /// The non-parallel model's validation (its figure).
    #[serde(skip)]
    pub nonparallel_validation: Validation,
    /// The general model's validation (its figure).
    #[serde(skip)]
    pub general_validation: Validation,
}

/// Runs the experiment with `seed` on `nominal` (besides the per-cluster errors of the paper's
/// experiment a link-length spread of 0.3 mm and every joint moved by 0.3 mm); its files go
/// into `files` under [`DIR`].
///
/// # Errors
/// The perturbation's, the campaign's, the calibration's or a forward kinematics'.
pub fn run(
    nominal: &Robot,
    seed: u64,
    files: &mut Vec<OutputFile>,
) -> Result<GeneralSection, ReproduceError> {
    let errors = TrueRobotErrors {
        link_length_spread: 0.3e-3,
        ..TrueRobotErrors::default()
    };
    let perturbed = step(perturb(nominal, &errors, seed), None)?;
    let truth = step(perturb_joints(&perturbed, 0.3e-3, seed + 1), None)?;
    let commanded = ChainModel::nonparallel(nominal);
    let tracker = TrackerFrame::paper_like();
    let options = CampaignOptions {
        seed,
        ..CampaignOptions::default()
    };
    let campaign = step(generate(&truth, &commanded, &tracker, &options), None)?;
    let data = &campaign.measurements.measurements;
    let (ci, vi) = split_indices(data.len(), Split::Alternate);
    let pick = |idx: &[usize]| idx.iter().map(|&k| data[k]).collect::<Vec<_>>();
    let (cal, val) = (pick(&ci), pick(&vi));
    let g = step(
        calibrate_general(&cal, nominal, &GeneralOptions::default()),
        None,
    )?;
    let mut ws = Workspace::default();
    let mut err = [0.0; 2];
    for &k in &vi {
        let q = &data[k].q;
        let x = campaign.true_tcp[k];
        err[0] += (step(chain::forward(&g.start.model, q), None)? - x).norm();
        let state = step(general::forward(&g.robot, q, &mut ws), None)?;
        err[1] += (state.tcp(&g.robot) - x).norm();
    }
    let truth_error = err.map(|e| e / vi.len() as f64);
    let np = validate(&g.start.model, &val);
    let gv = validate_robot(&g.robot, &val);
    let floor = validate_robot(&step(tracker.transform_robot(&truth), None)?, &val);
    push(
        files,
        format!("{DIR}/measurements.csv"),
        to_csv(&campaign.measurements),
    );
    push(
        files,
        format!("{DIR}/true_robot.toml"),
        truth.to_toml_string(),
    );
    push(
        files,
        format!("{DIR}/calibrated_general.toml"),
        g.robot.to_toml_string(),
    );
    push(files, format!("{DIR}/report_general.txt"), g.table());
    Ok(GeneralSection {
        calibration_poses: cal.len(),
        validation_poses: val.len(),
        rank: g.report.identifiability.rank,
        truth_error_nonparallel: truth_error[0],
        truth_error_general: truth_error[1],
        truth_error_ratio: truth_error[1] / truth_error[0],
        nonparallel: np.stats,
        general: gv.stats,
        noise_floor: floor.stats,
        nonparallel_validation: np,
        general_validation: gv,
    })
}
