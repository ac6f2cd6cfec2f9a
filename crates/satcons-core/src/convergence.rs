//! How fast a run reached consensus, measured from its recorded samples.
//!
//! The paper proves that the agents agree; this module measures how fast,
//! from the samples `(t_k, y_k)` a run recorded (no dense output):
//!
//! - the *spread* `E(t) = max_i x_i - min_i x_i` (positions, for double
//!   integrators; for agents in `R^d` the largest spread of one component,
//!   as in [`crate::model::vector`]), taken as its suffix maximum `max_{j >= k} E(t_j)` so that
//!   "below `eps`" means "below `eps` from here to the end";
//! - the time to `eps`-consensus: the first sample from which the spread
//!   stays at most `eps`, with the gap to the sample before it as the
//!   resolution (the crossing lies between the two);
//! - `T_lin`: the first sample from which every agent stays inside its
//!   linear region (where `sigma` is the identity: velocities, for double
//!   integrators; for agents in `R^d` every component inside the agent's
//!   interval, or `||x_i|| <= s_i` for the radial map); the smooth
//!   saturation has none;
//! - the exponential rate of the spread over the final linear phase: a
//!   least-squares line through `ln E` on the second half (in time) of the
//!   samples after `T_lin` whose spread is above the round-off floor, with
//!   the rates of that window's two halves beside it (they differ while
//!   faster modes still show), set beside the rate the linear theory gives
//!   ([`Reference`]). On a fixed undirected graph (single integrators, up
//!   to [`FIEDLER_LIMIT`] agents) the rate is fitted instead to the
//!   projection of `x` onto the Fiedler vector, the slowest mode itself,
//!   whose linear flow is the single exponential `exp(-lambda_2 t)`: the
//!   spread's fit cannot tell `lambda_2` from a close `lambda_3`. A note
//!   says which was fitted.
//!
//! Every time is a sample time: a report is as fine as the samples, and a
//! run of the default `auto` method records few samples once it has gone
//! linear, so a caller who wants the rate passes output times.
//!
//! ```
//! use satcons_core::{graph::Graph, model::{Model, SingleIntegrator}, saturation::Saturation};
//! use satcons_core::{convergence::{report, ReportOptions}, ode::{solve, Options, Output}};
//! let g = Graph::ring(10, 1).unwrap();
//! let m: Model = SingleIntegrator::fixed(g, Saturation::Identity).unwrap().into();
//! let x0: Vec<f64> = (0..10).map(|i| (i as f64 * 0.7).sin()).collect();
//! let t_eval = (0..=240).map(|k| k as f64 * 0.25).collect();
//! let o = Options { rtol: 1e-10, atol: 1e-14, output: Output { t_eval: Some(t_eval), ..Output::default() }, ..Options::default() };
//! let sol = solve(&m, (0.0, 60.0), &x0, &o).unwrap();
//! // The run's tolerances set the floor of the spreads the rate is fitted to.
//! let ro = ReportOptions { accuracy: Some((o.rtol, o.atol)), ..ReportOptions::default() };
//! let r = report(&m, &sol.t, &sol.y, &ro).unwrap();
//! let lambda_2 = 2.0 * (1.0 - (2.0 * std::f64::consts::PI / 10.0).cos());
//! let fit = r.fit.as_ref().unwrap();
//! assert!((fit.rate / lambda_2 - 1.0).abs() < 0.02);
//! ```

pub mod study;

use crate::error::{Error, Result};
use crate::graph::{Graph, DENSE_LIMIT};
use crate::interrupt::Poll;
use crate::limits;
use crate::model::vector::VectorIntegrator;
use crate::model::{Model, Topology};
use crate::ode::OdeSystem;
use crate::saturation::Saturation;
use crate::verdict::Accuracy;

/// The spreads a report gives the time to, by default.
pub const DEFAULT_EPS: [f64; 5] = [1e-1, 1e-2, 1e-3, 1e-4, 1e-6];

/// The fewest samples a rate is fitted to; fewer give a note instead.
pub const MIN_FIT_SAMPLES: usize = 8;

/// Above this many agents the eigenvalues of a directed Laplacian (a dense
/// nonsymmetric Schur decomposition, some ten times the cost of the
/// symmetric one) are not computed.
pub const DIRECTED_SPECTRUM_LIMIT: usize = 1000;

