//! `satcons.Schedule`, `Segment`, and the weight laws `Const` and `Sine`.

use numpy::PyArray1;
use pyo3::prelude::*;
use satcons_core::schedule::{Schedule, Segment, WeightLaw};

use crate::convert::{from_json, reduce_json, Reduce};
use crate::error::{satcons_err, CoreResult};

/// A constant weight ``a``.
///
/// Example: ``sc.Const(2.0)``
#[pyclass(name = "Const", module = "satcons._satcons", frozen, eq)]
#[derive(Clone, PartialEq)]
pub struct PyConst {
    #[pyo3(get)]
    a: f64,
}

#[pymethods]
impl PyConst {
    #[new]
    fn new(a: f64) -> Self {
        PyConst { a }
    }
    fn __call__(&self, t: f64) -> f64 {
        WeightLaw::Const { a: self.a }.at(t)
    }
    fn __repr__(&self) -> String {
        format!("Const({})", self.a)
    }
    fn __getnewargs__(&self) -> (f64,) {
        (self.a,)
    }
}

/// A sinusoidal weight ``offset + amplitude * sin(omega * t + phase)``.
///
/// Example: the paper's ``2 - cos t`` is ``sc.Sine(2.0, -1.0, phase=math.pi / 2)``.
#[pyclass(name = "Sine", module = "satcons._satcons", frozen, eq)]
#[derive(Clone, PartialEq)]
pub struct PySine {
    #[pyo3(get)]
    offset: f64,
    #[pyo3(get)]
    amplitude: f64,
    #[pyo3(get)]
    omega: f64,
    #[pyo3(get)]
    phase: f64,
}

impl PySine {
    fn law(&self) -> WeightLaw {
        WeightLaw::Sine {
            offset: self.offset,
            amplitude: self.amplitude,
            omega: self.omega,
            phase: self.phase,
        }
    }
}

#[pymethods]
impl PySine {
    #[new]
    #[pyo3(signature = (offset, amplitude, omega = 1.0, phase = 0.0))]
    fn new(offset: f64, amplitude: f64, omega: f64, phase: f64) -> Self {
        PySine {
            offset,
            amplitude,
            omega,
            phase,
        }
    }
    fn __call__(&self, t: f64) -> f64 {
        self.law().at(t)
    }
    fn __repr__(&self) -> String {
        format!(
            "Sine({}, {}, omega={}, phase={})",
            self.offset, self.amplitude, self.omega, self.phase
        )
    }
    fn __getnewargs__(&self) -> (f64, f64, f64, f64) {
        (self.offset, self.amplitude, self.omega, self.phase)
    }
}

fn law_of(obj: &Bound<'_, PyAny>) -> PyResult<WeightLaw> {
    if let Ok(c) = obj.cast::<PyConst>() {
        return Ok(WeightLaw::Const { a: c.get().a });
    }
    if let Ok(s) = obj.cast::<PySine>() {
        return Ok(s.get().law());
    }
    if let Ok(a) = obj.extract::<f64>() {
        return Ok(WeightLaw::Const { a });
    }
    Err(satcons_err(format!(
        "a weight must be a number, sc.Const or sc.Sine, got {obj}"
    )))
}

fn law_to_py(py: Python<'_>, law: WeightLaw) -> PyResult<Py<PyAny>> {
    Ok(match law {
        WeightLaw::Const { a } => Py::new(py, PyConst { a })?.into_any(),
        WeightLaw::Sine {
            offset,
            amplitude,
            omega,
            phase,
        } => Py::new(
            py,
            PySine {
                offset,
                amplitude,
                omega,
                phase,
            },
        )?
        .into_any(),
    })
}

/// One stretch of a schedule: a duration and edges ``(i, j, weight)``, where
/// the weight is a number, ``sc.Const`` or ``sc.Sine``.
///
/// Example: ``sc.Segment(3.0, [(0, 1, sc.Sine(3.0, 1.0))])``
#[pyclass(name = "Segment", module = "satcons._satcons", frozen, eq)]
#[derive(Clone, PartialEq)]
pub struct PySegment {
    pub inner: Segment,
}

