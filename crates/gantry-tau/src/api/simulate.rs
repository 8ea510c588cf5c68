//! The control simulation: `gantry-tau simulate` [Dressler2007, Sec. III-B, Figs. 6–8].
//!
//! [`SimulateRequest`] (the [`SimulateOptions`], the robots and the trajectory) in,
//! [`Simulation`] out: the summary of `simulate --json` (`docs/json.md`), the log, and the
//! files of `--out` (`simulation.csv` every `log_every`-th sample, `summary.json`). A diverged
//! run is a result (its log ends at the divergence); [`Simulation::failure`] is the error the
//! CLI ends with after writing the files.

mod config;
mod error;
mod options;
mod parts;
mod trajectory;

use serde::Serialize;

pub use error::SimulateError;
pub use options::{
    CALIBRATED_NAME, FeedforwardKind, PerCart, PerCartError, SimulateOptions, TrajectoryKind,
};
pub(crate) use parts::summary_json;
pub use parts::{LogColumns, SummaryJson, TerminationJson, every_nth, log_csv};
pub use trajectory::{
    Space, TrajectoryArrays, TrajectoryInput, TrajectorySamples, parse_trajectory,
};

use super::OutputFile;
use crate::ModelKind;
use crate::robot::Robot;
use crate::simulation::{
    Controller, DivergenceReason, SimulationError, SimulationLog, Summary, Termination, Trajectory,
    TrajectorySpec,
};

/// Default of `log_every`: every 20th control sample goes into `simulation.csv` (50 Hz at the
/// default 1 kHz control rate; a 20 s run is 1 001 rows, ~0.6 MB, instead of 20 001).
pub const DEFAULT_LOG_EVERY: usize = 20;

/// The controller's model robot (`--model-robot`).
#[derive(Debug, Clone, PartialEq, Default)]
pub enum ModelRobot {
    /// `calibrated` (the default): the non-parallel model calibrated on a synthetic measurement
    /// campaign of the request's `robot` (seed 2), as `reproduce` does.
    #[default]
    Calibrated,
    /// This robot (boxed: a robot is large).
    Robot(Box<Robot>),
}

/// Everything `gantry-tau simulate` runs on.
#[derive(Debug, Clone)]
pub struct SimulateRequest {
    /// The options.
    pub options: SimulateOptions,
    /// `--robot`: the "true" robot simulated by its general model, and the robot the
    /// `calibrated` controller model is calibrated on (default `sec2d-test`).
    pub robot: Robot,
    /// `--plant`: the plant's dynamics when they differ from `robot`'s (simulated instead of
    /// it; its `[friction]` is the plant's unless `friction_viscous`/`friction_coulomb` are
    /// given).
    pub plant: Option<Robot>,
    /// `--model-robot`: the robot the controller believes in (reference and feedforward).
    pub model_robot: ModelRobot,
    /// `--feedforward-robot`: the robot whose dynamics the feedforward uses (default the model
    /// robot); its `[friction]` is added on the reference velocity.
    pub feedforward_robot: Option<Robot>,
    /// The trajectory: the built-in of `options.trajectory`, or samples.
    pub trajectory: TrajectoryInput,
}

impl SimulateRequest {
    /// The request of `options` on the default robot (`sec2d-test`), the calibrated controller
    /// model and the built-in trajectory.
    #[must_use]
    pub fn new(options: SimulateOptions) -> Self {
        Self {
            options,
            robot: crate::robot::samples::sec2d_test(),
            plant: None,
            model_robot: ModelRobot::Calibrated,
            feedforward_robot: None,
            trajectory: TrajectoryInput::BuiltIn,
        }
    }
}

