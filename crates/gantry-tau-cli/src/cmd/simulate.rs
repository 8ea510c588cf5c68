//! `gantry-tau simulate`: trajectory tracking (the paper's helix, a point-to-point move, a
//! straight line or a trajectory file) with inverse-dynamics feedforward and a PID per cart on
//! the general-model plant [Dressler2007, Sec. III-B, Figs. 6–8].

mod controller_model;
mod trajectory_file;

use std::num::NonZeroUsize;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use gantry_tau::Model;
use gantry_tau::dynamics::Friction;
use gantry_tau::identification::{DesignOptions, ParameterSet, design};
use gantry_tau::math::Vec3;
use gantry_tau::robot::{ChainModel, Robot};
use gantry_tau::simulation::{
    FeedforwardModel, Helix, JointTrajectory, Measurement, PidGains, PointToPoint, RunOptions,
    Sampled, SimulationConfig, SimulationResult, StraightLine, Termination, Trajectory,
    TrajectorySpec, simulate,
};
use gantry_tau_report::{control_figures, write_figure};

use crate::common::{ModelKind, check_range, load_robot, model_kind, num, parse_vec3};
use crate::output::{DEFAULT_LOG_EVERY, every_nth, write_log_csv};

/// Which inverse dynamic model the feedforward uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum FeedforwardKind {
    /// The paper's model, eqs. (11)–(14) (parallel tracks along the mean direction).
    Paper,
    /// The paper's model with the gravity vector G as printed in eq. (11) (errata T1/T2).
    PaperPrinted,
    /// The non-parallel point-mass model.
    Nonparallel,
    /// The exact general model of `--model-robot`.
    General,
    /// No feedforward (PID only).
    None,
}

/// The built-in trajectories of `--trajectory`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum TrajectoryKind {
    /// The paper's helix (`--centre`, `--radius`, `--pitch`, `--period`, `--ramp`, `--duration`).
    Helix,
    /// A rest-to-rest quintic move from `--start` to `--end` in `--move-time`, then `--hold`.
    PointToPoint,
    /// A straight line from `--start` to `--end` at `--speed`, ramped over `--ramp` at each end.
    Line,
    /// The excitation for dynamic identification designed on `--model-robot` (as `identify
    /// design` with its defaults: Fourier series of 0.2 Hz per axis around `--centre`,
    /// `--duration`, default 20 s).
    Excitation,
}

/// Options of `gantry-tau simulate` (boxed: the option set is large).
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The options.
    #[command(flatten)]
    pub options: Box<Options>,
}

