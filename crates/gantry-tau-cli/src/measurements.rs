//! Measurement files shared by `validate` and `calibrate`: reading them (the split rule is the
//! library's).

use std::fs::File;
use std::path::Path;

use anyhow::{Context, Result};
use gantry_tau::calibration::data::MeasurementReader;
use gantry_tau::calibration::{DataError, MeasurementSet};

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