/// The round-off floor of a spread, in units of `f64::EPSILON` times the
/// largest `|x_i|` at the end: below it differences of nearly equal
/// positions are noise.
pub const FLOOR_ULPS: f64 = 1000.0;

/// What a report is asked for.
#[derive(Debug, Clone, PartialEq)]
pub struct ReportOptions {
    /// The spreads to give the time to ([`DEFAULT_EPS`]).
    pub eps: Vec<f64>,
    /// Spreads at or below this are left out of the fit; `None`: the
    /// larger of [`FLOOR_ULPS`] ulps of the final scale and the
    /// integration noise band of [`ReportOptions::accuracy`].
    pub floor: Option<f64>,
    /// The run's `(rtol, atol)`, where known: the noise band
    /// `10 (atol + rtol scale)` of [`crate::verdict`] bounds the spreads
    /// that mean anything.
    pub accuracy: Option<(f64, f64)>,
    /// When the run handed over to its exact linear propagator (a proven
    /// upper bound on `T_lin`), if it did: reported beside the sampled one.
    pub linear_from: Option<f64>,
    /// Whether to compute the theory's rate ([`Reference`]); its spectrum
    /// costs more than the rest of the report on large graphs.
    pub reference: bool,
}

impl Default for ReportOptions {
    fn default() -> Self {
        ReportOptions {
            eps: DEFAULT_EPS.to_vec(),
            floor: None,
            accuracy: None,
            linear_from: None,
            reference: true,
        }
    }
}

/// The first sample from which the spread stays at most `eps`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EpsTime {
    /// The spread asked for.
    pub eps: f64,
    /// The sample's time.
    pub t: f64,
    /// The sample's index.
    pub sample: usize,
    /// The gap to the sample before (0 for the first): the crossing lies
    /// in `(t - resolution, t]`.
    pub resolution: f64,
}

/// When the agents entered their linear regions for good.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LinearPhase {
    /// The nonlinearity is nowhere the identity (the smooth saturation).
    NoRegion,
    /// Some agent is outside its linear region at the last sample.
    NotReached,
    /// From this sample on every agent is inside its linear region at
    /// every sample.
    From {
        /// The sample's time.
        t: f64,
        /// The sample's index.
        sample: usize,
        /// The gap to the sample before (0 for the first).
        resolution: f64,
    },
}

impl LinearPhase {
    /// The time the phase starts, if it does.
    pub fn time(&self) -> Option<f64> {
        match *self {
            LinearPhase::From { t, .. } => Some(t),
            _ => None,
        }
    }
}

/// A fitted exponential rate: `ln E(t) ~ a - rate t` over the window.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RateFit {
    /// The fitted rate.
    pub rate: f64,
    /// First sample time of the window.
    pub t_start: f64,
    /// Last sample time of the window.
    pub t_end: f64,
    /// Samples in the window.
    pub samples: usize,
    /// The rate fitted to the window's first half.
    pub rate_early: f64,
    /// The rate fitted to the window's second half.
    pub rate_late: f64,
    /// The largest `|ln E - fit|` over the window.
    pub max_residual: f64,
}

impl RateFit {
    /// `|rate_early - rate_late| / rate`: small once the slowest mode
    /// dominates the window.
    pub fn drift(&self) -> f64 {
        (self.rate_early - self.rate_late).abs() / self.rate.abs()
    }
}

/// The rate the linear theory gives, to set beside the fitted one.
#[derive(Debug, Clone, PartialEq)]
pub struct Reference {
    /// What it is: `"lambda_2"`, `"Re lambda_2"`, `"double-integrator
    /// rate"`, or `"none"`.
    pub name: &'static str,
    /// Its value (`None` where it is not computed).
    pub value: Option<f64>,
    /// `lambda_2` of the graph, where there is one and it was computed.
    pub lambda_2: Option<f64>,
    /// What the value means, or why there is none.
    pub note: String,
}