/// The options of `gantry-tau simulate`.
#[derive(Debug, clap::Args)]
pub struct Options {
    /// The "true" robot simulated by its general model: robot file or sample name (the
    /// Sec. II-D test robot, whose plate tilts, by default).
    #[arg(long, default_value = "sec2d-test")]
    pub robot: String,
    /// The plant's dynamics when they differ from `--robot`'s (e.g. masses off and a
    /// `[friction]`): a robot file or sample name simulated instead of `--robot`, whose
    /// geometry still builds the calibrated controller model. Its `[friction]` is the plant's
    /// friction unless `--friction-viscous`/`--friction-coulomb` are given.
    #[arg(long)]
    pub plant: Option<String>,
    /// The robot the controller believes in (reference and feedforward models are built from
    /// it): a robot file, a sample name, or `calibrated`, the non-parallel model calibrated on
    /// a synthetic measurement campaign of `--robot` (seed 2), as `reproduce` does.
    #[arg(long, default_value = controller_model::CALIBRATED)]
    pub model_robot: String,
    /// Feedforward model.
    #[arg(long, value_enum, default_value_t = FeedforwardKind::Paper)]
    pub feedforward: FeedforwardKind,
    /// Robot whose dynamics the feedforward uses (default: `--model-robot`): the `general`
    /// feedforward its general model (pass the plant's robot for the exact-model check), the
    /// chain feedforwards its masses on the reference's geometry; its `[friction]` (e.g. from
    /// `gantry-tau identify --out`) is added on the reference velocity.
    #[arg(long)]
    pub feedforward_robot: Option<String>,
    /// Kinematic model for the reference (IK); the chain feedforwards use the same chain model
    /// (the non-parallel one when this is `general`).
    #[arg(long, default_value_t = ModelKind::Nonparallel, value_parser = model_kind())]
    pub reference_model: ModelKind,
    /// The trajectory: the paper's helix, a point-to-point move or a straight line.
    #[arg(long, value_enum, default_value_t = TrajectoryKind::Helix, conflicts_with = "trajectory_file")]
    pub trajectory: TrajectoryKind,
    /// A trajectory file (CSV, `#` comments): columns `t,x,y,z` (s; TCP, robot frame, m) with
    /// optional `vx,vy,vz` (m/s) and `ax,ay,az` (m/s²), or `t,q1,q2,q3` (cart positions, m)
    /// with optional `qd1,qd2,qd3` and `qdd1,qdd2,qdd3`. Times must increase strictly; the run
    /// starts at the first. Interpolated by quintic Hermite polynomials; missing velocities and
    /// accelerations from the natural cubic spline through the positions, missing accelerations
    /// alone from three-point differences of the velocities. Cart samples are mapped to the
    /// TCP by the forward kinematics of the controller's reference model.
    #[arg(long, value_name = "F.csv")]
    pub trajectory_file: Option<PathBuf>,
    /// Point-to-point and line: start X,Y,Z (robot frame, m).
    #[arg(long, default_value = "0.75,2.3,-0.7", allow_hyphen_values = true)]
    pub start: String,
    /// Point-to-point and line: end X,Y,Z (robot frame, m).
    #[arg(long, default_value = "0.95,2.4,-0.6", allow_hyphen_values = true)]
    pub end: String,
    /// Point-to-point: duration of the move (s).
    #[arg(long, default_value_t = 2.0)]
    pub move_time: f64,
    /// Point-to-point: time at rest at the end (s).
    #[arg(long, default_value_t = 1.0)]
    pub hold: f64,
    /// Line: cruise speed (m/s).
    #[arg(long, default_value_t = 0.2)]
    pub speed: f64,
    /// Helix centre X,Y,Z (m).
    #[arg(long, default_value = "0.75,2.3,-0.7", allow_hyphen_values = true)]
    pub centre: String,
    /// Helix radius (m).
    #[arg(long, default_value_t = 0.2)]
    pub radius: f64,
    /// Helix rise per turn along z (m).
    #[arg(long, default_value_t = 0.1, allow_hyphen_values = true)]
    pub pitch: f64,
    /// Helix period of one turn at full speed (s).
    #[arg(long, default_value_t = 4.0)]
    pub period: f64,
    /// Helix: smooth start from rest; line: ramp at each end (s) [default: 2 for the helix,
    /// 0.5 for the line].
    #[arg(long)]
    pub ramp: Option<f64>,
    /// Helix: duration (s) [default: 20]. The other trajectories last as long as they take.
    #[arg(long)]
    pub duration: Option<f64>,
    /// Control rate (Hz).
    #[arg(long, default_value_t = 1000.0)]
    pub control_rate: f64,
    /// RK4 sub-steps per control period.
    #[arg(long, default_value_t = 4)]
    pub substeps: usize,
    /// PID proportional gain (N/m); default: poles at -30 rad/s for 30 kg.
    #[arg(long)]
    pub kp: Option<f64>,
    /// PID integral gain (N/(m s)).
    #[arg(long)]
    pub ki: Option<f64>,
    /// PID derivative gain (N s/m).
    #[arg(long)]
    pub kd: Option<f64>,
    /// Time constant of the derivative filter (s).
    #[arg(long)]
    pub derivative_filter: Option<f64>,
    /// Output limit of the PID and its anti-windup (N).
    #[arg(long)]
    pub pid_limit: Option<f64>,
    /// Plant cart friction, viscous (N s/m): one value or three comma-separated.
    #[arg(long, default_value = "0")]
    pub friction_viscous: String,
    /// Plant cart friction, Coulomb (N): one value or three comma-separated.
    #[arg(long, default_value = "0")]
    pub friction_coulomb: String,
    /// Measurement noise on the cart positions the controller sees and the log records
    /// (standard deviation, m).
    #[arg(long, default_value_t = 0.0)]
    pub position_noise: f64,
    /// Measurement noise on the logged drive forces (standard deviation, N; not applied).
    #[arg(long, default_value_t = 0.0)]
    pub force_noise: f64,
    /// Encoder resolution of the measured positions (m; 0: none).
    #[arg(long, default_value_t = 0.0)]
    pub encoder_resolution: f64,
    /// Control delay in whole samples.
    #[arg(long, default_value_t = 0)]
    pub delay: usize,
    /// Seed of the measurement noise.
    #[arg(long, default_value_t = 0)]
    pub noise_seed: u64,
    /// Limit of the total force per cart (N).
    #[arg(long, default_value_t = RunOptions::default().force_limit)]
    pub force_limit: f64,
    /// Initial cart offset from the reference (m): one value or three comma-separated
    /// (e.g. 0.001 for the paper's start-up oscillations).
    #[arg(long, default_value = "0", allow_hyphen_values = true)]
    pub initial_offset: String,
    /// Start of the summary window (s), in [0, duration) [default: 5, or half the duration
    /// when the run is not longer than 5 s].
    #[arg(long, allow_hyphen_values = true)]
    pub settling_time: Option<f64>,
    /// Stop when a cart's tracking error exceeds this (m).
    #[arg(long, default_value_t = RunOptions::default().divergence.max_tracking_error)]
    pub max_tracking_error: f64,
    /// Write the time series (simulation.csv), the summary (summary.json) and the plots
    /// (Fig. 7, Fig. 8, TCP error; SVG and PNG) into this directory, with `manifest.txt`
    /// listing them: the next run removes exactly those files; a non-empty directory without a
    /// manifest is refused (as `reproduce --out`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// With --out: write every N-th control sample into simulation.csv (1: every sample); the
    /// figures and the summary use every sample [default: 20, 50 Hz at 1 kHz].
    #[arg(long, value_name = "N", value_parser = crate::output::parse_log_every)]
    pub log_every: Option<NonZeroUsize>,
    /// Print the summary as JSON (forces in N, errors in mm, times in s; `docs/json.md`).
    #[arg(long)]
    pub json: bool,
}

