//! `simulate`, `predict`, `sweep` and scenario loading: argument conversion,
//! the GIL released around the numerics, results handed over as numpy arrays.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::Duration;

use numpy::{PyArray1, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use satcons_core::batch::{run_batch_with, solve_until_settled, BatchOptions};
use satcons_core::interrupt::Poll;
use satcons_core::limits;
use satcons_core::model::Model;
use satcons_core::ode::{solve, DenseOutput, OdeSystem, StopReason};
use satcons_core::scenario::{LoadOptions, Scenario};
use satcons_core::theory::predict;
use satcons_core::verdict::{judge_run, judge_solution, spread, Judgement, Verdict};

use crate::convert::{array2, type_name, vec1, vec2};
use crate::error::{satcons_err, PyCoreError};
use crate::interrupt::{self, interruptible};
use crate::model::{model_of, model_to_py};
use crate::options::{options_arg, options_to_py};

/// The dense output of a run: call it with a time or an array of times.
///
/// Example: ``res.sol(2.5)`` or ``res.sol(np.linspace(0, 10, 101))``
#[pyclass(name = "DenseSolution", module = "satcons._satcons", frozen)]
pub struct PyDense {
    inner: DenseOutput,
}

#[pymethods]
impl PyDense {
    /// The state at ``t`` (shape ``(dim,)``) or at each of ``t`` (``(dim, len(t))``).
    ///
    /// The output (``8 * dim * len(t)`` bytes) is checked against the memory
    /// budget first, naming ``t``; many times are evaluated without the GIL
    /// and stop on Ctrl-C.
    fn __call__<'py>(&self, py: Python<'py>, t: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let dim = self.inner.dim();
        if let Ok(t) = t.extract::<f64>() {
            let v = self.inner.interpolate(t).map_err(PyCoreError::from)?;
            return Ok(PyArray1::from_vec(py, v).into_any());
        }
        let np = py.import("numpy")?;
        let bad = |_| {
            satcons_err(format!(
                "t must be a real number or a 1-D array of real numbers, got {}",
                crate::convert::type_name(t)
            ))
        };
        if np.call_method1("iscomplexobj", (t,))?.is_truthy()? {
            return Err(bad(()));
        }
        let ts: PyReadonlyArray1<'_, f64> = np
            .call_method1("ascontiguousarray", (t, "float64"))
            .map_err(|_| bad(()))?
            .extract()
            .map_err(|_| bad(()))?;
        let ts = ts.as_slice().map_err(|_| bad(()))?;
        let cells = ts.len().saturating_mul(dim);
        let dense = &self.inner;
        let out = interruptible(py, || -> satcons_core::Result<Vec<f64>> {
            let mut out = limits::vec_of("t", cells, 0.0)?;
            let mut poll = Poll::new();
            for (k, &tk) in ts.iter().enumerate() {
                poll.check("dense output")?;
                dense.interpolate_into(tk, &mut out[k * dim..(k + 1) * dim])?;
            }
            Ok(out)
        })
        .map_err(PyCoreError::from)?;
        array2(py, out, ts.len(), dim)?.getattr("T")
    }

    /// ``(t_min, t_max)`` covered.
    #[getter]
    fn span(&self) -> (f64, f64) {
        self.inner.span()
    }

    fn __repr__(&self) -> String {
        let (t0, t1) = self.inner.span();
        format!(
            "DenseSolution(dim={}, span=({t0}, {t1}), {} steps)",
            self.inner.dim(),
            self.inner.times().len().saturating_sub(1)
        )
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Reduced<'py>> {
        let f = py
            .import("satcons._satcons")?
            .getattr("_dense_from_parts")?;
        let t = PyArray1::from_slice(py, self.inner.times());
        let c = PyArray1::from_slice(py, self.inner.coefficients());
        Ok((f, (self.inner.dim(), t, c)))
    }
}

/// What `DenseSolution.__reduce__` returns: the rebuilder and its arguments.
type Reduced<'py> = (
    Bound<'py, PyAny>,
    (usize, Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>),
);

