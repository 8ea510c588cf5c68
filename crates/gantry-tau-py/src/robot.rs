//! `gantry_tau.Robot`: a validated robot with the kinematics and dynamics of its three models.

use std::str::FromStr;

use gantry_tau::api::kinematics::{fk_row, ik_row};
use gantry_tau::dynamics;
use gantry_tau::export::{MjcfOptions, mjcf};
use gantry_tau::kinematics::{Workspace, general};
use gantry_tau::math::Vec3;
use gantry_tau::robot::{Robot, samples};
use gantry_tau::{KinematicsError, Model, ModelError, ModelKind};
use numpy::ndarray::{Array1, Array2};
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::batch::{Rows, evaluate, finish, rows, same_rows};
use crate::errors::{OrRaise, dynamics_code, kinematics_code, value_error};

/// A validated Gantry-Tau robot (the general model) with its parallel, non-parallel and general
/// models. Immutable. Build it with `Robot.sample(name)`, `Robot.from_file(path)` or
/// `Robot.from_toml(text)`.
#[pyclass(name = "Robot", module = "gantry_tau", frozen)]
pub struct PyRobot {
    /// The robot.
    pub robot: Robot,
    /// Its models by `ModelKind::ALL` order (the parallel one fails for cancelling tracks).
    models: Vec<Result<Model, ModelError>>,
}

impl PyRobot {
    /// The robot with its models.
    pub fn new(robot: Robot) -> Self {
        let models = ModelKind::ALL
            .iter()
            .map(|k| Model::new(&robot, *k))
            .collect();
        Self { robot, models }
    }

    /// The model called `name`.
    fn model(&self, name: &str) -> PyResult<&Model> {
        let kind = ModelKind::from_str(name).map_err(value_error)?;
        let i = ModelKind::ALL.iter().position(|k| *k == kind).unwrap_or(0);
        self.models[i]
            .as_ref()
            .map_err(|e| crate::errors::ToPy::to_py(e, None))
    }
}

fn vec3(d: &[f64], row: usize) -> Vec3 {
    Vec3::new(d[3 * row], d[3 * row + 1], d[3 * row + 2])
}

#[pymethods]
impl PyRobot {
    /// The embedded sample robot `name` (`lth-prototype`, `ideal`, `sec2d-test`).
    #[staticmethod]
    fn sample(name: &str) -> PyResult<Self> {
        Ok(Self::new(samples::load(name).or_raise()?))
    }

