//! `satcons.Graph`.

use nalgebra::DMatrix;
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1};

/// A numpy attribute of `obj` as a vector of `T`.
fn attr_vec<T: numpy::Element + Copy>(
    obj: &Bound<'_, PyAny>,
    name: &str,
    dtype: &str,
) -> PyResult<Vec<T>> {
    let arr = obj.getattr(name)?.call_method1("astype", (dtype,))?;
    let arr: PyReadonlyArray1<'_, T> = arr.extract()?;
    Ok(arr
        .as_slice()
        .map_err(|_| satcons_err(format!("{name} is not contiguous")))?
        .to_vec())
}
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use satcons_core::graph::Graph;

use crate::convert::{from_json, reduce_json, Reduce};
use crate::error::{satcons_err, CoreResult};

/// A weighted graph over agents ``0..n-1``. An edge ``(i, j, w)`` means agent
/// ``i`` listens to agent ``j`` with weight ``w`` (``a_ij = w``); undirected
/// edges also set ``a_ji``.
///
/// Example::
///
///     >>> import satcons as sc
///     >>> g = sc.Graph.from_edges(3, [(0, 1), (1, 2, 0.5)])
///     >>> g.num_edges, g.is_connected()
///     (2, True)
#[pyclass(name = "Graph", module = "satcons._satcons", frozen, eq)]
#[derive(Clone, PartialEq)]
pub struct PyGraph {
    pub inner: Graph,
}

fn edge_triples(edges: &Bound<'_, PyAny>) -> PyResult<Vec<(usize, usize, f64)>> {
    let mut out = Vec::new();
    for (k, item) in edges.try_iter()?.enumerate() {
        let item = item?;
        let t = item
            .cast::<PyTuple>()
            .ok()
            .map(|t| t.to_owned())
            .or_else(|| {
                item.extract::<Vec<Bound<'_, PyAny>>>()
                    .ok()
                    .map(|v| PyTuple::new(item.py(), v).expect("tuple"))
            });
        let bad = || {
            satcons_err(format!(
                "edges[{k}] must be (i, j) or (i, j, w), got {item}"
            ))
        };
        let t = t.ok_or_else(bad)?;
        let idx = |p: usize| -> PyResult<usize> {
            t.get_item(p)?
                .extract::<i64>()
                .ok()
                .filter(|&v| v >= 0)
                .map(|v| v as usize)
                .ok_or_else(|| {
                    satcons_err(format!(
                        "edges[{k}]: endpoint {} must be a non-negative integer",
                        p + 1
                    ))
                })
        };
        match t.len() {
            2 => out.push((idx(0)?, idx(1)?, 1.0)),
            3 => {
                let w = t.get_item(2)?.extract::<f64>().map_err(|_| bad())?;
                out.push((idx(0)?, idx(1)?, w));
            }
            _ => return Err(bad()),
        }
    }
    Ok(out)
}

#[pymethods]
impl PyGraph {
    /// Builds a graph from ``(i, j)`` or ``(i, j, w)`` edges.
    ///
    /// Example: ``sc.Graph.from_edges(3, [(0, 1), (1, 2, 0.5)], directed=False)``
    #[staticmethod]
    #[pyo3(signature = (n, edges, directed = false))]
    fn from_edges(n: usize, edges: &Bound<'_, PyAny>, directed: bool) -> PyResult<Self> {
        let e = edge_triples(edges)?;
        Ok(PyGraph {
            inner: CoreResult::from(Graph::from_edges(n, &e, directed).map_err(Into::into))?,
        })
    }

