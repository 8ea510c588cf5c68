//! The CLI commands `campaign`, `validate`, `workspace` and `export` as Python functions:
//! keyword arguments under the CLI's option names → [`convert::from_py`] → the library's
//! options → the `gantry_tau::api` call → [`convert::to_py`] of its result (the CLI's `--json`),
//! with the files the command would write as `files` (a list of `{path, contents}`).

use gantry_tau::api::OutputFile;
use gantry_tau::api::campaign::{CampaignOptions, CampaignRequest, campaign};
use gantry_tau::api::delta_study::{DeltaStudyOptions, DeltaStudyRequest, delta_study};
use gantry_tau::api::export::{ExportOptions, ExportRequest, export};
use gantry_tau::api::failure::Failure;
use gantry_tau::api::robot::{RobotSource, load_robot};
use gantry_tau::api::validate::{ValidateOptions, ValidateRequest, needs_row_count, validate};
use gantry_tau::api::workspace::{WorkspaceOptions, WorkspaceRequest, workspace};
use gantry_tau::calibration::data::{Limits, MeasurementReader};
use gantry_tau::robot::{Robot, samples};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};

use crate::convert::{from_py, to_py};
use crate::errors::{ToPy, exc, value_error};
use crate::robot::PyRobot;

impl ToPy for Failure {
    fn to_py(&self, row: Option<usize>) -> PyErr {
        // The message is the whole chain, as the CLI prints it; the class is the innermost
        // library error's.
        let message = self.to_string();
        let mut f = self;
        loop {
            match f {
                Failure::Context { source, .. } => f = source,
                Failure::Usage(_) | Failure::Invalid(_) => {
                    return pyo3::exceptions::PyValueError::new_err(chain(self));
                }
                Failure::NoAnswer(_) => {
                    return exc::GantryTauError::new_err(message);
                }
                Failure::Library(e) => return library(e.as_ref(), &chain(self), row),
            }
        }
    }
}

/// `context: cause: …`, each text once.
pub(crate) fn chain(e: &(dyn std::error::Error + 'static)) -> String {
    let mut out = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        let text = c.to_string();
        if !out.contains(&text) {
            out = format!("{out}: {text}");
        }
        cause = c.source();
    }
    out
}

/// The exception of the library error `e`'s family, with the whole `message`.
fn library(e: &(dyn std::error::Error + 'static), message: &str, row: Option<usize>) -> PyErr {
    use gantry_tau::calibration::{CalibrationError, CampaignError, DataError};
    use gantry_tau::{KinematicsError, ModelError};
    let err = if let Some(k) = e.downcast_ref::<KinematicsError>() {
        k.to_py(row)
    } else if let Some(m) = e.downcast_ref::<ModelError>() {
        m.to_py(row)
    } else if let Some(d) = e.downcast_ref::<DataError>() {
        d.to_py(row)
    } else if let Some(c) = e.downcast_ref::<CampaignError>() {
        c.to_py(row)
    } else if let Some(c) = e.downcast_ref::<CalibrationError>() {
        c.to_py(row)
    } else {
        return exc::GantryTauError::new_err(message.to_owned());
    };
    Python::attach(|py| {
        let _ = err.value(py).setattr("message", message);
    });
    err
}

/// A robot argument: a `Robot`, the name of a sample or the path of a robot file (the CLI's
/// `--robot`); `None`: the default sample.
pub(crate) fn robot_arg(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Robot> {
    let Some(obj) = obj else {
        return samples::load(samples::DEFAULT).map_err(|e| e.to_py(None));
    };
    if let Ok(r) = obj.cast::<PyRobot>() {
        return Ok(r.get().robot.clone());
    }
    let spec: String = obj.extract()?;
    let path = std::path::Path::new(&spec);
    let source = if path.exists() {
        RobotSource::Toml {
            file: spec.clone(),
            text: String::from_utf8(read_at_most(path, 1 << 20)?)
                .map_err(|e| value_error(format!("{spec}: not UTF-8 text ({e})")))?,
        }
    } else if spec.ends_with(".toml") {
        return Err(pyo3::exceptions::PyFileNotFoundError::new_err(format!(
            "robot file {spec} does not exist"
        )));
    } else {
        RobotSource::Sample(spec)
    };
    load_robot(&source).map_err(|e| e.to_py(None))
}

/// The file at `path`, refused (`OSError`) when longer than `cap` bytes (a device such as
/// `/dev/zero` is read no further).
pub(crate) fn read_at_most(path: &std::path::Path, cap: u64) -> std::io::Result<Vec<u8>> {
    use std::io::Read;
    let mut bytes = Vec::new();
    std::fs::File::open(path)?
        .take(cap + 1)
        .read_to_end(&mut bytes)?;
    if bytes.len() as u64 > cap {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("{} is larger than the limit of {cap} bytes", path.display()),
        ));
    }
    Ok(bytes)
}

