//! The dynamic-identification section of `reproduce` (the paper's future work): a plant whose
//! masses are off the nominal by 10–15 % and which has friction; the helix with the nominal
//! model's feedforward; one excitation experiment and the identification from its log; the
//! helix with the identified model's feedforward — Fig. 8 before and after.

use std::fmt::Write as _;

use anyhow::{Context, Result};
use gantry_tau::dynamics::Friction;
use gantry_tau::identification::MotionLog;
use gantry_tau::identification::{
    DesignOptions, EstimationOptions, ParameterSet, PhysicalParameters, Regressor, design,
    estimate, trajectory_condition_number,
};
use gantry_tau::robot::{FrictionParams, Robot};
use gantry_tau::simulation::{
    FeedforwardModel, Helix, Measurement, ReferenceModel, RunOptions, Sampled, SimulationConfig,
    SimulationResult, TrajectorySpec, simulate,
};
use gantry_tau_report::{control_figures, write_figure_with};
use indicatif::ProgressBar;
use serde_json::{Value, json};

use super::Args;
use crate::output::{write_log_csv, write_text};

/// The section's results: its Markdown, its JSON and a line for the text summary.
pub struct Section {
    /// The report section (Markdown, figures relative to the report directory).
    pub markdown: String,
    /// The JSON summary.
    pub json: Value,
    /// One line for the printed summary.
    pub summary: String,
}

/// Mass factors of the plant: carts, clusters (each cluster's links by one factor), plate.
const CART_FACTORS: [f64; 3] = [1.15, 0.85, 1.10];
const CLUSTER_FACTORS: [f64; 3] = [0.85, 1.15, 0.90];
const PLATE_FACTOR: f64 = 1.12;
/// The plant's friction: viscous (N s/m) and Coulomb (N) per cart.
const VISCOUS: [f64; 3] = [40.0, 55.0, 30.0];
const COULOMB: [f64; 3] = [12.0, 8.0, 15.0];

/// `nominal` with the masses off, the centre of mass at (2, −1, 3) cm and friction.
fn plant_of(nominal: &Robot) -> Result<Robot> {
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
    Ok(Robot::new(p)?)
}

/// The cart friction of a robot file's `[friction]` section (none without one).
fn friction_of(robot: &Robot) -> Friction {
    robot
        .params()
        .friction
        .map(|f| Friction::from(&f))
        .unwrap_or_default()
}

/// The helix (`args.duration`) on `plant` with the general model of `model` (plus its
/// `[friction]`) as the feedforward and the nominal's IK as the reference.
fn helix(plant: &Robot, nominal: &Robot, model: &Robot, args: &Args) -> Result<SimulationResult> {
    let cfg = SimulationConfig {
        plant: plant.clone(),
        friction: friction_of(plant),
        reference: ReferenceModel::General(nominal.clone()),
        feedforward: FeedforwardModel::General(model.clone()),
        feedforward_friction: model.params().friction,
        trajectory: TrajectorySpec::Helix(Helix {
            duration: args.duration,
            ..Helix::default()
        }),
        ..SimulationConfig::default()
    };
    simulate(&cfg)?.completed().context("helix")
}

