//! Integrator options, grouped as the run uses them: tolerances (top level,
//! the setting changed most), step control, output, monitors and limits.
//!
//! The defaults live in the groups' `Default` impls and the checks in their
//! `validate`, nowhere else: a scenario's `[solver]` section and Python's
//! keyword arguments reach these structs through serde, in the flat form
//! `name = value` (each group is flattened), so every option has one name
//! and one default in every language.

use serde::de::{self, Deserializer, Visitor};
use serde::{Deserialize, Serialize};

use super::error::{Error, Result};

/// The loosest `rtol` at which a stiff stretch goes to RKC: it is of
/// second order, so below this its accuracy-limited steps (`h ~ rtol^(1/3)`)
/// cost more stages than Dormand–Prince spends at its stability limit.
pub const RKC_RTOL: f64 = 1e-8;

/// The factor on the tolerances of an RKC stretch of an automatic run, so
/// that its error matches Dormand–Prince's at the tolerances asked for.
pub const RKC_TIGHTER: f64 = 0.01;

/// How [`crate::ode::solve`] runs. Defaults follow Hairer's DOPRI5 (safety
/// factor 0.9, step ratio in `[0.2, 10]`, Lund stabilisation `beta = 0.04`,
/// stiffness test every 1000 accepted steps).
///
/// ```
/// use satcons_core::ode::{Options, StepControl};
/// let o = Options {
///     rtol: 1e-9,
///     step: StepControl { max_step: Some(0.1), ..StepControl::default() },
///     ..Options::default()
/// };
/// assert_eq!(o.limits.max_steps, 1_000_000);
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Options {
    /// Relative tolerance (scalar).
    pub rtol: f64,
    /// Absolute tolerance (scalar).
    pub atol: f64,
    /// Per-component relative tolerances; overrides `rtol` when set.
    pub rtol_vec: Option<Vec<f64>>,
    /// Per-component absolute tolerances; overrides `atol` when set.
    pub atol_vec: Option<Vec<f64>>,
    /// Which integrator runs (see [`Method`]).
    pub method: Method,
    /// Where steps start, how large they may be, and kink landing.
    #[serde(flatten)]
    pub step: StepControl,
    /// What the solution keeps.
    #[serde(flatten)]
    pub output: Output,
    /// What is watched along the way: steady state, invariants, stiffness.
    #[serde(flatten)]
    pub monitor: Monitors,
    /// Bounds on work and memory.
    #[serde(flatten)]
    pub limits: Limits,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            rtol: 1e-6,
            atol: 1e-9,
            rtol_vec: None,
            atol_vec: None,
            method: Method::default(),
            step: StepControl::default(),
            output: Output::default(),
            monitor: Monitors::default(),
            limits: Limits::default(),
        }
    }
}

/// The integrator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// Dormand–Prince 5(4), handing over to the exact linear propagator
    /// ([`crate::ode::expmv`]) from the moment the system proves that the
    /// rest of its flow is linear ([`crate::ode::OdeSystem::linear_tail`]),
    /// and, on a system with a real spectrum, to [`Method::Rkc`] when its
    /// stiffness test fires while the state still moves. Where neither comes,
    /// the run is the `dopri5` run, step for step.
    #[default]
    Auto,
    /// Dormand–Prince 5(4) throughout, as Hairer's DOPRI5.
    Dopri5,
    /// The stabilised explicit Runge–Kutta–Chebyshev method of order 2
    /// ([`crate::ode::rkc`]): for long stiff runs whose Jacobian has a real
    /// spectrum (undirected graphs) that never become linear.
    Rkc,
    /// The linearly implicit Rosenbrock method RODAS of order 4(3)
    /// ([`crate::ode::rodas`]), with the system's sparse Jacobian: for
    /// stiff runs that stay non-linear on any spectrum (directed graphs,
    /// double integrators).
    Rodas,
}

