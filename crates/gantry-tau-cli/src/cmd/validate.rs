//! `gantry-tau validate`: a robot model against measurements
//! ([`gantry_tau::api::validate`]; the file streamed into it).

use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, Result};
use gantry_tau::api::validate::{ValidateOptions, ValidateRequest, needs_row_count, validate};

use crate::common::{ModelKind, RobotArg, model_kind};
use crate::measurements::open_data;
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

/// Runs `gantry-tau validate`: streams the file into the library, which keeps one number per
/// validation pose.
pub fn run(args: &Args) -> Result<()> {
    let robot = args.robot.load()?;
    let options = ValidateOptions {
        model: args.model,
        split: args.split.clone(),
    };
    let count = needs_row_count(&options)?;
    // The model is checked before the file is opened (the order of the errors).
    gantry_tau::Model::new(&robot, args.model)?;
    let total = if count { count_rows(&args.data)? } else { 0 };
    let request = ValidateRequest {
        robot,
        data: args.data.display().to_string(),
        options,
    };
    let result = validate(&request, open_data(&args.data)?, total)?;
    if args.json {
        let mut stdout = std::io::BufWriter::new(std::io::stdout().lock());
        serde_json::to_writer_pretty(&mut stdout, &result)?;
        writeln!(stdout)?;
        stdout.flush()?;
    } else {
        println!(
            "{} ({} model) on {}: {}",
            result.robot,
            result.model,
            args.data.display(),
            stats_line(&result.stats)
        );
    }
    Ok(())
}

/// Data rows of a measurement file (each checked).
fn count_rows(path: &std::path::Path) -> Result<usize> {
    let mut n = 0;
    for m in open_data(path)? {
        m.with_context(|| format!("{}", path.display()))?;
        n += 1;
    }
    Ok(n)
}
