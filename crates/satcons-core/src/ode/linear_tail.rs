//! The exact linear tail, a stepper of its own: once the system proves that the rest of its flow
//! is `x' = M x` ([`OdeSystem::linear_tail`]), steps are taken with the
//! Chebyshev propagator `exp(h M)` ([`crate::ode::expmv`]), or the
//! shift-and-invert Krylov one ([`crate::ode::shift_invert`]) where the
//! expansion would need many products, instead of Dormand–Prince stages,
//! whose step the stability limit `3.3 / |M|` would hold however smooth
//! the solution.
//!
//! Each step is exact up to the expansion's cut, which is kept below a
//! hundredth of the tolerance. Its length is set by what the run records:
//! the output between the step's ends (dense output, `t_eval`, the energy
//! midpoint) is the cubic Hermite interpolant, whose error is at most
//! `h^4 / 384 max |x''''|`, and `x'''' = M^4 x(t)` has a 2-norm that never
//! grows along a flow with `M` symmetric and negative semidefinite; so
//! `h^4 / 384 ||M^4 x(t_n)||_2 <= atol + rtol max_i |x_i|` bounds every
//! component's interpolation error by the tolerance at the state's size. The same holds
//! with the `q`-th derivative for `q = 1, 2, 3` (the Peano kernels of the
//! Hermite cubic give the constants in [`PEANO`]), and a step may take the
//! longest that any of the four allows: near consensus the fourth
//! derivative only sees the round-off of the state in its fastest modes
//! (`|M|^4 u ||x||`), which barely moves it, and the lower derivatives see
//! that the solution has settled.

use std::cell::Cell;

use super::common::Tolerances;
use super::error::Result;
use super::linalg::arnoldi::ShiftInvertArnoldi;
use super::linalg::expmv;
use super::linalg::shift_invert::{Outcome, ShiftInvert};
use super::linalg::{norm2_scaled as norm2, norm_inf};
use super::run::{Attempt, Ended, Observed, Plan, Stepper, Track};
use super::solution::StopReason;
use super::system::{LinearFlow, OdeSystem, Rate};

/// The propagator's name in [`crate::ode::Solution::method`].
pub(super) const LINEAR: &str = "the exact linear propagator";
/// Vectors of the state's length the tail holds: the slopes at a step's
/// ends, its end state, three for the propagators' recurrences and two
/// tolerance vectors.
pub(super) const WORK_VECTORS: usize = 8;
/// A step this close to a stop (as a fraction of it) is stretched to it,
/// as Dormand–Prince's are.
const STRETCH: f64 = 1.01;
/// The share of the tolerance the expansion's cut may take.
const CUT_SHARE: f64 = 0.01;
/// How much a step may grow on the last where nothing is interpolated: the
/// recorded states are exact, and this keeps them at least one per
/// doubling of the step.
const GROWTH: f64 = 2.0;
/// Safety factor on the interpolation bounds' step.
const SAFE: f64 = 0.9;
/// `sup_theta int |K_q(theta, s)| ds` for the Peano kernels `K_q` of cubic
/// Hermite interpolation on `[0, 1]`, `q = 1..4` (with the end slopes'
/// weights for `q = 1`): the interpolant errs by at most
/// `PEANO[q-1] h^q sup |x^(q)|`.
const PEANO: [f64; 4] = [3.0 / 4.0, 1.0 / 16.0, 1.0 / 96.0, 1.0 / 384.0];
/// Chebyshev products over the rest of a segment from which a
/// shift-and-invert propagator is worth trying. Trying costs an assembly of
/// `M` and a fill-reducing analysis, which on graphs whose factor fills in
/// (3-D grids, expanders) is wasted: about as much as a thousand products.
const SHIFT_INVERT_FROM: f64 = 5000.0;
/// Chebyshev products a segment spends before a shift-and-invert
/// propagator is tried at all: its analysis costs about a thousand products
/// where the factor fills in, and the expansion often needs far fewer than
/// [`SHIFT_INVERT_FROM`] predicts, since once the state has settled its
/// steps stand. Spending half that price first (renting before buying)
/// keeps the analysis off the runs that settle fast, at a cost of at most
/// this many products on those that do not.
const SHIFT_INVERT_AFTER: usize = 500;
/// Solves a shift-and-invert step is expected to take, for its cost.
const SOLVES_PER_STEP: f64 = 30.0;
/// `radius * span` over the rest of a segment from which a directed flow
/// is handed over: Dormand–Prince would take about a third as many
/// steps, of six products each, against an LU factorisation and a few
/// dozen steps of a few dozen solves.
const DIRECTED_FROM: f64 = 3000.0;
/// `radius * h` below which a directed step that does not converge hands
/// the segment back to Dormand–Prince, whose steps are about `3.3 /
/// radius` long.
const DIRECTED_GIVE_UP: f64 = 300.0;

/// What a step of the tail did.
enum Propagated {
    /// An expansion or a Krylov step moved the state.
    Moved,
    /// The state stood (no expansion; zero slopes).
    Stood,
    /// The shift-and-invert step failed and was dropped: take the step
    /// again with the expansion.
    Retry,
}

