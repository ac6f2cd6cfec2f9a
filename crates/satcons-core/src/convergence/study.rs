//! Many runs measured with [`super::report`]: how the time to consensus,
//! `T_lin` and the rate follow the graph and the initial state.
//!
//! Each case is one model (single integrators on a fixed graph) and an
//! initial state `x0 = s (mean + width (u - mean u))`, `u` uniform on
//! `[-1, 1)` from a seed and `s` the smallest saturation level, so that
//! `mean x0 = s mean` exactly and the spread is about `2 s width`. A case
//! runs twice: once under the given options, sampled coarsely, to find
//! when the spread stays below `eps * 1e-3` (or the horizon cap of
//! [`crate::horizon`]), then again to that end with `samples` evenly spaced
//! output times, which the report reads. Runs go on a rayon pool of the
//! study's own, can be cancelled, and a study whose work would be absurd is
//! refused before it starts ([`StudyOptions::max_agent_steps`]).

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;

use rayon::prelude::*;

use super::{report, ReportOptions};
use crate::batch::{max_threads, settled_span};
use crate::error::{Error, Result};
use crate::horizon::{horizon_cap, CAP_FACTOR};
use crate::interrupt;
use crate::limits;
use crate::model::{Model, Topology};
use crate::ode::{solve, OdeSystem, Options};
use crate::rng::Draw;

/// The spread a run is taken to, relative to the study's `eps`, so that
/// the final linear phase spans three decades more for the rate fit.
pub const FIT_DECADES: f64 = 1e-3;

/// The default bound on a study's work, in agent-steps (agents times
/// Dormand–Prince steps at the stability limit over the horizon estimate,
/// summed over the runs): some minutes of one core.
pub const DEFAULT_MAX_AGENT_STEPS: f64 = 1e10;

/// One run of a study.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Case {
    /// Which of the study's models.
    pub model: usize,
    /// `mean x0 / s`.
    pub mean: f64,
    /// The half-width of the initial draw, in units of `s`.
    pub width: f64,
    /// The draw's seed.
    pub seed: u64,
}

/// How a study runs.
#[derive(Debug, Clone)]
pub struct StudyOptions {
    /// Solver options of every run (`t_eval` and `dense_output` are the
    /// study's own); by default `rtol = 1e-9`, `atol = 1e-12`, so that the
    /// integration noise stays below the spreads the rate is fitted to.
    pub options: Options,
    /// Consensus means a spread at most this.
    pub eps: f64,
    /// Output times of each measured run.
    pub samples: usize,
    /// Worker threads; `None`: one per core.
    pub threads: Option<usize>,
    /// The largest estimated work the study may take (see
    /// [`estimated_agent_steps`]).
    pub max_agent_steps: f64,
}

impl Default for StudyOptions {
    fn default() -> Self {
        StudyOptions {
            options: Options {
                rtol: 1e-9,
                atol: 1e-12,
                ..Options::default()
            },
            eps: 1e-3,
            samples: 2000,
            threads: None,
            max_agent_steps: DEFAULT_MAX_AGENT_STEPS,
        }
    }
}

/// What one case measured (NaN where a run did not get there).
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// The case.
    pub case: Case,
    /// The smallest saturation level `s` the case is scaled by.
    pub level: f64,
    /// `max x0 - min x0`.
    pub initial_spread: f64,
    /// The time to `eps`-consensus.
    pub t_consensus: f64,
    /// The gap between output times: the resolution of every time here.
    pub resolution: f64,
    /// `T_lin` from the samples.
    pub t_lin: f64,
    /// When the first run handed over to the exact linear propagator.
    pub linear_from: f64,
    /// The rate fitted over the final linear phase.
    pub rate: f64,
    /// Why there is no rate, if there is none.
    pub fit_note: Option<String>,
    /// The theory's rate (`lambda_2`).
    pub reference: f64,
    /// `ln(initial_spread / eps) / lambda_2`: the linear theory's time to
    /// `eps` from a start with no agent saturated (exact for a spread
    /// that is the slowest mode alone).
    pub estimate: f64,
    /// How the measured run ended (`StopReason::code()`, or `"cancelled"`).
    pub status: &'static str,
    /// The measured run's end.
    pub t_end: f64,
}

