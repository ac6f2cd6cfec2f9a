//! A stabilised explicit integrator: the second-order Runge–Kutta–Chebyshev
//! method of Sommeijer, Shampine & Verwer (*RKC: an explicit solver for
//! parabolic PDEs*, J. Comput. Appl. Math. 88, 1997, 315–326), as in
//! Verwer's `rkc.f`.
//!
//! # Method
//!
//! A step of `s` stages is built on the Chebyshev recursion (`T_j` the
//! Chebyshev polynomials, `w0 = 1 + eps / s^2` with damping `eps = 2/13`,
//! `w1 = T_s'(w0) / T_s''(w0)`, `b_j = T_j''(w0) / T_j'(w0)^2` for `j >= 2`,
//! `b_0 = b_1 = b_2`, `a_j = 1 - b_j T_j(w0)`):
//!
//! ```text
//! Y_0 = y_n,  Y_1 = y_n + b_1 w1 h F_0,
//! Y_j = (1 - mu_j - nu_j) y_n + mu_j Y_{j-1} + nu_j Y_{j-2}
//!       + mut_j h F(Y_{j-1}) - a_{j-1} mut_j h F_0,      j = 2..s,
//! mu_j = 2 w0 b_j / b_{j-1},  nu_j = -b_j / b_{j-2},  mut_j = 2 w1 b_j / b_{j-1},
//! ```
//!
//! and `y_{n+1} = Y_s`. Its stability polynomial `a_s + b_s T_s(w0 + w1 z)`
//! stays below 1 in modulus on the real interval `[-beta(s), 0]`, `beta(s) =
//! (1 + w0) / w1 ≈ (2/3)(s^2 - 1)(1 - 2 eps / 15) ≈ 0.653 s^2`: the step
//! allowed by stability grows with the square of the work per step, where a
//! classical explicit method's grows linearly. The stage count is the
//! paper's `s = 1 + floor(sqrt(1 + 1.54 h rho))` for a spectral radius
//! `rho`, at most `min(`[`MAX_STAGES`]`, sqrt(rtol / (10 u)))` (round-off
//! grows with `s`); a step that would need more is shortened to
//! `h = (s^2 - 1) / (1.54 rho)`.
//!
//! The local error estimate is the paper's `(12 (y_n - y_{n+1}) + 6 h (F_n +
//! F_{n+1})) / 15`, its RMS norm scaled by `atol + rtol max(|y_n|,
//! |y_{n+1}|)`, and the step-size controller is `rkc.f`'s: after a rejection
//! `h <- 0.8 h / err^(1/3)`; after an acceptance the predictive rule `h <- h
//! min(10, max(0.1, 0.8 (h / h_old) err_old^(1/3) / err^(2/3)))` (`0.8 /
//! err^(1/3)` after the first step). Dense output is the cubic Hermite
//! interpolant of `y_n, F_n, y_{n+1}, F_{n+1}`, as `rkc.f`'s `rkcint`.
//!
//! The spectral radius comes from [`OdeSystem::spectral_radius`] at every
//! step when the system gives one; otherwise from `rkc.f`'s nonlinear power
//! iteration on `f` (at most 50 evaluations, 1.2 times the converged
//! estimate), redone every 25 accepted steps, after a rejected step unless
//! it was redone since the last accepted one, and after each breakpoint
//! (where `f` changes).
//!
//! # When to use it
//!
//! For systems whose Jacobian has its eigenvalues on or near the negative
//! real axis and a spectral radius far above the rate of the slow modes the
//! run has to follow: diffusion (heat equations), and consensus on large
//! undirected geometric networks (grids, rings), where the Jacobian
//! `-L diag(sigma'(x))` is similar to a symmetric negative semidefinite
//! matrix and [`crate::ode::solve`] is held to `h ≈ 3.3 / lambda_max` over a
//! horizon of order `1 / lambda_2`. Not for eigenvalues far off the axis
//! (directed graphs, double integrators, oscillations): the stability
//! region is a thin strip around the interval, and a run on a system that
//! does not declare a real spectrum ([`OdeSystem::real_spectrum`]) warns
//! so. Being of second order, it is
//! meant for modest accuracy: the tolerance bounds the error of each step
//! (`h ~ rtol^(1/3)`), so the global error falls only like `rtol^(2/3)` as
//! the tolerance is tightened.
//!
//! # Options
//!
//! [`solve_rkc`] takes the same [`Options`] as [`crate::ode::solve`] and
//! the same checks; `locate_kinks` and `stiffness_every` (the Dormand–Prince
//! kink landing and stiffness test) are ignored, so `nkinks` and `nstiff`
//! stay 0. `first_step` replaces `rkc.f`'s initial step estimate.
//! Evaluations of the power iteration count in `nfev`.

