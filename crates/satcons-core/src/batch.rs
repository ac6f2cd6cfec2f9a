//! Many independent runs of one model on a rayon pool.
//!
//! Each run is integrated on its own, so results do not depend on the number
//! of threads or on the order in which runs finish: they are bitwise the same
//! as running them one by one. Only summaries are kept (final state, outcome,
//! time to consensus, work counters and invariant drifts), so memory grows
//! with the number of runs, not with their length.
//!
//! ```
//! use satcons_core::{batch::{run_batch, BatchOptions}, graph::Graph};
//! use satcons_core::{model::SingleIntegrator, saturation::Saturation};
//! let m = SingleIntegrator::fixed(Graph::complete(3).unwrap(), Saturation::symmetric(1.0).unwrap()).unwrap();
//! let x0s = [0.5, -0.2, 0.1, 5.0, 4.0, 3.0];               // two runs of three agents
//! let out = run_batch(&m.into(), &x0s, (0.0, 20.0), &BatchOptions::default()).unwrap();
//! assert!(out[0].consensus && !out[1].consensus);          // |mean| = 0.13 <= 1 < 4
//! assert_eq!(out[1].verdict.label(), "no consensus");
//! ```
//!
//! Each run's verdict comes from [`crate::verdict::judge`] on the spread at
//! every accepted step, held to `consensus_tol` (by default
//! [`Accuracy::default_tol`], a hundred times `atol + rtol * scale` with
//! `scale` the largest `|x_i|` at the end): consensus, no consensus, or
//! undecided (inside the integration noise band, or still shrinking when the
//! run ends). With [`BatchOptions::until_settled`] each run gets its own
//! horizon from [`crate::horizon::horizon_cap`] instead of a fixed span.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;

use rayon::prelude::*;

use crate::error::{check_finite, Error, Result};
use crate::interrupt;
use crate::limits;
use crate::model::Model;
use crate::ode::{solve, OdeSystem, Options, Solution, StopReason};
use crate::theory::{predict, Prediction};
use crate::verdict::{check_tol, judge, judge_solution_at, Accuracy, Judgement, Rates, Verdict};
pub use crate::verdict::{judge_run, judge_solution, scale, spread};

/// How a batch runs (by default: the integrator's defaults, the default
/// consensus tolerance, the given span, one thread per core).
#[derive(Debug, Clone, Default)]
pub struct BatchOptions {
    /// Integrator options for every run (`t_eval` and `dense_output` are
    /// ignored: runs keep summaries only).
    pub options: Options,
    /// Consensus means a spread `max - min` at most this (positions, and for
    /// double integrators velocities too), above the integration noise band.
    /// `None`: [`Accuracy::default_tol`] from the run's `rtol`, `atol` and
    /// final state.
    pub consensus_tol: Option<f64>,
    /// Ignore the end of the span: each run goes from `span.0` to
    /// `span.0 + horizon_cap(model, x0, tol)` ([`crate::horizon`]), with a
    /// steady stop at `0.1 * rate * tol` unless `options.monitor.steady_tol` is set
    /// (see [`settled_span`]). Models with no linear rate (disconnected
    /// graphs) are refused.
    pub until_settled: bool,
    /// Worker threads; `None`: one per core.
    pub threads: Option<usize>,
}

/// What one run of a batch keeps.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSummary {
    /// State at `t_final`; empty for a run never started (`"cancelled"`),
    /// which has none, so that a cancelled batch of many runs allocates
    /// nothing for the runs it skips.
    pub x_final: Vec<f64>,
    /// The time reached.
    pub t_final: f64,
    /// `StopReason::code()` (`"interrupted"` for a run stopped by the
    /// batch's cancel flag while it ran), or `"cancelled"` for runs never
    /// started.
    pub status: &'static str,
    /// The stop reason as a sentence.
    pub message: std::borrow::Cow<'static, str>,
    /// The three-way verdict ([`crate::verdict`]).
    pub verdict: Verdict,
    /// Whether the verdict is consensus.
    pub consensus: bool,
    /// First accepted step time from which the spread stays within
    /// `consensus_tol` to the end (`None`: never).
    pub time_to_consensus: Option<f64>,
    /// The theory's prediction (`None`: it does not say).
    pub predicted: Option<bool>,
    /// The quantity the theorem tests (`mean x0`, `p . x0` or `mean v0`),
    /// NaN where no theorem applies.
    pub decision_value: f64,
    /// Right-hand-side evaluations.
    pub nfev: usize,
    /// Accepted steps.
    pub naccept: usize,
    /// Rejected steps.
    pub nreject: usize,
    /// Largest relative drift of any linear invariant.
    pub max_linear_drift: f64,
    /// Largest rise of the storage function.
    pub storage_increase: f64,
}

