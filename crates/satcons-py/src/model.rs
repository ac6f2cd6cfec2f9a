//! `satcons.SingleIntegrator` and `satcons.DoubleIntegrator`.

use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyList, PyTuple};
use satcons_core::model::{DoubleIntegrator, Model, SingleIntegrator, Topology};
use satcons_core::ode::OdeSystem;

use crate::convert::{from_json, real, reduce_json, state, type_name};
use crate::error::{satcons_err, PyCoreError};
use crate::graph::{python_repr, reduce_labelled, Labels, PyGraph};
use crate::interrupt::interruptible;
use crate::saturation::{saturation_of, saturation_to_py};
use crate::schedule::PySchedule;

/// `f(t, x)` in the shape `x` came in (`(dim,)`, or `(n, d)` for agents
/// in `R^d`).
fn rhs_of<'py>(
    py: Python<'py>,
    m: &Model,
    t: f64,
    x: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    let (x, shape) = state("x", m, x)?;
    let mut dx = satcons_core::limits::vec_of("dx", x.len(), 0.0).map_err(PyCoreError::from)?;
    m.rhs(t, &x, &mut dx);
    Ok(PyArray1::from_vec(py, dx).reshape(shape)?.into_any())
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
                if let Some(s) = crate::vector::output_to_py(py, &self.inner)? {
                    return Ok(s);
                }
                saturation_to_py(py, self.inner.saturation())
            }
            /// Components per agent: ``d`` for agents in ``R^d``, 1 for
            /// scalar agents (double integrators too).
            #[getter]
            fn agent_dim(&self) -> usize {
                self.inner.agent_dim()
            }
            /// The right-hand side ``f(t, x)`` (for use with other solvers),
            /// in the shape of ``x``: ``(dim,)``, or for agents in ``R^d``
            /// also ``(n, d)``. Another shape is a ``StateError`` naming
            /// the shapes it takes.
            fn rhs<'py>(
                &self,
                py: Python<'py>,
                t: &Bound<'py, PyAny>,
                x: &Bound<'py, PyAny>,
            ) -> PyResult<Bound<'py, PyAny>> {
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
            /// The agents' names as a list (from the graph the model was
            /// built on, or :meth:`with_labels`), or ``None`` for ``0..n-1``.
            #[getter]
            fn labels<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyList>>> {
                self.labels.as_ref().map(|l| l.to_list(py)).transpose()
            }
            /// The same model with its agents named ``labels`` (``None``
            /// removes the names); see ``Graph.with_labels``.
            #[pyo3(signature = (labels))]
            fn with_labels(
                &self,
                py: Python<'_>,
                labels: Option<&Bound<'_, PyAny>>,
            ) -> PyResult<Self> {
                Ok($ty {
                    inner: self.inner.clone(),
                    labels: Labels::from_arg(py, self.inner.n(), labels)?,
                })
            }
            fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
                let py = slf.py();
                let me = slf.get();
                match &me.labels {
                    None => reduce_json(py, $name, &me.inner)?.into_pyobject(py),
                    Some(l) => {
                        let plain = Bound::new(
                            py,
                            $ty {
                                inner: me.inner.clone(),
                                labels: None,
                            },
                        )?;
                        reduce_labelled(py.get_type::<$ty>(), plain.into_any(), l)
                    }
                }
            }
            fn __repr__(slf: &Bound<'_, Self>) -> String {
                python_repr(slf.as_any(), "model_repr", || slf.get().fallback_repr())
            }
            fn _repr_html_(slf: &Bound<'_, Self>) -> String {
                python_repr(slf.as_any(), "model_html", || {
                    format!("<pre>{}</pre>", $name)
                })
            }
        }
    };
}

/// Single-integrator agents ``x_i' = sum_j a_ij(t) (sigma_j(x_j) - sigma_i(x_i))``
/// on a fixed ``Graph`` or a ``Schedule``.
///
/// ``dim = d > 1`` makes each agent's state a point of ``R^d`` (a fixed
/// ``Graph`` only; states of shape ``(n, d)``): ``saturation`` is applied
/// to each component, or is a ``RadialSaturation``
/// ``y_i = x_i min(1, s_i / ||x_i||)``. ``dim = 1`` (the default) is the
/// scalar model.
///
/// Example: ``sc.SingleIntegrator(sc.Graph.ring(6), sc.Saturation(1.0))``;
/// ``sc.SingleIntegrator(sc.Graph.ring(6), sc.RadialSaturation(1.0), dim=2)``
#[pyclass(name = "SingleIntegrator", module = "satcons._satcons", frozen, eq)]
#[derive(Clone, PartialEq)]
pub struct PySingle {
    pub inner: Model,
    /// The agents' names (`None`: `0..n-1`).
    pub labels: Option<Labels>,
}

