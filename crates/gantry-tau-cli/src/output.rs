//! Output helpers shared by several subcommands: validation statistics as text and JSON, text
//! files, and the simulation log as CSV.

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

/// Writes the time series of `log` as CSV (columns [`COLUMNS`], SI units) to `path`.
pub fn write_log_csv(path: &Path, log: &SimulationLog) -> Result<()> {
    let rows: Vec<Vec<f64>> = log.samples.iter().map(|s| s.values().to_vec()).collect();
    write_csv(path, &COLUMNS, &rows).with_context(|| format!("writing {}", path.display()))
}
