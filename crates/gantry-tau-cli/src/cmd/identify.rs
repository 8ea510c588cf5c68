//! `gantry-tau identify`: dynamic identification of the general model's masses, plate first
//! moment and cart friction from a log of cart positions and drive forces (e.g.
//! `simulate --out DIR --log-every 1`'s `simulation.csv`), and `identify design`: the
//! excitation trajectory for it (`docs/dynamics.md`, section 7).

use std::fs::File;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use gantry_tau::api::identify::{
    ExcitationDesign, ExcitationOptions, ExcitationRequest, ForceNoise, Identification,
    IdentifyError, IdentifyOptions, IdentifyRequest, LOG_KEYS, MAX_RATE, MIN_RATE,
    design_excitation, identify, read_log,
};
use gantry_tau::identification::{BaseOptions, FilterOptions, MotionLog};

use crate::columns::ColumnMap;
use crate::common::{NoAnswer, check_range, load_robot, parse_vec3};
use crate::output::write_text;

/// Options of `gantry-tau identify`.
#[derive(Debug, clap::Args)]
#[command(args_conflicts_with_subcommands = true)]
pub struct Args {
    /// `design`: write an excitation trajectory instead of identifying.
    #[command(subcommand)]
    pub action: Option<Action>,
    /// The identification's options.
    #[command(flatten)]
    pub estimate: EstimateArgs,
}

/// The subcommands of `identify`.
#[derive(Debug, clap::Subcommand)]
pub enum Action {
    /// Design an excitation trajectory (Fourier series per axis) and write it as a trajectory
    /// file for `simulate --trajectory-file`.
    Design(DesignArgs),
}

/// Options of the identification.
#[derive(Debug, clap::Args)]
pub struct EstimateArgs {
    /// The log (CSV): time, three cart positions and three drive forces, SI units (s, m, N),
    /// one row per control sample (`simulate --log-every 1`). Columns by header name: time
    /// `t` or `time`; positions `q_meas_i`, `q_i`, `qi` or `pos_i`; forces `tau_meas_i`,
    /// `tau_i`, `taui` or `force_i` (i = 1..3; the first present in this order; other columns
    /// are ignored); or as `--columns` maps them.
    #[arg(long, value_name = "LOG.csv")]
    pub data: Option<PathBuf>,
    /// Which column holds what, `KEY=COLUMN,…` with the keys `t`, `q1`, `q2`, `q3`, `tau1`,
    /// `tau2`, `tau3` (e.g. `t=time,q1=pos_1,tau1=force_1`); keys not given take the names of
    /// `--data`.
    #[arg(long, value_name = "MAP")]
    pub columns: Option<String>,
    /// Write the robot file even when the identifiability guard fails (the failure is printed
    /// as a warning); without it such an identification exits 1 and writes nothing.
    #[arg(long)]
    pub force: bool,
    /// The prior robot: its geometry, and the values of what is not identified.
    #[arg(long, default_value = "sec2d-test")]
    pub robot: String,
    /// Write the identified robot file (prior geometry, identified masses, centre of mass,
    /// `[friction]`).
    #[arg(long, value_name = "R.toml")]
    pub out: Option<PathBuf>,
    /// Standard deviation of the force noise (N; one value or three): row weights and σ's.
    /// Without it the σ's come from the residual (which understates them).
    #[arg(long)]
    pub force_noise: Option<String>,
    /// Cutoff of the zero-phase low-pass on the positions (Hz).
    #[arg(long, default_value_t = FilterOptions::default().position_cutoff)]
    pub position_cutoff: f64,
    /// Cutoff of the parallel low-pass on the regressor and the forces (Hz).
    #[arg(long, default_value_t = FilterOptions::default().parallel_cutoff)]
    pub parallel_cutoff: f64,
    /// Time dropped at each end (s).
    #[arg(long, default_value_t = FilterOptions::default().trim)]
    pub trim: f64,
    /// Regress the logged forces as they are (no zero-order-hold correction).
    #[arg(long)]
    pub no_zoh_correction: bool,
    /// One mass per link instead of per cluster.
    #[arg(long)]
    pub per_link: bool,
    /// Also identify the plate's rotational inertia.
    #[arg(long)]
    pub plate_inertia: bool,
    /// Do not identify friction.
    #[arg(long)]
    pub no_friction: bool,
    /// Do not identify force offsets.
    #[arg(long)]
    pub no_offset: bool,
    /// Physical consistency (masses ≥ 0, |r_g| ≤ 0.2 m per component, friction ≥ 0) as a
    /// bounded least squares.
    #[arg(long)]
    pub consistent: bool,
    /// Rank tolerance of the pivoted QR (|R_ii|/|R_00|).
    #[arg(long, default_value_t = BaseOptions::default().rank_tolerance)]
    pub rank_tolerance: f64,
    /// Print the result as JSON (`docs/json.md`).
    #[arg(long)]
    pub json: bool,
}

