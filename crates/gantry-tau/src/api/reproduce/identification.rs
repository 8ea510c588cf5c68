//! The dynamic-identification section of `reproduce` (the paper's future work): a plant whose
//! masses are off the nominal by 10–15 % and which has friction; the helix with the nominal
//! model's feedforward; one excitation experiment and the identification from its log; the
//! helix with the identified model's feedforward — Fig. 8 before and after.
//!
//! Re-implements what `api::identify` (the excitation design, the estimation from a log) and
//! `api::simulate` (the helix and excitation runs) do; switch to them once they exist.

use serde::Serialize;

use super::{Progress, ReproduceError, ReproduceRequest, push, step};
use crate::api::OutputFile;
use crate::dynamics::Friction;
use crate::identification::{
    DesignOptions, EstimationOptions, Identification, MotionLog, ParameterSet, PhysicalParameters,
    Regressor, design, estimate, trajectory_condition_number,
};
use crate::robot::{FrictionParams, Robot};
use crate::simulation::{
    FeedforwardModel, Helix, Measurement, ReferenceModel, RunOptions, Sampled, SimulationConfig,
    SimulationError, SimulationLog, SimulationResult, Summary, TrajectorySpec, simulate,
};

/// The directory (in the report directory) of this section's files.
pub const DIR: &str = "identification";

/// Mass factors of the plant: carts, clusters (each cluster's links by one factor), plate.
const CART_FACTORS: [f64; 3] = [1.15, 0.85, 1.10];
const CLUSTER_FACTORS: [f64; 3] = [0.85, 1.15, 0.90];
const PLATE_FACTOR: f64 = 1.12;
/// The plant's viscous friction per cart, N s/m.
pub const VISCOUS: [f64; 3] = [40.0, 55.0, 30.0];
/// The plant's Coulomb friction per cart, N.
pub const COULOMB: [f64; 3] = [12.0, 8.0, 15.0];

/// One identified base parameter against its nominal and true values.
#[derive(Debug, Clone, Serialize)]
pub struct BaseParameterRow {
    /// The combination in words (`docs/dynamics.md`).
    pub formula: String,
    /// Its unit.
    pub unit: String,
    /// The nominal robot's value (the prior).
    pub nominal: f64,
    /// The plant's value.
    pub truth: f64,
    /// The identified value.
    pub identified: f64,
    /// Its standard deviation.
    pub sigma: f64,
    /// (identified − true)/σ.
    pub deviation_sigma: f64,
}

/// The section's results (`dynamic_identification` of the JSON).
#[derive(Debug, Clone, Serialize)]
pub struct IdentificationSection {
    /// PID force RMS after settling on the helix with the nominal feedforward, N.
    #[serde(rename = "pid_force_rms_nominal_n")]
    pub pid_force_rms_nominal: f64,
    /// The same with the identified model's feedforward, N.
    #[serde(rename = "pid_force_rms_identified_n")]
    pub pid_force_rms_identified: f64,
    /// Condition number of the designed excitation's regressor.
    pub excitation_condition_number: f64,
    /// Condition number of one turn of the helix.
    pub helix_condition_number: f64,
    /// Rank of the base parameters.
    pub rank: usize,
    /// Parameters of the set.
    pub parameters: usize,
    /// Largest |identified − true|/σ.
    pub worst_deviation_sigma: f64,
    /// The helix's summary with the nominal feedforward.
    #[serde(skip)]
    pub before: Summary,
    /// The helix's summary with the identified feedforward.
    #[serde(skip)]
    pub after: Summary,
    /// Equations of the identification.
    #[serde(skip)]
    pub equations: usize,
    /// Condition number of the identification.
    #[serde(skip)]
    pub condition_number: f64,
    /// The base parameters.
    #[serde(skip)]
    pub table: Vec<BaseParameterRow>,
    /// The helix's log with the nominal feedforward (Fig. 8 before).
    #[serde(skip)]
    pub before_log: SimulationLog,
    /// The helix's log with the identified feedforward (Fig. 8 after).
    #[serde(skip)]
    pub after_log: SimulationLog,
}

