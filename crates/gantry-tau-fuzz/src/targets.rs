//! The fuzz targets: how each class of input is generated from a seeded RNG and what an
//! execution runs and checks.
//!
//! Every execution of a target picks one class (a named case such as
//! `kinematics.general_forward_extreme`), generates its input from the RNG, runs the library and
//! returns a [`Problem`] when an `Ok` result holds a non-finite number or a round trip fails.
//! Errors (`Err`) are the expected answer to hostile input and are not findings.

use std::fmt::Debug;
use std::sync::atomic::{AtomicU64, Ordering};

use gantry_tau::calibration::{
    CalibrationOptions, LmOptions, Measurement, ParallelDirection, ScaleMode, calibrate_explicit,
    calibrate_nonparallel, calibrate_parallel, parse_csv, to_csv,
};
use gantry_tau::dynamics::Friction;
use gantry_tau::kinematics::general::PlatePose;
use gantry_tau::kinematics::{GeneralState, Workspace, chain, conditioning, general};
use gantry_tau::math::{Rot3, Vec3};
use gantry_tau::robot::{ChainModel, Robot, samples};
use gantry_tau::simulation::{
    FeedforwardModel, PointToPoint, SimulationConfig, TrajectorySpec, simulate,
};
use gantry_tau::{Model, ModelKind};
use rand::Rng;
use rand::SeedableRng;
use rand::rngs::StdRng;

use crate::mutate::{TextMutation, extreme, mutate_text, near, non_finite_in, spoil};

/// What an execution found wrong in a successful (`Ok`) result.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Problem {
    /// A non-finite number in an `Ok` result.
    NonFinite(String),
    /// A successful result that does not survive its round trip (written, then rejected).
    RoundTrip(String),
    /// A successful result that breaks its contract: of the wrong size (fewer poses than asked
    /// for), of an input or an option that holds a non-finite number (which must be refused),
    /// or exported text that is not well-formed.
    Contract(String),
}

/// The seed corpus (committed under `corpus/`) plus the embedded sample robots.
const ROBOT_CORPUS: [(&str, &str); 2] = [
    (
        "corpus/robot/calibrated-nonparallel.toml",
        include_str!("../corpus/robot/calibrated-nonparallel.toml"),
    ),
    (
        "corpus/robot/sec2d-truth.toml",
        include_str!("../corpus/robot/sec2d-truth.toml"),
    ),
];
const CSV_CORPUS: [(&str, &str); 3] = [
    (
        "corpus/csv/campaign-40.csv",
        include_str!("../corpus/csv/campaign-40.csv"),
    ),
    (
        "corpus/csv/weights-orientation.csv",
        include_str!("../corpus/csv/weights-orientation.csv"),
    ),
    (
        "corpus/csv/sigma-comments.csv",
        include_str!("../corpus/csv/sigma-comments.csv"),
    ),
];
const ROBOT_DICT: [&str; 16] = [
    "[[links]]\n",
    "[[tracks]]\n",
    "[plate]\n",
    "[assembly]\n",
    "name = \"x\"\n",
    "direction = [1e200, 1e200, 0]\n",
    "scale = 1e155\n",
    "mass = 1e154\n",
    "gravity = [0, 0, -1e308]\n",
    "stroke = [1, 0]\n",
    "length = 0\n",
    " = ",
    "[0, 0, 0]",
    "[nan, inf, -inf]",
    "\"\u{0}\u{202e}é\"",
    "unknown_key = 1\n",
];
const CSV_DICT: [&str; 12] = [
    ",sigma",
    ",weight",
    ",rx,ry,rz",
    "\n",
    ",",
    "nan",
    "inf",
    "1e308",
    "#",
    "\"",
    ";",
    "0,0,0,0,0,0\n",
];

/// Wall time of one unit of simulation work (a sample or an RK4 step of
/// [`gantry_tau::simulation::Work`]) at worst, with a margin, s. Measured in a release build on
/// the 2-core machine under load: 5.3 µs per RK4 step of the general plant (86 samples × 1000
/// sub-steps in 0.45 s, `simulation.huge_work` execution 12771 of seed 1), 3.9 µs per unit with
/// the general feedforward (1.8 × 10⁶ samples and 7.3 × 10⁶ steps in 35.8 s, execution 1034).
pub const SECONDS_PER_WORK_UNIT: f64 = 8e-6;

/// The fraction of the hang limit a simulation the fuzzer runs may take at
/// [`SECONDS_PER_WORK_UNIT`] (125 000 units at the default 2 s): a run that exceeds the hang
/// limit took at least three times longer than its declared work takes at the worst measured
/// cost.
pub const HANG_MARGIN: f64 = 0.5;

