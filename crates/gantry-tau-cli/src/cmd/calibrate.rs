//! `gantry-tau calibrate`: calibrate the parallel and/or non-parallel model from measurements.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use gantry_tau::calibration::floor::{FloorOptions, FloorStats, monte_carlo};
use gantry_tau::calibration::lm::LmOptions;
use gantry_tau::calibration::{
    CalibrationOptions, ModelCalibration, ParallelDirection, ScaleMode, Validation,
    calibrate_explicit, calibrate_nonparallel, calibrate_parallel, parallel_direction, split,
    validate,
};
use gantry_tau::robot::{ChainModel, Robot};
use gantry_tau_report::write_validation_plots;

use crate::common::{RobotArg, check_range, parse_vec3};
use crate::measurements::{parse_split, read_data};
use crate::output::{stats_line, stats_mm, write_text};

/// Which model(s) to calibrate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Which {
    /// Parallel tracks (one common direction).
    Parallel,
    /// Non-parallel tracks.
    Nonparallel,
    /// Both (the parallel model's direction = mean of the non-parallel fit).
    Both,
}

/// Options of `gantry-tau calibrate`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Measurement file (CSV: q1,q2,q3,x,y,z[,sigma|weight][,rx,ry,rz]).
    #[arg(long)]
    pub data: PathBuf,
    /// Which model(s).
    #[arg(long, value_enum, default_value = "both")]
    pub model: Which,
    /// The nominal robot: initial guess, strokes, masses, and the template of the output files.
    #[command(flatten)]
    pub robot: RobotArg,
    /// Calibration/validation split: `alternate` (even rows calibrate, odd validate: the
    /// paper), `first:F`, `every:N`, or `all` (calibrate and validate on everything).
    #[arg(long, default_value = "alternate")]
    pub split: String,
    /// Non-parallel scale: `free` (explicit scale |c|) or `fixed` (nominal scale).
    #[arg(long, default_value = "free")]
    pub scale: String,
    /// Common direction of the parallel model `X,Y,Z` (measurement frame); default: the mean
    /// of the non-parallel fit (or of the registered nominal model with `--model parallel`).
    #[arg(long, allow_hyphen_values = true)]
    pub parallel_direction: Option<String>,
    /// Also refine each model by the explicit TCP-residual fit and report it.
    #[arg(long)]
    pub explicit: bool,
    /// Maximum Levenberg–Marquardt iterations.
    #[arg(long, default_value_t = 100)]
    pub max_iterations: usize,
    /// Output robot file. With `--model both`, `<stem>-nonparallel.toml` and
    /// `<stem>-parallel.toml` next to it.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Write the Fig. 5 plot (error per validation pose) and a histogram (SVG + PNG) here.
    #[arg(long)]
    pub plots: Option<PathBuf>,
    /// Also compute the noise floor by Monte Carlo for tracker noise σ (m): the calibrated
    /// non-parallel model as the truth, the same poses, `--floor-trials` recalibrations.
    #[arg(long)]
    pub floor_sigma: Option<f64>,
    /// Trials of the Monte Carlo noise floor.
    #[arg(long, default_value_t = 20)]
    pub floor_trials: usize,
    /// Print JSON (keys `parallel`, `nonparallel`; validation in mm) instead of text.
    #[arg(long)]
    pub json: bool,
}

struct Result1 {
    key: &'static str,
    cal: ModelCalibration,
    validation: Validation,
    explicit: Option<(gantry_tau::calibration::ExplicitCalibration, Validation)>,
    /// The output robot file and its text (written once everything else succeeded).
    file: Option<(PathBuf, String)>,
}

fn out_path(out: &Path, key: &str, both: bool) -> PathBuf {
    if !both {
        return out.to_owned();
    }
    let stem = out.file_stem().map_or_else(
        || "calibrated".to_owned(),
        |s| s.to_string_lossy().into_owned(),
    );
    out.with_file_name(format!("{stem}-{key}.toml"))
}

/// Most noise-floor trials (`--floor-trials`).
const MAX_FLOOR_TRIALS: usize = 10_000;

