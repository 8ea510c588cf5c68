//! `gantry-tau calibrate-instruments` and `campaign --instrument` as Python functions, in the
//! shape of [`crate::commands`]: the CLI's option names as keyword arguments, its `--json` as
//! the result, the files it would write as `files`.

use gantry_tau::api::failure::Failure;
use gantry_tau::api::instruments::{
    InstrumentCampaignOptions, InstrumentCampaignRequest, InstrumentsOptions, InstrumentsRequest,
    calibrate_instruments, instrument_campaign, instrument_data,
};
use gantry_tau::calibration::MeasurementSet;
use gantry_tau::calibration::data::{Limits, MeasurementReader};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::commands::{read_at_most, robot_arg, split_kwargs, with_files};
use crate::errors::ToPy;

/// The text of the file at `path`.
fn text(path: &Bound<'_, PyAny>) -> PyResult<String> {
    let path: std::path::PathBuf = path.extract()?;
    let bytes = read_at_most(&path, 1 << 30)?;
    String::from_utf8(bytes).map_err(|_| {
        pyo3::exceptions::PyValueError::new_err(format!("{}: not UTF-8 text", path.display()))
    })
}

/// `gantry-tau calibrate-instruments`: `ballbar`, `probe` (CSV files), `data` (a tracker
/// measurement CSV file), `out` (the robot file's path, returned in `files`) and the CLI's
/// options (`ballbar_length`, `ballbar_length_known`, `force`, …).
#[pyfunction]
#[pyo3(signature = (robot = None, **options))]
fn calibrate_instruments_fn<'py>(
    py: Python<'py>,
    robot: Option<&Bound<'py, PyAny>>,
    options: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyAny>> {
    let (options, taken): (InstrumentsOptions, _) =
        split_kwargs(py, options, &["ballbar", "probe", "data", "out"])?;
    let ballbar = taken[0].as_ref().map(text).transpose()?;
    let probe = taken[1].as_ref().map(text).transpose()?;
    let tracker = match &taken[2] {
        Some(p) => {
            let path: std::path::PathBuf = p.extract()?;
            let bytes = read_at_most(&path, 1 << 30)?;
            let limits = Limits {
                max_bytes: 1 << 30,
                max_line: 1 << 16,
            };
            let name = path.display().to_string();
            let measurements = MeasurementReader::new(bytes.as_slice(), limits)
                .and_then(|r| r.collect::<Result<Vec<_>, _>>())
                .map_err(|e| Failure::library(e).context(name).to_py(None))?;
            Some(MeasurementSet { measurements })
        }
        None => None,
    };
    let out: Option<String> = taken[3].as_ref().map(|o| o.extract()).transpose()?;
    let nominal = robot_arg(robot)?;
    let run = || -> Result<_, Failure> {
        let data = instrument_data(&options, ballbar.as_deref(), probe.as_deref(), tracker)?;
        calibrate_instruments(&InstrumentsRequest {
            options,
            nominal,
            data,
            out,
        })
    };
    let result = py.detach(run).map_err(|e| e.to_py(None))?;
    with_files(py, &result, &result.files)
}

/// `gantry-tau campaign --instrument ballbar|probe`: `true_robot` (a `Robot`, a sample name or
/// a file) and the CLI's options (`instrument`, `samples`, `length_unknown`, …).
#[pyfunction]
#[pyo3(signature = (robot = None, **options))]
fn run_instrument_campaign<'py>(
    py: Python<'py>,
    robot: Option<&Bound<'py, PyAny>>,
    options: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyAny>> {
    let (options, taken): (InstrumentCampaignOptions, _) =
        split_kwargs(py, options, &["true_robot"])?;
    let true_robot = taken[0].as_ref().map(|t| robot_arg(Some(t))).transpose()?;
    let request = InstrumentCampaignRequest {
        robot: robot_arg(robot)?,
        true_robot,
        options,
    };
    let result = py
        .detach(|| instrument_campaign(&request))
        .map_err(|e| e.to_py(None))?;
    with_files(py, &result, &result.files)
}

/// Registers the functions.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add(
        "calibrate_instruments",
        wrap_pyfunction!(calibrate_instruments_fn, m)?,
    )?;
    m.add_function(wrap_pyfunction!(run_instrument_campaign, m)?)?;
    Ok(())
}