/// What [`report`] measures.
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    /// The spread measured: `"x"` or `"positions"`.
    pub quantity: &'static str,
    /// Number of samples.
    pub samples: usize,
    /// First and last sample times.
    pub span: (f64, f64),
    /// The spread at the first sample.
    pub initial_spread: f64,
    /// The spread at the last sample.
    pub final_spread: f64,
    /// The time to each `eps` of [`ReportOptions::eps`] that was reached,
    /// in the order given.
    pub eps_times: Vec<EpsTime>,
    /// `T_lin`, from the samples.
    pub linear: LinearPhase,
    /// [`ReportOptions::linear_from`], passed through.
    pub linear_from: Option<f64>,
    /// `T_lin - t_0`: how long some agent was saturated (`None` where the
    /// phase never ends or there is no linear region).
    pub saturated_duration: Option<f64>,
    /// The spreads at or below this were left out of the fit.
    pub floor: f64,
    /// The fitted rate, or why there is none.
    pub fit: std::result::Result<RateFit, String>,
    /// The theory's rate (`None` when not asked for).
    pub reference: Option<Reference>,
    /// Remarks a reader needs (a rate still drifting, sparse samples).
    pub notes: Vec<String>,
}

/// Measures how fast a run of `model` converged from its samples: `t`
/// (increasing) and `y` (row-major, `model.dim()` per sample).
///
/// # Errors
/// `y` not `t.len()` states, no samples, times not increasing, a
/// non-finite sample, an `eps` or `floor` not positive and finite, or an
/// interrupt.
pub fn report(model: &Model, t: &[f64], y: &[f64], opts: &ReportOptions) -> Result<Report> {
    let dim = model.dim();
    check_samples(t, y, dim)?;
    for &e in &opts.eps {
        positive("eps", e)?;
    }
    if let Some(f) = opts.floor {
        positive("floor", f)?;
    }
    if let Some((rtol, atol)) = opts.accuracy {
        for (name, v) in [("rtol", rtol), ("atol", atol)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::Ode(crate::ode::Error::BadParameter {
                    name,
                    value: v.to_string(),
                    why: "must be finite and at least 0".into(),
                }));
            }
        }
    }
    let n = model.n();
    let double = matches!(model, Model::Double(_));
    let (pos, vel) = if double {
        (0..n, n..2 * n)
    } else {
        (0..dim, 0..dim)
    };
    let k_len = t.len();
    let mut poll = Poll::new();

    // The spread at each sample, and its suffix maximum.
    let mut env = limits::vec_of("t", k_len, 0.0)?;
    for (k, e) in env.iter_mut().enumerate() {
        poll.check("the convergence report")?;
        let x = &y[k * dim..][pos.clone()];
        *e = match model {
            Model::Vector(v) => v.spread(x),
            _ => range(x),
        };
    }
    let initial_spread = env[0];
    let final_spread = env[k_len - 1];
    for k in (0..k_len - 1).rev() {
        env[k] = env[k].max(env[k + 1]);
    }

    let mut eps_times = Vec::new();
    for &eps in &opts.eps {
        if env[k_len - 1] > eps {
            continue;
        }
        let k = env.partition_point(|&e| e > eps);
        eps_times.push(EpsTime {
            eps,
            t: t[k],
            sample: k,
            resolution: gap(t, k),
        });
    }

    let linear = match model {
        Model::Vector(v) => vector_linear_phase(v, y, &mut poll)?,
        _ => linear_phase(model.saturation(), y, dim, vel, &mut poll)?,
    };
    let linear = match linear {
        None => LinearPhase::NoRegion,
        Some(None) => LinearPhase::NotReached,
        Some(Some(k)) => LinearPhase::From {
            t: t[k],
            sample: k,
            resolution: gap(t, k),
        },
    };
    let saturated_duration = linear.time().map(|tl| tl - t[0]);

    let scale = y[(k_len - 1) * dim..][pos]
        .iter()
        .fold(0.0f64, |a, &v| a.max(v.abs()));
    let noise = opts
        .accuracy
        .map(|(rtol, atol)| Accuracy { rtol, atol, scale }.noise());
    let floor = opts.floor.unwrap_or_else(|| {
        (FLOOR_ULPS * f64::EPSILON * scale)
            .max(noise.unwrap_or(0.0))
            .max(f64::MIN_POSITIVE)
    });
    let mut notes = Vec::new();
    if let Some(noise) = noise {
        let blurred: Vec<String> = eps_times
            .iter()
            .filter(|e| e.eps <= noise)
            .map(|e| format!("{:e}", e.eps))
            .collect();
        if !blurred.is_empty() {
            notes.push(format!(
                "the integration noise band is {noise:.1e} (10 (atol + rtol max|x|)): the \
                 times to eps = {} are not resolved by the tolerances",
                blurred.join(", ")
            ));
        }
    }
    let fit = match linear {
        LinearPhase::NotReached => Err("no final linear phase: some agent is outside its \
                                        linear region at the last sample"
            .to_string()),
        LinearPhase::NoRegion => {
            notes.push(
                "the smooth saturation has no linear region: the rate is fitted to the \
                 second half of the run, where it approaches that of the linearisation"
                    .into(),
            );
            fit_tail(t, &env, 0, floor)
        }
        LinearPhase::From { sample, .. } => fit_tail(t, &env, sample, floor),
    };
    let fit = match (&linear, fiedler_of(model, opts)) {
        (LinearPhase::From { sample, .. }, Some((v2, l2, l3))) => {
            let mode = fiedler_fit(t, y, dim, &v2, *sample, floor, &mut poll)?;
            match (mode, &fit) {
                (Ok(m), spread_fit) => {
                    let spread_rate = spread_fit
                        .as_ref()
                        .map_or_else(|e| e.clone(), |f| format!("{:.4}", f.rate));
                    notes.push(format!(
                        "the rate is fitted to the projection of x onto the Fiedler vector, the \
                         slowest mode itself (lambda_2 = {l2:.4}, lambda_3 = {l3:.4}); the \
                         spread's own fit gives {spread_rate}"
                    ));
                    Ok(m)
                }
                (Err(why), _) => {
                    if l3 < 1.1 * l2 {
                        notes.push(format!(
                            "lambda_3 = {l3:.4} lies within 10% of lambda_2 = {l2:.4}, and the \
                             projection onto the Fiedler vector cannot be fitted ({why}): a fit \
                             of the spread may not separate the two"
                        ));
                    }
                    fit
                }
            }
        }
        _ => fit,
    };
    if let Ok(f) = &fit {
        if f.drift() > 0.02 {
            notes.push(format!(
                "the rate still drifts over the window ({:.4} early, {:.4} late): the \
                 slowest mode may not dominate yet; a longer run or more output times help",
                f.rate_early, f.rate_late
            ));
        }
    }
    let reference = if opts.reference {
        Some(reference(model)?)
    } else {
        None
    };
    Ok(Report {
        quantity: match model {
            Model::Double(_) => "positions",
            Model::Vector(_) => "x (largest over components)",
            Model::Single(_) => "x",
        },
        samples: k_len,
        span: (t[0], t[k_len - 1]),
        initial_spread,
        final_spread,
        eps_times,
        linear,
        linear_from: opts.linear_from,
        saturated_duration,
        floor,
        fit,
        reference,
        notes,
    })
}

