//! The driver: the one step loop ([`drive`]) and the bookkeeping of a run
//! that every method shares ([`Track`]): the state and its time, the plan of
//! each attempt (breakpoints and the span's end, [`Plan`]), the output (every
//! step or `t_eval`, dense output, the memory budget), the invariant
//! monitors, the steady-state test, the step limit and interrupts.
//!
//! # The stepper contract
//!
//! A run is one [`Track`]: made once, with the initial state as its first
//! output, and stepped by one method or, under [`super::auto`], by several
//! in turn, each going on from where the last one handed off. A method is a
//! [`Stepper`]: it borrows the track for as long as it steps and owns only
//! its work vectors and its controller's memory; the driver calls it in this
//! order:
//!
//! 1. [`Stepper::start`], at the start of each turn: the slope at the current state
//!    ([`Track::start_slope`], which sets up the steady-state test on the
//!    run's first stepper) and the first step to try; a stop when the slope
//!    is not finite.
//! 2. Before every attempt, [`Stepper::before`] with the step the last
//!    call asked for: the step to try (the linear tail chooses its own
//!    here), or the end of the stepper's turn; then the driver checks the
//!    limits
//!    ([`Track::check_limits`]: interrupts, `max_steps`, a step too small).
//! 3. [`Stepper::plan`] with that step: the attempt, from [`Track::plan`]
//!    with the method's stretch factor, which the method may shorten (never
//!    lengthen); the driver counts the attempt in `nstep`.
//! 4. [`Stepper::attempt`]: the stages, the error estimate and the
//!    controller. It returns [`Attempt::Retry`] with the step to try next
//!    (a rejection, counted by the method in `nreject`, or a step shortened
//!    to land on a kink), [`Attempt::Stop`], or [`Attempt::Accept`] with the
//!    step to try after this one, having counted `naccept` and run any test
//!    that must see the step before the state moves (the stiffness test).
//! 5. [`Stepper::accept`] for an accepted step: [`Track::record`] with the
//!    step's end and its interpolant, [`Track::advance`] to move the state,
//!    the method's own update of its slopes (a fresh slope after a
//!    breakpoint), and [`Track::after_step`] with the slope at the new
//!    state; a stop when the run ends there.
//! 6. [`Stepper::hands_off`], after the start and after every accepted
//!    step: whether another method is to go on from here, and what the
//!    stepper observed that says so ([`Observed`]). A stepper may be driven
//!    again after it handed off (Dormand–Prince after a stretch of the
//!    linear tail): [`Stepper::start`] then goes on from the state reached.
//!
//! Every pass of the loop counts a step, so `max_steps` bounds it (over the
//! whole run, whichever stepper takes the step), and every pass polls for an
//! interrupt. When the run ends, [`Track::finish`] makes its [`Solution`].

use super::common::{limit_reached, next_breakpoint, steady_floor, Steady, STEADY_HOLD};
use super::error::{Error, Result};
use super::monitor::Monitor;
use super::options::Options;
use super::solution::{steady_raised, DenseOutput, Solution, Stats, StopReason};
use super::system::OdeSystem;
use super::tableau::contd5;
use crate::ode::interrupt::Poll;

/// How a stepper's loop ended.
pub(super) enum Ended {
    /// The run ends here.
    Stop(StopReason),
    /// Another stepper is to go on from the state reached, for the reason
    /// given (see [`super::auto`]).
    HandOff(Observed),
}

/// Why a stepper hands the run on: what it observed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Observed {
    /// Dormand–Prince's stiffness test fired while the state moves.
    Stiff,
    /// The system proves the rest of the flow linear, and the exact tail
    /// would take it ([`LinearTest`]).
    Linear,
    /// The exact tail cannot go on (the flow left the linear region at a
    /// breakpoint, or a directed step did not converge).
    NotLinear,
}

/// Whether the exact linear tail would take the run from where it stands:
/// given to a stepper by the policy of [`super::auto`], which hands off
/// after a step where it holds.
pub(super) type LinearTest<'t, 'a, S> = &'t dyn Fn(&Track<'a, S>) -> bool;

impl Ended {
    /// The run's status where no stepper goes on after this one.
    pub(super) fn stop(self) -> StopReason {
        match self {
            Ended::Stop(s) => s,
            Ended::HandOff(_) => StopReason::Finished,
        }
    }
}

/// What an attempt came to (see the [stepper contract](self)).
pub(super) enum Attempt {
    /// Accepted; the step to try after it.
    Accept(f64),
    /// Not taken (rejected, or shortened to land on a kink); the step to
    /// try instead.
    Retry(f64),
    /// The run ends here.
    Stop(StopReason),
}

