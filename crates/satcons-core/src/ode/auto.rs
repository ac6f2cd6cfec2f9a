//! The automatic method, [`Method::Auto`]: Dormand–Prince, the exact
//! linear tail, and the stabilised Runge–Kutta–Chebyshev method for the
//! stretches where Dormand–Prince is held at its stability limit.
//!
//! This module is policy only: one run ([`Track`]: one state, one output,
//! one invariant monitor, one step count) is stepped by one stepper at a
//! time, and [`solve_auto`] says which takes over when one hands off, from
//! what it observed ([`Observed`]):
//! - Dormand–Prince, which hands off to the linear tail as soon as the
//!   system proves the rest of its flow linear, and to RKC when
//!   its stiffness test fires (`h lambda > 3.25` for 15 steps) while the
//!   state still moves, on a system whose Jacobian has a real spectrum
//!   ([`OdeSystem::real_spectrum`]) at a tolerance RKC's second order
//!   serves ([`RKC_RTOL`]);
//! - RKC, at [`RKC_TIGHTER`] times the tolerances asked for (RKC is of
//!   second order and its global error grows as `rtol^(2/3)`: at the asked
//!   tolerance its stretch of a run errs 5 to 25 times more than
//!   Dormand–Prince's would; a hundred times tighter costs it about
//!   `100^(1/6) = 2.2` times the stages and brings it level), which hands
//!   off to the tail when the system proves the flow linear;
//! - the tail, which hands back to Dormand–Prince where the flow leaves
//!   the linear region at a breakpoint or a directed step cannot converge.
//!
//! A run that is never stiff is Dormand–Prince alone, bit for bit as
//! under [`Method::Dopri5`]. [`Solution::switches`] and
//! [`Solution::method`] say what stepped the run, and from when.

use super::common::check_problem;
use super::error::Result;
use super::linear_tail::{self, Memory};
use super::options::{Method, Options, RKC_RTOL, RKC_TIGHTER};
use super::run::{drive, Ended, LinearTest, Observed, Stepper, Track};
use super::solution::{Solution, StopReason};
use super::system::OdeSystem;
use super::{dopri5, rkc};

/// The policy: what the steppers have done that it must know, and the
/// tests it hands them.
struct Policy<'p, 'a, S: OdeSystem + ?Sized> {
    /// A stiff stretch may go to RKC (see [`rkc_serves`]).
    rkc_allowed: bool,
    /// RKC's turns so far: on its first it hands off where the tail would
    /// take the run; on a later one (Dormand–Prince after it turned stiff
    /// again: a tail that could not take the flow) it goes on to the end,
    /// and the steppers do not alternate.
    rkc_turns: usize,
    /// Whether the tail would take the run where it stands.
    proven: LinearTest<'p, 'a, S>,
    /// What the tail left for its next turn.
    memory: &'p Memory,
}

/// Integrates `sys` as [`crate::ode::solve`] does under [`Method::Auto`]:
/// one run, stepped by Dormand–Prince, the exact linear tail and RKC in
/// turn as the policy says:
/// - Dormand–Prince first; it hands off to the tail after a step (or right
///   after its start) where [`linear_tail::worth_entering`] holds, and to
///   RKC where its stiffness test fires while the state moves and
///   [`rkc_serves`];
/// - the tail hands back to Dormand–Prince, which goes on with its
///   controller's memory, where it cannot go on;
/// - RKC hands off to the tail where it would take the run, and after the
///   tail (or where it is refused) a fresh Dormand–Prince goes on.
///
/// # Errors
/// As [`crate::ode::solve`], from the first stepper; a later one that
/// cannot start ends the run with what it had (Dormand–Prince), or is
/// skipped (RKC and the tail, with a warning).
pub(super) fn solve_auto<S: OdeSystem + ?Sized>(
    sys: &S,
    span: (f64, f64),
    x0: &[f64],
    opts: &Options,
) -> Result<Solution> {
    debug_assert_eq!(opts.method, Method::Auto);
    check_problem(sys, span, x0, opts, dopri5::WORK_VECTORS)?;
    let mut tr = Track::new(sys, span, x0, opts, "dopri5");
    let memory = Memory::new(tr.t);
    let proven = |tr: &Track<'_, S>| linear_tail::worth_entering(tr, &memory);
    let mut policy = Policy {
        rkc_allowed: rkc_serves(sys, opts),
        rkc_turns: 0,
        proven: &proven,
        memory: &memory,
    };
    let status = policy.run(&mut tr)?;
    Ok(tr.finish(status))
}