/// The span and steady stop of a run "until settled": `(t0, t0 + cap)` with
/// `cap = horizon_cap(model, x0, tol)` and a steady tolerance of
/// `0.1 * rate * tol` (none where that is below what the run's tolerances
/// can resolve, [`crate::ode::steady_floor`]), where `rate = linear_rate(model)` and `tol` is
/// `consensus_tol`, else [`Accuracy::default_tol`] at scale 0 (`100 atol`:
/// the final state's scale is not known before the run, and the smallest
/// tolerance it can set is the safe one for the stop).
///
/// # Errors
/// As [`crate::horizon::linear_rate`]: no rate, no cap.
pub fn settled_span(
    model: &Model,
    x0: &[f64],
    t0: f64,
    options: &Options,
    consensus_tol: Option<f64>,
) -> Result<((f64, f64), Option<f64>)> {
    // The cap and the stop read the tolerances: refuse bad ones first.
    options.validate(model.dim(), t0, f64::MAX)?;
    let tol = consensus_tol.unwrap_or_else(|| {
        Accuracy {
            rtol: options.rtol,
            atol: options.atol,
            scale: 0.0,
        }
        .default_tol()
    });
    let rate = crate::horizon::linear_rate(model)?;
    let cap = crate::horizon::horizon_cap(model, x0, tol)?;
    // A steady stop coarser than the consensus tolerance would end
    // consensus runs before they decide; where the tolerances cannot
    // resolve one that fine, the run goes to the cap instead.
    let steady = 0.1 * rate * tol;
    let floor = crate::ode::steady_floor(model, x0, options).unwrap_or(0.0);
    Ok(((t0, t0 + cap), (steady >= floor).then_some(steady)))
}

fn summarise(
    model: &Model,
    sol: Solution,
    options: &Options,
    tol: Option<f64>,
    prediction: Prediction,
    rates: &Rates<'_>,
) -> RunSummary {
    let steady = matches!(sol.status, StopReason::SteadyState { .. });
    let j = match judge_solution_at(
        model,
        &sol,
        (options.rtol, options.atol),
        tol,
        steady,
        rates,
    ) {
        Ok(j) => j,
        // The output and tolerance were checked before the run.
        Err(e) => judge(
            &[],
            f64::NAN,
            Accuracy {
                rtol: options.rtol,
                atol: options.atol,
                scale: f64::NAN,
            },
        )
        .with_reason(e.to_string()),
    };
    let consensus = j.verdict == Verdict::Consensus;
    let mut time_to_consensus = None;
    for k in (0..sol.t.len()).rev() {
        if spread(model, sol.state(k)) <= j.tol {
            time_to_consensus = Some(sol.t[k]);
        } else {
            break;
        }
    }
    if !consensus {
        time_to_consensus = None;
    }
    RunSummary {
        t_final: sol.t_final,
        status: sol.status.code(),
        message: sol.status.message().into(),
        verdict: j.verdict,
        consensus,
        time_to_consensus,
        predicted: prediction.consensus,
        decision_value: prediction.decision_value.unwrap_or(f64::NAN),
        nfev: sol.stats.nfev,
        naccept: sol.stats.naccept,
        nreject: sol.stats.nreject,
        max_linear_drift: sol
            .invariants
            .linear
            .iter()
            .map(|l| l.2)
            .fold(0.0, f64::max),
        storage_increase: sol.invariants.storage_increase.unwrap_or(0.0),
        x_final: sol.x_final,
    }
}