/// A method, as the driver calls it: see the [stepper contract](self).
pub(super) trait Stepper<'a, S: OdeSystem + ?Sized + 'a> {
    /// The run's state and records.
    fn track(&mut self) -> &mut Track<'a, S>;
    /// The first slope, the steady-state test and the first step.
    fn start(&mut self) -> std::result::Result<f64, StopReason>;
    /// Before each attempt, with the step the last one asked for: the
    /// step to try (the method may have changed how it steps), or the end
    /// of the part.
    fn before(&mut self, h: f64) -> std::result::Result<f64, Ended> {
        Ok(h)
    }
    /// The attempt of a step `h`.
    fn plan(&mut self, h: f64) -> Plan;
    /// The step of `plan`: stages, error estimate, controller.
    fn attempt(&mut self, plan: &Plan) -> Attempt;
    /// Takes the accepted step of `plan`; a stop when the run ends there.
    fn accept(&mut self, plan: &Plan) -> Option<StopReason>;
    /// Whether another method is to go on from the state reached, and why.
    fn hands_off(&mut self) -> Option<Observed> {
        None
    }
}

/// The step loop, the only one: runs `stepper` until the run ends or it
/// hands off (which it may do right after its start, before any attempt). Bounded: every pass counts a step and the run ends at
/// `max_steps`; every pass polls for an interrupt.
pub(super) fn drive<'a, S, St>(stepper: &mut St) -> Ended
where
    S: OdeSystem + ?Sized + 'a,
    St: Stepper<'a, S>,
{
    let mut h = match stepper.start() {
        Ok(h) => h,
        Err(stop) => return Ended::Stop(stop),
    };
    if let Some(observed) = stepper.hands_off() {
        return Ended::HandOff(observed);
    }
    loop {
        h = match stepper.before(h) {
            Ok(h) => h,
            Err(ended) => return ended,
        };
        if let Some(stop) = stepper.track().check_limits(h) {
            return Ended::Stop(stop);
        }
        let plan = stepper.plan(h);
        stepper.track().stats.nstep += 1;
        h = match stepper.attempt(&plan) {
            Attempt::Retry(h) => h,
            Attempt::Stop(stop) => return Ended::Stop(stop),
            Attempt::Accept(next) => {
                if let Some(stop) = stepper.accept(&plan) {
                    return Ended::Stop(stop);
                }
                if let Some(observed) = stepper.hands_off() {
                    return Ended::HandOff(observed);
                }
                next
            }
        };
    }
}

/// One attempt: its step, where it must stop and the time its last stages
/// see.
pub(super) struct Plan {
    pub(super) h: f64,
    /// The next breakpoint, or the span's end.
    pub(super) t_stop: f64,
    /// The time the stages at the step's end see (just before a
    /// breakpoint).
    pub(super) t_end: f64,
    /// The step ends at `t_stop`.
    pub(super) hits_stop: bool,
    /// ... and `t_stop` is a breakpoint.
    pub(super) is_break: bool,
}

impl Plan {
    /// Where the step ends when it is taken from `t`.
    pub(super) fn t_new(&self, t: f64) -> f64 {
        if self.hits_stop {
            self.t_stop
        } else {
            t + self.h
        }
    }

    /// Whether the step ends the span.
    pub(super) fn ends_span(&self) -> bool {
        self.hits_stop && !self.is_break
    }
}

/// A run's state and everything it records.
pub(super) struct Track<'a, S: OdeSystem + ?Sized> {
    pub(super) sys: &'a S,
    pub(super) opts: &'a Options,
    pub(super) t1: f64,
    pub(super) n: usize,
    /// The time and state reached.
    pub(super) t: f64,
    pub(super) y: Vec<f64>,
    pub(super) stats: Stats,
    pub(super) warnings: Vec<String>,
    /// The next breakpoint before `t1`, if any.
    pub(super) next_break: Option<f64>,
    out_t: Vec<f64>,
    out_y: Vec<f64>,
    t_eval_next: usize,
    dense: Option<DenseOutput>,
    /// One step's dense coefficients per component, each computed once
    /// (with dense output only).
    step_coeffs: Vec<[f64; 5]>,
    monitor: Option<Monitor>,
    /// The dense output at the middle of the last step (energy balance).
    mid: Vec<f64>,
    budget: usize,
    /// The interrupt check (which propagators also poll inside a step).
    pub(super) poll: Poll,
    steady: Option<Steady>,
    /// When the run first went onto the exact linear tail.
    pub(super) linear_from: Option<f64>,
    /// The integrator the run began with, and what took over stepping
    /// from it, and when (see [`Solution::switches`]).
    integrator: &'static str,
    switches: Vec<(f64, &'static str)>,
}