fn positive(name: &'static str, v: f64) -> Result<()> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(Error::Ode(crate::ode::Error::BadParameter {
            name,
            value: v.to_string(),
            why: "must be positive and finite".into(),
        }))
    }
}

fn check_samples(t: &[f64], y: &[f64], dim: usize) -> Result<()> {
    if t.is_empty() {
        return Err(Error::Ode(crate::ode::Error::BadParameter {
            name: "t",
            value: "[]".into(),
            why: "a report needs at least one sample".into(),
        }));
    }
    if y.len() != t.len().saturating_mul(dim) {
        return Err(Error::Ode(crate::ode::Error::BadShape(format!(
            "y has {} entries, not {} samples of {dim} states",
            y.len(),
            t.len()
        ))));
    }
    crate::error::check_finite("t", t)?;
    crate::error::check_finite("y", y)?;
    if let Some(k) = (1..t.len()).find(|&k| t[k] <= t[k - 1]) {
        return Err(Error::Ode(crate::ode::Error::BadParameter {
            name: "t",
            value: format!("t[{k}] = {} after t[{}] = {}", t[k], k - 1, t[k - 1]),
            why: "sample times must increase".into(),
        }));
    }
    Ok(())
}

fn range(v: &[f64]) -> f64 {
    let (hi, lo) = v
        .iter()
        .fold((f64::NEG_INFINITY, f64::INFINITY), |(a, b), &x| {
            (a.max(x), b.min(x))
        });
    hi - lo
}

