//! Python bindings of gantry-tau: the module `gantry_tau._native`, re-exported by the Python
//! package `gantry_tau` (`python/gantry_tau/__init__.py`, stubs in `__init__.pyi`).

mod batch;
mod calib;
mod commands;
mod convert;
mod errors;
mod identify;
mod instruments;
mod plan;
mod robot;
mod sim;

use pyo3::prelude::*;

/// The native module.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    errors::register(m)?;
    m.add_class::<robot::PyRobot>()?;
    calib::register(m)?;
    commands::register(m)?;
    instruments::register(m)?;
    sim::register(m)?;
    identify::register(m)?;
    plan::register(m)?;
    Ok(())
}