use super::common::{check_problem, error_norm, Tolerances, UROUND};
use super::error::Result;
use super::linalg::norm2_of as norm2;
use super::options::{ErrorNorm, Options};
use super::run::{drive, Attempt, Ended, LinearTest, Observed, Plan, Stepper, Track};
use super::solution::{Solution, StopReason, EVALUATIONS_PER_STEP};
use super::system::OdeSystem;

/// The damping `eps` of the stability polynomial (`w0 = 1 + eps / s^2`).
pub const RKC_DAMPING: f64 = 2.0 / 13.0;

/// The most stages a step may use. Round-off in the stages grows with `s`
/// (and `rkc.f` advises another method where `s` goes far beyond 100), so
/// the cap is also held to `sqrt(rtol / (10 u))`.
pub const MAX_STAGES: usize = 250;

/// The paper's stage rule `s = 1 + floor(sqrt(1 + STAGE_RULE h rho))`.
const STAGE_RULE: f64 = 1.54;
/// Safety factor of the step-size controller.
const SAFE: f64 = 0.8;
/// Largest and smallest step ratio after an accepted step.
const FAC_MAX: f64 = 10.0;
const FAC_MIN: f64 = 0.1;
/// The factor a step is cut by when its stages were not finite.
const FAC_NON_FINITE: f64 = 0.2;
/// A step this much shorter than the distance to a stop is stretched to it.
const STRETCH: f64 = 1.1;
/// Errors below this are taken as this in the controller, so that a step
/// with a zero estimate does not make the next ratio zero or infinite.
const ERR_FLOOR: f64 = 1e-10;
/// The power iteration: at most this many evaluations, converged when the
/// estimate changes by less than `POWER_TOL` relative, and its result
/// enlarged by `POWER_MARGIN` to be more likely an upper bound.
const POWER_ITERATIONS: usize = 50;
const POWER_TOL: f64 = 0.01;
const POWER_MARGIN: f64 = 1.2;
/// Accepted steps between two power iterations.
const POWER_REFRESH: usize = 25;
/// Vectors of the state's length a run holds besides its output: `y`,
/// `F_n`, `y_{n+1}`, `F_{n+1}`, two stage vectors, the power iteration's
/// eigenvector, two tolerance vectors, the energy midpoint, the final state
/// and up to four for the invariant monitor. Checked against the budget
/// before any is made.
pub(super) const WORK_VECTORS: usize = 15;

/// Integrates `sys` over `span` from `x0` with the Runge–Kutta–Chebyshev
/// method; see the [module docs](crate::ode::rkc) for the method and
/// [`crate::ode::solve`] for the arguments and checks, which are the same.
///
/// ```
/// use satcons_core::ode::{solve_rkc, OdeSystem, Options};
/// /// `x' = -1000 (x - cos t)`: stiff, with a real eigenvalue.
/// struct Relax;
/// impl OdeSystem for Relax {
///     fn dim(&self) -> usize { 1 }
///     fn rhs(&self, t: f64, x: &[f64], dx: &mut [f64]) { dx[0] = -1000.0 * (x[0] - t.cos()); }
///     fn spectral_radius(&self, _t: f64) -> Option<f64> { Some(1000.0) }
/// }
/// let sol = solve_rkc(&Relax, (0.0, 10.0), &[1.0], &Options::default()).unwrap();
/// let exact = (1e6 * 10f64.cos() + 1e3 * 10f64.sin()) / (1e6 + 1.0);
/// assert!(sol.success() && (sol.last()[0] - exact).abs() < 1e-5);
/// ```
///
/// # Errors
/// As [`crate::ode::solve`]: an empty system, `x0` of the wrong length or
/// not finite, a bad span or option, breakpoints closer than the time
/// resolution, or work vectors beyond the memory budget.
pub fn solve_rkc<S: OdeSystem + ?Sized>(
    sys: &S,
    span: (f64, f64),
    x0: &[f64],
    opts: &Options,
) -> Result<Solution> {
    check_problem(sys, span, x0, opts, WORK_VECTORS)?;
    let mut tr = Track::new(sys, span, x0, opts, "rkc");
    if !sys.real_spectrum() {
        tr.warn(
            "rkc is stable only for eigenvalues near the negative real axis, and this system does not \
             declare a real spectrum (directed graphs, double integrators): its error control can miss \
             the oscillating modes; method = \"dopri5\", \"rodas\" or \"auto\" take them"
                .into(),
        );
    }
    let ended = drive(&mut Run::new(&mut tr, None, 1.0)?);
    Ok(tr.finish(ended.stop()))
}

