//! The convergence report of a run and the convergence study: arguments
//! in, the core's numbers out as dicts (`satcons._convergence` shapes them).

use numpy::{PyArray1, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use satcons_core::convergence::{self, study, LinearPhase, ReportOptions};
use satcons_core::model::Model;

use crate::convert::{type_name, vec1, vec2};
use crate::error::{satcons_err, PyCoreError};
use crate::interrupt::interruptible;
use crate::model::model_of;
use crate::options::options_arg;
use crate::run::watch_batch;

fn model_arg<'a>(name: &str, model: &'a Bound<'_, PyAny>) -> PyResult<&'a Model> {
    model_of(model).map_err(|_| {
        satcons_err(format!(
            "{name} must be a sc.SingleIntegrator or sc.DoubleIntegrator, got {}",
            type_name(model)
        ))
    })
}

/// What a report takes besides the samples, as a dict with the fields of
/// [`ReportOptions`]: `eps` the spreads to time (`None`: the defaults),
/// `floor`, `accuracy` the run's `(rtol, atol)`, `linear_from` the auto
/// method's hand-over time, `reference` whether to compute the theory's
/// rate.
#[derive(FromPyObject)]
#[pyo3(from_item_all)]
pub struct ReportSettings {
    eps: Option<Vec<f64>>,
    floor: Option<f64>,
    accuracy: Option<(f64, f64)>,
    linear_from: Option<f64>,
    reference: bool,
}

impl From<ReportSettings> for ReportOptions {
    fn from(s: ReportSettings) -> Self {
        ReportOptions {
            eps: s.eps.unwrap_or_else(|| convergence::DEFAULT_EPS.to_vec()),
            floor: s.floor,
            accuracy: s.accuracy,
            linear_from: s.linear_from,
            reference: s.reference,
        }
    }
}

/// The report of a run's samples: `t` (increasing), `y` of shape
/// `(len(t), dim)`, with the `settings` of [`ReportSettings`].
#[pyfunction]
#[pyo3(signature = (model, t, y, settings))]
pub fn _convergence<'py>(
    py: Python<'py>,
    model: &Bound<'py, PyAny>,
    t: PyReadonlyArray1<'py, f64>,
    y: PyReadonlyArray2<'py, f64>,
    settings: ReportSettings,
) -> PyResult<Bound<'py, PyDict>> {
    let m = model_arg("model", model)?;
    let t = vec1("t", &t)?;
    let (_, _, y) = vec2("y", &y)?;
    let opts = ReportOptions::from(settings);
    let r =
        interruptible(py, || convergence::report(m, &t, &y, &opts)).map_err(PyCoreError::from)?;
    let d = PyDict::new(py);
    d.set_item("quantity", r.quantity)?;
    d.set_item("samples", r.samples)?;
    d.set_item("span", r.span)?;
    d.set_item("initial_spread", r.initial_spread)?;
    d.set_item("final_spread", r.final_spread)?;
    let eps_times = PyList::empty(py);
    for e in &r.eps_times {
        eps_times.append((e.eps, e.t, e.sample, e.resolution))?;
    }
    d.set_item("eps_times", eps_times)?;
    let (kind, t_lin, sample, resolution) = match r.linear {
        LinearPhase::NoRegion => ("no linear region", None, None, None),
        LinearPhase::NotReached => ("not reached", None, None, None),
        LinearPhase::From {
            t,
            sample,
            resolution,
        } => ("reached", Some(t), Some(sample), Some(resolution)),
    };
    d.set_item("linear", kind)?;
    d.set_item("t_lin", t_lin)?;
    d.set_item("t_lin_sample", sample)?;
    d.set_item("t_lin_resolution", resolution)?;
    d.set_item("linear_from", r.linear_from)?;
    d.set_item("saturated_duration", r.saturated_duration)?;
    d.set_item("floor", r.floor)?;
    match &r.fit {
        Ok(f) => {
            let fit = PyDict::new(py);
            fit.set_item("rate", f.rate)?;
            fit.set_item("t_start", f.t_start)?;
            fit.set_item("t_end", f.t_end)?;
            fit.set_item("samples", f.samples)?;
            fit.set_item("rate_early", f.rate_early)?;
            fit.set_item("rate_late", f.rate_late)?;
            fit.set_item("max_residual", f.max_residual)?;
            d.set_item("fit", fit)?;
            d.set_item("fit_note", py.None())?;
        }
        Err(why) => {
            d.set_item("fit", py.None())?;
            d.set_item("fit_note", why)?;
        }
    }
    match &r.reference {
        Some(p) => {
            let rd = PyDict::new(py);
            rd.set_item("name", p.name)?;
            rd.set_item("value", p.value)?;
            rd.set_item("lambda_2", p.lambda_2)?;
            rd.set_item("note", &p.note)?;
            d.set_item("reference", rd)?;
        }
        None => d.set_item("reference", py.None())?,
    }
    d.set_item("notes", r.notes)?;
    Ok(d)
}