/// What the policy keeps of the tail between its turns.
pub(super) struct Memory {
    /// Until when a directed tail is not tried again: its propagator could
    /// not be made, or its steps did not converge.
    directed_refused_until: Cell<f64>,
    /// When the run began (directed retries wait for the time since then to
    /// double).
    t_start: f64,
    /// No tail is tried again on this run.
    closed: Cell<bool>,
}

impl Memory {
    /// Nothing refused yet, on a run that began at `t_start`.
    pub(super) fn new(t_start: f64) -> Self {
        Memory {
            directed_refused_until: Cell::new(f64::NEG_INFINITY),
            t_start,
            closed: Cell::new(false),
        }
    }

    /// No tail is tried again on this run (it could not be given its work
    /// vectors).
    pub(super) fn refuse_for_good(&self) {
        self.closed.set(true);
    }
}

/// Whether the tail would take the run where it stands: the system proves
/// the rest of the flow linear, and a directed flow's segment is long
/// enough for it and it is not refused there. What [`Run::enter`] checks
/// before anything is copied (this runs after every step).
pub(super) fn worth_entering<S: OdeSystem + ?Sized>(tr: &Track<'_, S>, memory: &Memory) -> bool {
    if memory.closed.get() {
        return false;
    }
    match tr.sys.linear_tail(tr.t, &tr.y) {
        None => false,
        Some(tail) => {
            tail.flow == LinearFlow::Symmetric || directed_worth(tr, memory, tail.radius, tail.rate)
        }
    }
}

/// Whether a directed tail may be tried here: not refused, and the rest
/// of the segment long enough ([`DIRECTED_FROM`]).
fn directed_worth<S: OdeSystem + ?Sized>(
    tr: &Track<'_, S>,
    memory: &Memory,
    radius: f64,
    rate: Option<(Rate, f64)>,
) -> bool {
    tr.t >= memory.directed_refused_until.get() && radius * rest_elapsed(tr, rate) >= DIRECTED_FROM
}

/// How far the flow of `M0` advances over the rest of the segment: its
/// length for a constant `M`, `int f` with a rate.
fn rest_elapsed<S: OdeSystem + ?Sized>(tr: &Track<'_, S>, rate: Option<(Rate, f64)>) -> f64 {
    let span = tr.next_break.unwrap_or(tr.t1) - tr.t;
    match rate {
        None => span,
        Some((f, _)) => f.integral(tr.t, tr.t + span),
    }
}

/// The tail's vectors.
struct Work {
    /// The slope `M y` at the step's start, and `M y1` at its end.
    slope: Vec<f64>,
    end: Vec<f64>,
    /// The state at the step's end.
    y1: Vec<f64>,
    /// The propagators' recurrences and the step bounds' products.
    scratch: [Vec<f64>; 3],
    tol: Tolerances,
}

impl Work {
    /// The vectors, allocated fallibly (checked against the budget first).
    fn new(n: usize, opts: &super::options::Options) -> Result<Self> {
        let v = || super::limits::vec_of("x0", n, 0.0);
        Ok(Work {
            slope: v()?,
            end: v()?,
            y1: v()?,
            scratch: [v()?, v()?, v()?],
            tol: Tolerances::new(n, opts),
        })
    }

    /// The cubic Hermite interpolant's coefficients of component `i` over
    /// the step of `h` just taken (in [`super::tableau::contd5`]'s form).
    fn hermite(&self, y: &[f64], i: usize, h: f64) -> [f64; 5] {
        let ydiff = self.y1[i] - y[i];
        let bspl = h * self.slope[i] - ydiff;
        [y[i], ydiff, bspl, ydiff - h * self.end[i] - bspl, 0.0]
    }
}

/// The exact linear tail as a stepper of the run `tr`.
pub(super) struct Run<'t, 'a, S: OdeSystem + ?Sized> {
    tr: &'t mut Track<'a, S>,
    w: Work,
    tail: Tail,
    /// The kind of flow the propagator is on.
    flow: LinearFlow,
    /// The rate of the propagator's `M(t) = f(t) M0`, and the time at which
    /// the system gives `f M0`, where it has one.
    rate: Option<(Rate, f64)>,
    memory: &'t Memory,
    /// The tail cannot go on: the run goes back to Dormand–Prince.
    handed_back: bool,
}

/// The propagator's state on the current segment.
#[derive(Default)]
struct Tail {
    /// The bound on `|M|` of the current segment.
    radius: f64,
    /// Linear invariants `w` (`w^T M = 0`, so `M w = 0` for a symmetric
    /// `M`): directions the flow never moves, for the energy in `stands`;
    /// for a directed flow, the left null vector the propagator needs.
    kernel: Vec<Vec<f64>>,
    /// The directed flow's propagator.
    arnoldi: Option<ShiftInvertArnoldi>,
    /// The symmetric flow's shift-and-invert propagator, where it pays.
    krylov: Option<ShiftInvert>,
    /// `nmatvec` when the segment began, and whether the shift-and-invert
    /// propagator has been tried on it (see [`SHIFT_INVERT_AFTER`]).
    segment_from: usize,
    krylov_tried: bool,
    /// The last step tried.
    h_prev: f64,
    /// The longest step a directed one may take after one that did not
    /// converge, and when that one failed: the cap holds until the time
    /// since the start has doubled, and then doubles (see
    /// `directed_retry`: the modes a step must resolve thin out as the
    /// flow goes on).
    cap: f64,
    failed_at: f64,
    /// The step just taken stood (recorded zero slopes).
    stood: bool,
}

