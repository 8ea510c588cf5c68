//! `gantry-tau validate`: a robot model against measurements.

use std::path::PathBuf;

use anyhow::{Context, Result};
use gantry_tau::calibration::{
    ErrorStats, MeasurementSet, Split, Validation, parse_csv, split, validate, validate_robot,
};

use crate::common::{ModelKind, RobotArg, chain_model};

/// Options of `gantry-tau validate`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The robot (e.g. a calibrated robot file).
    #[command(flatten)]
    pub robot: RobotArg,
    /// Measurement file (CSV: q1,q2,q3,x,y,z[,sigma|weight][,rx,ry,rz]).
    #[arg(long)]
    pub data: PathBuf,
    /// Which model of the robot to evaluate.
    #[arg(long, value_enum, default_value = "general")]
    pub model: ModelKind,
    /// Which poses: `all`, `alternate` (the odd rows, the paper's validation half),
    /// `first:F` (rows after the first fraction F), `every:N`.
    #[arg(long, default_value = "all")]
    pub split: String,
    /// Print JSON (statistics in mm) instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Reads and parses a measurement file.
pub fn read_data(path: &std::path::Path) -> Result<MeasurementSet> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    parse_csv(&text).with_context(|| format!("{}", path.display()))
}

/// Parses a split rule (`all` → `None`).
pub fn parse_split(s: &str) -> Result<Option<Split>> {
    Ok(match s {
        "all" => None,
        "alternate" => Some(Split::Alternate),
        _ => {
            if let Some(f) = s.strip_prefix("first:") {
                let f: f64 = f.parse().context("first:F needs a number")?;
                anyhow::ensure!(f > 0.0 && f < 1.0, "first:F needs 0 < F < 1");
                Some(Split::FirstFraction(f))
            } else if let Some(n) = s.strip_prefix("every:") {
                let n: usize = n.parse().context("every:N needs an integer")?;
                anyhow::ensure!(n >= 2, "every:N needs N >= 2");
                Some(Split::EveryNth(n))
            } else {
                anyhow::bail!("unknown split `{s}` (all, alternate, first:F, every:N)")
            }
        }
    })
}

/// Statistics in millimetres, keyed `mean`, `median`, `p95`, `max`.
pub fn stats_mm(s: &ErrorStats) -> serde_json::Value {
    serde_json::json!({
        "mean": s.mean * 1e3,
        "median": s.median * 1e3,
        "p95": s.p95 * 1e3,
        "max": s.max * 1e3,
        "rms": s.rms * 1e3,
        "count": s.count,
        "failed": s.failed,
    })
}

/// One line of statistics in mm.
pub fn stats_line(s: &ErrorStats) -> String {
    format!(
        "mean {:.4} mm, median {:.4} mm, p95 {:.4} mm, max {:.4} mm ({} poses{})",
        s.mean * 1e3,
        s.median * 1e3,
        s.p95 * 1e3,
        s.max * 1e3,
        s.count,
        if s.failed > 0 {
            format!(", {} failed", s.failed)
        } else {
            String::new()
        }
    )
}

/// Runs `gantry-tau validate`.
pub fn run(args: &Args) -> Result<()> {
    let robot = args.robot.load()?;
    let data = read_data(&args.data)?;
    let poses = match parse_split(&args.split)? {
        None => data.measurements,
        Some(rule) => split(&data.measurements, rule).1,
    };
    let v: Validation = match chain_model(&robot, args.model) {
        Some(m) => validate(&m, &poses),
        None => validate_robot(&robot, &poses),
    };
    if args.json {
        let out = serde_json::json!({
            "robot": robot.params().name,
            "model": args.model,
            "stats": stats_mm(&v.stats),
            "errors_mm": v.errors.iter().map(|e| e.map(|e| e * 1e3)).collect::<Vec<_>>(),
        });
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        println!(
            "{} ({:?} model) on {}: {}",
            robot.params().name,
            args.model,
            args.data.display(),
            stats_line(&v.stats)
        );
    }
    Ok(())
}