/// Rebuilds a pickled `DenseSolution`, through the same checks as any
/// (sizes with checked arithmetic, times in order, copies within the budget).
#[pyfunction]
pub fn _dense_from_parts(
    dim: &Bound<'_, PyAny>,
    t: PyReadonlyArray1<'_, f64>,
    coeffs: PyReadonlyArray1<'_, f64>,
) -> PyResult<PyDense> {
    let dim = crate::convert::count("dim", dim)?;
    let copy = |name: &str, a: &PyReadonlyArray1<'_, f64>| -> PyResult<Vec<f64>> {
        let s = a
            .as_slice()
            .map_err(|_| satcons_err(format!("{name} must be a contiguous 1-D float64 array")))?;
        let mut v = limits::with_capacity(name, s.len()).map_err(PyCoreError::from)?;
        v.extend_from_slice(s);
        Ok(v)
    };
    let inner = DenseOutput::from_parts(dim, copy("t", &t)?, copy("coeffs", &coeffs)?)
        .map_err(PyCoreError::from)?;
    Ok(PyDense { inner })
}

/// A run's span `(t0, t1)` as the Python layer passes it; `t1 = None`
/// runs until settled, to a horizon from the network.
type Span = (f64, Option<f64>);

/// Integrates a model over `span`; the Python `satcons.simulate` wraps
/// this. `options` holds the solver options by name (see
/// `default_options`); `progress(t, t_end)`, if given, is called once
/// before the run and then at most ten times a second with the time reached.
#[pyfunction]
#[pyo3(signature = (model, x0, span, t_eval, options, progress))]
pub fn _simulate<'py>(
    py: Python<'py>,
    model: &Bound<'py, PyAny>,
    x0: &Bound<'py, PyAny>,
    span: Span,
    t_eval: Option<PyReadonlyArray1<'py, f64>>,
    options: Option<Bound<'py, PyDict>>,
    progress: Option<Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let (t0, t1) = span;
    let m = model_arg(model)?;
    let x0 = state_arg("x0", m, x0)?;
    let mut opts = options_arg(options.as_ref(), m.dim())?;
    if let Some(t) = &t_eval {
        // The output holds a state and a time per point: refuse a t_eval
        // whose output cannot fit before copying it.
        let points = t.as_array().len();
        let bytes = points
            .saturating_mul(m.dim().saturating_add(1))
            .saturating_mul(8);
        if bytes > opts.budget() {
            return Err(PyCoreError(satcons_core::Error::Ode(
                satcons_core::ode::Error::MemoryBudget {
                    what: "t_eval".into(),
                    bytes,
                    budget: opts.budget(),
                },
            ))
            .into());
        }
    }
    opts.output.t_eval = t_eval.map(|t| vec1("t_eval", &t)).transpose()?;
    // Without a span the run goes until settled, to a horizon from the
    // network; checked (and the horizon refused) before the progress bar.
    let horizon = match t1 {
        Some(t1) => (t0, t1),
        None => {
            satcons_core::batch::settled_span(m, &x0, t0, &opts, None)
                .map_err(|e| {
                    satcons_err(format!(
                    "simulate cannot choose a horizon for this model ({e}); give an explicit t_span"
                ))
                })?
                .0
        }
    };
    if let Some(cb) = &progress {
        cb.call1((horizon.0, horizon.1))?;
    }
    let report = progress.map(Bound::unbind);
    let (sol, span, judgement, message, opts) = if t1.is_some() {
        let sol = interrupt::interruptible_reporting(py, report, horizon.1, || {
            solve(m, horizon, &x0, &opts)
        })
        .map_err(PyCoreError::from)?;
        let steady = matches!(sol.status, StopReason::SteadyState { .. });
        let j = judge_solution(m, &sol, (opts.rtol, opts.atol), None, steady)
            .map_err(PyCoreError::from)?;
        let message = sol.status.message();
        (sol, horizon, j, message, opts)
    } else {
        let run = interrupt::interruptible_reporting(py, report, horizon.1, || {
            solve_until_settled(m, &x0, t0, &opts)
        })
        .map_err(PyCoreError::from)?;
        let message = run.message();
        (run.solution, run.span, run.judgement, message, run.options)
    };
    let method = sol.method();
    // Settled means decided: an undecided verdict is never settled.
    let settled = judgement.verdict != Verdict::Undecided;
    let mut warnings = sol.warnings;
    if !settled {
        warnings.push(unsettled_warning(sol.t_final, &judgement));
    }
    let out = PyDict::new(py);
    out.set_item("t_span", span)?;
    out.set_item("options", options_to_py(py, &opts)?)?;
    out.set_item("settled", settled)?;
    // Ctrl-C: the run keeps what it computed; `simulate` raises the
    // signal's exception with the partial result attached.
    let stopped_by = matches!(sol.status, StopReason::Interrupted { .. })
        .then(|| interrupt::take("simulate").into_value(py));
    out.set_item("interrupt", stopped_by)?;
    let k = sol.t.len();
    let dim = sol.dim;
    out.set_item("t", PyArray1::from_vec(py, sol.t))?;
    out.set_item("y", array2(py, sol.y, k, dim)?.getattr("T")?)?;
    out.set_item("t_final", sol.t_final)?;
    out.set_item("x_final", PyArray1::from_vec(py, sol.x_final))?;
    out.set_item("nfev", sol.stats.nfev)?;
    out.set_item("nstep", sol.stats.nstep)?;
    out.set_item("naccept", sol.stats.naccept)?;
    out.set_item("nreject", sol.stats.nreject)?;
    out.set_item("nbreakpoints", sol.stats.nbreakpoints)?;
    out.set_item("nkinks", sol.stats.nkinks)?;
    out.set_item("nstiff", sol.stats.nstiff)?;
    out.set_item("nlinear", sol.stats.nlinear)?;
    out.set_item("nmatvec", sol.stats.nmatvec)?;
    out.set_item("njev", sol.stats.njev)?;
    out.set_item("nlu", sol.stats.nlu)?;
    out.set_item("ncorrected", sol.stats.ncorrected)?;
    out.set_item("method", method)?;
    out.set_item("linear_from", sol.linear_from)?;
    out.set_item("status", sol.status.code())?;
    out.set_item("message", message)?;
    out.set_item("success", sol.status.success())?;
    let inv = PyDict::new(py);
    for (name, amount) in sol.invariants.summary() {
        inv.set_item(name, amount)?;
    }
    out.set_item("invariants", inv)?;
    out.set_item("warnings", warnings)?;
    match sol.dense {
        Some(dense) => out.set_item("sol", Py::new(py, PyDense { inner: dense })?)?,
        None => out.set_item("sol", py.None())?,
    }
    Ok(out)
}