/// What the tail does after an attempt that did not move the state.
enum Failed {
    /// Take the step again (its size chosen afresh).
    Retry,
    /// Hand the segment back to Dormand–Prince.
    HandBack,
}

impl<'t, 'a, S: OdeSystem + ?Sized> Run<'t, 'a, S> {
    /// The tail at the current state of `tr`, where the system proves the
    /// rest of its flow linear (`h_last` the last step Dormand–Prince
    /// tried, from which the first step grows), beside `held` vectors of
    /// other steppers; `Ok(None)` where it does not, or the directed
    /// propagator cannot be made (then refused as [`Memory`] records).
    ///
    /// # Errors
    /// [`crate::ode::Error::MemoryBudget`] where its vectors do not fit.
    pub(super) fn enter(
        tr: &'t mut Track<'a, S>,
        memory: &'t Memory,
        h_last: f64,
        held: usize,
    ) -> Result<Option<Self>> {
        if memory.closed.get() {
            return Ok(None);
        }
        let Some(tail) = tr.sys.linear_tail(tr.t, &tr.y) else {
            return Ok(None);
        };
        if tail.flow == LinearFlow::Stochastic
            && !directed_worth(tr, memory, tail.radius, tail.rate)
        {
            return Ok(None);
        }
        tr.room_for(WORK_VECTORS + held)?;
        let kernel: Vec<Vec<f64>> = tr
            .sys
            .linear_invariants()
            .into_iter()
            .filter(|inv| inv.time_weights.is_none() && inv.weights.len() == tr.n)
            .map(|inv| inv.weights)
            .collect();
        let mut run = Run {
            w: Work::new(tr.n, tr.opts)?,
            tr,
            tail: Tail {
                radius: tail.radius,
                kernel,
                h_prev: h_last,
                cap: f64::INFINITY,
                failed_at: f64::NEG_INFINITY,
                ..Tail::default()
            },
            flow: tail.flow,
            rate: tail.rate,
            memory,
            handed_back: false,
        };
        if tail.flow == LinearFlow::Stochastic {
            let kernel = std::mem::take(&mut run.tail.kernel);
            run.tail.arnoldi = run.arnoldi_for(tail.radius, kernel.first());
            run.tail.kernel = kernel;
            if run.tail.arnoldi.is_none() {
                return Ok(None);
            }
        }
        run.tr.linear_from.get_or_insert(run.tr.t);
        Ok(Some(run))
    }

    /// `slope = M y` at the state reached.
    fn start_slope(&mut self) {
        let t = self.tr.t;
        self.tr.sys.apply_linear(t, &self.tr.y, &mut self.w.slope);
        self.tr.stats.nmatvec += 1;
    }

    /// Runs `f` on the segment's state, taken out of `self` meanwhile.
    fn with_tail<R>(&mut self, f: impl FnOnce(&mut Self, &mut Tail) -> R) -> R {
        let mut tail = std::mem::take(&mut self.tail);
        let out = f(self, &mut tail);
        self.tail = tail;
        out
    }

    /// The tail's next step (see [`Self::tail_step`]), at most its cap;
    /// on a symmetric flow whose expansion has spent
    /// [`SHIFT_INVERT_AFTER`] products, first the shift-and-invert
    /// propagator where it pays.
    fn next_step(&mut self, tail: &mut Tail) -> f64 {
        let spent = self.tr.stats.nmatvec - tail.segment_from;
        if tail.arnoldi.is_none() && !tail.krylov_tried && spent >= SHIFT_INVERT_AFTER {
            tail.krylov_tried = true;
            tail.krylov = self.shift_invert_for(tail.radius, &tail.kernel);
        }
        let long = tail.krylov.is_some() || tail.arnoldi.is_some();
        let h = self
            .tail_step(tail.radius, tail.h_prev, &tail.kernel, long)
            .min(tail.cap);
        tail.h_prev = h;
        h
    }

    /// The tail's step of `plan`: `y1 = exp(h M) y` and `end = M y1`.
    fn attempt_step(&mut self, tail: &mut Tail, plan: &Plan) -> Attempt {
        let radius = tail.radius;
        let step = match tail.arnoldi.as_mut() {
            Some(a) => self.propagate_directed(radius, plan, a),
            None => self.propagate(radius, plan, &tail.kernel, &mut tail.krylov),
        };
        let Some(step) = step else {
            return Attempt::Stop(StopReason::Interrupted { t: self.tr.t });
        };
        tail.stood = match step {
            Propagated::Retry => {
                if let Failed::HandBack = self.tail_failed(tail, plan) {
                    self.handed_back = true;
                }
                return Attempt::Retry(plan.h);
            }
            Propagated::Stood => true,
            Propagated::Moved => false,
        };
        // Nothing is recorded that load_result would refuse: an
        // expansion of a state near the float range can overflow.
        let bad = |v: &[f64]| v.iter().position(|x| !x.is_finite());
        if let Some(index) = bad(&self.w.y1).or_else(|| bad(&self.w.end)) {
            // At the step's end, as Dormand–Prince reports it.
            return Attempt::Stop(StopReason::NonFinite {
                t: self.tr.t + plan.h,
                index,
            });
        }
        self.tr.stats.naccept += 1;
        self.tr.stats.nlinear += 1;
        // Held until the time since the start has doubled, and for four
        // steps at least; then free to double from step to step until
        // the next failure, which costs one step.
        let t_start = self.memory.t_start;
        if self.tr.t - tail.failed_at >= (tail.failed_at - t_start).max(4.0 * tail.cap) {
            tail.cap *= 2.0;
        }
        Attempt::Accept(plan.h)
    }

