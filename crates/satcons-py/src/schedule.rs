//! `satcons.Schedule`, `Segment`, and the weight laws `Const` and `Sine`.

use numpy::PyArray1;
use pyo3::prelude::*;
use satcons_core::limits;
use satcons_core::schedule::{Schedule, Segment, WeightLaw};

use crate::convert::{count, flag, from_json, real, reduce_json, type_name, Reduce};
use crate::error::{satcons_err, PyCoreError};
use crate::interrupt::interruptible;

/// Python objects handled between two looks at pending signals, in loops
/// that hold the GIL.
const SIGNAL_EVERY: usize = 1 << 14;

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
    fn new(a: &Bound<'_, PyAny>) -> PyResult<Self> {
        Ok(PyConst { a: real("a", a)? })
    }
    fn __call__(&self, t: &Bound<'_, PyAny>) -> PyResult<f64> {
        Ok(WeightLaw::Const { a: self.a }.at(real("t", t)?))
    }
    fn __repr__(&self) -> String {
        format!("Const({})", self.a)
    }
    fn __getnewargs__(&self) -> (f64,) {
        (self.a,)
    }
}

/// A sinusoidal weight ``offset + amplitude * sin(omega * t + phase)``
/// (``omega`` defaults to 1 and ``phase`` to 0).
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
    #[pyo3(signature = (offset, amplitude, omega = None, phase = None))]
    fn new(
        offset: &Bound<'_, PyAny>,
        amplitude: &Bound<'_, PyAny>,
        omega: Option<&Bound<'_, PyAny>>,
        phase: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        Ok(PySine {
            offset: real("offset", offset)?,
            amplitude: real("amplitude", amplitude)?,
            omega: omega.map_or(Ok(1.0), |v| real("omega", v))?,
            phase: phase.map_or(Ok(0.0), |v| real("phase", v))?,
        })
    }
    fn __call__(&self, t: &Bound<'_, PyAny>) -> PyResult<f64> {
        Ok(self.law().at(real("t", t)?))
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

/// The weight of edge `k`.
fn law_of(k: usize, obj: &Bound<'_, PyAny>) -> PyResult<WeightLaw> {
    if let Ok(c) = obj.cast::<PyConst>() {
        return Ok(WeightLaw::Const { a: c.get().a });
    }
    if let Ok(s) = obj.cast::<PySine>() {
        return Ok(s.get().law());
    }
    real("w", obj).map(|a| WeightLaw::Const { a }).map_err(|_| {
        satcons_err(format!(
            "edges[{k}]: a weight must be a real number, sc.Const or sc.Sine, got {} ({obj})",
            type_name(obj)
        ))
    })
}

/// One edge `(i, j, weight)`, the `k`-th of a segment.
fn edge_of(k: usize, e: &Bound<'_, PyAny>) -> PyResult<(usize, usize, WeightLaw)> {
    let bad = || {
        satcons_err(format!(
            "edges[{k}] must be (i, j, weight) with agent indices i, j >= 0, got {} ({e})",
            type_name(e)
        ))
    };
    let (i, j, w): (Bound<'_, PyAny>, Bound<'_, PyAny>, Bound<'_, PyAny>) =
        e.extract().map_err(|_| bad())?;
    let i = count("i", &i).map_err(|_| bad())?;
    let j = count("j", &j).map_err(|_| bad())?;
    Ok((i, j, law_of(k, &w)?))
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
    /// The edge list is held to the memory budget (estimated from its
    /// length when it has one, and checked as it grows otherwise); Ctrl-C
    /// is looked at every few thousand edges.
    #[new]
    fn new(
        py: Python<'_>,
        duration: &Bound<'_, PyAny>,
        edges: &Bound<'_, PyAny>,
    ) -> PyResult<Self> {
        let duration = real("duration", duration)?;
        let iter = edges.try_iter().map_err(|_| {
            satcons_err(format!(
                "edges must be a sequence of (i, j, weight), got {}",
                type_name(edges)
            ))
        })?;
        let mut out: Vec<(usize, usize, WeightLaw)> = Vec::new();
        if let Ok(len) = edges.len() {
            limits::try_reserve("edges", &mut out, len).map_err(PyCoreError::from)?;
        }
        for (k, e) in iter.enumerate() {
            if k % SIGNAL_EVERY == SIGNAL_EVERY - 1 {
                py.check_signals()?;
            }
            let e = edge_of(k, &e?)?;
            if out.len() == out.capacity() {
                let more = out.len().max(16);
                limits::try_reserve("edges", &mut out, more).map_err(PyCoreError::from)?;
            }
            out.push(e);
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

/// A time-varying topology: segments in order, repeated when
/// ``periodic=True`` (otherwise, and by default, the last segment lasts
/// forever). Edges are
/// undirected unless ``directed=True``: then an edge ``(i, j, w)`` means
/// agent ``i`` listens to agent ``j``, as in a directed ``sc.Graph``.
///
/// Example (the paper's Section 6.2)::
///
///     >>> import math, satcons as sc
///     >>> s = sc.Schedule(4, [sc.Segment(3.0, [(0, 1, sc.Sine(3.0, 1.0))]),
///     ...                     sc.Segment(3.0, [(0, 2, sc.Sine(2.0, -1.0, phase=math.pi / 2))]),
///     ...                     sc.Segment(4.0, [(1, 3, sc.Sine(1.5, -1.0))])], periodic=True)
///     >>> s.is_integrally_connected(), s.breakpoints(0, 12).tolist()
///     (True, [3.0, 6.0, 10.0])
#[pyclass(name = "Schedule", module = "satcons._satcons", frozen, eq)]
#[derive(Clone, PartialEq)]
pub struct PySchedule {
    pub inner: Schedule,
}

#[pymethods]
impl PySchedule {
    /// Each segment must be an `sc.Segment`; their copies are held to the
    /// memory budget ("segments") before any is made.
    #[new]
    #[pyo3(signature = (n, segments, periodic = None, directed = None))]
    fn new(
        py: Python<'_>,
        n: &Bound<'_, PyAny>,
        segments: &Bound<'_, PyAny>,
        periodic: Option<&Bound<'_, PyAny>>,
        directed: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let n = count("n", n)?;
        let directed = directed.map_or(Ok(false), |d| flag("directed", d))?;
        let periodic = periodic.map_or(Ok(false), |p| flag("periodic", p))?;
        let iter = segments.try_iter().map_err(|_| {
            satcons_err(format!(
                "segments must be a sequence of sc.Segment, got {}",
                type_name(segments)
            ))
        })?;
        let mut refs: Vec<Bound<'_, PySegment>> = Vec::new();
        let mut bytes = 0usize;
        for (k, seg) in iter.enumerate() {
            if k % SIGNAL_EVERY == SIGNAL_EVERY - 1 {
                py.check_signals()?;
            }
            let seg = seg?;
            let seg = seg.cast_into::<PySegment>().map_err(|e| {
                let got = e.into_inner();
                satcons_err(format!(
                    "segments[{k}] must be a Segment, got {}",
                    type_name(&got)
                ))
            })?;
            let edges = seg.get().inner.edges.len();
            bytes = bytes
                .saturating_add(std::mem::size_of::<Segment>())
                .saturating_add(limits::bytes::<(usize, usize, WeightLaw)>(edges));
            limits::check("segments", bytes).map_err(PyCoreError::from)?;
            refs.push(seg);
        }
        let mut segs = limits::with_capacity("segments", refs.len()).map_err(PyCoreError::from)?;
        segs.extend(refs.iter().map(|s| s.get().inner.clone()));
        let inner = interruptible(py, || {
            if directed {
                Schedule::new_directed(n, segs, periodic)
            } else {
                Schedule::new(n, segs, periodic)
            }
        })
        .map_err(PyCoreError::from)?;
        Ok(PySchedule { inner })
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

    /// Whether edges are one-way (agent ``i`` listens to ``j``).
    #[getter]
    fn directed(&self) -> bool {
        self.inner.directed()
    }

    /// Whether every segment is weight-balanced at all times (each agent's
    /// in-weight equals its out-weight, so the plain average is invariant);
    /// always true when undirected. Decided exactly and conservatively: the
    /// constant parts must cancel per agent, and so must the amplitudes of
    /// the ``Sine`` laws of each ``(omega, phase)``.
    fn is_balanced(&self) -> bool {
        self.inner.is_balanced()
    }

    /// Length of one pass through the segments.
    #[getter]
    fn length(&self) -> f64 {
        self.inner.length()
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

    /// Segment boundaries strictly inside ``(t0, t1)`` (held to the memory
    /// budget, interruptible).
    fn breakpoints<'py>(
        &self,
        py: Python<'py>,
        t0: &Bound<'py, PyAny>,
        t1: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (t0, t1) = (real("t0", t0)?, real("t1", t1)?);
        let b = interruptible(py, || self.inner.breakpoints(t0, t1)).map_err(PyCoreError::from)?;
        Ok(PyArray1::from_vec(py, b))
    }

    /// Integral connectivity (the paper's Def. 2.3): the integral graph is
    /// connected. For a directed schedule it has a directed spanning tree
    /// (an agent every agent hears, directly or through others:
    /// :meth:`integral_root`), the condition consensus on switching
    /// digraphs needs; weak connectivity is not enough.
    fn is_integrally_connected(&self) -> bool {
        self.inner.is_integrally_connected()
    }

    /// An agent every agent hears over the integral graph (edge ``(i, j)``:
    /// ``i`` listens to ``j``), the root of a directed spanning tree, or
    /// ``None``; any agent of a connected undirected schedule is one.
    fn integral_root(&self) -> Option<usize> {
        self.inner.integral_root()
    }

    /// ``(min, max)`` of the weights over all time (Assumption 4.2 needs ``min > 0``).
    fn weight_bounds(&self) -> (f64, f64) {
        self.inner.weight_bounds()
    }

    /// The edges ``(i, j, weight)`` active at time ``t``.
    fn active_edges(&self, t: &Bound<'_, PyAny>) -> PyResult<Vec<(usize, usize, f64)>> {
        let t = real("t", t)?;
        self.inner
            .active_edges(t)
            .map_err(|e| PyCoreError::from(e).into())
    }

    fn __repr__(slf: &Bound<'_, Self>) -> String {
        crate::graph::python_repr(slf.as_any(), "schedule_repr", || {
            let s = &slf.get().inner;
            format!("Schedule(n={}, {} segments)", s.n(), s.segments().len())
        })
    }

    fn _repr_html_(slf: &Bound<'_, Self>) -> String {
        crate::graph::python_repr(slf.as_any(), "schedule_html", || {
            "<pre>Schedule</pre>".to_string()
        })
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