    /// From a numpy 2-D array or a scipy.sparse matrix with ``A[i, j] = a_ij``.
    /// ``directed=None``: directed exactly when ``A`` is not symmetric.
    ///
    /// Example: ``sc.Graph.from_adjacency(np.array([[0, 1], [1, 0]]))``
    #[staticmethod]
    #[pyo3(signature = (a, directed = None))]
    fn from_adjacency(
        py: Python<'_>,
        a: &Bound<'_, PyAny>,
        directed: Option<bool>,
    ) -> PyResult<Self> {
        let sparse = py.import("scipy.sparse").ok();
        let is_sparse = match &sparse {
            Some(sp) => sp.call_method1("issparse", (a,))?.extract::<bool>()?,
            None => false,
        };
        if is_sparse {
            let csr = a.call_method0("tocsr")?;
            let csr = csr.call_method0("copy")?;
            csr.call_method0("sum_duplicates")?;
            let shape: (usize, usize) = csr.getattr("shape")?.extract()?;
            if shape.0 != shape.1 {
                return Err(satcons_err(format!(
                    "adjacency is {}x{}, it must be square",
                    shape.0, shape.1
                )));
            }
            let indptr: Vec<usize> = attr_vec::<i64>(&csr, "indptr", "int64")?
                .into_iter()
                .map(|v| v as usize)
                .collect();
            let indices: Vec<usize> = attr_vec::<i64>(&csr, "indices", "int64")?
                .into_iter()
                .map(|v| v as usize)
                .collect();
            let data: Vec<f64> = attr_vec(&csr, "data", "float64")?;
            let directed = match directed {
                Some(d) => d,
                None => {
                    let diff = csr.call_method1("__sub__", (csr.getattr("T")?,))?;
                    diff.call_method0("count_nonzero")?.extract::<usize>()? > 0
                }
            };
            let g = Graph::from_csr(shape.0, &indptr, &indices, &data, directed);
            return Ok(PyGraph {
                inner: CoreResult::from(g.map_err(Into::into))?,
            });
        }
        let np = py.import("numpy")?;
        let arr = np.call_method1("asarray", (a, "float64"))?;
        let nd: usize = arr.getattr("ndim")?.extract()?;
        if nd != 2 {
            return Err(satcons_err(format!("adjacency must be 2-D, got {nd}-D")));
        }
        let shape: (usize, usize) = arr.getattr("shape")?.extract()?;
        if shape.0 != shape.1 {
            return Err(satcons_err(format!(
                "adjacency is {}x{}, it must be square",
                shape.0, shape.1
            )));
        }
        let flat: PyReadonlyArray1<'_, f64> = np.call_method1("ravel", (arr,))?.extract()?;
        let flat = flat
            .as_slice()
            .map_err(|_| satcons_err("adjacency is not contiguous"))?;
        let m = DMatrix::from_row_slice(shape.0, shape.1, flat);
        let directed = directed.unwrap_or_else(|| m != m.transpose());
        Ok(PyGraph {
            inner: CoreResult::from(Graph::from_dense(&m, directed).map_err(Into::into))?,
        })
    }

