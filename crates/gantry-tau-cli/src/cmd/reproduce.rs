//! `gantry-tau reproduce`: the paper's experiments on the embedded default robot, as one report.
//!
//! The library runs them (`gantry_tau::api::reproduce`: the calibration of Table I and Fig. 5,
//! the helix experiments of Figs. 7 and 8, the general model beyond the paper, the dynamic
//! identification) and names the data files; `gantry_tau_report::reproduce` renders the
//! Markdown report (`report.md`, figures as files), the same report as one self-contained HTML
//! page (`report.html`, figures inline as SVG) and draws the figures. Here: the options, the
//! progress bar, the files and the printed summary.
//!
//! The report directory holds one run: `manifest.txt` lists the files a run wrote, and the next
//! run into the same directory first removes exactly those files (never any other); a non-empty
//! directory without a manifest is refused; a killed run is cleaned up by the next
//! (`crate::out_dir`).

use std::path::PathBuf;

use anyhow::Result;
use gantry_tau::api::reproduce::{
    self as api, Progress, ReproduceError, ReproduceOptions, ReproduceRequest, Reproduction,
};
use gantry_tau::robot::Robot;
use gantry_tau_report::reproduce as report;
use indicatif::{ProgressBar, ProgressStyle};

use crate::output::write_text;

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
        default_value_t = api::DEFAULT_LOG_EVERY,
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

impl Args {
    /// The library's options.
    fn options(&self) -> ReproduceOptions {
        ReproduceOptions {
            out: self.out.display().to_string(),
            seed: self.seed,
            robot: self.robot.clone(),
            plant: self.plant.clone(),
            duration: self.duration,
            log_every: self.log_every,
        }
    }
}

/// Runs `gantry-tau reproduce`.
pub fn run(args: &Args) -> Result<()> {
    let start = std::time::Instant::now();
    crate::common::check_range(
        "--duration",
        args.duration,
        api::MIN_DURATION,
        api::MAX_DURATION,
    )?;
    args.plot.options()?;
    // Inputs first: a bad robot or duration leaves the directory untouched.
    let nominal = crate::common::load_robot(&args.robot)?;
    let plant = crate::common::load_robot(&args.plant)?;
    let prepared = crate::out_dir::prepare(&args.out, "reproduce")?;
    let result = run_into(args, nominal, plant, start);
    // The manifest is written even when the run failed part-way, so the next run removes what
    // this one left (a killed run leaves the manifest `prepare` wrote, which does the same).
    let manifest = crate::out_dir::finish(&args.out, &prepared);
    result.and(manifest)
}

/// Runs the experiments, writes the report directory and prints the summary.
fn run_into(args: &Args, nominal: Robot, plant: Robot, start: std::time::Instant) -> Result<()> {
    let bar = progress_bar(args.quiet || args.json);
    let progress = |p: Progress<'_>| match p {
        Progress::Step(what) => bar.set_message(what.to_owned()),
        Progress::Advance(n) => bar.inc(n),
    };
    let request = ReproduceRequest {
        options: args.options(),
        nominal,
        plant,
        progress: Some(&progress),
    };
    let mut r = match api::reproduce(&request) {
        Ok(r) => r,
        Err(ReproduceError::EveryRunStopped { first, partial }) => {
            // What ran is written: the stopped runs' logs show why.
            write_files(args, &partial.files)?;
            report::write_partial_figures(&args.out, &partial, &args.plot.options()?)?;
            let e = ReproduceError::EveryRunStopped { first, partial };
            return Err(crate::common::NoAnswer(e.to_string()).into());
        }
        Err(e) => return Err(cli_error(e)),
    };
    let path = write(args, &r)?;
    bar.inc(1);
    bar.finish_and_clear();
    if args.json {
        r.elapsed_s = start.elapsed().as_secs_f64();
        return crate::json::print(&serde_json::to_value(&r)?);
    }
    println!("{}", report::summary(&r));
    println!(
        "report: {} ({:.1} s)",
        path.display(),
        start.elapsed().as_secs_f64()
    );
    Ok(())
}

/// Writes the data files, the figures, `report.md` and `report.html`; returns the path of
/// `report.md`.
fn write(args: &Args, r: &Reproduction) -> Result<PathBuf> {
    write_files(args, &r.files)?;
    report::write_figures(&args.out, r, &args.plot.options()?)?;
    let md = report::markdown(r);
    let path = args.out.join(api::REPORT_MD);
    write_text(&path, &md)?;
    let html = report::html(&args.out, &md)?;
    write_text(&args.out.join(api::REPORT_HTML), &html)?;
    Ok(path)
}

/// Writes `files` into the report directory.
fn write_files(args: &Args, files: &[gantry_tau::api::OutputFile]) -> Result<()> {
    for f in files {
        write_text(&args.out.join(&f.path), &f.contents)?;
    }
    Ok(())
}

/// The library's error as the CLI's: a range is a usage error.
fn cli_error(e: ReproduceError) -> anyhow::Error {
    match e {
        ReproduceError::OutOfRange { .. } => crate::common::Usage(e.to_string()).into(),
        e => e.into(),
    }
}

/// The progress bar (hidden when `hidden`).
fn progress_bar(hidden: bool) -> ProgressBar {
    let bar = if hidden {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(api::PROGRESS_STEPS)
    };
    bar.set_style(
        ProgressStyle::with_template("{bar:30} {pos}/{len} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar
}