/// The keyword arguments as options, `special` keys taken out first (returned in order).
pub(crate) fn split_kwargs<'py, T: serde::de::DeserializeOwned>(
    py: Python<'py>,
    kwargs: Option<&Bound<'py, PyDict>>,
    special: &[&str],
) -> PyResult<(T, Vec<Option<Bound<'py, PyAny>>>)> {
    let dict = match kwargs {
        Some(d) => d.copy()?,
        None => PyDict::new(py),
    };
    let mut taken = Vec::new();
    for key in special {
        let v = dict.get_item(key)?.filter(|v| !v.is_none());
        if v.is_some() {
            dict.del_item(key)?;
        }
        taken.push(v);
    }
    Ok((from_py(dict.as_any())?, taken))
}

/// The result with its `files`.
pub(crate) fn with_files<'py, T: serde::Serialize>(
    py: Python<'py>,
    result: &T,
    files: &[OutputFile],
) -> PyResult<Bound<'py, PyAny>> {
    let out = to_py(py, result)?;
    out.set_item("files", to_py(py, &files)?)?;
    Ok(out)
}

/// `gantry-tau campaign`: keyword arguments as the CLI's options (`true_robot` a `Robot`, a
/// sample name or a file; `design` N).
#[pyfunction]
#[pyo3(signature = (robot = None, **options))]
fn run_campaign<'py>(
    py: Python<'py>,
    robot: Option<&Bound<'py, PyAny>>,
    options: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyAny>> {
    let (mut options, taken): (CampaignOptions, _) = split_kwargs(py, options, &["true_robot"])?;
    let true_robot = match &taken[0] {
        Some(t) => {
            options.true_robot = Some(match t.cast::<PyRobot>() {
                Ok(r) => r.get().robot.params().name.clone(),
                Err(_) => t.extract::<String>()?,
            });
            Some(robot_arg(Some(t))?)
        }
        None => None,
    };
    let request = CampaignRequest {
        robot: robot_arg(robot)?,
        true_robot,
        options,
    };
    let result = py
        .detach(|| campaign(&request))
        .map_err(|e| e.to_py(None))?;
    with_files(py, &result, &result.files)
}

