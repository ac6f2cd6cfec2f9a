//! Agents in `R^d` behind `satcons.SingleIntegrator(graph, sat, dim=d)`.

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use satcons_core::model::vector::{VectorIntegrator, VectorOutput};
use satcons_core::model::Model;
use satcons_core::theory::Prediction;

use crate::convert::{positive_count, type_name};
use crate::error::{satcons_err, PyCoreError};
use crate::graph::PyGraph;
use crate::model::PySingle;
use crate::radial::PyRadialSaturation;
use crate::saturation::{saturation_of, saturation_to_py};

/// The vector model for `dim = d` (`None`: `dim` is 1 with a scalar
/// saturation, today's scalar model). Refuses `dim` 0 or too large for
/// the budget, a radial saturation in one dimension, and a schedule.
pub fn vector_single(
    topology: &Bound<'_, PyAny>,
    saturation: &Bound<'_, PyAny>,
    dim: Option<&Bound<'_, PyAny>>,
) -> PyResult<Option<PySingle>> {
    let d = dim.map(dim_arg).transpose()?.unwrap_or(1);
    let radial = saturation.cast::<PyRadialSaturation>().ok();
    match (d, &radial) {
        (1, None) => return Ok(None),
        (1, Some(_)) => {
            return Err(satcons_err(
                "sc.RadialSaturation needs dim >= 2 (in one dimension it is the symmetric \
                 clamp: use sc.Saturation(levels))",
            ))
        }
        _ => {}
    }
    let Ok(g) = topology.cast::<PyGraph>() else {
        return Err(satcons_err(format!(
            "agents in R^d (dim = {d}) run on a fixed sc.Graph, got {}: schedules are not \
             supported for dim > 1",
            type_name(topology)
        )));
    };
    let output = match radial {
        Some(r) => r.get().inner.clone(),
        None => VectorOutput::componentwise(saturation_of(saturation)?),
    };
    let m = VectorIntegrator::new(g.get().inner.clone(), d, output).map_err(PyCoreError::from)?;
    Ok(Some(PySingle {
        inner: m.into(),
        labels: g.get().labels.clone(),
    }))
}

/// `dim`: a positive integer, the components of each agent.
fn dim_arg(v: &Bound<'_, PyAny>) -> PyResult<usize> {
    positive_count("dim", v, "the components of each agent")
}

/// The Python object of a vector model's output map (`None` for scalar
/// models, whose saturation the caller converts).
pub fn output_to_py(py: Python<'_>, m: &Model) -> PyResult<Option<Py<PyAny>>> {
    let Model::Vector(v) = m else {
        return Ok(None);
    };
    Ok(Some(match v.output() {
        VectorOutput::Radial { .. } => Py::new(
            py,
            PyRadialSaturation {
                inner: v.output().clone(),
            },
        )?
        .into_any(),
        VectorOutput::Componentwise { saturation } => saturation_to_py(py, saturation)?,
    }))
}

/// A prediction as the dict `satcons.Prediction` is built from.
pub fn prediction_dict<'py>(py: Python<'py>, p: Prediction) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    out.set_item("theorem", p.theorem.map(|t| t.label()))?;
    out.set_item("consensus", p.consensus)?;
    out.set_item("decision_value", p.decision_value)?;
    out.set_item("limit", p.limit.map(|l| numpy::PyArray1::from_vec(py, l)))?;
    out.set_item("reason", p.reason)?;
    Ok(out)
}

/// The per-component predictions of a componentwise vector model (a list
/// of dicts), `None` for any other model.
pub fn components<'py>(
    py: Python<'py>,
    m: &Model,
    x0: &[f64],
) -> PyResult<Option<Bound<'py, PyList>>> {
    let Model::Vector(v) = m else {
        return Ok(None);
    };
    let Some(parts) =
        satcons_core::theory::vector::predict_components(v, x0).map_err(PyCoreError::from)?
    else {
        return Ok(None);
    };
    let dicts = parts
        .into_iter()
        .map(|p| prediction_dict(py, p))
        .collect::<PyResult<Vec<_>>>()?;
    Ok(Some(PyList::new(py, dicts)?))
}

/// The `p`-weighted mean of each component at `x` (agents in `R^d`; `mean`
/// when undirected), or `None` (scalar models, or no invariant weights):
/// the point a componentwise model's per-component decision values form,
/// and for any output map a conserved quantity.
#[pyfunction]
pub fn _decision_values(
    model: &Bound<'_, PyAny>,
    x: &Bound<'_, PyAny>,
) -> PyResult<Option<Vec<f64>>> {
    let m = crate::model::model_of(model)?;
    let Model::Vector(v) = m else {
        return Ok(None);
    };
    let (x, _) = crate::convert::state("x", m, x)?;
    Ok(v.decision_values(&x))
}

/// Refuses what double integrators do not take: `dim` other than 1, and
/// the radial saturation of agents in `R^d`.
pub fn refuse_for_double(
    saturation: &Bound<'_, PyAny>,
    dim: Option<&Bound<'_, PyAny>>,
) -> PyResult<()> {
    let d = dim.map(dim_arg).transpose()?.unwrap_or(1);
    if d != 1 {
        return Err(satcons_err(format!(
            "dim = {d}: double integrators are scalar agents (agents in R^d are \
             sc.SingleIntegrator(graph, saturation, dim=d))"
        )));
    }
    if saturation.cast::<PyRadialSaturation>().is_ok() {
        return Err(satcons_err(
            "sc.RadialSaturation is for agents in R^d (sc.SingleIntegrator(graph, saturation, \
             dim=d), d >= 2), not for double integrators",
        ));
    }
    Ok(())
}
