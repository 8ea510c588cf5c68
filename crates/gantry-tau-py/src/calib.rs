//! Campaigns and calibration: arrays or files in; the calibration study is the library's
//! ([`gantry_tau::api::calibrate`]), its result the CLI's `--json` object (through
//! [`crate::convert`]), calibrated robots as `Robot`s.

use std::path::{Path, PathBuf};

use gantry_tau::api::calibrate::{
    CalibrateError, CalibrateOptions, CalibrateRequest, calibrate, parse_priors,
};
use gantry_tau::calibration::import::{MeasurementsError, parse_measurements};
use gantry_tau::calibration::{
    CampaignOptions, Measurement, MeasurementSet, Noise, TrackerFrame, TrueRobotErrors, generate,
    parse_csv, perturb,
};
use gantry_tau::math::Vec3;
use gantry_tau::robot::ChainModel;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::batch::{Rows, rows, same_rows};
use crate::convert::{from_py, to_py};
use crate::errors::exc::{CalibrationError as PyCalibrationError, DataError as PyDataError};
use crate::errors::{OrRaise, ToPy, raise, value_error};
use crate::robot::PyRobot;

/// Rows of `Vec3` as an (N, 3) array.
fn array<'py>(
    py: Python<'py>,
    v: impl ExactSizeIterator<Item = Vec3>,
) -> Bound<'py, PyArray2<f64>> {
    let n = v.len();
    let flat: Vec<f64> = v.flat_map(|x| [x[0], x[1], x[2]]).collect();
    Array2::from_shape_vec((n, 3), flat)
        .unwrap_or_else(|_| Array2::zeros((0, 3)))
        .into_pyarray(py)
}

/// A measurement set as a dict of arrays `q` (N, 3, m), `tcp` (N, 3, m), `weight` (N,).
fn set_dict<'py>(py: Python<'py>, set: &MeasurementSet) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("q", array(py, set.measurements.iter().map(|m| m.q)))?;
    d.set_item("tcp", array(py, set.measurements.iter().map(|m| m.tcp)))?;
    let w: Vec<f64> = set.measurements.iter().map(|m| m.weight).collect();
    d.set_item("weight", w.into_pyarray(py))?;
    Ok(d)
}

/// Reads a measurement file (CSV, columns `q1,q2,q3,x,y,z` in m, optional `sigma`, as
/// `gantry-tau campaign` writes and `gantry-tau calibrate` reads): a dict with `q`, `tcp`,
/// `weight`.
#[pyfunction]
fn read_measurements<'py>(
    py: Python<'py>,
    path: std::path::PathBuf,
) -> PyResult<Bound<'py, PyDict>> {
    let text = std::fs::read_to_string(&path)
        .map_err(|e| pyo3::exceptions::PyOSError::new_err(format!("{}: {e}", path.display())))?;
    set_dict(py, &parse_csv(&text).or_raise()?)
}

/// A synthetic laser-tracker campaign (`gantry-tau campaign`): `poses` poses on `layers`
/// layers of the box `[min, max]` (m), commanded by the non-parallel model of `nominal`
/// (default: the true robot), measured on `true_robot` with isotropic noise `sigma` (m). A dict
/// with `q`, `tcp` (noisy), `true_tcp`, `sigma` (N,) and `skipped`.
#[pyfunction]
#[pyo3(signature = (true_robot, nominal = None, poses = 779, layers = 12, min = None, max = None, sigma = 25e-6, seed = 1))]
#[allow(clippy::too_many_arguments)]
fn campaign<'py>(
    py: Python<'py>,
    true_robot: &PyRobot,
    nominal: Option<&PyRobot>,
    poses: usize,
    layers: usize,
    min: Option<[f64; 3]>,
    max: Option<[f64; 3]>,
    sigma: f64,
    seed: u64,
) -> PyResult<Bound<'py, PyDict>> {
    let d = CampaignOptions::default();
    let options = CampaignOptions {
        poses,
        layers,
        min: min.map_or(d.min, Vec3::from),
        max: max.map_or(d.max, Vec3::from),
        noise: Noise {
            sigma,
            ..Noise::default()
        },
        seed,
        ..d
    };
    let commanded = ChainModel::nonparallel(&nominal.unwrap_or(true_robot).robot);
    let c = py
        .detach(|| {
            generate(
                &true_robot.robot,
                &commanded,
                &TrackerFrame::default(),
                &options,
            )
        })
        .or_raise()?;
    let out = set_dict(py, &c.measurements)?;
    out.set_item("true_tcp", array(py, c.true_tcp.iter().copied()))?;
    out.set_item("sigma", c.sigma.clone().into_pyarray(py))?;
    out.set_item("skipped", c.skipped)?;
    Ok(out)
}

