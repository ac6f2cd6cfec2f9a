//! Solver options from Python keyword arguments, and back: one dict of
//! `name: value` read by the core's [`Options::from_settings`], so the
//! names, types, defaults and checks are the core's alone.

use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyList, PyString, PyTuple};
use satcons_core::ode::{Options, Setting};

use crate::convert::{is_bool, short, type_name};
use crate::error::{OptionError, PyCoreError};

/// Longest list setting (per-component tolerances) read from Python.
const MAX_LIST: usize = 1 << 24;

/// A Python value as a setting, strictly: a bool stays a bool, an integer
/// an integer, a float a float (numpy scalars alike); a list, tuple or 1-D
/// array of reals a list. `None` for anything else.
fn setting(v: &Bound<'_, PyAny>) -> Option<Setting> {
    let ty = type_name(v);
    if is_bool(v) {
        return v.is_truthy().ok().map(Setting::Bool);
    }
    if v.is_instance_of::<PyString>() {
        return v.extract::<String>().ok().map(Setting::Str);
    }
    if ty.contains("complex") {
        return None;
    }
    if v.is_instance_of::<PyFloat>() || ty.starts_with("float") {
        return v.extract::<f64>().ok().map(Setting::Float);
    }
    let listlike = v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() || ty == "ndarray";
    if listlike {
        if ty == "ndarray" && v.getattr("ndim").ok()?.extract::<usize>().ok()? != 1 {
            return None;
        }
        if v.len().ok()? > MAX_LIST {
            return None;
        }
        let items: Vec<f64> = v
            .try_iter()
            .ok()?
            .map(|x| {
                x.ok().and_then(|x| match setting(&x)? {
                    Setting::Float(f) => Some(f),
                    Setting::Int(i) => Some(i as f64),
                    _ => None,
                })
            })
            .collect::<Option<_>>()?;
        return Some(Setting::List(items));
    }
    if v.hasattr("__index__").ok()? {
        let i = v.call_method0("__index__").ok()?;
        return i.extract::<i64>().ok().map(Setting::Int);
    }
    None
}

/// The options in `kwargs` (entries that are `None` take their defaults),
/// checked against a model of `dim` components.
///
/// # Errors
/// `OptionError` listing every unknown name, wrong type and bad value.
pub fn options_arg(kwargs: Option<&Bound<'_, PyDict>>, dim: usize) -> PyResult<Options> {
    let mut settings = Vec::new();
    let mut problems = Vec::new();
    for (k, v) in kwargs.into_iter().flat_map(|d| d.iter()) {
        let name: String = k.extract().map_err(|_| {
            OptionError::new_err(format!("option names must be strings, got {}", short(&k)))
        })?;
        if v.is_none() {
            continue;
        }
        match setting(&v) {
            Some(s) => settings.push((name, s)),
            None if v.is_instance_of::<pyo3::types::PyInt>() => problems.push(format!(
                "{name}: the integer {} is beyond the signed 64-bit range",
                short(&v)
            )),
            None => problems.push(format!(
                "{name}: expected a number, True/False or a list of numbers, not {} ({})",
                type_name(&v),
                short(&v)
            )),
        }
    }
    match Options::from_settings(settings) {
        Ok(o) if problems.is_empty() => {
            o.validate(dim, f64::NEG_INFINITY, f64::INFINITY)
                .map_err(PyCoreError::from)?;
            Ok(o)
        }
        Ok(_) => Err(OptionError::new_err(problems.join("; "))),
        Err(more) => {
            problems.extend(more.into_iter().map(|p| format!("{}: {p}", p.name)));
            Err(OptionError::new_err(problems.join("; ")))
        }
    }
}

/// `options` as a dict of every setting (`None` where unset).
pub fn options_to_py<'py>(py: Python<'py>, options: &Options) -> PyResult<Bound<'py, PyDict>> {
    let json = serde_json::to_value(options)
        .map_err(|e| OptionError::new_err(format!("cannot list the options: {e}")))?;
    let out = PyDict::new(py);
    for (k, v) in json.as_object().into_iter().flatten() {
        let value: Bound<'py, PyAny> = match v {
            serde_json::Value::Null => py.None().into_bound(py),
            serde_json::Value::Bool(b) => PyBool::new(py, *b).to_owned().into_any(),
            serde_json::Value::Number(n) => match (n.as_u64(), n.as_i64(), n.as_f64()) {
                (Some(u), _, _) => u.into_pyobject(py)?.into_any(),
                (None, Some(i), _) => i.into_pyobject(py)?.into_any(),
                (None, None, f) => f.unwrap_or(f64::NAN).into_pyobject(py)?.into_any(),
            },
            serde_json::Value::Array(xs) => {
                PyList::new(py, xs.iter().map(|x| x.as_f64().unwrap_or(f64::NAN)))?.into_any()
            }
            serde_json::Value::String(s) => s.into_pyobject(py)?.into_any(),
            other => other.to_string().into_pyobject(py)?.into_any(),
        };
        out.set_item(k, value)?;
    }
    Ok(out)
}

/// Every solver option with its default: ``{name: value}`` (``None``: unset).
#[pyfunction]
pub fn default_options(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    options_to_py(py, &Options::default())
}

/// ``options`` checked for a model of ``dim`` components, as the full dict.
#[pyfunction]
#[pyo3(signature = (options, dim))]
pub fn _check_options<'py>(
    py: Python<'py>,
    options: Option<Bound<'py, PyDict>>,
    dim: usize,
) -> PyResult<Bound<'py, PyDict>> {
    options_to_py(py, &options_arg(options.as_ref(), dim)?)
}