impl Method {
    /// The name used in options and reports.
    pub fn name(self) -> &'static str {
        match self {
            Method::Auto => "auto",
            Method::Dopri5 => "dopri5",
            Method::Rkc => "rkc",
            Method::Rodas => "rodas",
        }
    }
}

/// How a step's scaled error estimates (one a component, each divided by
/// `atol + rtol |x_i|`) are combined into the one number the step-size
/// controller keeps at 1.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ErrorNorm {
    /// The largest: every component's estimate is within its tolerance.
    /// On a network the error of a step is where agents move fastest or
    /// cross a saturation level, a few components among many; under the
    /// root mean square those few may err `sqrt(n / few)` times their
    /// tolerance.
    #[default]
    Max,
    /// The root mean square, as Hairer's `dopri5.f` and scipy use.
    Rms,
}

impl ErrorNorm {
    /// The name used in options and reports.
    pub fn name(self) -> &'static str {
        match self {
            ErrorNorm::Max => "max",
            ErrorNorm::Rms => "rms",
        }
    }
}

/// Step-size control.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct StepControl {
    /// Initial step; `None` chooses it with Hairer's `hinit`.
    pub first_step: Option<f64>,
    /// Largest step; `None` means the whole span.
    pub max_step: Option<f64>,
    /// Smallest step before the run stops (besides Hairer's round-off test).
    pub min_step: f64,
    /// Find where a step crosses one of the system's kinks, estimate the
    /// error of the crossing (which the embedded estimate does not see),
    /// remove its leading term where the system gives the Jacobian's change
    /// there, and land on those whose error exceeds the tolerance (see the
    /// [`crate::ode`] docs). Off, crossings are left to the embedded
    /// estimate, as in Hairer's code.
    pub locate_kinks: bool,
    /// How the components' error estimates are combined.
    pub error_norm: ErrorNorm,
}

impl Default for StepControl {
    fn default() -> Self {
        StepControl {
            first_step: None,
            max_step: None,
            min_step: 0.0,
            locate_kinks: true,
            error_norm: ErrorNorm::Max,
        }
    }
}

/// What the solution keeps.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default)]
pub struct Output {
    /// Output times (sorted, inside the span). `None`: every accepted step.
    /// Data rather than a setting, so it is not read from files.
    #[serde(skip)]
    pub t_eval: Option<Vec<f64>>,
    /// Keep the dense output of every step so the solution can be
    /// interpolated anywhere in the span.
    pub dense_output: bool,
}

/// What is watched along the way.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Monitors {
    /// Stop once [`crate::ode::OdeSystem::motion_bound`] (`||f(t, x)||_inf`
    /// for a system that does not change with time) has been at most this at
    /// [`crate::ode::STEADY_HOLD`] accepted steps in a row. A value below what
    /// the tolerances can resolve (the Lipschitz bound times
    /// `atol + rtol max|x0|`) is raised to that floor, with a warning.
    pub steady_tol: Option<f64>,
    /// Evaluate the system's invariants at every accepted step.
    pub check_invariants: bool,
    /// Turn an invariant violation larger than this (relative drift of a
    /// linear invariant, or increase of the storage function relative to its
    /// initial value) into a stop with an error status.
    pub strict_invariants: Option<f64>,
    /// Integrate the dissipation (Simpson's rule on the dense output) to
    /// report the energy-balance residual `W(t) - W(0) + int dissipation`.
    pub energy_balance: bool,
    /// Run Hairer's stiffness test every this many accepted steps (under
    /// [`Method::Auto`], where the run may go on with RKC, it runs at every
    /// step).
    #[serde(deserialize_with = "count")]
    pub stiffness_every: usize,
}

impl Default for Monitors {
    fn default() -> Self {
        Monitors {
            steady_tol: None,
            check_invariants: true,
            strict_invariants: None,
            energy_balance: false,
            stiffness_every: 1000,
        }
    }
}