/// A "true" robot: `nominal` with random track, link and joint errors (`gantry-tau campaign`'s
/// defaults and seed 7 give its `true_robot.toml`): track misalignment σ (degrees), track scale
/// σ (relative), link length σ per cluster and per link (m), cart joint σ (m), encoder zero
/// offset σ (m).
#[pyfunction(name = "perturb")]
#[pyo3(signature = (nominal, seed = 7, track_misalignment_deg = 0.1, scale = 2e-4, link_length = 0.3e-3, link_length_spread = 0.0, cart_joint = 0.3e-3, joint_offset = 0.3e-3))]
#[allow(clippy::too_many_arguments)]
fn perturb_robot(
    nominal: &PyRobot,
    seed: u64,
    track_misalignment_deg: f64,
    scale: f64,
    link_length: f64,
    link_length_spread: f64,
    cart_joint: f64,
    joint_offset: f64,
) -> PyResult<PyRobot> {
    let errors = TrueRobotErrors {
        track_misalignment_deg,
        scale,
        link_length,
        link_length_spread,
        cart_joint,
        joint_offset,
    };
    Ok(PyRobot::new(
        perturb(&nominal.robot, &errors, seed).or_raise()?,
    ))
}

/// The study's refusal as a Python exception: an option → `ValueError`, a calibration that
/// cannot run → `CalibrationError`, an invalid calibrated robot → `RobotError`.
impl ToPy for CalibrateError {
    fn to_py(&self, row: Option<usize>) -> PyErr {
        match self {
            Self::Usage(m) | Self::Invalid(m) => value_error(m.clone()),
            Self::Calibration(e) => e.to_py(row),
            Self::Explicit { source, .. } => {
                raise::<PyCalibrationError>(&source.kind(), self.to_string(), row)
            }
            Self::Model(e) | Self::Reload(e) => e.to_py(row),
            _ => raise::<PyCalibrationError>(&self.kind(), self.to_string(), row),
        }
    }
}

/// A measurement file's refusal as a `DataError` (a malformed column map: `ValueError`).
impl ToPy for MeasurementsError {
    fn to_py(&self, row: Option<usize>) -> PyErr {
        match self {
            Self::Data(e) => e.to_py(row),
            Self::Columns(_) | Self::ColumnsIncomplete | Self::ColumnsWithoutJoints => {
                value_error(self.to_string())
            }
            _ => raise::<PyDataError>(&self.kind(), self.to_string(), row),
        }
    }
}

/// The text of the file at `path` (`OSError` naming it).
fn read(path: &Path) -> PyResult<String> {
    std::fs::read_to_string(path)
        .map_err(|e| pyo3::exceptions::PyOSError::new_err(format!("{}: {e}", path.display())))
}