/// `w0` and `w1 = T_s'(w0) / T_s''(w0)` of an `s`-stage step, from the
/// closed forms of `T_s` at `w0 = cosh(theta)` (as `rkc.f`, with `w0^2 - 1`
/// and the logarithm written to keep their digits for large `s`).
fn chebyshev_w(s: usize) -> (f64, f64) {
    let sf = s as f64;
    let e = RKC_DAMPING / (sf * sf);
    let w0 = 1.0 + e;
    let w0sq_m1 = e * (2.0 + e);
    let root = w0sq_m1.sqrt();
    let arg = sf * (e + root).ln_1p();
    let w1 = arg.sinh() * w0sq_m1 / (arg.cosh() * sf * root - w0 * arg.sinh());
    (w0, w1)
}

/// The stage count for a step `h` at spectral radius `rho`, if at most `cap`.
fn stage_count(h: f64, rho: f64, cap: usize) -> Option<usize> {
    let s = 1.0 + (1.0 + STAGE_RULE * h * rho).sqrt().floor();
    (s <= cap as f64).then_some(s as usize)
}

/// The longest step `s` stages keep stable at spectral radius `rho` (the
/// inverse of [`stage_count`]).
fn longest_step(s: usize, rho: f64) -> f64 {
    let sf = s as f64;
    (sf * sf - 1.0) / (STAGE_RULE * rho)
}

/// The cubic Hermite interpolant of a step in the coefficients that
/// [`DenseOutput`] evaluates (`contd5`): with `d = y1 - y0`,
/// `[y0, d, h f0 - d, d - h f1 - (h f0 - d), 0]`.
#[inline]
fn hermite(y0: f64, y1: f64, hf0: f64, hf1: f64) -> [f64; 5] {
    let d = y1 - y0;
    let b = hf0 - d;
    [y0, d, b, d - hf1 - b, 0.0]
}

/// Vectors allocated once per run.
struct Work {
    /// `F_n = f(t_n, y_n)`.
    f0: Vec<f64>,
    /// The step's result `y_{n+1}`.
    y1: Vec<f64>,
    /// `F_{n+1} = f(t_{n+1}, y_{n+1})` (from before a breakpoint ending it).
    f1: Vec<f64>,
    /// `Y_{j-1}` and `Y_{j-2}`; the power iteration's scratch.
    yjm1: Vec<f64>,
    yjm2: Vec<f64>,
    /// The power iteration's last eigenvector estimate (`v - y`).
    eig: Vec<f64>,
    tol: Tolerances,
}

impl Work {
    /// The work vectors, with `tighter` times the tolerances of `opts`.
    fn new(n: usize, opts: &Options, tighter: f64) -> Result<Self> {
        let v = || crate::ode::limits::vec_of("x0", n, 0.0);
        Ok(Work {
            f0: v()?,
            y1: v()?,
            f1: v()?,
            yjm1: v()?,
            yjm2: v()?,
            eig: v()?,
            tol: Tolerances::new(n, opts).times(tighter),
        })
    }
}

/// The spectral radius in use and when to estimate it again.
struct Radius {
    value: f64,
    /// To be estimated before the next attempt.
    stale: bool,
    /// Estimated since the last accepted step.
    fresh: bool,
    /// Accepted steps since the last estimate.
    since: usize,
    /// `eig` holds a direction from an earlier iteration.
    have_eig: bool,
    /// Whether the power iteration's non-convergence has been reported.
    warned: bool,
}

