//! `gantry-tau simulate` and `gantry-tau dynamics` from Python: the keyword arguments become the
//! library's request (`convert::from_py`), the same `gantry_tau::api` call runs, the result comes
//! back by `convert::to_py` (the CLI's `--json` keys, numeric lists as numpy arrays). A Python
//! callable can replace the PID.

use gantry_tau::api::dynamics::{DynamicsCommandError, DynamicsOptions, DynamicsRequest, dynamics};
use gantry_tau::api::simulate::{
    CALIBRATED_NAME, ModelRobot, SimulateError, SimulateOptions, SimulateRequest, Simulation,
    TrajectoryArrays, TrajectoryInput, parse_trajectory, simulate, simulate_with,
};
use gantry_tau::calibration::{CalibrationError, CampaignError};
use gantry_tau::dynamics::DynamicsError;
use gantry_tau::math::Vec3;
use gantry_tau::robot::{Robot, samples};
use gantry_tau::simulation::{Controller, JointReference, SimulationError};
use gantry_tau::{KinematicsError, ModelError};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{from_py, to_py};
use crate::errors::{ToPy, exc, raise, value_error};
use crate::robot::PyRobot;

/// A Python callable as the feedback controller: `controller(t, q, qd, q_ref, qd_ref, qdd_ref)`
/// (s, then numpy arrays (3,) in m, m/s, m/s²) returns the three cart forces (N); its optional
/// `reset()` is called before the run. The first exception stops the run (the force becomes
/// NaN, which the loop detects) and is raised after it.
struct PyController {
    callable: Py<PyAny>,
    error: Option<PyErr>,
}

impl Controller for PyController {
    fn reset(&mut self) {
        Python::attach(|py| {
            let c = self.callable.bind(py);
            if c.hasattr("reset").unwrap_or(false)
                && let Err(e) = c.call_method0("reset")
            {
                self.error.get_or_insert(e);
            }
        });
    }

    fn command(&mut self, t: f64, q: &Vec3, qd: &Vec3, r: &JointReference) -> Vec3 {
        if self.error.is_some() {
            return Vec3::repeat(f64::NAN);
        }
        Python::attach(|py| {
            let a = |v: &Vec3| PyArray1::from_slice(py, v.as_slice());
            let out = self
                .callable
                .bind(py)
                .call1((t, a(q), a(qd), a(&r.q), a(&r.qd), a(&r.qdd)))
                .and_then(|v| v.extract::<Vec<f64>>());
            match out {
                Ok(v) if v.len() == 3 => Vec3::new(v[0], v[1], v[2]),
                Ok(v) => {
                    self.error = Some(value_error(format!(
                        "the controller returned {} values at t = {t} s, expected 3",
                        v.len()
                    )));
                    Vec3::repeat(f64::NAN)
                }
                Err(e) => {
                    self.error = Some(e);
                    Vec3::repeat(f64::NAN)
                }
            }
        })
    }
}

/// The exception of a failed simulation request: the class and kind of the library error
/// that caused it (`SimulationError` for an option or input refused by the command, kind
/// `Usage` or `Invalid`), the message the CLI prints.
fn simulate_error(e: &SimulateError) -> PyErr {
    let message = e.chain_text();
    let of = |kind: String, f: fn(&str, String) -> PyErr| f(&kind, message.clone());
    if let Some(s) = e.find::<SimulationError>() {
        return of(s.kind(), |k, m| raise::<exc::SimulationError>(k, m, None));
    }
    if let Some(x) = e.find::<ModelError>() {
        return of(x.kind(), |k, m| raise::<exc::RobotError>(k, m, None));
    }
    if let Some(x) = e.find::<CalibrationError>() {
        return of(x.kind(), |k, m| raise::<exc::CalibrationError>(k, m, None));
    }
    if let Some(x) = e.find::<CampaignError>() {
        return of(x.kind(), |k, m| raise::<exc::CampaignError>(k, m, None));
    }
    if let Some(x) = e.find::<DynamicsError>() {
        return x.to_py(None);
    }
    if let Some(x) = e.find::<KinematicsError>() {
        return x.to_py(None);
    }
    let kind = match e {
        SimulateError::Usage(_) => "Usage",
        SimulateError::Invalid(_) => "Invalid",
        SimulateError::Failed { .. } => "Failed",
    };
    raise::<exc::SimulationError>(kind, message, None)
}

/// A robot argument: a `Robot` or the name of a sample.
fn robot_arg(obj: &Bound<'_, PyAny>) -> PyResult<Robot> {
    if let Ok(r) = obj.cast::<PyRobot>() {
        return Ok(r.get().robot.clone());
    }
    let name: String = obj
        .extract()
        .map_err(|_| pyo3::exceptions::PyTypeError::new_err("expected a Robot or a sample name"))?;
    samples::load(&name).map_err(|e| e.to_py(None))
}

