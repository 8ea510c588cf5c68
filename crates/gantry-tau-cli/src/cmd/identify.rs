//! `gantry-tau identify`: dynamic identification of the general model's masses, plate first
//! moment and cart friction from a log of cart positions and drive forces (e.g.
//! `simulate --out DIR --log-every 1`'s `simulation.csv`), and `identify design`: the
//! excitation trajectory for it (`docs/dynamics.md`, section 7).

use std::fs::File;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use gantry_tau::calibration::data::{LimitedReader, Limits};
use gantry_tau::identification::{
    BaseOptions, Consistency, DesignOptions, EstimationOptions, FilterOptions, Identification,
    LinkMasses, MotionLog, ParameterSet, Regressor, SigmaSource, design, estimate,
    trajectory_condition_number,
};
use gantry_tau::math::Vec3;
use gantry_tau::simulation::Helix;

use crate::columns::ColumnMap;
use crate::common::{MAX_LINE_BYTES, NoAnswer, load_robot, parse_vec3};
use crate::output::write_text;

/// Largest log read, bytes (16 GiB: hours of a wide `simulate` log; it is streamed, only the
/// seven used columns are kept).
pub const MAX_LOG_BYTES: u64 = 1 << 34;

/// Most rows of a log (about 5.5 h at 1 kHz; 56 bytes each in memory).
pub const MAX_LOG_ROWS: usize = 20_000_000;

/// The canonical keys of `identify --columns`, in the order of [`LogColumns`].
pub const LOG_KEYS: [&str; 7] = ["t", "q1", "q2", "q3", "tau1", "tau2", "tau3"];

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

/// The column indices of a log, in the order of [`LOG_KEYS`].
type LogColumns = [usize; 7];

/// The names a column of `key` may have without `--columns`, in order of preference.
fn default_names(key: &str) -> Vec<String> {
    match key {
        "t" => vec!["t".into(), "time".into()],
        k => {
            let (stem, i) = k.split_at(k.len() - 1);
            let (meas, alt) = if stem == "q" {
                ("q_meas", "pos")
            } else {
                ("tau_meas", "force")
            };
            vec![
                format!("{meas}_{i}"),
                format!("{stem}_{i}"),
                format!("{stem}{i}"),
                format!("{alt}_{i}"),
            ]
        }
    }
}

/// The columns of `header` for every key: the `--columns` name, else the first default name
/// present (names compared case-insensitively).
fn log_columns(header: &[String], map: &ColumnMap, name: &str) -> Result<LogColumns> {
    let find = |n: &str| header.iter().position(|h| h.eq_ignore_ascii_case(n));
    let mut cols = [0; 7];
    for (c, key) in cols.iter_mut().zip(LOG_KEYS) {
        *c = match map.get(key) {
            Some(n) => find(n).with_context(|| {
                format!(
                    "{name}: no column `{}` (--columns {key}=…; the header has: {})",
                    n.escape_debug(),
                    header.join(",").escape_debug()
                )
            })?,
            None => {
                let names = default_names(key);
                names.iter().find_map(|n| find(n)).with_context(|| {
                    format!(
                        "{name}: no column `{}` (name it with --columns {key}=COLUMN; the header has: {})",
                        names.join("` or `"),
                        header.join(",").escape_debug()
                    )
                })?
            }
        };
    }
    Ok(cols)
}

