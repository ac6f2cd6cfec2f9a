//! `satcons.Graph`.

use nalgebra::DMatrix;
use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString, PyTuple};
use satcons_core::graph::Graph;
use satcons_core::limits;
use std::sync::Arc;

use crate::convert::{self, from_json, real, reduce_json, type_name};
use crate::error::{satcons_err, CoreResult, PyCoreError};
use crate::interrupt::interruptible;

/// A weighted graph over agents ``0..n-1``. An edge ``(i, j, w)`` means agent
/// ``i`` listens to agent ``j`` with weight ``w`` (``a_ij = w``); undirected
/// edges also set ``a_ji``.
///
/// ``labels`` names the agents (``None``: they are ``0..n-1``): the node
/// names of a networkx graph, or any given with :meth:`with_labels`. They
/// follow the graph into ``to_networkx``, pickles, models built on it
/// (``model.labels``), saved results, ``to_xarray`` and plots; the numerics
/// never see them. Graphs are equal when their edges and labels are.
///
/// Example::
///
///     >>> import satcons as sc
///     >>> g = sc.Graph.from_edges(3, [(0, 1), (1, 2, 0.5)])
///     >>> g.num_edges, g.is_connected()
///     (2, True)
#[pyclass(name = "Graph", module = "satcons._satcons", frozen, eq)]
#[derive(Clone)]
pub struct PyGraph {
    pub inner: Graph,
    /// The agents' names (`None`: `0..n-1`).
    pub labels: Option<Labels>,
    /// The seed a random generator drew this graph from (`None` for any
    /// other graph).
    pub seed: Option<u64>,
}

/// Equal graphs have the same edges and labels, however they were made (the
/// seed is where a graph came from, not part of it).
impl PartialEq for PyGraph {
    fn eq(&self, other: &Self) -> bool {
        self.inner == other.inner && self.labels == other.labels
    }
}

/// Agent labels: one hashable Python object per agent, all different,
/// shared by the graphs and models that carry them.
#[derive(Clone)]
pub struct Labels(pub Arc<Py<PyTuple>>);

impl PartialEq for Labels {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.0, &other.0)
            || Python::attach(|py| {
                self.0
                    .bind(py)
                    .as_any()
                    .eq(other.0.bind(py))
                    .unwrap_or(false)
            })
    }
}

impl Labels {
    /// The labels as a new list.
    pub fn to_list<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        PyList::new(py, self.0.bind(py).iter())
    }

    /// Checked agent labels for `n` agents: `None`, or a sequence of `n`
    /// hashable, distinct objects (not a string). `0, 1, ..., n-1` (Python
    /// ints) are the default and give `None`.
    pub fn from_arg(
        py: Python<'_>,
        n: usize,
        obj: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Option<Self>> {
        let Some(obj) = obj.filter(|o| !o.is_none()) else {
            return Ok(None);
        };
        if obj.is_instance_of::<PyString>() || obj.is_instance_of::<pyo3::types::PyBytes>() {
            return Err(satcons_err(format!(
                "labels must be a sequence of {n} agent names, got a {}",
                type_name(obj)
            )));
        }
        let iter = obj.try_iter().map_err(|_| {
            satcons_err(format!(
                "labels must be a sequence of {n} agent names (or None), got {}",
                type_name(obj)
            ))
        })?;
        let mut items: Vec<Bound<'_, PyAny>> = Vec::new();
        let mut signals = convert::Signals::new();
        for item in iter {
            signals.tick(py)?;
            if items.len() == n {
                return Err(satcons_err(format!(
                    "labels has more than {n} entries; the graph has {n} agents"
                )));
            }
            items.push(item?);
        }
        if items.len() != n {
            return Err(satcons_err(format!(
                "labels has {} entries; the graph has {n} agents",
                items.len()
            )));
        }
        let seen = PyDict::new(py);
        let mut default = true;
        for (k, v) in items.iter().enumerate() {
            signals.tick(py)?;
            if let Some(j) = seen.get_item(v).map_err(|_| {
                satcons_err(format!(
                    "labels[{k}] = {} is not hashable (labels must be hashable, as networkx nodes)",
                    convert::short(v)
                ))
            })? {
                return Err(satcons_err(format!(
                    "labels[{k}] = {} repeats labels[{j}]; each agent needs its own label",
                    convert::short(v)
                )));
            }
            seen.set_item(v, k)?;
            default = default
                && v.is_exact_instance_of::<pyo3::types::PyInt>()
                && v.extract::<usize>().ok() == Some(k);
        }
        if default {
            return Ok(None);
        }
        Ok(Some(Labels(Arc::new(PyTuple::new(py, items)?.unbind()))))
    }
}

/// `__reduce__` for an object with labels: `cls.with_labels(plain, labels)`,
/// the plain object pickling as before.
pub fn reduce_labelled<'py>(
    cls: Bound<'py, pyo3::types::PyType>,
    plain: Bound<'py, PyAny>,
    labels: &Labels,
) -> PyResult<Bound<'py, PyTuple>> {
    let py = cls.py();
    let f = cls.getattr("with_labels")?;
    let args = PyTuple::new(py, [plain, labels.0.bind(py).clone().into_any()])?;
    PyTuple::new(py, [f, args.into_any()])
}