/// The fixed inputs shared by every execution: the sample robots, their models and the corpus.
pub struct Ctx {
    /// Most work units ([`gantry_tau::simulation::Work`], samples + RK4 steps) of a simulation
    /// that is run; one that declares more is only checked ([`SimulationConfig::work`]).
    pub simulation_budget: usize,
    /// Simulations accepted by the library but not run: their declared work is over the budget.
    pub not_run: AtomicU64,
    pub(crate) robots: Vec<Robot>,
    /// Per robot: the parallel and non-parallel chain models.
    chains: Vec<[ChainModel; 2]>,
    /// Per robot: the three models, in [`ModelKind::ALL`] order.
    models: Vec<[Model; 3]>,
    /// Per robot: the TCP at mid-stroke (a point inside the workspace).
    pub(crate) centres: Vec<Vec3>,
    /// The base data of the newer targets ([`crate::more`]).
    pub(crate) more: crate::more::Data,
    robot_seeds: Vec<(String, String)>,
    csv_seeds: Vec<(String, String)>,
}

impl Ctx {
    /// Loads the samples and the corpus; `hang_secs` is the watchdog's limit, from which the
    /// simulation budget follows.
    pub fn new(hang_secs: f64) -> Self {
        let robots: Vec<Robot> = samples::SAMPLES
            .iter()
            .map(|(n, _)| samples::load(n).expect("embedded sample is valid"))
            .collect();
        let chains = robots
            .iter()
            .map(|r| {
                [
                    ChainModel::parallel(r, None).expect("embedded sample has a parallel model"),
                    ChainModel::nonparallel(r),
                ]
            })
            .collect();
        let models = robots
            .iter()
            .map(|r| ModelKind::ALL.map(|k| Model::new(r, k).expect("embedded sample is valid")))
            .collect();
        let centres = robots
            .iter()
            .map(|r| {
                chain::forward(&ChainModel::nonparallel(r), &mid_stroke(r))
                    .expect("the sample reaches mid-stroke")
            })
            .collect();
        let mut robot_seeds: Vec<(String, String)> = samples::SAMPLES
            .iter()
            .map(|(n, t)| (format!("samples::{n}"), (*t).to_owned()))
            .collect();
        robot_seeds.extend(
            ROBOT_CORPUS
                .iter()
                .map(|(n, t)| ((*n).to_owned(), (*t).to_owned())),
        );
        let csv_seeds = CSV_CORPUS
            .iter()
            .map(|(n, t)| ((*n).to_owned(), (*t).to_owned()))
            .collect();
        let more = crate::more::Data::new(&robots);
        Self {
            more,
            simulation_budget: (HANG_MARGIN * hang_secs / SECONDS_PER_WORK_UNIT) as usize,
            not_run: AtomicU64::new(0),
            robots,
            chains,
            models,
            centres,
            robot_seeds,
            csv_seeds,
        }
    }
}

pub(crate) fn mid_stroke(r: &Robot) -> Vec3 {
    Vec3::from_fn(|i, _| {
        let [lo, hi] = r.tracks()[i].stroke;
        0.5 * (lo + hi)
    })
}

/// Cart positions over the stroke widened by 5 % on each side.
pub(crate) fn random_q(rng: &mut StdRng, r: &Robot) -> Vec3 {
    Vec3::from_fn(|i, _| {
        let [lo, hi] = r.tracks()[i].stroke;
        let m = 0.05 * (hi - lo);
        rng.random_range((lo - m)..=(hi + m))
    })
}

/// One fuzz input, with everything needed to replay it.
// Some fields (the corpus entry) are only read through `Debug`, in the reports.
#[allow(dead_code)]
#[derive(Clone, Debug)]
pub enum Input {
    /// A robot file.
    Robot {
        /// The corpus entry it was mutated from.
        seed: String,
        /// The mutated TOML text.
        text: String,
    },
    /// A measurement file.
    Csv {
        /// The corpus entry it was mutated from.
        seed: String,
        /// The mutated CSV text.
        text: String,
        /// Also calibrate on the parsed set.
        calibrate: bool,
    },
    /// A kinematics or conditioning query.
    Kinematics(KinInput),
    /// A dynamics query.
    Dynamics(DynInput),
    /// A calibration on a small data set.
    Calibration(CalInput),
    /// A short simulation.
    Simulation(SimInput),
    /// A general-model calibration.
    GeneralCalibration(crate::more::GenCalInput),
    /// A calibration-pose design query.
    PoseDesign(crate::more::PoseDesignInput),
    /// A dynamic-identification query.
    Identification(crate::more::IdentInput),
    /// An MJCF/URDF export.
    Export(crate::more::ExportInput),
}

/// A kinematics or conditioning query.
#[derive(Clone, Debug)]
pub struct KinInput {
    robot: usize,
    op: u8,
    layout: usize,
    kind: ModelKind,
    a: Vec3,
    b: Vec3,
    rotation: Vec3,
    tolerance: f64,
    warm: Option<Vec3>,
}

