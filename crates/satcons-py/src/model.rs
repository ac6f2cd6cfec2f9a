//! `satcons.SingleIntegrator` and `satcons.DoubleIntegrator`.

use numpy::{PyArray1, PyReadonlyArray1};
use pyo3::prelude::*;
use satcons_core::model::{DoubleIntegrator, Model, SingleIntegrator, Topology};
use satcons_core::ode::OdeSystem;

use crate::convert::{from_json, real, reduce_json, state_for, type_name, Reduce};
use crate::error::{satcons_err, PyCoreError};
use crate::graph::PyGraph;
use crate::interrupt::interruptible;
use crate::saturation::{saturation_of, saturation_to_py};
use crate::schedule::PySchedule;

fn rhs_of<'py>(
    py: Python<'py>,
    m: &Model,
    t: f64,
    x: &PyReadonlyArray1<'_, f64>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let x = state_for(m, x)?;
    let mut dx = vec![0.0; x.len()];
    m.rhs(t, &x, &mut dx);
    Ok(PyArray1::from_vec(py, dx))
}

macro_rules! model_common {
    ($ty:ident, $name:literal) => {
        #[pymethods]
        impl $ty {
            /// Number of agents.
            #[getter]
            fn n(&self) -> usize {
                self.inner.n()
            }
            /// Length of the state vector.
            #[getter]
            fn dim(&self) -> usize {
                self.inner.dim()
            }
            /// The nonlinearity.
            #[getter]
            fn saturation(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
                saturation_to_py(py, self.inner.saturation())
            }
            /// The right-hand side ``f(t, x)`` (for use with other solvers).
            fn rhs<'py>(
                &self,
                py: Python<'py>,
                t: &Bound<'py, PyAny>,
                x: PyReadonlyArray1<'_, f64>,
            ) -> PyResult<Bound<'py, PyArray1<f64>>> {
                rhs_of(py, &self.inner, real("t", t)?, &x)
            }
            /// Segment boundaries strictly inside ``(t0, t1)`` (held to the
            /// memory budget, interruptible).
            fn breakpoints<'py>(
                &self,
                py: Python<'py>,
                t0: &Bound<'py, PyAny>,
                t1: &Bound<'py, PyAny>,
            ) -> PyResult<Bound<'py, PyArray1<f64>>> {
                let (t0, t1) = (real("t0", t0)?, real("t1", t1)?);
                let b = interruptible(py, || self.inner.breakpoints(t0, t1))
                    .map_err(PyCoreError::from)?;
                Ok(PyArray1::from_vec(py, b))
            }
            fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Reduce<'py>> {
                reduce_json(py, $name, &self.inner)
            }
        }
    };
}

/// Single-integrator agents ``x_i' = sum_j a_ij(t) (sigma_j(x_j) - sigma_i(x_i))``
/// on a fixed ``Graph`` or a ``Schedule``.
///
/// Example: ``sc.SingleIntegrator(sc.Graph.ring(6), sc.Saturation(1.0))``
#[pyclass(name = "SingleIntegrator", module = "satcons._satcons", frozen, eq)]
#[derive(Clone, PartialEq)]
pub struct PySingle {
    pub inner: Model,
}

#[pymethods]
impl PySingle {
    #[new]
    fn new(topology: &Bound<'_, PyAny>, saturation: &Bound<'_, PyAny>) -> PyResult<Self> {
        let sat = saturation_of(saturation)?;
        let top = if let Ok(g) = topology.cast::<PyGraph>() {
            Topology::Fixed(g.get().inner.clone())
        } else if let Ok(s) = topology.cast::<PySchedule>() {
            Topology::Switching(s.get().inner.clone())
        } else {
            return Err(satcons_err(format!(
                "topology must be sc.Graph or sc.Schedule, got {}",
                type_name(topology)
            )));
        };
        let m = SingleIntegrator::new(top, sat).map_err(PyCoreError::from)?;
        Ok(PySingle { inner: m.into() })
    }