fn gap(t: &[f64], k: usize) -> f64 {
    if k == 0 {
        0.0
    } else {
        t[k] - t[k - 1]
    }
}

/// `None`: no linear region; `Some(None)`: not inside it at the end;
/// `Some(Some(k))`: inside from sample `k` on.
fn linear_phase(
    sat: &Saturation,
    y: &[f64],
    dim: usize,
    agents: std::ops::Range<usize>,
    poll: &mut Poll,
) -> Result<Option<Option<usize>>> {
    let first = agents.start;
    let mut regions: Vec<(f64, f64)> = Vec::with_capacity(agents.len());
    for i in 0..agents.len() {
        let Some(r) = sat.linear_region(i)? else {
            return Ok(None);
        };
        regions.push((r.lo, r.hi));
    }
    let inside = |k: usize| {
        y[k * dim + first..k * dim + first + regions.len()]
            .iter()
            .zip(&regions)
            .all(|(&v, &(lo, hi))| lo <= v && v <= hi)
    };
    last_run(y.len() / dim, inside, poll).map(Some)
}

/// [`linear_phase`] for agents in `R^d`: every agent's output is the
/// identity at its state ([`VectorIntegrator::is_linear_at`]).
fn vector_linear_phase(
    v: &VectorIntegrator,
    y: &[f64],
    poll: &mut Poll,
) -> Result<Option<Option<usize>>> {
    let dim = v.dim();
    if v.is_linear_at(&y[..dim]).is_none() {
        return Ok(None);
    }
    let inside = |k: usize| v.is_linear_at(&y[k * dim..(k + 1) * dim]) == Some(true);
    last_run(y.len() / dim, inside, poll).map(Some)
}

/// The first of the samples `0..samples` from which `inside` holds at
/// every sample to the end, if any.
/// The most agents whose Fiedler vector a report computes (a dense
/// symmetric eigendecomposition).
pub const FIEDLER_LIMIT: usize = 1000;

/// `(v_2, lambda_2, lambda_3)` of a single-integrator model (scalar or in
/// `R^d`) on a fixed undirected graph of at most [`FIEDLER_LIMIT`] agents, where the report
/// computes the reference and `lambda_2` is simple.
fn fiedler_of(model: &Model, opts: &ReportOptions) -> Option<(Vec<f64>, f64, f64)> {
    let g = match model {
        Model::Single(m) => match m.topology() {
            Topology::Fixed(g) => g,
            Topology::Switching(_) => return None,
        },
        Model::Vector(v) => v.graph(),
        Model::Double(_) => return None,
    };
    if !opts.reference || g.directed() || g.n() < 3 || g.n() > FIEDLER_LIMIT {
        return None;
    }
    let eig = nalgebra::SymmetricEigen::new(g.laplacian_dense().ok()?);
    let mut order: Vec<usize> = (0..g.n()).collect();
    order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
    let (l2, l3) = (eig.eigenvalues[order[1]], eig.eigenvalues[order[2]]);
    // A repeated lambda_2 has no single slowest direction.
    if !(l2 > 0.0) || !(l3 - l2 > 1e-9 * l3) {
        return None;
    }
    Some((
        eig.eigenvectors.column(order[1]).iter().copied().collect(),
        l2,
        l3,
    ))
}

/// The rate of `|v_2 . x|` over the final linear phase from `start`, where
/// `x' = -L x` makes it a single exponential, `exp(-lambda_2 t)`: fitted as
/// the spread is ([`fit_tail`]), on its suffix maximum above `floor`.
fn fiedler_fit(
    t: &[f64],
    y: &[f64],
    dim: usize,
    v2: &[f64],
    start: usize,
    floor: f64,
    poll: &mut Poll,
) -> Result<std::result::Result<RateFit, String>> {
    // Agents in R^d (agent-major): the largest projection of one component.
    let d = (dim / v2.len().max(1)).max(1);
    let mut p = limits::vec_of("t", t.len(), 0.0)?;
    for (k, pk) in p.iter_mut().enumerate() {
        poll.check("the convergence report")?;
        let x = &y[k * dim..(k + 1) * dim];
        *pk = (0..d)
            .map(|c| {
                v2.iter()
                    .enumerate()
                    .map(|(i, a)| a * x[i * d + c])
                    .sum::<f64>()
                    .abs()
            })
            .fold(0.0, f64::max);
    }
    for k in (0..t.len().saturating_sub(1)).rev() {
        p[k] = p[k].max(p[k + 1]);
    }
    Ok(fit_tail(t, &p, start, floor))
}