fn cancelled() -> RunSummary {
    RunSummary {
        x_final: Vec::new(),
        t_final: f64::NAN,
        status: "cancelled",
        message: "not run: the batch was cancelled".into(),
        verdict: Verdict::Undecided,
        consensus: false,
        time_to_consensus: None,
        predicted: None,
        decision_value: f64::NAN,
        nfev: 0,
        naccept: 0,
        nreject: 0,
        max_linear_drift: 0.0,
        storage_increase: 0.0,
    }
}

/// Runs `model` from every initial state in `x0s` (row-major, `dim` per run).
///
/// # Errors
/// `x0s` not a whole number of states, a non-finite entry (named by run and
/// component), or invalid options.
pub fn run_batch(
    model: &Model,
    x0s: &[f64],
    span: (f64, f64),
    opts: &BatchOptions,
) -> Result<Vec<RunSummary>> {
    run_batch_with(model, x0s, span, opts, None, None)
}

/// The most worker threads a batch accepts: four per core, at least 8 and
/// at most 1024. More than the cores buys nothing for runs that only
/// compute, and each thread costs a stack and a spawn: a huge count must be
/// refused before any thread exists, not after minutes of spawning.
pub fn max_threads() -> usize {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    cores.saturating_mul(4).clamp(8, 1024)
}

/// Bytes a batch of `runs` runs of dimension `dim` keeps: each run's summary
/// and final state, and once more the final states and the per-run columns
/// that a caller builds from them (the Python layer's numpy arrays).
pub fn batch_bytes(runs: usize, dim: usize) -> usize {
    /// The outcome columns a caller copies out per run (t_final, counts,
    /// drifts...) plus a status message.
    const PER_RUN_EXTRA: usize = 16 * 8 + 64;
    let per_run = limits::bytes::<f64>(dim)
        .saturating_mul(2)
        .saturating_add(std::mem::size_of::<RunSummary>())
        .saturating_add(PER_RUN_EXTRA);
    runs.saturating_mul(per_run)
}

/// [`run_batch`] that can be cancelled and reports progress (the number of
/// runs that ended).
///
/// Once `cancel` is set, runs in progress stop within about
/// [`interrupt::Poll::PERIOD`] and keep what they computed, with status
/// `"interrupted"`; runs not yet started come back `"cancelled"`. The flag is
/// shared (`Arc`) because each run installs a check that reads it on its
/// worker thread ([`interrupt::with_check`] needs a `'static` closure).
///
/// # Errors
/// As [`run_batch`]; also `threads` above [`max_threads`], and a batch
/// whose summaries would not fit the memory budget (named `"x0s"`), both
/// before any run starts or any thread is spawned.
pub fn run_batch_with(
    model: &Model,
    x0s: &[f64],
    span: (f64, f64),
    opts: &BatchOptions,
    cancel: Option<Arc<AtomicBool>>,
    progress: Option<&AtomicUsize>,
) -> Result<Vec<RunSummary>> {
    let options = checked_batch(model, x0s, span, opts)?;
    // The network's rates, which the verdicts may read, once for every run.
    let rates = Rates::new(model);
    let one = |x0: &[f64]| -> Result<RunSummary> {
        if cancel.as_ref().is_some_and(|c| c.load(Ordering::Relaxed)) {
            return Ok(cancelled());
        }
        let s = run_one(model, x0, span, opts, &options, cancel.as_ref(), &rates)?;
        if let Some(p) = progress {
            p.fetch_add(1, Ordering::Relaxed);
        }
        Ok(s)
    };
    let pool = batch_pool(opts.threads)?;
    pool.install(|| {
        x0s.par_chunks(model.dim())
            .map(one)
            .collect::<Result<Vec<_>>>()
    })
}