impl<'a, S: OdeSystem + ?Sized> Policy<'_, 'a, S> {
    /// The turns of the run: Dormand–Prince's (with the tail's stretches
    /// inside them) and RKC's, until one ends the run. Bounded: every turn
    /// but a refused one takes a step, and `max_steps` bounds the run.
    fn run(&mut self, tr: &mut Track<'a, S>) -> Result<StopReason> {
        loop {
            let first = tr.stats.nstep == 0;
            match self.dopri5_turn(tr) {
                Ok(Ended::Stop(stop)) => return Ok(stop),
                Ok(Ended::HandOff(_)) => {}
                Err(e) if first => return Err(e),
                Err(e) => {
                    could_not_go_on(tr, "dopri5", &e);
                    return Ok(tr.out_of_memory());
                }
            }
            if let Some(stop) = self.rkc_turn(tr) {
                return Ok(stop);
            }
        }
    }

    /// Dormand–Prince's turn, with a stretch of the tail wherever it hands
    /// off to it; ends where the run does or Dormand–Prince turns stiff.
    ///
    /// # Errors
    /// Its work vectors do not fit the memory budget.
    fn dopri5_turn(&self, tr: &mut Track<'a, S>) -> Result<Ended> {
        let mut dp = dopri5::Run::new(tr, self.rkc_allowed, Some(self.proven))?;
        loop {
            if dp.track().stats.nstep > 0 {
                dp.track().switch("dopri5");
            }
            match drive(&mut dp) {
                Ended::HandOff(Observed::Linear) => {
                    let h = dp.step();
                    let held = dopri5::WORK_VECTORS;
                    if let Some(stop) = tail_turn(dp.track(), self.memory, h, held) {
                        return Ok(Ended::Stop(stop));
                    }
                }
                ended => return Ok(ended),
            }
        }
    }

    /// RKC's turn (at [`RKC_TIGHTER`] times the tolerances asked for: see
    /// the module docs), and the tail's where RKC hands off to it; a stop
    /// where the run ends, `None` where Dormand–Prince is to go on.
    fn rkc_turn(&mut self, tr: &mut Track<'a, S>) -> Option<StopReason> {
        let to_tail = (self.rkc_turns == 0).then_some(self.proven);
        self.rkc_turns += 1;
        let mut rkc = match rkc::Run::new(tr, to_tail, RKC_TIGHTER) {
            Ok(rkc) => rkc,
            Err(e) => {
                could_not_go_on(tr, "rkc", &e);
                self.rkc_allowed = false;
                return None;
            }
        };
        rkc.track().switch("rkc");
        match drive(&mut rkc) {
            Ended::Stop(stop) => Some(stop),
            Ended::HandOff(_) => {
                let h = rkc.step();
                // RKC's vectors go before the tail's are made.
                drop(rkc);
                tail_turn(tr, self.memory, h, 0)
            }
        }
    }
}

/// The tail's turn from where the run stands, `h_last` the last step
/// tried, beside `held` vectors of the stepper it takes over from; a stop
/// where the run ends, `None` where the tail handed back or was refused.
fn tail_turn<'a, S: OdeSystem + ?Sized>(
    tr: &mut Track<'a, S>,
    memory: &Memory,
    h_last: f64,
    held: usize,
) -> Option<StopReason> {
    match linear_tail::Run::enter(tr, memory, h_last, held) {
        Ok(Some(mut tail)) => match drive(&mut tail) {
            Ended::Stop(stop) => Some(stop),
            Ended::HandOff(_) => None,
        },
        Ok(None) => None,
        Err(e) => {
            could_not_go_on(tr, linear_tail::LINEAR, &e);
            memory.refuse_for_good();
            None
        }
    }
}

/// The warning that `name` could not take over at the current time.
fn could_not_go_on<S: OdeSystem + ?Sized>(
    tr: &mut Track<'_, S>,
    name: &str,
    e: &super::error::Error,
) {
    let t = tr.t;
    tr.warn(format!(
        "the run could not go on with {name} at t = {t}: {e}"
    ));
}

/// Whether a stiff stretch of this run may go to RKC.
fn rkc_serves<S: OdeSystem + ?Sized>(sys: &S, opts: &Options) -> bool {
    let rtol = opts.rtol_vec.as_ref().map_or(opts.rtol, |v| {
        v.iter().copied().fold(f64::INFINITY, f64::min)
    });
    sys.real_spectrum() && rtol >= RKC_RTOL
}