/// A judgement as the dict `satcons.Judgement` is built from.
fn judgement_dict<'py>(py: Python<'py>, j: Judgement) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("verdict", j.verdict.label())?;
    d.set_item("spread", j.spread)?;
    d.set_item("tol", j.tol)?;
    d.set_item("noise", j.noise)?;
    d.set_item("rate", j.rate)?;
    d.set_item("time_needed", j.time_needed)?;
    d.set_item("reason", j.reason)?;
    Ok(d)
}

/// The verdict on a run's output (`t`, `y` of shape `(len(t), dim)`, solved
/// at `rtol`, `atol`) against `tol` (`None`: the default from the solver's
/// accuracy); `steady`: the run stopped at a steady state.
/// `SimulationResult.verdict` wraps this.
#[pyfunction]
#[pyo3(signature = (model, t, y, accuracy, tol, steady))]
pub fn _judge<'py>(
    py: Python<'py>,
    model: &Bound<'py, PyAny>,
    t: PyReadonlyArray1<'py, f64>,
    y: PyReadonlyArray2<'py, f64>,
    accuracy: (f64, f64),
    tol: Option<f64>,
    steady: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let (rtol, atol) = accuracy;
    let m = model_arg(model)?;
    let t = vec1("t", &t)?;
    let (_, _, y) = vec2("y", &y)?;
    let j = judge_run(m, &t, &y, rtol, atol, tol, steady).map_err(PyCoreError::from)?;
    judgement_dict(py, j)
}

/// The model argument, or a `SatconsError` naming it.
fn model_arg<'a>(model: &'a Bound<'_, PyAny>) -> PyResult<&'a Model> {
    model_of(model).map_err(|_| {
        satcons_err(format!(
            "model must be a sc.SingleIntegrator or sc.DoubleIntegrator, got {}",
            type_name(model)
        ))
    })
}

/// A state argument of `m`, flat (see [`crate::convert::state`]).
fn state_arg(name: &'static str, m: &Model, x: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
    Ok(crate::convert::state(name, m, x)?.0)
}

