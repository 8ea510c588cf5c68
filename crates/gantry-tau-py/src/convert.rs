//! The one conversion layer between the library's request/result types and Python objects.
//!
//! - [`to_py`]: a `serde::Serialize` result (the keys and units of `docs/json.md`, the same
//!   serialisation as the CLI's `--json`) as Python objects by `pythonize`, then every list of
//!   numbers (and every list of equal-length lists of numbers) as a float64 numpy array. Lists
//!   that hold `None` (a failed pose), booleans or strings stay lists.
//! - [`from_py`]: Python arguments (dicts of keyword arguments, numpy arrays) as a
//!   `serde::Deserialize` request by `pythonize::depythonize`, after numpy arrays became lists.
//!   A complex array is refused with `TypeError` (numpy's float conversion would drop the
//!   imaginary part); a misspelt option is a `ValueError` naming it (`deny_unknown_fields`), a
//!   value of the wrong type a `TypeError` naming its path (`serde_path_to_error`).

use numpy::PyUntypedArrayMethods;
use numpy::{PyArrayDescrMethods, PyUntypedArray};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyTuple};
use serde::Serialize;
use serde::de::DeserializeOwned;

/// A result as Python objects, numeric lists as numpy arrays.
///
/// # Errors
/// `ValueError` when the value cannot be serialised (it never should).
pub fn to_py<'py, T: Serialize>(py: Python<'py>, value: &T) -> PyResult<Bound<'py, PyAny>> {
    let obj = pythonize::pythonize(py, value)
        .map_err(|e| PyValueError::new_err(format!("result not representable: {e}")))?;
    arrays(py, obj)
}

/// A request from Python objects (numpy arrays first become lists).
///
/// # Errors
/// `TypeError` for a complex array or a value of the wrong type, `ValueError` for an unknown
/// key or an invalid value (the message names the field).
pub fn from_py<T: DeserializeOwned>(obj: &Bound<'_, PyAny>) -> PyResult<T> {
    let plain = lists(obj)?;
    let mut de = pythonize::Depythonizer::from_object(&plain);
    serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let inner = e.inner().to_string();
        // The path of the value that failed (`options.prior_factor`), unless the message
        // already names it.
        let path = e.path().to_string();
        let text = if path == "." || inner.contains(&path) {
            inner.clone()
        } else {
            format!("{path}: {inner}")
        };
        if inner.contains("unknown field") || inner.contains("unknown variant") {
            PyValueError::new_err(text)
        } else {
            PyTypeError::new_err(text)
        }
    })
}

/// Whether `x` is an int or a float (not a bool).
fn is_number(x: &Bound<'_, PyAny>) -> bool {
    !x.is_instance_of::<PyBool>() && (x.is_instance_of::<PyFloat>() || x.is_instance_of::<PyInt>())
}

/// The items of `x` if it is a list or a tuple (`pythonize` makes a fixed-size array such as
/// `[f64; 3]` a tuple).
fn items<'py>(x: &Bound<'py, PyAny>) -> Option<Vec<Bound<'py, PyAny>>> {
    if let Ok(list) = x.cast::<PyList>() {
        return Some(list.iter().collect());
    }
    x.cast::<PyTuple>().ok().map(|t| t.iter().collect())
}

/// The length of `x` if it is a non-empty list (or tuple) of numbers.
fn numeric_len(x: &Bound<'_, PyAny>) -> Option<usize> {
    let list = items(x)?;
    (!list.is_empty() && list.iter().all(is_number)).then_some(list.len())
}

/// Numeric lists (1-D) and lists of equal-length numeric lists (2-D) as float64 arrays, at any
/// depth of dicts and lists (tuples as lists).
fn arrays<'py>(py: Python<'py>, obj: Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    if let Ok(dict) = obj.cast::<PyDict>() {
        let out = PyDict::new(py);
        for (k, v) in dict.iter() {
            out.set_item(k, arrays(py, v)?)?;
        }
        return Ok(out.into_any());
    }
    let Some(list) = items(&obj) else {
        return Ok(obj);
    };
    let numpy = py.import("numpy")?;
    if numeric_len(&obj).is_some() {
        return numpy.call_method1("asarray", (obj, "float64"));
    }
    let rows: Option<Vec<usize>> = list.iter().map(numeric_len).collect();
    if let Some(rows) = rows
        && !rows.is_empty()
        && rows.iter().all(|n| *n == rows[0])
    {
        return numpy.call_method1("asarray", (obj, "float64"));
    }
    let out = PyList::empty(py);
    for v in list {
        out.append(arrays(py, v)?)?;
    }
    Ok(out.into_any())
}

/// Numpy arrays (at any depth of dicts, lists and tuples) as nested lists.
fn lists<'py>(obj: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    let py = obj.py();
    if let Ok(array) = obj.cast::<PyUntypedArray>() {
        let kind = array.dtype().kind();
        if kind == b'c' {
            return Err(PyTypeError::new_err(
                "a complex array was given where real numbers are expected",
            ));
        }
        return obj.call_method0("tolist");
    }
    if let Ok(dict) = obj.cast::<PyDict>() {
        let out = PyDict::new(py);
        for (k, v) in dict.iter() {
            out.set_item(k, lists(&v)?)?;
        }
        return Ok(out.into_any());
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let out = PyList::empty(py);
        for v in obj.try_iter()? {
            out.append(lists(&v?)?)?;
        }
        return Ok(out.into_any());
    }
    Ok(obj.clone())
}
