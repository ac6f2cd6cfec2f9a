//! What a run returns: output, dense output, statistics and why it stopped.

use super::error::{Error, Result};
use super::monitor::InvariantReport;

use super::tableau::contd5;

/// The warning for a steady-state tolerance `asked` raised to `floor`.
pub(super) fn steady_raised(asked: f64, floor: f64) -> String {
    format!(
        "steady_tol = {asked:e} is below what rtol and atol can resolve here (about {floor:.2e}: the system's Lipschitz bound times atol + rtol max|x0|); raised to {floor:.2e}"
    )
}

/// Work counters of one run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Stats {
    /// Right-hand-side evaluations.
    pub nfev: usize,
    /// Steps attempted (accepted + rejected + kink restarts).
    pub nstep: usize,
    /// Accepted steps.
    pub naccept: usize,
    /// Rejected steps (error too large or non-finite stages).
    pub nreject: usize,
    /// Breakpoints landed on.
    pub nbreakpoints: usize,
    /// Kinks located (each costs one shortened step).
    pub nkinks: usize,
    /// Accepted steps whose kink crossings had their leading error removed
    /// (each costs one more evaluation, counted in `nfev`).
    pub ncorrected: usize,
    /// Times Hairer's stiffness test fired (15 suspicious steps in a row).
    pub nstiff: usize,
    /// Steps of the exact linear propagator (counted in `nstep` and
    /// `naccept` too).
    pub nlinear: usize,
    /// Products with the linear operator taken by those steps, the
    /// shift-and-invert propagator's solves, and the implicit method's
    /// sweeps over its Jacobian on short steps (none counted in `nfev`).
    pub nmatvec: usize,
    /// Jacobian evaluations (the implicit method's, and the linear tail's
    /// sparse `M` for its shift-and-invert propagator).
    pub njev: usize,
    /// Numeric factorisations: the implicit method's LU, and the linear
    /// tail's Cholesky factors of `I - gamma M`.
    pub nlu: usize,
}

/// The evaluations that a step counts for against `max_steps`, in a method
/// whose steps cost many (RKC, whose steps take up to
/// [`crate::ode::rkc::MAX_STAGES`]): those of a Dormand–Prince step. So
/// `max_steps` bounds a run's work, not only its steps.
pub const EVALUATIONS_PER_STEP: usize = 6;

/// Why a run ended.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum StopReason {
    /// Reached the end of the span.
    Finished,
    /// `||f||_inf` fell to the steady-state tolerance at `t`.
    SteadyState {
        /// When.
        t: f64,
    },
    /// The step limit was hit at `t`.
    MaxSteps {
        /// When.
        t: f64,
        /// The limit.
        max_steps: usize,
    },
    /// A method whose steps cost many evaluations (RKC) spent the work of
    /// `max_steps` Dormand–Prince steps, [`EVALUATIONS_PER_STEP`] evaluations
    /// each, before `t` (its status is `max_steps` too).
    MaxWork {
        /// When.
        t: f64,
        /// The limit.
        max_steps: usize,
        /// The evaluations spent.
        evaluations: usize,
    },
    /// The step size collapsed at `t`.
    StepSizeTooSmall {
        /// When.
        t: f64,
        /// The step it would have taken.
        h: f64,
    },
    /// The state or right-hand side stopped being finite at `t`.
    NonFinite {
        /// When.
        t: f64,
        /// First offending component.
        index: usize,
    },
    /// An invariant drifted beyond the strict tolerance at `t`.
    InvariantViolated {
        /// When.
        t: f64,
        /// Which invariant.
        name: String,
        /// Its relative drift or increase.
        amount: f64,
    },
    /// Storing more output would exceed the memory budget.
    MemoryBudget {
        /// When.
        t: f64,
        /// The budget, in bytes.
        budget: usize,
    },
    /// The caller asked the run to stop (see [`crate::ode::interrupt`]).
    Interrupted {
        /// When.
        t: f64,
    },
}

impl StopReason {
    /// Whether the run ended as asked (end of span or steady state).
    pub fn success(&self) -> bool {
        matches!(self, StopReason::Finished | StopReason::SteadyState { .. })
    }