/// `satcons._repr.<func>(obj)`: the Python side formats reprs and HTML;
/// `fallback` if that fails (the compiled module used on its own).
pub fn python_repr(
    obj: &Bound<'_, PyAny>,
    func: &str,
    fallback: impl FnOnce() -> String,
) -> String {
    obj.py()
        .import("satcons._repr")
        .and_then(|m| m.getattr(func))
        .and_then(|f| f.call1((obj,)))
        .and_then(|r| r.extract::<String>())
        .unwrap_or_else(|_| fallback())
}
/// Runs a core builder without the GIL, stoppable by Ctrl-C.
fn build(
    py: Python<'_>,
    f: impl FnOnce() -> satcons_core::Result<Graph> + Send,
) -> CoreResult<PyGraph> {
    Ok(PyGraph {
        inner: interruptible(py, f)?,
        labels: None,
        seed: None,
    })
}

/// The seed of a random generator: the caller's, or with `None` a fresh one
/// from the operating system's entropy (as numpy's and networkx's
/// `seed=None`), which the graph then records.
fn seed_or_fresh(seed: Option<&Bound<'_, PyAny>>) -> PyResult<u64> {
    use std::hash::BuildHasher;
    match seed {
        Some(s) if !s.is_none() => convert::seed("seed", s),
        // Each `RandomState` is keyed from OS entropy; hashing through it
        // gives a uniform 64-bit value.
        _ => Ok(std::collections::hash_map::RandomState::new().hash_one(0u64)),
    }
}

/// A random generator's graph, with the seed it came from.
fn build_seeded(
    py: Python<'_>,
    seed: u64,
    f: impl FnOnce(u64) -> satcons_core::Result<Graph> + Send,
) -> CoreResult<PyGraph> {
    let mut g = build(py, move || f(seed))?;
    g.seed = Some(seed);
    Ok(g)
}