/// The initial state of a case.
///
/// # Errors
/// `mean` or `width` not finite, `width` negative.
pub fn initial_state(model: &Model, case: &Case) -> Result<Vec<f64>> {
    for (name, v) in [("mean", case.mean), ("width", case.width)] {
        if !v.is_finite() {
            return Err(Error::Ode(crate::ode::Error::BadParameter {
                name,
                value: v.to_string(),
                why: "must be finite".into(),
            }));
        }
    }
    if case.width < 0.0 {
        return Err(Error::Ode(crate::ode::Error::BadParameter {
            name: "width",
            value: case.width.to_string(),
            why: "must be at least 0".into(),
        }));
    }
    let s = level(model)?;
    let n = model.n();
    let mut d = Draw::new(case.seed);
    let mut u: Vec<f64> = limits::with_capacity("x0", n)?;
    u.extend((0..n).map(|_| d.uniform_in(-1.0, 1.0)));
    let c = u.iter().sum::<f64>() / n as f64;
    Ok(u.iter()
        .map(|&ui| s * (case.mean + case.width * (ui - c)))
        .collect())
}

/// The smallest upper saturation level (1 where there is none).
fn level(model: &Model) -> Result<f64> {
    let sat = model.saturation();
    let mut s = f64::INFINITY;
    for i in 0..model.n() {
        s = s.min(sat.bounds(i)?.1);
    }
    Ok(if s.is_finite() && s > 0.0 { s } else { 1.0 })
}

/// Agents times the Dormand–Prince steps a run would take at its stability
/// limit (`3.3 / (2 max degree)`) over the horizon estimate
/// (`horizon_cap / CAP_FACTOR`), plus the output: the work a study is
/// bounded by. The `auto` method takes far fewer once linear; this is a
/// bound against the absurd, not a prediction.
///
/// # Errors
/// As [`horizon_cap`].
pub fn estimated_agent_steps(model: &Model, x0: &[f64], eps: f64, samples: usize) -> Result<f64> {
    let t = horizon_cap(model, x0, eps * FIT_DECADES)? / CAP_FACTOR;
    let radius = model.system().lipschitz_bound().unwrap_or(1.0);
    let steps = t * radius / 3.3 + samples as f64;
    Ok(model.n() as f64 * steps)
}

/// Runs every case and measures it.
///
/// Once `cancel` is set, runs in progress stop within about
/// [`interrupt::Poll::PERIOD`] with status `"interrupted"` and runs not
/// started come back `"cancelled"`; `progress` counts the cases that ended.
///
/// # Errors
/// A model that is not single integrators on a fixed undirected connected
/// graph, a case naming no model, bad `eps` or `samples`, a study above
/// `max_agent_steps` or the memory budget, or a failed run.
pub fn run(
    models: &[Model],
    cases: &[Case],
    opts: &StudyOptions,
    cancel: Option<Arc<AtomicBool>>,
    progress: Option<&AtomicUsize>,
) -> Result<Vec<Row>> {
    check(models, cases, opts)?;
    let threads = opts
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| {
            Error::Ode(crate::ode::Error::BadOption {
                name: "threads",
                value: threads.to_string(),
                why: e.to_string(),
            })
        })?;
    let stopped = || cancel.as_ref().is_some_and(|c| c.load(Ordering::Relaxed));
    let guarded = |f: &mut dyn FnMut() -> Result<Row>| -> Result<Row> {
        match &cancel {
            Some(c) => {
                let c = Arc::clone(c);
                interrupt::with_check(move || c.load(Ordering::Relaxed), f)
            }
            None => f(),
        }
    };
    pool.install(|| {
        let references: Vec<f64> = models
            .par_iter()
            .map(|m| {
                if stopped() {
                    return Ok(f64::NAN);
                }
                Ok(super::reference(m)?.value.unwrap_or(f64::NAN))
            })
            .collect::<Result<_>>()?;
        cases
            .par_iter()
            .map(|case| {
                if stopped() {
                    return Ok(cancelled(*case));
                }
                let model = &models[case.model];
                let row = guarded(&mut || one(model, case, opts, references[case.model]))?;
                if let Some(p) = progress {
                    p.fetch_add(1, Ordering::Relaxed);
                }
                Ok(row)
            })
            .collect()
    })
}