#[pymethods]
impl PySegment {
    #[new]
    fn new(duration: f64, edges: &Bound<'_, PyAny>) -> PyResult<Self> {
        let mut out = Vec::new();
        for (k, e) in edges.try_iter()?.enumerate() {
            let e = e?;
            let (i, j, w): (usize, usize, Bound<'_, PyAny>) = e
                .extract()
                .map_err(|_| satcons_err(format!("edges[{k}] must be (i, j, weight), got {e}")))?;
            out.push((i, j, law_of(&w)?));
        }
        Ok(PySegment {
            inner: Segment {
                duration,
                edges: out,
            },
        })
    }
    #[getter]
    fn duration(&self) -> f64 {
        self.inner.duration
    }
    #[getter]
    fn edges(&self, py: Python<'_>) -> PyResult<Vec<(usize, usize, Py<PyAny>)>> {
        self.inner
            .edges
            .iter()
            .map(|&(i, j, l)| Ok((i, j, law_to_py(py, l)?)))
            .collect()
    }
    fn __repr__(&self) -> String {
        format!(
            "Segment({}, {} edges)",
            self.inner.duration,
            self.inner.edges.len()
        )
    }
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Reduce<'py>> {
        reduce_json(py, "Segment", &self.inner)
    }
}

/// A time-varying undirected topology: segments in order, repeated when
/// ``period=True`` (otherwise the last segment lasts forever).
///
/// Example (the paper's Section 6.2)::
///
///     >>> import math, satcons as sc
///     >>> s = sc.Schedule(4, [sc.Segment(3.0, [(0, 1, sc.Sine(3.0, 1.0))]),
///     ...                     sc.Segment(3.0, [(0, 2, sc.Sine(2.0, -1.0, phase=math.pi / 2))]),
///     ...                     sc.Segment(4.0, [(1, 3, sc.Sine(1.5, -1.0))])], period=True)
///     >>> s.is_integrally_connected(), list(s.breakpoints(0, 12))
///     (True, [3.0, 6.0, 10.0])
#[pyclass(name = "Schedule", module = "satcons._satcons", frozen, eq)]
#[derive(Clone, PartialEq)]
pub struct PySchedule {
    pub inner: Schedule,
}

#[pymethods]
impl PySchedule {
    #[new]
    #[pyo3(signature = (n, segments, period = false))]
    fn new(n: usize, segments: Vec<PyRef<'_, PySegment>>, period: bool) -> CoreResult<Self> {
        let segs = segments.iter().map(|s| s.inner.clone()).collect();
        Ok(PySchedule {
            inner: Schedule::new(n, segs, period)?,
        })
    }

    /// The paper's Section 6.2 schedule.
    #[staticmethod]
    fn paper_section_6_2() -> Self {
        PySchedule {
            inner: Schedule::paper_section_6_2(),
        }
    }

    /// Number of agents.
    #[getter]
    fn n(&self) -> usize {
        self.inner.n()
    }

    /// Whether the segments repeat.
    #[getter]
    fn periodic(&self) -> bool {
        self.inner.periodic()
    }

    /// Length of one pass through the segments.
    #[getter]
    fn length(&self) -> f64 {
        self.inner.period()
    }

    /// The segments.
    #[getter]
    fn segments(&self) -> Vec<PySegment> {
        self.inner
            .segments()
            .iter()
            .map(|s| PySegment { inner: s.clone() })
            .collect()
    }

    /// Segment boundaries strictly inside ``(t0, t1)``.
    fn breakpoints<'py>(&self, py: Python<'py>, t0: f64, t1: f64) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.inner.breakpoints(t0, t1))
    }

    /// Integral connectivity (the paper's Def. 2.3).
    fn is_integrally_connected(&self) -> bool {
        self.inner.is_integrally_connected()
    }

    /// ``(min, max)`` of the weights over all time (Assumption 4.2 needs ``min > 0``).
    fn weight_bounds(&self) -> (f64, f64) {
        self.inner.weight_bounds()
    }

    /// The edges ``(i, j, weight)`` active at time ``t``.
    fn active_edges(&self, t: f64) -> Vec<(usize, usize, f64)> {
        self.inner
            .segment_at(t)
            .edges
            .iter()
            .map(|&(i, j, l)| (i, j, l.at(t)))
            .collect()
    }

    fn __repr__(&self) -> String {
        format!(
            "Schedule(n={}, {} segments, period={})",
            self.inner.n(),
            self.inner.segments().len(),
            if self.inner.periodic() {
                "True"
            } else {
                "False"
            }
        )
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Reduce<'py>> {
        reduce_json(py, "Schedule", &self.inner)
    }
}

impl PySchedule {
    pub fn from_json(s: &str) -> PyResult<Self> {
        Ok(PySchedule {
            inner: from_json(s)?,
        })
    }
}

impl PySegment {
    pub fn from_json(s: &str) -> PyResult<Self> {
        Ok(PySegment {
            inner: from_json(s)?,
        })
    }
}