/// A dynamics query.
#[derive(Clone, Debug)]
pub struct DynInput {
    robot: usize,
    kind: ModelKind,
    forward: bool,
    q: Vec3,
    qd: Vec3,
    x: Vec3,
}

/// A calibration on a small synthetic data set, possibly corrupted.
#[derive(Clone, Debug)]
pub struct CalInput {
    robot: usize,
    op: u8,
    poses: usize,
    data_seed: u64,
    noise: f64,
    /// `(row, field, value)`: field 0–2 q, 3–5 TCP, 6 weight.
    cells: Vec<(usize, u8, f64)>,
    /// 0 none, 1 every row the same, 2 only q1 varies.
    degenerate: u8,
    fixed_scale: bool,
    register: bool,
    max_iterations: usize,
    direction: Vec3,
}

/// A short simulation.
#[derive(Clone, Debug)]
pub struct SimInput {
    plant: usize,
    feedforward: u8,
    duration: f64,
    control_rate: f64,
    substeps: usize,
    gains: [f64; 3],
    viscous: f64,
    coulomb: f64,
    settling_time: f64,
    offset: Vec3,
    force_limit: f64,
    step: Vec3,
}

/// A named case of a target: how its inputs are generated.
pub struct Case {
    /// `target.case`.
    pub name: &'static str,
    generate: fn(&Ctx, &mut StdRng) -> Input,
}

macro_rules! kin_case {
    ($name:literal, $op:literal, $extreme:literal) => {
        Case {
            name: $name,
            generate: |c, r| kin_input(c, r, $op, $extreme),
        }
    };
}

macro_rules! cal_case {
    ($name:literal, $op:literal, $mode:literal) => {
        Case {
            name: $name,
            generate: |c, r| cal_input(c, r, $op, $mode),
        }
    };
}

macro_rules! gen_cal_case {
    ($name:literal, $mode:literal) => {
        Case {
            name: $name,
            generate: |c, r| Input::GeneralCalibration(crate::more::gen_cal_input(c, r, $mode)),
        }
    };
}

macro_rules! design_case {
    ($name:literal, $op:literal, $mode:literal) => {
        Case {
            name: $name,
            generate: |c, r| Input::PoseDesign(crate::more::pose_design_input(c, r, $op, $mode)),
        }
    };
}

macro_rules! ident_case {
    ($name:literal, $op:literal, $mode:literal) => {
        Case {
            name: $name,
            generate: |c, r| Input::Identification(crate::more::ident_input(c, r, $op, $mode)),
        }
    };
}