/// Bounds on work and memory.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Limits {
    /// Largest number of steps (accepted plus rejected).
    #[serde(deserialize_with = "count")]
    pub max_steps: usize,
    /// Largest memory, in bytes, the stored output may take; `None`: the
    /// process budget of [`crate::ode::limits`].
    #[serde(deserialize_with = "optional_count")]
    pub memory_budget: Option<usize>,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            max_steps: 1_000_000,
            memory_budget: None,
        }
    }
}

/// Reads a count, with a message that does not speak of machine types.
struct Count;

impl Visitor<'_> for Count {
    type Value = usize;

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a whole number >= 0")
    }

    fn visit_u64<E: de::Error>(self, v: u64) -> std::result::Result<usize, E> {
        usize::try_from(v).map_err(|_| E::invalid_value(de::Unexpected::Unsigned(v), &self))
    }

    fn visit_i64<E: de::Error>(self, v: i64) -> std::result::Result<usize, E> {
        usize::try_from(v).map_err(|_| E::invalid_value(de::Unexpected::Signed(v), &self))
    }
}

fn count<'de, D: Deserializer<'de>>(d: D) -> std::result::Result<usize, D::Error> {
    d.deserialize_u64(Count)
}

fn optional_count<'de, D: Deserializer<'de>>(d: D) -> std::result::Result<Option<usize>, D::Error> {
    d.deserialize_u64(Count).map(Some)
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
        self.limits
            .memory_budget
            .unwrap_or_else(crate::ode::limits::budget)
    }

    /// Checks every option against the problem's dimension and span.
    ///
    /// # Errors
    /// Non-positive, non-finite or absurd tolerances, wrong-length tolerance
    /// vectors, unsorted or out-of-span `t_eval`, `max_steps = 0`, bad step
    /// bounds, or an output that would exceed the memory budget.
    pub fn validate(&self, dim: usize, t0: f64, t1: f64) -> Result<()> {
        self.validate_tolerances(dim)?;
        self.step.validate()?;
        self.monitor.validate()?;
        self.limits.validate()?;
        self.output.validate(dim, t0, t1, self.budget())
    }

    fn validate_tolerances(&self, dim: usize) -> Result<()> {
        for (name, v) in [("rtol_vec", &self.rtol_vec), ("atol_vec", &self.atol_vec)] {
            if let Some(v) = v.as_ref().filter(|v| v.len() != dim) {
                return Err(bad(
                    name,
                    v.len(),
                    &format!("needs one entry per component ({dim})"),
                ));
            }
        }
        let rtols = self
            .rtol_vec
            .as_deref()
            .unwrap_or(std::slice::from_ref(&self.rtol));
        let atols = self
            .atol_vec
            .as_deref()
            .unwrap_or(std::slice::from_ref(&self.atol));
        // The scalars are checked even where a vector replaces them for
        // the error test: other estimates (settling times) still use them.
        check_tolerance("rtol", self.rtol, true)?;
        check_tolerance("atol", self.atol, false)?;
        if let Some(v) = &self.rtol_vec {
            check_entries("rtol_vec", v, true)?;
        }
        if let Some(v) = &self.atol_vec {
            check_entries("atol_vec", v, false)?;
        }
        let at = |v: &[f64], k: usize| v.get(k).or(v.last()).copied().unwrap_or(0.0);
        if let Some(k) = (0..dim.max(1)).find(|&k| at(rtols, k) == 0.0 && at(atols, k) == 0.0) {
            let (name, which) = match (self.rtol_vec.is_some(), self.atol_vec.is_some()) {
                (false, false) => ("rtol", String::new()),
                (true, false) => ("rtol_vec", format!("entry {k}: ")),
                (_, true) => ("atol_vec", format!("entry {k}: ")),
            };
            return Err(bad(
                name,
                0.0,
                &format!("{which}rtol and atol cannot both be zero"),
            ));
        }
        Ok(())
    }
}