/// `nominal` with the masses off, the centre of mass at (2, −1, 3) cm and friction.
fn plant_of(nominal: &Robot) -> Result<Robot, ReproduceError> {
    let mut p = nominal.params().clone();
    p.name = format!("{}-masses-off", p.name);
    p.description = "reproduce: the nominal robot with carts +15/−15/+10 %, link clusters \
                     −15/+15/−10 %, plate +12 % with its centre of mass at (2, −1, 3) cm, and \
                     cart friction"
        .to_owned();
    for (t, f) in p.tracks.iter_mut().zip(CART_FACTORS) {
        t.cart_mass *= f;
    }
    for l in &mut p.links {
        l.mass *= CLUSTER_FACTORS[l.chain - 1];
    }
    p.plate.mass *= PLATE_FACTOR;
    p.plate.com = [0.02, -0.01, 0.03];
    p.friction = Some(FrictionParams {
        viscous: VISCOUS,
        coulomb: COULOMB,
        offset: [0.0; 3],
        smoothing_velocity: 1e-3,
    });
    step(Robot::new(p), None)
}

/// The cart friction of a robot file's `[friction]` section (none without one).
fn friction_of(robot: &Robot) -> Friction {
    robot
        .params()
        .friction
        .map(|f| Friction::from(&f))
        .unwrap_or_default()
}

/// `simulate`'s result, completed (`context` for a run that diverged).
fn completed(
    r: Result<SimulationResult, SimulationError>,
    context: &'static str,
) -> Result<SimulationResult, ReproduceError> {
    step(step(r, None)?.completed(), Some(context))
}

/// The helix (`duration`, s) on `plant` with the general model of `model` (plus its
/// `[friction]`) as the feedforward and the nominal's IK as the reference.
fn helix(
    plant: &Robot,
    nominal: &Robot,
    model: &Robot,
    duration: f64,
) -> Result<SimulationResult, ReproduceError> {
    let cfg = SimulationConfig {
        plant: plant.clone(),
        friction: friction_of(plant),
        reference: ReferenceModel::General(nominal.clone()),
        feedforward: FeedforwardModel::General(model.clone()),
        feedforward_friction: model.params().friction,
        trajectory: TrajectorySpec::Helix(Helix {
            duration,
            ..Helix::default()
        }),
        ..SimulationConfig::default()
    };
    completed(simulate(&cfg), "helix")
}

/// The excitation experiment's log as the identification's input (measured q and τ).
fn motion_log(log: &SimulationLog) -> MotionLog {
    MotionLog {
        time: log.samples.iter().map(|s| s.t).collect(),
        q: log.samples.iter().map(|s| s.q_measured).collect(),
        tau: log.samples.iter().map(|s| s.tau_measured).collect(),
    }
}

/// Runs the section on the control experiment's plant (`request.plant`, here the nominal);
/// its files go into `files` under [`DIR`].
///
/// # Errors
/// The plant's, a run's (a diverged run included), the design's or the identification's.
pub fn run(
    request: &ReproduceRequest<'_>,
    files: &mut Vec<OutputFile>,
) -> Result<(IdentificationSection, Robot, Robot), ReproduceError> {
    let (nominal, o) = (&request.plant, &request.options);
    let plant = plant_of(nominal)?;
    push(files, format!("{DIR}/plant.toml"), plant.to_toml_string());

    request.report(Progress::Step(
        "dynamic identification: helix with the nominal feedforward",
    ));
    let before = helix(&plant, nominal, nominal, o.duration)?;

    request.report(Progress::Step("dynamic identification: excitation design"));
    let set = ParameterSet::default();
    let options = DesignOptions {
        candidates: 12,
        iterations: 60,
        ..DesignOptions::default()
    };
    let excitation = step(design(nominal, set, &options), Some("excitation design"))?;
    let helix_condition = step(
        trajectory_condition_number(nominal, set, &Helix::default(), 2.0, 4.0, 250),
        None,
    )?;

    request.report(Progress::Step(
        "dynamic identification: excitation experiment and identification",
    ));
    let experiment = excitation_experiment(&plant, nominal, &excitation.trajectory, o.seed)?;
    push(
        files,
        format!("{DIR}/excitation.csv"),
        crate::api::simulate::log_csv(&experiment.log, o.log_every.get()).0,
    );
    let regressor = Regressor::new(nominal, set);
    let (id, identified) = identify(&regressor, nominal, &experiment.log)?;
    push(
        files,
        format!("{DIR}/identified.toml"),
        identified.to_toml_string(),
    );

    request.report(Progress::Step(
        "dynamic identification: helix with the identified feedforward",
    ));
    let after = helix(&plant, nominal, &identified, o.duration)?;
    let table = base_table(&regressor, &id, &plant);
    let worst = table
        .iter()
        .fold(0.0_f64, |w, r| w.max(r.deviation_sigma.abs()));
    let section = IdentificationSection {
        pid_force_rms_nominal: before.summary.pid_force_rms_overall,
        pid_force_rms_identified: after.summary.pid_force_rms_overall,
        excitation_condition_number: excitation.condition_number,
        helix_condition_number: helix_condition,
        rank: id.base.rank(),
        parameters: regressor.parameters().len(),
        worst_deviation_sigma: worst,
        before: before.summary,
        after: after.summary,
        equations: id.equations,
        condition_number: id.condition_number,
        table,
        before_log: before.log,
        after_log: after.log,
    };
    Ok((section, identified, plant))
}

