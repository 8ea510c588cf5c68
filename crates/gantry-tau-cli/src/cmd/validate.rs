//! `gantry-tau validate`: a robot model against measurements.

use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, Result};
use gantry_tau::Model;
use gantry_tau::calibration::validation::quantile;
use gantry_tau::calibration::{DataError, ErrorStats, Split};
use gantry_tau::kinematics::{Workspace, chain, general};
use serde::Serialize;

use crate::common::{ModelKind, NoAnswer, RobotArg, model_kind};
use crate::json::stats_mm;
use crate::measurements::{is_validation, open_data, parse_split};
use crate::output::stats_line;

/// Options of `gantry-tau validate`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The robot (e.g. a calibrated robot file).
    #[command(flatten)]
    pub robot: RobotArg,
    /// Measurement file (CSV: q1,q2,q3,x,y,z[,sigma|weight][,rx,ry,rz]), read one row at a
    /// time.
    #[arg(long)]
    pub data: PathBuf,
    /// Which model of the robot to evaluate.
    #[arg(long, default_value_t = ModelKind::General, value_parser = model_kind())]
    pub model: ModelKind,
    /// Which poses: `all`, `alternate` (the odd rows, the paper's validation half),
    /// `first:F` (rows after the first fraction F; the file is read twice), `every:N`.
    #[arg(long, default_value = "all")]
    pub split: String,
    /// Print JSON (statistics in mm, keys `mean_mm`, …) instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Runs `gantry-tau validate`: streams the file and keeps one number per validation pose, the
/// TCP error of [`gantry_tau::calibration::validate`] (chain models) or
/// [`gantry_tau::calibration::validate_robot`] (general model, FK warm-started from the
/// previous validation pose), NaN where the forward kinematics failed.
pub fn run(args: &Args) -> Result<()> {
    let robot = args.robot.load()?;
    let rule = parse_split(&args.split)?;
    let model = Model::new(&robot, args.model)?;
    let path = || format!("{}", args.data.display());
    let total = match rule {
        Some(Split::FirstFraction(_)) => count_rows(&args.data)?,
        _ => 0,
    };
    let mut workspace = Workspace::default();
    let mut errors: Vec<f64> = Vec::new();
    let mut rows = 0;
    // Rows are parsed a batch at a time and then evaluated, which keeps the parser's and the
    // solver's code hot (row by row interleaved was 15 % slower with the general model).
    let mut batch = Vec::with_capacity(BATCH);
    let mut reader = open_data(&args.data)?.enumerate().peekable();
    while reader.peek().is_some() {
        batch.clear();
        for (k, m) in reader.by_ref().take(BATCH) {
            let m = m.with_context(path)?;
            rows += 1;
            if is_validation(rule, k, total) {
                batch.push(m);
            }
        }
        for m in &batch {
            let error = match &model {
                Model::Chain(c) => chain::forward(c, &m.q).ok().map(|x| (x - m.tcp).norm()),
                Model::General(r) => general::forward(r, &m.q, &mut workspace)
                    .ok()
                    .map(|s| (s.tcp(r) - m.tcp).norm()),
            };
            if error.is_some_and(|e| !e.is_finite()) {
                anyhow::bail!(
                    "the validation errors are not finite (measurements far from the robot?)"
                );
            }
            errors.push(error.unwrap_or(f64::NAN));
        }
    }
    if rows == 0 {
        return Err(DataError::Empty).with_context(path);
    }
    if errors.is_empty() {
        anyhow::bail!("--split {} leaves no poses to validate", args.split);
    }
    let stats = if args.json {
        let mut sorted: Vec<f64> = errors.iter().copied().filter(|e| !e.is_nan()).collect();
        error_stats(&mut sorted, errors.len())
    } else {
        let n = errors.len();
        errors.retain(|e| !e.is_nan());
        error_stats(&mut errors, n)
    };
    if stats.count == 0 {
        return Err(NoAnswer(format!(
            "no pose validated: the forward kinematics failed on all {} poses of {}",
            stats.failed,
            args.data.display()
        ))
        .into());
    }
    if args.json {
        // The keys in the alphabetical order of a `serde_json::Value` object.
        #[derive(Serialize)]
        struct Out<'a> {
            errors_mm: Millimetres<'a>,
            model: ModelKind,
            robot: &'a str,
            stats: serde_json::Value,
        }
        let out = Out {
            errors_mm: Millimetres(&errors),
            model: args.model,
            robot: &robot.params().name,
            stats: stats_mm(&stats),
        };
        let mut stdout = std::io::BufWriter::new(std::io::stdout().lock());
        serde_json::to_writer_pretty(&mut stdout, &out)?;
        writeln!(stdout)?;
        stdout.flush()?;
    } else {
        println!(
            "{} ({} model) on {}: {}",
            robot.params().name,
            args.model,
            args.data.display(),
            stats_line(&stats)
        );
    }
    Ok(())
}

/// Measurements parsed before they are evaluated (about 90 kB).
const BATCH: usize = 1024;

/// Data rows of a measurement file (each checked).
fn count_rows(path: &std::path::Path) -> Result<usize> {
    let mut n = 0;
    for m in open_data(path)? {
        m.with_context(|| format!("{}", path.display()))?;
        n += 1;
    }
    Ok(n)
}

/// [`gantry_tau::calibration::validation::stats`] of the `successes` (sorted here, in place)
/// among `total` poses: the same sums in the same (sorted) order, without a copy.
fn error_stats(successes: &mut [f64], total: usize) -> ErrorStats {
    successes.sort_unstable_by(f64::total_cmp);
    let v = &*successes;
    let n = v.len();
    let nf = n.max(1) as f64;
    ErrorStats {
        count: n,
        failed: total - n,
        mean: v.iter().sum::<f64>() / nf,
        median: quantile(v, 0.5),
        p95: quantile(v, 0.95),
        max: v.last().copied().unwrap_or(0.0),
        rms: (v.iter().map(|e| e * e).sum::<f64>() / nf).sqrt(),
    }
}

/// Errors in m (NaN: failed) serialised in mm (`null`: failed), without a copy.
struct Millimetres<'a>(&'a [f64]);

impl Serialize for Millimetres<'_> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(self.0.iter().map(|e| (!e.is_nan()).then(|| e * 1e3)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_statistics_are_the_library_statistics_bit_for_bit() {
        let errors: Vec<Option<f64>> = (0..997)
            .map(|k| (k % 13 != 0).then(|| ((k * 7919) % 1009) as f64 * 1.3e-5 + 1e-7))
            .collect();
        let mut successes: Vec<f64> = errors.iter().flatten().copied().collect();
        let ours = error_stats(&mut successes, errors.len());
        assert_eq!(ours, gantry_tau::calibration::validation::stats(&errors));
    }
}
