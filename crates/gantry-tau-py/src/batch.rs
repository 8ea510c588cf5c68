//! Row-wise evaluation of `(N, 3)` inputs: outputs and a status code per row, in parallel for
//! large batches, without the GIL.

use std::borrow::Cow;

use numpy::ndarray::{ArrayD, IxDyn};
use numpy::{
    AllowTypeChange, IntoPyArray, PyArrayDescrMethods, PyArrayLikeDyn, PyUntypedArray,
    PyUntypedArrayMethods,
};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use rayon::prelude::*;

use crate::errors::{ToPy, value_error};

/// An array-like argument of shape `(3,)` or `(N, 3)`, converted to float64. A complex array
/// is refused with `TypeError`: numpy's conversion would drop the imaginary part with only a
/// `ComplexWarning`.
pub struct Rows<'py>(PyArrayLikeDyn<'py, f64, AllowTypeChange>);

impl<'a, 'py> FromPyObject<'a, 'py> for Rows<'py> {
    type Error = PyErr;

    fn extract(ob: Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
        if let Ok(array) = ob.cast::<PyUntypedArray>()
            && array.dtype().kind() == b'c'
        {
            return Err(PyTypeError::new_err(
                "complex values are not accepted: give real numbers (float64)",
            ));
        }
        Ok(Self(
            <PyArrayLikeDyn<'py, f64, AllowTypeChange> as FromPyObject>::extract(ob)?,
        ))
    }
}

impl<'py> std::ops::Deref for Rows<'py> {
    type Target = PyArrayLikeDyn<'py, f64, AllowTypeChange>;

    fn deref(&self) -> &Self::Target {
        &self.0
    }
}

/// Rows of at least this count are split over the threads of rayon's pool.
const PARALLEL_ROWS: usize = 8192;
/// Rows per parallel task.
const CHUNK: usize = 2048;

/// The data of `a` as a flat row-major slice of `n × 3` values, with `n` and whether `a` was
/// a single row (shape `(3,)`).
pub fn rows<'a>(a: &'a Rows<'_>, what: &str) -> PyResult<(Cow<'a, [f64]>, usize, bool)> {
    let shape = a.shape().to_vec();
    let (n, single) = match shape.as_slice() {
        [3] => (1, true),
        [n, 3] => (*n, false),
        _ => {
            return Err(value_error(format!(
                "`{what}` must have shape (3,) or (N, 3), got {shape:?}"
            )));
        }
    };
    let view = a.as_array();
    let data = match view.to_slice() {
        Some(s) => Cow::Borrowed(s),
        None => Cow::Owned(view.iter().copied().collect()),
    };
    Ok((data, n, single))
}

/// The shape of every input must agree.
pub fn same_rows(n: &[usize], what: &str) -> PyResult<usize> {
    if n.windows(2).all(|w| w[0] == w[1]) {
        Ok(n[0])
    } else {
        Err(value_error(format!(
            "{what}: the inputs have different row counts {n:?}"
        )))
    }
}

/// `f(ctx, row)` for every row: the `O` outputs of each row (NaN where it failed), its status
/// code (0 = ok) and the first failure with its row.
pub fn evaluate<const O: usize, C, E, F, K, M>(
    n: usize,
    make: M,
    f: F,
    code: K,
) -> (Vec<f64>, Vec<u8>, Option<(usize, E)>)
where
    M: Fn() -> C + Sync,
    F: Fn(&mut C, usize) -> Result<[f64; O], E> + Sync,
    K: Fn(&E) -> u8 + Sync,
    E: Send,
{
    // Zeroed (calloc: pages mapped on first write); failed rows are set to NaN below.
    let mut out = vec![0.0; n * O];
    let mut status = vec![0u8; n];
    let chunk = |start: usize, out: &mut [f64], status: &mut [u8]| {
        let mut ctx = make();
        let mut first = None;
        for (j, s) in status.iter_mut().enumerate() {
            match f(&mut ctx, start + j) {
                Ok(v) => out[j * O..(j + 1) * O].copy_from_slice(&v),
                Err(e) => {
                    out[j * O..(j + 1) * O].fill(f64::NAN);
                    *s = code(&e).max(1);
                    if first.is_none() {
                        first = Some((start + j, e));
                    }
                }
            }
        }
        first
    };
    let first = if n >= PARALLEL_ROWS {
        out.par_chunks_mut(CHUNK * O)
            .zip(status.par_chunks_mut(CHUNK))
            .enumerate()
            .filter_map(|(c, (o, s))| chunk(c * CHUNK, o, s))
            .min_by_key(|(row, _)| *row)
    } else {
        chunk(0, &mut out, &mut status)
    };
    (out, status, first)
}

/// The Python result of a batch: for a single row (input shape `(3,)`) the value of shape
/// `tail` (raising on failure); for `N` rows `(values of shape (N, *tail), status (N,))`,
/// raising at the first failed row only when `strict`.
pub fn finish<'py, E: ToPy>(
    py: Python<'py>,
    (out, status, first): (Vec<f64>, Vec<u8>, Option<(usize, E)>),
    n: usize,
    single: bool,
    tail: &[usize],
    strict: bool,
) -> PyResult<Bound<'py, PyAny>> {
    if let Some((row, e)) = first
        && (single || strict)
    {
        return Err(e.to_py(if single { None } else { Some(row) }));
    }
    let mut shape = if single { vec![] } else { vec![n] };
    shape.extend_from_slice(tail);
    let values = ArrayD::from_shape_vec(IxDyn(&shape), out)
        .map_err(|e| value_error(e.to_string()))?
        .into_pyarray(py)
        .into_any();
    if single {
        return Ok(values);
    }
    let status = status.into_pyarray(py).into_any();
    Ok((values, status).into_pyobject(py)?.into_any())
}
