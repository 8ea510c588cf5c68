//! `gantry-tau identify`: dynamic identification of the general model's masses, plate first
//! moment and cart friction from a log of cart positions and drive forces (e.g.
//! `simulate --out DIR --log-every 1`'s `simulation.csv`), and `identify design`: the
//! excitation trajectory for it (`docs/dynamics.md`, section 7).

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use gantry_tau::identification::{
    BaseOptions, Consistency, DesignOptions, EstimationOptions, FilterOptions, LinkMasses,
    MotionLog, ParameterSet, Regressor, design, estimate, trajectory_condition_number,
};
use gantry_tau::math::Vec3;
use gantry_tau::simulation::Helix;

use crate::common::{MAX_CSV_BYTES, MAX_LINE_BYTES, load_robot, parse_vec3, read_text};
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
    /// The log (CSV): columns `t` and `q_meas_1..3` (or `q_1..3`), `tau_meas_1..3` (or
    /// `tau_1..3`), SI units, one row per control sample (`simulate --log-every 1`).
    #[arg(long, value_name = "LOG.csv")]
    pub data: Option<PathBuf>,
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
    /// Centre X,Y,Z (m).
    #[arg(long, default_value = "0.75,2.3,-0.7", allow_hyphen_values = true)]
    pub centre: String,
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

/// The index of the first of `names` in `header`.
fn column(header: &[&str], names: &[&str]) -> Option<usize> {
    names
        .iter()
        .find_map(|n| header.iter().position(|h| h == n))
}

/// Reads `t`, the measured (or true) positions and forces of a simulate log.
fn read_log(path: &Path) -> Result<MotionLog> {
    let name = path.display();
    let text = read_text(path, MAX_CSV_BYTES, MAX_LINE_BYTES)?;
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
    let (_, header) = lines
        .next()
        .with_context(|| format!("{name}: no header line"))?;
    let header: Vec<&str> = header.split(',').map(str::trim).collect();
    let need = |names: &[&str]| {
        column(&header, names)
            .with_context(|| format!("{name}: no column `{}`", names.join("` or `")))
    };
    let t = need(&["t"])?;
    let mut q = [0; 3];
    let mut tau = [0; 3];
    for i in 0..3 {
        q[i] = need(&[&format!("q_meas_{}", i + 1), &format!("q_{}", i + 1)])?;
        tau[i] = need(&[&format!("tau_meas_{}", i + 1), &format!("tau_{}", i + 1)])?;
    }
    let mut log = MotionLog::default();
    for (line, l) in lines {
        let cells: Vec<&str> = l.split(',').map(str::trim).collect();
        let cell = |c: usize| -> Result<f64> {
            let s = cells
                .get(c)
                .with_context(|| format!("{name}: line {line}: missing column {}", c + 1))?;
            let v: f64 = s.parse().with_context(|| {
                format!(
                    "{name}: line {line}, column {}: `{s}` is not a number",
                    c + 1
                )
            })?;
            if !v.is_finite() {
                bail!("{name}: line {line}, column {}: `{s}` is not finite", c + 1);
            }
            Ok(v)
        };
        log.time.push(cell(t)?);
        log.q.push(Vec3::new(cell(q[0])?, cell(q[1])?, cell(q[2])?));
        log.tau
            .push(Vec3::new(cell(tau[0])?, cell(tau[1])?, cell(tau[2])?));
    }
    Ok(log)
}