    /// The graph, or the schedule.
    #[getter]
    fn topology(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        let Model::Single(m) = &self.inner else {
            unreachable!()
        };
        Ok(match m.topology() {
            Topology::Fixed(g) => Py::new(py, PyGraph { inner: g.clone() })?.into_any(),
            Topology::Switching(s) => Py::new(py, PySchedule { inner: s.clone() })?.into_any(),
        })
    }

    /// Weights ``p`` of the invariant ``p . x`` (``None`` when there is none).
    fn invariant_weights<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        let Model::Single(m) = &self.inner else {
            unreachable!()
        };
        m.invariant_weights().map(|p| PyArray1::from_slice(py, p))
    }

    fn __repr__(&self) -> String {
        let Model::Single(m) = &self.inner else {
            unreachable!()
        };
        let top = match m.topology() {
            Topology::Fixed(g) => format!("Graph(n={}, directed={})", g.n(), g.directed()),
            Topology::Switching(s) => format!("Schedule(n={})", s.n()),
        };
        format!("SingleIntegrator({top}, {:?})", m.saturation())
    }
}
model_common!(PySingle, "SingleIntegrator");

/// Double-integrator agents (state ``[x..., v...]``):
/// ``x_i' = v_i``, ``v_i' = sum_j a_ij ((x_j - x_i) + (sigma(v_j) - sigma(v_i)))``.
///
/// Example: ``sc.DoubleIntegrator(sc.Graph.path(10), sc.Saturation(1.0))``
#[pyclass(name = "DoubleIntegrator", module = "satcons._satcons", frozen, eq)]
#[derive(Clone, PartialEq)]
pub struct PyDouble {
    pub inner: Model,
}

#[pymethods]
impl PyDouble {
    #[new]
    fn new(graph: &Bound<'_, PyAny>, saturation: &Bound<'_, PyAny>) -> PyResult<Self> {
        let Ok(graph) = graph.cast::<PyGraph>() else {
            let why = if graph.cast::<PySchedule>().is_ok() {
                ": double integrators run on a fixed graph (schedules need sc.SingleIntegrator)"
            } else {
                ""
            };
            return Err(satcons_err(format!(
                "graph must be sc.Graph, got {}{why}",
                type_name(graph)
            )));
        };
        let sat = saturation_of(saturation)?;
        let m = DoubleIntegrator::new(graph.get().inner.clone(), sat).map_err(PyCoreError::from)?;
        Ok(PyDouble { inner: m.into() })
    }

    /// The graph.
    #[getter]
    fn topology(&self) -> PyGraph {
        let Model::Double(m) = &self.inner else {
            unreachable!()
        };
        PyGraph {
            inner: m.graph().clone(),
        }
    }

    fn __repr__(&self) -> String {
        let Model::Double(m) = &self.inner else {
            unreachable!()
        };
        format!("DoubleIntegrator(Graph(n={}), {:?})", m.n(), m.saturation())
    }
}
model_common!(PyDouble, "DoubleIntegrator");

/// The core model behind a Python model object.
pub fn model_of<'a>(obj: &'a Bound<'_, PyAny>) -> PyResult<&'a Model> {
    if let Ok(m) = obj.cast::<PySingle>() {
        return Ok(&m.get().inner);
    }
    if let Ok(m) = obj.cast::<PyDouble>() {
        return Ok(&m.get().inner);
    }
    Err(satcons_err(format!(
        "expected sc.SingleIntegrator or sc.DoubleIntegrator, got {}",
        obj.get_type().name()?
    )))
}

/// The Python object for a core model.
pub fn model_to_py(py: Python<'_>, m: Model) -> PyResult<Py<PyAny>> {
    Ok(match m {
        Model::Single(_) => Py::new(py, PySingle { inner: m })?.into_any(),
        Model::Double(_) => Py::new(py, PyDouble { inner: m })?.into_any(),
    })
}

/// Rebuilds a model from its pickled JSON.
pub fn model_from_json(py: Python<'_>, s: &str) -> PyResult<Py<PyAny>> {
    model_to_py(py, from_json(s)?)
}
