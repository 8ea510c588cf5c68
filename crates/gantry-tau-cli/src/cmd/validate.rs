//! `gantry-tau validate`: a robot model against measurements.

use std::path::PathBuf;

use anyhow::Result;
use gantry_tau::Model;
use gantry_tau::calibration::{Validation, split, validate, validate_robot};

use crate::common::{ModelKind, NoAnswer, RobotArg, model_kind};
use crate::measurements::{parse_split, read_data};
use crate::output::{stats_line, stats_mm};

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
    #[arg(long, default_value_t = ModelKind::General, value_parser = model_kind())]
    pub model: ModelKind,
    /// Which poses: `all`, `alternate` (the odd rows, the paper's validation half),
    /// `first:F` (rows after the first fraction F), `every:N`.
    #[arg(long, default_value = "all")]
    pub split: String,
    /// Print JSON (statistics in mm) instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Runs `gantry-tau validate`.
pub fn run(args: &Args) -> Result<()> {
    let robot = args.robot.load()?;
    let data = read_data(&args.data)?;
    let poses = match parse_split(&args.split)? {
        None => data.measurements,
        Some(rule) => split(&data.measurements, rule).1,
    };
    if poses.is_empty() {
        anyhow::bail!("--split {} leaves no poses to validate", args.split);
    }
    let v: Validation = match Model::new(&robot, args.model)? {
        Model::Chain(m) => validate(&m, &poses),
        Model::General(r) => validate_robot(&r, &poses),
    };
    if v.stats.count == 0 {
        return Err(NoAnswer(format!(
            "no pose validated: the forward kinematics failed on all {} poses of {}",
            v.stats.failed,
            args.data.display()
        ))
        .into());
    }
    if ![v.stats.mean, v.stats.median, v.stats.p95, v.stats.max]
        .iter()
        .all(|x| x.is_finite())
    {
        anyhow::bail!("the validation errors are not finite (measurements far from the robot?)");
    }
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