fn check(models: &[Model], cases: &[Case], opts: &StudyOptions) -> Result<()> {
    for (k, m) in models.iter().enumerate() {
        let ok = match m {
            Model::Single(s) => match s.topology() {
                Topology::Fixed(g) => !g.directed() && g.is_connected(),
                Topology::Switching(_) => false,
            },
            Model::Double(_) | Model::Vector(_) => false,
        };
        if !ok {
            return Err(Error::Ode(crate::ode::Error::BadParameter {
                name: "models",
                value: format!("models[{k}]"),
                why: "a study runs single integrators on a fixed, undirected, connected graph"
                    .into(),
            }));
        }
    }
    if !(opts.eps.is_finite() && opts.eps > 0.0) {
        return Err(Error::Ode(crate::ode::Error::BadParameter {
            name: "eps",
            value: opts.eps.to_string(),
            why: "must be positive and finite".into(),
        }));
    }
    if opts.samples < 2 * super::MIN_FIT_SAMPLES {
        return Err(Error::Ode(crate::ode::Error::BadParameter {
            name: "samples",
            value: opts.samples.to_string(),
            why: format!(
                "at least {} output times per run, for the rate fit",
                2 * super::MIN_FIT_SAMPLES
            ),
        }));
    }
    if opts.threads == Some(0) || opts.threads.is_some_and(|k| k > max_threads()) {
        return Err(Error::Ode(crate::ode::Error::BadOption {
            name: "threads",
            value: format!("{:?}", opts.threads),
            why: format!("must be in 1..={}", max_threads()),
        }));
    }
    let mut work = 0.0;
    let mut widest = 0usize;
    for (k, c) in cases.iter().enumerate() {
        let m = models.get(c.model).ok_or_else(|| {
            Error::Ode(crate::ode::Error::BadParameter {
                name: "cases",
                value: format!("cases[{k}].model = {}", c.model),
                why: format!("there are {} models", models.len()),
            })
        })?;
        let x0 = initial_state(m, c)?;
        work += estimated_agent_steps(m, &x0, opts.eps, opts.samples)?;
        widest = widest.max(m.dim());
    }
    if !(work <= opts.max_agent_steps) {
        return Err(Error::Ode(crate::ode::Error::BadParameter {
            name: "study",
            value: format!("about {work:.2e} agent-steps"),
            why: format!(
                "above the bound of {:.2e} (max_agent_steps): use fewer or smaller graphs, \
                 fewer cases, or means farther from the saturation level",
                opts.max_agent_steps
            ),
        }));
    }
    // The output of the runs that go at once.
    let at_once = opts.threads.unwrap_or(2).min(cases.len().max(1));
    limits::check(
        "samples",
        limits::bytes::<f64>(opts.samples.saturating_mul(widest.saturating_add(1)))
            .saturating_mul(at_once),
    )?;
    Ok(())
}

fn cancelled(case: Case) -> Row {
    Row {
        case,
        level: f64::NAN,
        initial_spread: f64::NAN,
        t_consensus: f64::NAN,
        resolution: f64::NAN,
        t_lin: f64::NAN,
        linear_from: f64::NAN,
        rate: f64::NAN,
        fit_note: Some("not run: the study was cancelled".into()),
        reference: f64::NAN,
        estimate: f64::NAN,
        status: "cancelled",
        t_end: f64::NAN,
    }
}

/// `k >= 2` evenly spaced times from `a` to exactly `b`.
fn linspace(a: f64, b: f64, k: usize) -> Vec<f64> {
    let mut t: Vec<f64> = (0..k)
        .map(|i| (a + (b - a) * i as f64 / (k - 1) as f64).min(b))
        .collect();
    t[k - 1] = b;
    t
}

/// Output times of the first run, which only looks for the end.
const SCOUT_SAMPLES: usize = 257;