    /// A step that failed to converge: a directed one halves the cap, and
    /// hands the segment back where the cap falls below
    /// [`DIRECTED_GIVE_UP`]; a symmetric one is retried by the expansion.
    fn tail_failed(&mut self, tail: &mut Tail, plan: &Plan) -> Failed {
        self.tr.stats.nreject += 1;
        if tail.arnoldi.is_none() {
            return Failed::Retry;
        }
        tail.cap = 0.5 * plan.h;
        tail.failed_at = self.tr.t;
        if tail.cap * tail.radius >= DIRECTED_GIVE_UP {
            return Failed::Retry;
        }
        self.memory
            .directed_refused_until
            .set(self.directed_retry(tail.radius));
        Failed::HandBack
    }

    /// Takes the accepted step of `plan`: output, the new state, at a
    /// breakpoint the next segment's propagator (or the hand-back), the
    /// monitors and the steady state; a stop when the run ends here.
    fn take_step(&mut self, tail: &mut Tail, plan: &Plan) -> Option<StopReason> {
        let h = plan.h;
        let w = &self.w;
        let t_new = plan.t_new(self.tr.t);
        if let Some(stop) = self.tr.record(t_new, h, &w.y1, |y, i| w.hermite(y, i, h)) {
            return Some(stop);
        }
        self.tr.advance(plan, &mut self.w.y1);
        std::mem::swap(&mut self.w.slope, &mut self.w.end);
        if plan.is_break {
            self.next_segment(tail);
        }
        if let Some(stop) = self.tr.after_step(h, plan.ends_span(), &self.w.slope) {
            return Some(stop);
        }
        if tail.stood && !plan.is_break {
            // The step recorded zero slopes; the next one needs M y.
            self.start_slope();
        }
        if !self.handed_back && self.settled_for_good() {
            return Some(StopReason::SteadyState { t: self.tr.t });
        }
        None
    }

    /// At a breakpoint: the next segment's `M` and propagator, or the
    /// hand-back where the system does not prove it linear (then `slope` is
    /// the right-hand side after the breakpoint, for the steady-state test)
    /// or its directed propagator cannot be made.
    fn next_segment(&mut self, tail: &mut Tail) {
        let Some(next) = self.tr.sys.linear_tail(self.tr.t, &self.tr.y) else {
            self.handed_back = true;
            let t = self.tr.t;
            self.tr.sys.rhs(t, &self.tr.y, &mut self.w.slope);
            self.tr.stats.nfev += 1;
            return;
        };
        tail.radius = next.radius;
        self.rate = next.rate;
        self.start_slope();
        // A new segment, a new M.
        if tail.arnoldi.is_none() {
            tail.krylov = None;
            tail.krylov_tried = false;
            tail.segment_from = self.tr.stats.nmatvec;
            return;
        }
        tail.arnoldi = self.arnoldi_for(tail.radius, tail.kernel.first());
        if tail.arnoldi.is_none() {
            self.handed_back = true;
            return;
        }
        tail.cap = f64::INFINITY;
        tail.failed_at = f64::NEG_INFINITY;
    }

    /// The next step. Where the run interpolates everywhere (dense output,
    /// the energy midpoint), as long as the interpolation bounds allow.
    /// Otherwise up to [`GROWTH`] times the last; a `t_eval` point inside
    /// that is either interpolated within the bounds or landed on exactly,
    /// whichever allows the longer step. Cut so that one expansion covers
    /// it, unless a shift-and-invert propagator takes it (`krylov`), which
    /// has no such limit.
    fn tail_step(&mut self, radius: f64, h_prev: f64, kernel: &[Vec<f64>], krylov: bool) -> f64 {
        let expansion = match krylov {
            true => f64::INFINITY,
            false => self.expansion_limit(radius),
        };
        let limit = expansion
            .min(self.tr.opts.step.max_step.unwrap_or(f64::INFINITY))
            .min(self.tr.t1 - self.tr.t);
        let free = GROWTH * h_prev;
        let to_output = self
            .tr
            .next_output_time()
            .map_or(f64::INFINITY, |te| te - self.tr.t);
        let stop = (self.tr.next_break.unwrap_or(self.tr.t1) - self.tr.t)
            .min(self.tr.opts.step.max_step.unwrap_or(f64::INFINITY));
        if self.stands(stop, kernel) {
            return stop;
        }
        let h = if self.tr.records_dense() || self.tr.opts.monitor.energy_balance {
            SAFE * self.interpolation_step()
        } else if to_output < free.min(limit) {
            (SAFE * self.interpolation_step()).max(to_output).min(free)
        } else {
            free
        };
        h.min(limit)
    }

