//! The context every execution shares ([`Ctx`]): sample robots, corpora, the base data, the
//! work budget.

use super::corpus::{CSV_CORPUS, ROBOT_CORPUS};
use gantry_tau::calibration::{TrackBends, bend_tracks};
use gantry_tau::kinematics::chain;
use gantry_tau::math::Vec3;
use gantry_tau::robot::{ChainModel, Robot, samples};
use gantry_tau::{Model, ModelKind};
use rand::Rng;
use rand::rngs::StdRng;
use std::sync::atomic::AtomicU64;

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

/// Wall time of one unit of planner work (a grid node or a sample, per round; see
/// [`crate::more::run_plan`]) at worst, with a margin, s. Measured in a release build on the
/// 2-core machine: ≤ 2.3 µs (a 3-node helix at 900 Hz, 0.58 s: `plan.helix` execution 9695 of
/// seed 3); four times that, as the machine may be shared.
pub const SECONDS_PER_PLAN_UNIT: f64 = 8e-6;

/// The fixed inputs shared by every execution: the sample robots, their models and the corpus.
pub struct Ctx {
    /// Most work units ([`gantry_tau::simulation::Work`], samples + RK4 steps) of a simulation
    /// that is run; one that declares more is only checked
    /// ([`SimulationConfig::work`](gantry_tau::simulation::SimulationConfig::work)).
    pub simulation_budget: usize,
    /// Simulations accepted by the library but not run: their declared work is over the budget.
    pub not_run: AtomicU64,
    /// Most work units (grid nodes + samples, times rounds) of a plan that is run at its own
    /// control rate; one over it is only planned by the probe.
    pub plan_budget: usize,
    /// Plans whose probe failed (not run at their control rate).
    pub plan_probe_failed: AtomicU64,
    pub(crate) robots: Vec<Robot>,
    /// Per robot: the parallel and non-parallel chain models.
    pub(super) chains: Vec<[ChainModel; 2]>,
    /// Per robot: the three models, in [`ModelKind::ALL`] order.
    pub(super) models: Vec<[Model; 3]>,
    /// Per robot: the TCP at mid-stroke (a point inside the workspace).
    pub(crate) centres: Vec<Vec3>,
    /// The base data of the newer targets ([`crate::more`]).
    pub(crate) more: crate::more::Data,
    /// The seed files of the instrument target.
    pub(crate) instruments: crate::more::InstrumentSeeds,
    pub(super) robot_seeds: Vec<(String, String)>,
    pub(super) csv_seeds: Vec<(String, String)>,
}

impl Ctx {
    /// Loads the samples and the corpus; `hang_secs` is the watchdog's limit, from which the
    /// simulation budget follows.
    pub fn new(hang_secs: f64) -> Self {
        let mut robots: Vec<Robot> = samples::SAMPLES
            .iter()
            .map(|(n, _)| samples::load(n).expect("embedded sample is valid"))
            .collect();
        // A robot with track error maps (the LTH prototype bent by the campaign's default
        // bends): every kinematics, dynamics, simulation, export and plan case may draw it, and
        // its file seeds the robot-file mutations of the maps' fields.
        let bent = bend_tracks(&robots[0], &TrackBends::default(), 11)
            .expect("the default bends are valid");
        let bent_text = bent.to_toml_string();
        robots.push(bent);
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
        robot_seeds.push(("bent-tracks".to_owned(), bent_text));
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
        let instruments = crate::more::InstrumentSeeds::new(&robots);
        Self {
            more,
            instruments,
            simulation_budget: (HANG_MARGIN * hang_secs / SECONDS_PER_WORK_UNIT) as usize,
            not_run: AtomicU64::new(0),
            plan_budget: (HANG_MARGIN * hang_secs / SECONDS_PER_PLAN_UNIT) as usize,
            plan_probe_failed: AtomicU64::new(0),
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