fn last_run(
    samples: usize,
    inside: impl Fn(usize) -> bool,
    poll: &mut Poll,
) -> Result<Option<usize>> {
    let mut from = None;
    for k in (0..samples).rev() {
        poll.check("the convergence report")?;
        if !inside(k) {
            break;
        }
        from = Some(k);
    }
    Ok(from)
}

/// The least-squares rate of `ln env` on the second half (in time) of the
/// samples from `start` whose spread is above `floor`.
fn fit_tail(
    t: &[f64],
    env: &[f64],
    start: usize,
    floor: f64,
) -> std::result::Result<RateFit, String> {
    // `env` does not increase, so the samples above the floor are a prefix.
    let end = start + env[start..].partition_point(|&e| e > floor);
    if end < start + 2 {
        return Err(format!(
            "too few samples in the final linear phase above the round-off floor {floor:.1e} \
             ({} of at least {MIN_FIT_SAMPLES}); pass more output times",
            end - start
        ));
    }
    let mid = 0.5 * (t[start] + t[end - 1]);
    let first = start + t[start..end].partition_point(|&tk| tk < mid);
    let count = end - first;
    if count < MIN_FIT_SAMPLES {
        return Err(format!(
            "too few samples in the final linear phase: {count} in the second half of \
             [{:.4e}, {:.4e}], at least {MIN_FIT_SAMPLES} needed; pass more output times \
             (t_eval)",
            t[start],
            t[end - 1]
        ));
    }
    let (rate, intercept) = line(&t[first..end], &env[first..end]);
    let half = first + count / 2;
    let (rate_early, _) = line(&t[first..half], &env[first..half]);
    let (rate_late, _) = line(&t[half..end], &env[half..end]);
    let max_residual = (first..end)
        .map(|k| (env[k].ln() - (intercept - rate * t[k])).abs())
        .fold(0.0, f64::max);
    Ok(RateFit {
        rate,
        t_start: t[first],
        t_end: t[end - 1],
        samples: count,
        rate_early,
        rate_late,
        max_residual,
    })
}

/// `(rate, a)` of the least-squares line `ln e ~ a - rate t`, centred for
/// accuracy.
fn line(t: &[f64], e: &[f64]) -> (f64, f64) {
    let m = t.len() as f64;
    let tm = t.iter().sum::<f64>() / m;
    let lm = e.iter().map(|v| v.ln()).sum::<f64>() / m;
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for (&tk, &ek) in t.iter().zip(e) {
        sxy += (tk - tm) * (ek.ln() - lm);
        sxx += (tk - tm) * (tk - tm);
    }
    let slope = if sxx > 0.0 { sxy / sxx } else { 0.0 };
    (-slope, lm - slope * tm)
}

