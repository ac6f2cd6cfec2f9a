//! `satcons.Saturation`, `AsymmetricSaturation`, `SmoothSaturation`, `Identity`.

use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyBytes, PyComplex, PyFloat, PyInt, PyList, PySequence, PyString};
use pyo3::Borrowed;
use satcons_core::saturation::{Levels, Saturation};

use crate::convert::{count, reduce_json, short, type_name, Reduce};
use crate::error::{satcons_err, PyCoreError, SaturationError};

/// A real number given for `what` (`levels`, `lo[2]`, ...): a Python or
/// numpy int or float. Bools, complex numbers, strings and containers are
/// refused rather than coerced.
fn real(what: &dyn Fn() -> String, obj: &Bound<'_, PyAny>) -> PyResult<f64> {
    let name = type_name(obj);
    let is_bool = obj.is_instance_of::<PyBool>() || name == "bool_";
    let numeric =
        obj.is_instance_of::<PyFloat>() || obj.is_instance_of::<PyInt>() || is_numpy_real(obj)?;
    if is_bool || !numeric {
        return Err(SaturationError::new_err(format!(
            "{} must be a real number, got {name} ({})",
            what(),
            short(obj)
        )));
    }
    obj.extract::<f64>().map_err(|_| {
        SaturationError::new_err(format!(
            "{} = {} is not representable as a float",
            what(),
            short(obj)
        ))
    })
}

/// A numpy integer or floating scalar (not complex, not bool).
fn is_numpy_real(obj: &Bound<'_, PyAny>) -> PyResult<bool> {
    if !is_numpy_scalar(obj) {
        return Ok(false);
    }
    let np = obj.py().import("numpy")?;
    let integer = obj.is_instance(&np.getattr("integer")?)?;
    let floating = obj.is_instance(&np.getattr("floating")?)?;
    Ok(integer || floating)
}