/// The name of `kind` as `--feedforward` takes it (`paper-printed`).
fn feedforward_name(kind: FeedforwardKind) -> String {
    clap::ValueEnum::to_possible_value(&kind).map_or_else(String::new, |v| v.get_name().to_owned())
}

/// One number for all three carts, or three comma-separated numbers.
fn parse_per_cart(s: &str, what: &str) -> Result<Vec3> {
    if s.contains(',') {
        parse_vec3(s).with_context(|| what.to_owned())
    } else {
        let v: f64 = s
            .trim()
            .parse()
            .with_context(|| format!("{what}: `{s}` is not a number"))?;
        if !v.is_finite() {
            bail!("{what}: `{s}` is not finite");
        }
        Ok(Vec3::repeat(v))
    }
}

/// TCP error RMS (m) above which the text output says where it comes from.
const LARGE_TCP_ERROR: f64 = 1e-3;

/// Most RK4 substeps per control period (`--substeps`).
pub const MAX_SUBSTEPS: usize = 1000;
/// Most RK4 steps of one run (samples × substeps): 125 times the default run's 80 000.
pub const MAX_STEPS: f64 = 1e7;

/// `--settling-time`, or its default: 5 s, or half the duration when the run is not longer.
fn settling_time(args: &Options, duration: f64) -> f64 {
    let default = if duration > 5.0 { 5.0 } else { 0.5 * duration };
    args.settling_time.unwrap_or(default)
}

/// The option checks the library leaves to the caller: work bounds, settling time, friction.
fn check_options(args: &Options, duration: f64) -> Result<()> {
    if args.substeps == 0 || args.substeps > MAX_SUBSTEPS {
        bail!(
            "--substeps must be in [1, {MAX_SUBSTEPS}] (got {})",
            args.substeps
        );
    }
    check_range("duration", duration, f64::MIN_POSITIVE, f64::MAX)?;
    check_range(
        "--control-rate",
        args.control_rate,
        f64::MIN_POSITIVE,
        f64::MAX,
    )?;
    let steps = (duration * args.control_rate).ceil() * args.substeps as f64;
    if !(steps <= MAX_STEPS) {
        bail!(
            "duration × --control-rate × --substeps = {} integration steps exceed the limit of {}",
            num(steps),
            num(MAX_STEPS)
        );
    }
    let settling = settling_time(args, duration);
    if !(settling.is_finite() && settling >= 0.0 && settling < duration) {
        bail!(
            "--settling-time must be in [0, duration = {}) (got {})",
            num(duration),
            num(settling)
        );
    }
    for (what, s) in [
        ("--friction-viscous", &args.friction_viscous),
        ("--friction-coulomb", &args.friction_coulomb),
    ] {
        let v = parse_per_cart(s, what)?;
        if v.iter().any(|c| *c < 0.0) {
            bail!("{what} must be >= 0 (got {s})");
        }
    }
    Ok(())
}

