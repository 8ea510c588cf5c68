//! `gantry-tau simulate`: trajectory tracking (the paper's helix, a point-to-point move, a
//! straight line or a trajectory file) with inverse-dynamics feedforward and a PID per cart on
//! the general-model plant [Dressler2007, Sec. III-B, Figs. 6–8]: the arguments become a
//! [`SimulateRequest`], `gantry_tau::api::simulate` runs it, this prints and writes its result.

mod text;

use std::num::NonZeroUsize;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use gantry_tau::api::simulate::{
    CALIBRATED_NAME, FeedforwardKind, ModelRobot, PerCart, SimulateError, SimulateOptions,
    SimulateRequest, Simulation, TrajectoryInput, TrajectoryKind, parse_trajectory, simulate,
};
use gantry_tau::simulation::RunOptions;
use gantry_tau_report::{control_figures, write_figure};

use crate::common::{
    MAX_CSV_BYTES, MAX_LINE_BYTES, ModelKind, Usage, load_robot, model_kind, parse_vec3, read_text,
};
use gantry_tau::api::simulate::every_nth;

use crate::output;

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
    #[arg(long, default_value = CALIBRATED_NAME)]
    pub model_robot: String,
    /// Feedforward model.
    #[arg(long, default_value = "paper", value_parser = kind_parser(FeedforwardKind::ALL, FeedforwardKind::name, FeedforwardKind::help))]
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
    #[arg(long, default_value = "helix", conflicts_with = "trajectory_file",
          value_parser = kind_parser(TrajectoryKind::ALL, TrajectoryKind::name, TrajectoryKind::help))]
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
    /// Point-to-point and line: start X,Y,Z (robot frame, m) [default: 0.75,2.3,-0.7 on the
    /// Gantry-Tau; on a robot of another layout than the Gantry-Tau's 3-2-1 (the linear delta)
    /// the TCP of its home pose].
    #[arg(long, allow_hyphen_values = true)]
    pub start: Option<String>,
    /// Point-to-point and line: end X,Y,Z (robot frame, m) [default: 0.95,2.4,-0.6 on the
    /// Gantry-Tau; elsewhere that offset from the start scaled by the robot's link length].
    #[arg(long, allow_hyphen_values = true)]
    pub end: Option<String>,
    /// Point-to-point: duration of the move (s).
    #[arg(long, default_value_t = 2.0)]
    pub move_time: f64,
    /// Point-to-point: time at rest at the end (s).
    #[arg(long, default_value_t = 1.0)]
    pub hold: f64,
    /// Line: cruise speed (m/s).
    #[arg(long, default_value_t = 0.2)]
    pub speed: f64,
    /// Helix centre X,Y,Z (m) [default: the paper's 0.75,2.3,-0.7 on the Gantry-Tau; on a
    /// robot of another layout (the linear delta) the TCP of its home pose].
    #[arg(long, allow_hyphen_values = true)]
    pub centre: Option<String>,
    /// Helix radius (m) [default: 0.2 on the Gantry-Tau, scaled by the link length on a robot
    /// of another layout: 0.026 on the linear delta].
    #[arg(long)]
    pub radius: Option<f64>,
    /// Helix rise per turn along z (m) [default: 0.1, scaled as `--radius`].
    #[arg(long, allow_hyphen_values = true)]
    pub pitch: Option<f64>,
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
    /// PID proportional gain (N/m); default: poles at -30 rad/s for the robot's effective cart
    /// mass (30 kg on the Gantry-Tau; the mass matrix's mean diagonal at the home pose on a
    /// robot of another layout than the Gantry-Tau's 3-2-1).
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
    #[arg(long, value_name = "N", value_parser = output::parse_log_every)]
    pub log_every: Option<NonZeroUsize>,
    /// Print the summary as JSON (forces in N, errors in mm, times in s; `docs/json.md`).
    #[arg(long)]
    pub json: bool,
}

/// A parser of one of the library's kinds, its values listed in `--help` with their lines.
fn kind_parser<T: Copy + Send + Sync + 'static, const N: usize>(
    all: [T; N],
    name: fn(T) -> &'static str,
    help: fn(T) -> &'static str,
) -> impl clap::builder::TypedValueParser<Value = T> {
    use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser};
    let values = all.map(|k| PossibleValue::new(name(k)).help(help(k)));
    PossibleValuesParser::new(values).map(move |s| {
        *all.iter()
            .find(|k| name(**k) == s)
            .expect("the possible values are the names")
    })
}

/// One number for all three carts, or three comma-separated numbers.
fn parse_per_cart(s: &str, what: &str) -> Result<PerCart> {
    s.parse().with_context(|| what.to_owned())
}

/// `X,Y,Z` of option `what`.
fn vec3(s: &str, what: &str) -> Result<[f64; 3]> {
    Ok(parse_vec3(s).context(what.to_owned())?.into())
}