/// A run of `gantry-tau simulate`. Its serialisation is `simulate --json` (`docs/json.md`);
/// the log, the termination, the files and the names the text output uses are not in it.
#[derive(Debug, Clone, Serialize)]
pub struct Simulation {
    /// Control rate, Hz.
    #[serde(rename = "control_rate_hz")]
    pub control_rate: f64,
    /// Duration of the trajectory, s.
    #[serde(rename = "duration_s")]
    pub duration: f64,
    /// The feedforward model.
    pub feedforward: FeedforwardKind,
    /// The controller model robot's name.
    pub model_robot: String,
    /// The reference's kinematic model.
    pub reference_model: ModelKind,
    /// The plant's name.
    pub robot: String,
    /// RK4 sub-steps per control period.
    pub substeps: usize,
    /// The statistics after the settling time.
    pub summary: SummaryJson,
    /// The trajectory in a few words (`helix`, `point-to-point move`, `straight line`,
    /// `N TCP samples`, `N cart samples`).
    pub trajectory: String,
    /// The time series (up to the divergence, if any).
    #[serde(skip)]
    pub log: SimulationLog,
    /// The library's summary (SI units).
    #[serde(skip)]
    pub stats: Summary,
    /// How the run ended.
    #[serde(skip)]
    pub termination: Termination,
    /// Every `log_every`-th sample goes into `simulation.csv`.
    #[serde(skip)]
    pub log_every: usize,
    /// Rows of `simulation.csv`.
    #[serde(skip)]
    pub log_rows: usize,
    /// The files of `--out`: `simulation.csv` and `summary.json` (this object with
    /// `log_every`). The figures are drawn from `log` by `gantry-tau-report`.
    #[serde(skip)]
    pub files: Vec<OutputFile>,
}

impl Simulation {
    /// The error of a diverged run ([`SimulationError::Diverged`]), `None` for a completed one.
    #[must_use]
    pub fn failure(&self) -> Option<SimulationError> {
        match &self.termination {
            Termination::Completed => None,
            Termination::Diverged { time, reason } => Some(SimulationError::Diverged {
                time: *time,
                reason: reason.clone(),
            }),
        }
    }

    /// Whether the run was stopped by a NaN or infinite force command (of the controller or
    /// the feedforward): a run without an answer rather than a diverged plant.
    #[must_use]
    pub fn non_finite_command(&self) -> bool {
        matches!(
            self.termination,
            Termination::Diverged {
                reason: DivergenceReason::NonFiniteCommand { .. },
                ..
            }
        )
    }

    /// Whether the TCP error is large (RMS above 1 mm) while the carts follow their
    /// references (it is over 10 times the largest cart error): the controller model's
    /// kinematics differ from the plant's.
    #[must_use]
    pub fn model_error_dominates(&self) -> bool {
        let s = &self.stats;
        s.tcp_error_rms > LARGE_TCP_ERROR && s.tcp_error_rms > 10.0 * s.cart_error_max_total
    }
}

impl Simulation {
    /// The run with its log and termination, as Python shows it.
    #[must_use]
    pub fn with_log(&self) -> SimulationWithLog<'_> {
        SimulationWithLog {
            simulation: self,
            log: LogColumns::from(&self.log),
            termination: TerminationJson::from(&self.termination),
        }
    }
}

/// A [`Simulation`] as Python shows it: the keys of `simulate --json`, `log` (the columns of
/// every sample) and `termination`.
#[derive(Debug, Clone, Serialize)]
pub struct SimulationWithLog<'a> {
    /// The `--json` object.
    #[serde(flatten)]
    pub simulation: &'a Simulation,
    /// The time series.
    pub log: LogColumns,
    /// How the run ended.
    pub termination: TerminationJson,
}

/// TCP error RMS (m) above which [`Simulation::model_error_dominates`] may hold.
const LARGE_TCP_ERROR: f64 = 1e-3;

/// Runs `gantry-tau simulate`: builds the controller model, the trajectory and the
/// configuration from `request`, checks the options, runs with the PID of the options' gains.
///
/// # Errors
/// [`SimulateError::Usage`] / [`SimulateError::Invalid`] for an option out of range or a
/// conflict; [`SimulateError::Failed`] for a step that failed (the controller model's
/// calibration, the trajectory, the simulation: its source is the library's error).
pub fn simulate(request: &SimulateRequest) -> Result<Simulation, SimulateError> {
    run(request, None)
}

/// [`simulate`] with `controller` in place of the PID (the PID gains of the options are not
/// used); the controller is reset before the run (Python's controller callback).
///
/// # Errors
/// As [`simulate`].
pub fn simulate_with(
    request: &SimulateRequest,
    controller: &mut dyn Controller,
) -> Result<Simulation, SimulateError> {
    run(request, Some(controller))
}