/// Every check a batch makes before its first run (shape, finite states,
/// tolerances, a horizon where runs go until settled, threads, memory), and
/// the options each run uses: those of `opts` without output.
fn checked_batch(
    model: &Model,
    x0s: &[f64],
    span: (f64, f64),
    opts: &BatchOptions,
) -> Result<Options> {
    let dim = model.dim();
    if !x0s.len().is_multiple_of(dim) {
        return Err(Error::Ode(crate::ode::Error::BadShape(format!(
            "x0s has {} entries, not a multiple of the state dimension {dim}",
            x0s.len()
        ))));
    }
    if let Err(Error::Ode(crate::ode::Error::NonFinite { index, value, .. })) =
        check_finite("x0s", x0s)
    {
        return Err(Error::Ode(crate::ode::Error::BadParameter {
            name: "x0s",
            value: format!("x0s[{}, {}] = {value}", index / dim, index % dim),
            why: "initial states must be finite".into(),
        }));
    }
    check_tol(opts.consensus_tol)?;
    if opts.until_settled {
        // Refused up front, not run by run.
        crate::horizon::linear_rate(model)?;
    }
    let mut options = opts.options.clone();
    options.output.t_eval = None;
    options.output.dense_output = false;
    let end = if opts.until_settled {
        span.0 + 1.0
    } else {
        span.1
    };
    options.validate(dim, span.0, end)?;
    check_threads(opts.threads)?;
    let runs = x0s.len() / dim.max(1);
    limits::check("x0s", batch_bytes(runs, dim))?;
    Ok(options)
}

fn check_threads(threads: Option<usize>) -> Result<()> {
    if threads == Some(0) {
        return Err(Error::Ode(crate::ode::Error::BadOption {
            name: "threads",
            value: "0".into(),
            why: "use at least one thread".into(),
        }));
    }
    if let Some(k) = threads.filter(|&k| k > max_threads()) {
        return Err(Error::Ode(crate::ode::Error::BadOption {
            name: "threads",
            value: k.to_string(),
            why: format!(
                "at most {} worker threads (four per core); more only add overhead",
                max_threads()
            ),
        }));
    }
    Ok(())
}

/// One run of a batch from `x0`: its own horizon and steady stop when runs
/// go until settled, the batch's cancel flag as its interrupt check.
fn run_one(
    model: &Model,
    x0: &[f64],
    span: (f64, f64),
    opts: &BatchOptions,
    options: &Options,
    cancel: Option<&Arc<AtomicBool>>,
    rates: &Rates<'_>,
) -> Result<RunSummary> {
    let prediction = predict(model, x0)?;
    let settled_options;
    let (run_span, run_options) = if opts.until_settled {
        let (s, steady) = settled_span(model, x0, span.0, options, opts.consensus_tol)?;
        let mut o = options.clone();
        o.monitor.steady_tol = o.monitor.steady_tol.or(steady);
        settled_options = o;
        (s, &settled_options)
    } else {
        (span, options)
    };
    let sol = match cancel {
        Some(c) => {
            let c = Arc::clone(c);
            interrupt::with_check(
                move || c.load(Ordering::Relaxed),
                || solve(model, run_span, x0, run_options),
            )?
        }
        None => solve(model, run_span, x0, run_options)?,
    };
    Ok(summarise(
        model,
        sol,
        run_options,
        opts.consensus_tol,
        prediction,
        rates,
    ))
}

/// A run without a span ([`solve_until_settled`]).
#[derive(Debug, Clone)]
pub struct SettledRun {
    /// The run.
    pub solution: Solution,
    /// Its span.
    pub span: (f64, f64),
    /// Its verdict, at the default tolerance.
    pub judgement: Judgement,
    /// When the verdict was decided, where the run ends shortly after.
    pub settling: Option<crate::verdict::Settling>,
    /// The options the run took (with its steady stop).
    pub options: Options,
}

impl SettledRun {
    /// The run's stop reason in words: where it ended once settled, that.
    pub fn message(&self) -> String {
        match &self.settling {
            Some(s) => format!(
                "settled: the verdict ({}) was decided from t = {:.6} and held to t = {:.6}, \
                 where the run ends",
                s.verdict.label(),
                s.decided_at,
                s.end
            ),
            None => self.solution.status.message(),
        }
    }
}

/// The slowest time constants a run without a span goes on for once its
/// verdict is decided.
pub const SETTLED_HOLD: f64 = 2.0;