/// `X,Y,Z` as a unit vector; any non-zero finite vector (scaled by its largest component first,
/// so that neither `1e308,1e308,0` nor `1e-300,0,0` over- or underflows).
fn parse_direction(s: &str) -> Result<gantry_tau::math::Vec3> {
    let v = parse_vec3(s)?;
    let m = v.amax();
    if m == 0.0 {
        anyhow::bail!("`{s}` is the zero vector, which has no direction");
    }
    let u = (v / m).normalize();
    anyhow::ensure!(
        u.iter().all(|c| c.is_finite()),
        "`{s}` cannot be normalised"
    );
    Ok(u)
}

/// Runs `gantry-tau calibrate`.
pub fn run(args: &Args) -> Result<()> {
    // Every option is checked before anything is computed or written.
    if let Some(sigma) = args.floor_sigma {
        check_range("--floor-sigma", sigma, f64::MIN_POSITIVE, 1.0)?;
        anyhow::ensure!(
            args.model != Which::Parallel,
            "--floor-sigma needs the non-parallel model"
        );
    }
    if !(2..=MAX_FLOOR_TRIALS).contains(&args.floor_trials) {
        anyhow::bail!(
            "--floor-trials must be in [2, {MAX_FLOOR_TRIALS}] (got {})",
            args.floor_trials
        );
    }
    let given = args
        .parallel_direction
        .as_deref()
        .map(parse_direction)
        .transpose()
        .context("--parallel-direction")?;
    let nominal_robot = args.robot.load()?;
    let nominal = ChainModel::nonparallel(&nominal_robot);
    let data = read_data(&args.data)?;
    let (cal, val) = match parse_split(&args.split)? {
        None => (data.measurements.clone(), data.measurements.clone()),
        Some(rule) => split(&data.measurements, rule),
    };
    anyhow::ensure!(!val.is_empty(), "the split leaves no validation poses");
    let options = CalibrationOptions {
        lm: LmOptions {
            max_iterations: args.max_iterations,
            ..LmOptions::default()
        },
        scale: match args.scale.as_str() {
            "free" => ScaleMode::Free,
            "fixed" => ScaleMode::Fixed,
            s => anyhow::bail!("--scale must be `free` or `fixed`, got `{s}`"),
        },
        register: true,
    };
    let mut fits: Vec<(&'static str, ModelCalibration)> = Vec::new();
    if matches!(args.model, Which::Nonparallel | Which::Both) {
        fits.push((
            "nonparallel",
            calibrate_nonparallel(&cal, &nominal, &options)?,
        ));
    }
    if matches!(args.model, Which::Parallel | Which::Both) {
        let rule = given.map_or(ParallelDirection::NonparallelMean, ParallelDirection::Given);
        let nonparallel = fits.first().map(|(_, np)| &np.model);
        let c = parallel_direction(rule, &cal, &nominal, nonparallel)?;
        fits.push(("parallel", calibrate_parallel(&cal, &nominal, c, &options)?));
    }
    let both = fits.len() == 2;
    let mut results = Vec::new();
    for (key, fit) in fits {
        let validation = validate(&fit.model, &val);
        let explicit = if args.explicit {
            let ex = calibrate_explicit(&cal, &fit.model, &options.lm)?;
            let v = validate(&ex.model, &val);
            Some((ex, v))
        } else {
            None
        };
        let file = match &args.out {
            Some(out) => {
                let path = out_path(out, key, both);
                let robot = fit.model.to_robot(
                    &nominal_robot,
                    &format!("{}-calibrated-{key}", nominal_robot.params().name),
                )?;
                let text = robot.to_toml_string();
                Robot::from_toml_str(&text).context("the calibrated robot file does not reload")?;
                Some((path, text))
            }
            None => None,
        };
        results.push(Result1 {
            key,
            cal: fit,
            validation,
            explicit,
            file,
        });
    }
    let floor = match (
        args.floor_sigma,
        results.iter().find(|r| r.key == "nonparallel"),
    ) {
        (Some(sigma), Some(np)) => {
            let q = |s: &[gantry_tau::calibration::Measurement]| {
                s.iter().map(|m| m.q).collect::<Vec<_>>()
            };
            Some(monte_carlo(
                &np.cal.model,
                &nominal,
                &q(&cal),
                &q(&val),
                &FloorOptions {
                    sigma,
                    trials: args.floor_trials,
                    seed: 1,
                },
                &options,
            )?)
        }
        (Some(_), None) => anyhow::bail!("--floor-sigma needs the non-parallel model"),
        (None, _) => None,
    };
    // Nothing is written before every computation has succeeded; each file is atomic.
    for (path, text) in results.iter().filter_map(|r| r.file.as_ref()) {
        write_text(path, text)?;
    }
    let plots = match &args.plots {
        Some(dir) => write_plots(dir, &results)?,
        None => Vec::new(),
    };
    for r in &results {
        if !r.cal.report.converged() {
            eprintln!(
                "warning: the {} fit did not converge on every chain (see termination)",
                r.key
            );
        }
    }
    if args.json {
        let mut out = serde_json::Map::new();
        out.insert("data".into(), args.data.display().to_string().into());
        out.insert("calibration_poses".into(), cal.len().into());
        out.insert("validation_poses".into(), val.len().into());
        out.insert("split".into(), args.split.clone().into());
        for r in &results {
            let mut m = serde_json::json!({
                "parameters": r.cal.report,
                "validation": stats_mm(&r.validation.stats),
                "errors_mm": r.validation.errors.iter().map(|e| e.map(|e| e * 1e3)).collect::<Vec<_>>(),
                "robot_file": r.file.as_ref().map(|(p, _)| p.display().to_string()),
            });
            if let Some((ex, v)) = &r.explicit {
                m["explicit"] = serde_json::json!({
                    "chains": ex.model.chains(),
                    "rms_tcp_mm": ex.rms_tcp * 1e3,
                    "iterations": ex.iterations,
                    "termination": ex.termination,
                    "identifiability": ex.identifiability,
                    "validation": stats_mm(&v.stats),
                });
            }
            out.insert(r.key.into(), m);
        }
        if let Some(f) = &floor {
            out.insert(
                "noise_floor".into(),
                serde_json::json!({
                    "sigma_mm": f.options.sigma * 1e3,
                    "trials": f.options.trials,
                    "calibrated": mm(&f.calibrated),
                    "truth": mm(&f.truth),
                    "analytic_mean": f.analytic_mean * 1e3,
                }),
            );
        }
        out.insert(
            "plots".into(),
            plots
                .iter()
                .map(|p| p.display().to_string())
                .collect::<Vec<_>>()
                .into(),
        );
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        println!(
            "{}: {} calibration poses, {} validation poses (split {})",
            args.data.display(),
            cal.len(),
            val.len(),
            args.split
        );
        for r in &results {
            println!();
            print!("{}", r.cal.report.table());
            println!("validation: {}", stats_line(&r.validation.stats));
            if let Some((ex, v)) = &r.explicit {
                println!(
                    "explicit TCP-residual refit: rms {:.4} mm on the calibration poses, {:?}; validation: {}",
                    ex.rms_tcp * 1e3,
                    ex.termination,
                    stats_line(&v.stats)
                );
            }
            if let Some((f, _)) = &r.file {
                println!("wrote {}", f.display());
            }
        }
        if let Some(f) = &floor {
            println!();
            println!(
                "noise floor (Monte Carlo, {} trials, σ = {:.4} mm): calibrated non-parallel mean {:.4} mm \
                 (median {:.4}, p95 {:.4}, max {:.4}); the truth itself {:.4} mm; analytic 2σ√(2/π) = {:.4} mm",
                f.options.trials,
                f.options.sigma * 1e3,
                f.calibrated.mean * 1e3,
                f.calibrated.median * 1e3,
                f.calibrated.p95 * 1e3,
                f.calibrated.max * 1e3,
                f.truth.mean * 1e3,
                f.analytic_mean * 1e3
            );
        }
        for p in &plots {
            println!("wrote {}", p.display());
        }
    }
    Ok(())
}

fn mm(s: &FloorStats) -> serde_json::Value {
    serde_json::json!({
        "mean": s.mean * 1e3,
        "median": s.median * 1e3,
        "p95": s.p95 * 1e3,
        "max": s.max * 1e3,
    })
}

fn write_plots(dir: &Path, results: &[Result1]) -> Result<Vec<PathBuf>> {
    let named: Vec<(String, &Validation)> = results
        .iter()
        .map(|r| (format!("{} model", r.key), &r.validation))
        .collect();
    Ok(write_validation_plots(dir, &named)?)
}