/// The cases of each target, by target name.
pub fn cases(target: &str) -> &'static [Case] {
    match target {
        "robot" => &[
            Case {
                name: "robot.extreme_numbers",
                generate: |c, r| robot_input(c, r, TextMutation::ExtremeNumbers),
            },
            Case {
                name: "robot.scaled_numbers",
                generate: |c, r| robot_input(c, r, TextMutation::ScaledNumbers),
            },
            Case {
                name: "robot.structure",
                generate: |c, r| robot_input(c, r, TextMutation::Structure),
            },
        ],
        "csv" => &[
            Case {
                name: "csv.extreme_numbers",
                generate: |c, r| csv_input(c, r, TextMutation::ExtremeNumbers, false),
            },
            Case {
                name: "csv.scaled_numbers",
                generate: |c, r| csv_input(c, r, TextMutation::ScaledNumbers, false),
            },
            Case {
                name: "csv.structure",
                generate: |c, r| csv_input(c, r, TextMutation::Structure, false),
            },
            Case {
                name: "csv.calibrate",
                generate: |c, r| csv_input(c, r, TextMutation::ScaledNumbers, true),
            },
        ],
        "kinematics" => &[
            kin_case!("kinematics.chain_inverse", 0, false),
            kin_case!("kinematics.chain_inverse_extreme", 0, true),
            kin_case!("kinematics.chain_forward", 1, false),
            kin_case!("kinematics.chain_forward_extreme", 1, true),
            kin_case!("kinematics.general_forward", 2, false),
            kin_case!("kinematics.general_forward_extreme", 2, true),
            kin_case!("kinematics.general_inverse", 3, false),
            kin_case!("kinematics.general_inverse_extreme", 3, true),
            kin_case!("kinematics.chain_conditioning", 4, false),
            kin_case!("kinematics.chain_conditioning_extreme", 4, true),
            kin_case!("kinematics.general_conditioning", 5, false),
            kin_case!("kinematics.state_conditioning_extreme", 6, true),
            kin_case!("kinematics.model_jacobian", 7, false),
            kin_case!("kinematics.model_jacobian_extreme", 7, true),
            kin_case!("kinematics.model_round_trip", 8, false),
            kin_case!("kinematics.model_round_trip_extreme", 8, true),
        ],
        "dynamics" => &[
            Case {
                name: "dynamics.inverse",
                generate: |c, r| dyn_input(c, r, false, false),
            },
            Case {
                name: "dynamics.inverse_extreme",
                generate: |c, r| dyn_input(c, r, false, true),
            },
            Case {
                name: "dynamics.forward",
                generate: |c, r| dyn_input(c, r, true, false),
            },
            Case {
                name: "dynamics.forward_extreme",
                generate: |c, r| dyn_input(c, r, true, true),
            },
        ],
        "calibration" => &[
            cal_case!("calibration.nonparallel", 0, 0),
            cal_case!("calibration.parallel", 1, 0),
            cal_case!("calibration.explicit", 2, 0),
            cal_case!("calibration.extreme_cells", 3, 1),
            cal_case!("calibration.blunder", 3, 2),
            cal_case!("calibration.degenerate", 3, 3),
        ],
        "simulation" => &[
            Case {
                name: "simulation.run",
                generate: |c, r| sim_input(c, r, 0),
            },
            Case {
                name: "simulation.extreme_options",
                generate: |c, r| sim_input(c, r, 1),
            },
            Case {
                name: "simulation.huge_work",
                generate: |c, r| sim_input(c, r, 2),
            },
        ],
        "general_calibration" => &[
            gen_cal_case!("general_calibration.clean", 0),
            gen_cal_case!("general_calibration.extreme_options", 1),
            gen_cal_case!("general_calibration.extreme_priors", 2),
            gen_cal_case!("general_calibration.extreme_outlier_options", 3),
            gen_cal_case!("general_calibration.extreme_cells", 4),
            gen_cal_case!("general_calibration.degenerate", 5),
        ],
        "pose_design" => &[
            design_case!("pose_design.d_optimal", 0, 0),
            design_case!("pose_design.d_optimal_extreme", 0, 1),
            design_case!("pose_design.d_optimal_shapes", 0, 2),
            design_case!("pose_design.observability", 1, 0),
            design_case!("pose_design.observability_extreme", 1, 1),
            design_case!("pose_design.observability_shapes", 1, 2),
            design_case!("pose_design.pose_rows", 2, 0),
            design_case!("pose_design.pose_rows_out_of_range", 2, 2),
            design_case!("pose_design.general", 3, 0),
            design_case!("pose_design.general_extreme", 3, 1),
            design_case!("pose_design.general_observability", 4, 0),
            design_case!("pose_design.general_observability_extreme", 4, 1),
        ],
        "identification" => &[
            ident_case!("identification.regressor", 0, 0),
            ident_case!("identification.regressor_extreme", 0, 1),
            ident_case!("identification.base_parameters", 1, 0),
            ident_case!("identification.base_parameters_extreme", 1, 1),
            ident_case!("identification.base_parameters_options", 1, 2),
            ident_case!("identification.estimate", 2, 0),
            ident_case!("identification.estimate_extreme", 2, 1),
            ident_case!("identification.estimate_options", 2, 2),
            ident_case!("identification.states", 3, 0),
            ident_case!("identification.states_extreme", 3, 1),
            ident_case!("identification.states_options", 3, 2),
            ident_case!("identification.excitation", 4, 0),
            ident_case!("identification.excitation_options", 4, 2),
            ident_case!("identification.excitation_huge_duration", 4, 3),
            ident_case!("identification.condition_number", 5, 0),
            ident_case!("identification.condition_number_extreme", 5, 1),
            ident_case!("identification.condition_number_non_finite", 5, 3),
            ident_case!("identification.physical", 6, 0),
            ident_case!("identification.physical_extreme", 6, 1),
        ],
        "export" => &[
            Case {
                name: "export.names",
                generate: |c, r| Input::Export(crate::more::export_input(c, r, 0)),
            },
            Case {
                name: "export.values",
                generate: |c, r| Input::Export(crate::more::export_input(c, r, 1)),
            },
            Case {
                name: "export.options",
                generate: |c, r| Input::Export(crate::more::export_input(c, r, 2)),
            },
        ],
        _ => &[],
    }
}

/// Every target name, in the order `--target all` runs them.
pub const TARGETS: [&str; 10] = [
    "robot",
    "csv",
    "kinematics",
    "dynamics",
    "calibration",
    "simulation",
    "general_calibration",
    "pose_design",
    "identification",
    "export",
];