#[pymethods]
impl PySingle {
    #[new]
    #[pyo3(signature = (topology, saturation, dim = None))]
    fn new(
        topology: &Bound<'_, PyAny>,
        saturation: &Bound<'_, PyAny>,
        dim: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        if let Some(v) = crate::vector::vector_single(topology, saturation, dim)? {
            return Ok(v);
        }
        let sat = saturation_of(saturation)?;
        let mut labels = None;
        let top = if let Ok(g) = topology.cast::<PyGraph>() {
            labels = g.get().labels.clone();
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
        Ok(PySingle {
            inner: m.into(),
            labels,
        })
    }

    /// The graph, or the schedule.
    #[getter]
    fn topology(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        if let Model::Vector(m) = &self.inner {
            let g = PyGraph {
                inner: m.graph().clone(),
                labels: self.labels.clone(),
                seed: None,
            };
            return Ok(Py::new(py, g)?.into_any());
        }
        let Model::Single(m) = &self.inner else {
            unreachable!()
        };
        Ok(match m.topology() {
            Topology::Fixed(g) => Py::new(
                py,
                PyGraph {
                    inner: g.clone(),
                    labels: self.labels.clone(),
                    seed: None,
                },
            )?
            .into_any(),
            Topology::Switching(s) => Py::new(py, PySchedule { inner: s.clone() })?.into_any(),
        })
    }

    /// Weights ``p`` of the invariant ``p . x`` (``None`` when there is none).
    fn invariant_weights<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        if let Model::Vector(m) = &self.inner {
            return m.invariant_weights().map(|p| PyArray1::from_slice(py, p));
        }
        let Model::Single(m) = &self.inner else {
            unreachable!()
        };
        m.invariant_weights().map(|p| PyArray1::from_slice(py, p))
    }
}

impl PySingle {
    fn fallback_repr(&self) -> String {
        format!("SingleIntegrator(n={})", self.inner.n())
    }
}
model_common!(PySingle, "SingleIntegrator");

/// Double-integrator agents (state ``[x..., v...]``):
/// ``x_i' = v_i``, ``v_i' = sum_j a_ij(t) ((x_j - x_i) + (sigma(v_j) - sigma(v_i)))``
/// on a fixed ``Graph`` or a ``Schedule`` (no theorem covers schedules).
///
/// Agents are scalar: ``dim`` may only be 1 (agents in ``R^d`` are
/// ``sc.SingleIntegrator(graph, saturation, dim=d)``).
///
/// Example: ``sc.DoubleIntegrator(sc.Graph.path(10), sc.Saturation(1.0))``
#[pyclass(name = "DoubleIntegrator", module = "satcons._satcons", frozen, eq)]
#[derive(Clone, PartialEq)]
pub struct PyDouble {
    pub inner: Model,
    /// The agents' names (`None`: `0..n-1`).
    pub labels: Option<Labels>,
}

#[pymethods]
impl PyDouble {
    #[new]
    #[pyo3(signature = (graph, saturation, dim = None))]
    fn new(
        graph: &Bound<'_, PyAny>,
        saturation: &Bound<'_, PyAny>,
        dim: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        crate::vector::refuse_for_double(saturation, dim)?;
        if let Ok(s) = graph.cast::<PySchedule>() {
            let sat = saturation_of(saturation)?;
            let m = DoubleIntegrator::switching(s.get().inner.clone(), sat)
                .map_err(PyCoreError::from)?;
            return Ok(PyDouble {
                inner: m.into(),
                labels: None,
            });
        }
        let Ok(graph) = graph.cast::<PyGraph>() else {
            return Err(satcons_err(format!(
                "graph must be sc.Graph or sc.Schedule, got {}",
                type_name(graph)
            )));
        };
        let sat = saturation_of(saturation)?;
        let m = DoubleIntegrator::new(graph.get().inner.clone(), sat).map_err(PyCoreError::from)?;
        Ok(PyDouble {
            inner: m.into(),
            labels: graph.get().labels.clone(),
        })
    }

    /// The graph, or the schedule.
    #[getter]
    fn topology(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        let Model::Double(m) = &self.inner else {
            unreachable!()
        };
        if let Some(s) = m.schedule() {
            return Ok(Py::new(py, PySchedule { inner: s.clone() })?.into_any());
        }
        Ok(Py::new(
            py,
            PyGraph {
                inner: m.graph().clone(),
                labels: self.labels.clone(),
                seed: None,
            },
        )?
        .into_any())
    }
}

impl PyDouble {
    fn fallback_repr(&self) -> String {
        format!("DoubleIntegrator(n={})", self.inner.n())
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
        Model::Single(_) | Model::Vector(_) => Py::new(
            py,
            PySingle {
                inner: m,
                labels: None,
            },
        )?
        .into_any(),
        Model::Double(_) => Py::new(
            py,
            PyDouble {
                inner: m,
                labels: None,
            },
        )?
        .into_any(),
    })
}

/// Rebuilds a model from its pickled JSON.
pub fn model_from_json(py: Python<'_>, s: &str) -> PyResult<Py<PyAny>> {
    model_to_py(py, from_json(s)?)
}