impl<'a, S: OdeSystem + ?Sized> Track<'a, S> {
    /// A run of `sys` over `(t0, t1)` from `x0` that `integrator` begins,
    /// with the initial state as its first output (unless `t_eval` skips
    /// `t0`).
    pub(super) fn new(
        sys: &'a S,
        (t0, t1): (f64, f64),
        x0: &[f64],
        opts: &'a Options,
        integrator: &'static str,
    ) -> Self {
        let n = sys.dim();
        let monitor = opts
            .monitor
            .check_invariants
            .then(|| Monitor::new(sys, t0, x0, opts.monitor.energy_balance));
        let mut track = Track {
            sys,
            opts,
            t1,
            n,
            t: t0,
            y: x0.to_vec(),
            stats: Stats::default(),
            warnings: Vec::new(),
            next_break: next_breakpoint(sys, t0, t1),
            out_t: Vec::new(),
            out_y: Vec::new(),
            t_eval_next: 0,
            dense: opts.output.dense_output.then(|| DenseOutput::new(n, t0)),
            step_coeffs: if opts.output.dense_output {
                vec![[0.0; 5]; n]
            } else {
                Vec::new()
            },
            monitor,
            mid: if opts.monitor.energy_balance {
                vec![0.0; n]
            } else {
                Vec::new()
            },
            budget: opts.budget(),
            poll: Poll::new(),
            steady: None,
            linear_from: None,
            integrator,
            switches: Vec::new(),
        };
        track.first_output();
        track
    }

    /// The [`Solution`] of the run, which ended with `status`.
    pub(super) fn finish(self, status: StopReason) -> Solution {
        Solution {
            t: self.out_t,
            y: self.out_y,
            dim: self.n,
            stats: self.stats,
            status,
            t_final: self.t,
            x_final: self.y,
            invariants: self.monitor.map(|m| m.report).unwrap_or_default(),
            warnings: self.warnings,
            dense: self.dense,
            integrator: self.integrator,
            linear_from: self.linear_from,
            switches: self.switches,
        }
    }

    /// Records that `name` steps the run from now on. A switch made at the
    /// same time (by a stepper that handed straight on) gives way to it, and
    /// a switch to what already steps is none.
    pub(super) fn switch(&mut self, name: &'static str) {
        let t = self.t;
        if self.switches.last().is_some_and(|last| last.0 == t) {
            self.switches.pop();
        }
        let current = self.switches.last().map_or(self.integrator, |last| last.1);
        if name != current {
            self.switches.push((t, name));
        }
    }

    /// A warning, given once however many steppers raise it.
    pub(super) fn warn(&mut self, warning: String) {
        if !self.warnings.contains(&warning) {
            self.warnings.push(warning);
        }
    }

    /// Whether `vectors` more vectors of the state's length fit in what the
    /// memory budget leaves beside the output held: a stepper that takes
    /// over checks its work vectors so.
    ///
    /// # Errors
    /// [`Error::MemoryBudget`] where they do not fit.
    pub(super) fn room_for(&self, vectors: usize) -> Result<()> {
        let bytes = crate::ode::limits::bytes::<f64>(self.n.saturating_mul(vectors));
        let budget = self.budget.saturating_sub(self.output_bytes());
        if bytes > budget {
            return Err(Error::MemoryBudget {
                what: "x0".into(),
                bytes,
                budget,
            });
        }
        Ok(())
    }

    /// The initial state as the first output, unless `t_eval` skips `t0`.
    fn first_output(&mut self) {
        let t0 = self.t;
        match &self.opts.output.t_eval {
            None => self.push_state(t0),
            Some(te) => {
                if te.first() == Some(&t0) {
                    self.push_state(t0);
                    self.t_eval_next = 1;
                }
            }
        }
    }

    fn push_state(&mut self, t: f64) {
        self.out_t.push(t);
        self.out_y.extend_from_slice(&self.y);
    }

    /// The next `t_eval` point still to be recorded, if any.
    pub(super) fn next_output_time(&self) -> Option<f64> {
        let te = self.opts.output.t_eval.as_ref()?;
        te.get(self.t_eval_next).copied()
    }