/// The input of execution `index` of `target` under `seed`, with the enabled cases.
pub fn generate(
    ctx: &Ctx,
    enabled: &[&'static Case],
    seed: u64,
    index: u64,
) -> (&'static str, Input) {
    // splitmix-style mixing: executions are independent and replayable one by one.
    let mut z = seed ^ index.wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    let mut rng = StdRng::seed_from_u64(z ^ (z >> 31));
    let case = enabled[rng.random_range(0..enabled.len())];
    (case.name, (case.generate)(ctx, &mut rng))
}

fn robot_input(ctx: &Ctx, rng: &mut StdRng, how: TextMutation) -> Input {
    let (seed, text) = &ctx.robot_seeds[rng.random_range(0..ctx.robot_seeds.len())];
    Input::Robot {
        seed: seed.clone(),
        text: mutate_text(rng, text, how, &ROBOT_DICT, 6),
    }
}

fn csv_input(ctx: &Ctx, rng: &mut StdRng, how: TextMutation, calibrate: bool) -> Input {
    let (seed, text) = &ctx.csv_seeds[rng.random_range(0..ctx.csv_seeds.len())];
    Input::Csv {
        seed: seed.clone(),
        text: mutate_text(rng, text, how, &CSV_DICT, 6),
        calibrate,
    }
}

fn kin_input(ctx: &Ctx, rng: &mut StdRng, op: u8, extreme_values: bool) -> Input {
    let robot = rng.random_range(0..ctx.robots.len());
    let r = &ctx.robots[robot];
    let p = if extreme_values { 0.4 } else { 0.0 };
    let tcp = {
        let v = near(rng, &ctx.centres[robot], 0.8);
        spoil(rng, v, p)
    };
    let q = {
        let v = random_q(rng, r);
        spoil(rng, v, p)
    };
    let (a, b) = match op {
        0 | 3 => (tcp, q),
        4 => (tcp, q),
        _ => (q, tcp),
    };
    let rotation = {
        let v = near(rng, &Vec3::zeros(), 0.1);
        spoil(rng, v, p)
    };
    Input::Kinematics(KinInput {
        robot,
        op,
        layout: rng.random_range(0..2),
        kind: ModelKind::ALL[rng.random_range(0..3)],
        a,
        b,
        rotation,
        tolerance: if extreme_values { extreme(rng) } else { 1e-6 },
        warm: rng
            .random_bool(0.5)
            .then(|| near(rng, &ctx.centres[robot], 0.3)),
    })
}

fn dyn_input(ctx: &Ctx, rng: &mut StdRng, forward: bool, extreme_values: bool) -> Input {
    let robot = rng.random_range(0..ctx.robots.len());
    let p = if extreme_values { 0.3 } else { 0.0 };
    let q = {
        let v = random_q(rng, &ctx.robots[robot]);
        spoil(rng, v, p)
    };
    let qd = {
        let v = near(rng, &Vec3::zeros(), 2.0);
        spoil(rng, v, p)
    };
    let scale = if forward { 2000.0 } else { 20.0 };
    let x = {
        let v = near(rng, &Vec3::zeros(), scale);
        spoil(rng, v, p)
    };
    Input::Dynamics(DynInput {
        robot,
        kind: ModelKind::ALL[rng.random_range(0..3)],
        forward,
        q,
        qd,
        x,
    })
}

/// `mode`: 0 clean data, 1 extreme cells, 2 one blundered row, 3 degenerate data.
fn cal_input(ctx: &Ctx, rng: &mut StdRng, op: u8, mode: u8) -> Input {
    let robot = rng.random_range(0..ctx.robots.len());
    let poses = rng.random_range(8..=40);
    let op = if op == 3 { rng.random_range(0..3) } else { op };
    let mut cells = Vec::new();
    match mode {
        1 => {
            for _ in 0..rng.random_range(1..=3) {
                cells.push((
                    rng.random_range(0..poses),
                    rng.random_range(0..7u8),
                    extreme(rng),
                ));
            }
        }
        2 => {
            // A plausible blunder: a cart position past the stroke or a TCP off by metres.
            let field = rng.random_range(0..7u8);
            let value = match field {
                0..=2 => rng.random_range(-5.0..5.0),
                3..=5 => rng.random_range(-5.0..5.0),
                _ => 10f64.powi(rng.random_range(-12..12)),
            };
            cells.push((rng.random_range(0..poses), field, value));
        }
        _ => {}
    }
    let c = ctx.chains[robot][1].chains()[0].c;
    Input::Calibration(CalInput {
        robot,
        op,
        poses,
        data_seed: rng.random(),
        noise: if mode == 1 && rng.random_bool(0.2) {
            extreme(rng).abs()
        } else {
            10f64.powf(rng.random_range(-7.0..-3.0))
        },
        cells,
        degenerate: if mode == 3 {
            rng.random_range(1..=2)
        } else {
            0
        },
        fixed_scale: rng.random_bool(0.3),
        register: rng.random_bool(0.7),
        max_iterations: rng.random_range(1..=30),
        direction: if mode == 1 { spoil(rng, c, 0.5) } else { c },
    })
}

/// `mode`: 0 plausible options, 1 extreme option values (bounded work), 2 extreme amounts of
/// work (duration, control rate, substeps).
fn sim_input(ctx: &Ctx, rng: &mut StdRng, mode: u8) -> Input {
    let x = |rng: &mut StdRng, plausible: f64| {
        if mode == 1 && rng.random_bool(0.25) {
            extreme(rng)
        } else {
            plausible
        }
    };
    let duration = rng.random_range(0.005..0.05);
    let control_rate = rng.random_range(200.0..2000.0);
    let substeps = rng.random_range(1..=6);
    let gains = [
        {
            let v = rng.random_range(0.5..2.0);
            x(rng, v)
        },
        {
            let v = rng.random_range(0.5..2.0);
            x(rng, v)
        },
        {
            let v = rng.random_range(0.5..2.0);
            x(rng, v)
        },
    ];
    let mut input = SimInput {
        plant: rng.random_range(0..ctx.robots.len()),
        feedforward: rng.random_range(0..4),
        duration,
        control_rate,
        substeps,
        gains,
        viscous: {
            let v = rng.random_range(0.0..50.0);
            x(rng, v)
        },
        coulomb: {
            let v = rng.random_range(0.0..20.0);
            x(rng, v)
        },
        settling_time: {
            let v = rng.random_range(0.0..0.05);
            x(rng, v)
        },
        offset: {
            let v = near(rng, &Vec3::zeros(), 1e-3);
            spoil(rng, v, if mode == 1 { 0.2 } else { 0.0 })
        },
        force_limit: x(rng, 3000.0),
        step: {
            let v = near(rng, &Vec3::zeros(), 0.05);
            spoil(rng, v, if mode == 1 { 0.2 } else { 0.0 })
        },
    };
    if mode == 2 {
        match rng.random_range(0..3u8) {
            0 => input.duration = extreme(rng),
            1 => input.control_rate = extreme(rng),
            _ => input.substeps = 10usize.pow(rng.random_range(3..=9)),
        }
    }
    Input::Simulation(input)
}

/// Whether `value`'s `{:?}` holds a non-finite number.
pub(crate) fn finite<T: Debug>(what: &str, value: &T) -> Result<(), Problem> {
    match non_finite_in(&format!("{value:?}")) {
        None => Ok(()),
        Some(at) => Err(Problem::NonFinite(format!("{what}: {at}"))),
    }
}

/// Runs one input.
///
/// # Errors
/// The [`Problem`] found in a successful result.
pub fn execute(ctx: &Ctx, input: &Input) -> Result<(), Problem> {
    match input {
        Input::Robot { text, .. } => run_robot(text),
        Input::Csv {
            text, calibrate, ..
        } => run_csv(ctx, text, *calibrate),
        Input::Kinematics(k) => run_kinematics(ctx, k),
        Input::Dynamics(d) => run_dynamics(ctx, d),
        Input::Calibration(c) => run_calibration(ctx, c),
        Input::Simulation(s) => run_simulation(ctx, s),
        Input::GeneralCalibration(c) => crate::more::run_gen_cal(ctx, c),
        Input::PoseDesign(d) => crate::more::run_pose_design(ctx, d),
        Input::Identification(i) => crate::more::run_ident(ctx, i),
        Input::Export(e) => crate::more::run_export(ctx, e),
    }
}

fn run_robot(text: &str) -> Result<(), Problem> {
    let Ok(robot) = Robot::from_toml_str(text) else {
        return Ok(());
    };
    finite("the validated robot (derived values included)", &robot)?;
    let written = robot.to_toml_string();
    if let Err(e) = Robot::from_toml_str(&written) {
        return Err(Problem::RoundTrip(format!(
            "a validated robot's to_toml_string() does not reload: {e}"
        )));
    }
    let q = mid_stroke(&robot);
    for kind in ModelKind::ALL {
        // A robot whose mean track vector cancels has no parallel model: a typed error.
        let Ok(model) = Model::new(&robot, kind) else {
            continue;
        };
        if let Ok(pose) = model.forward(&q) {
            finite(&format!("{kind} forward(mid-stroke)"), &pose)?;
            if let Ok(back) = model.inverse(&pose.tcp) {
                finite(&format!("{kind} inverse(forward(mid-stroke))"), &back)?;
            }
        }
        if let Ok(j) = model.jacobian(&q) {
            finite(&format!("{kind} jacobian(mid-stroke)"), &j)?;
        }
        let zero = Vec3::zeros();
        if let Ok(tau) = model.inverse_dynamics(&q, &zero, &zero) {
            finite(
                &format!("{kind} inverse_dynamics(mid-stroke, at rest)"),
                &tau,
            )?;
        }
    }
    Ok(())
}

fn run_csv(ctx: &Ctx, text: &str, calibrate: bool) -> Result<(), Problem> {
    let Ok(set) = parse_csv(text) else {
        return Ok(());
    };
    finite("the parsed measurement set", &set)?;
    match parse_csv(&to_csv(&set)) {
        Ok(back) if back.len() == set.len() => {}
        Ok(back) => {
            return Err(Problem::RoundTrip(format!(
                "to_csv of {} measurements reads back as {}",
                set.len(),
                back.len()
            )));
        }
        Err(e) => {
            return Err(Problem::RoundTrip(format!(
                "a parsed set written by to_csv does not parse again: {e}"
            )));
        }
    }
    if calibrate && (8..=64).contains(&set.len()) {
        let options = CalibrationOptions {
            lm: LmOptions {
                max_iterations: 20,
                ..LmOptions::default()
            },
            ..CalibrationOptions::default()
        };
        if let Ok(fit) = calibrate_nonparallel(&set.measurements, &ctx.chains[0][1], &options) {
            finite("calibrate_nonparallel on the parsed set", &fit)?;
        }
    }
    Ok(())
}

fn run_kinematics(ctx: &Ctx, k: &KinInput) -> Result<(), Problem> {
    let robot = &ctx.robots[k.robot];
    let cm = &ctx.chains[k.robot][k.layout];
    let mut ws = Workspace::default();
    if let Some(w) = k.warm {
        // A warm start from a solve elsewhere, as in a control loop.
        let _ = general::inverse(robot, &w, &mut ws);
    }
    match k.op {
        0 => {
            if let Ok(q) = chain::inverse(cm, &k.a) {
                finite("chain::inverse", &q)?;
            }
        }
        1 => {
            if let Ok(x) = chain::forward(cm, &k.a) {
                finite("chain::forward", &x)?;
            }
        }
        2 => {
            if let Ok(s) = general::forward(robot, &k.a, &mut ws) {
                finite("general::forward", &s)?;
            }
        }
        3 => {
            if let Ok(s) = general::inverse(robot, &k.a, &mut ws) {
                finite("general::inverse", &s)?;
            }
        }
        4 => {
            // Consistent (x, q) when the inverse exists, else the raw pair (a hostile caller).
            let q = chain::inverse(cm, &k.a).unwrap_or(k.b);
            let c = conditioning::chain_conditioning(cm, &k.a, &q);
            finite_conditioning("chain_conditioning", &c)?;
        }
        5 => {
            if let Ok(s) = general::forward(robot, &k.a, &mut ws) {
                let c = conditioning::general_conditioning(robot, &s);
                finite_conditioning("general_conditioning", &c)?;
            }
        }
        6 => {
            let pose = PlatePose {
                position: k.b - robot.plate().tcp,
                rotation: Rot3::from_scaled_axis(k.rotation),
            };
            if let Ok(s) = GeneralState::new(robot, &k.a, &pose, k.tolerance) {
                finite("GeneralState::new", &s)?;
                let c = conditioning::general_conditioning(robot, &s);
                finite_conditioning("general_conditioning of GeneralState::new", &c)?;
            }
        }
        7 => {
            let model = &ctx.models[k.robot][kind_index(k.kind)];
            if let Ok(j) = model.jacobian(&k.a) {
                finite(&format!("{} jacobian", k.kind), &j)?;
            }
        }
        _ => {
            let model = &ctx.models[k.robot][kind_index(k.kind)];
            if let Ok(q) = model.inverse(&k.b) {
                finite(&format!("{} inverse", k.kind), &q)?;
                if let Ok(p) = model.forward(&q) {
                    finite(&format!("{} forward(inverse)", k.kind), &p)?;
                }
            }
        }
    }
    Ok(())
}

/// Conditioning at a singular configuration is `inf` by design (a condition number); NaN is not.
fn finite_conditioning<T: Debug>(what: &str, c: &T) -> Result<(), Problem> {
    let text = format!("{c:?}");
    if text.contains("NaN") {
        return Err(Problem::NonFinite(format!("{what}: {text}")));
    }
    Ok(())
}

fn kind_index(kind: ModelKind) -> usize {
    ModelKind::ALL
        .iter()
        .position(|k| *k == kind)
        .unwrap_or_default()
}

fn run_dynamics(ctx: &Ctx, d: &DynInput) -> Result<(), Problem> {
    let model = &ctx.models[d.robot][kind_index(d.kind)];
    if d.forward {
        if let Ok(qdd) = model.forward_dynamics(&d.q, &d.qd, &d.x) {
            finite(&format!("{} forward_dynamics", d.kind), &qdd)?;
        }
    } else if let Ok(tau) = model.inverse_dynamics(&d.q, &d.qd, &d.x) {
        finite(&format!("{} inverse_dynamics", d.kind), &tau)?;
    }
    Ok(())
}

fn cal_data(ctx: &Ctx, c: &CalInput) -> Vec<Measurement> {
    let robot = &ctx.robots[c.robot];
    let model = &ctx.chains[c.robot][1];
    let mut rng = StdRng::seed_from_u64(c.data_seed);
    let mut data = Vec::with_capacity(c.poses);
    let first = random_q(&mut rng, robot);
    // Bounded: degenerate poses may be unreachable (then the set is short or empty).
    for _ in 0..20 * c.poses {
        if data.len() == c.poses {
            break;
        }
        let mut q = random_q(&mut rng, robot);
        match c.degenerate {
            1 => q = first,
            2 => {
                q.y = first.y;
                q.z = first.z;
            }
            _ => {}
        }
        if let Ok(x) = chain::forward(model, &q) {
            let noise = near(&mut rng, &Vec3::zeros(), 1.0) * c.noise;
            data.push(Measurement::new(q, x + noise));
        }
    }
    for &(row, field, value) in &c.cells {
        if let Some(m) = data.get_mut(row) {
            match field {
                0..=2 => m.q[field as usize] = value,
                3..=5 => m.tcp[field as usize - 3] = value,
                _ => m.weight = value,
            }
        }
    }
    data
}

fn run_calibration(ctx: &Ctx, c: &CalInput) -> Result<(), Problem> {
    let data = cal_data(ctx, c);
    let nominal = &ctx.chains[c.robot][1];
    let options = CalibrationOptions {
        lm: LmOptions {
            max_iterations: c.max_iterations,
            ..LmOptions::default()
        },
        scale: if c.fixed_scale {
            ScaleMode::Fixed
        } else {
            ScaleMode::Free
        },
        register: c.register,
        ..CalibrationOptions::default()
    };
    match c.op {
        0 => {
            if let Ok(fit) = calibrate_nonparallel(&data, nominal, &options) {
                finite("calibrate_nonparallel", &fit)?;
            }
        }
        1 => {
            let direction = if c.fixed_scale {
                ParallelDirection::Given(c.direction)
            } else {
                ParallelDirection::Fit
            };
            if let Ok(fit) = calibrate_parallel(&data, nominal, direction, &options) {
                finite("calibrate_parallel", &fit)?;
            }
        }
        _ => {
            let initial = calibrate_nonparallel(&data, nominal, &options)
                .map_or_else(|_| nominal.clone(), |f| f.model);
            if let Ok(ex) = calibrate_explicit(&data, &initial, &options.lm) {
                finite("calibrate_explicit", &ex)?;
            }
        }
    }
    Ok(())
}

/// The simulation of `s`.
fn sim_config(ctx: &Ctx, s: &SimInput) -> SimulationConfig {
    let plant = &ctx.robots[s.plant];
    let model = ChainModel::nonparallel(plant);
    let mut config = SimulationConfig::with_model(&model);
    config.plant = plant.clone();
    config.feedforward = match s.feedforward {
        0 => FeedforwardModel::None,
        1 => FeedforwardModel::Paper(ctx.chains[s.plant][0].clone()),
        2 => FeedforwardModel::Nonparallel(model.clone()),
        _ => FeedforwardModel::General(plant.clone()),
    };
    let start = ctx.centres[s.plant];
    config.trajectory = TrajectorySpec::PointToPoint(PointToPoint {
        start,
        end: start + s.step,
        move_time: 0.8 * s.duration,
        hold: 0.2 * s.duration,
    });
    config.control_rate = s.control_rate;
    config.gains.kp *= s.gains[0];
    config.gains.ki *= s.gains[1];
    config.gains.kd *= s.gains[2];
    config.friction = Friction {
        viscous: [s.viscous; 3],
        coulomb: [s.coulomb; 3],
        ..config.friction
    };
    config.run.substeps = s.substeps;
    config.run.settling_time = s.settling_time;
    config.run.initial_offset = s.offset;
    config.run.force_limit = s.force_limit;
    config
}

/// Runs the simulation of `s` when its declared work fits the budget: the library's caps
/// ([`gantry_tau::simulation::run::MAX_INTEGRATION_STEPS`], 125 times the paper's run) are
/// sized for users, not for a 2 s watchdog, so a run within them but over the budget is only
/// checked through [`SimulationConfig::work`] (the caps' arithmetic on extreme numbers) and
/// counted in [`Ctx::not_run`].
fn run_simulation(ctx: &Ctx, s: &SimInput) -> Result<(), Problem> {
    let config = sim_config(ctx, s);
    let Ok(work) = config.work() else {
        return Ok(());
    };
    if work.samples.saturating_add(work.integration_steps) > ctx.simulation_budget {
        ctx.not_run.fetch_add(1, Ordering::Relaxed);
        return Ok(());
    }
    if let Ok(result) = simulate(&config) {
        for sample in &result.log.samples {
            if let Some(v) = sample.values().iter().find(|v| !v.is_finite()) {
                return Err(Problem::NonFinite(format!(
                    "simulate: log sample at t = {} holds {v} ({:?})",
                    sample.t, result.termination
                )));
            }
        }
        finite(
            &format!("simulate: summary ({:?})", result.termination),
            &result.summary,
        )?;
    }
    Ok(())
}
