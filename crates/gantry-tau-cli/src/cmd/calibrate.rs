//! `gantry-tau calibrate`: calibrate the parallel, non-parallel and/or general model from
//! measurements.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use gantry_tau::ModelKind;
use gantry_tau::calibration::floor::{FloorOptions, FloorStats, monte_carlo};
use gantry_tau::calibration::import::{
    check_units, join, parse_joints, parse_joints_named, parse_points, to_metres,
};
use gantry_tau::calibration::lm::LmOptions;
use gantry_tau::calibration::{
    CalibrationOptions, GeneralCalibration, GeneralFitMode, GeneralOptions, LengthUnit,
    Measurement, MeasurementSet, ModelCalibration, Outlier, OutlierOptions, OutlierPolicy,
    ParallelDirection, PriorSigmas, ScaleMode, TrackerFrame, Validation, calibrate_both,
    calibrate_explicit, calibrate_general, calibrate_nonparallel, calibrate_parallel,
    general_to_robot_frame, split_indices, to_robot_frame, validate, validate_robot,
};
use gantry_tau::robot::{ChainModel, Robot};
use gantry_tau_report::write_validation_plots;

use crate::common::{NoAnswer, RobotArg, check_range, parse_vec3};
use crate::json;
use crate::measurements::{parse_split, read_data};
use crate::output::{stats_line, write_texts};
use crate::plot_args::PlotArgs;

/// Which model(s) to calibrate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Which {
    /// Parallel tracks (one common direction).
    Parallel,
    /// Non-parallel tracks.
    Nonparallel,
    /// Both per-chain models, on the same poses.
    Both,
    /// The general model (69 parameters: every link, joint and track; from the non-parallel
    /// calibration).
    General,
    /// Parallel, non-parallel and general side by side, on the same poses.
    All,
}

/// `--general-fit`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum GeneralFit {
    /// All 69 parameters with the prior σ's (`--priors`, × `--prior-factor`) as regularisation.
    Prior,
    /// Least squares in the identifiable subspace of the start.
    Subspace,
}

/// `--units`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Units {
    /// Metres.
    M,
    /// Millimetres.
    Mm,
}

/// `--outliers`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Outliers {
    /// Find blunders (5 robust σ), fit without them, list them.
    Reject,
    /// Find and list them, fit on every pose.
    Report,
    /// No detection.
    Keep,
}

/// `--frame`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Frame {
    /// The written robot in the robot frame; the tracker frame in its own file.
    Robot,
    /// The written robot in the tracker (measurement) frame.
    Tracker,
}