    /// Whether every step's interpolant is recorded (dense output).
    pub(super) fn records_dense(&self) -> bool {
        self.dense.is_some()
    }

    /// The steady-state tolerance in force, when the test was asked for.
    pub(super) fn steady_tol(&self) -> Option<f64> {
        self.steady.as_ref().map(|s| s.tol)
    }

    /// The largest step: `max_step`, at most the span.
    pub(super) fn h_max(&self) -> f64 {
        let span = self.t1 - self.t;
        self.opts.step.max_step.unwrap_or(span).min(span)
    }

    /// The first step a stepper tries: `first_step`, on the run's first
    /// stepper; `None` where the stepper is to choose.
    pub(super) fn first_step(&self) -> Option<f64> {
        self.opts
            .step
            .first_step
            .filter(|_| self.stats.nstep == 0)
            .map(|h| h.min(self.h_max()))
    }

    /// The slope where a stepper starts: `f(t, y)` into `f0`, counted,
    /// refused where it is not finite, and on the run's first stepper fed to
    /// the steady-state test where one is asked for. Every stepper's start
    /// begins with it.
    pub(super) fn start_slope(&mut self, f0: &mut [f64]) -> std::result::Result<(), StopReason> {
        let t0 = self.t;
        self.sys.rhs(t0, &self.y, f0);
        self.stats.nfev += 1;
        if let Some(index) = f0.iter().position(|v| !v.is_finite()) {
            return Err(StopReason::NonFinite { t: t0, index });
        }
        // A later stepper goes on with the test as the last one left it: the
        // state it starts from was observed when the last step ended.
        if let (Some(asked), None) = (self.opts.monitor.steady_tol, &self.steady) {
            self.start_steady(asked, f0);
        }
        Ok(())
    }

    /// Sets up the steady-state test at `asked`, raised (with a warning) to
    /// what the tolerances can resolve, as [`crate::ode::solve`] does, and
    /// feeds it the initial state (whose right-hand side is `f0`).
    fn start_steady(&mut self, asked: f64, f0: &[f64]) {
        let floor = steady_floor(self.sys, &self.y, self.opts).unwrap_or(0.0);
        if asked < floor {
            self.warnings.push(steady_raised(asked, floor));
        }
        self.steady = Some(Steady {
            tol: asked.max(floor),
            held: 0,
        });
        self.observe_steady(f0);
    }

    /// Updates the steady-state test with the current state (whose
    /// right-hand side is `f0`); `true` once it has held for more than
    /// [`STEADY_HOLD`] accepted steps in a row, as in [`crate::ode::solve`].
    fn observe_steady(&mut self, f0: &[f64]) -> bool {
        let Some(steady) = self.steady.as_mut() else {
            return false;
        };
        if self.sys.motion_bound(self.t, &self.y, f0) <= steady.tol {
            steady.held += 1;
        } else {
            steady.held = 0;
        }
        steady.held > STEADY_HOLD
    }

    /// A stop before the next attempt: an interrupt, the step limit, or a
    /// step too small to move `t` or below `min_step`.
    pub(super) fn check_limits(&mut self, h: f64) -> Option<StopReason> {
        limit_reached(self.t, h, self.stats.nstep, self.opts, &mut self.poll)
    }

    pub(super) fn out_of_memory(&self) -> StopReason {
        StopReason::MemoryBudget {
            t: self.t,
            budget: self.budget,
        }
    }

    fn output_bytes(&self) -> usize {
        8 * (self.out_t.len() + self.out_y.len()) + self.dense.as_ref().map_or(0, |d| d.bytes())
    }