/// The library's options of `args`.
fn options(args: &Options) -> Result<SimulateOptions> {
    // `0`, the default, leaves the plant's `[friction]` in place.
    let friction = |s: &str, what| match s {
        "0" => Ok(None),
        _ => parse_per_cart(s, what).map(Some),
    };
    // A point the trajectory does not use is not parsed (nor refused).
    let file = args.trajectory_file.is_some();
    let (helix, moves) = match args.trajectory {
        TrajectoryKind::Helix | TrajectoryKind::Excitation => (!file, false),
        TrajectoryKind::PointToPoint | TrajectoryKind::Line => (false, !file),
    };
    let point = |used: bool, s: &Option<String>, what: &str| match s {
        Some(s) if used => vec3(s, what).map(Some),
        _ => Ok(None),
    };
    Ok(SimulateOptions {
        feedforward: args.feedforward,
        reference_model: args.reference_model,
        trajectory: args.trajectory,
        start: point(moves, &args.start, "--start")?,
        end: point(moves, &args.end, "--end")?,
        move_time: args.move_time,
        hold: args.hold,
        speed: args.speed,
        centre: point(helix, &args.centre, "--centre")?,
        radius: args.radius,
        pitch: args.pitch,
        period: args.period,
        ramp: args.ramp,
        duration: args.duration,
        control_rate: args.control_rate,
        substeps: args.substeps,
        kp: args.kp,
        ki: args.ki,
        kd: args.kd,
        derivative_filter: args.derivative_filter,
        pid_limit: args.pid_limit,
        friction_viscous: friction(&args.friction_viscous, "--friction-viscous")?,
        friction_coulomb: friction(&args.friction_coulomb, "--friction-coulomb")?,
        position_noise: args.position_noise,
        force_noise: args.force_noise,
        encoder_resolution: args.encoder_resolution,
        delay: args.delay,
        noise_seed: args.noise_seed,
        force_limit: args.force_limit,
        initial_offset: parse_per_cart(&args.initial_offset, "--initial-offset")?,
        settling_time: args.settling_time,
        max_tracking_error: args.max_tracking_error,
        log_every: args.log_every.map(NonZeroUsize::get),
    })
}

/// The request of `args`: the robots loaded, the trajectory file read and parsed.
fn request(args: &Options) -> Result<SimulateRequest> {
    let robot = load_robot(&args.robot).context("--robot")?;
    let load = |spec: &Option<String>, what: &str| {
        spec.as_deref()
            .map(|s| load_robot(s).context(what.to_owned()))
            .transpose()
    };
    let plant = load(&args.plant, "--plant")?;
    let model_robot = match args.model_robot.as_str() {
        CALIBRATED_NAME => ModelRobot::Calibrated,
        spec => ModelRobot::Robot(Box::new(load_robot(spec).context("--model-robot")?)),
    };
    let feedforward_robot = load(&args.feedforward_robot, "--feedforward-robot")?;
    if args.log_every.is_some() && args.out.is_none() {
        bail!("--log-every needs --out (it decimates the CSV written there)");
    }
    let trajectory = match &args.trajectory_file {
        Some(path) => {
            let text = read_text(path, MAX_CSV_BYTES, MAX_LINE_BYTES)?;
            TrajectoryInput::Samples(parse_trajectory(&text, &path.display().to_string())?)
        }
        None => TrajectoryInput::BuiltIn,
    };
    Ok(SimulateRequest {
        options: options(args)?,
        robot,
        plant,
        model_robot,
        feedforward_robot,
        trajectory,
    })
}

/// The library's error as the CLI's: an option out of its range is a usage error (exit 2).
fn cli_error(e: SimulateError) -> anyhow::Error {
    match e {
        SimulateError::Usage(m) => Usage(m).into(),
        e => e.into(),
    }
}

/// Writes the result's files (`simulation.csv`, `summary.json`) and the three figures (SVG and
/// PNG, from every sample) into `dir`; returns the paths written, each with a note.
fn write_outputs(dir: &Path, sim: &Simulation) -> Result<Vec<(PathBuf, String)>> {
    let mut written = Vec::new();
    for file in &sim.files {
        let path = dir.join(&file.path);
        output::write_text(&path, &file.contents)?;
        let note = match file.path.as_str() {
            "simulation.csv" => format!(
                " ({} of {}: {} rows)",
                every_nth(NonZeroUsize::new(sim.log_every).unwrap_or(NonZeroUsize::MIN)),
                sim.log.samples.len(),
                sim.log_rows
            ),
            _ => String::new(),
        };
        written.push((path, note));
    }
    let label = format!("{} feedforward", sim.feedforward);
    for (fig, stem) in control_figures(&sim.log, &label) {
        let paths = write_figure(&fig, &dir.join(stem))?;
        written.extend(paths.into_iter().map(|p| (p, String::new())));
    }
    Ok(written)
}

/// Runs `gantry-tau simulate`.
pub fn run(args: &Args) -> Result<()> {
    let args = args.options.as_ref();
    let sim = simulate(&request(args)?).map_err(cli_error)?;
    if let Some(dir) = &args.out {
        // One run per directory, as `reproduce --out` (the manifest rule, `crate::out_dir`).
        let prepared = crate::out_dir::prepare(dir, "simulate")?;
        let written = write_outputs(dir, &sim);
        crate::out_dir::finish(dir, &prepared)?;
        let written = written?;
        if !args.json {
            for (p, note) in written {
                println!("wrote {}{note}", p.display());
            }
        }
    }
    let failure = sim.failure();
    if args.json && failure.is_none() {
        crate::json::print(&sim)?;
    } else if !args.json {
        text::header(&sim);
    }
    if let Some(e) = failure {
        // The log up to the divergence has been written; the run has no summary to print.
        return Err(anyhow::Error::new(e).context("simulation"));
    }
    if !args.json {
        text::summary(&sim);
    }
    Ok(())
}