/// Reads the time, positions and forces of a log row by row (streamed through a `BufRead`
/// line buffer: only the seven used columns are kept, as arrays), within [`MAX_LOG_BYTES`],
/// [`MAX_LINE_BYTES`] per line and [`MAX_LOG_ROWS`] rows. Cells are separated by `,` and
/// trimmed; empty lines and lines starting with `#` are skipped.
fn read_log(path: &Path, map: &ColumnMap) -> Result<MotionLog> {
    let name = path.display().to_string();
    let file = File::open(path).with_context(|| format!("reading {name}"))?;
    let limits = Limits {
        max_bytes: MAX_LOG_BYTES,
        max_line: MAX_LINE_BYTES,
    };
    let mut reader = BufReader::with_capacity(1 << 16, LimitedReader::new(file, limits));
    let mut line = String::new();
    let mut number = 0_u64;
    // The next line that is not empty or a comment, trimmed; `None` at the end.
    let mut next = |line: &mut String| -> Result<Option<u64>> {
        loop {
            line.clear();
            if reader
                .read_line(line)
                .with_context(|| format!("reading {name}"))?
                == 0
            {
                return Ok(None);
            }
            number += 1;
            let t = line.trim();
            if !t.is_empty() && !t.starts_with('#') {
                return Ok(Some(number));
            }
        }
    };
    if next(&mut line)?.is_none() {
        bail!("{name}: no header line");
    }
    let header: Vec<String> = line
        .trim()
        .split(',')
        .map(|h| h.trim().to_owned())
        .collect();
    let cols = log_columns(&header, map, &name)?;
    let mut log = MotionLog::default();
    let mut values = [0.0; 7];
    let last = cols.iter().copied().max().unwrap_or(0);
    while let Some(at) = next(&mut line)? {
        if log.time.len() >= MAX_LOG_ROWS {
            bail!("{name}: more than {MAX_LOG_ROWS} rows");
        }
        let mut seen = 0;
        for (i, text) in line.trim().split(',').enumerate().take(last + 1) {
            seen = i + 1;
            for (v, _) in values.iter_mut().zip(&cols).filter(|(_, c)| **c == i) {
                *v = cell(text.trim(), i, at, &header, &name)?;
            }
        }
        if seen <= last {
            bail!("{name}: line {at}: missing column `{}`", header[last]);
        }
        log.time.push(values[0]);
        log.q.push(Vec3::new(values[1], values[2], values[3]));
        log.tau.push(Vec3::new(values[4], values[5], values[6]));
    }
    Ok(log)
}

/// The finite number `text` of column `c` (at `line` of the file `name`).
fn cell(text: &str, c: usize, line: u64, header: &[String], name: &str) -> Result<f64> {
    let column = &header[c];
    let v: f64 = text.parse().with_context(|| {
        format!(
            "{name}: line {line}, column `{column}`: `{}` is not a number",
            text.escape_debug()
        )
    })?;
    if !v.is_finite() {
        bail!("{name}: line {line}, column `{column}`: `{text}` is not finite");
    }
    Ok(v)
}

fn run_estimate(args: &EstimateArgs) -> Result<()> {
    let Some(data) = &args.data else {
        bail!("--data LOG.csv is required (or `identify design`)");
    };
    let prior = load_robot(&args.robot).context("--robot")?;
    let map = crate::columns::parse(args.columns.as_deref(), &LOG_KEYS)?;
    let log = read_log(data, &map)?;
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
    if let Some(u) = &id.unidentifiable {
        if !args.force {
            return Err(anyhow::Error::new(NoAnswer(u.hint()))
                .context(u.to_string())
                .context(format!(
                    "not identifiable from {}, nothing written (--force writes it anyway)",
                    data.display()
                )));
        }
        eprintln!("warning: {u} ({})", u.hint());
    }
    if id.sigma_source == SigmaSource::RoundOff {
        eprintln!(
            "warning: the equations fit to round-off and no --force-noise is given: the sigmas are the round-off of the solution, not a measure of the noise"
        );
    }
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
            "structural_rank": id.structural_rank,
            "sigma_source": sigma_source(&id),
            "unidentifiable": id.unidentifiable.as_ref().map(|u| serde_json::json!({
                "parameters": u.unidentified,
                "message": format!("{u} ({})", u.hint()),
            })),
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
        "{:<48} {:>12} {:>12} {:>10}  unit (sigma from the {})",
        "base parameter",
        "prior",
        "estimate",
        "sigma",
        sigma_source(&id).replace('_', " ")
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

/// Where the σ's come from, as the JSON names it.
fn sigma_source(id: &Identification) -> &'static str {
    match id.sigma_source {
        SigmaSource::ForceNoise => "force_noise",
        SigmaSource::Residual => "residual",
        SigmaSource::RoundOff => "round_off",
    }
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