    /// The longest step one expansion takes: the `z` whose round-off stays
    /// within its share of the relative tolerance ([`expmv::round_off_z`]).
    fn expansion_limit(&self, radius: f64) -> f64 {
        let size = self.tr.y.iter().fold(0.0, |m: f64, v| m.max(v.abs()));
        let rel = self.tail_tolerance() / size.max(f64::MIN_POSITIVE);
        let limit = 2.0 * expmv::round_off_z(rel, CUT_SHARE) / radius;
        match self.rate {
            None => limit,
            // The flow of M0 advances by at most max f per unit of time.
            Some((f, _)) => limit / f.derivative_bounds()[0],
        }
    }

    /// The longest step any of the interpolation bounds allows from here
    /// (see the module docs): `max_q (tol / (PEANO_q ||M^q y||_2))^(1/q)`.
    fn interpolation_step(&mut self) -> f64 {
        if let Some(rate) = self.rate {
            return self.interpolation_step_with(rate);
        }
        let n = self.tr.n;
        let t = self.tr.t;
        // ||M^q y|| for q = 1..4, from f = M y in `slope`, in two scratch vectors.
        let size = self.flow_norm();
        let mut norms = [size(&self.w.slope[..n]), 0.0, 0.0, 0.0];
        let Work {
            slope: k0,
            scratch: [a, b, _],
            ..
        } = &mut self.w;
        self.tr.sys.apply_linear(t, &k0[..n], a);
        norms[1] = size(a);
        self.tr.sys.apply_linear(t, a, b);
        norms[2] = size(b);
        self.tr.sys.apply_linear(t, b, a);
        norms[3] = size(a);
        self.tr.stats.nmatvec += 3;
        let tol = self.tail_tolerance();
        (1..=4)
            .map(|q| (tol / (PEANO[q - 1] * norms[q - 1])).powf(1.0 / q as f64))
            .fold(0.0, f64::max)
    }

    /// [`Self::interpolation_step`] where `M(t) = f(t) M0`: then `x' = f M0
    /// x`, `x'' = f' M0 x + f^2 M0^2 x`, and so on, and with `N_j = ||M0^j
    /// y||` (which never grows along the flow) and `F_k` the bounds on
    /// `|f^(k)|`, `sup ||x^(q)||` is at most `D_q` below.
    fn interpolation_step_with(&mut self, rate: (Rate, f64)) -> f64 {
        let size = self.flow_norm();
        let (sys, t) = (self.tr.sys, self.tr.t);
        let [a, b, _] = &mut self.w.scratch;
        let mut n = [0.0; 4];
        base_product(sys, t, Some(rate), &self.tr.y, a);
        n[0] = size(a);
        base_product(sys, t, Some(rate), a, b);
        n[1] = size(b);
        base_product(sys, t, Some(rate), b, a);
        n[2] = size(a);
        base_product(sys, t, Some(rate), a, b);
        n[3] = size(b);
        self.tr.stats.nmatvec += 4;
        let [f0, f1, f2, f3] = rate.0.derivative_bounds();
        let d = [
            f0 * n[0],
            f1 * n[0] + f0 * f0 * n[1],
            f2 * n[0] + 3.0 * f0 * f1 * n[1] + f0.powi(3) * n[2],
            f3 * n[0]
                + (4.0 * f0 * f2 + 3.0 * f1 * f1) * n[1]
                + 6.0 * f0 * f0 * f1 * n[2]
                + f0.powi(4) * n[3],
        ];
        let tol = self.tail_tolerance();
        (1..=4)
            .map(|q| (tol / (PEANO[q - 1] * d[q - 1])).powf(1.0 / q as f64))
            .fold(0.0, f64::max)
    }

    /// How far the flow of `M0` advances over a step of `h` from here:
    /// `h` for a constant `M`, `int f` with a rate.
    fn elapsed(&self, h: f64) -> f64 {
        match self.rate {
            None => h,
            Some((f, _)) => f.integral(self.tr.t, self.tr.t + h),
        }
    }

    /// The system's sparse `M` at the step's start, or `M0` with a rate.
    fn base_matrix(&mut self) -> Option<nalgebra_sparse::CscMatrix<f64>> {
        let m = match self.rate {
            None => self.tr.sys.jacobian(self.tr.t, &self.tr.y),
            Some((f, base)) => self.tr.sys.jacobian(base, &self.tr.y).map(|mut m| {
                let s = 1.0 / f.at(base);
                m.values_mut().iter_mut().for_each(|v| *v *= s);
                m
            }),
        }?;
        self.tr.stats.njev += 1;
        Some(m)
    }

    /// `end = M(t + h) y1`, the slope at a step's end, with the operator
    /// of the step's own segment (also where the step ends on a switch).
    fn end_slope(&mut self, h: f64) {
        let (sys, t) = (self.tr.sys, self.tr.t);
        let k6 = &mut self.w.end;
        match self.rate {
            None => sys.apply_linear(t, &self.w.y1, k6),
            Some((f, base)) => {
                sys.apply_linear(base, &self.w.y1, k6);
                let s = f.at(t + h) / f.at(base);
                k6.iter_mut().for_each(|v| *v *= s);
            }
        }
    }