fn opt_robot(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<Robot>> {
    obj.filter(|o| !o.is_none()).map(robot_arg).transpose()
}

/// `SimulationError` (kind `NonFiniteCommand`) for a run that the controller (or the
/// feedforward) stopped with a NaN or infinite force: a run without an answer, not a diverged
/// plant. The partial run is attached: `log` (up to the last finite sample), `summary` and
/// `termination`.
fn non_finite_command(py: Python<'_>, sim: &Simulation) -> PyErr {
    let Some(failure) = sim.failure() else {
        return value_error("the run completed");
    };
    let err = failure.to_py(None);
    let attach = || -> PyResult<()> {
        let full = to_py(py, &sim.with_log())?;
        let value = err.value(py);
        value.setattr("kind", "NonFiniteCommand")?;
        for key in ["log", "summary", "termination"] {
            value.setattr(key, full.get_item(key)?)?;
        }
        Ok(())
    };
    match attach() {
        Ok(()) => err,
        Err(e) => e,
    }
}

/// Runs `gantry-tau simulate` (see `gantry_tau.simulate`): `options` (a dict of the CLI's
/// option names, `SimulateOptions`), the robots (a `Robot` or a sample name each; `model_robot`
/// also `calibrated`, the default), the trajectory as the text of a trajectory file (`name` in
/// messages) or `arrays` (`t` with `q`, `qd`, `qdd` or `x`, `xd`, `xdd`), and `controller`.
/// Returns the `simulate --json` object with `log` and `termination`.
#[pyfunction]
#[pyo3(signature = (options = None, robot = None, plant = None, model_robot = None, feedforward_robot = None, trajectory_text = None, trajectory_name = None, arrays = None, controller = None))]
#[allow(clippy::too_many_arguments)]
fn simulate_native<'py>(
    py: Python<'py>,
    options: Option<&Bound<'py, PyDict>>,
    robot: Option<&Bound<'py, PyAny>>,
    plant: Option<&Bound<'py, PyAny>>,
    model_robot: Option<&Bound<'py, PyAny>>,
    feedforward_robot: Option<&Bound<'py, PyAny>>,
    trajectory_text: Option<&str>,
    trajectory_name: Option<&str>,
    arrays: Option<&Bound<'py, PyDict>>,
    controller: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let options: SimulateOptions = match options {
        Some(o) => from_py(o.as_any())?,
        None => SimulateOptions::default(),
    };
    let mut request = SimulateRequest::new(options);
    if let Some(r) = opt_robot(robot)? {
        request.robot = r;
    }
    request.plant = opt_robot(plant)?;
    request.feedforward_robot = opt_robot(feedforward_robot)?;
    request.model_robot = match model_robot.filter(|o| !o.is_none()) {
        Some(o) if o.extract::<String>().is_ok_and(|s| s == CALIBRATED_NAME) => {
            ModelRobot::Calibrated
        }
        Some(o) => ModelRobot::Robot(Box::new(robot_arg(o)?)),
        None => ModelRobot::Calibrated,
    };
    let arrays: TrajectoryArrays = match arrays {
        Some(a) => from_py(a.as_any())?,
        None => TrajectoryArrays::default(),
    };
    let samples = arrays.samples().map_err(|e| simulate_error(&e))?;
    request.trajectory = match (trajectory_text, samples) {
        (Some(_), Some(_)) => {
            return Err(value_error(
                "give trajectory_file or the arrays t and q or x, not both",
            ));
        }
        (Some(text), None) => TrajectoryInput::Samples(
            parse_trajectory(text, trajectory_name.unwrap_or("the trajectory"))
                .map_err(|e| simulate_error(&e))?,
        ),
        (None, Some(s)) => TrajectoryInput::Samples(s),
        (None, None) => TrajectoryInput::BuiltIn,
    };
    let sim = match controller {
        None => py.detach(|| simulate(&request)),
        Some(callable) => {
            let mut c = PyController {
                callable,
                error: None,
            };
            let r = simulate_with(&request, &mut c);
            if let Some(e) = c.error {
                return Err(e);
            }
            r
        }
    }
    .map_err(|e| simulate_error(&e))?;
    if sim.non_finite_command() {
        return Err(non_finite_command(py, &sim));
    }
    to_py(py, &sim.with_log())
}

/// Runs `gantry-tau dynamics` for one state (see `gantry_tau.dynamics`): `options` (a dict of
/// the CLI's option names, `DynamicsOptions`) on `robot` (a `Robot` or a sample name). Returns
/// the `dynamics --json` object.
#[pyfunction]
#[pyo3(signature = (robot, options = None))]
fn dynamics_native<'py>(
    py: Python<'py>,
    robot: &Bound<'py, PyAny>,
    options: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyAny>> {
    let options: DynamicsOptions = match options {
        Some(o) => from_py(o.as_any())?,
        None => DynamicsOptions::default(),
    };
    let request = DynamicsRequest {
        robot: robot_arg(robot)?,
        options,
    };
    let d = dynamics(&request).map_err(|e| match &e {
        DynamicsCommandError::Invalid(m) => value_error(m.clone()),
        DynamicsCommandError::Model(m) => m.to_py(None),
        DynamicsCommandError::Dynamics(d) => d.to_py(None),
        DynamicsCommandError::Kinematics(k) => k.to_py(None),
    })?;
    to_py(py, &d)
}

/// Registers the functions.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(simulate_native, m)?)?;
    m.add_function(wrap_pyfunction!(dynamics_native, m)?)?;
    Ok(())
}