/// A run from `x0` at `t0` with no span: to the horizon of [`settled_span`]
/// (and its steady stop), then, where its verdict was decided and held for
/// [`SETTLED_HOLD`] slowest time constants `1 / rate` well before that,
/// once more to the end of the hold ([`crate::verdict::settling`]), so that
/// the run ends within a few time constants of settling. The second run
/// takes the same options; where its verdict is not the one held (the
/// steps differ a little), the first run is kept. The first run's steps
/// are at most a quarter of the hold long, so that it shows when its verdict
/// was decided.
///
/// # Errors
/// As [`settled_span`] and [`solve`].
pub fn solve_until_settled(
    model: &Model,
    x0: &[f64],
    t0: f64,
    options: &Options,
) -> Result<SettledRun> {
    let (span, steady) = settled_span(model, x0, t0, options, None)?;
    let mut o = options.clone();
    o.monitor.steady_tol = o.monitor.steady_tol.or(steady);
    let rate = crate::horizon::linear_rate(model).ok();
    let rates = Rates::new(model);
    let tols = (o.rtol, o.atol);
    let judged = |sol: &Solution| {
        let steady = matches!(sol.status, StopReason::SteadyState { .. });
        judge_solution_at(model, sol, tols, None, steady, &rates)
    };
    let hold = rate.map_or(0.0, |r| SETTLED_HOLD / r);
    // The first run keeps an output at least every quarter of the hold, so
    // that the time its verdict was decided is known to that resolution
    // (the exact linear propagator would otherwise leap to the horizon).
    let mut first = o.clone();
    if hold > 0.0 {
        let h = 0.25 * hold;
        first.step.max_step = Some(first.step.max_step.map_or(h, |m| m.min(h)));
    }
    let sol = solve(model, span, x0, &first)?;
    let judgement = judged(&sol)?;
    // The run again to where it settled, kept where it ends as judged.
    let settled = match crate::verdict::settling(model, &sol, tols, hold, &rates)? {
        Some(s) if s.end < 0.8 * sol.t_final && sol.status.success() => {
            let short_span = (t0, s.end);
            let short = solve(model, short_span, x0, &o)?;
            let short_judgement = judged(&short)?;
            (short_judgement.verdict == s.verdict && short.status.success()).then_some((
                short,
                short_span,
                short_judgement,
                s,
            ))
        }
        _ => None,
    };
    Ok(match settled {
        Some((solution, span, judgement, s)) => SettledRun {
            solution,
            span,
            judgement,
            settling: Some(s),
            options: o,
        },
        None => SettledRun {
            solution: sol,
            span,
            judgement,
            settling: None,
            options: o,
        },
    })
}

