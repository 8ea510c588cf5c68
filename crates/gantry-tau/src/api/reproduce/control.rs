//! Steps 2–3 of `reproduce`: calibration on the Sec. II-D test robot and the helix experiment
//! of Sec. III-B with the paper's, the non-parallel and the general-model feedforward.
//!
//! Re-implements what `api::calibrate` (the non-parallel calibration on the plant's campaign)
//! and `api::simulate` (each helix run) do; switch to them once they exist.

use serde::Serialize;

use super::{Progress, ReproduceError, ReproduceRequest, push, step};
use crate::api::OutputFile;
use crate::calibration::{
    CalibrationOptions, CampaignOptions, ErrorStats, TrackerFrame, calibrate_nonparallel, generate,
    split, validate, validation::Split,
};
use crate::math::Vec3;
use crate::robot::{ChainModel, Robot};
use crate::simulation::{
    FeedforwardModel, ReferenceModel, SimulationConfig, SimulationLog, Summary, TrajectorySpec,
    simulate,
};

/// The directory (in the report directory) of this step's files.
pub const DIR: &str = "control";

/// Initial cart offset of the experiments (state minus reference), m: the paper's start-up
/// oscillations come from such a mismatch.
const INITIAL_OFFSET: [f64; 3] = [1e-3, -1e-3, 0.5e-3];

/// How a run ended.
#[derive(Debug, Clone, Serialize)]
pub enum RunOutcome {
    /// It completed: its summary after settling.
    #[serde(
        rename = "summary",
        serialize_with = "crate::api::simulate::summary_json"
    )]
    Summary(Summary),
    /// It stopped (diverged or failed): why.
    #[serde(rename = "stopped")]
    Stopped(String),
}

/// One simulated experiment.
#[derive(Debug, Clone, Serialize)]
pub struct ControlRun {
    /// What the controller used.
    pub description: String,
    /// Whether the initial state matched the reference.
    pub matched_start: bool,
    /// The summary after settling, or why the run stopped.
    #[serde(flatten)]
    pub outcome: RunOutcome,
}

/// The results of the control experiments (`control` of the JSON).
#[derive(Debug, Clone, Serialize)]
pub struct ControlSection {
    /// Control rate of the runs (one log sample per control period), Hz.
    #[serde(rename = "control_rate_hz")]
    pub control_rate: f64,
    /// Largest plate tilt along the reference, degrees.
    pub max_tilt_deg: f64,
    /// The runs, the paper's first.
    pub runs: Vec<ControlRun>,
    /// The plant.
    #[serde(skip)]
    pub plant: Robot,
    /// The controller model's validation on the plant's measurements, m.
    #[serde(skip)]
    pub calibration_validation: ErrorStats,
    /// The log of the paper's run (Figs. 7–8; none when it failed to start).
    #[serde(skip)]
    pub paper_log: Option<SimulationLog>,
}

/// Runs the experiments on `request.plant` (seed, duration and log decimation from its
/// options); the robot files and logs go into `files` under [`DIR`].
///
/// # Errors
/// The campaign's, the calibration's or a robot file's; a run that stops is an outcome.
pub fn run(
    request: &ReproduceRequest<'_>,
    files: &mut Vec<OutputFile>,
) -> Result<ControlSection, ReproduceError> {
    let (plant, o) = (&request.plant, &request.options);
    let (model, calibration_validation) = controller_model(plant, o.seed + 1)?;
    request.report(Progress::Advance(1));

    push(files, format!("{DIR}/plant.toml"), plant.to_toml_string());
    let calibrated_robot = step(model.to_robot(plant, "calibrated-on-plant"), None)?;
    push(
        files,
        format!("{DIR}/controller_model.toml"),
        calibrated_robot.to_toml_string(),
    );

    let mut runs = Vec::new();
    let mut max_tilt_deg = 0.0_f64;
    let mut paper_log = None;
    let cases = cases(plant, &model, &calibrated_robot, o.duration);
    let control_rate = cases[0].2.control_rate;
    for (key, description, config, matched) in cases {
        request.report(Progress::Step(&format!("helix experiment: {description}")));
        let outcome = match simulate(&config) {
            Ok(result) => {
                push(
                    files,
                    format!("{DIR}/sim_{key}.csv"),
                    crate::api::simulate::log_csv(&result.log, o.log_every.get()).0,
                );
                if key == "general_true" {
                    max_tilt_deg = result.log.max_plate_tilt().to_degrees();
                }
                if key == "paper" {
                    paper_log = Some(result.log.clone());
                }
                let summary = result.summary;
                result.completed().map_or_else(
                    |e| RunOutcome::Stopped(e.to_string()),
                    |_| RunOutcome::Summary(summary),
                )
            }
            Err(e) => RunOutcome::Stopped(e.to_string()),
        };
        runs.push(ControlRun {
            description: description.to_owned(),
            matched_start: matched,
            outcome,
        });
        request.report(Progress::Advance(1));
    }
    Ok(ControlSection {
        control_rate,
        max_tilt_deg,
        runs,
        plant: plant.clone(),
        calibration_validation,
        paper_log,
    })
}

