//! Beyond the paper in `reproduce`: the general model calibrated on a robot whose link clusters
//! are not parallelograms, against the non-parallel model, with the noise-free truth known.

use std::fmt::Write;

use anyhow::{Context, Result};
use gantry_tau::ModelKind;
use gantry_tau::calibration::{
    CampaignOptions, ErrorStats, GeneralOptions, Split, TrackerFrame, TrueRobotErrors,
    calibrate_general, generate, perturb, perturb_joints, split_indices, to_csv, validate,
    validate_robot,
};
use gantry_tau::kinematics::{Workspace, chain, general};
use gantry_tau::robot::{ChainModel, Robot};
use gantry_tau_report::write_validation_plots;
use serde_json::{Value, json};

use super::Args;
use crate::output::write_text;

/// What the section ran and found.
pub struct GeneralSection {
    /// Poses calibrating, validating.
    poses: [usize; 2],
    /// Identifiable combinations from the TCP positions.
    rank: usize,
    /// Mean |FK − noise-free TCP| over the validation poses, m: non-parallel, general.
    truth_error: [f64; 2],
    /// Validation against the measurements: non-parallel, general, the true robot.
    validation: [ErrorStats; 3],
}

/// Runs the experiment with `args.seed` on `nominal` (besides the per-cluster errors of the
/// paper's experiment a link-length spread of 0.3 mm and every joint moved by 0.3 mm) and writes
/// its files into `args.out/general`.
pub fn run(nominal: &Robot, args: &Args) -> Result<GeneralSection> {
    let errors = TrueRobotErrors {
        link_length_spread: 0.3e-3,
        ..TrueRobotErrors::default()
    };
    let truth = perturb_joints(
        &perturb(nominal, &errors, args.seed)?,
        0.3e-3,
        args.seed + 1,
    )?;
    let commanded = ChainModel::nonparallel(nominal);
    let tracker = TrackerFrame::paper_like();
    let options = CampaignOptions {
        seed: args.seed,
        ..CampaignOptions::default()
    };
    let campaign = generate(&truth, &commanded, &tracker, &options)?;
    let data = &campaign.measurements.measurements;
    let (ci, vi) = split_indices(data.len(), Split::Alternate);
    let pick = |idx: &[usize]| idx.iter().map(|&k| data[k]).collect::<Vec<_>>();
    let (cal, val) = (pick(&ci), pick(&vi));
    let g = calibrate_general(&cal, nominal, &GeneralOptions::default())?;
    let mut ws = Workspace::default();
    let mut err = [0.0; 2];
    for &k in &vi {
        let q = &data[k].q;
        let x = campaign.true_tcp[k];
        err[0] += (chain::forward(&g.start.model, q)? - x).norm();
        err[1] += (general::forward(&g.robot, q, &mut ws)?.tcp(&g.robot) - x).norm();
    }
    let truth_error = err.map(|e| e / vi.len() as f64);
    let np = validate(&g.start.model, &val);
    let gv = validate_robot(&g.robot, &val);
    let floor = validate_robot(&tracker.transform_robot(&truth)?, &val);
    let dir = args.out.join("general");
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    write_text(
        &dir.join("measurements.csv"),
        &to_csv(&campaign.measurements),
    )?;
    write_text(&dir.join("true_robot.toml"), &truth.to_toml_string())?;
    write_text(
        &dir.join("calibrated_general.toml"),
        &g.robot.to_toml_string(),
    )?;
    write_text(&dir.join("report_general.txt"), &g.table())?;
    write_validation_plots(
        &dir,
        &[(ModelKind::Nonparallel, &np), (ModelKind::General, &gv)],
        &args.plot.options()?,
    )?;
    Ok(GeneralSection {
        poses: [cal.len(), val.len()],
        rank: g.report.identifiability.rank,
        truth_error,
        validation: [np.stats, gv.stats, floor.stats],
    })
}

/// The section of `report.md`.
pub fn markdown(s: &GeneralSection) -> String {
    let mut out = String::new();
    let um = |x: f64| format!("{:.2}", x * 1e6);
    let _ = writeln!(
        out,
        "\n\n## 3. Beyond the paper: calibrating the general model\n\n\
         True robot: as in step 1 with every link's length off by another 0.3 mm and every cart- \
         and plate-side joint by 0.3 mm (per link and axis), so no link cluster is a parallelogram and the plate tilts — no per-chain model can represent it. \
         The general model's 69 parameters (every link length and joint, every track, the \
         tracker frame) are calibrated from the non-parallel calibration ({} poses; {} \
         validate); the TCP positions identify {} combinations of them, named in \
         `general/report_general.txt` (`docs/calibration.md`, 4a).\n\n\
         | model | error against the noise-free truth, µm | validation mean, µm |\n\
         |---|---|---|\n\
         | non-parallel | {} | {} |\n\
         | general | {} ({:.2}×) | {} |\n\
         | true robot (noise floor) | 0 | {} |\n\n\
         ![general model](general/validation_errors.png)",
        s.poses[0],
        s.poses[1],
        s.rank,
        um(s.truth_error[0]),
        um(s.validation[0].mean),
        um(s.truth_error[1]),
        s.truth_error[1] / s.truth_error[0],
        um(s.validation[1].mean),
        um(s.validation[2].mean),
    );
    out
}

/// The section's JSON (`general_calibration`).
pub fn json(s: &GeneralSection) -> Value {
    json!({
        "calibration_poses": s.poses[0],
        "validation_poses": s.poses[1],
        "rank": s.rank,
        "truth_error_nonparallel_mm": s.truth_error[0] * 1e3,
        "truth_error_general_mm": s.truth_error[1] * 1e3,
        "truth_error_ratio": s.truth_error[1] / s.truth_error[0],
        "nonparallel": crate::json::stats_mm(&s.validation[0]),
        "general": crate::json::stats_mm(&s.validation[1]),
        "noise_floor": crate::json::stats_mm(&s.validation[2]),
    })
}