/// The warning for a run whose verdict is undecided: why, and what would
/// decide it (the judgement's reason says both).
fn unsettled_warning(t_final: f64, j: &Judgement) -> String {
    format!(
        "the run ended unsettled at t = {t_final}, without a verdict: {}",
        j.reason
    )
}

/// What the theory predicts; the Python `satcons.predict` wraps this.
#[pyfunction]
pub fn _predict<'py>(
    py: Python<'py>,
    model: &Bound<'py, PyAny>,
    x0: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyDict>> {
    let m = model_arg(model)?;
    let x0 = state_arg("x0", m, x0)?;
    let p = interruptible(py, || predict(m, &x0)).map_err(PyCoreError::from)?;
    let out = PyDict::new(py);
    out.set_item("theorem", p.theorem.map(|t| t.label()))?;
    out.set_item("consensus", p.consensus)?;
    out.set_item("decision_value", p.decision_value)?;
    out.set_item("limit", p.limit.map(|l| PyArray1::from_vec(py, l)))?;
    out.set_item("reason", p.reason)?;
    out.set_item("components", crate::vector::components(py, m, &x0)?)?;
    Ok(out)
}

/// Spread (max - min) of positions, and velocities for double integrators.
#[pyfunction]
pub fn _spread(model: &Bound<'_, PyAny>, x: &Bound<'_, PyAny>) -> PyResult<f64> {
    let m = model_arg(model)?;
    Ok(spread(m, &state_arg("x", m, x)?))
}

/// `p . x` (single integrators; `mean x` when undirected) or `mean v`
/// (double integrators) at `x`: what the decision value refers to.
#[pyfunction]
pub fn _decision_value(model: &Bound<'_, PyAny>, x: &Bound<'_, PyAny>) -> PyResult<Option<f64>> {
    let m = model_arg(model)?;
    Ok(m.decision_value(&state_arg("x", m, x)?))
}

/// A sweep's settings as the Python layer checks them (the dict of
/// `satcons._sweep._options`): the solver options by name, the consensus
/// tolerance and the worker threads, as in [`BatchOptions`].
#[derive(FromPyObject)]
#[pyo3(from_item_all)]
pub struct SweepSettings<'py> {
    options: Option<Bound<'py, PyDict>>,
    consensus_tol: Option<f64>,
    threads: Option<usize>,
}

/// Runs a batch over `span`; the Python `satcons.sweep` wraps this.
/// `progress(done)` is called about ten times a second. Ctrl-C (or an
/// exception from `progress`) stops the runs in progress within about 0.1 s
/// and cancels the rest; the result then carries the exception under
/// `"interrupt"`, for `sweep` to raise with the partial result attached.
#[pyfunction]
#[pyo3(signature = (model, x0s, span, settings, progress))]
pub fn _sweep<'py>(
    py: Python<'py>,
    model: &Bound<'py, PyAny>,
    x0s: PyReadonlyArray2<'py, f64>,
    span: Span,
    settings: SweepSettings<'py>,
    progress: Option<Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let SweepSettings {
        options,
        consensus_tol,
        threads,
    } = settings;
    let (t0, t1) = span;
    let m = model_arg(model)?;
    let (rows, cols, data) = vec2("x0s", &x0s)?;
    if cols != m.dim() {
        return Err(satcons_err(format!(
            "x0s has {cols} columns, the model has {} states",
            m.dim()
        )));
    }
    let bo = BatchOptions {
        options: options_arg(options.as_ref(), m.dim())?,
        consensus_tol,
        until_settled: t1.is_none(),
        threads,
    };
    let t1 = t1.unwrap_or(t0 + 1.0);
    let (result, stopped_by) = watch_batch(py, progress.as_ref(), |cancel, done| {
        run_batch_with(m, &data, (t0, t1), &bo, Some(cancel), Some(done))
    })?;
    match (result, stopped_by) {
        (Ok(runs), stopped) => {
            if let Some(cb) = progress.as_ref().filter(|_| stopped.is_none()) {
                cb.call1((runs.len(),))?;
            }
            summaries_to_py(py, &runs, rows, cols, stopped)
        }
        // Nothing to keep: the interrupt itself is what the caller sees.
        (Err(_), Some(e)) => Err(e),
        (Err(e @ satcons_core::Error::Ode(satcons_core::ode::Error::NotApplicable(_))), None)
            if bo.until_settled =>
        {
            Err(satcons_err(format!(
                "the sweep cannot choose a horizon for this model ({e}); give an explicit t_span"
            )))
        }
        (Err(e), None) => Err(PyCoreError::from(e).into()),
    }
}