/// [`check_tolerance`] on each entry of a per-component vector `name`,
/// named by its index.
fn check_entries(name: &'static str, values: &[f64], relative: bool) -> Result<()> {
    for (k, &v) in values.iter().enumerate() {
        check_tolerance(name, v, relative).map_err(|e| match e {
            Error::BadOption { name, value, why } => Error::BadOption {
                name,
                value,
                why: format!("entry {k}: {why}"),
            },
            other => other,
        })?;
    }
    Ok(())
}

fn check_tolerance(name: &'static str, v: f64, relative: bool) -> Result<()> {
    if !v.is_finite() || v < 0.0 {
        return Err(bad(name, v, "must be finite and >= 0"));
    }
    if relative && v >= 1.0 {
        return Err(bad(name, v, "a relative tolerance must be below 1"));
    }
    if relative && v > 0.0 && v < 1e-15 {
        return Err(bad(
            name,
            v,
            "below 1e-15 is beneath double-precision round-off",
        ));
    }
    Ok(())
}

fn check_positive(name: &'static str, v: Option<f64>) -> Result<()> {
    match v {
        Some(x) if !(x.is_finite() && x > 0.0) => Err(bad(name, x, "must be positive and finite")),
        _ => Ok(()),
    }
}

fn check_nonzero(name: &'static str, v: usize) -> Result<()> {
    if v == 0 {
        return Err(bad(name, 0, "must be at least 1"));
    }
    Ok(())
}

impl StepControl {
    /// The step control of Hairer's `dopri5.f`: crossings left to the
    /// embedded estimate, and the root-mean-square error norm. With it,
    /// [`crate::ode::Method::Dopri5`] takes Hairer's steps one for one.
    ///
    /// ```
    /// use satcons_core::ode::{ErrorNorm, StepControl};
    /// let s = StepControl::hairer();
    /// assert!(!s.locate_kinks && s.error_norm == ErrorNorm::Rms);
    /// ```
    pub fn hairer() -> Self {
        StepControl {
            locate_kinks: false,
            error_norm: ErrorNorm::Rms,
            ..StepControl::default()
        }
    }

    fn validate(&self) -> Result<()> {
        check_positive("first_step", self.first_step)?;
        check_positive("max_step", self.max_step)?;
        if !(self.min_step.is_finite() && self.min_step >= 0.0) {
            return Err(bad("min_step", self.min_step, "must be finite and >= 0"));
        }
        Ok(())
    }
}

impl Monitors {
    fn validate(&self) -> Result<()> {
        check_positive("steady_tol", self.steady_tol)?;
        check_positive("strict_invariants", self.strict_invariants)?;
        check_nonzero("stiffness_every", self.stiffness_every)
    }
}

impl Limits {
    fn validate(&self) -> Result<()> {
        check_nonzero("max_steps", self.max_steps)
    }
}

impl Output {
    fn validate(&self, dim: usize, t0: f64, t1: f64, budget: usize) -> Result<()> {
        let Some(te) = &self.t_eval else {
            return Ok(());
        };
        let mut previous = None;
        for (k, &t) in te.iter().enumerate() {
            if !t.is_finite() || t < t0 || t > t1 {
                return Err(bad(
                    "t_eval",
                    format!("t_eval[{k}] = {t}"),
                    &format!("output times must lie in the span [{t0}, {t1}]"),
                ));
            }
            if let Some(p) = previous.filter(|&p| t <= p) {
                return Err(bad(
                    "t_eval",
                    format!("t_eval[{k}] = {t} after t_eval[{}] = {p}", k - 1),
                    "output times must be strictly increasing",
                ));
            }
            previous = Some(t);
        }
        let need = te
            .len()
            .saturating_mul(dim.saturating_add(1))
            .saturating_mul(8);
        if need > budget {
            return Err(bad(
                "t_eval",
                format!("{} times", te.len()),
                &format!(
                    "the output would need {}, above the memory budget of {}",
                    crate::ode::limits::bytes_text(need),
                    crate::ode::limits::bytes_text(budget)
                ),
            ));
        }
        Ok(())
    }
}
