//! Measurement files shared by `validate` and `calibrate`: reading them and choosing the poses.

use std::fs::File;
use std::path::Path;

use anyhow::{Context, Result};
use gantry_tau::calibration::data::MeasurementReader;
use gantry_tau::calibration::{DataError, MeasurementSet, Split};

use crate::common::csv_limits;

/// Opens a measurement file for streaming (its header read) within the CSV caps; the rows'
/// errors are [`DataError`]s to be given the path as context.
pub fn open_data(path: &Path) -> Result<MeasurementReader<File>> {
    let file = File::open(path).with_context(|| format!("reading {}", path.display()))?;
    MeasurementReader::new(file, csv_limits()).with_context(|| format!("{}", path.display()))
}

/// Reads and parses a whole measurement file.
pub fn read_data(path: &Path) -> Result<MeasurementSet> {
    let measurements: Vec<_> = open_data(path)?
        .collect::<Result<_, _>>()
        .with_context(|| format!("{}", path.display()))?;
    if measurements.is_empty() {
        return Err(DataError::Empty).with_context(|| format!("{}", path.display()));
    }
    Ok(MeasurementSet { measurements })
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

/// Whether row `k` (0-based) of `n` rows is a validation pose under `rule` (`None`: every
/// row): the rule of [`gantry_tau::calibration::split`], one row at a time, for streaming.
/// Only [`Split::FirstFraction`] depends on `n`.
pub fn is_validation(rule: Option<Split>, k: usize, n: usize) -> bool {
    match rule {
        None => true,
        Some(Split::Alternate) => k % 2 == 1,
        Some(Split::FirstFraction(f)) => {
            let f = if f.is_finite() {
                f.clamp(0.0, 1.0)
            } else {
                0.5
            };
            k >= (f * n as f64).round() as usize
        }
        Some(Split::EveryNth(m)) => m >= 2 && k % m == m - 1,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use gantry_tau::calibration::{Measurement, split};
    use gantry_tau::math::Vec3;

    #[test]
    fn the_streamed_split_is_the_library_split() {
        let rules = [
            Split::Alternate,
            Split::FirstFraction(0.3),
            Split::FirstFraction(0.5),
            Split::FirstFraction(0.77),
            Split::EveryNth(2),
            Split::EveryNth(3),
            Split::EveryNth(7),
        ];
        for n in 0..40 {
            let data: Vec<Measurement> = (0..n)
                .map(|k| Measurement::new(Vec3::repeat(k as f64), Vec3::zeros()))
                .collect();
            for rule in rules {
                let expected: Vec<usize> = split(&data, rule)
                    .1
                    .iter()
                    .map(|m| m.q.x as usize)
                    .collect();
                let streamed: Vec<usize> = (0..n)
                    .filter(|&k| is_validation(Some(rule), k, n))
                    .collect();
                assert_eq!(streamed, expected, "{rule:?}, n = {n}");
            }
        }
    }
}