    /// Records the accepted step `[t, t_new]` of size `h` ending at `y1`,
    /// whose interpolant has the [`contd5`] coefficients `coeffs(y, i)` for
    /// component `i` (`y` the state at its start): outputs, dense output and the energy midpoint. Called
    /// before the state is advanced; a stop when the allocator refuses the
    /// room for it.
    pub(super) fn record(
        &mut self,
        t_new: f64,
        h: f64,
        y1: &[f64],
        coeffs: impl Fn(&[f64], usize) -> [f64; 5],
    ) -> Option<StopReason> {
        if !self.reserve_output(t_new) {
            return Some(self.out_of_memory());
        }
        let t_old = self.t;
        let y0 = &self.y[..];
        let coeffs = |i: usize| coeffs(y0, i);
        if self.opts.monitor.energy_balance {
            for (i, m) in self.mid.iter_mut().enumerate() {
                *m = contd5(coeffs(i), 0.5);
            }
        }
        if let Some(d) = self.dense.as_mut() {
            for (i, c) in self.step_coeffs.iter_mut().enumerate() {
                *c = coeffs(i);
            }
            let step = &self.step_coeffs;
            d.push(t_new, (0..5).flat_map(|j| step.iter().map(move |c| c[j])));
        }
        match &self.opts.output.t_eval {
            None => {
                self.out_t.push(t_new);
                self.out_y.extend_from_slice(y1);
            }
            Some(te) => {
                while self.t_eval_next < te.len() && te[self.t_eval_next] <= t_new {
                    let te_k = te[self.t_eval_next];
                    self.out_t.push(te_k);
                    if te_k == t_new {
                        self.out_y.extend_from_slice(y1);
                    } else {
                        let theta = (te_k - t_old) / h;
                        self.out_y
                            .extend((0..self.n).map(|i| contd5(coeffs(i), theta)));
                    }
                    self.t_eval_next += 1;
                }
            }
        }
        None
    }

    /// Makes room, without aborting, for what [`Self::record`] stores for a
    /// step ending at `t_new`; `false` when the allocator says no.
    fn reserve_output(&mut self, t_new: f64) -> bool {
        let points = match &self.opts.output.t_eval {
            None => 1,
            Some(te) => te[self.t_eval_next.min(te.len())..]
                .iter()
                .take_while(|&&t| t <= t_new)
                .count(),
        };
        let dense_ok = self.dense.as_mut().is_none_or(|d| d.try_reserve_step());
        dense_ok
            && self.out_t.try_reserve(points).is_ok()
            && self
                .out_y
                .try_reserve(points.saturating_mul(self.n))
                .is_ok()
    }

    /// The attempt of a step `h`: stretched or cut to end exactly at the
    /// next breakpoint or the span's end when it comes within `stretch`
    /// times `h` of it.
    pub(super) fn plan(&self, h: f64, stretch: f64) -> Plan {
        let t_stop = self.next_break.unwrap_or(self.t1);
        let hits_stop = self.t + stretch * h >= t_stop;
        let h = if hits_stop { t_stop - self.t } else { h };
        let is_break = hits_stop && self.next_break.is_some();
        // Stages at a breakpoint see the right-hand side from before it.
        let t_end = if is_break {
            t_stop.next_down()
        } else {
            self.t + h
        };
        Plan {
            h,
            t_stop,
            t_end,
            hits_stop,
            is_break,
        }
    }

    /// Moves the state to the end `y1` of the accepted step of `plan`
    /// (recorded first with [`Self::record`]), swapping it into place, and
    /// passes the breakpoint where the step ends on one.
    pub(super) fn advance(&mut self, plan: &Plan, y1: &mut Vec<f64>) {
        std::mem::swap(&mut self.y, y1);
        self.t = plan.t_new(self.t);
        if plan.is_break {
            self.passed_breakpoint();
        }
    }

    /// Counts a breakpoint landed on and looks up the next one.
    fn passed_breakpoint(&mut self) {
        self.stats.nbreakpoints += 1;
        self.next_break = next_breakpoint(self.sys, self.t, self.t1);
    }

    /// What follows an accepted step of size `h`, once the state has
    /// advanced (its right-hand side in `f0`): the invariant monitors, the
    /// memory budget, the end of the span when the step `ended` there, and
    /// the steady-state test. A stop when the run ends here.
    pub(super) fn after_step(&mut self, h: f64, ended: bool, f0: &[f64]) -> Option<StopReason> {
        if let Some(stop) = self.observe_invariants(h) {
            return Some(stop);
        }
        if self.output_bytes() > self.budget {
            return Some(self.out_of_memory());
        }
        if ended {
            return Some(StopReason::Finished);
        }
        self.observe_steady(f0)
            .then_some(StopReason::SteadyState { t: self.t })
    }

    /// Feeds the new state to the invariant monitor; a stop when a
    /// violation exceeds `strict_invariants`.
    fn observe_invariants(&mut self, h: f64) -> Option<StopReason> {
        let m = self.monitor.as_mut()?;
        let mid = self.opts.monitor.energy_balance.then_some(&self.mid[..]);
        let (which, amount) = m.observe(self.sys, self.t, &self.y, h, mid)?;
        let strict = self.opts.monitor.strict_invariants;
        strict
            .is_some_and(|tol| amount > tol)
            .then(|| StopReason::InvariantViolated {
                t: self.t,
                name: m.name(which),
                amount,
            })
    }
}