/// What a watched batch gives: its result, and the exception that stopped
/// it (Ctrl-C, or one raised by `progress`), if any.
pub(crate) type Watched<T> = (satcons_core::Result<T>, Option<PyErr>);

/// Runs `batch` on a worker thread while this one, every 20 ms with the GIL
/// released in between, checks for signals and reports progress; the first
/// exception sets the cancel flag, which stops the runs within a poll period.
pub(crate) fn watch_batch<T: Send>(
    py: Python<'_>,
    progress: Option<&Bound<'_, PyAny>>,
    batch: impl FnOnce(Arc<AtomicBool>, &AtomicUsize) -> satcons_core::Result<T> + Send,
) -> PyResult<Watched<T>> {
    let cancel = Arc::new(AtomicBool::new(false));
    let done = AtomicUsize::new(0);
    let mut stopped_by: Option<PyErr> = None;
    let result = std::thread::scope(|s| {
        let flag = Arc::clone(&cancel);
        let done = &done;
        let handle = s.spawn(move || batch(flag, done));
        let mut stop = |e: PyErr| {
            cancel.store(true, Ordering::Relaxed);
            stopped_by.get_or_insert(e);
        };
        while !handle.is_finished() {
            py.detach(|| std::thread::sleep(Duration::from_millis(20)));
            if let Err(e) = py.check_signals() {
                stop(e);
            }
            if let Some(cb) = progress.filter(|_| !cancel.load(Ordering::Relaxed)) {
                if let Err(e) = cb.call1((done.load(Ordering::Relaxed),)) {
                    stop(e);
                }
            }
        }
        handle.join()
    })
    .map_err(|_| satcons_err("a sweep worker panicked"))?;
    Ok((result, stopped_by))
}

/// A batch's summaries as the columns `SweepResult` is built from.
fn summaries_to_py<'py>(
    py: Python<'py>,
    runs: &[satcons_core::batch::RunSummary],
    rows: usize,
    cols: usize,
    stopped_by: Option<PyErr>,
) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    let col = |f: &dyn Fn(&satcons_core::batch::RunSummary) -> f64| -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, runs.iter().map(f).collect())
    };
    let count = |f: &dyn Fn(&satcons_core::batch::RunSummary) -> usize| {
        PyArray1::from_vec(py, runs.iter().map(|r| f(r) as i64).collect::<Vec<i64>>())
    };
    // NaN for the runs a cancelled batch never started (no final state).
    let mut final_states = vec![f64::NAN; rows * cols];
    for (row, r) in final_states.chunks_exact_mut(cols.max(1)).zip(runs) {
        if r.x_final.len() == row.len() {
            row.copy_from_slice(&r.x_final);
        }
    }
    out.set_item("x_final", array2(py, final_states, rows, cols)?)?;
    out.set_item("t_final", col(&|r| r.t_final))?;
    out.set_item(
        "consensus",
        PyArray1::from_vec(py, runs.iter().map(|r| r.consensus).collect::<Vec<bool>>()),
    )?;
    out.set_item(
        "verdict",
        runs.iter()
            .map(|r| r.verdict.label())
            .collect::<Vec<&str>>(),
    )?;
    // Predictions: 1 consensus, 0 none, -1 the theory does not say.
    out.set_item(
        "predicted",
        PyArray1::from_vec(
            py,
            runs.iter()
                .map(|r| r.predicted.map_or(-1i8, |p| p as i8))
                .collect::<Vec<i8>>(),
        ),
    )?;
    out.set_item("decision_value", col(&|r| r.decision_value))?;
    out.set_item(
        "time_to_consensus",
        col(&|r| r.time_to_consensus.unwrap_or(f64::NAN)),
    )?;
    out.set_item("nfev", count(&|r| r.nfev))?;
    out.set_item("naccept", count(&|r| r.naccept))?;
    out.set_item("nreject", count(&|r| r.nreject))?;
    out.set_item("max_linear_drift", col(&|r| r.max_linear_drift))?;
    out.set_item("storage_increase", col(&|r| r.storage_increase))?;
    out.set_item(
        "status",
        runs.iter().map(|r| r.status).collect::<Vec<&str>>(),
    )?;
    out.set_item("interrupted", stopped_by.is_some())?;
    out.set_item("interrupt", stopped_by.map(|e| e.into_value(py)))?;
    Ok(out)
}