/// The controller's model as the paper made it: the non-parallel model calibrated on a
/// campaign of `plant` (noise seed `seed`, every second pose), and its validation on the
/// others.
///
/// # Errors
/// The campaign's or the calibration's.
fn controller_model(plant: &Robot, seed: u64) -> Result<(ChainModel, ErrorStats), ReproduceError> {
    let nominal = ChainModel::nonparallel(plant);
    let options = CampaignOptions {
        seed,
        ..CampaignOptions::default()
    };
    let campaign = step(
        generate(plant, &nominal, &TrackerFrame::default(), &options),
        None,
    )?;
    let (calib, valid) = split(&campaign.measurements.measurements, Split::Alternate);
    let calibrated = step(
        calibrate_nonparallel(&calib, &nominal, &CalibrationOptions::default()),
        None,
    )?;
    let stats = validate(&calibrated.model, &valid).stats;
    Ok((calibrated.model, stats))
}

/// The six runs: file key, description, configuration, whether the start is matched.
fn cases(
    plant: &Robot,
    model: &ChainModel,
    calibrated_robot: &Robot,
    duration: f64,
) -> Vec<(&'static str, &'static str, SimulationConfig, bool)> {
    let chain_ref = ReferenceModel::Chain(model.clone());
    let runs = [
        (
            "paper",
            "paper's model (11)–(14) of the calibrated non-parallel model",
            FeedforwardModel::Paper(model.clone()),
            &chain_ref,
            false,
        ),
        (
            "paper_printed",
            "paper's model with G as printed in eq. (11) (errata T1/T2)",
            FeedforwardModel::PaperPrinted(model.clone()),
            &chain_ref,
            false,
        ),
        (
            "nonparallel",
            "non-parallel point-mass model of the calibrated model",
            FeedforwardModel::Nonparallel(model.clone()),
            &chain_ref,
            false,
        ),
        (
            "general_calibrated",
            "general model of the calibrated robot (parallelogram clusters)",
            FeedforwardModel::General(calibrated_robot.clone()),
            &chain_ref,
            false,
        ),
        (
            "pid_only",
            "no feedforward (PID only)",
            FeedforwardModel::None,
            &chain_ref,
            false,
        ),
        (
            "general_true",
            "general model of the true plant, reference from its IK (model check)",
            FeedforwardModel::General(plant.clone()),
            &ReferenceModel::General(plant.clone()),
            true,
        ),
    ];
    runs.into_iter()
        .map(|(key, description, feedforward, reference, matched)| {
            let mut c = SimulationConfig::with_model(model);
            c.plant = plant.clone();
            c.feedforward = feedforward;
            c.reference = reference.clone();
            if let TrajectorySpec::Helix(h) = &mut c.trajectory {
                h.duration = duration;
            }
            if !matched {
                c.run.initial_offset = Vec3::from(INITIAL_OFFSET);
            }
            (key, description, c, matched)
        })
        .collect()
}