/// Options of `gantry-tau calibrate`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Measurement file (CSV: q1,q2,q3,x,y,z[,sigma|weight][,rx,ry,rz]); with `--joints`, a
    /// tracker export of points (columns x,y,z by header name, optional point name and sigma).
    #[arg(long)]
    pub data: PathBuf,
    /// Log of the commanded cart positions (columns `q1,q2,q3`, `pos_1..3` or
    /// `position_1..3`, optional point name), joined with `--data` by point name when both name
    /// their points, else by row order.
    #[arg(long)]
    pub joints: Option<PathBuf>,
    /// The cart columns of `--joints`, `KEY=COLUMN,…` with the keys `q1`, `q2`, `q3` (e.g.
    /// `q1=Achse1,q2=Achse2,q3=Achse3`; all three).
    #[arg(long, value_name = "MAP", requires = "joints")]
    pub columns: Option<String>,
    /// Unit of every length in the data files (coordinates, cart positions, sigma).
    #[arg(long, value_enum, default_value = "m")]
    pub units: Units,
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
    /// Common track direction of the parallel model: `fit` (fitted jointly with the chains: the
    /// model's least-squares fit), `mean` (the mean of the non-parallel fit, as the paper) or a
    /// fixed unit direction `X,Y,Z` (measurement frame).
    #[arg(long, default_value = "fit", allow_hyphen_values = true)]
    pub parallel_direction: String,
    /// Blunders: `reject` (fit without poses beyond 5 robust σ, list them), `report` (list
    /// only) or `keep`.
    #[arg(long, value_enum, default_value = "reject")]
    pub outliers: Outliers,
    /// Write the robot file(s) even when the identifiability guard fails (its warnings are
    /// printed); without it such a calibration exits 1 and writes nothing.
    #[arg(long)]
    pub force: bool,
    /// Frame of the written robot: `robot` (the registered tracker transform removed and written
    /// to `<stem>-tracker.toml`, so `ik`/`simulate` take robot-frame coordinates) or `tracker`.
    #[arg(long, value_enum, default_value = "robot")]
    pub frame: Frame,
    /// Also refine each model by the explicit TCP-residual fit; the refit is what `--out` writes.
    #[arg(long)]
    pub explicit: bool,
    /// Maximum Levenberg–Marquardt iterations.
    #[arg(long, default_value_t = 100)]
    pub max_iterations: usize,
    /// Output robot file. With several models (`--model both` or `all`), `<stem>-nonparallel.toml`,
    /// `<stem>-parallel.toml` and `<stem>-general.toml` next to it; with `--frame robot` also
    /// `<stem>-tracker.toml`.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Write the Fig. 5 plot (error per validation pose) and a histogram (SVG + PNG) here.
    #[arg(long)]
    pub plots: Option<PathBuf>,
    /// Size and resolution of the plots.
    #[command(flatten)]
    pub plot: PlotArgs,
    /// Also compute the noise floor by Monte Carlo for tracker noise σ (m): the calibrated
    /// non-parallel model as the truth, the same poses, `--floor-trials` recalibrations.
    #[arg(long)]
    pub floor_sigma: Option<f64>,
    /// Trials of the Monte Carlo noise floor.
    #[arg(long, default_value_t = 20)]
    pub floor_trials: usize,
    /// General model: the prior σ's of the parameter groups, a TOML file with any of the keys
    /// `length_m`, `cart_joint_m`, `plate_joint_m`, `track_origin_m`, `track_angle_rad`,
    /// `track_scale`, `encoder_zero_m`, `frame_translation_m`, `frame_rotation_rad` (defaults
    /// 1 mm, 0.1°, 1e-3).
    #[arg(long)]
    pub priors: Option<PathBuf>,
    /// General model: how the combinations the poses do not identify are handled.
    #[arg(long, value_enum, default_value = "prior")]
    pub general_fit: GeneralFit,
    /// General model, `--general-fit prior`: widening of the prior σ's (1: as they are).
    #[arg(long, default_value_t = 1.0)]
    pub prior_factor: f64,
    /// General model: σ of a measured TCP coordinate (m), which weighs the orientations
    /// and the priors against the positions.
    #[arg(long, default_value_t = 25e-6)]
    pub tcp_sigma: f64,
    /// General model: σ of a measured orientation component (`rx,ry,rz` columns), rad.
    #[arg(long, default_value_t = 1e-4)]
    pub orientation_sigma: f64,
    /// General model: ignore the `rx,ry,rz` columns.
    #[arg(long)]
    pub no_orientation: bool,
    /// Print JSON (keys `parallel`, `nonparallel`, `general`; validation in mm) instead of text.
    #[arg(long)]
    pub json: bool,
}