/// The trajectory of `--trajectory` / `--trajectory-file`; cart samples are mapped by
/// `reference` (the controller's reference model).
fn trajectory(args: &Options, reference: &Model, model_robot: &Robot) -> Result<TrajectorySpec> {
    if let Some(path) = &args.trajectory_file {
        if args.duration.is_some() || args.ramp.is_some() {
            bail!("--duration and --ramp do not apply to --trajectory-file (it has its times)");
        }
        let (space, data) = trajectory_file::read(path)?;
        let context = || format!("{}", path.display());
        let samples = Sampled::new(data).with_context(context)?;
        return Ok(match space {
            trajectory_file::Space::Tcp => TrajectorySpec::Sampled(samples),
            trajectory_file::Space::Carts => TrajectorySpec::Joint(Box::new(
                JointTrajectory::new(samples, reference.clone()).with_context(context)?,
            )),
        });
    }
    if !matches!(
        args.trajectory,
        TrajectoryKind::Helix | TrajectoryKind::Excitation
    ) && args.duration.is_some()
    {
        bail!(
            "--duration applies to the helix; a point-to-point move lasts --move-time + --hold, a line its length / --speed + --ramp"
        );
    }
    let spec = match args.trajectory {
        TrajectoryKind::Helix => TrajectorySpec::Helix(Helix {
            centre: parse_vec3(&args.centre).context("--centre")?,
            radius: args.radius,
            pitch: args.pitch,
            period: args.period,
            duration: args.duration.unwrap_or(20.0),
            ramp: args.ramp.unwrap_or(2.0),
        }),
        TrajectoryKind::PointToPoint => {
            if args.ramp.is_some() {
                bail!("--ramp applies to the helix and the line, not to a point-to-point move");
            }
            TrajectorySpec::PointToPoint(PointToPoint {
                start: parse_vec3(&args.start).context("--start")?,
                end: parse_vec3(&args.end).context("--end")?,
                move_time: args.move_time,
                hold: args.hold,
            })
        }
        TrajectoryKind::Excitation => {
            if args.ramp.is_some() {
                bail!("--ramp does not apply to the excitation (it fades in over 1 s)");
            }
            let Model::General(robot) =
                Model::new(model_robot, gantry_tau::model::ModelKind::General)?
            else {
                bail!("the excitation is designed on the general model");
            };
            let options = DesignOptions {
                centre: parse_vec3(&args.centre).context("--centre")?,
                duration: args.duration.unwrap_or(20.0),
                ..DesignOptions::default()
            };
            let design = design(&robot, ParameterSet::default(), &options)
                .context("designing the excitation")?;
            TrajectorySpec::Sampled(Sampled::new(
                design
                    .trajectory
                    .to_sampled(args.control_rate.min(1000.0))
                    .context("sampling the excitation")?,
            )?)
        }
        TrajectoryKind::Line => TrajectorySpec::StraightLine(StraightLine {
            start: parse_vec3(&args.start).context("--start")?,
            end: parse_vec3(&args.end).context("--end")?,
            speed: args.speed,
            ramp: args.ramp.unwrap_or(0.5),
        }),
    };
    spec.validate()?;
    Ok(spec)
}

