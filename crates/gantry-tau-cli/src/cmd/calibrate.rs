//! `gantry-tau calibrate`: calibrate the parallel, non-parallel and/or general model from
//! measurements. The study is [`gantry_tau::api::calibrate`]; here the arguments become its
//! request, and its result is printed (text or `--json`) and its files written.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use gantry_tau::ModelKind;
use gantry_tau::api::calibrate::{CalibrateOptions, CalibrateRequest, Calibration, calibrate};
use gantry_tau_report::write_figure_with;
use gantry_tau_report::write_validation_plots;

use crate::common::RobotArg;
use crate::output::write_texts;
use crate::plot_args::PlotArgs;

mod inputs;
mod text;

use inputs::{load, priors, study_error};

/// The general model's prior σ's from a TOML file (`--priors`).
pub(crate) fn priors_file(path: &Path) -> Result<gantry_tau::calibration::PriorSigmas> {
    priors(path)
}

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

/// `--track-map-selection`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum TrackMapSelection {
    /// Only when the straight model fails the adequacy test.
    Auto,
    /// Always.
    Always,
}

/// `--orientation-mount`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum OrientationMount {
    /// The probe's axes are the plate's; a constant offset over 1.15° is refused.
    Known,
    /// The probe sits on the plate turned by an unknown constant rotation, estimated with the
    /// fit (the orientations then inform it only through how the plate turns between poses).
    Estimated,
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
    /// tracker export of points (columns x,y,z by header name, optional point name, sigma or
    /// U(95) [X,Y,Z] per point, a 6-DOF probe's Q0..Q3; the columns read and ignored are
    /// printed). A ballbar or a touch probe: `calibrate-instruments`.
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
    /// General model: how the measured orientations (a 6-DOF probe's) sit on the plate.
    #[arg(long, value_enum, default_value = "known")]
    pub orientation_mount: OrientationMount,
    /// General model: fit per-track error maps (positioning and straightness as cubic
    /// B-splines of q with KNOTS knots over the data's range, default 16) jointly with the 69
    /// parameters; written into the robot file (`[tracks.error_map]`).
    #[arg(long, value_name = "KNOTS", num_args = 0..=1, default_missing_value = "16")]
    pub track_maps: Option<usize>,
    /// General model, `--track-maps`: fit the maps only when the straight model fails the
    /// adequacy test (`auto`), or always.
    #[arg(long, value_enum, default_value = "auto")]
    pub track_map_selection: TrackMapSelection,
    /// General model, `--track-maps`: the maps' roughness prior τ (m; the σ of a second
    /// difference of their coefficients). Default: chosen by the marginal likelihood, one per
    /// kind of error (positioning, horizontal and vertical straightness) for the three tracks.
    #[arg(long)]
    pub track_map_roughness: Option<f64>,
    /// General model: level of the adequacy test (χ² of the residuals against --tcp-sigma).
    #[arg(long, default_value_t = 1e-3)]
    pub adequacy_level: f64,
    /// Print JSON (keys `parallel`, `nonparallel`, `general`; validation in mm) instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Runs `gantry-tau calibrate`: every option is checked before anything is read, computed or
/// written; nothing is written before every computation has succeeded, and the run's files are
/// written as one set (a killed run never leaves them mixed with an earlier run's).
pub fn run(args: &Args) -> Result<()> {
    let mut options = options(args)?;
    options.check().map_err(study_error)?;
    let nominal = args.robot.load()?;
    let measurements = load(args, options.units)?;
    options.priors = args.priors.as_deref().map(priors).transpose()?;
    let request = CalibrateRequest {
        options,
        nominal,
        measurements,
        data: args.data.display().to_string(),
        out: args.out.as_ref().map(|p| p.display().to_string()),
    };
    let result = calibrate(&request).map_err(study_error)?;
    let files: Vec<(&Path, &str)> = result
        .files()
        .into_iter()
        .map(|f| (Path::new(&f.path), f.contents.as_str()))
        .collect();
    write_texts(&files)?;
    let plots = match &args.plots {
        Some(dir) => write_plots(dir, &result, &args.plot)?,
        None => Vec::new(),
    };
    warn(&result);
    if args.json {
        let mut v = serde_json::to_value(&result)?;
        v["plots"] = plots
            .iter()
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>()
            .into();
        return crate::json::print(&v);
    }
    text::print_text(&result, &plots);
    Ok(())
}

