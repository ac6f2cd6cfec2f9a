//! The automatic method, [`Method::Auto`]: Dormand–Prince with the exact
//! linear tail, and the stabilised Runge–Kutta–Chebyshev method for the
//! stretches where Dormand–Prince is held at its stability limit.
//!
//! The run is a sequence of parts on one state, one output and one
//! invariant monitor:
//! - Dormand–Prince, which hands over to the linear tail as soon as the
//!   system proves the rest of its flow linear, and hands off to RKC when
//!   its stiffness test fires (`h lambda > 3.25` for 15 steps) while the
//!   state still moves, on a system whose Jacobian has a real spectrum
//!   ([`OdeSystem::real_spectrum`]) at a tolerance RKC's second order
//!   serves ([`RKC_RTOL`]);
//! - RKC, at a hundredth of the tolerances asked for (see
//!   [`rkc_tolerances`]), which hands back to Dormand–Prince, and so to the
//!   tail, when the system proves the flow linear.
//!
//! A run that is never stiff is one Dormand–Prince part, bit for bit as
//! under [`Method::Dopri5`]. [`Solution::switches`] and
//! [`Solution::method`] say what stepped the run, and from when.

use super::error::Result;
use super::options::{Method, Options, RKC_RTOL, RKC_TIGHTER};
use super::run::{Leg, Part};
use super::solution::{Solution, StopReason};
use super::system::OdeSystem;
use super::{dopri5, rkc};

/// Which integrator a part uses.
#[derive(Clone, Copy, PartialEq)]
enum Next {
    Dopri5,
    Rkc,
}

/// The switching policy: which integrator the next part uses, and when it
/// hands off, given what the parts before it did.
struct Policy {
    next: Next,
    /// A stiff stretch may go to RKC (see [`rkc_serves`]).
    rkc_allowed: bool,
    /// RKC hands back where the tail is proven, until a Dormand–Prince part
    /// after it turns stiff again (a tail that could not take the flow):
    /// then RKC goes on to the end, and the parts do not alternate.
    rkc_hands_back: bool,
}

impl Policy {
    /// Whether the next part ends where its integrator stops being the one
    /// to use.
    fn hands_off(&self) -> bool {
        match self.next {
            Next::Rkc => self.rkc_hands_back,
            Next::Dopri5 => self.rkc_allowed,
        }
    }

    /// The next part could not start: `false` when the run ends (only the
    /// budget can refuse a part the first one passed; Dormand–Prince, with
    /// the least, goes on where RKC cannot).
    fn refused(&mut self) -> bool {
        if self.next == Next::Dopri5 {
            return false;
        }
        self.rkc_allowed = false;
        self.next = Next::Dopri5;
        true
    }

    /// Learns from the part that ran from `t`; the name its switch is
    /// recorded under (none for a Dormand–Prince part that went straight
    /// into the tail, which shows as the tail), and the next part's turn.
    fn ran(&mut self, part: &Part, t: f64) -> Option<&'static str> {
        let recorded = match self.next {
            Next::Rkc => Some("rkc"),
            Next::Dopri5 if part.sol.linear_from == Some(t) => None,
            Next::Dopri5 => Some("dopri5"),
        };
        if self.next == Next::Dopri5 && part.handed_off {
            self.rkc_hands_back = false;
        }
        self.next = match self.next {
            Next::Rkc => Next::Dopri5,
            Next::Dopri5 => Next::Rkc,
        };
        recorded
    }
}