    /// The names of the embedded samples.
    #[staticmethod]
    fn samples() -> Vec<&'static str> {
        samples::SAMPLES.iter().map(|(n, _)| *n).collect()
    }

    /// Parses and validates a robot file (TOML text).
    #[staticmethod]
    fn from_toml(text: &str) -> PyResult<Self> {
        Ok(Self::new(Robot::from_toml_str(text).or_raise()?))
    }

    /// Reads, parses and validates a robot file.
    #[staticmethod]
    fn from_file(path: std::path::PathBuf) -> PyResult<Self> {
        let text = std::fs::read_to_string(&path).map_err(|e| {
            pyo3::exceptions::PyOSError::new_err(format!("{}: {e}", path.display()))
        })?;
        Self::from_toml(&text)
    }

    /// The robot file (TOML).
    fn to_toml(&self) -> String {
        self.robot.to_toml_string()
    }

    /// The robot's name.
    #[getter]
    fn name(&self) -> String {
        self.robot.params().name.clone()
    }

    /// Stroke `[min, max]` of each cart, m, shape (3, 2).
    #[getter]
    fn strokes<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let s = self.robot.strokes();
        Array2::from_shape_fn((3, 2), |(i, j)| s[i][j]).into_pyarray(py)
    }

    /// Gravity, world frame, m/s², shape (3,).
    #[getter]
    fn gravity<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        Array1::from_iter(self.robot.gravity().iter().copied()).into_pyarray(py)
    }

    /// The per-chain model `model` (`parallel` or `nonparallel`, eqs. (1)–(3)) as arrays:
    /// `offset` a_i (3, 3, m), `direction` c_i (3, 3, m of travel per m of q), `length` L_i
    /// (3, m), `stroke` (3, 2, m), rows by chain; its IK is $q_i = (c_i\cdot w \mp
    /// \sqrt{(c_i\cdot w)^2 - |c_i|^2(|w|^2 - L_i^2)})/|c_i|^2$ with $w = x - a_i$.
    #[pyo3(signature = (model = "nonparallel"))]
    fn chains<'py>(&self, py: Python<'py>, model: &str) -> PyResult<Bound<'py, PyDict>> {
        let Model::Chain(m) = self.model(model)? else {
            return Err(value_error(
                "chains: the general model has no chains (parallel or nonparallel)",
            ));
        };
        let c = m.chains();
        let d = PyDict::new(py);
        d.set_item(
            "offset",
            Array2::from_shape_fn((3, 3), |(i, j)| c[i].offset[j]).into_pyarray(py),
        )?;
        d.set_item(
            "direction",
            Array2::from_shape_fn((3, 3), |(i, j)| c[i].c[j]).into_pyarray(py),
        )?;
        d.set_item(
            "length",
            Array1::from_iter(c.iter().map(|x| x.length)).into_pyarray(py),
        )?;
        d.set_item(
            "stroke",
            Array2::from_shape_fn((3, 2), |(i, j)| c[i].stroke[j]).into_pyarray(py),
        )?;
        Ok(d)
    }

    fn __repr__(&self) -> String {
        format!("Robot({:?})", self.robot.params().name)
    }

    /// Inverse kinematics of the configured branch: cart positions q (m) for TCP positions (m).
    ///
    /// `tcp` of shape (3,) gives q of shape (3,) and raises `KinematicsError` when the pose has
    /// no solution; shape (N, 3) gives `(q, status)`: q (N, 3) with NaN rows where `status`
    /// (uint8, N) is not 0 (`gantry_tau.STATUS[code]` names it); `strict=True` raises at the
    /// first failed row instead. `model`: `parallel`, `nonparallel` (default) or `general`.
    #[pyo3(signature = (tcp, model = "nonparallel", strict = false))]
    fn ik<'py>(
        &self,
        py: Python<'py>,
        tcp: Rows<'py>,
        model: &str,
        strict: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        let m = self.model(model)?;
        let (x, n, single) = rows(&tcp, "tcp")?;
        let x: &[f64] = &x;
        // Each general-model row from a cold start, as the CLI solves it (the CLI's row,
        // `ik_row`): a row's answer does not depend on its neighbours or on the batch's split.
        let result =
            py.detach(|| evaluate(n, || (), |_, k| ik_row(m, &vec3(x, k)), kinematics_code));
        finish(py, result, n, single, &[3], strict)
    }

    /// Forward kinematics of the configured solution: TCP positions (m) for cart positions q
    /// (m), and the plate's rotation vectors (rad; zero for the per-chain models).
    ///
    /// q of shape (3,) gives `(tcp, rotation_vector)` (raises on failure); (N, 3) gives
    /// `(tcp, rotation_vector, status)`. Otherwise as `ik`.
    #[pyo3(signature = (q, model = "nonparallel", strict = false))]
    fn fk<'py>(
        &self,
        py: Python<'py>,
        q: Rows<'py>,
        model: &str,
        strict: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        let m = self.model(model)?;
        let (qs, n, single) = rows(&q, "q")?;
        let qs: &[f64] = &qs;
        // The CLI's row (`fk_row`): x, y, z and the rotation vector (zero for the chain models).
        let result =
            py.detach(|| evaluate(n, || (), |_, k| fk_row(m, &vec3(qs, k)), kinematics_code));
        let both = finish(py, result, n, single, &[2, 3], strict)?;
        // Split the (…, 2, 3) block into the TCP and the rotation vector.
        let take = |i: usize| -> PyResult<Bound<'py, PyAny>> {
            let arr = if single {
                both.clone()
            } else {
                both.get_item(0)?
            };
            let idx = if single {
                (i,).into_pyobject(py)?.into_any()
            } else {
                (pyo3::types::PySlice::full(py), i)
                    .into_pyobject(py)?
                    .into_any()
            };
            arr.get_item(idx)
        };
        let (tcp, rot) = (take(0)?, take(1)?);
        if single {
            Ok((tcp, rot).into_pyobject(py)?.into_any())
        } else {
            Ok((tcp, rot, both.get_item(1)?).into_pyobject(py)?.into_any())
        }
    }

    /// The TCP Jacobian J = ∂x/∂q (eq. (14) for the per-chain models) at cart positions q:
    /// shape (3, 3) for q (3,) (raises on failure), `(J (N, 3, 3), status)` for q (N, 3).
    #[pyo3(signature = (q, model = "nonparallel", strict = false))]
    fn jacobian<'py>(
        &self,
        py: Python<'py>,
        q: Rows<'py>,
        model: &str,
        strict: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        let m = self.model(model)?;
        let (qs, n, single) = rows(&q, "q")?;
        let qs: &[f64] = &qs;
        let result = py.detach(|| {
            evaluate(
                n,
                || (),
                |_, k| {
                    m.jacobian(&vec3(qs, k))
                        .map(|j| -> [f64; 9] { std::array::from_fn(|i| j[(i / 3, i % 3)]) })
                },
                kinematics_code,
            )
        });
        finish::<KinematicsError>(py, result, n, single, &[3, 3], strict)
    }

    /// Inverse dynamics: actuator forces τ (N) for cart motion q (m), qd (m/s), qdd (m/s²);
    /// shapes (3,) or (N, 3) as for `ik`. `model`: `general` (default, exact), `nonparallel`,
    /// `parallel` (the paper's eqs. (11)–(14), T1–T4 fixed).
    #[pyo3(signature = (q, qd, qdd, model = "general", strict = false))]
    fn inverse_dynamics<'py>(
        &self,
        py: Python<'py>,
        q: Rows<'py>,
        qd: Rows<'py>,
        qdd: Rows<'py>,
        model: &str,
        strict: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        self.dynamics(py, [q, qd, qdd], model, strict, false)
    }

    /// Forward dynamics: cart accelerations q̈ (m/s²) for q (m), qd (m/s) and actuator forces
    /// tau (N); shapes as for `inverse_dynamics`.
    #[pyo3(signature = (q, qd, tau, model = "general", strict = false))]
    fn forward_dynamics<'py>(
        &self,
        py: Python<'py>,
        q: Rows<'py>,
        qd: Rows<'py>,
        tau: Rows<'py>,
        model: &str,
        strict: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        self.dynamics(py, [q, qd, tau], model, strict, true)
    }

    /// The general model's terms of M(q) q̈ + h(q, q̇) = τ + Q_g(q) at one state: a dict with
    /// `M` (3, 3, kg), `h` (3, N), `Q_g` (3, N) and the plate pose `position` (3, m),
    /// `rotation` (3, 3).
    #[pyo3(signature = (q, qd = None))]
    fn dynamics_terms<'py>(
        &self,
        py: Python<'py>,
        q: Rows<'py>,
        qd: Option<Rows<'py>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let (qv, _, single) = rows(&q, "q")?;
        let qdv = match &qd {
            Some(a) => rows(a, "qd")?.0.into_owned(),
            None => vec![0.0; 3],
        };
        if !single || qdv.len() != 3 {
            return Err(value_error(
                "dynamics_terms takes one state: q and qd of shape (3,)",
            ));
        }
        let r = &self.robot;
        let state = general::forward(r, &vec3(&qv, 0), &mut Workspace::default()).or_raise()?;
        let motion = state.motion(r, &vec3(&qdv, 0)).or_raise()?;
        let t = dynamics::general::terms(r, &motion).or_raise()?;
        let d = PyDict::new(py);
        let m3 = |m: &gantry_tau::math::Mat3| Array2::from_shape_fn((3, 3), |(i, j)| m[(i, j)]);
        let v3 = |v: &Vec3| Array1::from_iter(v.iter().copied());
        d.set_item("M", m3(&t.mass_matrix).into_pyarray(py))?;
        d.set_item("h", v3(&t.h).into_pyarray(py))?;
        d.set_item("Q_g", v3(&t.gravity).into_pyarray(py))?;
        d.set_item("position", v3(&state.pose().position).into_pyarray(py))?;
        d.set_item(
            "rotation",
            m3(state.pose().rotation.matrix()).into_pyarray(py),
        )?;
        Ok(d)
    }

    /// The robot as a MuJoCo model (MJCF text, `docs/export.md`), assembled at cart positions
    /// `q` (default: mid-stroke); `point_radius` (m) sets the inertia 2/5 m r² of the point
    /// masses; `impedance` the `solimp` of the loop closures (at most 0.9999).
    #[pyo3(signature = (q = None, point_radius = None, impedance = None))]
    fn to_mjcf(
        &self,
        q: Option<[f64; 3]>,
        point_radius: Option<f64>,
        impedance: Option<f64>,
    ) -> PyResult<String> {
        let r = &self.robot;
        let s = r.strokes();
        let q = q.map_or_else(
            || Vec3::from_fn(|i, _| 0.5 * (s[i][0] + s[i][1])),
            Vec3::from,
        );
        let state = general::forward(r, &q, &mut Workspace::default()).or_raise()?;
        let d = MjcfOptions::default();
        let options = MjcfOptions {
            point_radius: point_radius.unwrap_or(d.point_radius),
            impedance: impedance.unwrap_or(d.impedance),
            ..d
        };
        mjcf(r, &state, &options).or_raise()
    }

    /// The robot's open tree as URDF and its loop closures as JSON text (`docs/export.md`),
    /// assembled at cart positions `q` (default: mid-stroke; all joint angles are 0 there):
    /// `(urdf, closures_json)`.
    #[pyo3(signature = (q = None, point_radius = None))]
    fn to_urdf(
        &self,
        q: Option<[f64; 3]>,
        point_radius: Option<f64>,
    ) -> PyResult<(String, String)> {
        let r = &self.robot;
        let s = r.strokes();
        let q = q.map_or_else(
            || Vec3::from_fn(|i, _| 0.5 * (s[i][0] + s[i][1])),
            Vec3::from,
        );
        let state = general::forward(r, &q, &mut Workspace::default()).or_raise()?;
        let radius = point_radius.unwrap_or(MjcfOptions::default().point_radius);
        let u = gantry_tau::export::urdf(r, &state, radius).or_raise()?;
        Ok((u.urdf, u.closures))
    }
}