    /// From a networkx graph; nodes are numbered in ``G.nodes`` order and
    /// edges without the ``weight`` attribute (or all, with ``weight=None``)
    /// get weight 1.
    ///
    /// Example: ``sc.Graph.from_networkx(nx.path_graph(4))``
    #[staticmethod]
    #[pyo3(signature = (g, weight = Some("weight")), text_signature = "(g, weight='weight')")]
    fn from_networkx(g: &Bound<'_, PyAny>, weight: Option<&str>) -> PyResult<Self> {
        let directed: bool = g.call_method0("is_directed")?.extract()?;
        let nodes: Vec<Bound<'_, PyAny>> =
            g.getattr("nodes")?.try_iter()?.collect::<PyResult<_>>()?;
        let index = PyDict::new(g.py());
        for (k, node) in nodes.iter().enumerate() {
            index.set_item(node, k)?;
        }
        let position = |node: &Bound<'_, PyAny>| -> PyResult<usize> {
            index
                .get_item(node)?
                .ok_or_else(|| satcons_err(format!("edge endpoint {node} is not a node")))?
                .extract()
        };
        let mut edges = Vec::new();
        match weight {
            Some(w) => {
                let kwargs = PyDict::new(g.py());
                kwargs.set_item("data", w)?;
                kwargs.set_item("default", 1.0)?;
                for e in g.call_method("edges", (), Some(&kwargs))?.try_iter()? {
                    let (u, v, w): (Bound<'_, PyAny>, Bound<'_, PyAny>, f64) = e?.extract()?;
                    edges.push((position(&u)?, position(&v)?, w));
                }
            }
            None => {
                for e in g.call_method0("edges")?.try_iter()? {
                    let (u, v): (Bound<'_, PyAny>, Bound<'_, PyAny>) = e?.extract()?;
                    edges.push((position(&u)?, position(&v)?, 1.0));
                }
            }
        }
        let g = Graph::from_edges(nodes.len(), &edges, directed);
        Ok(PyGraph {
            inner: CoreResult::from(g.map_err(Into::into))?,
        })
    }

    /// A networkx ``Graph`` (or ``DiGraph``) with ``weight`` edge attributes.
    fn to_networkx<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let nx = py.import("networkx")?;
        let g = nx.call_method0(if self.inner.directed() {
            "DiGraph"
        } else {
            "Graph"
        })?;
        g.call_method1(
            "add_nodes_from",
            (pyo3::types::PyRange::new(py, 0, self.inner.n() as isize)?,),
        )?;
        let kwargs = PyDict::new(py);
        for (i, j, w) in self.inner.edges() {
            kwargs.set_item("weight", w)?;
            g.call_method("add_edge", (i, j), Some(&kwargs))?;
        }
        Ok(g)
    }

    /// The complete graph on ``n`` agents.
    #[staticmethod]
    fn complete(n: usize) -> CoreResult<Self> {
        Ok(PyGraph {
            inner: Graph::complete(n)?,
        })
    }

    /// The path ``0 - 1 - ... - (n-1)``.
    #[staticmethod]
    fn path(n: usize) -> CoreResult<Self> {
        Ok(PyGraph {
            inner: Graph::path(n)?,
        })
    }

    /// A ring, each agent joined to its ``k`` nearest neighbours on each side.
    #[staticmethod]
    #[pyo3(signature = (n, k = 1))]
    fn ring(n: usize, k: usize) -> CoreResult<Self> {
        Ok(PyGraph {
            inner: Graph::ring(n, k)?,
        })
    }

    /// The star with centre 0.
    #[staticmethod]
    fn star(n: usize) -> CoreResult<Self> {
        Ok(PyGraph {
            inner: Graph::star(n)?,
        })
    }

    /// Erdős–Rényi G(n, p) from ``seed`` (the same graph on every platform).
    #[staticmethod]
    #[pyo3(signature = (n, p, seed = 0))]
    fn erdos_renyi(n: usize, p: f64, seed: u64) -> CoreResult<Self> {
        Ok(PyGraph {
            inner: Graph::erdos_renyi(n, p, seed)?,
        })
    }

    /// A uniformly drawn simple ``d``-regular graph.
    #[staticmethod]
    #[pyo3(signature = (n, d, seed = 0))]
    fn random_regular(n: usize, d: usize, seed: u64) -> CoreResult<Self> {
        Ok(PyGraph {
            inner: Graph::random_regular(n, d, seed)?,
        })
    }

    /// Watts–Strogatz: a ring with ``k`` neighbours per side, edges rewired
    /// with probability ``beta``.
    #[staticmethod]
    #[pyo3(signature = (n, k, beta, seed = 0))]
    fn watts_strogatz(n: usize, k: usize, beta: f64, seed: u64) -> CoreResult<Self> {
        Ok(PyGraph {
            inner: Graph::watts_strogatz(n, k, beta, seed)?,
        })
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

    /// The Laplacian ``L = D - A`` as a dense numpy array.
    fn laplacian<'py>(&self, py: Python<'py>) -> CoreResult<Bound<'py, PyArray2<f64>>> {
        let l = self.inner.laplacian_dense()?;
        let n = self.inner.n();
        // nalgebra is column-major: the transpose's storage is row-major L.
        let rows: Vec<f64> = l.transpose().as_slice().to_vec();
        Ok(PyArray1::from_vec(py, rows).reshape([n, n]).expect("n*n"))
    }

    /// Whether the graph is connected (ignoring directions).
    fn is_connected(&self) -> bool {
        self.inner.is_connected()
    }

    /// Whether every agent reaches every other along edges.
    fn is_strongly_connected(&self) -> bool {
        self.inner.is_strongly_connected()
    }

    /// Laplacian eigenvalues of an undirected graph, ascending.
    fn laplacian_spectrum<'py>(&self, py: Python<'py>) -> CoreResult<Bound<'py, PyArray1<f64>>> {
        Ok(PyArray1::from_vec(py, self.inner.laplacian_spectrum()?))
    }

    /// The algebraic connectivity ``lambda_2`` (undirected graphs).
    fn algebraic_connectivity(&self) -> CoreResult<f64> {
        Ok(self.inner.algebraic_connectivity()?)
    }

    /// The largest Laplacian eigenvalue (undirected graphs).
    fn lambda_max(&self) -> CoreResult<f64> {
        Ok(self.inner.lambda_max()?)
    }

    /// ``p`` with ``p^T L = 0`` and ``sum p = 1`` (strongly connected graphs).
    ///
    /// Example: the paper's Fig. 9 graph gives ``[0.0678, 0.0339, 0.2373, 0.1186, 0.2712, 0.2712]``.
    fn left_null_vector<'py>(&self, py: Python<'py>) -> CoreResult<Bound<'py, PyArray1<f64>>> {
        Ok(PyArray1::from_vec(py, self.inner.left_null_vector()?))
    }

    fn __repr__(&self) -> String {
        format!(
            "Graph(n={}, num_edges={}, directed={})",
            self.inner.n(),
            self.inner.num_edges(),
            if self.inner.directed() {
                "True"
            } else {
                "False"
            }
        )
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Reduce<'py>> {
        reduce_json(py, "Graph", &self.inner)
    }
}

impl PyGraph {
    pub fn from_json(s: &str) -> PyResult<Self> {
        Ok(PyGraph {
            inner: from_json(s)?,
        })
    }
}