/// Options of `identify design`.
#[derive(Debug, clap::Args)]
pub struct DesignArgs {
    /// The robot the trajectory is designed on.
    #[arg(long, default_value = "sec2d-test")]
    pub robot: String,
    /// The trajectory file to write (CSV: t,x,y,z,vx,vy,vz,ax,ay,az).
    #[arg(long, value_name = "F.csv")]
    pub out: Option<PathBuf>,
    /// Centre X,Y,Z (m) [default: the paper's helix centre 0.75,2.3,-0.7 on the Gantry-Tau;
    /// the home pose's TCP on a robot of another layout, e.g. the linear delta].
    #[arg(long, allow_hyphen_values = true)]
    pub centre: Option<String>,
    /// Duration (s).
    #[arg(long, default_value_t = 20.0)]
    pub duration: f64,
    /// Base frequency (Hz).
    #[arg(long, default_value_t = 0.2)]
    pub base_frequency: f64,
    /// Harmonics per axis.
    #[arg(long, default_value_t = 5)]
    pub harmonics: usize,
    /// Largest cart speed (m/s).
    #[arg(long, default_value_t = 0.8)]
    pub max_cart_speed: f64,
    /// Samples per second of the written file.
    #[arg(long, default_value_t = 200.0)]
    pub rate: f64,
    /// Seed of the search.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Print the result as JSON.
    #[arg(long)]
    pub json: bool,
}

/// Runs `gantry-tau identify`.
pub fn run(args: &Args) -> Result<()> {
    match &args.action {
        Some(Action::Design(d)) => run_design(d),
        None => run_estimate(&args.estimate),
    }
}

impl EstimateArgs {
    /// The library's options (`--force-noise` parsed: one number or three).
    fn options(&self) -> Result<IdentifyOptions> {
        let force_noise = match &self.force_noise {
            None => None,
            Some(s) if s.contains(',') => Some(ForceNoise::Three(
                parse_vec3(s).context("--force-noise")?.into(),
            )),
            Some(s) => {
                Some(ForceNoise::One(s.trim().parse().with_context(|| {
                    format!("--force-noise: `{s}` is not a number")
                })?))
            }
        };
        Ok(IdentifyOptions {
            columns: self.columns.clone(),
            force: self.force,
            force_noise,
            position_cutoff: self.position_cutoff,
            parallel_cutoff: self.parallel_cutoff,
            trim: self.trim,
            no_zoh_correction: self.no_zoh_correction,
            per_link: self.per_link,
            plate_inertia: self.plate_inertia,
            no_friction: self.no_friction,
            no_offset: self.no_offset,
            consistent: self.consistent,
            rank_tolerance: self.rank_tolerance,
        })
    }
}

/// Reads the log at `path` (streamed by the library's parser, [`read_log`]).
fn read_log_file(path: &Path, map: &ColumnMap) -> Result<MotionLog> {
    let name = path.display().to_string();
    let file = File::open(path).with_context(|| format!("reading {name}"))?;
    Ok(read_log(file, &name, map)?)
}