/// Step-size control carried from step to step.
struct Control {
    h: f64,
    h_max: f64,
    /// The error and size of the last accepted step (`None` before the first).
    last: Option<(f64, f64)>,
}

/// RKC as a stepper of the run `tr` from where it stands; with a
/// [`LinearTest`] it hands off after a step where that holds (see
/// [`super::auto`]).
pub(super) struct Run<'t, 'a, S: OdeSystem + ?Sized> {
    tr: &'t mut Track<'a, S>,
    w: Work,
    c: Control,
    /// The stage count of the attempt planned.
    s: usize,
    radius: Radius,
    /// The stage cap: [`MAX_STAGES`], or less at loose `rtol`.
    s_max: usize,
    /// The stepper hands off where this holds after a step.
    to_tail: Option<LinearTest<'t, 'a, S>>,
}

impl<'t, 'a, S: OdeSystem + ?Sized> Run<'t, 'a, S> {
    /// The stepper at `tighter` times the run's tolerances, its work vectors
    /// checked against what the budget leaves beside the run's output and
    /// then allocated.
    ///
    /// # Errors
    /// [`crate::ode::Error::MemoryBudget`] where they do not fit.
    pub(super) fn new(
        tr: &'t mut Track<'a, S>,
        to_tail: Option<LinearTest<'t, 'a, S>>,
        tighter: f64,
    ) -> Result<Self> {
        tr.room_for(WORK_VECTORS)?;
        let opts = tr.opts;
        let rtol = tighter
            * opts
                .rtol_vec
                .as_ref()
                .map_or(opts.rtol, |v| v.iter().copied().fold(0.0, f64::max));
        let s_max = ((rtol / (10.0 * UROUND)).sqrt().round() as usize).clamp(2, MAX_STAGES);
        Ok(Run {
            w: Work::new(tr.n, opts, tighter)?,
            tr,
            c: Control {
                h: 0.0,
                h_max: 0.0,
                last: None,
            },
            s: 2,
            radius: Radius {
                value: 0.0,
                stale: true,
                fresh: false,
                since: 0,
                have_eig: false,
                warned: false,
            },
            s_max,
            to_tail,
        })
    }

    /// The step it would try next.
    pub(super) fn step(&self) -> f64 {
        self.c.h
    }

    /// `rkc.f`'s initial step: `1 / rho` at most, then one explicit Euler
    /// step of that size to estimate the second derivative (one evaluation).
    fn initial_step(&mut self, h_max: f64) -> f64 {
        let h_min = 10.0 * UROUND * self.tr.t.abs().max(h_max);
        let rho = self.radius.value;
        let mut h = if rho * h_max > 1.0 { 1.0 / rho } else { h_max };
        h = h.max(h_min);
        let t_probe = match self.tr.next_break {
            Some(b) => (self.tr.t + h).min(b.next_down()),
            None => self.tr.t + h,
        };
        let w = &mut self.w;
        for i in 0..self.tr.n {
            w.yjm1[i] = self.tr.y[i] + h * w.f0[i];
        }
        self.tr.sys.rhs(t_probe, &w.yjm1, &mut w.yjm2);
        self.tr.stats.nfev += 1;
        let (w, y) = (&self.w, &self.tr.y);
        let scaled = |i: usize| (w.yjm2[i] - w.f0[i]) / w.tol.scale(i, y[i].abs());
        let est = h * norm2(scaled, self.tr.n) / (self.tr.n as f64).sqrt();
        if !est.is_finite() {
            (FAC_MIN * h).max(h_min)
        } else if FAC_MIN * h < h_max * est.sqrt() {
            (FAC_MIN * h / est.sqrt()).max(h_min)
        } else {
            h_max
        }
    }

    /// The spectral radius for the next attempt: the system's bound, or a
    /// power iteration when the last estimate is stale.
    fn refresh_radius(&mut self, h_max: f64) {
        if let Some(r) = self
            .tr
            .sys
            .spectral_radius(self.tr.t)
            .filter(|r| r.is_finite() && *r >= 0.0)
        {
            self.radius.value = r;
            return;
        }
        if !self.radius.stale {
            return;
        }
        if let Some(r) = self.power_iteration(h_max) {
            self.radius.value = r;
        }
        self.radius.stale = false;
        self.radius.fresh = true;
        self.radius.since = 0;
    }

