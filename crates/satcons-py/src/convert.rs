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

/// A state argument `name` for `m` from any array of real numbers, with
/// the shape it came in: flat `(dim,)`, or for agents in `R^d` also
/// `(n, d)` (agent-major). Anything else is a `StateError` naming `name`
/// and the shapes it takes (for scalar agents, a vector of the wrong length
/// is the core's length mismatch). The one reading of a state in the
/// bindings.
pub fn state(
    name: &'static str,
    m: &satcons_core::model::Model,
    x: &Bound<'_, PyAny>,
) -> PyResult<(Vec<f64>, Vec<usize>)> {
    use satcons_core::ode::OdeSystem;
    let (n, d, dim) = (m.n(), m.agent_dim(), m.dim());
    let want = if d > 1 {
        format!("({n}, {d}) (agents in R^{d}) or flat ({dim},) in agent-major order")
    } else {
        format!("({dim},)")
    };
    let bad = |what: String| {
        crate::error::StateError::new_err(format!("{name} {what}; expected shape {want}"))
    };
    let np = x.py().import("numpy")?;
    let a = np
        .call_method1("asarray", (x,))
        .map_err(|_| bad(format!("is not an array of numbers ({})", type_name(x))))?;
    let kind: String = a.getattr("dtype")?.getattr("kind")?.extract()?;
    if !matches!(kind.as_str(), "i" | "u" | "f") {
        let dtype = a.getattr("dtype")?.str()?.to_string();
        return Err(bad(format!("has dtype {dtype}, not real numbers")));
    }
    let shape: Vec<usize> = a.getattr("shape")?.extract()?;
    if let [got] = shape[..] {
        if d == 1 && got != dim {
            let e = satcons_core::Error::Ode(satcons_core::ode::Error::LengthMismatch {
                what: name,
                got,
                expected: dim,
            });
            return Err(crate::error::PyCoreError(e).into());
        }
    }
    if shape != [dim] && !(d > 1 && shape == [n, d]) {
        let dims: Vec<String> = shape.iter().map(|s| s.to_string()).collect();
        let comma = if dims.len() == 1 { "," } else { "" };
        return Err(bad(format!("has shape ({}{comma})", dims.join(", "))));
    }
    let flat: PyReadonlyArray1<'_, f64> = np
        .call_method1("ascontiguousarray", (a, "float64"))?
        .call_method0("ravel")?
        .extract()?;
    Ok((vec1(name, &flat)?, shape))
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

/// The Python type name of `v`, for messages. Read as UTF-8, not through
/// `str()`: `str()` runs Python's signal handlers, and a Ctrl-C raised there
/// would be printed as "Exception ignored" and lost.
pub fn type_name(v: &Bound<'_, PyAny>) -> String {
    v.get_type()
        .name()
        .and_then(|n| n.extract::<String>())
        .unwrap_or_else(|_| "?".to_string())
}

/// Python's signal handlers, run every [`Signals::EVERY`] items of a loop
/// over Python data (a list of edges, nodes, labels, levels): a Ctrl-C while
/// the bindings read a large input stops the read with its exception,
/// instead of waiting for whatever Python code runs next.
pub struct Signals(u32);

impl Signals {
    /// Items between two checks (a check is an atomic load while no signal
    /// is pending, so this only bounds the cost when one is).
    pub const EVERY: u32 = 1024;

    /// A counter whose first check comes after [`Signals::EVERY`] items.
    pub fn new() -> Self {
        Signals(0)
    }

    /// Counts one item; every [`Signals::EVERY`] items runs the handlers.
    ///
    /// # Errors
    /// The exception a handler raised (normally `KeyboardInterrupt`).
    pub fn tick(&mut self, py: Python<'_>) -> PyResult<()> {
        self.0 += 1;
        if self.0 >= Self::EVERY {
            self.0 = 0;
            py.check_signals()?;
        }
        Ok(())
    }
}

/// A non-negative integer argument (a Python or numpy integer; not a bool,
/// a float or a string), as a `SatconsError` naming `name` otherwise.
pub fn count(name: &str, v: &Bound<'_, PyAny>) -> PyResult<usize> {
    integer(name, v)?
        .try_into()
        .map_err(|_| satcons_err(format!("{name} = {v} must be a non-negative integer")))
}

/// A positive integer argument (a count that cannot be 0), as a
/// `SatconsError` naming `name` and `why` otherwise.
pub fn positive_count(name: &str, v: &Bound<'_, PyAny>, why: &str) -> PyResult<usize> {
    integer(name, v)?
        .try_into()
        .ok()
        .filter(|&k: &usize| k > 0)
        .ok_or_else(|| satcons_err(format!("{name} = {v} must be a positive integer ({why})")))
}

/// A seed: an integer in `0..2**64`.
pub fn seed(name: &str, v: &Bound<'_, PyAny>) -> PyResult<u64> {
    integer(name, v)?
        .try_into()
        .map_err(|_| satcons_err(format!("{name} = {v} must be an integer in [0, 2**64)")))
}

/// An integer of any sign that fits 128 bits.
fn integer(name: &str, v: &Bound<'_, PyAny>) -> PyResult<i128> {
    let is_int = !is_bool(v) && v.hasattr("__index__")?;
    if !is_int {
        return Err(satcons_err(format!(
            "{name} must be an integer, got {} ({v})",
            type_name(v)
        )));
    }
    let index = v.call_method0("__index__")?;
    index
        .extract::<i128>()
        .map_err(|_| satcons_err(format!("{name} = {v} is out of range")))
}

/// A Python or numpy bool (which Python counts as an integer, but no
/// argument here takes as one).
pub fn is_bool(v: &Bound<'_, PyAny>) -> bool {
    v.is_instance_of::<pyo3::types::PyBool>() || matches!(type_name(v).as_str(), "bool" | "bool_")
}

/// A strict boolean argument: `True`/`False` (or a numpy bool), nothing
/// that merely has a truth value, such as the string `'no'`.
pub fn flag(name: &str, v: &Bound<'_, PyAny>) -> PyResult<bool> {
    if is_bool(v) {
        return v.is_truthy();
    }
    Err(satcons_err(format!(
        "{name} must be True or False, got {} ({v})",
        type_name(v)
    )))
}

/// `obj`'s repr, cut to a readable length for messages.
pub fn short(obj: &Bound<'_, PyAny>) -> String {
    let r = obj
        .repr()
        .map_or_else(|_| "?".to_string(), |r| r.to_string());
    if r.chars().count() > 60 {
        format!("{}...", r.chars().take(57).collect::<String>())
    } else {
        r
    }
}

/// A real-number argument: a Python or numpy float or integer, or anything
/// else that converts to a float (a 0-d array); not a bool, a string, bytes
/// or a complex number. Otherwise a `SatconsError` naming `name`.
pub fn real(name: &str, v: &Bound<'_, PyAny>) -> PyResult<f64> {
    let ty = type_name(v);
    let refused = v.is_instance_of::<pyo3::types::PyBool>()
        || ty.starts_with("bool")
        || ty.contains("complex")
        || v.is_instance_of::<pyo3::types::PyString>()
        || v.is_instance_of::<pyo3::types::PyBytes>();
    if !refused {
        if let Ok(x) = v.extract::<f64>() {
            return Ok(x);
        }
    }
    Err(satcons_err(format!(
        "{name} must be a real number, got {ty} ({})",
        short(v)
    )))
}