    /// The accuracy the tail's steps keep, in the max norm:
    /// `atol + rtol max_i |y_i|` (the smallest of each where they are per
    /// component). Relative to the state's size, not to each component's:
    /// a component passing through 0 would otherwise hold every step to
    /// `atol`.
    fn tail_tolerance(&self) -> f64 {
        let size = self.tr.y.iter().fold(0.0, |m: f64, v| m.max(v.abs()));
        (0..self.tr.n)
            .map(|i| self.w.tol.scale(i, size))
            .fold(f64::INFINITY, f64::min)
    }

    /// `y1 = exp(h M) y` and `end = M y1` for the step of `plan`, by the
    /// shift-and-invert propagator where there is one and it is cheaper
    /// than the expansion for this step; `None` when interrupted.
    fn propagate(
        &mut self,
        radius: f64,
        plan: &Plan,
        kernel: &[Vec<f64>],
        krylov: &mut Option<ShiftInvert>,
    ) -> Option<Propagated> {
        let t = self.tr.t;
        let tol = self.tail_tolerance();
        if self.stands(plan.h, kernel) {
            // The state stands to within the expansion's own allowance.
            return Some(self.stand());
        }
        let elapsed = self.elapsed(plan.h);
        let z = elapsed * radius / 2.0;
        let cut = self.cut(plan.h, radius, tol);
        let eps = (cut / norm2(&self.tr.y)).max(f64::EPSILON * 1e-3);
        // A step planned for the shift-and-invert propagator may be longer
        // than one expansion takes (`plan` may stretch a step by 1% to
        // land on a stop).
        let fits = plan.h <= 1.02 * self.expansion_limit(radius);
        let c = fits.then(|| expmv::coefficients(z, eps));
        let products = c.as_ref().map_or(f64::INFINITY, |c| c.len() as f64);
        let sys = self.tr.sys;
        if let Some(si) = krylov
            .as_mut()
            .filter(|si| products * self.product_cost(si) > self.solve_cost(si))
        {
            let before = si.factorisations;
            let outcome = si.propagate(elapsed, &self.tr.y, &mut self.w.y1, cut, &mut self.tr.poll);
            self.tr.stats.nlu += si.factorisations - before;
            match outcome {
                Outcome::Done(solves) => {
                    self.end_slope(plan.h);
                    // A solve counts as a product.
                    self.tr.stats.nmatvec += solves + 1;
                    return Some(Propagated::Moved);
                }
                Outcome::Interrupted => return None,
                Outcome::NotConverged | Outcome::NotDefinite => {
                    *krylov = None;
                    return Some(Propagated::Retry);
                }
            }
        }
        let Some(c) = c else {
            // A step sized for the shift-and-invert propagator, which has
            // been dropped: the next one is sized for the expansion.
            *krylov = None;
            return Some(Propagated::Retry);
        };
        let [p, q, r] = &mut self.w.scratch;
        let scratch = [&mut p[..], &mut q[..], &mut r[..]];
        let rate = self.rate;
        let apply = |z: &[f64], out: &mut [f64]| base_product(sys, t, rate, z, out);
        let y1 = &mut self.w.y1;
        let used = expmv::propagate(
            apply,
            radius,
            &c,
            &self.tr.y,
            y1,
            scratch,
            &mut self.tr.poll,
        )?;
        self.end_slope(plan.h);
        self.tr.stats.nmatvec += used + 1;
        Some(Propagated::Moved)
    }

    /// The shift-and-invert propagator of the current `M`, where the
    /// expansion would need many products to reach the segment's end (see
    /// [`SHIFT_INVERT_FROM`]) and the system gives `M` as a sparse matrix
    /// whose factor does not fill in; `None` otherwise (the expansion then
    /// takes every step), also when the factor does not fit the memory
    /// budget.
    fn shift_invert_for(&mut self, radius: f64, kernel: &[Vec<f64>]) -> Option<ShiftInvert> {
        let span = rest_elapsed(self.tr, self.rate);
        // Steps that double cost about 1 / (1 - 2^-1/2) = 3.4 times the last.
        let products = 3.4 * (radius * span * 30.0).sqrt();
        if products < SHIFT_INVERT_FROM {
            return None;
        }
        let m = self.base_matrix()?;
        ShiftInvert::new(&m, kernel).ok().flatten()
    }

    /// The cost of one product with `M`, in flops: its entries and the
    /// expansion's vector updates.
    fn product_cost(&self, si: &ShiftInvert) -> f64 {
        2.0 * si.matrix_len() as f64 + 6.0 * self.tr.n as f64
    }

    /// The expected cost of one shift-and-invert step: its solves, and the
    /// Gram–Schmidt passes against a basis that grows to about 30 vectors.
    fn solve_cost(&self, si: &ShiftInvert) -> f64 {
        SOLVES_PER_STEP * (4.0 * si.factor_len() as f64 + 4.0 * SOLVES_PER_STEP * self.tr.n as f64)
    }