    /// The next attempt: `h` stretched or cut to end exactly at the next
    /// breakpoint or the span's end when it comes within 10% of it, its
    /// stage count, and `h` shortened where that count would pass the cap.
    fn plan_stages(&mut self, h: f64) -> Plan {
        let rho = self.radius.value;
        let mut plan = self.tr.plan(h, STRETCH);
        self.s = match stage_count(plan.h, rho, self.s_max) {
            Some(s) => s,
            None => {
                plan.h = plan.h.min(longest_step(self.s_max, rho));
                plan.hits_stop = false;
                plan.is_break = false;
                plan.t_end = self.tr.t + plan.h;
                self.s_max
            }
        };
        plan
    }

    /// The `s` stages of a step of size `h` from `(t, y)` with `F_n` in
    /// `f0`, the result in `y1`; stage times are held below `t_end`.
    fn stages(&mut self, h: f64, s: usize, t_end: f64) {
        let (w0, w1) = chebyshev_w(s);
        let t = self.tr.t;
        let stage_t = |c: f64| (t + c * h).min(t_end);
        let Work {
            f0, y1, yjm1, yjm2, ..
        } = &mut self.w;
        let y = &self.tr.y[..];
        let (mut b_jm1, mut b_jm2) = (1.0 / (4.0 * w0 * w0), 1.0 / (4.0 * w0 * w0));
        let mut mu_t = w1 * b_jm1;
        yjm2.copy_from_slice(y);
        for i in 0..y.len() {
            yjm1[i] = y[i] + h * mu_t * f0[i];
        }
        let (mut c_jm1, mut c_jm2) = (mu_t, 0.0);
        // T_j(w0), T_j'(w0), T_j''(w0) for j - 1 and j - 2.
        let (mut z1, mut z2, mut dz1, mut dz2, mut ddz1, mut ddz2) = (w0, 1.0, 1.0, 0.0, 0.0, 0.0);
        for j in 2..=s {
            let z = 2.0 * w0 * z1 - z2;
            let dz = 2.0 * w0 * dz1 - dz2 + 2.0 * z1;
            let ddz = 2.0 * w0 * ddz1 - ddz2 + 4.0 * dz1;
            let b = ddz / (dz * dz);
            let a_jm1 = 1.0 - z1 * b_jm1;
            let mu = 2.0 * w0 * b / b_jm1;
            let nu = -b / b_jm2;
            mu_t = mu * w1 / w0;
            self.tr.sys.rhs(stage_t(c_jm1), yjm1, y1);
            let keep = 1.0 - mu - nu;
            for i in 0..y.len() {
                y1[i] =
                    mu * yjm1[i] + nu * yjm2[i] + keep * y[i] + h * mu_t * (y1[i] - a_jm1 * f0[i]);
            }
            let c = mu * c_jm1 + nu * c_jm2 + mu_t * (1.0 - a_jm1);
            if j < s {
                // Y_{j-2} <- Y_{j-1} <- Y_j, by swapping buffers.
                std::mem::swap(yjm2, yjm1);
                std::mem::swap(yjm1, y1);
                (c_jm2, c_jm1) = (c_jm1, c);
                (b_jm2, b_jm1) = (b_jm1, b);
                (z2, z1, dz2, dz1, ddz2, ddz1) = (z1, z, dz1, dz, ddz1, ddz);
            }
        }
        self.tr.stats.nfev += s - 1;
    }

    /// The [`ErrorNorm`] of the paper's error estimate `0.8 (y_n - y_{n+1}) +
    /// 0.4 h (F_n + F_{n+1})`, scaled by `atol + rtol max(|y_n|, |y_{n+1}|)`;
    /// NaN or infinite when the step is not finite.
    fn err_norm(&self, h: f64) -> f64 {
        let (w, y) = (&self.w, &self.tr.y);
        let r = |i: usize| {
            let est = 0.8 * (y[i] - w.y1[i]) + 0.4 * h * (w.f0[i] + w.f1[i]);
            est / w.tol.scale(i, y[i].abs().max(w.y1[i].abs()))
        };
        let finite = w.y1.iter().all(|v| v.is_finite());
        if !finite {
            return f64::NAN;
        }
        match self.tr.opts.step.error_norm {
            ErrorNorm::Rms => norm2(r, self.tr.n) / (self.tr.n as f64).sqrt(),
            norm => error_norm(norm, self.tr.n, r),
        }
    }

