//! `satcons.Saturation`, `AsymmetricSaturation`, `SmoothSaturation`, `Identity`.

use numpy::{PyArray1, PyReadonlyArray1};
use pyo3::prelude::*;
use satcons_core::saturation::{Levels, Saturation};

use crate::convert::{from_json, reduce_json, Reduce};
use crate::error::{satcons_err, PyCoreError, SaturationError};

fn levels_of(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<Levels> {
    if let Ok(s) = obj.extract::<f64>() {
        return Ok(Levels::Uniform(s));
    }
    obj.extract::<Vec<f64>>()
        .map(Levels::PerAgent)
        .map_err(|_| {
            SaturationError::new_err(format!(
                "{name} must be a number or a 1-D sequence of numbers, got {obj}"
            ))
        })
}

fn levels_to_py(py: Python<'_>, l: &Levels) -> Py<PyAny> {
    match l {
        Levels::Uniform(s) => s.into_pyobject(py).expect("float").into_any().unbind(),
        Levels::PerAgent(v) => PyArray1::from_slice(py, v).into_any().unbind(),
    }
}

/// Evaluates `f(agent, x)` on a scalar or a 1-D array (agent = position).
fn map_values<'py>(
    py: Python<'py>,
    sat: &Saturation,
    x: &Bound<'py, PyAny>,
    agent: Option<usize>,
    f: impl Fn(usize, f64) -> f64,
) -> PyResult<Py<PyAny>> {
    if let Ok(v) = x.extract::<f64>() {
        let i = agent.unwrap_or(0);
        if let Some(n) = sat.agents() {
            if i >= n {
                return Err(satcons_err(format!(
                    "agent {i} is out of range for {n} levels"
                )));
            }
        }
        return Ok(f(i, v).into_pyobject(py)?.into_any().unbind());
    }
    let np = py.import("numpy")?;
    let arr: PyReadonlyArray1<'_, f64> = np
        .call_method1("ascontiguousarray", (x, "float64"))?
        .extract()
        .map_err(|_| satcons_err("x must be a number or a 1-D array"))?;
    let xs = arr
        .as_slice()
        .map_err(|_| satcons_err("x must be contiguous"))?;
    if let Some(n) = sat.agents() {
        if xs.len() != n {
            return Err(satcons_err(format!(
                "x has length {}, the saturation has {n} agents",
                xs.len()
            )));
        }
    }
    let out: Vec<f64> = if sat.is_homogeneous() {
        xs.iter().map(|&v| f(0, v)).collect()
    } else {
        xs.iter().enumerate().map(|(i, &v)| f(i, v)).collect()
    };
    Ok(PyArray1::from_vec(py, out).into_any().unbind())
}

macro_rules! nonlinearity_methods {
    ($ty:ident, $name:literal) => {
        #[pymethods]
        impl $ty {
            /// ``sigma(x)``: a number (of ``agent``, default 0) or a 1-D array (one entry per agent).
            #[pyo3(signature = (x, agent = None))]
            fn __call__(
                &self,
                py: Python<'_>,
                x: &Bound<'_, PyAny>,
                agent: Option<usize>,
            ) -> PyResult<Py<PyAny>> {
                map_values(py, &self.inner, x, agent, |i, v| self.inner.value(i, v))
            }

            /// ``Phi(x) = int_0^x sigma``, in closed form; same arguments as calling.
            #[pyo3(signature = (x, agent = None))]
            fn antiderivative(
                &self,
                py: Python<'_>,
                x: &Bound<'_, PyAny>,
                agent: Option<usize>,
            ) -> PyResult<Py<PyAny>> {
                map_values(py, &self.inner, x, agent, |i, v| {
                    self.inner.antiderivative(i, v)
                })
            }

            /// Points where ``sigma`` of ``agent`` is not differentiable.
            #[pyo3(signature = (agent = 0))]
            fn kinks(&self, agent: usize) -> Vec<f64> {
                self.inner.kinks(agent)
            }

            /// ``(lo, hi)`` where ``sigma`` of ``agent`` is the identity.
            #[pyo3(signature = (agent = 0))]
            fn linear_region(&self, agent: usize) -> (f64, f64) {
                let r = self.inner.linear_region(agent);
                (r.lo, r.hi)
            }

            /// ``(lo, hi)`` bounds of the output of ``agent``.
            #[pyo3(signature = (agent = 0))]
            fn bounds(&self, agent: usize) -> (f64, f64) {
                self.inner.bounds(agent)
            }

            /// Whether every agent has the same nonlinearity.
            #[getter]
            fn is_homogeneous(&self) -> bool {
                self.inner.is_homogeneous()
            }

            /// Number of agents it is built for (``None``: any).
            #[getter]
            fn n(&self) -> Option<usize> {
                self.inner.agents()
            }

            fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Reduce<'py>> {
                reduce_json(py, $name, &self.inner)
            }
        }
    };
}

/// Symmetric saturation ``clamp(x, -s_i, s_i)`` (the paper's eq. 4, whose
/// ``max`` is a typo for ``min``); one level or one per agent.
///
/// Example: ``sc.Saturation(1.0)(3.0) == 1.0``; ``sc.Saturation([1, 2, 3])``
#[pyclass(name = "Saturation", module = "satcons._satcons", frozen, eq)]
#[derive(Clone, PartialEq)]
pub struct PySaturation {
    pub inner: Saturation,
}

