//! Argument conversion shared by the bindings: numpy arrays (or anything numpy can turn into
//! one) to owned or borrowed float data with checked shapes.

use numpy::{AllowTypeChange, PyArrayLikeDyn, PyReadonlyArray1, PyUntypedArrayMethods};
use pyo3::prelude::*;

use crate::errors::ShapeError;

/// A float array converted from any array-like, C-contiguous, with its shape.
pub struct FloatArray {
    pub data: Vec<f64>,
    pub shape: Vec<usize>,
}

/// Converts `obj` to float64 and checks its number of dimensions is in `ndims`.
pub fn float_array(obj: &Bound<'_, PyAny>, what: &str, ndims: &[usize]) -> PyResult<FloatArray> {
    let arr: PyArrayLikeDyn<'_, f64, AllowTypeChange> = obj.extract().map_err(|e| {
        ShapeError::new_err(format!(
            "{what}: expected an array of floats with {} dimension(s), got {} ({e})",
            join(ndims),
            type_name(obj)
        ))
    })?;
    let shape = arr.shape().to_vec();
    if !ndims.contains(&shape.len()) {
        return Err(ShapeError::new_err(format!(
            "{what}: expected an array with {} dimension(s), got shape {shape:?}",
            join(ndims)
        )));
    }
    let data = match arr.as_slice() {
        Ok(s) => s.to_vec(),
        Err(_) => arr.as_array().iter().copied().collect(),
    };
    Ok(FloatArray { data, shape })
}

/// A 1-D sequence of integer labels: an int64 array, or any sequence of Python integers.
pub fn labels(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<i64>> {
    if let Ok(arr) = obj.extract::<PyReadonlyArray1<'_, i64>>() {
        return Ok(match arr.as_slice() {
            Ok(s) => s.to_vec(),
            Err(_) => arr.as_array().iter().copied().collect(),
        });
    }
    obj.extract::<Vec<i64>>().map_err(|_| {
        ShapeError::new_err(format!(
            "{what}: expected a 1-D sequence of integer labels, got {}",
            type_name(obj)
        ))
    })
}

/// A fixed-length float vector, e.g. one sample or one configuration.
pub fn float_vector(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<f64>> {
    if let Ok(v) = obj.extract::<f64>() {
        return Ok(vec![v]);
    }
    Ok(float_array(obj, what, &[1])?.data)
}

fn join(ndims: &[usize]) -> String {
    ndims
        .iter()
        .map(|d| d.to_string())
        .collect::<Vec<_>>()
        .join(" or ")
}

/// The Python type name of `obj`, for messages.
pub fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "an unknown type".into())
}