/// Integrates `sys` as [`crate::ode::solve`] does under [`Method::Auto`].
///
/// # Errors
/// As [`crate::ode::solve`], from the first part; a later part that cannot
/// start ends the run with what it had.
pub(super) fn solve_auto<S: OdeSystem + ?Sized>(
    sys: &S,
    span: (f64, f64),
    x0: &[f64],
    opts: &Options,
) -> Result<Solution> {
    debug_assert_eq!(opts.method, Method::Auto);
    let rkc_allowed = rkc_serves(sys, opts);
    let mut policy = Policy {
        next: Next::Rkc,
        rkc_allowed,
        rkc_hands_back: true,
    };
    let leg = Leg {
        first: true,
        monitor: None,
        hand_off: rkc_allowed,
    };
    let Part {
        mut sol,
        mut monitor,
        mut handed_off,
    } = dopri5::run_part(sys, span, x0, opts, leg)?;
    let budget = opts.budget();
    // Each part takes at least one step, and the parts share `max_steps`.
    while handed_off {
        let t = sol.t_final;
        let Some(rest) = rest_of_run(opts, &sol, budget) else {
            sol.status = StopReason::MaxSteps {
                t,
                max_steps: opts.limits.max_steps,
            };
            break;
        };
        let leg = Leg {
            first: false,
            monitor: monitor.clone(),
            hand_off: policy.hands_off(),
        };
        let x = sol.x_final.clone();
        let part = match policy.next {
            Next::Rkc => rkc::run_part(sys, (t, span.1), &x, &rkc_tolerances(rest), leg),
            Next::Dopri5 => dopri5::run_part(sys, (t, span.1), &x, &rest, leg),
        };
        let part = match part {
            Ok(p) => p,
            Err(e) => {
                sol.warnings.push(format!(
                    "the run could not go on with {} at t = {t}: {e}",
                    name(policy.next)
                ));
                if !policy.refused() {
                    sol.status = StopReason::MemoryBudget { t, budget };
                    break;
                }
                continue;
            }
        };
        let recorded = policy.ran(&part, t);
        handed_off = part.handed_off;
        monitor = part.monitor;
        if !sol.append(part.sol, recorded, budget) {
            break;
        }
        restore_limits(&mut sol.status, opts, budget);
    }
    Ok(sol)
}

/// A later part's limits are what was left of the run's: its stop names
/// the run's.
fn restore_limits(status: &mut StopReason, opts: &Options, budget: usize) {
    match status {
        StopReason::MaxSteps { max_steps, .. } => *max_steps = opts.limits.max_steps,
        StopReason::MemoryBudget { budget: b, .. } => *b = budget,
        _ => {}
    }
}

fn name(next: Next) -> &'static str {
    match next {
        Next::Dopri5 => "dopri5",
        Next::Rkc => "rkc",
    }
}

/// Whether a stiff stretch of this run may go to RKC.
fn rkc_serves<S: OdeSystem + ?Sized>(sys: &S, opts: &Options) -> bool {
    let rtol = opts.rtol_vec.as_ref().map_or(opts.rtol, |v| {
        v.iter().copied().fold(f64::INFINITY, f64::min)
    });
    sys.real_spectrum() && rtol >= RKC_RTOL
}

/// The options of the rest of a run that has got as far as `sol`: the
/// output times still to come, the steps left (`None` when none are) and
/// the memory budget less what the output holds; the first step is the
/// next integrator's to choose.
fn rest_of_run(opts: &Options, sol: &Solution, budget: usize) -> Option<Options> {
    let steps_left = opts.limits.max_steps.checked_sub(sol.stats.nstep)?;
    if steps_left == 0 {
        return None;
    }
    let mut rest = opts.clone();
    rest.step.first_step = None;
    rest.limits.max_steps = steps_left;
    let held = 8 * (sol.t.len() + sol.y.len()) + sol.dense.as_ref().map_or(0, |d| d.bytes());
    rest.limits.memory_budget = Some(budget.saturating_sub(held));
    if let Some(te) = &opts.output.t_eval {
        let from = te.partition_point(|&s| s <= sol.t_final);
        rest.output.t_eval = Some(te[from..].to_vec());
    }
    Some(rest)
}

/// The options of an RKC part: the tolerances [`RKC_TIGHTER`] times
/// those asked for. RKC is of second order and its global error grows as
/// `rtol^(2/3)`: at the asked tolerance its stretch of a run errs 5 to 25
/// times more than Dormand–Prince's would; a hundred times tighter costs
/// it about `100^(1/6) = 2.2` times the stages and brings it level.
fn rkc_tolerances(mut o: Options) -> Options {
    let tighter = |v: &mut f64| *v *= RKC_TIGHTER;
    tighter(&mut o.rtol);
    tighter(&mut o.atol);
    o.rtol_vec.iter_mut().flatten().for_each(tighter);
    o.atol_vec.iter_mut().flatten().for_each(tighter);
    o
}
