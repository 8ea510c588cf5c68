//! Output helpers shared by several subcommands: validation statistics as text and JSON, text
//! files, and the simulation log as CSV (decimated by `--log-every`).

use std::num::NonZeroUsize;
use std::path::Path;

use anyhow::{Context, Result};
use gantry_tau::calibration::ErrorStats;
use gantry_tau::simulation::SimulationLog;
use gantry_tau::simulation::log::COLUMNS;
use gantry_tau_report::{write_bytes_atomic, write_csv};

/// Statistics in millimetres, keyed `mean`, `median`, `p95`, `max`, `rms`, `count`, `failed`.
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

/// Writes `text` to `path` atomically (a temporary file renamed over `path`; parent directories
/// are created).
pub fn write_text(path: &Path, text: &str) -> Result<()> {
    write_bytes_atomic(path, text).with_context(|| format!("writing {}", path.display()))
}

/// Default of `--log-every`: every 20th control sample goes into a time-series CSV (50 Hz at the
/// default 1 kHz control rate; a 20 s run is 1 001 rows, ~0.6 MB, instead of 20 001).
pub const DEFAULT_LOG_EVERY: NonZeroUsize = NonZeroUsize::new(20).expect("20 > 0");

/// The `--log-every` parser: a whole number ≥ 1.
pub fn parse_log_every(s: &str) -> Result<NonZeroUsize, String> {
    s.parse()
        .map_err(|_| "expected a whole number >= 1".to_owned())
}

/// `N` of "every N-th sample" in words: "every sample", "every 20th sample".
pub fn every_nth(n: NonZeroUsize) -> String {
    let n = n.get();
    let suffix = match (n % 10, n % 100) {
        _ if n == 1 => return "every sample".to_owned(),
        (1, r) if r != 11 => "st",
        (2, r) if r != 12 => "nd",
        (3, r) if r != 13 => "rd",
        _ => "th",
    };
    format!("every {n}{suffix} sample")
}

/// Writes the time series of `log` as CSV (columns [`COLUMNS`], SI units) to `path`: the
/// samples `0, every, 2·every, …` (all of them for `every = 1`). Returns the rows written.
pub fn write_log_csv(path: &Path, log: &SimulationLog, every: NonZeroUsize) -> Result<usize> {
    let rows: Vec<Vec<f64>> = log
        .samples
        .iter()
        .step_by(every.get())
        .map(|s| s.values().to_vec())
        .collect();
    write_csv(path, &COLUMNS, &rows).with_context(|| format!("writing {}", path.display()))?;
    Ok(rows.len())
}