/// The linear theory's rate for `model`: `lambda_2` (fixed undirected),
/// `Re lambda_2` (fixed directed, dense, up to
/// [`DIRECTED_SPECTRUM_LIMIT`] agents), the slowest root of
/// `mu^2 + lambda mu + lambda = 0` over the spectrum (double
/// integrators), and none for schedules.
///
/// # Errors
/// A spectrum that cannot be computed (an iteration that does not
/// converge, or an interrupt).
pub fn reference(model: &Model) -> Result<Reference> {
    match model {
        // Once linear, each component follows the scalar flow on the same
        // graph, `x[., k]' = -L x[., k]`: the scalar model's rate.
        Model::Vector(v) => {
            let mut r = reference(&Model::Single(v.scalar().clone()))?;
            r.note = format!(
                "per component (the linear flow of agents in R^d is the scalar one on each \
                 component): {}",
                r.note
            );
            Ok(r)
        }
        Model::Single(m) => match m.topology() {
            Topology::Switching(_) => Ok(Reference {
                name: "none",
                value: None,
                lambda_2: None,
                note: "a switching graph has no single lambda_2; the fitted rate stands alone"
                    .into(),
            }),
            Topology::Fixed(g) if g.directed() => directed_reference(g),
            Topology::Fixed(g) => {
                let l2 = g.algebraic_connectivity()?;
                Ok(Reference {
                    name: "lambda_2",
                    value: Some(l2),
                    lambda_2: Some(l2),
                    note: "the spread of x' = -L x decays at rate lambda_2 once its slowest \
                           mode dominates"
                        .into(),
                })
            }
        },
        Model::Double(m) if m.schedule().is_some() => Ok(Reference {
            name: "none",
            value: None,
            lambda_2: None,
            note: "a switching graph has no single lambda_2; the fitted rate stands alone".into(),
        }),
        Model::Double(m) => {
            let g = m.graph();
            if g.directed() {
                return Ok(Reference {
                    name: "none",
                    value: None,
                    lambda_2: None,
                    note: "not computed for double integrators on directed graphs".into(),
                });
            }
            if g.n() == 1 {
                return Ok(Reference {
                    name: "none",
                    value: None,
                    lambda_2: Some(0.0),
                    note: "a single agent has no disagreement".into(),
                });
            }
            let l2 = g.algebraic_connectivity()?;
            let lmax = g.lambda_max()?;
            Ok(Reference {
                name: "double-integrator rate",
                value: Some(double_rate(l2).min(double_rate(lmax))),
                lambda_2: Some(l2),
                note: format!(
                    "the slowest decay of mu^2 + lambda mu + lambda = 0 over the Laplacian's \
                     spectrum (lambda_2 = {l2:.6}, lambda_max = {lmax:.6}), attained at one \
                     of its ends"
                ),
            })
        }
    }
}

/// The decay rate of the slower root of `mu^2 + lambda mu + lambda = 0`:
/// `lambda / 2` for `lambda < 4` (complex roots), else
/// `(lambda - sqrt(lambda^2 - 4 lambda)) / 2`. It rises on `(0, 4]` and
/// falls towards 1 after, so its minimum over a spectrum is at one end.
pub fn double_rate(lambda: f64) -> f64 {
    if lambda <= 4.0 {
        0.5 * lambda
    } else {
        // (l - sqrt(l^2 - 4l)) / 2 = 2l / (l + sqrt(l^2 - 4l)), without cancellation.
        2.0 * lambda / (lambda + (lambda * lambda - 4.0 * lambda).sqrt())
    }
}

fn directed_reference(g: &Graph) -> Result<Reference> {
    let n = g.n();
    let none = |note: String| Reference {
        name: "Re lambda_2",
        value: None,
        lambda_2: None,
        note,
    };
    if n > DIRECTED_SPECTRUM_LIMIT.min(DENSE_LIMIT) {
        return Ok(none(format!(
            "not computed: the directed spectrum is dense and n = {n} is above \
             {DIRECTED_SPECTRUM_LIMIT}"
        )));
    }
    if n == 1 {
        return Ok(none("a single agent has no disagreement".into()));
    }
    match directed_lambda_2(g)? {
        Some((re, im)) => Ok(Reference {
            name: "Re lambda_2",
            value: Some(re),
            lambda_2: None,
            note: if im.abs() > 1e-9 * re.abs().max(1.0) {
                format!(
                    "the slowest nonzero eigenvalue of L is complex ({re:.6} +/- {:.6}i): \
                     the spread oscillates about its decay",
                    im.abs()
                )
            } else {
                "the slowest nonzero eigenvalue of L is real".into()
            },
        }),
        None => Ok(none(
            "not computed: the Schur decomposition did not converge".into(),
        )),
    }
}

