//! `identify` and `identify_design`: the CLI's `gantry-tau identify` and `identify design`
//! (`gantry_tau::api::identify`). Keyword arguments under the CLI's option names become the
//! library's options through `convert::from_py`; the result is `convert::to_py` of the library's
//! (the CLI's `--json`). The front-end's part here: the robot (a `Robot`, a sample name or a
//! robot file), the log (a CSV file read by the library's parser, or arrays), the files of `out`
//! as `files` (path → text) and the warnings.

use std::path::Path;

use gantry_tau::api::OutputFile;
use gantry_tau::api::identify::{
    ExcitationError, ExcitationOptions, ExcitationRequest, IdentifyError, IdentifyOptions,
    IdentifyRequest, LogArrays, LogError, design_excitation, identify as identify_log, read_log,
};
use gantry_tau::identification::{IdentificationError as LibIdentificationError, MotionLog};
use gantry_tau::robot::{Robot, samples};
use pyo3::exceptions::{PyOSError, PyUserWarning};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};

use crate::convert::{from_py, to_py};
use crate::errors::exc::{DataError, GantryTauError};
use crate::errors::{OrRaise, ToPy, raise, value_error};
use crate::robot::PyRobot;

pyo3::create_exception!(
    gantry_tau,
    IdentificationError,
    GantryTauError,
    "An identification or excitation design without answer (options out of range, a log too short or not uniform, the identifiability guard failed)."
);

/// The robot of `robot`: a `Robot`, a robot file (a path that exists or ends in `.toml`) or a
/// sample name, as the CLI's `--robot`; `None`: `sec2d-test`.
fn robot_of(robot: Option<&Bound<'_, PyAny>>) -> PyResult<Robot> {
    let Some(robot) = robot else {
        return Ok(samples::sec2d_test());
    };
    if let Ok(r) = robot.cast::<PyRobot>() {
        return Ok(r.get().robot.clone());
    }
    let spec: String = robot
        .extract()
        .map_err(|_| value_error("robot: a Robot, a sample name or a robot file"))?;
    let path = Path::new(&spec);
    if path.exists() || spec.ends_with(".toml") {
        let text = std::fs::read_to_string(path)
            .map_err(|e| PyOSError::new_err(format!("{spec}: {e}")))?;
        Robot::from_toml_str(&text).or_raise()
    } else {
        samples::load(&spec).or_raise()
    }
}

/// A log error as a Python exception: `OSError` when the file cannot be read, else
/// `DataError` (kind `InvalidLog`).
fn log_error(e: LogError) -> PyErr {
    match e {
        LogError::Read { name, source } => PyOSError::new_err(format!("reading {name}: {source}")),
        LogError::Invalid(text) => raise::<DataError>("InvalidLog", text, None),
    }
}

/// The log of `data` (a CSV path, read by the library's parser with `columns`, or a dict of
/// arrays `t`, `q`, `tau`) and its name as the result shows it.
fn log_of(data: &Bound<'_, PyAny>, options: &IdentifyOptions) -> PyResult<(MotionLog, String)> {
    if data.is_instance_of::<PyDict>() {
        if options.columns.is_some() {
            return Err(value_error("columns: only for a log file, not for arrays"));
        }
        let arrays: LogArrays = from_py(data)?;
        return Ok((arrays.into(), "<arrays>".to_owned()));
    }
    if data.is_instance_of::<PyString>() || data.hasattr("__fspath__")? {
        let path: std::path::PathBuf = data.extract()?;
        let name = path.display().to_string();
        let map = options
            .column_map()
            .map_err(|e| value_error(format!("columns: {e}")))?;
        let file = std::fs::File::open(&path)
            .map_err(|e| PyOSError::new_err(format!("reading {name}: {e}")))?;
        return Ok((read_log(file, &name, &map).map_err(log_error)?, name));
    }
    Err(value_error(
        "data: a log file (CSV path) or a dict of arrays t, q, tau",
    ))
}

/// The library's options from the keyword arguments (`None`: the defaults).
fn options_of<T: Default + serde::de::DeserializeOwned>(
    options: Option<&Bound<'_, PyDict>>,
) -> PyResult<T> {
    options.map_or_else(|| Ok(T::default()), |o| from_py(o.as_any()))
}

