//! numpy and pickling helpers shared by the classes.

use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use serde::{de::DeserializeOwned, Serialize};

use crate::error::satcons_err;

/// A contiguous 1-D float array as a slice copy.
pub fn vec1(name: &str, a: &PyReadonlyArray1<'_, f64>) -> PyResult<Vec<f64>> {
    a.as_slice()
        .map(|s| s.to_vec())
        .map_err(|_| satcons_err(format!("{name} must be a contiguous 1-D float64 array")))
}

/// A state vector for `m`: contiguous, of the model's dimension.
pub fn state_for(
    m: &satcons_core::model::Model,
    x: &PyReadonlyArray1<'_, f64>,
) -> PyResult<Vec<f64>> {
    use satcons_core::ode::OdeSystem;
    let x = vec1("x", x)?;
    if x.len() != m.dim() {
        return Err(
            crate::error::PyCoreError(satcons_core::Error::LengthMismatch {
                what: "x",
                got: x.len(),
                expected: m.dim(),
            })
            .into(),
        );
    }
    Ok(x)
}

/// A C-contiguous 2-D float array as `(rows, cols, data)`.
pub fn vec2(name: &str, a: &PyReadonlyArray2<'_, f64>) -> PyResult<(usize, usize, Vec<f64>)> {
    let shape = a.shape();
    let data = a
        .as_slice()
        .map_err(|_| satcons_err(format!("{name} must be a C-contiguous 2-D float64 array")))?;
    Ok((shape[0], shape[1], data.to_vec()))
}

/// A flat vector as a `(rows, cols)` numpy array, without copying.
pub fn array2<'py>(
    py: Python<'py>,
    v: Vec<f64>,
    rows: usize,
    cols: usize,
) -> PyResult<Bound<'py, PyAny>> {
    Ok(PyArray1::from_vec(py, v).reshape([rows, cols])?.into_any())
}

/// What `__reduce__` returns for the JSON-pickled classes.
pub type Reduce<'py> = (Bound<'py, PyAny>, (String, String));

/// `__reduce__` for a class whose core value serialises: rebuilt by
/// `_satcons._unpickle(kind, json)`.
pub fn reduce_json<'py, T: Serialize>(
    py: Python<'py>,
    kind: &str,
    value: &T,
) -> PyResult<Reduce<'py>> {
    let f = py.import("satcons._satcons")?.getattr("_unpickle")?;
    Ok((f, (kind.to_string(), to_json(value)?)))
}

/// JSON for `__reduce__`.
pub fn to_json<T: Serialize>(v: &T) -> PyResult<String> {
    serde_json::to_string(v).map_err(|e| satcons_err(format!("cannot serialise: {e}")))
}

/// Back from [`to_json`].
pub fn from_json<T: DeserializeOwned>(s: &str) -> PyResult<T> {
    serde_json::from_str(s).map_err(|e| satcons_err(format!("cannot deserialise: {e}")))
}