/// A study's settings besides the solver options, as a dict with those
/// fields of [`study::StudyOptions`].
#[derive(FromPyObject)]
#[pyo3(from_item_all)]
pub struct StudySettings {
    eps: f64,
    samples: usize,
    threads: Option<usize>,
    max_agent_steps: f64,
}

/// Runs a convergence study: `cases` are `(model index, mean, width,
/// seed)`, `options` the solver options by name; the result holds one
/// column per measured quantity, and the exception that stopped it (Ctrl-C)
/// under `"interrupt"`.
#[pyfunction]
#[pyo3(signature = (models, cases, options, settings, progress))]
pub fn _convergence_study<'py>(
    py: Python<'py>,
    models: Vec<Bound<'py, PyAny>>,
    cases: Vec<(usize, f64, f64, u64)>,
    options: Option<Bound<'py, PyDict>>,
    settings: StudySettings,
    progress: Option<Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let StudySettings {
        eps,
        samples,
        threads,
        max_agent_steps,
    } = settings;
    let core: Vec<Model> = models
        .iter()
        .enumerate()
        .map(|(k, m)| model_arg(&format!("models[{k}]"), m).cloned())
        .collect::<PyResult<_>>()?;
    let dim = core.iter().map(|m| m.n()).max().unwrap_or(1);
    let mut solver = options_arg(options.as_ref(), dim)?;
    // Tolerances not given take the study's (tighter) defaults.
    let given = |name: &str| -> PyResult<bool> {
        Ok(match &options {
            Some(o) => o.get_item(name)?.is_some_and(|v| !v.is_none()),
            None => false,
        })
    };
    let defaults = study::StudyOptions::default();
    if !given("rtol")? {
        solver.rtol = defaults.options.rtol;
    }
    if !given("atol")? {
        solver.atol = defaults.options.atol;
    }
    let opts = study::StudyOptions {
        options: solver,
        eps,
        samples,
        threads,
        max_agent_steps,
    };
    let cases: Vec<study::Case> = cases
        .into_iter()
        .map(|(model, mean, width, seed)| study::Case {
            model,
            mean,
            width,
            seed,
        })
        .collect();
    let (result, stopped_by) = watch_batch(py, progress.as_ref(), |cancel, done| {
        study::run(&core, &cases, &opts, Some(cancel), Some(done))
    })?;
    let rows = match (result, stopped_by.is_some()) {
        (Ok(rows), _) => rows,
        (Err(_), true) => return Err(stopped_by.expect("checked")),
        (Err(e), false) => return Err(PyCoreError::from(e).into()),
    };
    let d = PyDict::new(py);
    let col = |f: &dyn Fn(&study::Row) -> f64| PyArray1::from_vec(py, rows.iter().map(f).collect());
    d.set_item(
        "model",
        PyArray1::from_vec(
            py,
            rows.iter().map(|r| r.case.model as i64).collect::<Vec<_>>(),
        ),
    )?;
    d.set_item("mean", col(&|r| r.case.mean))?;
    d.set_item("width", col(&|r| r.case.width))?;
    d.set_item(
        "seed",
        PyArray1::from_vec(py, rows.iter().map(|r| r.case.seed).collect::<Vec<u64>>()),
    )?;
    d.set_item("level", col(&|r| r.level))?;
    d.set_item("initial_spread", col(&|r| r.initial_spread))?;
    d.set_item("t_consensus", col(&|r| r.t_consensus))?;
    d.set_item("resolution", col(&|r| r.resolution))?;
    d.set_item("t_lin", col(&|r| r.t_lin))?;
    d.set_item("linear_from", col(&|r| r.linear_from))?;
    d.set_item("rate", col(&|r| r.rate))?;
    d.set_item("reference", col(&|r| r.reference))?;
    d.set_item("estimate", col(&|r| r.estimate))?;
    d.set_item("t_end", col(&|r| r.t_end))?;
    d.set_item("status", rows.iter().map(|r| r.status).collect::<Vec<_>>())?;
    d.set_item(
        "fit_note",
        rows.iter().map(|r| r.fit_note.clone()).collect::<Vec<_>>(),
    )?;
    d.set_item("interrupted", stopped_by.is_some())?;
    d.set_item("interrupt", stopped_by.map(|e| e.into_value(py)))?;
    Ok(d)
}
