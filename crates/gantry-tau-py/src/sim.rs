//! The control simulation (`gantry-tau simulate`): the built-in PID or a Python controller, the
//! log as numpy arrays.

use std::str::FromStr;

use gantry_tau::dynamics::Friction;
use gantry_tau::math::Vec3;
use gantry_tau::robot::{ChainModel, samples};
use gantry_tau::simulation::{
    Controller, DivergenceReason, FeedforwardModel, Helix, JointReference, PidGains, RunOptions,
    SimulationConfig, SimulationError, SimulationResult, Summary, Termination, TrajectorySpec,
    simulate, simulate_with,
};
use gantry_tau::{Model, ModelKind};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use serde_json::json;

use crate::errors::{OrRaise, ToPy, value_error};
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

/// The summary as `gantry-tau simulate --json` writes it.
fn summary(s: &Summary) -> serde_json::Value {
    let mm = |a: [f64; 3]| a.map(|v| v * 1e3);
    json!({
        "settling_time_s": s.settling_time,
        "samples": s.samples,
        "pid_force_max_n": s.pid_force_max,
        "pid_force_rms_n": s.pid_force_rms,
        "pid_force_max_overall_n": s.pid_force_max_overall,
        "pid_force_rms_overall_n": s.pid_force_rms_overall,
        "ff_force_max_n": s.ff_force_max,
        "tcp_error_rms_mm": s.tcp_error_rms * 1e3,
        "tcp_error_max_mm": s.tcp_error_max * 1e3,
        "cart_error_max_mm": mm(s.cart_error_max),
        "cart_error_max_total_mm": s.cart_error_max_total * 1e3,
    })
}

/// The log as a dict of arrays.
fn log_dict<'py>(py: Python<'py>, r: &SimulationResult) -> PyResult<Bound<'py, PyDict>> {
    let s = &r.log.samples;
    let n = s.len();
    let d = PyDict::new(py);
    let col = |f: &dyn Fn(usize) -> Vec3| {
        Array2::from_shape_fn((n, 3), |(k, i)| f(k)[i]).into_pyarray(py)
    };
    let t: Vec<f64> = s.iter().map(|x| x.t).collect();
    d.set_item("t", t.into_pyarray(py))?;
    d.set_item("q_ref", col(&|k| s[k].q_ref))?;
    d.set_item("q", col(&|k| s[k].q))?;
    d.set_item("cart_error", col(&|k| s[k].cart_error))?;
    d.set_item("tau_ff", col(&|k| s[k].tau_ff))?;
    d.set_item("tau_pid", col(&|k| s[k].tau_pid))?;
    d.set_item("tau", col(&|k| s[k].tau))?;
    d.set_item("tcp_ref", col(&|k| s[k].tcp_ref))?;
    d.set_item("tcp", col(&|k| s[k].tcp))?;
    d.set_item("plate_rotation", col(&|k| s[k].plate_rotation))?;
    let e: Vec<f64> = s.iter().map(|x| x.tcp_error).collect();
    d.set_item("tcp_error", e.into_pyarray(py))?;
    Ok(d)
}