fn run_estimate(args: &EstimateArgs) -> Result<()> {
    let Some(data) = &args.data else {
        bail!("--data LOG.csv is required (or `identify design`)");
    };
    let prior = load_robot(&args.robot).context("--robot")?;
    let log = read_log(data)?;
    let set = ParameterSet {
        links: if args.per_link {
            LinkMasses::PerLink
        } else {
            LinkMasses::PerCluster
        },
        plate_inertia: args.plate_inertia,
        friction: !args.no_friction,
        offset: !args.no_offset,
    };
    let force_noise = match &args.force_noise {
        None => None,
        Some(s) if s.contains(',') => Some(parse_vec3(s).context("--force-noise")?.into()),
        Some(s) => {
            let v: f64 = s
                .trim()
                .parse()
                .with_context(|| format!("--force-noise: `{s}` is not a number"))?;
            Some([v; 3])
        }
    };
    let options = EstimationOptions {
        filter: FilterOptions {
            position_cutoff: args.position_cutoff,
            parallel_cutoff: args.parallel_cutoff,
            trim: args.trim,
            ..FilterOptions::default()
        },
        zoh_correction: !args.no_zoh_correction,
        force_noise,
        base: BaseOptions {
            rank_tolerance: args.rank_tolerance,
        },
        consistency: args.consistent.then(Consistency::default),
    };
    let regressor = Regressor::new(&prior, set);
    let id = estimate(&regressor, &log, &options).with_context(|| {
        let rate = match log.time.as_slice() {
            [a, b, ..] => format!("{:.1} Hz", 1.0 / (b - a)),
            _ => "-".to_owned(),
        };
        format!(
            "identification from {} ({} rows at {rate}; it needs every control sample: \
             `simulate --out DIR --log-every 1`)",
            data.display(),
            log.time.len()
        )
    })?;
    let robot = id
        .robot(&regressor, &format!("{}-identified", prior.params().name))
        .context("the identified parameters")?;
    if let Some(out) = &args.out {
        write_text(out, &robot.to_toml_string())?;
    }
    let names = regressor.parameters();
    let formulas = id.base.formulas(names);
    let words = id.base.words(names);
    if args.json {
        let base: Vec<serde_json::Value> = id
            .base
            .independent
            .iter()
            .enumerate()
            .map(|(j, &i)| {
                serde_json::json!({
                    "name": names[i].name(),
                    "formula": formulas[j],
                    "unit": names[i].unit(),
                    "prior": id.prior[j],
                    "estimate": id.estimate[j],
                    "sigma": id.sigma[j],
                })
            })
            .collect();
        let json = serde_json::json!({
            "robot": prior.params().name,
            "data": data.display().to_string(),
            "samples": log.time.len(),
            "rate_hz": id.rate,
            "decimation": id.decimation,
            "equations": id.equations,
            "parameters": names.len(),
            "rank": id.base.rank(),
            "condition_number": id.condition_number,
            "base": base,
            "words": words,
            "residual_rms_n": id.residual_rms,
            "active_constraints": id.active_constraints,
            "out": args.out.as_ref().map(|p| p.display().to_string()),
        });
        println!("{}", serde_json::to_string_pretty(&json)?);
        return Ok(());
    }
    println!(
        "{} samples at {:.1} Hz ({} equations after filtering, every {}th sample), {} parameters, rank {}, condition number {:.1}",
        log.time.len(),
        id.rate,
        id.equations,
        id.decimation,
        names.len(),
        id.base.rank(),
        id.condition_number
    );
    println!(
        "{:<48} {:>12} {:>12} {:>10}  unit",
        "base parameter", "prior", "estimate", "sigma"
    );
    for (j, &i) in id.base.independent.iter().enumerate() {
        println!(
            "{:<48} {:>12.5} {:>12.5} {:>10.2e}  {}",
            formulas[j],
            id.prior[j],
            id.estimate[j],
            id.sigma[j],
            names[i].unit()
        );
    }
    for w in &words {
        println!("  {w}");
    }
    println!(
        "residual RMS of the filtered equations [N]: {:.4} {:.4} {:.4}",
        id.residual_rms[0], id.residual_rms[1], id.residual_rms[2]
    );
    for c in &id.active_constraints {
        println!("  active constraint: {c}");
    }
    if let Some(out) = &args.out {
        println!("wrote {}", out.display());
    }
    Ok(())
}

fn run_design(args: &DesignArgs) -> Result<()> {
    let robot = load_robot(&args.robot).context("--robot")?;
    crate::common::check_range("--rate", args.rate, 1.0, 1e4)?;
    let options = DesignOptions {
        centre: parse_vec3(&args.centre).context("--centre")?,
        duration: args.duration,
        base_frequency: args.base_frequency,
        harmonics: args.harmonics,
        max_cart_speed: args.max_cart_speed,
        seed: args.seed,
        ..DesignOptions::default()
    };
    let set = ParameterSet::default();
    let d = design(&robot, set, &options).context("excitation design")?;
    let helix = trajectory_condition_number(&robot, set, &Helix::default(), 2.0, 4.0, 250).ok();
    if let Some(out) = &args.out {
        let s = d
            .trajectory
            .to_sampled(args.rate)
            .context("sampling the excitation")?;
        let mut text = format!(
            "# excitation for dynamic identification on {} (gantry-tau identify design): condition number {:.1}\nt,x,y,z,vx,vy,vz,ax,ay,az\n",
            robot.params().name,
            d.condition_number
        );
        let (v, a) = (
            s.velocity.unwrap_or_default(),
            s.acceleration.unwrap_or_default(),
        );
        for k in 0..s.t.len() {
            let (x, xd, xdd) = (s.position[k], v[k], a[k]);
            text.push_str(&format!(
                "{},{},{},{},{},{},{},{},{},{}\n",
                s.t[k], x.x, x.y, x.z, xd.x, xd.y, xd.z, xdd.x, xdd.y, xdd.z
            ));
        }
        write_text(out, &text)?;
    }
    if args.json {
        let json = serde_json::json!({
            "robot": robot.params().name,
            "condition_number": d.condition_number,
            "helix_condition_number": helix,
            "max_cart_speed_m_per_s": d.peaks[0],
            "max_cart_acceleration_m_per_s2": d.peaks[1],
            "max_force_n": d.peaks[2],
            "amplitude_m": [d.trajectory.amplitude.x, d.trajectory.amplitude.y, d.trajectory.amplitude.z],
            "base_frequency_hz": d.trajectory.base_frequency,
            "duration_s": d.trajectory.duration,
            "evaluations": d.evaluations,
            "out": args.out.as_ref().map(|p| p.display().to_string()),
        });
        println!("{}", serde_json::to_string_pretty(&json)?);
        return Ok(());
    }
    println!(
        "excitation on {}: condition number {:.1} (the paper's helix: {}), peaks |qd| {:.3} m/s, |qdd| {:.2} m/s², |tau| {:.1} N; first-harmonic amplitudes {:.3}, {:.3}, {:.3} m",
        robot.params().name,
        d.condition_number,
        helix.map_or_else(|| "-".to_owned(), |h| format!("{h:.1}")),
        d.peaks[0],
        d.peaks[1],
        d.peaks[2],
        d.trajectory.amplitude.x,
        d.trajectory.amplitude.y,
        d.trajectory.amplitude.z
    );
    if let Some(out) = &args.out {
        println!("wrote {}", out.display());
    }
    Ok(())
}