/// The measurements of a study: the file `data` (with the joint log `joints`), or the arrays
/// `q` and `tcp` (N, 3, m).
fn measurements(
    options: &CalibrateOptions,
    q: Option<Rows<'_>>,
    tcp: Option<Rows<'_>>,
    data: Option<&Path>,
    joints: Option<&Path>,
) -> PyResult<MeasurementSet> {
    match (data, q, tcp) {
        (Some(data), None, None) => {
            let joints = joints.map(read).transpose()?;
            parse_measurements(
                &read(data)?,
                joints.as_deref(),
                options.columns.as_deref(),
                options.units,
            )
            .or_raise()
        }
        (None, Some(q), Some(tcp)) if joints.is_none() => {
            let (qv, nq, _) = rows(&q, "q")?;
            let (xv, nx, _) = rows(&tcp, "tcp")?;
            let n = same_rows(&[nq, nx], "calibrate")?;
            let v = |a: &[f64], k: usize| Vec3::new(a[3 * k], a[3 * k + 1], a[3 * k + 2]);
            Ok(MeasurementSet {
                measurements: (0..n)
                    .map(|k| Measurement::new(v(&qv, k), v(&xv, k)))
                    .collect(),
            })
        }
        _ => Err(value_error(
            "give q and tcp (arrays), or data (a file, with joints optionally)",
        )),
    }
}

/// The calibration study (`gantry-tau calibrate`, [`gantry_tau::api::calibrate`]): `options`
/// a dict of the CLI's options by their names (`model`, `split`, `outliers`, `frame`,
/// `explicit`, `floor_sigma`, the general model's `priors`, `general_fit`, …); the
/// measurements from the arrays `q`, `tcp` (N, 3, m) or the file `data` (with the joint log
/// `joints`; lengths in `units`); `priors_file` a TOML file of prior σ's; `out` the robot file
/// to name. Returns `(result, robots, files)`: the CLI's `--json` object, the calibrated robots
/// by model (tracker frame) and the files to write (path → text).
#[pyfunction]
#[pyo3(signature = (nominal, options = None, q = None, tcp = None, data = None, joints = None, priors_file = None, out = None))]
#[allow(clippy::too_many_arguments)]
fn calibrate_native<'py>(
    py: Python<'py>,
    nominal: &PyRobot,
    options: Option<&Bound<'py, PyAny>>,
    q: Option<Rows<'py>>,
    tcp: Option<Rows<'py>>,
    data: Option<PathBuf>,
    joints: Option<PathBuf>,
    priors_file: Option<PathBuf>,
    out: Option<String>,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyDict>, Bound<'py, PyDict>)> {
    let mut options: CalibrateOptions = match options {
        Some(o) => from_py(o)?,
        None => CalibrateOptions::default(),
    };
    options.check().or_raise()?;
    let measurements = measurements(&options, q, tcp, data.as_deref(), joints.as_deref())?;
    if let Some(path) = &priors_file {
        let p = parse_priors(&read(path)?)
            .map_err(|e| value_error(format!("{}: {e}", path.display())))?;
        options.priors = Some(p);
    }
    let request = CalibrateRequest {
        options,
        nominal: nominal.robot.clone(),
        measurements,
        data: data.map_or_else(|| "<arrays>".to_owned(), |p| p.display().to_string()),
        out,
    };
    let result = py.detach(|| calibrate(&request)).or_raise()?;
    // The CLI's `--json` object itself (its non-finite numbers `null`).
    let json = serde_json::to_value(&result).map_err(|e| value_error(e.to_string()))?;
    let robots = PyDict::new(py);
    for m in result.per_chain() {
        let robot = m.tracker_robot(&request.nominal).or_raise()?;
        robots.set_item(m.key, PyRobot::new(robot))?;
    }
    if let Some(g) = &result.general {
        let robot = g.tracker_robot(&request.nominal).or_raise()?;
        robots.set_item("general", PyRobot::new(robot))?;
    }
    let files = PyDict::new(py);
    for f in result.files() {
        files.set_item(&f.path, &f.contents)?;
    }
    Ok((to_py(py, &json)?, robots, files))
}

/// Registers the functions.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(read_measurements, m)?)?;
    m.add_function(wrap_pyfunction!(campaign, m)?)?;
    m.add_function(wrap_pyfunction!(perturb_robot, m)?)?;
    m.add_function(wrap_pyfunction!(calibrate_native, m)?)?;
    Ok(())
}