    /// Whether no component can move by more than the expansion's share of
    /// the tolerance over the next `h`. Three bounds on the distance
    /// travelled: `h ||M y||_2`, since `||M x(t)||_2` never grows;
    /// `sqrt(h E / 2)` by Cauchy–Schwarz, since `int_0^inf ||M x||^2 = E /
    /// 2` with the energy `E = -y^T M y`, computed as `-d^T M y` from `d`,
    /// `y` with its components along the invariants removed (which changes
    /// nothing in exact arithmetic, and keeps the round-off of a settled
    /// state out of it); and, whatever `h`, `2 ||d||_2`, since `x(t) = (y -
    /// d) + exp(t M) d` with `M (y - d) = 0` and `||exp(t M)||_2 <= 1`. The
    /// last ends a run whose state has settled below the tolerance however
    /// large `|M|` is.
    fn stands(&mut self, h: f64, kernel: &[Vec<f64>]) -> bool {
        let allowed = CUT_SHARE * self.tail_tolerance();
        let size = self.flow_norm();
        // With a rate, the bounds hold for the flow of M0 over int f.
        let h = self.elapsed(h);
        if self.rate.is_some() {
            self.base_slope();
        }
        let Work {
            slope: k0,
            scratch: [d, k2, _],
            ..
        } = &mut self.w;
        let f: &[f64] = if self.rate.is_some() { k2 } else { k0 };
        if h * size(f) <= allowed {
            return true;
        }
        if self.flow == LinearFlow::Stochastic {
            // No energy: M is not symmetric.
            return false;
        }
        d.copy_from_slice(&self.tr.y);
        for w in kernel {
            let ww: f64 = w.iter().map(|v| v * v).sum();
            if ww > 0.0 {
                let c = w.iter().zip(d.iter()).map(|(a, b)| a * b).sum::<f64>() / ww;
                d.iter_mut().zip(w).for_each(|(di, wi)| *di -= c * wi);
            }
        }
        if 2.0 * norm2(d) <= allowed {
            return true;
        }
        let energy = -d.iter().zip(f.iter()).map(|(a, b)| a * b).sum::<f64>();
        // E >= 0 in exact arithmetic; its size is what round-off leaves.
        (0.5 * h * energy.abs()).sqrt() <= allowed
    }

    /// With no breakpoint ahead, `M` is fixed for the rest of the run and
    /// `||M x(t)||_2` never grows: once it is within the steady-state
    /// tolerance, so is every later `||x'||_inf`, and no hold is needed.
    fn settled_for_good(&mut self) -> bool {
        let Some(steady_tol) = self.tr.steady_tol() else {
            return false;
        };
        if self.tr.next_break.is_some() {
            return false;
        }
        match self.rate {
            None => self.flow_norm()(&self.w.slope) <= steady_tol,
            // ||x'|| = f ||M0 x|| <= max f ||M0 y|| from here on.
            Some(rate) => {
                self.base_slope();
                rate.0.derivative_bounds()[0] * self.flow_norm()(&self.w.scratch[1]) <= steady_tol
            }
        }
    }

    /// The accuracy a step of length `h` asks of its propagator:
    /// [`CUT_SHARE`] of the tolerance at its ends, and where the output
    /// between them is interpolated, divided by `1 + (4/27) h |M|`. The
    /// interpolant takes the end slope as `M y1`, whose error is up to `|M|`
    /// times `y1`'s, with a weight `theta^2 (1 - theta) h <= (4/27) h` (the
    /// cubic Hermite basis function of the end slope); so the interpolant
    /// keeps the cut within the step too.
    fn cut(&self, h: f64, radius: f64, tol: f64) -> f64 {
        let inside = self.tr.records_dense()
            || self.tr.opts.monitor.energy_balance
            || self
                .tr
                .next_output_time()
                .is_some_and(|te| te < self.tr.t + h);
        let max_rate = self.rate.map_or(1.0, |(f, _)| f.derivative_bounds()[0]);
        let slope = if inside {
            4.0 / 27.0 * h * radius * max_rate
        } else {
            0.0
        };
        CUT_SHARE * tol / (1.0 + slope)
    }

    /// `scratch[1] = M0 y` for the state reached, where `M(t) = f(t) M0`.
    fn base_slope(&mut self) {
        base_product(
            self.tr.sys,
            self.tr.t,
            self.rate,
            &self.tr.y,
            &mut self.w.scratch[1],
        );
        self.tr.stats.nmatvec += 1;
    }

    /// A step over which the state stands: `y1 = y`, and a constant
    /// interpolant (both slopes 0).
    fn stand(&mut self) -> Propagated {
        self.w.y1.copy_from_slice(&self.tr.y);
        self.w.slope.fill(0.0);
        self.w.end.fill(0.0);
        Propagated::Stood
    }

    /// The norm that the flow's `exp(t M)` does not expand: the 2-norm for
    /// a symmetric negative semidefinite `M`, the max norm for a
    /// stochastic one. `||M^q x(t)||` never grows in it, which the step
    /// bounds rely on.
    fn flow_norm(&self) -> fn(&[f64]) -> f64 {
        match self.flow {
            LinearFlow::Symmetric => norm2,
            LinearFlow::Stochastic => norm_inf,
        }
    }

