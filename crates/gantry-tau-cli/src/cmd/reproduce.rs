//! `gantry-tau reproduce`: the paper's experiments on the embedded default robot, as one report.
//!
//! 1. a synthetic laser-tracker campaign on the LTH prototype (779 poses, 12 layers), both models
//!    calibrated, Table I side by side with the paper's, Fig. 5 and the validation statistics;
//! 2. a campaign on the Sec. II-D test robot, the non-parallel model calibrated on it, the helix
//!    experiment with the paper's feedforward (Figs. 7 and 8);
//! 3. the same experiment with the non-parallel and the general-model feedforward;
//! 4. everything in one directory with a Markdown report (`report.md`, figures as files) and
//!    the same report as one self-contained HTML page (`report.html`, figures inline as SVG).
//!
//! The report directory holds one run: `manifest.txt` lists the files a run wrote, and the next
//! run into the same directory first removes exactly those files (never any other); a non-empty
//! directory without a manifest is refused; a killed run is cleaned up by the next
//! (`crate::out_dir`).

mod calibration;
mod control;
mod dynamic_identification;
mod general_calibration;
mod json;
mod markdown;

use std::path::{Path, PathBuf};

use anyhow::Result;
use indicatif::{ProgressBar, ProgressStyle};

/// Options of `gantry-tau reproduce`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Report directory (created; the files of a previous run, listed in its `manifest.txt`, are
    /// replaced; a non-empty directory without a manifest is refused).
    #[arg(long, default_value = "gantry-tau-report")]
    pub out: PathBuf,
    /// Seed of the synthetic robot errors and measurement noise.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Nominal robot of the calibration experiment (file or sample name).
    #[arg(long, default_value = gantry_tau::robot::samples::DEFAULT)]
    pub robot: String,
    /// The "true" robot of the control experiment (file or sample name).
    #[arg(long, default_value = "sec2d-test")]
    pub plant: String,
    /// Duration of the helix experiment, s.
    #[arg(long, default_value_t = 20.0)]
    pub duration: f64,
    /// Write every N-th control sample into the `control/sim_*.csv` time series (1: every
    /// sample, 1 kHz); the figures and the tables use every sample.
    #[arg(
        long,
        value_name = "N",
        default_value_t = crate::output::DEFAULT_LOG_EVERY,
        value_parser = crate::output::parse_log_every
    )]
    pub log_every: std::num::NonZeroUsize,
    /// Size and resolution of the figures.
    #[command(flatten)]
    pub plot: crate::plot_args::PlotArgs,
    /// Do not show the progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Print the summary as one JSON object (with the paths of the reports) instead of text;
    /// implies `--quiet`.
    #[arg(long)]
    pub json: bool,
}

/// Longest helix run of `reproduce` (`--duration`), s.
const MAX_DURATION: f64 = 3600.0;

/// Runs `gantry-tau reproduce`.
pub fn run(args: &Args) -> Result<()> {
    let start = std::time::Instant::now();
    crate::common::check_range("--duration", args.duration, 1e-3, MAX_DURATION)?;
    args.plot.options()?;
    // Inputs first: a bad robot or duration leaves the directory untouched.
    let nominal = crate::common::load_robot(&args.robot)?;
    let plant = crate::common::load_robot(&args.plant)?;
    let prepared = crate::out_dir::prepare(&args.out, "reproduce")?;
    let result = run_into(args, &nominal, &plant, start);
    // The manifest is written even when the run failed part-way, so the next run removes what
    // this one left (a killed run leaves the manifest `prepare` wrote, which does the same).
    let manifest = crate::out_dir::finish(&args.out, &prepared);
    result.and(manifest)
}

fn run_into(
    args: &Args,
    nominal: &gantry_tau::robot::Robot,
    plant: &gantry_tau::robot::Robot,
    start: std::time::Instant,
) -> Result<()> {
    let bar = if args.quiet || args.json {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(8)
    };
    bar.set_style(
        ProgressStyle::with_template("{bar:30} {pos}/{len} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar.set_message("calibration campaign on the LTH prototype");
    let cal = calibration::table_one(nominal, args, &bar)?;
    bar.set_message("calibration on the Sec. II-D test robot");
    let ctl = control::experiments(plant, args, &bar)?;
    if ctl.runs.iter().all(|r| r.outcome.is_err()) {
        let why = ctl.runs.first().and_then(|r| r.outcome.as_ref().err());
        return Err(crate::common::NoAnswer(format!(
            "every control run stopped (the first: {})",
            why.map_or("-", String::as_str)
        ))
        .into());
    }
    bar.set_message("general-model calibration (beyond the paper)");
    let general = general_calibration::run(nominal, args)?;
    let ident = dynamic_identification::section(plant, args, &bar)?;
    bar.set_message("writing the report");
    let report = markdown::report(&cal, &ctl, args)
        + &general_calibration::markdown(&general)
        + &ident.markdown;
    let path = args.out.join("report.md");
    crate::output::write_text(&path, &report)?;
    let html = gantry_tau_report::html::page(markdown::TITLE, &report, |figure| {
        inline_figure(&args.out, figure)
    })?;
    crate::output::write_text(&args.out.join("report.html"), &html)?;
    bar.inc(1);
    bar.finish_and_clear();
    if args.json {
        let mut v = json::summary(&cal, &ctl);
        v["general_calibration"] = general_calibration::json(&general);
        v["dynamic_identification"] = ident.json;
        v["report_md"] = path.display().to_string().into();
        v["report_html"] = args.out.join("report.html").display().to_string().into();
        v["elapsed_s"] = start.elapsed().as_secs_f64().into();
        return crate::json::print(&v);
    }
    println!("{}\n{}", markdown::summary(&cal, &ctl), ident.summary);
    println!(
        "report: {} ({:.1} s)",
        path.display(),
        start.elapsed().as_secs_f64()
    );
    Ok(())
}

/// The SVG of the figure that the report shows as `figure` (a PNG path relative to `out`): the
/// SVG written beside it.
fn inline_figure(out: &Path, figure: &str) -> Result<String, gantry_tau_report::ReportError> {
    let path = out.join(figure).with_extension("svg");
    std::fs::read_to_string(&path)
        .map_err(|source| gantry_tau_report::ReportError::Io { path, source })
}