/// `gantry-tau validate`: `data` (a measurement CSV file) and the CLI's options.
#[pyfunction]
#[pyo3(signature = (robot = None, **options))]
fn validate_fn<'py>(
    py: Python<'py>,
    robot: Option<&Bound<'py, PyAny>>,
    options: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyAny>> {
    let (options, taken): (ValidateOptions, _) = split_kwargs(py, options, &["data"])?;
    let Some(data) = &taken[0] else {
        return Err(pyo3::exceptions::PyTypeError::new_err(
            "validate needs data=<measurement CSV file>",
        ));
    };
    let data: std::path::PathBuf = data.extract()?;
    let robot = robot_arg(robot)?;
    let bytes = read_at_most(&data, 1 << 30)?;
    let name = data.display().to_string();
    let limits = Limits {
        max_bytes: 1 << 30,
        max_line: 1 << 16,
    };
    let rows = || {
        MeasurementReader::new(bytes.as_slice(), limits)
            .map_err(|e| Failure::library(e).context(name.clone()))
    };
    let run = || -> Result<_, Failure> {
        let total = if needs_row_count(&options)? {
            rows()?.count()
        } else {
            0
        };
        let request = ValidateRequest {
            robot,
            data: name.clone(),
            options,
        };
        validate(&request, rows()?, total)
    };
    let result = py.detach(run).map_err(|e| e.to_py(None))?;
    to_py(py, &result)
}

/// `gantry-tau workspace`: the CLI's options (`min`, `max` as 3 numbers; no plots).
#[pyfunction]
#[pyo3(signature = (robot = None, **options))]
fn workspace_fn<'py>(
    py: Python<'py>,
    robot: Option<&Bound<'py, PyAny>>,
    options: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyAny>> {
    let (options, _): (WorkspaceOptions, _) = split_kwargs(py, options, &[])?;
    let request = WorkspaceRequest {
        robot: robot_arg(robot)?,
        options,
    };
    let result = py
        .detach(|| workspace(&request))
        .map_err(|e| e.to_py(None))?;
    with_files(py, &result, &result.files)
}

/// `gantry-tau export`: the CLI's options; the model's text as `text`.
#[pyfunction]
#[pyo3(signature = (robot = None, **options))]
fn export_fn<'py>(
    py: Python<'py>,
    robot: Option<&Bound<'py, PyAny>>,
    options: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyAny>> {
    let (options, _): (ExportOptions, _) = split_kwargs(py, options, &[])?;
    let request = ExportRequest {
        robot: robot_arg(robot)?,
        options,
    };
    let result = py.detach(|| export(&request)).map_err(|e| e.to_py(None))?;
    let out = with_files(py, &result, &result.files)?;
    out.set_item("text", PyString::new(py, &result.text))?;
    Ok(out)
}

/// `gantry-tau delta-study`: `errors` and `plan` as dicts of the library's fields (SI), the
/// output files' names; `klipper_results` a dict as `tools/klipper_delta.py` writes it (default:
/// the embedded results, for the default study); the robot defaults to `linear-delta`. The
/// Klipper and RRF configuration as `klipper_config` and `rrf_config`.
#[pyfunction]
#[pyo3(signature = (robot = None, **options))]
fn delta_study_fn<'py>(
    py: Python<'py>,
    robot: Option<&Bound<'py, PyAny>>,
    options: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyAny>> {
    let (options, special): (DeltaStudyOptions, _) =
        split_kwargs(py, options, &["klipper_results"])?;
    let klipper = special[0].as_ref().map(|v| from_py(v)).transpose()?;
    let robot = match robot {
        Some(r) => robot_arg(Some(r))?,
        None => samples::load("linear-delta").map_err(|e| e.to_py(None))?,
    };
    let request = DeltaStudyRequest {
        robot,
        options,
        klipper,
    };
    let result = py
        .detach(|| delta_study(&request))
        .map_err(|e| e.to_py(None))?;
    let out = with_files(py, &result, &result.files)?;
    out.set_item("klipper_config", PyString::new(py, &result.klipper_config))?;
    out.set_item("rrf_config", PyString::new(py, &result.rrf_config))?;
    Ok(out)
}

/// Registers the functions.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(run_campaign, m)?)?;
    m.add("validate", wrap_pyfunction!(validate_fn, m)?)?;
    m.add("workspace", wrap_pyfunction!(workspace_fn, m)?)?;
    m.add("export", wrap_pyfunction!(export_fn, m)?)?;
    m.add("delta_study", wrap_pyfunction!(delta_study_fn, m)?)?;
    Ok(())
}
