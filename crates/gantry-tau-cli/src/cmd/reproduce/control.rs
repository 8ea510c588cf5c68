//! Steps 2–3 of `reproduce`: calibration on the Sec. II-D test robot and the helix experiment
//! of Sec. III-B with the paper's, the non-parallel and the general-model feedforward.

use anyhow::{Context, Result};
use gantry_tau::calibration::{
    CalibrationOptions, CampaignOptions, TrackerFrame, Validation, calibrate_nonparallel, generate,
    split, validate, validation::Split,
};
use gantry_tau::math::Vec3;
use gantry_tau::robot::{ChainModel, Robot};
use gantry_tau::simulation::{
    FeedforwardModel, ReferenceModel, SimulationConfig, Summary, TrajectorySpec, simulate,
};
use gantry_tau_report::{control_figures, write_figure_with};
use indicatif::ProgressBar;

use super::Args;
use crate::output::{write_log_csv, write_text};

/// Initial cart offset of the experiments (state minus reference), m: the paper's start-up
/// oscillations come from such a mismatch.
const INITIAL_OFFSET: [f64; 3] = [1e-3, -1e-3, 0.5e-3];

/// One simulated experiment.
pub struct Run {
    /// What the controller used.
    pub description: String,
    /// Whether the initial state matched the reference.
    pub matched_start: bool,
    /// The summary after settling, or why the run stopped.
    pub outcome: Result<Summary, String>,
}

/// The results of the control experiments.
pub struct Control {
    /// The plant.
    pub plant: Robot,
    /// Its validation on the plant's measurements.
    pub calibration_validation: Validation,
    /// The runs, the paper's first.
    pub runs: Vec<Run>,
    /// Largest plate tilt along the reference, degrees.
    pub max_tilt_deg: f64,
    /// Control rate of the runs (one log sample per control period), Hz.
    pub control_rate: f64,
}

/// Runs the experiments on `plant` (seed, duration, report directory and log decimation from
/// `args`) and writes logs and Figs. 7–8 into `out/control`.
pub fn experiments(plant: &Robot, args: &Args, bar: &ProgressBar) -> Result<Control> {
    let (seed, duration, out) = (args.seed, args.duration, args.out.as_path());
    // As the paper did: calibrate the non-parallel model on measurements of the plant.
    let nominal = ChainModel::nonparallel(plant);
    let options = CampaignOptions {
        seed: seed + 1,
        ..CampaignOptions::default()
    };
    let campaign = generate(plant, &nominal, &TrackerFrame::default(), &options)?;
    let (calib, valid) = split(&campaign.measurements.measurements, Split::Alternate);
    let calibrated = calibrate_nonparallel(&calib, &nominal, &CalibrationOptions::default())?;
    let calibration_validation = validate(&calibrated.model, &valid);
    let model = calibrated.model;
    bar.inc(1);

    let dir = out.join("control");
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    write_text(&dir.join("plant.toml"), &plant.to_toml_string())?;
    let calibrated_robot = model.to_robot(plant, "calibrated-on-plant")?;
    write_text(
        &dir.join("controller_model.toml"),
        &calibrated_robot.to_toml_string(),
    )?;

    let offset = Vec3::from(INITIAL_OFFSET);
    let base = |feedforward: FeedforwardModel, reference: ReferenceModel, matched: bool| {
        let mut c = SimulationConfig::with_model(&model);
        c.plant = plant.clone();
        c.feedforward = feedforward;
        c.reference = reference;
        if let TrajectorySpec::Helix(h) = &mut c.trajectory {
            h.duration = duration;
        }
        if !matched {
            c.run.initial_offset = offset;
        }
        c
    };
    let chain_ref = ReferenceModel::Chain(model.clone());
    let cases = [
        (
            "paper",
            "paper's model (11)–(14) of the calibrated non-parallel model",
            base(
                FeedforwardModel::Paper(model.clone()),
                chain_ref.clone(),
                false,
            ),
            false,
        ),
        (
            "paper_printed",
            "paper's model with G as printed in eq. (11) (errata T1/T2)",
            base(
                FeedforwardModel::PaperPrinted(model.clone()),
                chain_ref.clone(),
                false,
            ),
            false,
        ),
        (
            "nonparallel",
            "non-parallel point-mass model of the calibrated model",
            base(
                FeedforwardModel::Nonparallel(model.clone()),
                chain_ref.clone(),
                false,
            ),
            false,
        ),
        (
            "general_calibrated",
            "general model of the calibrated robot (parallelogram clusters)",
            base(
                FeedforwardModel::General(calibrated_robot.clone()),
                chain_ref.clone(),
                false,
            ),
            false,
        ),
        (
            "pid_only",
            "no feedforward (PID only)",
            base(FeedforwardModel::None, chain_ref, false),
            false,
        ),
        (
            "general_true",
            "general model of the true plant, reference from its IK (model check)",
            base(
                FeedforwardModel::General(plant.clone()),
                ReferenceModel::General(plant.clone()),
                true,
            ),
            true,
        ),
    ];
    let mut runs = Vec::new();
    let mut max_tilt_deg = 0.0_f64;
    let control_rate = cases[0].2.control_rate;
    for (key, description, config, matched) in cases {
        bar.set_message(format!("helix experiment: {description}"));
        let outcome = match simulate(&config) {
            Ok(result) => {
                let csv = dir.join(format!("sim_{key}.csv"));
                write_log_csv(&csv, &result.log, args.log_every)?;
                if key == "paper" {
                    for (fig, stem) in control_figures(&result.log, "paper's feedforward") {
                        write_figure_with(&fig, &dir.join(stem), &args.plot.options()?)?;
                    }
                }
                if key == "general_true" {
                    max_tilt_deg = result.log.max_plate_tilt().to_degrees();
                }
                let summary = result.summary;
                result
                    .completed()
                    .map(|_| summary)
                    .map_err(|e| e.to_string())
            }
            Err(e) => Err(e.to_string()),
        };
        runs.push(Run {
            description: description.to_owned(),
            matched_start: matched,
            outcome,
        });
        bar.inc(1);
    }
    Ok(Control {
        plant: plant.clone(),
        calibration_validation,
        runs,
        max_tilt_deg,
        control_rate,
    })
}