/// A pool of our own per batch, never rayon's global one: a process that
/// forks after a sweep must not hand its child a pool whose threads are gone.
fn batch_pool(threads: Option<usize>) -> Result<rayon::ThreadPool> {
    let k = threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    rayon::ThreadPoolBuilder::new()
        .num_threads(k)
        .build()
        .map_err(|e| {
            Error::Ode(crate::ode::Error::BadOption {
                name: "threads",
                value: k.to_string(),
                why: e.to_string(),
            })
        })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::graph::Graph;
    use crate::model::SingleIntegrator;
    use crate::saturation::Saturation;
    use std::time::{Duration, Instant};

    /// A ring whose runs take far longer than any test may wait: a random
    /// start on a long span, with a step count that never runs out, on
    /// Dormand–Prince alone (under `auto` the run turns stiff, switches to
    /// RKC and then to the exact linear tail, and ends within milliseconds).
    fn long_runs(n: usize, runs: usize) -> (Model, Vec<f64>, BatchOptions) {
        let m = SingleIntegrator::fixed(
            Graph::ring(n, 1).unwrap(),
            Saturation::symmetric(1.0).unwrap(),
        )
        .unwrap();
        let x0s: Vec<f64> = (0..n * runs)
            .map(|k| ((k * 7919) % 1000) as f64 / 100.0 - 5.0)
            .collect();
        let mut opts = BatchOptions {
            threads: Some(2),
            ..BatchOptions::default()
        };
        opts.options.limits.max_steps = usize::MAX / 2;
        opts.options.method = crate::ode::Method::Dopri5;
        (m.into(), x0s, opts)
    }

    #[test]
    fn a_run_too_short_for_its_saturated_extremes_to_move_is_undecided() {
        // The extreme agents are held by their saturation at first, so the
        // spread is flat while the others move; the run reaches consensus later.
        let m: Model =
            SingleIntegrator::fixed(Graph::path(5).unwrap(), Saturation::symmetric(1.0).unwrap())
                .unwrap()
                .into();
        let x0 = [-3.0, -1.0, 0.5, 2.0, 4.0];
        let opts = crate::ode::Options::default();
        for (t1, want) in [
            (1e-6, Verdict::Undecided),
            (1e-3, Verdict::Undecided),
            (100.0, Verdict::Consensus),
        ] {
            let sol = crate::ode::solve(&m, (0.0, t1), &x0, &opts).unwrap();
            let j = judge_run(&m, &sol.t, &sol.y, opts.rtol, opts.atol, None, false).unwrap();
            assert_eq!(j.verdict, want, "t1 = {t1}: {}", j.reason);
        }
    }

    #[test]
    fn a_large_spread_drifting_under_saturation_is_undecided_until_it_agrees() {
        // The outer agents saturate and close a spread of 2000 at a speed of
        // about 2: a thousandth of it over the last tenth of a run of 10,
        // and consensus (the mean 0 lies inside the level) after ~1000.
        let m: Model =
            SingleIntegrator::fixed(Graph::path(3).unwrap(), Saturation::symmetric(1.0).unwrap())
                .unwrap()
                .into();
        let x0 = [1000.0, -1000.0, 0.0];
        let opts = crate::ode::Options::default();
        for (t1, want) in [
            (1.0, Verdict::Undecided),
            (10.0, Verdict::Undecided),
            (5000.0, Verdict::Consensus),
        ] {
            let sol = crate::ode::solve(&m, (0.0, t1), &x0, &opts).unwrap();
            let j = judge_run(&m, &sol.t, &sol.y, opts.rtol, opts.atol, None, false).unwrap();
            assert_eq!(j.verdict, want, "t1 = {t1}: {}", j.reason);
        }
        let p = crate::theory::predict(&m, &x0).unwrap();
        assert_eq!(p.consensus, Some(true));
    }

    #[test]
    fn cancelling_stops_runs_in_progress_promptly() {
        let (m, x0s, opts) = long_runs(2000, 4);
        let cancel = Arc::new(AtomicBool::new(false));
        let flag = Arc::clone(&cancel);
        let setter = std::thread::spawn(move || {
            std::thread::sleep(Duration::from_millis(50));
            flag.store(true, Ordering::Relaxed);
            Instant::now()
        });
        let out = run_batch_with(&m, &x0s, (0.0, 1e12), &opts, Some(cancel), None).unwrap();
        let ended = Instant::now();
        let set_at = setter.join().unwrap();
        let lag = ended.saturating_duration_since(set_at);
        // The statuses below show the behaviour; the bound catches a flag that
        // is never read, with room for a loaded machine.
        assert!(lag < Duration::from_secs(20), "runs went on for {lag:?}");
        let statuses: Vec<_> = out.iter().map(|r| r.status).collect();
        assert!(
            statuses
                .iter()
                .all(|s| *s == "interrupted" || *s == "cancelled"),
            "{statuses:?}"
        );
        assert!(statuses.contains(&"interrupted"), "{statuses:?}");
        for r in out.iter().filter(|r| r.status == "interrupted") {
            assert!(r.t_final > 0.0 && r.t_final < 1e12 && r.naccept > 0);
            assert!(r.x_final.iter().all(|x| x.is_finite()));
        }
    }

    #[test]
    fn a_huge_thread_count_is_refused_before_any_thread_starts() {
        let (m, x0s, mut opts) = long_runs(10, 2);
        opts.threads = Some(1_000_000);
        let start = Instant::now();
        let e = run_batch(&m, &x0s, (0.0, 1.0), &opts).unwrap_err();
        assert!(start.elapsed() < Duration::from_secs(20));
        assert!(e.to_string().contains("threads"), "{e}");
        opts.threads = Some(max_threads());
        assert!(run_batch(&m, &x0s, (0.0, 1.0), &opts).is_ok());
    }

    fn ring(n: usize) -> Model {
        SingleIntegrator::fixed(
            Graph::ring(n, 1).unwrap(),
            Saturation::symmetric(1.0).unwrap(),
        )
        .unwrap()
        .into()
    }

    /// Three runs on a ring of 6: mean 0.2 (consensus), mean 3 (none), and
    /// mean -0.4 from a wide start.
    const X0S: [f64; 18] = [
        3.0, -2.0, 0.5, 1.0, -1.5, 0.2, 3.0, 3.5, 2.5, 3.0, 2.8, 3.2, -6.0, 5.0, -4.0, 3.0, 0.0,
        -0.4,
    ];

    #[test]
    fn verdicts_until_settled_are_decided_and_agree_with_the_theory() {
        let opts = BatchOptions {
            until_settled: true,
            ..BatchOptions::default()
        };
        let out = run_batch(&ring(6), &X0S, (0.0, f64::NAN), &opts).unwrap();
        let got: Vec<_> = out.iter().map(|r| r.verdict).collect();
        assert_eq!(
            got,
            [Verdict::Consensus, Verdict::NoConsensus, Verdict::Consensus]
        );
        for r in &out {
            assert_eq!(r.consensus, r.predicted.unwrap(), "{r:?}");
            assert!(r.t_final >= 0.0 && r.t_final.is_finite());
        }
    }

    #[test]
    fn a_short_span_is_undecided_and_a_tolerance_in_the_noise_band_too() {
        let m = ring(6);
        let out = run_batch(&m, &X0S[..6], (0.0, 1.0), &BatchOptions::default()).unwrap();
        assert_eq!(out[0].verdict, Verdict::Undecided);
        assert!(!out[0].consensus && out[0].time_to_consensus.is_none());
        // The noise band is at least 10 atol = 1e-8: a tolerance of 5e-9
        // lies inside it, however long the run.
        let opts = BatchOptions {
            consensus_tol: Some(5e-9),
            ..BatchOptions::default()
        };
        let out = run_batch(&m, &X0S[..6], (0.0, 300.0), &opts).unwrap();
        assert_eq!(out[0].verdict, Verdict::Undecided);
        let out = run_batch(&m, &X0S[..6], (0.0, 300.0), &BatchOptions::default()).unwrap();
        assert_eq!(out[0].verdict, Verdict::Consensus);
        assert!(out[0].time_to_consensus.unwrap() < 300.0);
    }

    #[test]
    fn bad_tolerances_and_models_without_a_horizon_are_refused() {
        let m = ring(6);
        for tol in [-1.0, 0.0, f64::NAN, f64::INFINITY] {
            let opts = BatchOptions {
                consensus_tol: Some(tol),
                ..BatchOptions::default()
            };
            let e = run_batch(&m, &X0S[..6], (0.0, 1.0), &opts).unwrap_err();
            assert!(e.to_string().contains("consensus_tol"), "{e}");
        }
        let g = Graph::from_edges(4, &[(0, 1, 1.0), (2, 3, 1.0)], false).unwrap();
        let m: Model = SingleIntegrator::fixed(g, Saturation::symmetric(1.0).unwrap())
            .unwrap()
            .into();
        let opts = BatchOptions {
            until_settled: true,
            ..BatchOptions::default()
        };
        let e = run_batch(&m, &[0.0, 1.0, 2.0, 3.0], (0.0, 1.0), &opts).unwrap_err();
        assert!(e.to_string().contains("connected"), "{e}");
    }

    #[test]
    fn the_batch_size_estimate_counts_every_run_and_saturates() {
        // The refusal itself is tested from Python, where the process-wide
        // budget can be lowered without racing other tests.
        assert!(batch_bytes(1000, 50) >= 1000 * 2 * 50 * 8);
        assert_eq!(batch_bytes(usize::MAX, 3), usize::MAX);
        assert_eq!(batch_bytes(3, usize::MAX), usize::MAX);
    }
}