impl PyRobot {
    /// Inverse (`forward = false`) or forward dynamics over rows.
    fn dynamics<'py>(
        &self,
        py: Python<'py>,
        inputs: [Rows<'py>; 3],
        model: &str,
        strict: bool,
        forward: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        let m = self.model(model)?;
        let names = if forward {
            ["q", "qd", "tau"]
        } else {
            ["q", "qd", "qdd"]
        };
        let a = rows(&inputs[0], names[0])?;
        let b = rows(&inputs[1], names[1])?;
        let c = rows(&inputs[2], names[2])?;
        let n = same_rows(&[a.1, b.1, c.1], "dynamics")?;
        if a.2 != b.2 || a.2 != c.2 {
            return Err(value_error(
                "dynamics: give all inputs as (3,) or all as (N, 3)",
            ));
        }
        let single = a.2;
        let (x, y, z): (&[f64], &[f64], &[f64]) = (&a.0, &b.0, &c.0);
        let result = py.detach(|| {
            evaluate(
                n,
                || (),
                |_, k| {
                    let (q, qd, w) = (vec3(x, k), vec3(y, k), vec3(z, k));
                    if forward {
                        m.forward_dynamics(&q, &qd, &w)
                    } else {
                        m.inverse_dynamics(&q, &qd, &w)
                    }
                    .map(|v| [v[0], v[1], v[2]])
                },
                dynamics_code,
            )
        });
        finish(py, result, n, single, &[3], strict)
    }
}