/// Reads a scenario on a worker thread while this one watches for Ctrl-C.
/// An edge file's read polls the interrupt and stops within a poll period;
/// parsing the TOML itself cannot be polled, so on Ctrl-C the worker is
/// left to finish on its own (its result is dropped) and
/// `KeyboardInterrupt` is raised at once.
fn load_checked(
    py: Python<'_>,
    path: &Bound<'_, PyAny>,
    allow_outside: &Bound<'_, PyAny>,
) -> PyResult<satcons_core::Result<Scenario>> {
    let opts = LoadOptions {
        allow_outside: crate::convert::flag("allow_outside", allow_outside)?,
    };
    let path: std::path::PathBuf = path.extract().map_err(|_| {
        satcons_err(format!(
            "path must be a str or os.PathLike, got {}",
            crate::convert::type_name(path)
        ))
    })?;
    let cancel = std::sync::Arc::new(AtomicBool::new(false));
    let stop = cancel.clone();
    let handle = std::thread::Builder::new()
        .name("satcons-load".into())
        // Parsing recurses into nested arrays and tables: the main thread's
        // stack, not a worker's default 2 MiB.
        .stack_size(16 << 20)
        .spawn(move || {
            satcons_core::interrupt::with_check(
                move || stop.load(Ordering::Relaxed),
                || Scenario::load_with(&path, &opts),
            )
        })
        .map_err(|e| satcons_err(format!("cannot start a thread to read the scenario: {e}")))?;
    while !handle.is_finished() {
        py.detach(|| std::thread::sleep(Duration::from_millis(10)));
        if let Err(e) = py.check_signals() {
            cancel.store(true, Ordering::Relaxed);
            return Err(e);
        }
    }
    handle
        .join()
        .map_err(|_| satcons_err("reading the scenario failed unexpectedly (a panic)"))
}

/// Loads a scenario file into the pieces `satcons run` needs.
#[pyfunction]
#[pyo3(signature = (path, allow_outside))]
pub fn _load_scenario<'py>(
    py: Python<'py>,
    path: &Bound<'py, PyAny>,
    allow_outside: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyDict>> {
    let s = load_checked(py, path, allow_outside)?.map_err(PyCoreError::from)?;
    let out = PyDict::new(py);
    out.set_item("name", &s.name)?;
    out.set_item("description", &s.description)?;
    out.set_item("dim", s.model.dim())?;
    out.set_item("model", model_to_py(py, s.model)?)?;
    out.set_item("x0", PyArray1::from_vec(py, s.x0))?;
    out.set_item("t_span", s.t_span)?;
    let o = options_to_py(py, &s.options)?;
    o.set_item(
        "t_eval",
        s.options.output.t_eval.map(|t| PyArray1::from_vec(py, t)),
    )?;
    out.set_item("options", o)?;
    let w = PyDict::new(py);
    w.set_item("n_points", s.output.n_points)?;
    w.set_item("format", &s.output.format)?;
    w.set_item("plot", s.output.plot)?;
    w.set_item("title", &s.output.title)?;
    out.set_item("output", w)?;
    Ok(out)
}

/// Every problem in a scenario file (empty when it is valid); an interrupt
/// raises instead.
#[pyfunction]
#[pyo3(signature = (path, allow_outside))]
pub fn _validate_scenario(
    py: Python<'_>,
    path: &Bound<'_, PyAny>,
    allow_outside: &Bound<'_, PyAny>,
) -> PyResult<Vec<String>> {
    match load_checked(py, path, allow_outside)? {
        Ok(_) => Ok(Vec::new()),
        Err(satcons_core::Error::Scenario(p)) => Ok(p),
        Err(e @ satcons_core::Error::Ode(satcons_core::ode::Error::Interrupted { .. })) => {
            Err(PyCoreError::from(e).into())
        }
        Err(e) => Ok(vec![e.to_string()]),
    }
}
