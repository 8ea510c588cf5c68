//! `gantry-tau reproduce`: the paper's experiments on the embedded default robot, as one report.
//!
//! 1. a synthetic laser-tracker campaign on the LTH prototype (779 poses, 12 layers), both models
//!    calibrated, Table I side by side with the paper's, Fig. 5 and the validation statistics;
//! 2. a campaign on the Sec. II-D test robot, the non-parallel model calibrated on it, the helix
//!    experiment with the paper's feedforward (Figs. 7 and 8);
//! 3. the same experiment with the non-parallel and the general-model feedforward;
//! 4. everything in one directory with a Markdown report.

mod calibration;
mod control;
mod markdown;

use std::path::PathBuf;

use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressStyle};

/// Options of `gantry-tau reproduce`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Report directory (created; existing files are overwritten).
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
    /// Do not show the progress bar.
    #[arg(long)]
    pub quiet: bool,
}

/// Longest helix run of `reproduce` (`--duration`), s.
const MAX_DURATION: f64 = 3600.0;

/// Runs `gantry-tau reproduce`.
pub fn run(args: &Args) -> Result<()> {
    let start = std::time::Instant::now();
    crate::common::check_range("--duration", args.duration, 1e-3, MAX_DURATION)?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let bar = if args.quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(8)
    };
    bar.set_style(
        ProgressStyle::with_template("{bar:30} {pos}/{len} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let nominal = crate::common::load_robot(&args.robot)?;
    let plant = crate::common::load_robot(&args.plant)?;
    bar.set_message("calibration campaign on the LTH prototype");
    let cal = calibration::table_one(&nominal, args.seed, &args.out, &bar)?;
    bar.set_message("calibration on the Sec. II-D test robot");
    let ctl = control::experiments(&plant, args.seed, args.duration, &args.out, &bar)?;
    if ctl.runs.iter().all(|r| r.outcome.is_err()) {
        let why = ctl.runs.first().and_then(|r| r.outcome.as_ref().err());
        return Err(crate::common::NoAnswer(format!(
            "every control run stopped (the first: {})",
            why.map_or("-", String::as_str)
        ))
        .into());
    }
    bar.set_message("writing the report");
    let report = markdown::report(&cal, &ctl, args);
    let path = args.out.join("report.md");
    std::fs::write(&path, report).with_context(|| format!("writing {}", path.display()))?;
    bar.inc(1);
    bar.finish_and_clear();
    println!("{}", markdown::summary(&cal, &ctl));
    println!(
        "report: {} ({:.1} s)",
        path.display(),
        start.elapsed().as_secs_f64()
    );
    Ok(())
}