    /// The end of the current segment (of the run where no breakpoint lies
    /// ahead).
    fn segment_end(&self) -> f64 {
        self.tr.next_break.unwrap_or(f64::INFINITY)
    }

    /// When a directed tail whose steps did not converge is tried again:
    /// once the time since the part's start has doubled, and at the
    /// segment's end at the latest. The modes that a step must resolve are
    /// those that have not decayed yet, and on a directed flow they
    /// oscillate: a directed ring of `n` has about `n sqrt(60 / h) / pi` of
    /// them left at time `h`, more than a Krylov basis holds until `h` is
    /// of the order of `1e-3 n^2`. Retrying at doubling times wastes at
    /// most a few failed steps per doubling.
    /// A part that starts in the linear region waits at least
    /// [`DIRECTED_FROM`]` / radius`, about 900 Dormand–Prince steps.
    fn directed_retry(&self, radius: f64) -> f64 {
        let t = self.tr.t;
        let wait = (t - self.memory.t_start).max(DIRECTED_FROM / radius);
        (t + wait).min(self.segment_end())
    }

    /// The shift-and-invert Arnoldi propagator of the current directed
    /// `M`, with its left null vector `left`, where the rest of the
    /// segment is long enough for it ([`DIRECTED_FROM`]) and it could be
    /// made; `None` otherwise, and then not tried again before the
    /// segment's end.
    fn arnoldi_for(&mut self, radius: f64, left: Option<&Vec<f64>>) -> Option<ShiftInvertArnoldi> {
        if !directed_worth(self.tr, self.memory, radius, self.rate) {
            return None;
        }
        let made = left.and_then(|p| {
            let m = self.base_matrix()?;
            ShiftInvertArnoldi::new(&m, p).ok().flatten()
        });
        if made.is_none() {
            self.memory.directed_refused_until.set(self.segment_end());
        }
        made
    }

    /// `y1 = exp(h M) y` and `end = M y1` for the step of `plan` on a
    /// directed flow; `None` when interrupted.
    fn propagate_directed(
        &mut self,
        radius: f64,
        plan: &Plan,
        arnoldi: &mut ShiftInvertArnoldi,
    ) -> Option<Propagated> {
        let tol = self.tail_tolerance();
        if self.stands(plan.h, &[]) {
            return Some(self.stand());
        }
        let cut = self.cut(plan.h, radius, tol);
        let before = arnoldi.factorisations;
        let elapsed = self.elapsed(plan.h);
        let outcome =
            arnoldi.propagate(elapsed, &self.tr.y, &mut self.w.y1, cut, &mut self.tr.poll);
        self.tr.stats.nlu += arnoldi.factorisations - before;
        match outcome {
            Outcome::Done(solves) => {
                self.end_slope(plan.h);
                self.tr.stats.nmatvec += solves + 1;
                Some(Propagated::Moved)
            }
            Outcome::Interrupted => None,
            Outcome::NotConverged | Outcome::NotDefinite => Some(Propagated::Retry),
        }
    }
}

impl<'a, S: OdeSystem + ?Sized> Stepper<'a, S> for Run<'_, 'a, S> {
    fn track(&mut self) -> &mut Track<'a, S> {
        self.tr
    }

    /// `M y`; the first step is chosen by [`Stepper::before`], as every
    /// later one. (The tail never starts a run: Dormand–Prince does, checks
    /// the first slope and sets up the steady-state test, and hands off
    /// right after its start where the state is linear already.)
    fn start(&mut self) -> std::result::Result<f64, StopReason> {
        self.tr.switch(LINEAR);
        self.start_slope();
        self.tail.segment_from = self.tr.stats.nmatvec;
        Ok(self.tail.h_prev)
    }

    /// The tail's next step, or the end of its turn where it handed back.
    fn before(&mut self, _h: f64) -> std::result::Result<f64, Ended> {
        if self.handed_back {
            return Err(Ended::HandOff(Observed::NotLinear));
        }
        Ok(self.with_tail(|run, tail| run.next_step(tail)))
    }

    fn plan(&mut self, h: f64) -> Plan {
        self.tr.plan(h, STRETCH)
    }

    fn attempt(&mut self, plan: &Plan) -> Attempt {
        self.with_tail(|run, tail| run.attempt_step(tail, plan))
    }

    fn accept(&mut self, plan: &Plan) -> Option<StopReason> {
        self.with_tail(|run, tail| run.take_step(tail, plan))
    }

    fn hands_off(&mut self) -> Option<Observed> {
        self.handed_back.then_some(Observed::NotLinear)
    }
}

/// `out = M0 z` where `M(t) = f(t) M0` (the system's operator at the
/// rate's base time, over `f` there), or `M z` at `t` without a rate.
fn base_product<S: OdeSystem + ?Sized>(
    sys: &S,
    t: f64,
    rate: Option<(Rate, f64)>,
    z: &[f64],
    out: &mut [f64],
) {
    match rate {
        None => sys.apply_linear(t, z, out),
        Some((f, base)) => {
            sys.apply_linear(base, z, out);
            let s = 1.0 / f.at(base);
            out.iter_mut().for_each(|v| *v *= s);
        }
    }
}
