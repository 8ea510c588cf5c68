//! Campaigns and calibration: arrays or files in, the CLI's JSON fields out (as a JSON text the
//! Python package turns into a `Result`), calibrated robots as `Robot`s.

use gantry_tau::calibration::{
    CalibrationOptions, CampaignOptions, ErrorStats, Measurement, MeasurementSet, Noise,
    ParallelDirection, Split, TrackerFrame, TrueRobotErrors, Validation, calibrate_both,
    calibrate_nonparallel, calibrate_parallel, generate, parse_csv, perturb, split, validate,
};
use gantry_tau::math::Vec3;
use gantry_tau::robot::ChainModel;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use serde_json::{Value, json};

use crate::batch::{Rows, rows, same_rows};
use crate::errors::{OrRaise, value_error};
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

/// Validation statistics as `gantry-tau calibrate --json` writes them (mm).
fn stats_mm(s: &ErrorStats) -> Value {
    json!({
        "mean_mm": s.mean * 1e3,
        "median_mm": s.median * 1e3,
        "p95_mm": s.p95 * 1e3,
        "max_mm": s.max * 1e3,
        "rms_mm": s.rms * 1e3,
        "count": s.count,
        "failed": s.failed,
    })
}

/// The calibration report as the CLI writes it (`residual_sigma` → `residual_sigma_m2`).
fn report(r: &gantry_tau::calibration::CalibrationReport) -> PyResult<Value> {
    let mut v = serde_json::to_value(r).map_err(|e| value_error(e.to_string()))?;
    let rename = |v: &mut Value| {
        if let Some(m) = v.as_object_mut()
            && let Some(x) = m.remove("residual_sigma")
        {
            m.insert("residual_sigma_m2".into(), x);
        }
    };
    if let Some(chains) = v.get_mut("chains").and_then(Value::as_array_mut) {
        for c in chains {
            if let Some(id) = c.get_mut("identifiability") {
                rename(id);
            }
        }
    }
    if let Some(j) = v.get_mut("joint") {
        rename(j);
    }
    Ok(v)
}

/// Calibrates the per-chain models of `nominal` from measured cart positions `q` (N, 3, m) and
/// TCPs `tcp` (N, 3, m, tracker frame), as `gantry-tau calibrate --frame tracker` with the
/// default options: `models` `both` (default), `nonparallel` or `parallel`; `split`
/// `alternate` (even rows calibrate, odd rows validate) or `all` (all rows calibrate and
/// validate). Returns `(json_text, robots)`: the JSON object of the CLI's fields (`robot`,
/// `models`, `calibration_poses`, `validation_poses`, per model `parameters`, `converged`,
/// `validation`, `errors_mm`) and the calibrated robots by model name.
#[pyfunction]
#[pyo3(signature = (nominal, q, tcp, models = "both", split_rule = "alternate"))]
fn calibrate_native<'py>(
    py: Python<'py>,
    nominal: &PyRobot,
    q: Rows<'py>,
    tcp: Rows<'py>,
    models: &str,
    split_rule: &str,
) -> PyResult<(String, Bound<'py, PyDict>)> {
    let (qv, nq, _) = rows(&q, "q")?;
    let (xv, nx, _) = rows(&tcp, "tcp")?;
    let n = same_rows(&[nq, nx], "calibrate")?;
    let data: Vec<Measurement> = (0..n)
        .map(|k| {
            Measurement::new(
                Vec3::new(qv[3 * k], qv[3 * k + 1], qv[3 * k + 2]),
                Vec3::new(xv[3 * k], xv[3 * k + 1], xv[3 * k + 2]),
            )
        })
        .collect();
    let (cal, val) = match split_rule {
        "alternate" => split(&data, Split::Alternate),
        "all" => (data.clone(), data.clone()),
        other => {
            return Err(value_error(format!(
                "unknown split `{other}` (alternate or all)"
            )));
        }
    };
    let chain = ChainModel::nonparallel(&nominal.robot);
    let options = CalibrationOptions::default();
    let direction = ParallelDirection::default();
    let fits = py.detach(|| match models {
        "both" => calibrate_both(&cal, &chain, direction, &options)
            .map(|(np, p)| Some(vec![("parallel", p), ("nonparallel", np)])),
        "nonparallel" => {
            calibrate_nonparallel(&cal, &chain, &options).map(|f| Some(vec![("nonparallel", f)]))
        }
        "parallel" => calibrate_parallel(&cal, &chain, direction, &options)
            .map(|f| Some(vec![("parallel", f)])),
        _ => Ok(None),
    });
    let fits = fits.or_raise()?.ok_or_else(|| {
        value_error(format!(
            "unknown models `{models}` (both, nonparallel, parallel)"
        ))
    })?;
    let robots = PyDict::new(py);
    let mut out = json!({
        "robot": nominal.robot.params().name,
        "models": fits.iter().map(|(k, _)| *k).collect::<Vec<_>>(),
        "calibration_poses": cal.len(),
        "validation_poses": val.len(),
    });
    for (key, fit) in &fits {
        let v: Validation = validate(&fit.model, &val);
        out[*key] = json!({
            "parameters": report(&fit.report)?,
            "converged": fit.report.converged(),
            "validation": stats_mm(&v.stats),
            "errors_mm": v.errors.iter().map(|e| e.map(|e| e * 1e3)).collect::<Vec<_>>(),
        });
        let name = format!("{}-calibrated-{key}", nominal.robot.params().name);
        let robot = fit.model.to_robot(&nominal.robot, &name).or_raise()?;
        robots.set_item(*key, PyRobot::new(robot))?;
    }
    Ok((out.to_string(), robots))
}

/// Registers the functions.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(read_measurements, m)?)?;
    m.add_function(wrap_pyfunction!(campaign, m)?)?;
    m.add_function(wrap_pyfunction!(perturb_robot, m)?)?;
    m.add_function(wrap_pyfunction!(calibrate_native, m)?)?;
    Ok(())
}