/// The result as Python objects with `files` added (path → text: the files the CLI would
/// write, not written), after issuing its warnings as `UserWarning`s.
fn finish<'py>(
    py: Python<'py>,
    result: &impl serde::Serialize,
    files: &[OutputFile],
    warnings: &[String],
) -> PyResult<Bound<'py, PyAny>> {
    let category = py.get_type::<PyUserWarning>();
    for w in warnings {
        PyErr::warn(py, &category, &std::ffi::CString::new(w.as_str())?, 1)?;
    }
    let out = to_py(py, result)?;
    let map = PyDict::new(py);
    for f in files {
        map.set_item(&f.path, &f.contents)?;
    }
    out.set_item("files", map)?;
    Ok(out)
}

/// An error and its causes as one text, `: `-separated, each cause once (a cause whose text
/// the message already holds is left out), as the CLI's error line.
fn chain(e: &dyn std::error::Error) -> String {
    let mut message = e.to_string();
    let mut source = e.source();
    while let Some(s) = source {
        let text = s.to_string();
        if !message.contains(&text) {
            message = format!("{message}: {text}");
        }
        source = s.source();
    }
    message
}

impl ToPy for LibIdentificationError {
    fn to_py(&self, row: Option<usize>) -> PyErr {
        raise::<IdentificationError>(&self.kind(), self.to_string(), row)
    }
}

impl ToPy for IdentifyError {
    fn to_py(&self, row: Option<usize>) -> PyErr {
        let kind = match self {
            Self::Estimation { source, .. } | Self::Robot(source) => source.kind(),
            Self::NotIdentifiable { .. } => "NotIdentifiable".to_owned(),
        };
        raise::<IdentificationError>(&kind, chain(self), row)
    }
}

impl ToPy for ExcitationError {
    fn to_py(&self, row: Option<usize>) -> PyErr {
        let kind = match self {
            Self::Design(source) | Self::Sampling(source) => source.kind(),
            _ => self.kind(),
        };
        raise::<IdentificationError>(&kind, chain(self), row)
    }
}

/// Dynamic identification (`gantry-tau identify --json`): the general model's base parameters
/// from `data` (a CSV log, or a dict of arrays `t` (N,) s, `q` (N, 3) m, `tau` (N, 3) N) on the
/// prior `robot`; `out` names the identified robot file, given in `files` (path → text); the options are the CLI's (`columns`,
/// `force`, `force_noise`, `position_cutoff`, …). Raises `IdentificationError`.
#[pyfunction]
#[pyo3(signature = (data, robot = None, *, out = None, **options))]
fn identify<'py>(
    py: Python<'py>,
    data: &Bound<'py, PyAny>,
    robot: Option<&Bound<'py, PyAny>>,
    out: Option<std::path::PathBuf>,
    options: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyAny>> {
    let options: IdentifyOptions = options_of(options)?;
    let prior = robot_of(robot)?;
    let (log, data) = log_of(data, &options)?;
    let request = IdentifyRequest {
        options,
        prior,
        log,
        data,
        out: out.map(|p| p.display().to_string()),
    };
    let id = py.detach(|| identify_log(&request)).or_raise()?;
    finish(py, &id, &id.files, &id.warnings)
}

/// Excitation design (`gantry-tau identify design --json`): a Fourier-series trajectory per axis
/// on `robot` with the least condition number of the identification's regressor; `out` names
/// its trajectory file, given in `files` (CSV for `simulate --trajectory-file`); the options are the CLI's
/// (`centre`, `duration`, `base_frequency`, `harmonics`, `max_cart_speed`, `rate`, `seed`).
/// Raises `IdentificationError`.
#[pyfunction]
#[pyo3(signature = (robot = None, *, out = None, **options))]
fn identify_design<'py>(
    py: Python<'py>,
    robot: Option<&Bound<'py, PyAny>>,
    out: Option<std::path::PathBuf>,
    options: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyAny>> {
    let request = ExcitationRequest {
        options: options_of::<ExcitationOptions>(options)?,
        robot: robot_of(robot)?,
        out: out.map(|p| p.display().to_string()),
    };
    let d = py.detach(|| design_excitation(&request)).or_raise()?;
    finish(py, &d, &d.files, &[])
}

/// Registers the functions and the exception class.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(identify, m)?)?;
    m.add_function(wrap_pyfunction!(identify_design, m)?)?;
    m.add(
        "IdentificationError",
        m.py().get_type::<IdentificationError>(),
    )?;
    Ok(())
}