/// A clap choice as the library's option of the same name (both spell its values alike).
fn same<T: serde::de::DeserializeOwned>(v: impl clap::ValueEnum) -> Result<T> {
    let name = v.to_possible_value().context("a choice without a name")?;
    Ok(serde_json::from_value(name.get_name().into())?)
}

/// The study's options from the command line (the priors file is read later).
fn options(args: &Args) -> Result<CalibrateOptions> {
    Ok(CalibrateOptions {
        units: same(args.units)?,
        columns: args.columns.clone(),
        model: same(args.model)?,
        split: args.split.clone(),
        scale: args.scale.clone(),
        parallel_direction: args.parallel_direction.clone(),
        outliers: same(args.outliers)?,
        force: args.force,
        frame: same(args.frame)?,
        explicit: args.explicit,
        max_iterations: args.max_iterations,
        floor_sigma: args.floor_sigma,
        floor_trials: args.floor_trials,
        priors: None,
        general_fit: same(args.general_fit)?,
        prior_factor: args.prior_factor,
        tcp_sigma: args.tcp_sigma,
        orientation_sigma: args.orientation_sigma,
        no_orientation: args.no_orientation,
        orientation_mount: same(args.orientation_mount)?,
        track_maps: args.track_maps,
        track_map_selection: same(args.track_map_selection)?,
        track_map_roughness: args.track_map_roughness,
        adequacy_level: args.adequacy_level,
    })
}

/// The warnings of a study that has an answer: a fit that did not converge, the general
/// model's guard.
fn warn(r: &Calibration) {
    for m in r.per_chain() {
        if !m.converged {
            eprintln!(
                "warning: the {} fit did not converge on every chain (see termination)",
                m.key
            );
        }
    }
    if let Some(g) = &r.general {
        if !g.converged {
            eprintln!("warning: the general fit did not converge (see termination)");
        }
        for f in &g.calibration.report.guard {
            eprintln!("warning: {f}");
        }
    }
}

fn write_plots(dir: &Path, r: &Calibration, plot: &PlotArgs) -> Result<Vec<PathBuf>> {
    let mut named: Vec<(ModelKind, &gantry_tau::calibration::Validation)> = r
        .per_chain()
        .into_iter()
        .map(|m| {
            let kind = if m.key == "parallel" {
                ModelKind::Parallel
            } else {
                ModelKind::Nonparallel
            };
            (kind, &m.validation)
        })
        .collect();
    if let Some(g) = &r.general {
        named.push((ModelKind::General, &g.validation));
    }
    let options = plot.options()?;
    let mut paths = write_validation_plots(dir, &named, &options)?;
    if let Some(g) = &r.general {
        use gantry_tau_report::figures::track_maps::{map_bands, residual_pattern};
        let straight = residual_pattern(&g.adequacy, "straight tracks");
        paths.extend(write_figure_with(
            &straight,
            &dir.join("residuals_straight"),
            &options,
        )?);
        if let Some(f) = g.track_maps.as_ref().and_then(|m| m.fitted.as_ref()) {
            let mapped = residual_pattern(&f.adequacy, "with the track maps");
            paths.extend(write_figure_with(
                &mapped,
                &dir.join("residuals_mapped"),
                &options,
            )?);
            paths.extend(write_figure_with(
                &map_bands(f),
                &dir.join("track_maps"),
                &options,
            )?);
        }
    }
    Ok(paths)
}