/// One level (or bound) for every agent, or a 1-D sequence of them: a list,
/// a tuple or a 1-D numpy array of real numbers. Refused with the name and
/// index of the first entry that is not a real number; a long list is
/// checked against the memory budget before it is copied.
pub(crate) fn levels_of(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<Levels> {
    let scalar = obj.is_instance_of::<PyFloat>()
        || obj.is_instance_of::<PyInt>()
        || obj.is_instance_of::<PyBool>()
        || is_numpy_real(obj)?
        || obj.is_instance_of::<PyComplex>();
    if scalar {
        return real(&|| name.to_string(), obj).map(Levels::Uniform);
    }
    let is_text = obj.is_instance_of::<PyString>() || obj.is_instance_of::<PyBytes>();
    if !is_text && !obj.is_instance_of::<PyList>() && obj.hasattr("__array__")? {
        // numpy arrays and anything that converts to one (pandas, xarray).
        let obj = obj.py().import("numpy")?.call_method1("asarray", (obj,))?;
        let ndim: usize = obj.getattr("ndim")?.extract()?;
        let kind: String = obj.getattr("dtype")?.getattr("kind")?.extract()?;
        if ndim != 1 || !matches!(kind.as_str(), "i" | "u" | "f") {
            return Err(SaturationError::new_err(format!(
                "{name} must be a number or a 1-D array of real numbers, got a {ndim}-D array of dtype {}",
                obj.getattr("dtype")?.str()?
            )));
        }
        budget(name, obj.len()?)?;
        let arr: PyReadonlyArray1<'_, f64> = obj
            .call_method1("astype", ("float64",))?
            .extract()
            .map_err(|_| SaturationError::new_err(format!("{name} must be a 1-D array")))?;
        let v = arr.to_vec().map_err(|_| {
            SaturationError::new_err(format!("{name} must be a contiguous 1-D array"))
        })?;
        return Ok(Levels::PerAgent(v));
    }
    if is_text || obj.cast::<PySequence>().is_err() {
        return Err(SaturationError::new_err(format!(
            "{name} must be a number or a 1-D sequence of numbers (list, tuple or array), got {} ({})",
            type_name(obj),
            short(obj)
        )));
    }
    let mut v =
        satcons_core::limits::with_capacity::<f64>(name, obj.len()?).map_err(PyCoreError::from)?;
    let mut signals = crate::convert::Signals::new();
    for (i, item) in obj.try_iter()?.enumerate() {
        signals.tick(obj.py())?;
        v.push(real(&|| format!("{name}[{i}]"), &item?)?);
    }
    Ok(Levels::PerAgent(v))
}

/// The memory budget for `len` levels, before they are copied.
fn budget(name: &str, len: usize) -> PyResult<()> {
    satcons_core::limits::check(name, satcons_core::limits::bytes::<f64>(len))
        .map_err(|e| PyCoreError::from(e).into())
}

pub(crate) fn levels_to_py(py: Python<'_>, l: &Levels) -> PyResult<Py<PyAny>> {
    Ok(match l {
        Levels::Uniform(s) => PyFloat::new(py, *s).into_any().unbind(),
        Levels::PerAgent(v) => PyArray1::from_slice(py, v).into_any().unbind(),
    })
}

/// An agent index argument: a non-negative integer (checked against the
/// saturation where it is used).
#[derive(Clone, Copy)]
struct Agent(usize);

impl<'a, 'py> FromPyObject<'a, 'py> for Agent {
    type Error = PyErr;
    fn extract(obj: Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
        count("agent", &obj).map(Agent)
    }
}

/// A core error from building a nonlinearity, as a `SaturationError`
/// (whatever the variant: every one names the parameter at fault).
pub(crate) fn sat_err(e: satcons_core::Error) -> PyErr {
    match e {
        satcons_core::Error::Ode(satcons_core::ode::Error::MemoryBudget { .. }) => {
            PyCoreError::from(e).into()
        }
        e => SaturationError::new_err(e.to_string()),
    }
}

/// `agent` checked against `sat`: a `SaturationError` naming the range.
fn agent_of(sat: &Saturation, agent: Agent) -> PyResult<usize> {
    sat.check_agent(agent.0)
        .map_err(|e| SaturationError::new_err(e.to_string()))?;
    Ok(agent.0)
}

/// Evaluates `f(agent, x)` on a scalar or a 1-D array (agent = position).
fn map_values<'py>(
    py: Python<'py>,
    sat: &Saturation,
    x: &Bound<'py, PyAny>,
    agent: Option<Agent>,
    f: impl Fn(usize, f64) -> f64,
) -> PyResult<Py<PyAny>> {
    if let Some(a) = agent {
        agent_of(sat, a)?;
    }
    let np = py.import("numpy")?;
    if x.is_none()
        || obj_is_complex(&np, x)?
        || x.is_instance_of::<PyString>()
        || x.is_instance_of::<PyBool>()
    {
        return Err(satcons_err(format!(
            "x must be a real number or a 1-D array of real numbers, got {} ({})",
            type_name(x),
            short(x)
        )));
    }
    if x.is_instance_of::<PyFloat>() || x.is_instance_of::<PyInt>() || is_numpy_real(x)? {
        let v: f64 = x.extract().map_err(|_| {
            satcons_err(format!("x = {} is not representable as a float", short(x)))
        })?;
        // Agent 0 by default, as documented (checked above when given).
        let i = agent.map_or(0, |a| a.0);
        return Ok(f(i, v).into_pyobject(py)?.into_any().unbind());
    }
    if agent.is_some() {
        return Err(satcons_err(
            "agent applies to a single number x; an array x has one entry per agent",
        ));
    }
    let arr: PyReadonlyArray1<'_, f64> = np
        .call_method1("ascontiguousarray", (x, "float64"))
        .and_then(|a| a.extract())
        .map_err(|_| satcons_err("x must be a real number or a 1-D array of real numbers"))?;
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

/// Whether `x` holds complex numbers (numpy would drop their imaginary part).
fn obj_is_complex(np: &Bound<'_, PyModule>, x: &Bound<'_, PyAny>) -> PyResult<bool> {
    if x.is_instance_of::<PyComplex>() {
        return Ok(true);
    }
    if type_name(x) == "ndarray" || is_numpy_scalar(x) {
        return np.call_method1("iscomplexobj", (x,))?.extract();
    }
    Ok(false)
}

/// Whether `x`'s type comes from numpy (its scalars and arrays).
fn is_numpy_scalar(x: &Bound<'_, PyAny>) -> bool {
    x.get_type().module().is_ok_and(|m| m == "numpy")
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
                agent: Option<Agent>,
            ) -> PyResult<Py<PyAny>> {
                map_values(py, &self.inner, x, agent, |i, v| self.inner.value(i, v))
            }

            /// ``Phi(x) = int_0^x sigma``, in closed form; same arguments as
            /// calling (``x``, and ``agent`` for one agent's level).
            #[pyo3(signature = (x, agent = None))]
            fn antiderivative(
                &self,
                py: Python<'_>,
                x: &Bound<'_, PyAny>,
                agent: Option<Agent>,
            ) -> PyResult<Py<PyAny>> {
                map_values(py, &self.inner, x, agent, |i, v| {
                    self.inner.antiderivative(i, v)
                })
            }

            /// Points where ``sigma`` of ``agent`` is not differentiable.
            #[pyo3(signature = (agent = Agent(0)), text_signature = "($self, agent=0)")]
            fn kinks(&self, agent: Agent) -> PyResult<Vec<f64>> {
                let i = agent_of(&self.inner, agent)?;
                self.inner.kinks(i).map_err(|e| PyCoreError::from(e).into())
            }

            /// ``(lo, hi)`` where ``sigma`` of ``agent`` is the identity, or
            /// ``None`` where it is the identity nowhere (the smooth
            /// saturation).
            #[pyo3(signature = (agent = Agent(0)), text_signature = "($self, agent=0)")]
            fn linear_region(&self, agent: Agent) -> PyResult<Option<(f64, f64)>> {
                let i = agent_of(&self.inner, agent)?;
                let r = self.inner.linear_region(i).map_err(PyCoreError::from)?;
                Ok(r.map(|r| (r.lo, r.hi)))
            }

            /// ``(lo, hi)`` bounds of the output of ``agent``.
            #[pyo3(signature = (agent = Agent(0)), text_signature = "($self, agent=0)")]
            fn bounds(&self, agent: Agent) -> PyResult<(f64, f64)> {
                let i = agent_of(&self.inner, agent)?;
                self.inner
                    .bounds(i)
                    .map_err(|e| PyCoreError::from(e).into())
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
        inner.validate().map_err(sat_err)?;
        Ok(PySaturation { inner })
    }
    /// The level(s) ``s``.
    #[getter]
    fn levels(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        match &self.inner {
            Saturation::Symmetric { levels } => levels_to_py(py, levels),
            other => Err(satcons_err(format!(
                "not a symmetric saturation: {other:?}"
            ))),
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
            other => python_text(other),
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
        let inner =
            Saturation::asymmetric(levels_of("lo", lo)?, levels_of("hi", hi)?).map_err(sat_err)?;
        Ok(PyAsymmetricSaturation { inner })
    }
    fn __repr__(&self) -> String {
        match &self.inner {
            Saturation::Asymmetric { lo, hi } => {
                format!(
                    "AsymmetricSaturation({}, {})",
                    levels_text(lo),
                    levels_text(hi)
                )
            }
            other => python_text(other),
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
        let inner = Saturation::smooth(levels_of("levels", levels)?).map_err(sat_err)?;
        Ok(PySmoothSaturation { inner })
    }
    fn __repr__(&self) -> String {
        match &self.inner {
            Saturation::Smooth { levels } => format!("SmoothSaturation({})", levels_text(levels)),
            other => python_text(other),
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

/// Levels as Python writes the argument that made them: `1` or `[1.0, 2.0]`.
fn levels_text(levels: &Levels) -> String {
    match levels {
        Levels::Uniform(s) => format!("{s}"),
        Levels::PerAgent(v) => format!("{v:?}"),
    }
}

/// Any nonlinearity as the Python call that makes it.
fn python_text(sat: &Saturation) -> String {
    match sat {
        Saturation::Symmetric { levels } => format!("Saturation({})", levels_text(levels)),
        Saturation::Asymmetric { lo, hi } => {
            format!(
                "AsymmetricSaturation({}, {})",
                levels_text(lo),
                levels_text(hi)
            )
        }
        Saturation::Smooth { levels } => format!("SmoothSaturation({})", levels_text(levels)),
        Saturation::Identity => "Identity()".into(),
    }
}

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

/// Rebuilds a nonlinearity from its pickled JSON, through the same checks as
/// the constructors (the core's deserialisation validates).
pub fn saturation_from_json(py: Python<'_>, s: &str) -> PyResult<Py<PyAny>> {
    let sat: Saturation = serde_json::from_str(s)
        .map_err(|e| SaturationError::new_err(format!("cannot unpickle a saturation: {e}")))?;
    saturation_to_py(py, &sat)
}
