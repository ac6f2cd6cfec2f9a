//! Integrator options, with defaults that follow Hairer's `dopri5.f`.

use crate::error::{Error, Result};

/// How [`crate::ode::solve`] runs. Defaults follow Hairer's DOPRI5 (safety
/// factor 0.9, step ratio in `[0.2, 10]`, Lund stabilisation `beta = 0.04`,
/// stiffness test every 1000 accepted steps).
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// Relative tolerance (scalar).
    pub rtol: f64,
    /// Absolute tolerance (scalar).
    pub atol: f64,
    /// Per-component relative tolerances; overrides `rtol` when set.
    pub rtol_vec: Option<Vec<f64>>,
    /// Per-component absolute tolerances; overrides `atol` when set.
    pub atol_vec: Option<Vec<f64>>,
    /// Output times (sorted, inside the span). `None`: every accepted step.
    pub t_eval: Option<Vec<f64>>,
    /// Keep the dense output of every step so the solution can be
    /// interpolated anywhere in the span.
    pub dense_output: bool,
    /// Largest number of steps (accepted plus rejected).
    pub max_steps: usize,
    /// Initial step; `None` chooses it with Hairer's `hinit`.
    pub first_step: Option<f64>,
    /// Largest step; `None` means the whole span.
    pub max_step: Option<f64>,
    /// Smallest step before the run stops (besides Hairer's round-off test).
    pub min_step: f64,
    /// Stop once [`crate::ode::OdeSystem::motion_bound`] (`||f(t, x)||_inf`
    /// for a system that does not change with time) has been at most this at
    /// [`crate::ode::STEADY_HOLD`] accepted steps in a row. A value below what
    /// the tolerances can resolve (the Lipschitz bound times
    /// `atol + rtol max|x0|`) is raised to that floor, with a warning.
    pub steady_tol: Option<f64>,
    /// Locate the system's kinks from the dense output and restart there
    /// (default `false`: measured to cost more than it saves except where the
    /// solution comes to rest on a kink; see the [`crate::ode`] docs).
    pub locate_kinks: bool,
    /// Evaluate the system's invariants at every accepted step.
    pub check_invariants: bool,
    /// Turn an invariant violation larger than this (relative drift of a
    /// linear invariant, or increase of the storage function relative to its
    /// initial value) into a stop with an error status.
    pub strict_invariants: Option<f64>,
    /// Integrate the dissipation (Simpson's rule on the dense output) to
    /// report the energy-balance residual `W(t) - W(0) + int dissipation`.
    pub energy_balance: bool,
    /// Run Hairer's stiffness test every this many accepted steps.
    pub stiffness_every: usize,
    /// Largest memory, in bytes, the stored output may take; `None`: the
    /// process budget of [`crate::limits`].
    pub memory_budget: Option<usize>,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            rtol: 1e-6,
            atol: 1e-9,
            rtol_vec: None,
            atol_vec: None,
            t_eval: None,
            dense_output: false,
            max_steps: 1_000_000,
            first_step: None,
            max_step: None,
            min_step: 0.0,
            steady_tol: None,
            locate_kinks: false,
            check_invariants: true,
            strict_invariants: None,
            energy_balance: false,
            stiffness_every: 1000,
            memory_budget: None,
        }
    }
}

fn bad(name: &'static str, value: impl ToString, why: &str) -> Error {
    Error::BadOption {
        name,
        value: value.to_string(),
        why: why.into(),
    }
}

impl Options {
    /// The memory budget in bytes this run is held to.
    pub fn budget(&self) -> usize {
        self.memory_budget.unwrap_or_else(crate::limits::budget)
    }

    /// Checks every option against the problem's dimension and span.
    ///
    /// # Errors
    /// Non-positive, non-finite or absurd tolerances, wrong-length tolerance
    /// vectors, unsorted or out-of-span `t_eval`, `max_steps = 0`, bad step
    /// bounds, or an output that would exceed the memory budget.
    pub fn validate(&self, dim: usize, t0: f64, t1: f64) -> Result<()> {
        let check_tol = |name: &'static str, v: f64, rel: bool| {
            if !v.is_finite() || v < 0.0 {
                return Err(bad(name, v, "must be finite and >= 0"));
            }
            if rel && v >= 1.0 {
                return Err(bad(name, v, "a relative tolerance must be below 1"));
            }
            if rel && v > 0.0 && v < 1e-15 {
                return Err(bad(
                    name,
                    v,
                    "below 1e-15 is beneath double-precision round-off",
                ));
            }
            Ok(())
        };
        let rtols = self.rtol_vec.clone().unwrap_or_else(|| vec![self.rtol]);
        let atols = self.atol_vec.clone().unwrap_or_else(|| vec![self.atol]);
        for (name, v) in [("rtol_vec", &self.rtol_vec), ("atol_vec", &self.atol_vec)] {
            if let Some(v) = v {
                if v.len() != dim {
                    return Err(bad(
                        name,
                        v.len(),
                        &format!("needs one entry per component ({dim})"),
                    ));
                }
            }
        }
        for &r in &rtols {
            check_tol("rtol", r, true)?;
        }
        for &a in &atols {
            check_tol("atol", a, false)?;
        }
        for k in 0..dim.max(1) {
            let r = rtols[k.min(rtols.len() - 1)];
            let a = atols[k.min(atols.len() - 1)];
            if r == 0.0 && a == 0.0 {
                return Err(bad("rtol", r, "rtol and atol cannot both be zero"));
            }
        }
        if self.max_steps == 0 {
            return Err(bad("max_steps", 0, "must be at least 1"));
        }
        for (name, v) in [("first_step", self.first_step), ("max_step", self.max_step)] {
            if let Some(h) = v {
                if !(h.is_finite() && h > 0.0) {
                    return Err(bad(name, h, "must be positive and finite"));
                }
            }
        }
        if !(self.min_step.is_finite() && self.min_step >= 0.0) {
            return Err(bad("min_step", self.min_step, "must be finite and >= 0"));
        }
        if let Some(s) = self.steady_tol {
            if !(s.is_finite() && s > 0.0) {
                return Err(bad("steady_tol", s, "must be positive and finite"));
            }
        }
        if let Some(s) = self.strict_invariants {
            if !(s.is_finite() && s > 0.0) {
                return Err(bad("strict_invariants", s, "must be positive and finite"));
            }
        }
        if self.stiffness_every == 0 {
            return Err(bad("stiffness_every", 0, "must be at least 1"));
        }
        if let Some(te) = &self.t_eval {
            for (k, &t) in te.iter().enumerate() {
                if !t.is_finite() || t < t0 || t > t1 {
                    return Err(bad(
                        "t_eval",
                        format!("t_eval[{k}] = {t}"),
                        &format!("output times must lie in the span [{t0}, {t1}]"),
                    ));
                }
                if k > 0 && t <= te[k - 1] {
                    return Err(bad(
                        "t_eval",
                        format!("t_eval[{k}] = {t} after t_eval[{}] = {}", k - 1, te[k - 1]),
                        "output times must be strictly increasing",
                    ));
                }
            }
            let need = te
                .len()
                .saturating_mul(dim.saturating_add(1))
                .saturating_mul(8);
            let budget = self.budget();
            if need > budget {
                return Err(bad(
                    "t_eval",
                    format!("{} times", te.len()),
                    &format!(
                        "the output would need {need} bytes, above the memory budget of {budget} bytes"
                    ),
                ));
            }
        }
        Ok(())
    }
}
