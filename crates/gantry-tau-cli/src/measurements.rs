//! Measurement files shared by `validate` and `calibrate`: reading them and choosing the poses.

use std::path::Path;

use anyhow::{Context, Result};
use gantry_tau::calibration::{MeasurementSet, Split, parse_csv};

/// Reads and parses a measurement file.
pub fn read_data(path: &Path) -> Result<MeasurementSet> {
    let text = crate::common::read_text(
        path,
        crate::common::MAX_CSV_BYTES,
        crate::common::MAX_LINE_BYTES,
    )?;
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
