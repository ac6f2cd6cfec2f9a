//! Python bindings for satcons: conversions and error mapping only; every
//! number is computed in `satcons-core`.

#![forbid(unsafe_code)]

mod convergence;
mod convert;
mod error;
mod generator;
mod graph;
mod interrupt;
mod model;
mod options;
mod radial;
mod run;
mod saturation;
mod schedule;
mod vector;

use pyo3::prelude::*;

/// Rebuilds a pickled object from its kind and JSON.
#[pyfunction]
fn _unpickle(
    py: Python<'_>,
    kind: &Bound<'_, PyAny>,
    json: &Bound<'_, PyAny>,
) -> PyResult<Py<PyAny>> {
    let text = |name: &str, v: &Bound<'_, PyAny>| -> PyResult<String> {
        v.extract::<String>().map_err(|_| {
            error::satcons_err(format!(
                "{name} must be a str, got {}",
                convert::type_name(v)
            ))
        })
    };
    let (kind, json) = (text("kind", kind)?, text("json", json)?);
    let json = json.as_str();
    Ok(match kind.as_str() {
        "Graph" => Py::new(py, graph::PyGraph::from_json(json)?)?.into_any(),
        "Schedule" => Py::new(py, schedule::PySchedule::from_json(json)?)?.into_any(),
        "Segment" => Py::new(py, schedule::PySegment::from_json(json)?)?.into_any(),
        "Saturation" | "AsymmetricSaturation" | "SmoothSaturation" | "Identity" => {
            saturation::saturation_from_json(py, json)?
        }
        "SingleIntegrator" | "DoubleIntegrator" => model::model_from_json(py, json)?,
        "RadialSaturation" => Py::new(py, radial::PyRadialSaturation::from_json(json)?)?.into_any(),
        other => return Err(error::satcons_err(format!("cannot unpickle a '{other}'"))),
    })
}

/// Sets the memory budget, ``nbytes``, that every allocation sized by input is
/// checked against; ``None`` restores the default (half of the memory
/// available: free memory, the cgroup limit and ``ulimit -v``, whichever is
/// smallest).
#[pyfunction]
#[pyo3(signature = (nbytes))]
fn set_memory_budget(nbytes: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
    let bytes = match nbytes {
        None => None,
        Some(v) => Some(convert::count("nbytes", v)?),
    };
    if bytes == Some(0) {
        return Err(error::satcons_err("nbytes must be at least 1"));
    }
    satcons_core::limits::set_budget(bytes);
    Ok(())
}

/// The memory budget in bytes in force now.
#[pyfunction]
fn memory_budget() -> usize {
    satcons_core::limits::budget()
}

/// Loads numpy's C API (and the container type of arrays made from Rust
/// vectors) while the module is imported. The numpy crate loads it on the
/// first array otherwise, by importing numpy's C module, and panics when
/// that import fails, as it does when a Ctrl-C is pending at that moment (a
/// long call returning the process's first array).
fn load_numpy(py: Python<'_>) -> PyResult<()> {
    py.check_signals()?;
    py.import("numpy")?;
    let _ = numpy::PyArray1::from_vec(py, vec![0.0_f64]);
    Ok(())
}

/// The compiled core of satcons.
#[pymodule]
mod _satcons {
    use pyo3::prelude::*;

    #[pymodule_init]
    fn init(m: &Bound<'_, PyModule>) -> PyResult<()> {
        super::load_numpy(m.py())
    }

    #[pymodule_export]
    use super::{_unpickle, memory_budget, set_memory_budget};
    #[pymodule_export]
    use crate::convergence::{_convergence, _convergence_study};
    #[pymodule_export]
    use crate::error::{
        GraphError, OptionError, SatconsError, SaturationError, ScenarioError, StateError,
    };
    #[pymodule_export]
    use crate::generator::{_generate, _generator_families};
    #[pymodule_export]
    use crate::graph::{_with_seed, PyGraph};
    #[pymodule_export]
    use crate::model::{PyDouble, PySingle};
    #[pymodule_export]
    use crate::options::{_check_options, default_options};
    #[pymodule_export]
    use crate::radial::PyRadialSaturation;
    #[pymodule_export]
    use crate::run::{
        _decision_value, _dense_from_parts, _judge, _load_scenario, _predict, _simulate, _spread,
        _sweep, _validate_scenario, PyDense,
    };
    #[pymodule_export]
    use crate::saturation::{PyAsymmetricSaturation, PyIdentity, PySaturation, PySmoothSaturation};
    #[pymodule_export]
    use crate::schedule::{PyConst, PySchedule, PySegment, PySine};
    #[pymodule_export]
    use crate::vector::_decision_values;
}