    /// `rkc.f`'s nonlinear power iteration for the spectral radius of the
    /// Jacobian at `(t, y)`: `v - y` of fixed length `sqrt(u) ||y||` is
    /// replaced by `f(v) - F_n`, rescaled; `1.2 |f(v) - F_n| / |v - y|` once
    /// that ratio settles. `None` when `f` stopped being finite.
    fn power_iteration(&mut self, h_max: f64) -> Option<f64> {
        let n = self.tr.n;
        let Work {
            f0,
            yjm1: v,
            yjm2: fv,
            eig,
            ..
        } = &mut self.w;
        let y = &self.tr.y;
        let guess: &[f64] = if self.radius.have_eig { eig } else { f0 };
        let y_norm = norm2(|i| y[i], n);
        let g_norm = norm2(|i| guess[i], n);
        let sqrt_u = UROUND.sqrt();
        let dy_norm = if y_norm != 0.0 {
            y_norm * sqrt_u
        } else {
            UROUND
        };
        for i in 0..n {
            v[i] = match (y_norm != 0.0, g_norm != 0.0) {
                (_, true) => y[i] + guess[i] * (dy_norm / g_norm),
                (true, false) => y[i] + y[i] * sqrt_u,
                (false, false) => dy_norm,
            };
        }
        let small = 1.0 / h_max;
        let mut sigma = 0.0;
        for iter in 1..=POWER_ITERATIONS {
            self.tr.sys.rhs(self.tr.t, v, fv);
            self.tr.stats.nfev += 1;
            let df_norm = norm2(|i| fv[i] - f0[i], n);
            let sigma_last = sigma;
            sigma = df_norm / dy_norm;
            if !sigma.is_finite() {
                return None;
            }
            let settled = iter >= 2 && (sigma - sigma_last).abs() <= sigma.max(small) * POWER_TOL;
            if settled || iter == POWER_ITERATIONS {
                for i in 0..n {
                    eig[i] = v[i] - y[i];
                }
                self.radius.have_eig = true;
                if !settled && !self.radius.warned {
                    self.radius.warned = true;
                    self.tr.warn(format!(
                        "the power iteration for the spectral radius did not settle in {POWER_ITERATIONS} evaluations at t = {}; its last estimate is used",
                        self.tr.t
                    ));
                }
                break;
            }
            if df_norm != 0.0 {
                for i in 0..n {
                    v[i] = y[i] + (fv[i] - f0[i]) * (dy_norm / df_norm);
                }
            } else {
                // `v` fell onto `y`: flip one component of the perturbation.
                let k = iter % n;
                v[k] = y[k] - (v[k] - y[k]);
            }
        }
        Some(POWER_MARGIN * sigma)
    }

    /// Takes the accepted step of `plan`: output, the new state, a fresh
    /// `F_n` after a breakpoint, the monitors; a stop when the run ends here.
    fn take_step(&mut self, plan: &Plan) -> Option<StopReason> {
        let h = plan.h;
        let w = &self.w;
        let coeffs = |y: &[f64], i: usize| hermite(y[i], w.y1[i], h * w.f0[i], h * w.f1[i]);
        if let Some(stop) = self.tr.record(plan.t_new(self.tr.t), h, &w.y1, coeffs) {
            return Some(stop);
        }
        self.tr.advance(plan, &mut self.w.y1);
        std::mem::swap(&mut self.w.f0, &mut self.w.f1);
        let r = &mut self.radius;
        r.fresh = false;
        r.since += 1;
        if r.since >= POWER_REFRESH {
            r.stale = true;
        }
        if plan.is_break {
            // The right-hand side changes here: fresh F_n, fresh radius.
            self.tr.sys.rhs(self.tr.t, &self.tr.y, &mut self.w.f0);
            self.tr.stats.nfev += 1;
            self.radius.stale = true;
        }
        self.tr.after_step(h, plan.ends_span(), &self.w.f0)
    }
}

