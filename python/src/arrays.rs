//! numpy arrays in and out. An argument of points must be a float64,
//! C-contiguous array of shape `(n, 2)` or `(n, 3)`, metres, with at least
//! one row and every value finite; anything else is a `ValueError` naming
//! the argument and what is wrong. Nothing is converted: a float32 or
//! integer array, a list or a strided view is refused with the call that
//! makes it one (`np.ascontiguousarray(x, dtype=np.float64)`), so no copy
//! or rounding happens unseen.

use numpy::ndarray::Array2;
use numpy::{
    IntoPyArray, PyArray2, PyArrayDescrMethods, PyArrayMethods, PyReadonlyArray2, PyUntypedArray,
    PyUntypedArrayMethods,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use rayon::prelude::*;

/// A checked points argument, borrowed from numpy (no copy).
pub struct Points<'py> {
    array: PyReadonlyArray2<'py, f64>,
    /// Coordinates a point has: 2 or 3.
    pub dims: usize,
}

impl Points<'_> {
    /// The coordinates, row after row.
    pub fn flat(&self) -> PyResult<&[f64]> {
        self.array
            .as_slice()
            .map_err(|e| PyValueError::new_err(e.to_string()))
    }

    /// Rows.
    pub fn len(&self) -> usize {
        self.array.shape()[0]
    }
}

/// How to make `name` what is expected.
fn fix(name: &str) -> String {
    format!("np.ascontiguousarray({name}, dtype=np.float64)")
}

/// Checks argument `name`: shape `(n, dims)` (`dims` 2 or 3 when `None`).
pub fn points<'py>(
    name: &str,
    value: &Bound<'py, PyAny>,
    dims: Option<usize>,
) -> PyResult<Points<'py>> {
    let wanted = match dims {
        Some(d) => format!("(n, {d})"),
        None => "(n, 2) or (n, 3)".to_owned(),
    };
    let Ok(untyped) = value.cast::<PyUntypedArray>() else {
        let kind = value.get_type().name()?;
        return Err(PyValueError::new_err(format!(
            "{name}: a {kind}, not a numpy array; expected a float64 array of shape {wanted} \
             in metres ({})",
            fix(name)
        )));
    };
    let shape = untyped.shape().to_vec();
    if shape.len() != 2 {
        return Err(PyValueError::new_err(format!(
            "{name}: a {}-D array of shape {shape:?}; expected shape {wanted}",
            shape.len()
        )));
    }
    let columns = shape[1];
    let dims_ok = match dims {
        Some(d) => columns == d,
        None => columns == 2 || columns == 3,
    };
    if !dims_ok {
        return Err(PyValueError::new_err(format!(
            "{name}: shape ({}, {columns}); expected {wanted}",
            shape[0]
        )));
    }
    let dtype = untyped.dtype();
    if !dtype.is_equiv_to(&numpy::dtype::<f64>(value.py())) {
        return Err(PyValueError::new_err(format!(
            "{name}: dtype {}; expected float64 (refused, not converted: {})",
            dtype.str()?,
            fix(name)
        )));
    }
    if !untyped.is_c_contiguous() {
        return Err(PyValueError::new_err(format!(
            "{name}: not C-contiguous (a strided view or a transposed array); {}",
            fix(name)
        )));
    }
    if shape[0] == 0 {
        return Err(PyValueError::new_err(format!(
            "{name}: no rows; expected shape {wanted} with n ≥ 1"
        )));
    }
    let array = value.cast::<PyArray2<f64>>()?.readonly();
    let flat = array
        .as_slice()
        .map_err(|e| PyValueError::new_err(format!("{name}: {e}")))?;
    // In parallel: a million points are checked in well under a millisecond.
    const CHUNK: usize = 1 << 16;
    let first_bad = value.py().detach(|| {
        flat.par_chunks(CHUNK)
            .enumerate()
            .filter_map(|(k, chunk)| {
                let at = chunk.iter().position(|v| !v.is_finite())?;
                Some(k * CHUNK + at)
            })
            .min()
    });
    if let Some(at) = first_bad {
        let row = at / columns;
        return Err(PyValueError::new_err(format!(
            "{name}: row {row} is not finite ({:?})",
            &flat[row * columns..(row + 1) * columns]
        )));
    }
    Ok(Points {
        array,
        dims: columns,
    })
}

/// `flat` (row after row, `columns` a row) as a new float64 array `(n, columns)`.
pub fn array2(
    py: Python<'_>,
    flat: Vec<f64>,
    columns: usize,
) -> PyResult<Bound<'_, PyArray2<f64>>> {
    let rows = flat.len().checked_div(columns).unwrap_or(0);
    let array = Array2::from_shape_vec((rows, columns), flat)
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    Ok(array.into_pyarray(py))
}