    /// A short machine-readable name.
    pub fn code(&self) -> &'static str {
        match self {
            StopReason::Finished => "finished",
            StopReason::SteadyState { .. } => "steady_state",
            StopReason::MaxSteps { .. } | StopReason::MaxWork { .. } => "max_steps",
            StopReason::StepSizeTooSmall { .. } => "step_size_too_small",
            StopReason::NonFinite { .. } => "non_finite",
            StopReason::InvariantViolated { .. } => "invariant_violated",
            StopReason::MemoryBudget { .. } => "memory_budget",
            StopReason::Interrupted { .. } => "interrupted",
        }
    }

    /// A sentence for users (long numbers in scientific notation).
    pub fn message(&self) -> String {
        super::error::short_numbers(&self.long_message())
    }

    /// [`Self::message`] with the numbers as Rust prints them.
    fn long_message(&self) -> String {
        match self {
            StopReason::Finished => "reached the end of the time span".into(),
            StopReason::SteadyState { t } => format!("reached a steady state at t = {t}"),
            StopReason::MaxSteps { t, max_steps } => {
                format!("stopped at t = {t}: more than max_steps = {max_steps} steps needed; raise max_steps or shorten the span, and where the warnings call the problem stiff, method = \"auto\" or \"rodas\" takes far fewer steps")
            }
            StopReason::MaxWork {
                t,
                max_steps,
                evaluations,
            } => {
                format!("stopped at t = {t}: the work of max_steps = {max_steps} steps was spent ({evaluations} evaluations; the steps of a stabilised method count by their evaluations, {EVALUATIONS_PER_STEP} to a step); method = \"rodas\" (implicit) or \"auto\" does a problem this stiff at less cost, or a shorter span")
            }
            StopReason::StepSizeTooSmall { t, h } => {
                format!("stopped at t = {t}: step size {h:e} too small (the problem may be singular or the tolerance too tight)")
            }
            StopReason::NonFinite { t, index } => {
                format!("stopped at t = {t}: component {index} of the state or its derivative is not finite")
            }
            StopReason::InvariantViolated { t, name, amount } => {
                format!("stopped at t = {t}: invariant '{name}' violated by {amount:e}")
            }
            StopReason::Interrupted { t } => {
                format!("interrupted at t = {t}")
            }
            StopReason::MemoryBudget { t, budget } => {
                format!(
                    "stopped at t = {t}: storing more output would exceed the memory budget of {}",
                    crate::ode::limits::bytes_text(*budget)
                )
            }
        }
    }
}

/// The piecewise-polynomial dense output of a run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DenseOutput {
    dim: usize,
    /// Step start times (ascending) and the final time at the end.
    t: Vec<f64>,
    /// Five coefficient vectors of `dim` per step.
    coeffs: Vec<f64>,
}

impl DenseOutput {
    pub(crate) fn new(dim: usize, t0: f64) -> Self {
        DenseOutput {
            dim,
            t: vec![t0],
            coeffs: Vec::new(),
        }
    }

    /// Rebuilds a dense output from [`DenseOutput::times`] and
    /// [`DenseOutput::coefficients`] (for serialisation).
    ///
    /// # Errors
    /// Lengths that do not fit together.
    pub fn from_parts(dim: usize, t: Vec<f64>, coeffs: Vec<f64>) -> Result<Self> {
        let expected = t
            .len()
            .checked_sub(1)
            .and_then(|steps| steps.checked_mul(dim)?.checked_mul(5));
        if dim == 0 || expected != Some(coeffs.len()) {
            return Err(Error::BadShape(format!(
                "dense output needs 5 * dim * (len(t) - 1) coefficients, got {} for dim {dim} and {} times",
                coeffs.len(),
                t.len()
            )));
        }
        if t.windows(2).any(|w| !(w[1] >= w[0])) {
            return Err(Error::BadShape(
                "dense output times must not decrease".into(),
            ));
        }
        Ok(DenseOutput { dim, t, coeffs })
    }

    /// State dimension.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Step boundaries: the start of every step, then the final time.
    pub fn times(&self) -> &[f64] {
        &self.t
    }

    /// The five coefficient vectors of each step, step after step.
    pub fn coefficients(&self) -> &[f64] {
        &self.coeffs
    }

    /// Makes room for one more step without aborting; `false` when the
    /// allocator says no.
    pub(crate) fn try_reserve_step(&mut self) -> bool {
        self.t.try_reserve(1).is_ok() && self.coeffs.try_reserve(5 * self.dim).is_ok()
    }

    pub(crate) fn push(&mut self, t_new: f64, coeffs: impl Iterator<Item = f64>) {
        self.t.push(t_new);
        self.coeffs.extend(coeffs);
    }

    /// The span covered (NaN for an empty default value).
    pub fn span(&self) -> (f64, f64) {
        match (self.t.first(), self.t.last()) {
            (Some(&a), Some(&b)) => (a, b),
            _ => (f64::NAN, f64::NAN),
        }
    }