impl<'a, S: OdeSystem + ?Sized> Stepper<'a, S> for Run<'_, 'a, S> {
    fn track(&mut self) -> &mut Track<'a, S> {
        self.tr
    }

    /// `F_0`, the steady-state test, the spectral radius and the initial
    /// step; a stop if `f` is not finite where the stepper starts.
    fn start(&mut self) -> std::result::Result<f64, StopReason> {
        self.tr.start_slope(&mut self.w.f0)?;
        let h_max = self.tr.h_max();
        self.refresh_radius(h_max);
        self.c.h_max = h_max;
        self.c.h = match self.tr.first_step() {
            Some(h) => h,
            None => self.initial_step(h_max),
        };
        Ok(self.c.h)
    }

    /// The step asked for, unless the run has spent the work of
    /// `max_steps` steps ([`EVALUATIONS_PER_STEP`] evaluations each): an
    /// RKC step takes up to [`MAX_STAGES`] of them, so the step count alone
    /// would let a very stiff problem run for minutes.
    fn before(&mut self, h: f64) -> std::result::Result<f64, Ended> {
        let (evaluations, max_steps) = (self.tr.stats.nfev, self.tr.opts.limits.max_steps);
        if evaluations >= EVALUATIONS_PER_STEP.saturating_mul(max_steps) {
            return Err(Ended::Stop(StopReason::MaxWork {
                t: self.tr.t,
                max_steps,
                evaluations,
            }));
        }
        Ok(h)
    }

    /// The spectral radius for the attempt, then its plan and stage count.
    fn plan(&mut self, h: f64) -> Plan {
        self.refresh_radius(self.c.h_max);
        let plan = self.plan_stages(h);
        self.c.h = plan.h;
        plan
    }

    /// The stages, `F_{n+1}`, the error estimate and `rkc.f`'s controller.
    fn attempt(&mut self, plan: &Plan) -> Attempt {
        self.stages(plan.h, self.s, plan.t_end);
        self.tr.sys.rhs(plan.t_end, &self.w.y1, &mut self.w.f1);
        self.tr.stats.nfev += 1;
        let err = self.err_norm(plan.h);
        if !(err <= 1.0) {
            // Rejected (or not finite: cut hard).
            self.tr.stats.nreject += 1;
            self.c.h *= if err.is_finite() {
                SAFE / err.cbrt()
            } else {
                FAC_NON_FINITE
            };
            if !self.radius.fresh {
                self.radius.stale = true;
            }
            return Attempt::Retry(self.c.h);
        }
        self.tr.stats.naccept += 1;
        Attempt::Accept(next_step(&mut self.c, err))
    }

    fn accept(&mut self, plan: &Plan) -> Option<StopReason> {
        self.take_step(plan)
    }

    /// Where its [`LinearTest`] holds.
    fn hands_off(&mut self) -> Option<Observed> {
        let linear = self.to_tail.is_some_and(|proven| proven(self.tr));
        linear.then_some(Observed::Linear)
    }
}