#[pymethods]
impl PySaturation {
    #[new]
    fn new(levels: &Bound<'_, PyAny>) -> PyResult<Self> {
        let l = levels_of("levels", levels)?;
        let inner = Saturation::Symmetric { levels: l };
        inner.validate().map_err(PyCoreError::from)?;
        Ok(PySaturation { inner })
    }
    /// The level(s) ``s``.
    #[getter]
    fn levels(&self, py: Python<'_>) -> Py<PyAny> {
        match &self.inner {
            Saturation::Symmetric { levels } => levels_to_py(py, levels),
            _ => unreachable!("PySaturation holds a symmetric saturation"),
        }
    }
    fn __repr__(&self) -> String {
        match &self.inner {
            Saturation::Symmetric {
                levels: Levels::Uniform(s),
            } => format!("Saturation({s})"),
            Saturation::Symmetric {
                levels: Levels::PerAgent(v),
            } => format!("Saturation({v:?})"),
            _ => unreachable!(),
        }
    }
}
nonlinearity_methods!(PySaturation, "Saturation");

/// Asymmetric saturation ``clamp(x, lo_i, hi_i)`` with ``lo_i < hi_i``.
///
/// Example: ``sc.AsymmetricSaturation(-1.0, 2.0)``
#[pyclass(name = "AsymmetricSaturation", module = "satcons._satcons", frozen, eq)]
#[derive(Clone, PartialEq)]
pub struct PyAsymmetricSaturation {
    pub inner: Saturation,
}

#[pymethods]
impl PyAsymmetricSaturation {
    #[new]
    fn new(lo: &Bound<'_, PyAny>, hi: &Bound<'_, PyAny>) -> PyResult<Self> {
        let inner = Saturation::asymmetric(levels_of("lo", lo)?, levels_of("hi", hi)?)
            .map_err(PyCoreError::from)?;
        Ok(PyAsymmetricSaturation { inner })
    }
    fn __repr__(&self) -> String {
        match &self.inner {
            Saturation::Asymmetric { lo, hi } => format!("AsymmetricSaturation({lo:?}, {hi:?})"),
            _ => unreachable!(),
        }
    }
}
nonlinearity_methods!(PyAsymmetricSaturation, "AsymmetricSaturation");

/// Smooth saturation ``s_i * tanh(x / s_i)``.
///
/// Example: ``sc.SmoothSaturation(2.0)``
#[pyclass(name = "SmoothSaturation", module = "satcons._satcons", frozen, eq)]
#[derive(Clone, PartialEq)]
pub struct PySmoothSaturation {
    pub inner: Saturation,
}

#[pymethods]
impl PySmoothSaturation {
    #[new]
    fn new(levels: &Bound<'_, PyAny>) -> PyResult<Self> {
        let inner = Saturation::smooth(levels_of("levels", levels)?).map_err(PyCoreError::from)?;
        Ok(PySmoothSaturation { inner })
    }
    fn __repr__(&self) -> String {
        match &self.inner {
            Saturation::Smooth { levels } => format!("SmoothSaturation({levels:?})"),
            _ => unreachable!(),
        }
    }
}
nonlinearity_methods!(PySmoothSaturation, "SmoothSaturation");

/// No saturation: ``y = x`` (the linear baseline).
///
/// Example: ``sc.Identity()``
#[pyclass(name = "Identity", module = "satcons._satcons", frozen, eq)]
#[derive(Clone, PartialEq)]
pub struct PyIdentity {
    pub inner: Saturation,
}

#[pymethods]
impl PyIdentity {
    #[new]
    fn new() -> Self {
        PyIdentity {
            inner: Saturation::Identity,
        }
    }
    fn __repr__(&self) -> String {
        "Identity()".into()
    }
}
nonlinearity_methods!(PyIdentity, "Identity");

/// The core nonlinearity behind any of the four classes.
pub fn saturation_of(obj: &Bound<'_, PyAny>) -> PyResult<Saturation> {
    if let Ok(s) = obj.cast::<PySaturation>() {
        return Ok(s.get().inner.clone());
    }
    if let Ok(s) = obj.cast::<PyAsymmetricSaturation>() {
        return Ok(s.get().inner.clone());
    }
    if let Ok(s) = obj.cast::<PySmoothSaturation>() {
        return Ok(s.get().inner.clone());
    }
    if let Ok(s) = obj.cast::<PyIdentity>() {
        return Ok(s.get().inner.clone());
    }
    Err(SaturationError::new_err(format!(
        "expected sc.Saturation, sc.AsymmetricSaturation, sc.SmoothSaturation or sc.Identity, got {}",
        obj.get_type().name()?
    )))
}

/// The Python object for a core nonlinearity.
pub fn saturation_to_py(py: Python<'_>, s: &Saturation) -> PyResult<Py<PyAny>> {
    let inner = s.clone();
    Ok(match s {
        Saturation::Identity => Py::new(py, PyIdentity { inner })?.into_any(),
        Saturation::Symmetric { .. } => Py::new(py, PySaturation { inner })?.into_any(),
        Saturation::Asymmetric { .. } => Py::new(py, PyAsymmetricSaturation { inner })?.into_any(),
        Saturation::Smooth { .. } => Py::new(py, PySmoothSaturation { inner })?.into_any(),
    })
}

/// Rebuilds a nonlinearity from its pickled JSON.
pub fn saturation_from_json(py: Python<'_>, s: &str) -> PyResult<Py<PyAny>> {
    let sat: Saturation = from_json(s)?;
    saturation_to_py(py, &sat)
}