struct Result1 {
    key: &'static str,
    cal: ModelCalibration,
    validation: Validation,
    explicit: Option<(gantry_tau::calibration::ExplicitCalibration, Validation)>,
    /// The output robot file, its text and what it holds (written once everything succeeded).
    file: Option<(PathBuf, String, String)>,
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

/// Reads the measurements: a plain measurement file, or a tracker export joined with a joint
/// log; converted to m and checked for the wrong unit.
fn load(args: &Args) -> Result<MeasurementSet> {
    let unit = match args.units {
        Units::M => LengthUnit::M,
        Units::Mm => LengthUnit::Mm,
    };
    let read = |p: &Path| {
        crate::common::read_text(
            p,
            crate::common::MAX_CSV_BYTES,
            crate::common::MAX_LINE_BYTES,
        )
    };
    let set = match &args.joints {
        Some(joints) => {
            let points = parse_points(&read(&args.data)?, unit)
                .with_context(|| args.data.display().to_string())?;
            let q = read_joints(&read(joints)?, unit, args.columns.as_deref())
                .with_context(|| joints.display().to_string())?;
            join(&points, &q).context("joining the tracker points with the joint log")?
        }
        None => {
            let mut set = read_data(&args.data)?;
            to_metres(&mut set, unit);
            set
        }
    };
    check_units(&set, unit).with_context(|| args.data.display().to_string())?;
    Ok(set)
}

/// The rows of the joint log `text`: its cart columns by the usual names, or by `--columns`.
fn read_joints(
    text: &str,
    unit: LengthUnit,
    columns: Option<&str>,
) -> Result<Vec<gantry_tau::calibration::import::Row>> {
    let keys = ["q1", "q2", "q3"];
    let map = crate::columns::parse(columns, &keys)?;
    if columns.is_none() {
        return Ok(parse_joints(text, unit)?);
    }
    let named = keys.map(|k| map.get(k));
    let [Some(a), Some(b), Some(c)] = named else {
        return Err(crate::common::Usage(
            "--columns: name all three cart columns (q1=…,q2=…,q3=…)".into(),
        )
        .into());
    };
    Ok(parse_joints_named(text, unit, [a, b, c])?)
}

fn parse_parallel_direction(s: &str) -> Result<ParallelDirection> {
    Ok(match s {
        "fit" => ParallelDirection::Fit,
        "mean" => ParallelDirection::NonparallelMean,
        _ => ParallelDirection::Given(
            parse_direction(s)
                .context("--parallel-direction must be `fit`, `mean` or a direction X,Y,Z")?,
        ),
    })
}

/// Runs `gantry-tau calibrate`.
#[allow(clippy::too_many_lines)]
pub fn run(args: &Args) -> Result<()> {
    // Every option is checked before anything is computed or written.
    if let Some(sigma) = args.floor_sigma {
        check_range("--floor-sigma", sigma, f64::MIN_POSITIVE, 1.0)?;
        anyhow::ensure!(
            !matches!(args.model, Which::Parallel | Which::General),
            "--floor-sigma needs the non-parallel model"
        );
    }
    if !(2..=MAX_FLOOR_TRIALS).contains(&args.floor_trials) {
        anyhow::bail!(
            "--floor-trials must be in [2, {MAX_FLOOR_TRIALS}] (got {})",
            args.floor_trials
        );
    }
    let direction = parse_parallel_direction(&args.parallel_direction)?;
    let nominal_robot = args.robot.load()?;
    let nominal = ChainModel::nonparallel(&nominal_robot);
    let data = load(args)?;
    let (cal_rows, val_rows) = match parse_split(&args.split)? {
        None => {
            let all: Vec<usize> = (0..data.len()).collect();
            (all.clone(), all)
        }
        Some(rule) => split_indices(data.len(), rule),
    };
    let pick = |rows: &[usize]| {
        rows.iter()
            .map(|&k| data.measurements[k])
            .collect::<Vec<_>>()
    };
    let (cal, val) = (pick(&cal_rows), pick(&val_rows));
    anyhow::ensure!(!val.is_empty(), "the split leaves no validation poses");
    let policy = match args.outliers {
        Outliers::Reject => OutlierPolicy::Reject,
        Outliers::Report => OutlierPolicy::Report,
        Outliers::Keep => OutlierPolicy::Keep,
    };
    let options = CalibrationOptions {
        lm: LmOptions {
            max_iterations: args.max_iterations,
            ..CalibrationOptions::default().lm
        },
        scale: match args.scale.as_str() {
            "free" => ScaleMode::Free,
            "fixed" => ScaleMode::Fixed,
            s => anyhow::bail!("--scale must be `free` or `fixed`, got `{s}`"),
        },
        register: true,
        outliers: OutlierOptions {
            policy,
            ..OutlierOptions::default()
        },
        enforce_guard: !args.force,
        ..CalibrationOptions::default()
    };
    let general_options = general_options(args, &options)?;
    let mut fits: Vec<(&'static str, ModelCalibration)> = Vec::new();
    match args.model {
        Which::General => {}
        Which::Both | Which::All => {
            let (np, p) = calibrate_both(&cal, &nominal, direction, &options)?;
            fits.push(("nonparallel", np));
            fits.push(("parallel", p));
        }
        Which::Nonparallel => fits.push((
            "nonparallel",
            calibrate_nonparallel(&cal, &nominal, &options)?,
        )),
        Which::Parallel => fits.push((
            "parallel",
            calibrate_parallel(&cal, &nominal, direction, &options)?,
        )),
    }
    let general = match args.model {
        Which::General | Which::All => {
            Some(calibrate_general(&cal, &nominal_robot, &general_options)?)
        }
        _ => None,
    };
    // Blunders among the validation poses are judged by the non-parallel model.
    let detector = match fits.iter().find(|(k, _)| *k == "nonparallel") {
        Some((_, np)) => Some(np.clone()),
        None if general.is_some() => general.as_ref().map(|g| g.start.clone()),
        None if policy != OutlierPolicy::Keep => Some(calibrate_nonparallel(
            &cal,
            &nominal,
            &CalibrationOptions {
                enforce_guard: false,
                ..options
            },
        )?),
        None => None,
    };
    // Blunders among the validation poses: the calibration's rule, σ̂ and limit.
    let val_outliers = detector
        .as_ref()
        .map_or_else(Vec::new, |d| d.report.outliers.judge(&d.model, &val));
    let val_used = detector.as_ref().map_or_else(
        || val.clone(),
        |d| d.report.outliers.kept(&val, &val_outliers),
    );
    anyhow::ensure!(!val_used.is_empty(), "every validation pose is an outlier");
    let both = fits.len() + usize::from(general.is_some()) > 1;
    let mut tracker_frame: Option<TrackerFrame> = None;
    let mut results = Vec::new();
    for (key, fit) in fits {
        let validation = validate(&fit.model, &val_used);
        let explicit = if args.explicit {
            let ex = explicit_refit(&cal, &fit, key, &options)?;
            let v = validate(&ex.model, &val_used);
            Some((ex, v))
        } else {
            None
        };
        let file = match &args.out {
            Some(out) => {
                let path = out_path(out, key, both);
                let (chosen, what) = match &explicit {
                    Some((ex, _)) => (&ex.model, "the explicit TCP-residual refit"),
                    None => (&fit.model, "the closure-residual calibration"),
                };
                let (written, frame_words) = match args.frame {
                    Frame::Robot => {
                        let (m, tf) = to_robot_frame(chosen, &fit.report.outliers, &cal, &nominal)?;
                        tracker_frame = Some(tf);
                        (m, "robot frame")
                    }
                    Frame::Tracker => (chosen.clone(), "tracker frame"),
                };
                let robot = written.to_robot(
                    &nominal_robot,
                    &format!("{}-calibrated-{key}", nominal_robot.params().name),
                )?;
                let text = robot.to_toml_string();
                Robot::from_toml_str(&text).context("the calibrated robot file does not reload")?;
                let model_name = if key == "parallel" {
                    "parallel"
                } else {
                    "non-parallel"
                };
                let words = format!("{what} of the {model_name} model, {frame_words}");
                Some((path, text, words))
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
    let general = match general {
        Some(g) => Some(general_result(
            args,
            g,
            &cal,
            &val_used,
            &nominal_robot,
            both,
        )?),
        None => None,
    };
    if let Some(tf) = general.as_ref().and_then(|g| g.frame) {
        tracker_frame = Some(tf);
    }
    let floor = match (
        args.floor_sigma,
        results.iter().find(|r| r.key == "nonparallel"),
    ) {
        (Some(sigma), Some(np)) => {
            let q = |s: &[Measurement]| s.iter().map(|m| m.q).collect::<Vec<_>>();
            Some(monte_carlo(
                &np.cal.model,
                &nominal,
                &q(&cal),
                &q(&val_used),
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
    let tracker_file = match (&args.out, tracker_frame) {
        (Some(out), Some(tf)) => {
            let stem = out.file_stem().map_or_else(
                || "calibrated".to_owned(),
                |s| s.to_string_lossy().into_owned(),
            );
            Some((out.with_file_name(format!("{stem}-tracker.toml")), tf))
        }
        _ => None,
    };
    // One run's files as a set: a killed run never leaves them mixed with an earlier run's.
    let tracker_text = tracker_file.as_ref().map(|(_, tf)| tf.to_toml_string());
    let files: Vec<(&Path, &str)> = results
        .iter()
        .filter_map(|r| r.file.as_ref())
        .chain(general.iter().filter_map(|g| g.file.as_ref()))
        .map(|(path, text, _)| (path.as_path(), text.as_str()))
        .chain(
            tracker_file
                .as_ref()
                .zip(tracker_text.as_deref())
                .map(|((path, _), text)| (path.as_path(), text)),
        )
        .collect();
    write_texts(&files)?;
    let plots = match &args.plots {
        Some(dir) => write_plots(dir, &results, general.as_ref(), &args.plot)?,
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
    if let Some(g) = &general {
        if !g.cal.report.converged() {
            eprintln!("warning: the general fit did not converge (see termination)");
        }
        for f in &g.cal.report.guard {
            eprintln!("warning: {f}");
        }
    }
    // Outliers as 1-based data rows of the file.
    let rows = |list: &[Outlier], rows: &[usize], set: &str| -> Vec<serde_json::Value> {
        list.iter()
            .map(|o| {
                serde_json::json!({
                    "row": rows[o.index] + 1,
                    "set": set,
                    "residual_mm": o.residual_m.map(|e| e * 1e3),
                    "standardized": o.standardized,
                })
            })
            .collect()
    };
    let cal_outliers = results
        .first()
        .map(|r| r.cal.report.outliers.clone())
        .or_else(|| general.as_ref().map(|g| g.cal.report.outliers.clone()))
        .expect("one model at least");
    let mut outlier_rows = rows(&cal_outliers.outliers, &cal_rows, "calibration");
    outlier_rows.extend(rows(&val_outliers, &val_rows, "validation"));
    if args.json {
        let mut out = serde_json::Map::new();
        out.insert("robot".into(), nominal_robot.params().name.clone().into());
        let mut models: Vec<&str> = results.iter().map(|r| r.key).collect();
        if general.is_some() {
            models.push("general");
        }
        out.insert("models".into(), models.into());
        out.insert("data".into(), args.data.display().to_string().into());
        out.insert("calibration_poses".into(), cal.len().into());
        out.insert("validation_poses".into(), val_used.len().into());
        out.insert("split".into(), args.split.clone().into());
        out.insert(
            "outliers".into(),
            serde_json::json!({
                "policy": policy,
                "threshold_sigma": cal_outliers.options.threshold,
                "robust_sigma_mm": cal_outliers.robust_sigma_m.map(|s| s * 1e3),
                "limit_mm": cal_outliers.limit_m.map(|s| s * 1e3),
                "systematic": cal_outliers.systematic,
                "rows": outlier_rows,
            }),
        );
        for r in &results {
            let mut m = serde_json::json!({
                "parameters": json::calibration_report(&r.cal.report)?,
                "converged": r.cal.report.converged(),
                "validation": json::stats_mm(&r.validation.stats),
                "errors_mm": json::errors_mm(&r.validation.errors),
                "robot_file": r.file.as_ref().map(|(p, _, _)| p.display().to_string()),
                "robot_file_holds": r.file.as_ref().map(|(_, _, w)| w.clone()),
            });
            if let Some((ex, v)) = &r.explicit {
                m["explicit"] = serde_json::json!({
                    "chains": json::chains(ex.model.chains()),
                    "rms_tcp_mm": ex.rms_tcp * 1e3,
                    "iterations": ex.iterations,
                    "termination": ex.termination,
                    "converged": ex.termination.converged(),
                    "identifiability": json::identifiability(&ex.identifiability, "m")?,
                    "validation": json::stats_mm(&v.stats),
                });
            }
            out.insert(r.key.into(), m);
        }
        if let Some(g) = &general {
            out.insert(
                "general".into(),
                serde_json::json!({
                    "parameters": json::general_calibration(&g.cal)?,
                    "converged": g.cal.report.converged(),
                    "validation": json::stats_mm(&g.validation.stats),
                    "errors_mm": json::errors_mm(&g.validation.errors),
                    "robot_file": g.file.as_ref().map(|(p, _, _)| p.display().to_string()),
                    "robot_file_holds": g.file.as_ref().map(|(_, _, w)| w.clone()),
                }),
            );
        }
        if let Some((path, tf)) = &tracker_file {
            let (yaw, elevation, roll) = tf.angles_deg();
            out.insert(
                "tracker_frame".into(),
                serde_json::json!({
                    "file": path.display().to_string(),
                    "yaw_deg": yaw,
                    "elevation_deg": elevation,
                    "roll_deg": roll,
                    "translation_m": tf.translation,
                }),
            );
        }
        if let Some(f) = &floor {
            out.insert(
                "noise_floor".into(),
                serde_json::json!({
                    "sigma_mm": f.options.sigma * 1e3,
                    "trials": f.options.trials,
                    "calibrated": mm(&f.calibrated),
                    "truth": mm(&f.truth),
                    "analytic_mean_mm": f.analytic_mean * 1e3,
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
            val_used.len(),
            args.split
        );
        print_outliers(&cal_outliers, &outlier_rows, policy);
        for r in &results {
            println!();
            print!("{}", r.cal.report.table());
            println!("validation: {}", stats_line(&r.validation.stats));
            if let Some((ex, v)) = &r.explicit {
                // `explicit_refit` refuses a refit that did not converge.
                println!(
                    "explicit TCP-residual refit: rms {:.4} mm on the calibration poses, converged; validation: {}",
                    ex.rms_tcp * 1e3,
                    stats_line(&v.stats)
                );
            }
            if let Some((f, _, what)) = &r.file {
                println!("wrote {} ({what})", f.display());
            }
        }
        if let Some(g) = &general {
            println!();
            print!("{}", g.cal.table());
            println!("validation: {}", stats_line(&g.validation.stats));
            if let Some((f, _, what)) = &g.file {
                println!("wrote {} ({what})", f.display());
            }
        }
        if let Some((path, tf)) = &tracker_file {
            let (yaw, elevation, roll) = tf.angles_deg();
            println!(
                "wrote {} (tracker frame: yaw {yaw:.4}°, elevation {elevation:.4}°, roll {roll:.4}°, \
                 robot origin at ({:.4}, {:.4}, {:.4}) m in tracker coordinates)",
                path.display(),
                tf.translation.x,
                tf.translation.y,
                tf.translation.z
            );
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

/// The explicit TCP-residual refit of `fit` on the calibration poses `cal` it kept (its
/// blunders, a pose without forward kinematics among them, left out). A refit that cannot start
/// or does not converge is an error (exit 1: no answer), before anything is written.
fn explicit_refit(
    cal: &[Measurement],
    fit: &ModelCalibration,
    key: &str,
    options: &CalibrationOptions,
) -> Result<gantry_tau::calibration::ExplicitCalibration> {
    let outliers = &fit.report.outliers;
    let kept = outliers.kept(cal, &outliers.outliers);
    let what = format!("the explicit TCP-residual refit of the {key} model");
    let ex = calibrate_explicit(&kept, &fit.model, &options.lm).with_context(|| what.clone())?;
    if !ex.termination.converged() {
        return Err(anyhow::Error::new(NoAnswer(format!(
            "{what} on {} poses: {}; nothing written",
            kept.len(),
            ex.termination
        ))));
    }
    Ok(ex)
}

/// The general model's calibration with its validation and output file.
struct GeneralResult {
    cal: GeneralCalibration,
    validation: Validation,
    /// The output robot file, its text and what it holds.
    file: Option<(PathBuf, String, String)>,
    /// The tracker frame of `--frame robot`.
    frame: Option<TrackerFrame>,
}

/// The options of the general fit from the command line.
fn general_options(args: &Args, options: &CalibrationOptions) -> Result<GeneralOptions> {
    check_range("--prior-factor", args.prior_factor, 1e-6, 1e6)?;
    check_range("--tcp-sigma", args.tcp_sigma, 1e-9, 1.0)?;
    check_range("--orientation-sigma", args.orientation_sigma, 1e-9, 1.0)?;
    let priors = match &args.priors {
        Some(path) => {
            let text = crate::common::read_text(
                path,
                crate::common::MAX_CSV_BYTES,
                crate::common::MAX_LINE_BYTES,
            )?;
            let p: PriorSigmas =
                toml::from_str(&text).with_context(|| format!("reading {}", path.display()))?;
            p.validate().with_context(|| path.display().to_string())?;
            p
        }
        None => PriorSigmas::default(),
    };
    Ok(GeneralOptions {
        per_chain: *options,
        lm: LmOptions {
            max_iterations: args.max_iterations,
            ..GeneralOptions::default().lm
        },
        priors,
        mode: match args.general_fit {
            GeneralFit::Prior => GeneralFitMode::Prior {
                factor: args.prior_factor,
            },
            GeneralFit::Subspace => GeneralFitMode::Subspace,
        },
        orientation: !args.no_orientation,
        position_sigma_m: args.tcp_sigma,
        orientation_sigma_rad: args.orientation_sigma,
        ..GeneralOptions::default()
    })
}

/// Validates the general calibration `g` and prepares its robot file.
fn general_result(
    args: &Args,
    g: GeneralCalibration,
    cal: &[Measurement],
    val: &[Measurement],
    nominal: &Robot,
    several: bool,
) -> Result<GeneralResult> {
    let validation = validate_robot(&g.robot, val);
    let mut frame = None;
    let file = match &args.out {
        Some(out) => {
            let (robot, frame_words) = match args.frame {
                Frame::Robot => {
                    let (r, tf) = general_to_robot_frame(&g, cal, nominal)?;
                    frame = Some(tf);
                    (r, "robot frame")
                }
                Frame::Tracker => (g.robot.clone(), "tracker frame"),
            };
            let mut p = robot.params().clone();
            p.name = format!("{}-calibrated-general", nominal.params().name);
            p.description = format!(
                "general-model calibration (69 parameters) of `{}` from {} poses of {}",
                nominal.params().name,
                g.report.measurements,
                args.data.display()
            );
            let text = Robot::new(p)?.to_toml_string();
            Robot::from_toml_str(&text).context("the calibrated robot file does not reload")?;
            let words = format!("the general-model calibration, {frame_words}");
            Some((out_path(out, "general", several), text, words))
        }
        None => None,
    };
    Ok(GeneralResult {
        cal: g,
        validation,
        file,
        frame,
    })
}

fn print_outliers(
    report: &gantry_tau::calibration::OutlierReport,
    rows: &[serde_json::Value],
    policy: OutlierPolicy,
) {
    if policy == OutlierPolicy::Keep {
        println!("outliers: not checked (--outliers keep)");
        return;
    }
    let sigma = report.robust_sigma_m.unwrap_or(0.0) * 1e3;
    let limit = report.limit_m.unwrap_or(0.0) * 1e3;
    let rule = if report.systematic {
        format!(
            "beyond {limit:.3} mm (σ̂ = {sigma:.4} mm; more than {:.0} % of the poses exceed {} σ̂: \
             the residuals are the model's misfit, so the limit is twice their 95th percentile)",
            report.options.max_fraction * 100.0,
            report.options.threshold
        )
    } else {
        format!(
            "beyond {} robust σ (σ̂ = {sigma:.4} mm, limit {limit:.3} mm)",
            report.options.threshold
        )
    };
    let verb = if policy == OutlierPolicy::Reject {
        "rejected"
    } else {
        "found (kept in the fit)"
    };
    if rows.is_empty() {
        println!("outliers: none {rule}");
        return;
    }
    let list: Vec<String> = rows
        .iter()
        .map(|r| {
            let residual = r["residual_mm"]
                .as_f64()
                .map_or_else(|| "no FK".to_owned(), |e| format!("{e:.3} mm"));
            format!(
                "row {} ({}, {residual})",
                r["row"],
                r["set"].as_str().unwrap_or("")
            )
        })
        .collect();
    println!(
        "outliers: {} {verb} {rule}: {}",
        rows.len(),
        list.join(", ")
    );
}

fn mm(s: &FloorStats) -> serde_json::Value {
    serde_json::json!({
        "mean_mm": s.mean * 1e3,
        "median_mm": s.median * 1e3,
        "p95_mm": s.p95 * 1e3,
        "max_mm": s.max * 1e3,
    })
}

fn write_plots(
    dir: &Path,
    results: &[Result1],
    general: Option<&GeneralResult>,
    plot: &PlotArgs,
) -> Result<Vec<PathBuf>> {
    let mut named: Vec<(ModelKind, &Validation)> = results
        .iter()
        .map(|r| {
            let kind = if r.key == "parallel" {
                ModelKind::Parallel
            } else {
                ModelKind::Nonparallel
            };
            (kind, &r.validation)
        })
        .collect();
    if let Some(g) = general {
        named.push((ModelKind::General, &g.validation));
    }
    Ok(write_validation_plots(dir, &named, &plot.options()?)?)
}