/// Runs the section on the nominal robot `nominal` (the control experiment's plant) and writes
/// its files into `out/identification`.
pub fn section(nominal: &Robot, args: &Args, bar: &ProgressBar) -> Result<Section> {
    let dir = args.out.join("identification");
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let plant = plant_of(nominal)?;
    write_text(&dir.join("plant.toml"), &plant.to_toml_string())?;
    let plot = args.plot.options()?;

    bar.set_message("dynamic identification: helix with the nominal feedforward");
    let before = helix(&plant, nominal, nominal, args)?;

    bar.set_message("dynamic identification: excitation design");
    let set = ParameterSet::default();
    let options = DesignOptions {
        candidates: 12,
        iterations: 60,
        ..DesignOptions::default()
    };
    let excitation = design(nominal, set, &options).context("excitation design")?;
    let helix_condition =
        trajectory_condition_number(nominal, set, &Helix::default(), 2.0, 4.0, 250)?;

    bar.set_message("dynamic identification: excitation experiment and identification");
    let measurement = Measurement {
        position_noise: 1e-6,
        force_noise: 1.0,
        seed: args.seed,
        ..Measurement::default()
    };
    let experiment = simulate(&SimulationConfig {
        plant: plant.clone(),
        friction: friction_of(&plant),
        reference: ReferenceModel::General(nominal.clone()),
        feedforward: FeedforwardModel::General(nominal.clone()),
        trajectory: TrajectorySpec::Sampled(Sampled::new(
            excitation.trajectory.to_sampled(100.0)?,
        )?),
        run: RunOptions {
            measurement,
            ..RunOptions::default()
        },
        ..SimulationConfig::default()
    })?
    .completed()
    .context("excitation experiment")?;
    write_log_csv(&dir.join("excitation.csv"), &experiment.log, args.log_every)?;
    let log = MotionLog {
        time: experiment.log.samples.iter().map(|s| s.t).collect(),
        q: experiment
            .log
            .samples
            .iter()
            .map(|s| s.q_measured)
            .collect(),
        tau: experiment
            .log
            .samples
            .iter()
            .map(|s| s.tau_measured)
            .collect(),
    };
    let regressor = Regressor::new(nominal, set);
    let id = estimate(
        &regressor,
        &log,
        &EstimationOptions {
            force_noise: Some([1.0; 3]),
            ..EstimationOptions::default()
        },
    )
    .context("identification")?;
    let identified = id.robot(&regressor, &format!("{}-identified", nominal.params().name))?;
    write_text(&dir.join("identified.toml"), &identified.to_toml_string())?;

    bar.set_message("dynamic identification: helix with the identified feedforward");
    let after = helix(&plant, nominal, &identified, args)?;
    for (result, stem, label) in [
        (&before, "fig8_nominal", "nominal"),
        (&after, "fig8_identified", "identified"),
    ] {
        let [_, (fig8, _), _] = control_figures(&result.log, label);
        write_figure_with(&fig8, &dir.join(stem), &plot)?;
    }

    let names = regressor.parameters();
    let truth = id
        .base
        .of(&regressor.parameters_of(&PhysicalParameters::of(&plant)));
    let mut table = String::from(
        "| base parameter | unit | nominal | true | identified | σ | (identified − true)/σ |\n\
         |---|---|---|---|---|---|---|\n",
    );
    let formulas = id.base.formulas(names);
    let mut worst = 0.0_f64;
    for (j, &i) in id.base.independent.iter().enumerate() {
        let z = (id.estimate[j] - truth[j]) / id.sigma[j];
        worst = worst.max(z.abs());
        let _ = writeln!(
            table,
            "| {} | {} | {:.4} | {:.4} | {:.4} | {:.2e} | {:+.2} |",
            formulas[j],
            names[i].unit(),
            id.prior[j],
            truth[j],
            id.estimate[j],
            id.sigma[j],
            z
        );
    }
    let (b, a) = (&before.summary, &after.summary);
    let mut md = String::new();
    let _ = writeln!(
        md,
        "## Dynamic identification (the paper's future work)\n\n\
         The paper ends with \"dynamic calibration of the Gantry-Tau PKM will be done\". Here the \
         plant is the control experiment's robot with its masses off — carts +15/−15/+10 %, link \
         clusters −15/+15/−10 %, plate +12 % with its centre of mass at (2, −1, 3) cm — and cart \
         friction (viscous {VISCOUS:?} N s/m, Coulomb {COULOMB:?} N), \
         `identification/plant.toml`. The controller uses the nominal robot's general model for \
         the reference (exact geometry, so that only the dynamic parameters differ).\n\n\
         1. The helix ({dur} s) with the nominal model's feedforward: PID force RMS \
         **{b_rms:.2} N** (max {b_max:.1} N).\n\
         2. One excitation experiment: Fourier series of 0.2 Hz per axis (5 harmonics, phases \
         chosen for the regressor's condition number: **{cond:.0}** against {helix_cond:.0} for \
         one turn of the helix), 20 s in closed loop with the nominal feedforward, 1 µm position \
         noise seen by the controller and 1 N force noise in the log \
         (`identification/excitation.csv`, {every}; the identification uses every sample).\n\
         3. Identification from that log ({eq} equations, rank {rank} of {p}, condition number \
         {idcond:.0}): zero-phase Butterworth filters, central differences, the zero-order-hold \
         correction, parallel filtering at 10 Hz, weighted least squares with σ's from the known \
         noise — `identification/identified.toml`. Largest deviation from the truth: \
         {worst:.2}σ.\n\
         4. The helix with the identified model's feedforward (general model plus its \
         friction): PID force RMS **{a_rms:.3} N** (max {a_max:.2} N), {pct:.2} % of step 1.\n",
        dur = args.duration,
        every = crate::output::every_nth(args.log_every),
        b_rms = b.pid_force_rms_overall,
        b_max = b.pid_force_max_overall,
        cond = excitation.condition_number,
        helix_cond = helix_condition,
        eq = id.equations,
        rank = id.base.rank(),
        p = names.len(),
        idcond = id.condition_number,
        a_rms = a.pid_force_rms_overall,
        a_max = a.pid_force_max_overall,
        pct = 100.0 * a.pid_force_rms_overall / b.pid_force_rms_overall,
    );
    md.push_str(&table);
    md.push_str(
        "\nFig. 8 before (nominal feedforward) and after (identified feedforward):\n\n\
         ![Fig. 8 nominal](identification/fig8_nominal.png)\n\n\
         ![Fig. 8 identified](identification/fig8_identified.png)\n\n",
    );
    let json = json!({
        "pid_force_rms_nominal_n": b.pid_force_rms_overall,
        "pid_force_rms_identified_n": a.pid_force_rms_overall,
        "excitation_condition_number": excitation.condition_number,
        "helix_condition_number": helix_condition,
        "rank": id.base.rank(),
        "parameters": names.len(),
        "worst_deviation_sigma": worst,
    });
    let summary = format!(
        "dynamic identification: helix PID force RMS {:.2} N with the nominal feedforward, {:.3} N with the identified one (excitation condition number {:.0}, helix {:.0})",
        b.pid_force_rms_overall,
        a.pid_force_rms_overall,
        excitation.condition_number,
        helix_condition
    );
    Ok(Section {
        markdown: md,
        json,
        summary,
    })
}
