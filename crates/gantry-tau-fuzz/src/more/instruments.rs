//! The instrument-calibration target: ballbar and probe files mutated as text, parsed, and
//! calibrated (`calibrate_instruments`) when they parse.
//!
//! Contract: an `Ok` calibration holds finite numbers, and its robot file reloads; a parsed
//! session with a non-finite number must not calibrate.

use super::contract;
use crate::mutate::{TextMutation, mutate_text};
use crate::targets::{Ctx, Problem, finite};
use gantry_tau::calibration::LengthUnit;
use gantry_tau::calibration::instruments::synthetic::{
    BallbarPlan, ProbePlan, ballbar_session, probe_session,
};
use gantry_tau::calibration::instruments::{
    InstrumentData, InstrumentOptions, ballbar_csv, calibrate_instruments, parse_ballbar,
    parse_probe, probe_csv,
};
use gantry_tau::calibration::lm::LmOptions;
use gantry_tau::robot::{ChainModel, Robot};
use rand::Rng;
use rand::rngs::StdRng;

/// Tokens a mutation may insert into a session file.
const DICT: [&str; 12] = [
    ",",
    ";",
    "\n",
    "#",
    "placement",
    "plate",
    "offset",
    "deviation",
    "distance",
    "q1",
    "nan",
    "1e308",
];

/// The seed files of the target: a ballbar session and a probe log of the LTH prototype (the
/// sessions' default plans are laid out in its workspace), made once.
pub struct InstrumentSeeds {
    /// The robot's index in the context, with its two files; `None` without the prototype.
    pub(crate) files: Option<(usize, String, String)>,
}

impl InstrumentSeeds {
    /// The seeds for `robots`.
    pub fn new(robots: &[Robot]) -> Self {
        let files = robots
            .iter()
            .position(|r| r.params().name == "lth-prototype")
            .and_then(|k| {
                let robot = &robots[k];
                let chain = ChainModel::nonparallel(robot);
                let mut plan = BallbarPlan::lth_default(1);
                plan.samples_per_pivot = 12;
                let b = ballbar_session(robot, &chain, &plan).ok()?;
                let p =
                    probe_session(robot, &chain, &ProbePlan::lth_default(2, true, 6, 1)).ok()?;
                Some((k, ballbar_csv(&b), probe_csv(&p)))
            });
        Self { files }
    }
}

/// One input: the mutated file texts and the options.
#[derive(Clone, Debug)]
pub struct InstrumentInput {
    robot: usize,
    ballbar: Option<String>,
    probe: Option<String>,
    length_known: bool,
    force: bool,
    sigma: f64,
}

/// `how`: the mutation of the texts; `which`: 0 ballbar, 1 probe, 2 both.
pub fn instrument_input(
    ctx: &Ctx,
    rng: &mut StdRng,
    how: TextMutation,
    which: u8,
) -> InstrumentInput {
    let (robot, b, p) = ctx
        .instruments
        .files
        .clone()
        .unwrap_or((0, String::new(), String::new()));
    let mutate = |rng: &mut StdRng, t: &str| mutate_text(rng, t, how, &DICT, 4);
    InstrumentInput {
        robot,
        ballbar: (which != 1).then(|| mutate(rng, &b)),
        probe: (which != 0).then(|| mutate(rng, &p)),
        length_known: rng.random_bool(0.7),
        force: rng.random_bool(0.5),
        sigma: [1e-6, 1e-9, 1e-2, 0.0, f64::NAN][rng.random_range(0..5)],
    }
}

/// Parses and calibrates.
///
/// # Errors
/// A non-finite number in an `Ok` calibration, an `Ok` of a non-finite σ, or a calibrated
/// robot file that does not reload.
pub fn run_instruments(ctx: &Ctx, input: &InstrumentInput) -> Result<(), Problem> {
    if ctx.instruments.files.is_none() {
        return Ok(());
    }
    let ballbar = match &input.ballbar {
        Some(t) => match parse_ballbar(t, LengthUnit::M, 0.3, input.length_known, input.sigma) {
            Ok(b) => Some(b),
            Err(_) => return Ok(()),
        },
        None => None,
    };
    let probe = match &input.probe {
        Some(t) => match parse_probe(t, LengthUnit::M, input.sigma) {
            Ok(p) => Some(p),
            Err(_) => return Ok(()),
        },
        None => None,
    };
    let data = InstrumentData {
        tracker: Vec::new(),
        ballbar,
        probe,
    };
    let options = InstrumentOptions {
        force: input.force,
        lm: LmOptions {
            max_iterations: 15,
            ..InstrumentOptions::default().lm
        },
        ..InstrumentOptions::default()
    };
    let Ok(cal) = calibrate_instruments(&data, &ctx.robots[input.robot], &options) else {
        return Ok(());
    };
    if !input.sigma.is_finite() {
        return Err(contract("a calibration with a non-finite σ"));
    }
    finite("instrument calibration", &cal.report)?;
    finite("instrument parameters", &cal.params)?;
    finite("instrument nuisance", &cal.nuisance)?;
    Robot::from_toml_str(&cal.robot.to_toml_string())
        .map(|_| ())
        .map_err(|e| Problem::RoundTrip(e.to_string()))
}