fn run(
    request: &SimulateRequest,
    controller: Option<&mut dyn Controller>,
) -> Result<Simulation, SimulateError> {
    let o = &request.options;
    let log_every = o.log_every.unwrap_or(DEFAULT_LOG_EVERY);
    if log_every == 0 {
        return Err(SimulateError::Usage(
            "--log-every: expected a whole number >= 1".into(),
        ));
    }
    let prepared = config::prepare(request)?;
    let cfg = &prepared.config;
    let result = match controller {
        None => crate::simulation::simulate(cfg),
        Some(c) => crate::simulation::simulate_with(cfg, c),
    }
    .map_err(SimulateError::context("simulation"))?;
    let mut sim = Simulation {
        control_rate: o.control_rate,
        duration: cfg.trajectory.duration(),
        feedforward: o.feedforward,
        model_robot: prepared.model_robot_name,
        reference_model: o.reference_model,
        robot: cfg.plant.params().name.clone(),
        substeps: o.substeps,
        summary: SummaryJson::from(&result.summary),
        trajectory: describe(&cfg.trajectory),
        log: result.log,
        stats: result.summary,
        termination: result.termination,
        log_every,
        log_rows: 0,
        files: Vec::new(),
    };
    let (csv, rows) = log_csv(&sim.log, log_every);
    sim.log_rows = rows;
    let summary = summary_file(&sim)?;
    sim.files = vec![
        OutputFile {
            path: "simulation.csv".into(),
            contents: csv,
        },
        OutputFile {
            path: "summary.json".into(),
            contents: summary,
        },
    ];
    Ok(sim)
}

/// `summary.json`: the `--json` object with `log_every`, pretty-printed, keys sorted.
fn summary_file(sim: &Simulation) -> Result<String, SimulateError> {
    let invalid = |e: serde_json::Error| SimulateError::Invalid(format!("summary.json: {e}"));
    let serde_json::Value::Object(map) = serde_json::to_value(sim).map_err(invalid)? else {
        return Err(SimulateError::Invalid("summary.json: not an object".into()));
    };
    let mut sorted: std::collections::BTreeMap<String, serde_json::Value> =
        map.into_iter().collect();
    sorted.insert("log_every".into(), sim.log_every.into());
    Ok(serde_json::to_string_pretty(&sorted).map_err(invalid)? + "\n")
}

/// The trajectory in a few words, for the summary line.
fn describe(spec: &TrajectorySpec) -> String {
    match spec {
        TrajectorySpec::Helix(_) => "helix".to_owned(),
        TrajectorySpec::PointToPoint(_) => "point-to-point move".to_owned(),
        TrajectorySpec::StraightLine(_) => "straight line".to_owned(),
        TrajectorySpec::Sampled(s) => format!("{} TCP samples", s.len()),
        TrajectorySpec::Joint(j) => format!("{} cart samples", j.samples().len()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn short() -> SimulateOptions {
        SimulateOptions {
            duration: Some(0.2),
            settling_time: Some(0.1),
            ..SimulateOptions::default()
        }
    }

    #[test]
    fn a_short_helix_runs_and_names_its_files() {
        let mut req = SimulateRequest::new(short());
        req.model_robot = ModelRobot::Robot(Box::new(crate::robot::samples::ideal()));
        let sim = simulate(&req).unwrap();
        assert!(sim.failure().is_none());
        assert_eq!(sim.log.samples.len(), 201);
        assert_eq!(sim.log_rows, 11);
        assert_eq!(sim.files[0].path, "simulation.csv");
        assert!(sim.files[1].contents.contains("\"log_every\": 20"));
        let json = serde_json::to_value(&sim).unwrap();
        assert_eq!(json["trajectory"], "helix");
        assert_eq!(json["model_robot"], "ideal");
        assert!(json.get("log").is_none());
    }

    #[test]
    fn options_are_checked() {
        let req = SimulateRequest::new(SimulateOptions {
            substeps: 0,
            ..short()
        });
        let e = simulate(&req).unwrap_err();
        assert!(e.to_string().contains("--substeps"), "{e}");
    }
}
