//! `satcons.RadialSaturation`: the norm saturation of agents in `R^d`.

use numpy::{PyArray1, PyReadonlyArray1};
use pyo3::prelude::*;
use satcons_core::model::vector::VectorOutput;
use satcons_core::saturation::Levels;

use crate::convert::{from_json, reduce_json, Reduce};
use crate::error::{satcons_err, PyCoreError, SaturationError};
use crate::saturation::{levels_of, levels_to_py, sat_err};

/// Radial (norm) saturation of agents in ``R^d``:
/// ``y_i = x_i * min(1, s_i / ||x_i||_2)``, the projection onto the ball of
/// radius ``s_i``. For ``sc.SingleIntegrator(graph, sat, dim=d)`` with
/// ``d >= 2``; no theorem of the paper covers it.
///
/// Example: ``sc.RadialSaturation(1.0)([3.0, 4.0])`` is ``[0.6, 0.8]``.
#[pyclass(name = "RadialSaturation", module = "satcons._satcons", frozen, eq)]
#[derive(Clone, PartialEq)]
pub struct PyRadialSaturation {
    pub inner: VectorOutput,
}

#[pymethods]
impl PyRadialSaturation {
    #[new]
    fn new(levels: &Bound<'_, PyAny>) -> PyResult<Self> {
        let l = levels_of("levels", levels)?;
        let inner = VectorOutput::radial(l).map_err(sat_err)?;
        Ok(PyRadialSaturation { inner })
    }

    /// The radius (radii) ``s``.
    #[getter]
    fn levels(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        levels_to_py(py, self.levels_ref())
    }

    /// ``y = x * min(1, s / ||x||)`` for one agent's state ``x`` (a 1-D
    /// array of real numbers), with the radius of ``agent`` (default 0).
    #[pyo3(signature = (x, agent = None))]
    fn __call__<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        agent: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let agent = agent.map_or(Ok(0), |a| crate::convert::count("agent", a))?;
        let np = py.import("numpy")?;
        let a = np.call_method1("asarray", (x,))?;
        let kind: String = a.getattr("dtype")?.getattr("kind")?.extract()?;
        if !matches!(kind.as_str(), "i" | "u" | "f") {
            return Err(satcons_err(format!(
                "x must be a 1-D array of real numbers, got dtype {}",
                a.getattr("dtype")?.str()?
            )));
        }
        let arr: PyReadonlyArray1<'_, f64> = np
            .call_method1("ascontiguousarray", (a, "float64"))?
            .extract()
            .map_err(|_| satcons_err("x must be a 1-D array of real numbers"))?;
        let x = arr
            .as_slice()
            .map_err(|_| satcons_err("x must be a contiguous 1-D array"))?;
        if let Some(k) = x.iter().position(|v| !v.is_finite()) {
            return Err(crate::error::StateError::new_err(format!(
                "x[{k}] = {} is not finite; a radial saturation takes finite states",
                x[k]
            )));
        }
        let s = self.levels_ref().get(agent);
        if s.is_nan() {
            return Err(SaturationError::new_err(format!(
                "agent {agent} is out of range for these radii"
            )));
        }
        let mut y = satcons_core::limits::vec_of("y", x.len(), 0.0).map_err(PyCoreError::from)?;
        satcons_core::model::vector::project(s, x, &mut y);
        Ok(PyArray1::from_vec(py, y))
    }

    /// Number of agents it is built for (``None``: any).
    #[getter]
    fn n(&self) -> Option<usize> {
        match self.levels_ref() {
            Levels::Uniform(_) => None,
            Levels::PerAgent(v) => Some(v.len()),
        }
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Reduce<'py>> {
        reduce_json(py, "RadialSaturation", &self.inner)
    }

    fn __repr__(&self) -> String {
        match self.levels_ref() {
            Levels::Uniform(s) => format!("RadialSaturation({s})"),
            Levels::PerAgent(v) => format!("RadialSaturation({v:?})"),
        }
    }
}

impl PyRadialSaturation {
    fn levels_ref(&self) -> &Levels {
        match &self.inner {
            VectorOutput::Radial { levels } => levels,
            VectorOutput::Componentwise { .. } => unreachable!("built radial"),
        }
    }

    /// Back from its pickled JSON, through the constructor's checks.
    pub fn from_json(s: &str) -> PyResult<Self> {
        let inner: VectorOutput = from_json(s)?;
        let VectorOutput::Radial { levels } = inner else {
            return Err(satcons_err("not a radial saturation"));
        };
        Ok(PyRadialSaturation {
            inner: VectorOutput::radial(levels).map_err(sat_err)?,
        })
    }
}