/// The configuration described by `args`, with the reference model built from `model_robot`.
fn config(
    args: &Options,
    plant: Robot,
    model_robot: &Robot,
    ff_robot: Option<Robot>,
) -> Result<SimulationConfig> {
    let reference = Model::new(model_robot, args.reference_model)?;
    let trajectory = trajectory(args, &reference, model_robot)?;
    let duration = trajectory.duration();
    check_options(args, duration)?;
    // The per-chain feedforwards use the reference's chain model (the non-parallel one of a
    // general reference).
    let chain_model = match &reference {
        Model::Chain(m) => m.clone(),
        Model::General(r) => ChainModel::nonparallel(r),
    };
    // The chain feedforwards take the feedforward robot's masses on the reference's geometry.
    let chain_model = match &ff_robot {
        Some(r) => chain_model
            .with_masses(*ChainModel::nonparallel(r).masses())
            .context("--feedforward-robot masses")?,
        None => chain_model,
    };
    let feedforward_friction = ff_robot.as_ref().and_then(|r| r.params().friction);
    let feedforward = match args.feedforward {
        FeedforwardKind::Paper => FeedforwardModel::Paper(chain_model),
        FeedforwardKind::PaperPrinted => FeedforwardModel::PaperPrinted(chain_model),
        FeedforwardKind::Nonparallel => FeedforwardModel::Nonparallel(chain_model),
        FeedforwardKind::General => {
            FeedforwardModel::General(ff_robot.unwrap_or_else(|| model_robot.clone()))
        }
        FeedforwardKind::None => FeedforwardModel::None,
    };
    let d = PidGains::default();
    let gains = PidGains {
        kp: args.kp.unwrap_or(d.kp),
        ki: args.ki.unwrap_or(d.ki),
        kd: args.kd.unwrap_or(d.kd),
        derivative_filter: args.derivative_filter.unwrap_or(d.derivative_filter),
        output_limit: args.pid_limit.unwrap_or(d.output_limit),
    };
    let viscous = parse_per_cart(&args.friction_viscous, "--friction-viscous")?;
    let coulomb = parse_per_cart(&args.friction_coulomb, "--friction-coulomb")?;
    let options_given = args.friction_viscous != "0" || args.friction_coulomb != "0";
    let friction = match plant.params().friction {
        Some(f) if !options_given => Friction::from(&f),
        _ => Friction {
            viscous: viscous.into(),
            coulomb: coulomb.into(),
            ..Friction::default()
        },
    };
    let defaults = RunOptions::default();
    Ok(SimulationConfig {
        plant,
        friction,
        reference,
        feedforward,
        feedforward_friction,
        trajectory,
        control_rate: args.control_rate,
        gains,
        check: Default::default(),
        run: RunOptions {
            substeps: args.substeps,
            force_limit: args.force_limit,
            initial_offset: parse_per_cart(&args.initial_offset, "--initial-offset")?,
            settling_time: settling_time(args, duration),
            divergence: gantry_tau::simulation::DivergenceLimits {
                max_tracking_error: args.max_tracking_error,
                ..defaults.divergence
            },
            measurement: Measurement {
                position_noise: args.position_noise,
                force_noise: args.force_noise,
                encoder_resolution: args.encoder_resolution,
                delay: args.delay,
                seed: args.noise_seed,
            },
            ..defaults
        },
    })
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

/// Writes `simulation.csv` (every `log_every`-th sample), `summary.json` (with `log_every`) and
/// the three figures (SVG and PNG, from every sample) into `dir`; returns the paths written, each
/// with a note.
pub fn write_outputs(
    dir: &Path,
    result: &SimulationResult,
    summary_json: &serde_json::Value,
    label: &str,
    log_every: NonZeroUsize,
) -> Result<Vec<(PathBuf, String)>> {
    // Each file is written atomically; the directory is created by the first write.
    let csv = dir.join("simulation.csv");
    let rows = write_log_csv(&csv, &result.log, log_every)?;
    let note = format!(
        " ({} of {}: {rows} rows)",
        every_nth(log_every),
        result.log.samples.len()
    );
    let json = dir.join("summary.json");
    let mut file_json = summary_json.clone();
    file_json["log_every"] = log_every.get().into();
    gantry_tau_report::write_json(&json, &file_json)?;
    let mut written = vec![(csv, note), (json, String::new())];
    for (fig, stem) in control_figures(&result.log, label) {
        written.extend(
            write_figure(&fig, &dir.join(stem))?
                .into_iter()
                .map(|p| (p, String::new())),
        );
    }
    Ok(written)
}

/// Runs `gantry-tau simulate`.
pub fn run(args: &Args) -> Result<()> {
    let args = args.options.as_ref();
    let nominal = load_robot(&args.robot).context("--robot")?;
    let plant = match &args.plant {
        Some(spec) => load_robot(spec).context("--plant")?,
        None => nominal.clone(),
    };
    let model_robot = if args.model_robot == controller_model::CALIBRATED {
        controller_model::calibrated(&nominal).context("--model-robot calibrated")?
    } else {
        load_robot(&args.model_robot).context("--model-robot")?
    };
    let ff_robot = match &args.feedforward_robot {
        Some(spec) => Some(load_robot(spec).context("--feedforward-robot")?),
        None => None,
    };
    if ff_robot.is_some() && args.feedforward == FeedforwardKind::None {
        bail!("--feedforward-robot needs a feedforward (not `--feedforward none`)");
    }
    if args.log_every.is_some() && args.out.is_none() {
        bail!("--log-every needs --out (it decimates the CSV written there)");
    }
    let cfg = config(args, plant, &model_robot, ff_robot)?;
    let result = simulate(&cfg).context("simulation")?;
    let diverged = matches!(result.termination, Termination::Diverged { .. });
    let s = &result.summary;
    let summary_json = serde_json::json!({
        "robot": cfg.plant.params().name,
        "model_robot": model_robot.params().name,
        "feedforward": args.feedforward,
        "reference_model": args.reference_model,
        "trajectory": describe(&cfg.trajectory),
        "duration_s": cfg.trajectory.duration(),
        "control_rate_hz": args.control_rate,
        "substeps": args.substeps,
        "summary": crate::json::simulation_summary(s),
    });
    if let Some(dir) = &args.out {
        let label = format!("{} feedforward", feedforward_name(args.feedforward));
        let log_every = args.log_every.unwrap_or(DEFAULT_LOG_EVERY);
        // One run per directory, as `reproduce --out` (the manifest rule, `crate::out_dir`).
        let prepared = crate::out_dir::prepare(dir, "simulate")?;
        let written = write_outputs(dir, &result, &summary_json, &label, log_every);
        crate::out_dir::finish(dir, &prepared)?;
        let written = written?;
        if !args.json {
            for (p, note) in written {
                println!("wrote {}{note}", p.display());
            }
        }
    }
    if args.json && !diverged {
        println!("{}", serde_json::to_string_pretty(&summary_json)?);
    } else if !args.json {
        println!(
            "plant {}, controller model {} ({} reference, {} feedforward), {}, {} samples",
            cfg.plant.params().name,
            model_robot.params().name,
            args.reference_model,
            feedforward_name(args.feedforward),
            describe(&cfg.trajectory),
            result.log.samples.len()
        );
    }
    if diverged {
        // The log up to the divergence has been written; the run has no summary to print.
        return Err(result.completed().unwrap_err()).context("simulation");
    }
    if !args.json {
        println!("after t = {} s:", s.settling_time);
        let f = |v: f64| {
            if v != 0.0 && v.abs() < 0.01 {
                format!("{v:9.2e}")
            } else {
                format!("{v:9.3}")
            }
        };
        let row = |a: [f64; 3], all: f64| {
            format!(
                "{} {} {}   overall {}",
                f(a[0]),
                f(a[1]),
                f(a[2]),
                f(all).trim()
            )
        };
        println!(
            "  PID force max  [N]: {}",
            row(s.pid_force_max, s.pid_force_max_overall)
        );
        println!(
            "  PID force RMS  [N]: {}",
            row(s.pid_force_rms, s.pid_force_rms_overall)
        );
        println!(
            "  feedforward max[N]: {:8.3} {:8.3} {:8.3}",
            s.ff_force_max[0], s.ff_force_max[1], s.ff_force_max[2]
        );
        println!(
            "  cart error max [mm]: {:.4} {:.4} {:.4} (whole run {:.4})",
            s.cart_error_max[0] * 1e3,
            s.cart_error_max[1] * 1e3,
            s.cart_error_max[2] * 1e3,
            s.cart_error_max_total * 1e3
        );
        println!(
            "  TCP error [mm]: RMS {:.4}, max {:.4}",
            s.tcp_error_rms * 1e3,
            s.tcp_error_max * 1e3
        );
        if s.tcp_error_rms > LARGE_TCP_ERROR && s.tcp_error_rms > 10.0 * s.cart_error_max_total {
            println!(
                "  note: the carts follow their references, the TCP misses by the controller \
                 model's error: its kinematics ({} of {}) differ from the plant's general model \
                 ({}); `--model-robot calibrated` (the default) calibrates it on the plant",
                args.reference_model,
                model_robot.params().name,
                cfg.plant.params().name
            );
        }
    }
    Ok(())
}
