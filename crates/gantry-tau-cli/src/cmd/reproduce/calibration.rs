//! Step 1 of `reproduce`: the calibration experiment of Sec. III-A (Table I, Fig. 5), run by the
//! library, with the general model calibrated on the same poses beside the paper's two; here
//! its files and figures are written.

use anyhow::{Context, Result};
use gantry_tau::ModelKind;
use gantry_tau::calibration::{
    CalibrationExperiment, CalibrationExperimentResult, GeneralCalibration, GeneralOptions,
    Validation, calibrate_general, run_calibration_experiment, to_csv, validate_robot,
};
use gantry_tau::robot::Robot;
use gantry_tau_report::{mid_stroke_state, write_robot_drawing, write_validation_plots};
use indicatif::ProgressBar;

use super::Args;
use crate::output::write_text;

/// File stem (in `calibration/`) of the drawing of the nominal robot at mid-stroke.
pub const ROBOT_DRAWING: &str = "robot";

/// The calibration experiment: what ran and what it found.
pub struct TableOne {
    /// The nominal robot.
    pub nominal: Robot,
    /// The options of the experiment.
    pub options: CalibrationExperiment,
    /// Its results.
    pub result: CalibrationExperimentResult,
    /// The general model calibrated on the same poses (beyond the paper; its per-chain
    /// reduction extends Table I, its validation Fig. 5).
    pub general: GeneralCalibration,
    /// The general model's validation.
    pub general_validation: Validation,
}

impl TableOne {
    /// Poses measured / used for calibration / for validation.
    pub fn poses(&self) -> [usize; 3] {
        let r = &self.result;
        [
            r.campaign.measurements.measurements.len(),
            r.calibration_data.len(),
            r.validation_data.len(),
        ]
    }
}

/// Runs the experiment with `args.seed` on `nominal` and writes the data, robot files, reports,
/// Fig. 5 and the drawing of the nominal robot into `args.out/calibration`.
pub fn table_one(nominal: &Robot, args: &Args, bar: &ProgressBar) -> Result<TableOne> {
    let out = args.out.as_path();
    let plot = args.plot.options()?;
    let options = CalibrationExperiment::seeded(args.seed);
    let result = run_calibration_experiment(nominal, &options)?;
    let general = calibrate_general(
        &result.calibration_data,
        nominal,
        &GeneralOptions::default(),
    )
    .context("the general model on the poses of Table I")?;
    let general_validation = validate_robot(&general.robot, &result.validation_data);
    bar.inc(2);

    let dir = out.join("calibration");
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    write_text(
        &dir.join("measurements.csv"),
        &to_csv(&result.campaign.measurements),
    )?;
    write_text(&dir.join("true_robot.toml"), &result.truth.to_toml_string())?;
    for (name, m) in [
        ("parallel", &result.parallel),
        ("nonparallel", &result.nonparallel),
    ] {
        let robot = m.model.to_robot(nominal, &format!("calibrated-{name}"))?;
        write_text(
            &dir.join(format!("calibrated_{name}.toml")),
            &robot.to_toml_string(),
        )?;
        write_text(&dir.join(format!("report_{name}.txt")), &m.report.table())?;
    }
    write_text(
        &dir.join("calibrated_general.toml"),
        &general.robot.to_toml_string(),
    )?;
    write_text(&dir.join("report_general.txt"), &general.table())?;
    write_validation_plots(
        &dir,
        &[
            (ModelKind::Parallel, &result.parallel_validation),
            (ModelKind::Nonparallel, &result.nonparallel_validation),
            (ModelKind::General, &general_validation),
        ],
        &plot,
    )?;
    let state = mid_stroke_state(nominal).context("the nominal robot at mid-stroke")?;
    write_robot_drawing(
        nominal,
        &state,
        Some(&options.tracker),
        &dir.join(ROBOT_DRAWING),
        &plot,
    )?;
    bar.inc(1);
    Ok(TableOne {
        nominal: nominal.clone(),
        options,
        result,
        general,
        general_validation,
    })
}