/// `(Re, Im)` of the eigenvalue of a directed Laplacian with the smallest
/// real part once the one nearest zero is set aside; `None` where the
/// Schur iteration does not converge.
///
/// # Errors
/// As [`Graph::laplacian_dense`].
pub fn directed_lambda_2(g: &Graph) -> Result<Option<(f64, f64)>> {
    let l = g.laplacian_dense()?;
    let Some(schur) = nalgebra::linalg::Schur::try_new(l, 1e-14, 100 * g.n().max(10)) else {
        return Ok(None);
    };
    let mut ev: Vec<(f64, f64)> = schur
        .complex_eigenvalues()
        .iter()
        .map(|z| (z.re, z.im))
        .collect();
    let zero = (0..ev.len())
        .min_by(|&a, &b| ev[a].0.hypot(ev[a].1).total_cmp(&ev[b].0.hypot(ev[b].1)))
        .unwrap_or(0);
    ev.swap_remove(zero);
    Ok(ev.into_iter().min_by(|a, b| a.0.total_cmp(&b.0)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::SingleIntegrator;

    fn single(g: Graph, sat: Saturation) -> Model {
        SingleIntegrator::fixed(g, sat).unwrap().into()
    }

    #[test]
    fn an_exact_exponential_gives_its_rate_and_eps_times() {
        // Two agents at +-e^{-t}/2 on a path (spread e^{-t}): the samples
        // need not come from a solver.
        let m = single(Graph::path(2).unwrap(), Saturation::Identity);
        let t: Vec<f64> = (0..=100).map(|k| k as f64 * 0.2).collect();
        let y: Vec<f64> = t
            .iter()
            .flat_map(|&tk| [0.5 * (-tk).exp(), -0.5 * (-tk).exp()])
            .collect();
        let r = report(&m, &t, &y, &ReportOptions::default()).unwrap();
        let f = r.fit.unwrap();
        assert!((f.rate - 1.0).abs() < 1e-12, "{}", f.rate);
        assert!(f.max_residual < 1e-12);
        // e^{-t} <= 1e-2 from t = ln 100 = 4.605: the sample 4.8.
        let e2 = r.eps_times.iter().find(|e| e.eps == 1e-2).unwrap();
        assert_eq!(e2.sample, 24);
        assert!((e2.resolution - 0.2).abs() < 1e-12);
        assert!(e2.t >= 100f64.ln() && e2.t - e2.resolution < 100f64.ln());
        // e^{-20} = 2e-9 < 1e-6: every eps is reached.
        assert_eq!(r.eps_times.len(), 5);
        assert_eq!(
            r.linear,
            LinearPhase::From {
                t: 0.0,
                sample: 0,
                resolution: 0.0
            }
        );
    }

    #[test]
    fn the_linear_phase_starts_where_the_last_agent_enters() {
        let m = single(Graph::path(2).unwrap(), Saturation::symmetric(1.0).unwrap());
        let t = [0.0, 1.0, 2.0, 3.0];
        // Agent 0 leaves the region at t = 1 and is back from t = 2.
        let y = [0.5, 0.0, 1.5, 0.0, 0.9, 0.1, 0.6, 0.3];
        let r = report(&m, &t, &y, &ReportOptions::default()).unwrap();
        assert_eq!(
            r.linear,
            LinearPhase::From {
                t: 2.0,
                sample: 2,
                resolution: 1.0
            }
        );
        assert_eq!(r.saturated_duration, Some(2.0));
        assert!(r.fit.unwrap_err().contains("too few samples"));
    }

    #[test]
    fn bad_samples_are_named() {
        let m = single(Graph::path(2).unwrap(), Saturation::Identity);
        let err = |t: &[f64], y: &[f64]| {
            report(&m, t, y, &ReportOptions::default())
                .unwrap_err()
                .to_string()
        };
        assert!(err(&[], &[]).contains("t"));
        assert!(err(&[0.0, 1.0], &[0.0; 3]).contains("y has 3"));
        assert!(err(&[0.0, 0.0], &[0.0; 4]).contains("increase"));
        let o = ReportOptions {
            eps: vec![-1.0],
            ..ReportOptions::default()
        };
        assert!(report(&m, &[0.0], &[0.0, 1.0], &o)
            .unwrap_err()
            .to_string()
            .contains("eps"));
    }

    #[test]
    fn the_double_rate_matches_the_roots() {
        for l in [0.3f64, 2.0, 4.0, 5.0, 50.0] {
            let disc = l * l - 4.0 * l;
            let slow = if disc < 0.0 {
                l / 2.0
            } else {
                (l - disc.sqrt()) / 2.0
            };
            assert!((double_rate(l) - slow).abs() < 1e-12 * l.max(1.0));
        }
    }
}