/// Simulates tracking of the paper's helix (`gantry-tau simulate`): the general-model plant
/// `plant` (default `sec2d-test`), the reference by the IK of model `model` of `model_robot`
/// (default `ideal`), the feedforward `feedforward` (`paper`, `nonparallel`, `general`,
/// `none`) of the same robot, and the built-in PID (default gains) or `controller`, a Python
/// callable `controller(t, q, qd, q_ref, qd_ref, qdd_ref) -> forces (3,)` (N). Returns
/// `gains` `[kp, ki, kd]` (N/m, N/(m s), N s/m; `None` entries keep the defaults) and
/// `friction` `(viscous (3,), coulomb (3,))` (N s/m, N) as `gantry-tau simulate --kp … --friction-…`.
/// Returns `(summary_json, log, termination_json)`; the log is a dict of numpy arrays (`t` (N,), `q`,
/// `q_ref`, `cart_error`, `tau_ff`, `tau_pid` (the controller's output), `tau`, `tcp`,
/// `tcp_ref`, `plate_rotation` (N, 3), `tcp_error` (N,)).
#[pyfunction]
#[pyo3(signature = (plant = None, model_robot = None, model = "nonparallel", feedforward = "paper", duration = 20.0, settling_time = 5.0, control_rate = 1000.0, initial_offset = None, controller = None, gains = None, friction = None))]
#[allow(clippy::too_many_arguments)]
fn simulate_native<'py>(
    py: Python<'py>,
    plant: Option<&PyRobot>,
    model_robot: Option<&PyRobot>,
    model: &str,
    feedforward: &str,
    duration: f64,
    settling_time: f64,
    control_rate: f64,
    initial_offset: Option<[f64; 3]>,
    controller: Option<Py<PyAny>>,
    gains: Option<[Option<f64>; 3]>,
    friction: Option<([f64; 3], [f64; 3])>,
) -> PyResult<(String, Bound<'py, PyDict>, String)> {
    let plant = plant.map_or_else(samples::sec2d_test, |p| p.robot.clone());
    let robot = model_robot.map_or_else(samples::ideal, |p| p.robot.clone());
    let kind = ModelKind::from_str(model).map_err(value_error)?;
    let chain = match kind {
        ModelKind::Parallel => ChainModel::parallel(&robot, None).or_raise()?,
        _ => ChainModel::nonparallel(&robot),
    };
    let reference = Model::new(&robot, kind).or_raise()?;
    let feedforward = match feedforward {
        "paper" => FeedforwardModel::Paper(chain.clone()),
        "nonparallel" => FeedforwardModel::Nonparallel(chain.clone()),
        "general" => FeedforwardModel::General(robot.clone()),
        "none" => FeedforwardModel::None,
        other => {
            return Err(value_error(format!(
                "unknown feedforward `{other}` (paper, nonparallel, general, none)"
            )));
        }
    };
    let base = SimulationConfig::with_model(&chain);
    let [kp, ki, kd] = gains.unwrap_or_default();
    let gains = PidGains {
        kp: kp.unwrap_or(base.gains.kp),
        ki: ki.unwrap_or(base.gains.ki),
        kd: kd.unwrap_or(base.gains.kd),
        ..base.gains
    };
    let friction = friction.map_or(base.friction, |(viscous, coulomb)| Friction {
        viscous,
        coulomb,
        ..base.friction
    });
    let config = SimulationConfig {
        plant,
        gains,
        friction,
        reference,
        feedforward,
        trajectory: TrajectorySpec::Helix(Helix {
            duration,
            ..Helix::default()
        }),
        control_rate,
        run: RunOptions {
            settling_time,
            initial_offset: initial_offset.map_or(base.run.initial_offset, Vec3::from),
            ..base.run
        },
        ..base
    };
    let result = match controller {
        None => py.detach(|| simulate(&config)).or_raise()?,
        Some(callable) => {
            let mut c = PyController {
                callable,
                error: None,
            };
            let r = simulate_with(&config, &mut c);
            if let Some(e) = c.error {
                return Err(e);
            }
            r.or_raise()?
        }
    };
    if let Termination::Diverged {
        time,
        reason: reason @ DivergenceReason::NonFiniteCommand { .. },
    } = &result.termination
    {
        return Err(non_finite_command(py, &result, *time, reason));
    }
    let termination = match &result.termination {
        Termination::Completed => json!({"kind": "completed"}),
        Termination::Diverged { time, reason } => {
            json!({"kind": "diverged", "time_s": time, "reason": reason.to_string()})
        }
    };
    Ok((
        summary(&result.summary).to_string(),
        log_dict(py, &result)?,
        termination.to_string(),
    ))
}

/// `SimulationError` (kind `NonFiniteCommand`) for a run that the controller (or the
/// feedforward) stopped with a NaN or infinite force: a run without an answer, not a diverged
/// plant. The partial result is attached: `log` (the dict of arrays up to the last finite
/// sample), `summary` and `termination` (dicts, as in a result).
fn non_finite_command(
    py: Python<'_>,
    result: &SimulationResult,
    time: f64,
    reason: &DivergenceReason,
) -> PyErr {
    let err = SimulationError::Diverged {
        time,
        reason: reason.clone(),
    }
    .to_py(None);
    let termination = json!({"kind": "diverged", "time_s": time, "reason": reason.to_string()});
    let attach = || -> PyResult<()> {
        let loads = py.import("json")?.getattr("loads")?;
        let value = err.value(py);
        value.setattr("kind", "NonFiniteCommand")?;
        value.setattr("log", log_dict(py, result)?)?;
        value.setattr(
            "summary",
            loads.call1((summary(&result.summary).to_string(),))?,
        )?;
        value.setattr("termination", loads.call1((termination.to_string(),))?)?;
        Ok(())
    };
    match attach() {
        Ok(()) => err,
        Err(e) => e,
    }
}

/// Registers the functions.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(simulate_native, m)?)?;
    Ok(())
}