/// Refuses array dtypes that are not boolean, integer or real: complex
/// values would lose their imaginary part, objects and strings have no
/// weight.
fn check_kind(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<()> {
    let dtype = obj.getattr("dtype")?;
    let kind: String = dtype.getattr("kind")?.extract()?;
    match kind.as_str() {
        "b" | "i" | "u" | "f" => Ok(()),
        "c" => Err(satcons_err(format!(
            "{name} is complex ({dtype}); an adjacency holds real weights (take .real explicitly if that is meant)"
        ))),
        _ => Err(satcons_err(format!(
            "{name} has dtype {dtype}; an adjacency holds real numbers"
        ))),
    }
}

/// A numpy attribute of `obj` as a vector of `T`, converted by numpy.
fn attr_vec<T: numpy::Element + Copy>(
    obj: &Bound<'_, PyAny>,
    name: &str,
    dtype: &str,
) -> PyResult<Vec<T>> {
    let arr = obj.getattr(name)?.call_method1("astype", (dtype,))?;
    let arr: PyReadonlyArray1<'_, T> = arr
        .extract()
        .map_err(|_| satcons_err(format!("the adjacency's {name} must be a 1-D array")))?;
    Ok(arr
        .as_slice()
        .map_err(|_| satcons_err(format!("{name} is not contiguous")))?
        .to_vec())
}

/// An index array of a sparse matrix as `i64`, refusing anything that is
/// not a 1-D integer array.
fn index_array(a: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<i64>> {
    let np = a.py().import("numpy")?;
    let arr = np.call_method1("asarray", (a.getattr(name)?,))?;
    let kind: String = arr.getattr("dtype")?.getattr("kind")?.extract()?;
    let ndim: usize = arr.getattr("ndim")?.extract()?;
    if ndim != 1 || !(kind == "i" || kind == "u") {
        return Err(satcons_err(format!(
            "the adjacency's {name} must be a 1-D integer array"
        )));
    }
    let size: usize = arr.getattr("size")?.extract()?;
    limits::check(name, limits::bytes::<i64>(size)).map_err(PyCoreError::from)?;
    let arr = arr.call_method1("astype", ("int64",))?;
    let arr: PyReadonlyArray1<'_, i64> = arr.extract()?;
    Ok(arr.as_slice()?.to_vec())
}

/// The first axis length of the sparse matrix's `data`.
fn data_len(a: &Bound<'_, PyAny>) -> PyResult<usize> {
    let shape: Vec<usize> = a.getattr("data")?.getattr("shape")?.extract()?;
    shape
        .first()
        .copied()
        .ok_or_else(|| satcons_err("the adjacency's data must be an array"))
}

/// Checks the structure of a compressed sparse matrix (CSR, CSC, BSR)
/// before scipy indexes with it: `indptr` has `major + 1` entries, starts at
/// 0, never decreases and ends at `nnz`, the length of `indices` and `data`;
/// every index is in `0..minor`. scipy's own kernels trust these and read
/// or write out of bounds otherwise.
fn check_compressed(a: &Bound<'_, PyAny>, major: usize, minor: usize) -> PyResult<()> {
    let indptr = index_array(a, "indptr")?;
    let indices = index_array(a, "indices")?;
    let nnz = data_len(a)?;
    if indptr.len() != major + 1 {
        return Err(satcons_err(format!(
            "the adjacency's indptr has length {}, expected {}",
            indptr.len(),
            major + 1
        )));
    }
    if indptr[0] != 0 {
        return Err(satcons_err(format!(
            "the adjacency's indptr[0] = {}, it must be 0",
            indptr[0]
        )));
    }
    if let Some(k) = indptr.windows(2).position(|w| w[0] > w[1]) {
        return Err(satcons_err(format!(
            "the adjacency's indptr decreases at index {}: {} > {}",
            k + 1,
            indptr[k],
            indptr[k + 1]
        )));
    }
    let last = indptr[major];
    if usize::try_from(last).ok() != Some(indices.len()) || indices.len() != nnz {
        return Err(satcons_err(format!(
            "the adjacency's indptr ends at {last}, but indices has {} entries and data {nnz}",
            indices.len()
        )));
    }
    check_in_range("indices", &indices, minor)
}

/// Every entry of the index array `idx` (named `what`) lies in `[0, bound)`.
fn check_in_range(what: &str, idx: &[i64], bound: usize) -> PyResult<()> {
    match idx
        .iter()
        .position(|&j| usize::try_from(j).map_or(true, |j| j >= bound))
    {
        Some(k) => Err(satcons_err(format!(
            "the adjacency's {what}[{k}] = {} is outside [0, {bound})",
            idx[k]
        ))),
        None => Ok(()),
    }
}

/// Checks a COO matrix's coordinates: as many rows and columns as values,
/// all inside the shape.
fn check_coo(a: &Bound<'_, PyAny>, n: usize) -> PyResult<()> {
    let nnz = data_len(a)?;
    for axis in ["row", "col"] {
        let idx = index_array(a, axis)?;
        if idx.len() != nnz {
            return Err(satcons_err(format!(
                "the adjacency's {axis} has {} entries but data has {nnz}",
                idx.len()
            )));
        }
        check_in_range(axis, &idx, n)?;
    }
    Ok(())
}

/// The square shape `n` of a matrix-like `a`.
fn square(a: &Bound<'_, PyAny>) -> PyResult<usize> {
    let shape: Vec<usize> = a
        .getattr("shape")?
        .extract()
        .map_err(|_| satcons_err("the adjacency's shape must be a tuple of sizes"))?;
    match shape[..] {
        [r, c] if r == c => Ok(r),
        [r, c] => Err(satcons_err(format!(
            "adjacency is {r}x{c}, it must be square"
        ))),
        _ => Err(satcons_err(format!(
            "adjacency must be 2-D, got {}-D",
            shape.len()
        ))),
    }
}

/// How far an undirected adjacency may be from symmetric and still be
/// taken, as `(A + A^T) / 2`: round-off, relative to its largest entry.
const SYMMETRY_ROUNDOFF: f64 = 1e-12;

/// Warns that an undirected adjacency was symmetric only up to round-off.
fn warn_near_symmetric(py: Python<'_>, gap: f64, scale: f64) -> PyResult<()> {
    let msg = format!(
        "the adjacency is symmetric only up to round-off (largest |a_ij - a_ji| = {gap:.3e}, \
         {:.1e} of its largest entry): taken as (A + A^T) / 2; pass directed=True for a directed graph",
        gap / scale
    );
    let msg = std::ffi::CString::new(msg).unwrap_or_default();
    PyErr::warn(
        py,
        &py.get_type::<pyo3::exceptions::PyUserWarning>(),
        &msg,
        1,
    )
}

/// An element of an edge, for messages.
fn endpoint(k: usize, p: usize, v: &Bound<'_, PyAny>) -> PyResult<usize> {
    convert::count(&format!("edges[{k}][{p}]"), v)
}

/// The largest endpoint a float array can hold exactly.
const EXACT: f64 = 9_007_199_254_740_992.0;

/// Edges given as a 2-D numpy array of 2 or 3 real columns (what
/// `np.loadtxt` or `df.to_numpy()` give: floats, with integral endpoints),
/// read in one pass without a Python object per entry; `None` for anything
/// else, which [`edge_triples`] reads item by item.
fn edge_array(edges: &Bound<'_, PyAny>) -> PyResult<Option<Vec<(usize, usize, f64)>>> {
    let py = edges.py();
    let np = py.import("numpy")?;
    if !edges.is_instance(&np.getattr("ndarray")?)? {
        return Ok(None);
    }
    let shape: Vec<usize> = edges.getattr("shape")?.extract()?;
    let kind: String = edges.getattr("dtype")?.getattr("kind")?.extract()?;
    let [rows, cols] = shape[..] else {
        return Ok(None);
    };
    if !(cols == 2 || cols == 3) || !matches!(kind.as_str(), "i" | "u" | "f") {
        return Ok(None);
    }
    limits::check(
        "edges",
        limits::bytes::<f64>(rows.saturating_mul(cols)).saturating_add(limits::bytes::<(
            usize,
            usize,
            f64,
        )>(rows)),
    )
    .map_err(PyCoreError::from)?;
    let a: numpy::PyReadonlyArray2<'_, f64> = np
        .call_method1("ascontiguousarray", (edges, "float64"))?
        .extract()?;
    let data = a
        .as_slice()
        .map_err(|_| satcons_err("edges must be a contiguous array"))?;
    let mut out: Vec<(usize, usize, f64)> = Vec::new();
    limits::try_reserve("edges", &mut out, rows).map_err(PyCoreError::from)?;
    let endpoint = |k: usize, p: usize, v: f64| -> PyResult<usize> {
        if (0.0..EXACT).contains(&v) && v.fract() == 0.0 {
            Ok(v as usize)
        } else {
            Err(satcons_err(format!(
                "edges[{k}][{p}] = {} must be a non-negative integer (an agent index)",
                satcons_core::error::short_float(v)
            )))
        }
    };
    for (k, row) in data.chunks_exact(cols).enumerate() {
        let i = endpoint(k, 0, row[0])?;
        let j = endpoint(k, 1, row[1])?;
        out.push((i, j, if cols == 3 { row[2] } else { 1.0 }));
    }
    Ok(Some(out))
}

fn edge_triples(edges: &Bound<'_, PyAny>) -> PyResult<Vec<(usize, usize, f64)>> {
    let py = edges.py();
    if let Some(out) = edge_array(edges)? {
        return Ok(out);
    }
    let mut out: Vec<(usize, usize, f64)> = Vec::new();
    if let Ok(len) = edges.len() {
        limits::try_reserve("edges", &mut out, len).map_err(PyCoreError::from)?;
    }
    let iter = edges.try_iter().map_err(|_| {
        satcons_err(format!(
            "edges must be an iterable of (i, j) or (i, j, w), got {}",
            type_name(edges)
        ))
    })?;
    let mut signals = convert::Signals::new();
    for (k, item) in iter.enumerate() {
        let item = item?;
        signals.tick(py)?;
        let t = item
            .cast::<PyTuple>()
            .ok()
            .map(|t| t.to_owned())
            .or_else(|| {
                item.extract::<Vec<Bound<'_, PyAny>>>()
                    .ok()
                    .and_then(|v| PyTuple::new(item.py(), v).ok())
            });
        let bad = || {
            satcons_err(format!(
                "edges[{k}] must be (i, j) or (i, j, w), got {item}"
            ))
        };
        let t = t.ok_or_else(bad)?;
        let edge = match t.len() {
            2 => (
                endpoint(k, 0, &t.get_item(0)?)?,
                endpoint(k, 1, &t.get_item(1)?)?,
                1.0,
            ),
            3 => (
                endpoint(k, 0, &t.get_item(0)?)?,
                endpoint(k, 1, &t.get_item(1)?)?,
                real(&format!("edges[{k}][2] (the weight)"), &t.get_item(2)?)?,
            ),
            _ => return Err(bad()),
        };
        if out.len() == out.capacity() {
            let more = out.len().max(16);
            limits::try_reserve("edges", &mut out, more).map_err(PyCoreError::from)?;
        }
        out.push(edge);
    }
    Ok(out)
}

#[pymethods]
impl PyGraph {
    /// Builds a graph of ``n`` agents from ``(i, j)`` or ``(i, j, w)`` edges.
    ///
    /// Example: ``sc.Graph.from_edges(3, [(0, 1), (1, 2, 0.5)], directed=False)``
    #[staticmethod]
    #[pyo3(signature = (n, edges, directed = None), text_signature = "(n, edges, directed=False)")]
    fn from_edges(
        py: Python<'_>,
        n: &Bound<'_, PyAny>,
        edges: &Bound<'_, PyAny>,
        directed: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let n = convert::count("n", n)?;
        let directed = match directed {
            Some(d) => convert::flag("directed", d)?,
            None => false,
        };
        let e = edge_triples(edges)?;
        Ok(build(py, || Graph::from_edges(n, &e, directed))?)
    }

    /// From a numpy 2-D array or a scipy.sparse matrix with ``A[i, j] = a_ij``.
    /// Undirected unless ``directed=True``, as networkx's
    /// ``from_numpy_array``: an undirected adjacency must be symmetric, and
    /// one symmetric only up to round-off (``|a_ij - a_ji|`` at most 1e-12
    /// of the largest entry) is taken as ``(A + A^T) / 2`` with a warning
    /// saying so. A sparse matrix's stored zeros are no edges. Boolean,
    /// integer and real entries are taken; complex, object and string
    /// arrays are refused. A sparse matrix's index arrays are checked before
    /// scipy touches them.
    ///
    /// Example: ``sc.Graph.from_adjacency(np.array([[0, 1], [1, 0]]))``
    #[staticmethod]
    #[pyo3(signature = (a, directed = None), text_signature = "(a, directed=False)")]
    fn from_adjacency(
        py: Python<'_>,
        a: &Bound<'_, PyAny>,
        directed: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let directed = match directed {
            Some(d) => convert::flag("directed", d)?,
            None => false,
        };
        let sparse = py.import("scipy.sparse").ok();
        let is_sparse = match &sparse {
            Some(sp) => sp.call_method1("issparse", (a,))?.is_truthy()?,
            None => false,
        };
        if is_sparse {
            return from_sparse_adjacency(py, a, directed);
        }
        from_dense_adjacency(py, a, directed)
    }

    /// From a networkx graph. Nodes are numbered in ``G.nodes`` order and
    /// their names kept as :attr:`labels` (``None`` when they are
    /// ``0..n-1`` in order). Edges without the ``weight`` attribute (or
    /// all, with ``weight=None``) get weight 1.
    ///
    /// A ``DiGraph`` edge ``u -> v`` reads "``u`` listens to ``v``"
    /// (``a_uv = w``), so ``g.laplacian()`` is networkx's out-degree
    /// ``laplacian_matrix(G)``; for edges that mean "``u`` informs ``v``",
    /// pass ``G.reverse()``. Weights must be positive: an edge of weight 0 is
    /// an error unless ``drop_zero_weights=True`` leaves it out. A
    /// multigraph is refused unless ``multiedges="sum"``, which adds up the
    /// weights of parallel edges. Self-loops are refused (an agent does not
    /// listen to itself).
    ///
    /// Example::
    ///
    ///     >>> import networkx as nx, satcons as sc
    ///     >>> g = sc.Graph.from_networkx(nx.path_graph(["a", "b", "c"]))
    ///     >>> g.labels, g.edges()
    ///     (['a', 'b', 'c'], [(0, 1, 1.0), (1, 2, 1.0)])
    #[staticmethod]
    #[pyo3(signature = (*args, **kwargs),
           text_signature = "(g, weight='weight', multiedges=None, drop_zero_weights=False)")]
    fn from_networkx<'py>(
        py: Python<'py>,
        args: &Bound<'py, PyTuple>,
        kwargs: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        // The conversion is Python over `G.edges(data=...)`, which networkx
        // is; it ends in `from_edges` and `with_labels`.
        py.import("satcons._networkx")?
            .getattr("from_networkx")?
            .call(args, kwargs)
    }

    /// A networkx ``Graph`` (or ``DiGraph``) with ``weight`` edge
    /// attributes, its nodes named by :attr:`labels` (else ``0..n-1``).
    fn to_networkx<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let nx = py.import("networkx")?;
        let g = nx.call_method0(if self.inner.directed() {
            "DiGraph"
        } else {
            "Graph"
        })?;
        let kwargs = PyDict::new(py);
        match &self.labels {
            Some(l) => {
                let l = l.0.bind(py);
                g.call_method1("add_nodes_from", (l,))?;
                for (i, j, w) in self.inner.edges() {
                    kwargs.set_item("weight", w)?;
                    g.call_method("add_edge", (l.get_item(i)?, l.get_item(j)?), Some(&kwargs))?;
                }
            }
            None => {
                g.call_method1(
                    "add_nodes_from",
                    (pyo3::types::PyRange::new(py, 0, self.inner.n() as isize)?,),
                )?;
                for (i, j, w) in self.inner.edges() {
                    kwargs.set_item("weight", w)?;
                    g.call_method("add_edge", (i, j), Some(&kwargs))?;
                }
            }
        }
        Ok(g)
    }

    /// The agents' names as a list, or ``None`` when they are ``0..n-1``.
    #[getter]
    fn labels<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyList>>> {
        self.labels.as_ref().map(|l| l.to_list(py)).transpose()
    }

    /// The same graph with its agents named ``labels`` (``n`` distinct,
    /// hashable objects; ``None`` removes the names).
    ///
    /// Example::
    ///
    ///     >>> import satcons as sc
    ///     >>> sc.Graph.path(3).with_labels(["x", "y", "z"]).labels
    ///     ['x', 'y', 'z']
    #[pyo3(signature = (labels))]
    fn with_labels(&self, py: Python<'_>, labels: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        Ok(PyGraph {
            inner: self.inner.clone(),
            labels: Labels::from_arg(py, self.inner.n(), labels)?,
            seed: self.seed,
        })
    }

    /// The complete graph on ``n`` agents.
    #[staticmethod]
    fn complete(py: Python<'_>, n: &Bound<'_, PyAny>) -> PyResult<Self> {
        let n = convert::count("n", n)?;
        Ok(build(py, || Graph::complete(n))?)
    }

    /// The path ``0 - 1 - ... - (n-1)``.
    #[staticmethod]
    fn path(py: Python<'_>, n: &Bound<'_, PyAny>) -> PyResult<Self> {
        let n = convert::count("n", n)?;
        Ok(build(py, || Graph::path(n))?)
    }

    /// A ring, each agent joined to its ``k`` nearest neighbours on each side.
    #[staticmethod]
    #[pyo3(signature = (n, k = None), text_signature = "(n, k=1)")]
    fn ring(py: Python<'_>, n: &Bound<'_, PyAny>, k: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        let n = convert::count("n", n)?;
        let k = k.map_or(Ok(1), |k| convert::count("k", k))?;
        Ok(build(py, || Graph::ring(n, k))?)
    }

    /// The rectangular lattice of ``shape`` (for example ``(100, 100)``),
    /// each agent joined to its neighbours along each axis, no wrap-around.
    /// Agent ``(i, j, ...)`` has the row-major index (as ``numpy.ravel``).
    #[staticmethod]
    fn grid(py: Python<'_>, shape: &Bound<'_, PyAny>) -> PyResult<Self> {
        let bad = || satcons_err("shape must be a sequence of whole numbers, such as (100, 100)");
        let items: Vec<Bound<'_, PyAny>> = shape
            .try_iter()
            .map_err(|_| bad())?
            .take(65)
            .collect::<PyResult<_>>()
            .map_err(|_| bad())?;
        if items.len() > 64 {
            return Err(satcons_err("shape has more than 64 axes"));
        }
        let sides = items
            .iter()
            .enumerate()
            .map(|(d, s)| convert::count(&format!("shape[{d}]"), s))
            .collect::<PyResult<Vec<usize>>>()?;
        Ok(build(py, || Graph::grid(&sides))?)
    }

    /// The star of networkx's ``star_graph(n)``: ``n + 1`` agents, the hub
    /// ``0`` joined to the leaves ``1..n``.
    ///
    ///     >>> sc.Graph.star(6).n
    ///     7
    #[staticmethod]
    fn star(py: Python<'_>, n: &Bound<'_, PyAny>) -> PyResult<Self> {
        let n = convert::count("n", n)?;
        Ok(build(py, || Graph::star(n))?)
    }

    /// Erdős–Rényi G(n, p), as networkx's ``gnp_random_graph(n, p, seed)``
    /// (not the same draws), in time O(n + m). A seed gives the same graph
    /// on every platform; ``seed=None`` draws a fresh one, kept in
    /// :attr:`seed`.
    #[staticmethod]
    #[pyo3(signature = (n, p, seed = None))]
    fn erdos_renyi(
        py: Python<'_>,
        n: &Bound<'_, PyAny>,
        p: &Bound<'_, PyAny>,
        seed: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let n = convert::count("n", n)?;
        let p = real("p", p)?;
        let seed = seed_or_fresh(seed)?;
        Ok(build_seeded(py, seed, |s| Graph::erdos_renyi(n, p, s))?)
    }

    /// A uniformly drawn simple ``d``-regular graph on ``n`` agents (any
    /// ``d < n`` with ``n * d`` even). The degree comes first, as in
    /// networkx's ``random_regular_graph(d, n, seed)``. A seed gives the same
    /// graph on every platform; ``seed=None`` draws a fresh one, kept in
    /// :attr:`seed`.
    #[staticmethod]
    #[pyo3(signature = (d, n, seed = None))]
    fn random_regular(
        py: Python<'_>,
        d: &Bound<'_, PyAny>,
        n: &Bound<'_, PyAny>,
        seed: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let d = convert::count("d", d)?;
        let n = convert::count("n", n)?;
        let seed = seed_or_fresh(seed)?;
        Ok(build_seeded(py, seed, |s| Graph::random_regular(d, n, s))?)
    }

    /// Watts–Strogatz, as networkx's ``watts_strogatz_graph(n, k, p, seed)``:
    /// a ring of ``n`` agents each joined to its ``k`` nearest neighbours
    /// (``k / 2`` on each side; ``k`` even), each edge rewired with
    /// probability ``p``. A seed gives the same graph on every platform;
    /// ``seed=None`` draws a fresh one, kept in :attr:`seed`.
    #[staticmethod]
    #[pyo3(signature = (n, k, p, seed = None))]
    fn watts_strogatz(
        py: Python<'_>,
        n: &Bound<'_, PyAny>,
        k: &Bound<'_, PyAny>,
        p: &Bound<'_, PyAny>,
        seed: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let n = convert::count("n", n)?;
        let k = convert::count("k", k)?;
        let p = real("p", p)?;
        let seed = seed_or_fresh(seed)?;
        Ok(build_seeded(py, seed, |s| {
            Graph::watts_strogatz(n, k, p, s)
        })?)
    }

    /// The seed a random generator drew this graph from (the caller's, or
    /// the fresh one of ``seed=None``): pass it again for the same graph.
    /// ``None`` for a graph not drawn at random, and after pickling or
    /// saving (which keep the edges themselves).
    #[getter]
    fn seed(&self) -> Option<u64> {
        self.seed
    }

    /// Number of agents.
    #[getter]
    fn n(&self) -> usize {
        self.inner.n()
    }

    /// Whether edges are one-way.
    #[getter]
    fn directed(&self) -> bool {
        self.inner.directed()
    }

    /// Number of edges (undirected edges count once).
    #[getter]
    fn num_edges(&self) -> usize {
        self.inner.num_edges()
    }

    /// The edges as ``(i, j, w)`` (undirected: once, ``i < j``).
    fn edges(&self) -> Vec<(usize, usize, f64)> {
        self.inner.edges()
    }

    /// Weighted degrees ``d_i = sum_j a_ij``.
    fn degrees<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.inner.degrees())
    }

    /// The adjacency as a ``scipy.sparse.csr_array``.
    fn adjacency<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let (off, col, val) = self.inner.adjacency().csr_data();
        let sp = py.import("scipy.sparse")?;
        let np = py.import("numpy")?;
        let idx = |v: &[usize]| np.call_method1("asarray", (v.to_vec(), "int64"));
        let data = PyArray1::from_slice(py, val);
        let n = self.inner.n();
        sp.call_method1("csr_array", ((data, idx(col)?, idx(off)?), (n, n)))
    }

    /// The Laplacian ``L = D - A``: a dense numpy array up to the dense
    /// limit (3000 agents), above it a ``scipy.sparse.csr_array``.
    fn laplacian<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let n = self.inner.n();
        if n > satcons_core::graph::DENSE_LIMIT {
            let sp = py.import("scipy.sparse")?;
            let np = py.import("numpy")?;
            let deg = np.call_method1("asarray", (self.inner.degrees().to_vec(),))?;
            let d = sp.call_method1("diags_array", (deg,))?;
            let l = d.call_method1("__sub__", (self.adjacency(py)?,))?;
            return sp.call_method1("csr_array", (l,));
        }
        let l = self.inner.laplacian_dense().map_err(PyCoreError::from)?;
        // nalgebra is column-major: the transpose's storage is row-major L.
        let rows: Vec<f64> = l.transpose().as_slice().to_vec();
        Ok(PyArray1::from_vec(py, rows).reshape([n, n])?.into_any())
    }

    /// Whether the graph is connected (ignoring directions).
    fn is_connected(&self) -> bool {
        self.inner.is_connected()
    }

    /// Whether every agent reaches every other along edges.
    fn is_strongly_connected(&self) -> bool {
        self.inner.is_strongly_connected()
    }

    /// Laplacian eigenvalues of an undirected graph, ascending (the whole
    /// spectrum, dense: up to 3000 agents).
    fn laplacian_spectrum<'py>(&self, py: Python<'py>) -> CoreResult<Bound<'py, PyArray1<f64>>> {
        let ev = interruptible(py, || self.inner.laplacian_spectrum())?;
        Ok(PyArray1::from_vec(py, ev))
    }

    /// The ``k`` smallest Laplacian eigenvalues of an undirected graph,
    /// ascending (one zero per connected component first). Dense for small
    /// graphs, sparse shift-invert Lanczos for large ones; ``k`` is a whole
    /// number from 1 to ``n``.
    fn smallest_eigenvalues<'py>(
        &self,
        py: Python<'py>,
        k: &Bound<'_, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let k = convert::count("k", k)?;
        let ev =
            interruptible(py, || self.inner.smallest_eigenvalues(k)).map_err(PyCoreError::from)?;
        Ok(PyArray1::from_vec(py, ev))
    }

    /// The algebraic connectivity ``lambda_2`` (undirected graphs; 0 when
    /// disconnected), sparse for large graphs.
    fn algebraic_connectivity(&self, py: Python<'_>) -> CoreResult<f64> {
        Ok(interruptible(py, || self.inner.algebraic_connectivity())?)
    }

    /// The largest Laplacian eigenvalue (undirected graphs), sparse for
    /// large graphs.
    fn lambda_max(&self, py: Python<'_>) -> CoreResult<f64> {
        Ok(interruptible(py, || self.inner.lambda_max())?)
    }

    /// ``p`` with ``p^T L = 0`` and ``sum p = 1`` (strongly connected graphs;
    /// a sparse LU solve for large directed graphs).
    ///
    /// Example: the paper's Fig. 9 graph gives ``[0.0678, 0.0339, 0.2373, 0.1186, 0.2712, 0.2712]``.
    fn left_null_vector<'py>(&self, py: Python<'py>) -> CoreResult<Bound<'py, PyArray1<f64>>> {
        let p = interruptible(py, || self.inner.left_null_vector())?;
        Ok(PyArray1::from_vec(py, p))
    }

    fn __repr__(slf: &Bound<'_, Self>) -> String {
        python_repr(slf.as_any(), "graph_repr", || {
            let g = &slf.get().inner;
            format!(
                "Graph(n={}, num_edges={}, directed={})",
                g.n(),
                g.num_edges(),
                g.directed()
            )
        })
    }

    fn _repr_html_(slf: &Bound<'_, Self>) -> String {
        python_repr(slf.as_any(), "graph_html", || {
            "<pre>Graph</pre>".to_string()
        })
    }

    /// Pickles as the plain graph, with its labels and the seed of a random
    /// generator's graph.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
        let py = slf.py();
        let me = slf.get();
        if let Some(seed) = me.seed {
            // The graph without its seed, pickled as below, and the seed.
            let unseeded = PyGraph {
                inner: me.inner.clone(),
                labels: me.labels.clone(),
                seed: None,
            };
            let f = py.import("satcons._satcons")?.getattr("_with_seed")?;
            let args = (Bound::new(py, unseeded)?, seed).into_pyobject(py)?;
            return PyTuple::new(py, [f, args.into_any()]);
        }
        match &me.labels {
            None => reduce_json(py, "Graph", &me.inner)?.into_pyobject(py),
            Some(l) => {
                let plain = Bound::new(
                    py,
                    PyGraph {
                        inner: me.inner.clone(),
                        labels: None,
                        seed: None,
                    },
                )?;
                reduce_labelled(py.get_type::<PyGraph>(), plain.into_any(), l)
            }
        }
    }
}