    /// Bytes held.
    pub fn bytes(&self) -> usize {
        8 * (self.t.len() + self.coeffs.len())
    }

    /// The interpolated state at `t`, into `out`.
    ///
    /// # Errors
    /// `t` outside the span, or `out` of the wrong length.
    pub fn interpolate_into(&self, t: f64, out: &mut [f64]) -> Result<()> {
        let (a, b) = self.span();
        if !(t >= a && t <= b) || self.t.len() < 2 {
            return Err(Error::BadParameter {
                name: "t",
                value: t.to_string(),
                why: format!("dense output covers [{a}, {b}]"),
            });
        }
        super::error::check_len("out", out.len(), self.dim)?;
        let steps = self.t.len() - 1;
        let k = (self.t.partition_point(|&s| s <= t).max(1) - 1).min(steps - 1);
        let (ts, te) = (self.t[k], self.t[k + 1]);
        let theta = if te > ts { (t - ts) / (te - ts) } else { 1.0 };
        let c = &self.coeffs[5 * self.dim * k..5 * self.dim * (k + 1)];
        let d = self.dim;
        for (i, o) in out.iter_mut().enumerate() {
            *o = contd5(
                [c[i], c[d + i], c[2 * d + i], c[3 * d + i], c[4 * d + i]],
                theta,
            );
        }
        Ok(())
    }

    /// The interpolated state at `t`.
    ///
    /// # Errors
    /// `t` outside the span.
    pub fn interpolate(&self, t: f64) -> Result<Vec<f64>> {
        let mut out = crate::ode::limits::vec_of("dim", self.dim, 0.0)?;
        self.interpolate_into(t, &mut out)?;
        Ok(out)
    }
}

/// The result of [`crate::ode::solve`].
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    /// Output times.
    pub t: Vec<f64>,
    /// Output states, row-major: state `k` is `y[k*dim..(k+1)*dim]`.
    pub y: Vec<f64>,
    /// State dimension.
    pub dim: usize,
    /// Work counters.
    pub stats: Stats,
    /// Why the run ended.
    pub status: StopReason,
    /// The time reached (the end of the span unless the run stopped early).
    pub t_final: f64,
    /// The state at `t_final` (also when `t_eval` did not ask for it).
    pub x_final: Vec<f64>,
    /// Invariant drifts observed at accepted steps.
    pub invariants: InvariantReport,
    /// Non-fatal warnings (stiffness).
    pub warnings: Vec<String>,
    /// Dense output, when asked for.
    pub dense: Option<DenseOutput>,
    /// The integrator that stepped the run: `"dopri5"`, `"rkc"` or `"rodas"`.
    pub integrator: &'static str,
    /// When the run handed over to the exact linear propagator, if it did.
    pub linear_from: Option<f64>,
    /// What took over from `integrator` during the run, and when, in time
    /// order: another integrator ([`crate::ode::Method::Auto`] switches
    /// where Dormand–Prince finds the problem stiff), the exact linear
    /// propagator, or Dormand–Prince again where the propagator hands back.
    pub switches: Vec<(f64, &'static str)>,
}

impl Solution {
    /// The last output state (the final state when `t_eval` is `None`).
    pub fn last(&self) -> &[f64] {
        if self.t.is_empty() {
            &self.x_final
        } else {
            &self.y[self.y.len() - self.dim..]
        }
    }

    /// Output state `k`.
    pub fn state(&self, k: usize) -> &[f64] {
        &self.y[k * self.dim..(k + 1) * self.dim]
    }

    /// What integrated the run, in words: the integrator (`"dopri5"`,
    /// `"rkc"`), or `"dopri5, then rkc from t = ..., then the exact linear
    /// propagator from t = ..."`.
    pub fn method(&self) -> String {
        let mut out = String::from(self.integrator);
        for &(t, name) in &self.switches {
            out.push_str(&format!(", then {name} from t = {t}"));
        }
        out
    }

    /// Whether the run ended as asked.
    pub fn success(&self) -> bool {
        self.status.success()
    }

    /// The state at any `t` in the span, from the dense output.
    ///
    /// # Errors
    /// No dense output was kept, or `t` is outside the span.
    pub fn interpolate(&self, t: f64) -> Result<Vec<f64>> {
        match &self.dense {
            Some(d) => d.interpolate(t),
            None => Err(Error::NotApplicable(
                "interpolation needs dense_output = true".into(),
            )),
        }
    }
}