fn one(model: &Model, case: &Case, opts: &StudyOptions, reference: f64) -> Result<Row> {
    let x0 = initial_state(model, case)?;
    let t0 = 0.0;
    let target = opts.eps * FIT_DECADES;
    let mut o = opts.options.clone();
    o.output.dense_output = false;
    let ((_, cap), steady) = settled_span(model, &x0, t0, &o, Some(target))?;
    o.output.t_eval = Some(linspace(t0, cap, SCOUT_SAMPLES));
    o.monitor.steady_tol = o.monitor.steady_tol.or(steady);
    let first = solve(model, (t0, cap), &x0, &o)?;
    let mut row = cancelled(*case);
    row.level = level(model)?;
    row.initial_spread = super::range(&x0);
    row.reference = reference;
    row.estimate = (row.initial_spread / opts.eps).ln().max(0.0) / reference;
    row.linear_from = first.linear_from.unwrap_or(f64::NAN);
    row.fit_note = None;
    row.status = first.status.code();
    // The end: the first scouting sample from which the spread stays at
    // most the target, else where the run stopped.
    let n = model.n();
    let spreads: Vec<f64> = (0..first.t.len())
        .map(|k| super::range(&first.state(k)[..n]))
        .collect();
    let mut end = first.t_final;
    for k in (0..spreads.len()).rev() {
        if spreads[k] > target {
            break;
        }
        end = first.t[k];
    }
    if !first.status.success() || end <= t0 {
        row.t_end = first.t_final;
        row.fit_note = Some(first.status.message());
        return Ok(row);
    }
    o.output.t_eval = Some(linspace(t0, end, opts.samples));
    o.monitor.steady_tol = None;
    let sol = solve(model, (t0, end), &x0, &o)?;
    row.status = sol.status.code();
    row.t_end = sol.t_final;
    row.resolution = (end - t0) / (opts.samples - 1) as f64;
    let r = report(
        model,
        &sol.t,
        &sol.y,
        &ReportOptions {
            eps: vec![opts.eps],
            accuracy: Some((o.rtol, o.atol)),
            linear_from: first.linear_from,
            reference: false,
            ..ReportOptions::default()
        },
    )?;
    row.t_consensus = r.eps_times.first().map_or(f64::NAN, |e| e.t);
    row.t_lin = r.linear.time().unwrap_or(f64::NAN);
    match r.fit {
        Ok(f) => row.rate = f.rate,
        Err(why) => row.fit_note = Some(why),
    }
    Ok(row)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::graph::Graph;
    use crate::model::SingleIntegrator;
    use crate::saturation::Saturation;

    fn ring(n: usize) -> Model {
        SingleIntegrator::fixed(
            Graph::ring(n, 1).unwrap(),
            Saturation::symmetric(1.0).unwrap(),
        )
        .unwrap()
        .into()
    }

    #[test]
    fn initial_states_have_the_mean_asked_for() {
        let m = ring(9);
        let c = Case {
            model: 0,
            mean: 0.7,
            width: 2.0,
            seed: 3,
        };
        let x0 = initial_state(&m, &c).unwrap();
        let mean = x0.iter().sum::<f64>() / 9.0;
        assert!((mean - 0.7).abs() < 1e-14);
        assert!(super::super::range(&x0) <= 4.0 && super::super::range(&x0) > 1.0);
    }

    #[test]
    fn absurd_studies_and_bad_models_are_refused() {
        let cases = [Case {
            model: 0,
            mean: 0.5,
            width: 1.0,
            seed: 0,
        }];
        let small = StudyOptions {
            max_agent_steps: 10.0,
            ..StudyOptions::default()
        };
        let e = run(&[ring(8)], &cases, &small, None, None)
            .unwrap_err()
            .to_string();
        assert!(e.contains("max_agent_steps"), "{e}");
        let e = run(
            &[ring(8)],
            &[Case {
                model: 1,
                ..cases[0]
            }],
            &StudyOptions::default(),
            None,
            None,
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("cases[0].model"), "{e}");
        let directed = Graph::from_edges(2, &[(0, 1, 1.0), (1, 0, 1.0)], true).unwrap();
        let d: Model = SingleIntegrator::fixed(directed, Saturation::Identity)
            .unwrap()
            .into();
        let e = run(&[d], &cases, &StudyOptions::default(), None, None)
            .unwrap_err()
            .to_string();
        assert!(e.contains("models[0]"), "{e}");
    }

    #[test]
    fn a_cancelled_study_returns_cancelled_rows() {
        let cases = [Case {
            model: 0,
            mean: 0.5,
            width: 1.0,
            seed: 0,
        }; 3];
        let flag = Arc::new(AtomicBool::new(true));
        let rows = run(
            &[ring(8)],
            &cases,
            &StudyOptions::default(),
            Some(flag),
            None,
        )
        .unwrap();
        assert!(rows.iter().all(|r| r.status == "cancelled"));
    }
}