/// `graph` with the seed of the random generator it came from: how a seeded
/// graph unpickles (see `Graph.__reduce__`).
#[pyfunction]
pub fn _with_seed(graph: &PyGraph, seed: u64) -> PyGraph {
    PyGraph {
        inner: graph.inner.clone(),
        labels: graph.labels.clone(),
        seed: Some(seed),
    }
}

impl PyGraph {
    /// An unpickled graph: through serde's `try_from`, i.e. the checking
    /// [`Graph::from_edges`] with its memory budget.
    pub fn from_json(s: &str) -> PyResult<Self> {
        Ok(PyGraph {
            inner: from_json(s)?,
            labels: None,
            seed: None,
        })
    }
}

/// A graph from a scipy.sparse adjacency: its index arrays checked before
/// scipy converts it (a malformed matrix must not crash scipy), copied to
/// CSR within the memory budget.
fn from_sparse_adjacency(
    py: Python<'_>,
    a: &Bound<'_, PyAny>,
    directed: bool,
) -> PyResult<PyGraph> {
    check_kind("the adjacency", a)?;
    let n = square(a)?;
    // scipy's CSR copy and ours each hold row offsets for n agents.
    limits::check(
        "a",
        limits::bytes::<usize>(n.saturating_add(1)).saturating_mul(5),
    )
    .map_err(PyCoreError::from)?;
    let format: String = a.getattr("format")?.extract()?;
    match format.as_str() {
        "csr" | "csc" => check_compressed(a, n, n)?,
        "bsr" => {
            let (r, c): (usize, usize) = a.getattr("blocksize")?.extract()?;
            if r == 0 || c == 0 || n % r != 0 || n % c != 0 {
                return Err(satcons_err(format!(
                    "the adjacency's blocksize ({r}, {c}) does not divide its shape"
                )));
            }
            check_compressed(a, n / r, n / c)?;
        }
        "coo" => check_coo(a, n)?,
        // dok, lil and dia convert through Python-level code.
        _ => {}
    }
    let csr = a.call_method0("tocsr")?;
    // A float copy: ours to change, and bool matrices cannot be subtracted.
    let mut csr = csr.call_method1("astype", ("float64",))?;
    csr.call_method0("sum_duplicates")?;
    csr.call_method0("eliminate_zeros")?;
    if !directed && data_len(&csr)? > 0 {
        let t = csr.getattr("T")?.call_method0("tocsr")?;
        let abs = |m: &Bound<'_, PyAny>| -> PyResult<f64> {
            m.call_method0("__abs__")?.call_method0("max")?.extract()
        };
        let gap = abs(&csr.call_method1("__sub__", (&t,))?)?;
        let scale = abs(&csr)?;
        if gap > 0.0 && gap <= SYMMETRY_ROUNDOFF * scale {
            warn_near_symmetric(py, gap, scale)?;
            csr = csr
                .call_method1("__add__", (&t,))?
                .call_method1("__mul__", (0.5,))?
                .call_method0("tocsr")?;
            csr.call_method0("sum_duplicates")?;
            csr.call_method0("eliminate_zeros")?;
        }
    }
    let nnz = data_len(&csr)?;
    limits::check(
        "a",
        limits::bytes::<usize>(nnz.saturating_add(n).saturating_add(1))
            .saturating_add(limits::bytes::<f64>(nnz)),
    )
    .map_err(PyCoreError::from)?;
    let to_usize = |v: Vec<i64>| -> Vec<usize> {
        // Checked non-negative above (and by scipy's conversion).
        v.into_iter()
            .map(|x| usize::try_from(x).unwrap_or(usize::MAX))
            .collect()
    };
    let indptr = to_usize(index_array(&csr, "indptr")?);
    let indices = to_usize(index_array(&csr, "indices")?);
    let data: Vec<f64> = attr_vec(&csr, "data", "float64")?;
    Ok(build(py, || {
        Graph::from_csr(n, &indptr, &indices, &data, directed)
    })?)
}

