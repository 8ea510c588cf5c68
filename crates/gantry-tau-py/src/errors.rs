//! The library's typed errors as Python exceptions: one class per error family, each instance
//! with `kind` (the variant's name, the innermost one for wrapped errors, e.g. `OutOfStroke`),
//! `message` (the library's text) and `row` (the 0-based input row, or `None`).

use pyo3::prelude::*;

use gantry_tau::calibration::{CalibrationError, CampaignError, DataError};
use gantry_tau::dynamics::DynamicsError;
use gantry_tau::simulation::SimulationError;
use gantry_tau::{KinematicsError, ModelError};

/// The exception classes under their Python names (`gantry_tau.CalibrationError`, …), in a
/// module of their own so that they do not clash with the library's error types of the same
/// name: `create_exception!` takes the Rust name as the class name.
pub mod exc {
    use pyo3::create_exception;
    use pyo3::exceptions::PyException;

    create_exception!(
        gantry_tau,
        GantryTauError,
        PyException,
        "Base class of every gantry-tau error; `kind`, `message`, `row` attributes."
    );
    create_exception!(
        gantry_tau,
        RobotError,
        GantryTauError,
        "An invalid robot file or parameter (ModelError)."
    );
    create_exception!(
        gantry_tau,
        KinematicsError,
        GantryTauError,
        "A kinematic computation without (unique, finite) answer."
    );
    create_exception!(
        gantry_tau,
        DynamicsError,
        GantryTauError,
        "A dynamics computation without answer."
    );
    create_exception!(
        gantry_tau,
        CalibrationError,
        GantryTauError,
        "A calibration that could not be run."
    );
    create_exception!(
        gantry_tau,
        CampaignError,
        GantryTauError,
        "A campaign that could not be generated."
    );
    create_exception!(
        gantry_tau,
        DataError,
        GantryTauError,
        "Invalid measurement data."
    );
    create_exception!(
        gantry_tau,
        SimulationError,
        GantryTauError,
        "A simulation that could not be run or diverged."
    );
}
use exc::{
    CalibrationError as PyCalibrationError, CampaignError as PyCampaignError,
    DataError as PyDataError, DynamicsError as PyDynamicsError, GantryTauError,
    KinematicsError as PyKinematicsError, RobotError, SimulationError as PySimulationError,
};

/// The variant names of a `Debug` text, outermost first: `Kinematics(OutOfStroke { .. })` gives
/// `["Kinematics", "OutOfStroke"]`.
fn variants(debug: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = debug;
    loop {
        let name: String = rest
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect();
        if name.is_empty() {
            break;
        }
        rest = &rest[name.len()..];
        out.push(name);
        match rest.strip_prefix('(') {
            Some(inner) => rest = inner,
            None => break,
        }
    }
    out
}

/// The exception of class `T` with `kind`, `message` and `row` set.
pub(crate) fn raise<T: pyo3::PyTypeInfo>(kind: &str, message: String, row: Option<usize>) -> PyErr {
    let text = match row {
        Some(r) => format!("row {r}: {message}"),
        None => message.clone(),
    };
    Python::attach(|py| {
        let err = PyErr::new::<T, _>(text);
        let value = err.value(py);
        let _ = value.setattr("kind", kind);
        let _ = value.setattr("message", message);
        let _ = value.setattr("row", row);
        err
    })
}

/// A library error as a Python exception.
pub trait ToPy: std::fmt::Debug + std::fmt::Display {
    /// The exception, for input row `row` if given.
    fn to_py(&self, row: Option<usize>) -> PyErr;
    /// The innermost variant name.
    fn kind(&self) -> String {
        variants(&format!("{self:?}")).pop().unwrap_or_default()
    }
}

impl ToPy for ModelError {
    fn to_py(&self, row: Option<usize>) -> PyErr {
        raise::<RobotError>(&self.kind(), self.to_string(), row)
    }
}
impl ToPy for KinematicsError {
    fn to_py(&self, row: Option<usize>) -> PyErr {
        raise::<PyKinematicsError>(&self.kind(), self.to_string(), row)
    }
}
impl ToPy for DynamicsError {
    fn to_py(&self, row: Option<usize>) -> PyErr {
        match self {
            DynamicsError::Kinematics(k) => k.to_py(row),
            _ => raise::<PyDynamicsError>(&self.kind(), self.to_string(), row),
        }
    }
}
impl ToPy for CalibrationError {
    fn to_py(&self, row: Option<usize>) -> PyErr {
        raise::<PyCalibrationError>(&self.kind(), self.to_string(), row)
    }
}
impl ToPy for CampaignError {
    fn to_py(&self, row: Option<usize>) -> PyErr {
        raise::<PyCampaignError>(&self.kind(), self.to_string(), row)
    }
}
impl ToPy for DataError {
    fn to_py(&self, row: Option<usize>) -> PyErr {
        raise::<PyDataError>(&self.kind(), self.to_string(), row)
    }
}
impl ToPy for SimulationError {
    fn to_py(&self, row: Option<usize>) -> PyErr {
        raise::<PySimulationError>(&self.kind(), self.to_string(), row)
    }
}

/// `?` on a library result inside a binding.
pub trait OrRaise<T> {
    /// The value, or the error as a Python exception.
    fn or_raise(self) -> PyResult<T>;
}
impl<T, E: ToPy> OrRaise<T> for Result<T, E> {
    fn or_raise(self) -> PyResult<T> {
        self.map_err(|e| e.to_py(None))
    }
}

/// A `ValueError` for misuse of the bindings themselves (a wrong shape, an unknown name).
pub fn value_error(message: impl Into<String>) -> PyErr {
    pyo3::exceptions::PyValueError::new_err(message.into())
}

/// Status codes of the batch functions, one per row: 0 = ok, else the error's variant.
pub const STATUS: [&str; 14] = [
    "ok",
    "NonFinite",
    "Unreachable",
    "NoAssembly",
    "OutOfStroke",
    "SerialSingularity",
    "ParallelSingularity",
    "OtherBranch",
    "InconsistentState",
    "NotConverged",
    "SingularMassMatrix",
    "NotParallel",
    "DynamicsNonFinite",
    "Other",
];

/// The status code of a kinematic failure.
pub fn kinematics_code(e: &KinematicsError) -> u8 {
    let kind = e.kind();
    STATUS[1..10]
        .iter()
        .position(|s| *s == kind)
        .map_or(13, |i| i as u8 + 1)
}

/// The status code of a dynamics failure.
pub fn dynamics_code(e: &DynamicsError) -> u8 {
    match e {
        DynamicsError::Kinematics(k) => kinematics_code(k),
        DynamicsError::SingularMassMatrix { .. } => 10,
        DynamicsError::NotParallel => 11,
        DynamicsError::NonFinite { .. } => 12,
        _ => 13,
    }
}

/// Registers the exception classes in the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("GantryTauError", py.get_type::<GantryTauError>())?;
    m.add("RobotError", py.get_type::<RobotError>())?;
    m.add("KinematicsError", py.get_type::<PyKinematicsError>())?;
    m.add("DynamicsError", py.get_type::<PyDynamicsError>())?;
    m.add("CalibrationError", py.get_type::<PyCalibrationError>())?;
    m.add("CampaignError", py.get_type::<PyCampaignError>())?;
    m.add("DataError", py.get_type::<PyDataError>())?;
    m.add("SimulationError", py.get_type::<PySimulationError>())?;
    m.add("STATUS", STATUS.to_vec())?;
    Ok(())
}