/// The excitation experiment: `trajectory` sampled at 100 Hz, in closed loop on `plant` with
/// the nominal's general model as reference and feedforward, 1 µm position noise seen by the
/// controller and 1 N force noise in the log (noise seed `seed`).
///
/// # Errors
/// The sampling's or the run's (a diverged run included).
fn excitation_experiment(
    plant: &Robot,
    nominal: &Robot,
    trajectory: &crate::identification::FourierExcitation,
    seed: u64,
) -> Result<SimulationResult, ReproduceError> {
    let measurement = Measurement {
        position_noise: 1e-6,
        force_noise: 1.0,
        seed,
        ..Measurement::default()
    };
    let sampled = step(trajectory.to_sampled(100.0), None)?;
    completed(
        simulate(&SimulationConfig {
            plant: plant.clone(),
            friction: friction_of(plant),
            reference: ReferenceModel::General(nominal.clone()),
            feedforward: FeedforwardModel::General(nominal.clone()),
            trajectory: TrajectorySpec::Sampled(step(Sampled::new(sampled), None)?),
            run: RunOptions {
                measurement,
                ..RunOptions::default()
            },
            ..SimulationConfig::default()
        }),
        "excitation experiment",
    )
}

/// The identification from the excitation experiment's `log` (1 N force noise) and the
/// identified robot (`nominal` with the identified dynamic parameters).
///
/// # Errors
/// The identification's or the identified robot's.
fn identify(
    regressor: &Regressor,
    nominal: &Robot,
    log: &SimulationLog,
) -> Result<(Identification, Robot), ReproduceError> {
    let id = step(
        estimate(
            regressor,
            &motion_log(log),
            &EstimationOptions {
                force_noise: Some([1.0; 3]),
                ..EstimationOptions::default()
            },
        ),
        Some("identification"),
    )?;
    let identified = step(
        id.robot(regressor, &format!("{}-identified", nominal.params().name)),
        None,
    )?;
    Ok((id, identified))
}

/// The identified base parameters against the nominal (the prior) and `plant`'s values.
fn base_table(regressor: &Regressor, id: &Identification, plant: &Robot) -> Vec<BaseParameterRow> {
    let names = regressor.parameters();
    let truth = id
        .base
        .of(&regressor.parameters_of(&PhysicalParameters::of(plant)));
    let formulas = id.base.formulas(names);
    id.base
        .independent
        .iter()
        .enumerate()
        .map(|(j, &i)| BaseParameterRow {
            formula: formulas[j].clone(),
            unit: names[i].unit().to_string(),
            nominal: id.prior[j],
            truth: truth[j],
            identified: id.estimate[j],
            sigma: id.sigma[j],
            deviation_sigma: (id.estimate[j] - truth[j]) / id.sigma[j],
        })
        .collect()
}