/// A graph from a dense 2-D array of real numbers, within the memory budget.
fn from_dense_adjacency(py: Python<'_>, a: &Bound<'_, PyAny>, directed: bool) -> PyResult<PyGraph> {
    let np = py.import("numpy")?;
    let arr = np.call_method1("asarray", (a,)).map_err(|e| {
        satcons_err(format!(
            "the adjacency must be a 2-D array or a scipy.sparse matrix, got {} ({e})",
            type_name(a)
        ))
    })?;
    check_kind("the adjacency", &arr)?;
    let n = square(&arr)?;
    let cells = n
        .checked_mul(n)
        .ok_or_else(|| satcons_err(format!("adjacency of {n}x{n} is too large")))?;
    limits::check("a", limits::bytes::<f64>(cells).saturating_mul(2)).map_err(PyCoreError::from)?;
    let arr = np.call_method1("ascontiguousarray", (arr, "float64"))?;
    let flat: PyReadonlyArray1<'_, f64> = np.call_method1("ravel", (arr,))?.extract()?;
    let flat = flat
        .as_slice()
        .map_err(|_| satcons_err("adjacency is not contiguous"))?;
    let mut m = DMatrix::from_row_slice(n, n, flat);
    if !directed {
        let (mut gap, mut scale) = (0.0f64, 0.0f64);
        for j in 0..n {
            for i in 0..n {
                scale = scale.max(m[(i, j)].abs());
                gap = gap.max((m[(i, j)] - m[(j, i)]).abs());
            }
        }
        if gap > 0.0 && gap <= SYMMETRY_ROUNDOFF * scale {
            warn_near_symmetric(py, gap, scale)?;
            m = (&m + m.transpose()) * 0.5;
        }
    }
    Ok(build(py, || Graph::from_dense(&m, directed))?)
}