/// `rkc.f`'s step-size rule after an accepted step of `c.h` with error
/// `err` (see the module docs); records the step for the next one.
fn next_step(c: &mut Control, err: f64) -> f64 {
    let err = err.max(ERR_FLOOR);
    let fac = match c.last {
        None => SAFE / err.cbrt(),
        Some((err_old, h_old)) => SAFE * c.h * err_old.cbrt() / (h_old * err.cbrt().powi(2)),
    };
    c.last = Some((err, c.h));
    (fac.clamp(FAC_MIN, FAC_MAX) * c.h).min(c.h_max)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `T_s(x)`, `T_s'(x)`, `T_s''(x)` for `x > 1` from `x = cosh(theta)`,
    /// independently of the stage recursion.
    fn chebyshev_closed(s: usize, x: f64) -> (f64, f64, f64) {
        let th = x.acosh();
        let sf = s as f64;
        let t = (sf * th).cosh();
        let u = (sf * th).sinh() / th.sinh(); // U_{s-1}
        let dt = sf * u;
        let ddt = sf * (sf * t - x * u) / (x * x - 1.0);
        (t, dt, ddt)
    }

    /// The stability function of the stage recursion at `z = h lambda`,
    /// computed by running [`Run::stages`]' arithmetic on `y' = lambda y`.
    fn stability(s: usize, z: f64) -> f64 {
        struct Linear(f64);
        impl OdeSystem for Linear {
            fn dim(&self) -> usize {
                1
            }
            fn rhs(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
                dx[0] = self.0 * x[0];
            }
        }
        let opts = Options::default();
        let sys = Linear(z);
        let mut tr = Track::new(&sys, (0.0, 1.0), &[1.0], &opts, "rkc");
        let mut run = Run::new(&mut tr, None, 1.0).expect("valid run");
        run.w.f0[0] = z;
        run.stages(1.0, s, 1.0);
        run.w.y1[0]
    }

    #[test]
    fn w1_matches_the_closed_form_of_the_chebyshev_derivatives() {
        for s in [2, 3, 7, 40, 250] {
            let (w0, w1) = chebyshev_w(s);
            let (_, dt, ddt) = chebyshev_closed(s, w0);
            assert!((w1 - dt / ddt).abs() <= 1e-10 * w1, "s = {s}");
            assert_eq!(w0, 1.0 + 2.0 / 13.0 / (s * s) as f64);
        }
    }

    #[test]
    fn the_stages_realise_the_shifted_chebyshev_polynomial() {
        // R(z) = a_s + b_s T_s(w0 + w1 z), a_s = 1 - b_s T_s(w0).
        for s in [2, 3, 10, 101] {
            let (w0, w1) = chebyshev_w(s);
            let (ts, dts, ddts) = chebyshev_closed(s, w0);
            let b = ddts / (dts * dts);
            let beta = (1.0 + w0) / w1;
            for frac in [0.01, 0.3, 0.77, 1.0] {
                let z = -frac * beta;
                let x = w0 + w1 * z;
                let tx = if x.abs() <= 1.0 {
                    (s as f64 * x.acos()).cos()
                } else {
                    let (t, _, _) = chebyshev_closed(s, x.abs());
                    t * if s.is_multiple_of(2) { 1.0 } else { x.signum() }
                };
                let want = 1.0 - b * ts + b * tx;
                let got = stability(s, z);
                assert!(
                    (got - want).abs() < 1e-9,
                    "s = {s}, z = {z}: {got} vs {want}"
                );
            }
        }
    }

    #[test]
    fn the_stability_function_agrees_with_exp_to_second_order_only() {
        // R(z) - (1 + z + z^2/2) = C z^3 + ...: halving z divides it by 8.
        // (Two stages give exactly 1 + z + z^2/2.)
        for s in [3, 5, 50] {
            let gap = |z: f64| stability(s, z) - (1.0 + z + z * z / 2.0);
            let (e1, e2) = (gap(-2e-2), gap(-1e-2));
            assert!((e1 / e2 - 8.0).abs() < 0.1, "s = {s}: {e1} {e2}");
            // ... and C is not e's 1/6 (the method is not of third order).
            assert!((e2 / -1e-6 - 1.0 / 6.0).abs() > 1e-3, "s = {s}: {e2}");
        }
    }

    #[test]
    fn the_hermite_coefficients_match_values_and_slopes_at_both_ends() {
        let (y0, y1, hf0, hf1) = (0.3, -1.1, 2.0, -0.7);
        let c = hermite(y0, y1, hf0, hf1);
        let p = |th: f64| super::super::tableau::contd5(c, th);
        assert_eq!(p(0.0), y0);
        assert!((p(1.0) - y1).abs() < 1e-15);
        let d = 1e-6;
        assert!(((p(d) - p(0.0)) / d - hf0).abs() < 1e-5);
        assert!(((p(1.0) - p(1.0 - d)) / d - hf1).abs() < 1e-5);
        // The run evaluates it with `contd5`, exactly the Hermite form.
        let th: f64 = 0.37;
        assert_eq!(c[0] + th * (c[1] + (1.0 - th) * (c[2] + th * c[3])), p(th));
    }

    #[test]
    fn the_stage_rule_caps_and_inverts() {
        assert_eq!(stage_count(0.0, 5.0, 250), Some(2));
        assert_eq!(stage_count(1.0, f64::INFINITY, 250), None);
        for s in [3, 17, 250] {
            let h = longest_step(s, 8.0);
            assert_eq!(stage_count(h * (1.0 - 1e-12), 8.0, 250), Some(s));
            // The rule keeps h rho inside the stability interval.
            let (w0, w1) = chebyshev_w(s);
            assert!(h * 8.0 <= (1.0 + w0) / w1);
        }
    }
}
