//! Graph families by name (`satcons_core::generator`), for the convergence
//! study: the same families, parameters and defaults as scenario files.

use pyo3::prelude::*;
use pyo3::types::PyDict;
use satcons_core::generator::{families, Generator, Params};

use crate::convert::{self, real};
use crate::error::PyCoreError;
use crate::graph::PyGraph;
use crate::interrupt::interruptible;

/// The graph of the family ``family`` with size ``n`` (agents; the side for
/// ``grid``) and the parameters given (``None``: the family's default). A
/// parameter the family does not take is an error naming it.
#[pyfunction]
#[pyo3(signature = (family, n, k = None, d = None, p = None, seed = None))]
pub fn _generate(
    py: Python<'_>,
    family: &str,
    n: &Bound<'_, PyAny>,
    k: Option<&Bound<'_, PyAny>>,
    d: Option<&Bound<'_, PyAny>>,
    p: Option<&Bound<'_, PyAny>>,
    seed: Option<&Bound<'_, PyAny>>,
) -> PyResult<PyGraph> {
    let params = Params {
        k: k.map(|k| convert::count("k", k)).transpose()?,
        d: d.map(|d| convert::count("d", d)).transpose()?,
        p: p.map(|p| real("p", p)).transpose()?,
        seed: seed.map(|s| convert::seed("seed", s)).transpose()?,
    };
    let g = Generator::from_parts(family, convert::count("n", n)?, params).map_err(PyCoreError)?;
    let graph = interruptible(py, || g.build()).map_err(PyCoreError)?;
    Ok(PyGraph {
        inner: graph,
        labels: None,
        seed: g.seed(),
    })
}

/// The families as ``{name: (parameters besides n, description)}``, in
/// the order the documentation lists them.
#[pyfunction]
pub fn _generator_families(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let out = PyDict::new(py);
    for f in families() {
        out.set_item(f.name, (f.params.to_vec(), f.about))?;
    }
    Ok(out)
}