fn run_estimate(args: &EstimateArgs) -> Result<()> {
    let Some(data) = &args.data else {
        bail!("--data LOG.csv is required (or `identify design`)");
    };
    let prior = load_robot(&args.robot).context("--robot")?;
    let map = crate::columns::parse(args.columns.as_deref(), &LOG_KEYS)?;
    let log = read_log_file(data, &map)?;
    let request = IdentifyRequest {
        options: args.options()?,
        prior,
        log,
        data: data.display().to_string(),
        out: args.out.as_ref().map(|p| p.display().to_string()),
    };
    let id = identify(&request).map_err(|e| match e {
        // Exit 1 (no answer), with the CLI's own words for `--force`.
        IdentifyError::NotIdentifiable { data, reason } => {
            anyhow::Error::new(NoAnswer(reason.hint()))
                .context(reason.to_string())
                .context(format!(
                    "not identifiable from {data}, nothing written (--force writes it anyway)"
                ))
        }
        e => e.into(),
    })?;
    for w in &id.warnings {
        eprintln!("warning: {w}");
    }
    if let (Some(out), Some(file)) = (&args.out, id.files.first()) {
        write_text(out, &file.contents)?;
    }
    if args.json {
        return print_json(&id);
    }
    print_identification(&id);
    if let Some(out) = &args.out {
        println!("wrote {}", out.display());
    }
    Ok(())
}

/// Prints a result as `--json` does: its serialisation with the keys sorted.
fn print_json(value: &impl serde::Serialize) -> Result<()> {
    crate::json::print(&serde_json::to_value(value)?)
}

/// The text output of an identification.
fn print_identification(id: &Identification) {
    println!(
        "{} samples at {:.1} Hz ({} equations after filtering, every {}th sample), {} parameters, rank {}, condition number {:.1}",
        id.samples,
        id.rate,
        id.equations,
        id.decimation,
        id.parameters,
        id.rank,
        id.condition_number
    );
    println!(
        "{:<48} {:>12} {:>12} {:>10}  unit (sigma from the {})",
        "base parameter",
        "prior",
        "estimate",
        "sigma",
        id.sigma_source_name().replace('_', " ")
    );
    for b in &id.base {
        println!(
            "{:<48} {:>12.5} {:>12.5} {:>10.2e}  {}",
            b.formula, b.prior, b.estimate, b.sigma, b.unit
        );
    }
    for w in &id.words {
        println!("  {w}");
    }
    let r = id.residual_rms;
    println!(
        "residual RMS of the filtered equations [N]: {:.4} {:.4} {:.4}",
        r[0], r[1], r[2]
    );
    for c in &id.active_constraints {
        println!("  active constraint: {c}");
    }
}

fn run_design(args: &DesignArgs) -> Result<()> {
    let robot = load_robot(&args.robot).context("--robot")?;
    check_range("--rate", args.rate, MIN_RATE, MAX_RATE)?;
    let request = ExcitationRequest {
        options: ExcitationOptions {
            centre: args
                .centre
                .as_deref()
                .map(|c| parse_vec3(c).context("--centre").map(<[f64; 3]>::from))
                .transpose()?,
            duration: args.duration,
            base_frequency: args.base_frequency,
            harmonics: args.harmonics,
            max_cart_speed: args.max_cart_speed,
            rate: args.rate,
            seed: args.seed,
        },
        robot,
        out: args.out.as_ref().map(|p| p.display().to_string()),
    };
    let d = design_excitation(&request)?;
    if let (Some(out), Some(file)) = (&args.out, d.files.first()) {
        write_text(out, &file.contents)?;
    }
    if args.json {
        return print_json(&d);
    }
    print_design(&d);
    if let Some(out) = &args.out {
        println!("wrote {}", out.display());
    }
    Ok(())
}

/// The text output of an excitation design.
fn print_design(d: &ExcitationDesign) {
    println!(
        "excitation on {}: condition number {:.1} (the paper's helix: {}), peaks |qd| {:.3} m/s, |qdd| {:.2} m/s², |tau| {:.1} N; first-harmonic amplitudes {:.3}, {:.3}, {:.3} m",
        d.robot,
        d.condition_number,
        d.helix_condition_number
            .map_or_else(|| "-".to_owned(), |h| format!("{h:.1}")),
        d.max_cart_speed,
        d.max_cart_acceleration,
        d.max_force,
        d.amplitude.x,
        d.amplitude.y,
        d.amplitude.z
    );
}
