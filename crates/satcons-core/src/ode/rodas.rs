//! A linearly implicit integrator: the Rosenbrock method RODAS of Hairer &
//! Wanner (*Solving ODEs II*, 2nd ed., §IV.7 and §VI.3), as in Hairer's
//! `rodas.f`: six stages, order 4 with an embedded solution of order 3,
//! stiffly accurate and L-stable, with a dense output of order 3.
//!
//! # Method
//!
//! Each stage solves one linear system with the same matrix `E = I / (h
//! gamma) - J`, `gamma = 1/4`, `J` the system's sparse Jacobian
//! ([`OdeSystem::jacobian`]) at the step's start: in `rodas.f`'s
//! transformed form and with its coefficients, `E k_i = f(t + c_i h, y +
//! sum_j a_ij k_j) + sum_j (c_ij / h) k_j + h d_i f_t`, the solution `y +
//! sum_j a_6j k_j + k_6` (stiffly accurate) and the estimate `k_6`. `f_t` (for a right-hand side that depends on `t`) is a forward
//! difference in `t`, one evaluation per step. The error estimate is the
//! last stage `k_6`, its RMS norm scaled by `atol + rtol max(|y_n|,
//! |y_{n+1}|)`; the step-size controller is `rodas.f`'s: `h <- h / fac`,
//! `fac = clamp(err^(1/4) / 0.9, 1/6, 5)`, with Gustafsson's predictive
//! rule after the first accepted step, no increase right after a rejection,
//! and a step cut to a fifth when a stage is not finite or the matrix
//! cannot be factored.
//!
//! # Reusing the Jacobian and its factors
//!
//! `E` is factored (faer's sparse LU: the fill-reducing analysis once per
//! sparsity pattern, the numeric factorisation per new `h` or `J`) only
//! when `h` or `J` changed, and not at all on short steps (below). For a hard saturation `J = -L diag(sigma'(x))`
//! is constant between kinks, so after an accepted step the Jacobian is
//! kept when the system declares kinks ([`OdeSystem::kinks`]), no
//! component crossed or reached one, no breakpoint was passed and `f_t`
//! was exactly zero (the right-hand side does not move with `t`);
//! otherwise it is evaluated again and the factors are redone only if its
//! values changed. A step growth of at most 20% is not taken (the step is
//! held), so that the factors are reused over long stretches.
//!
//! # Short steps without factors
//!
//! On a saturated network the steps are short while agents cross their
//! levels (the solution's second derivative jumps at each crossing), and
//! the Jacobian changes at nearly every one of them. Where the step is so
//! short that `1 / (h gamma)` dominates `J` (Jacobi's iteration on `E`
//! contracts by at most a half in the max norm, over the rows that feed
//! it) and the factors held are not for this `h` and `J`, the stages are
//! solved by Jacobi sweeps to a relative `2e-13` instead of a new
//! factorisation: a few sparse products with `J` each (the sweeps are
//! counted in `nmatvec`). Once the steps at one `h` and `J` have spent
//! [`SWEEPS_BEFORE_FACTORING`] sweeps (the step is held), the next is
//! factored instead and the factors are reused. The method is the same;
//! only its linear solves are made another way.
//!
//! # When to use it
//!
//! For stiff runs that stay non-linear: saturated transients on large
//! sparse graphs, directed graphs (complex spectra, where a Chebyshev
//! method has no stability), double integrators. Each step costs seven
//! evaluations, six solves and, when `h` or `J` changed, a factorisation
//! or the sweeps; the step is limited by accuracy alone.
//!
//! # Options
//!
//! [`solve_rodas`] takes the same [`Options`] as [`crate::ode::solve`]
//! and makes the same checks; `locate_kinks` and `stiffness_every` are
//! ignored. `first_step` replaces the initial step estimate
//! `0.01 ||y_0|| / ||f(t_0, y_0)||` (scaled norms). `njev` counts Jacobian
//! evaluations, `nlu` numeric factorisations.

mod coeffs;

use super::linalg::rss;
use super::linalg::sparse_lu::{Factored, LuFailure};
use coeffs::{A, C, CC, D, DENSE, GAMMA};

use super::common::{check_problem, error_norm, Tolerances, UROUND};
use super::error::{Error, Result};
use super::options::{ErrorNorm, Options};
use super::run::{drive, Attempt, Plan, Stepper, Track};
use super::solution::{Solution, StopReason};
use super::system::OdeSystem;

/// Safety factor and bounds of the step ratio (`rodas.f`: the new step is
/// `h / fac` with `fac` in `[1 / FAC_UP, FAC_DOWN]`).
const SAFE: f64 = 0.9;
const FAC_UP: f64 = 6.0;
const FAC_DOWN: f64 = 5.0;
/// Growth of the step up to this ratio is not taken, so that the factors
/// of `E` stay valid.
const HOLD: f64 = 1.2;
/// The cut after a non-finite step or a failed factorisation.
const FAC_FAIL: f64 = 0.2;
/// Sweeps spent at one `h` and `J` after which the next step there is
/// factored: about half of what a factorisation of a 2-D grid's matrix
/// costs in sweeps, so that held steps pay at most about twice what
/// factoring at once would have cost (renting before buying).
pub const SWEEPS_BEFORE_FACTORING: usize = 100;
/// A step this much shorter than the distance to a stop is stretched to it.
const STRETCH: f64 = 1.1;
/// Vectors of the state's length a run holds besides its output and the
/// matrix: `y`, `F_n`, `f_t`, six stages, the stage argument, the stage
/// evaluation, the new state, two tolerance vectors, the energy midpoint,
/// the final state, up to four for the invariant monitor and two for
/// the Jacobi sweeps.
const WORK_VECTORS: usize = 22;

/// Integrates `sys` over `span` from `x0` with RODAS; see the [module
/// docs](crate::ode::rodas) for the method and [`crate::ode::solve`]
/// for the arguments and checks, which are the same.
///
/// ```
/// use nalgebra_sparse::{CooMatrix, CscMatrix};
/// use satcons_core::ode::{solve_rodas, OdeSystem, Options};
/// /// `x' = -1e6 (x - cos t)`: very stiff.
/// struct Relax;
/// impl OdeSystem for Relax {
///     fn dim(&self) -> usize { 1 }
///     fn rhs(&self, t: f64, x: &[f64], dx: &mut [f64]) { dx[0] = -1e6 * (x[0] - t.cos()); }
///     fn jacobian(&self, _t: f64, _x: &[f64]) -> Option<CscMatrix<f64>> {
///         let mut j = CooMatrix::new(1, 1);
///         j.push(0, 0, -1e6);
///         Some(CscMatrix::from(&j))
///     }
/// }
/// let sol = solve_rodas(&Relax, (0.0, 10.0), &[1.0], &Options::default()).unwrap();
/// let exact = (1e12 * 10f64.cos() + 1e6 * 10f64.sin()) / (1e12 + 1.0);
/// assert!(sol.success() && (sol.last()[0] - exact).abs() < 1e-6);
/// // A diagonal Jacobian: every stage is solved by a sweep, none factored.
/// assert!(sol.stats.nstep < 200 && sol.stats.nmatvec > 0);
/// ```
///
/// # Errors
/// As [`crate::ode::solve`]; also a system that gives no Jacobian (or one
/// of the wrong shape) at `(t0, x0)`, and a Jacobian whose matrix or LU
/// factors would not fit the memory budget.
pub fn solve_rodas<S: OdeSystem + ?Sized>(
    sys: &S,
    span: (f64, f64),
    x0: &[f64],
    opts: &Options,
) -> Result<Solution> {
    check_problem(sys, span, x0, opts, WORK_VECTORS)?;
    let n = sys.dim();
    let no_jacobian = |why: &str| {
        Error::NotApplicable(format!(
            "method = \"rodas\" needs the system's Jacobian (OdeSystem::jacobian): {why}"
        ))
    };
    let j = sys.jacobian(span.0, x0).ok_or_else(|| {
        no_jacobian("this system gives none (or its assembly would not fit the memory budget)")
    })?;
    if j.nrows() != n || j.ncols() != n {
        return Err(no_jacobian(&format!(
            "it is {} x {}, the system has {n} components",
            j.nrows(),
            j.ncols()
        )));
    }
    let mut lu = Factored::new(n, opts.budget());
    // The pattern and its analysis up front, so that a factor beyond the
    // budget is an error before the run rather than a stop in it.
    let analysed = lu.set_jacobian(&j).and_then(|_| lu.factor_polled(1.0));
    match analysed {
        Err(LuFailure::Memory(e)) => return Err(e),
        Err(LuFailure::Interrupted) => {
            return Err(Error::Interrupted {
                what: "the sparse LU factorisation",
            })
        }
        Err(LuFailure::Faer(_)) | Ok(()) => {}
    }
    lu.shift = None;
    let mut tr = Track::new(sys, span, x0, opts, "rodas");
    tr.stats.njev = 1;
    // RODAS does not hand off.
    let ended = drive(&mut Run::new(&mut tr, lu)?);
    Ok(tr.finish(ended.stop()))
}

/// Vectors allocated once per run.
struct Work {
    f0: Vec<f64>,
    ft: Vec<f64>,
    k: [Vec<f64>; 6],
    arg: Vec<f64>,
    dy: Vec<f64>,
    y1: Vec<f64>,
    /// The Jacobi sweeps' current and next iterates.
    jx: Vec<f64>,
    jy: Vec<f64>,
    tol: Tolerances,
}

/// Step-size control carried from step to step.
struct Control {
    h: f64,
    h_max: f64,
    /// The size and error of the last accepted step (`None` before one).
    last: Option<(f64, f64)>,
    /// The last attempt was rejected.
    rejected: bool,
}

struct Run<'t, 'a, S: OdeSystem + ?Sized> {
    tr: &'t mut Track<'a, S>,
    w: Work,
    c: Control,
    lu: Factored,
    /// The system's kinks, sorted by component.
    kinks: Vec<(usize, f64)>,
    /// The Jacobian held is not the one at the current state.
    jac_stale: bool,
    /// Whether a failed factorisation has been reported.
    lu_warned: bool,
    /// The shift of this attempt when its stages are solved by Jacobi
    /// sweeps rather than with the factors.
    sweeps: Option<f64>,
    /// The sweeps this attempt took.
    products: usize,
    /// The shift of the last accepted steps when they were solved by
    /// sweeps and the Jacobian has not changed since, and the sweeps they
    /// took at it.
    swept: Option<(f64, usize)>,
}

impl<'t, 'a, S: OdeSystem + ?Sized> Run<'t, 'a, S> {
    fn new(tr: &'t mut Track<'a, S>, lu: Factored) -> Result<Self> {
        let (sys, opts, n) = (tr.sys, tr.opts, tr.n);
        let v = || crate::ode::limits::vec_of("x0", n, 0.0);
        let w = Work {
            f0: v()?,
            ft: v()?,
            k: [v()?, v()?, v()?, v()?, v()?, v()?],
            arg: v()?,
            dy: v()?,
            y1: v()?,
            jx: v()?,
            jy: v()?,
            tol: Tolerances::new(n, opts),
        };
        let mut kinks = sys.kinks();
        kinks.retain(|&(i, v)| i < n && v.is_finite());
        kinks.sort_by_key(|&(i, _)| i);
        Ok(Run {
            tr,
            w,
            c: Control {
                h: 0.0,
                h_max: 0.0,
                last: None,
                rejected: false,
            },
            lu,
            kinks,
            jac_stale: false,
            lu_warned: false,
            sweeps: None,
            products: 0,
            swept: None,
        })
    }

    /// `0.01 ||y_0|| / ||F_0||` in the scaled RMS norm, `1e-6` when either
    /// is tiny (Hairer's first guess), at most `h_max`.
    fn initial_step(&self, h_max: f64) -> f64 {
        let (w, y, n) = (&self.w, &self.tr.y, self.tr.n);
        // RMS norms, computed scaled where the plain squares overflow
        // (slopes of 1e150 and more).
        let norm = |v: &dyn Fn(usize) -> f64| {
            let scaled = |i: usize| v(i) / w.tol.scale(i, y[i].abs());
            let plain = ((0..n).map(|i| scaled(i).powi(2)).sum::<f64>() / n as f64).sqrt();
            if plain.is_finite() {
                plain
            } else {
                rss(n, scaled) / (n as f64).sqrt()
            }
        };
        let d0 = norm(&|i| y[i]);
        let d1 = norm(&|i| w.f0[i]);
        let h = 0.01 * d0 / d1;
        let h = if d0 < 1e-5 || d1 < 1e-5 || !(h.is_finite() && h > 0.0) {
            1e-6
        } else {
            h
        };
        h.min(h_max)
    }

    /// Evaluates the Jacobian at the current state; the factors are kept
    /// if its values did not change.
    fn refresh_jacobian(&mut self) -> std::result::Result<(), StopReason> {
        self.jac_stale = false;
        let Some(j) = self.tr.sys.jacobian(self.tr.t, &self.tr.y) else {
            // No Jacobian here (beyond the system's budget): keep the last.
            self.tr.warn(format!(
                "the system gave no Jacobian at t = {}; the last one is used",
                self.tr.t
            ));
            return Ok(());
        };
        self.tr.stats.njev += 1;
        if j.nrows() != self.tr.n || j.ncols() != self.tr.n {
            return Err(StopReason::NonFinite {
                t: self.tr.t,
                index: 0,
            });
        }
        match self.lu.set_jacobian(&j) {
            Ok(changed) => {
                if changed {
                    self.swept = None;
                }
                Ok(())
            }
            Err(_) => Err(self.tr.out_of_memory()),
        }
    }

    /// Factors `E` for `shift = 1 / (h gamma)` unless its factors are held.
    fn factor(&mut self, shift: f64) -> std::result::Result<(), LuFailure> {
        if self.lu.shift == Some(shift) {
            return Ok(());
        }
        self.tr.stats.nlu += 1;
        self.lu.factor_polled(shift)
    }

    /// `f_t` at `(t, y)` by a forward difference, zero where the difference
    /// would reach the next breakpoint.
    fn time_derivative(&mut self, plan: &Plan) {
        let t = self.tr.t;
        let delta = (UROUND * t.abs().max(1e-5)).sqrt();
        let w = &mut self.w;
        if plan.is_break && t + delta >= plan.t_stop {
            w.ft.fill(0.0);
            return;
        }
        self.tr.sys.rhs(t + delta, &self.tr.y, &mut w.ft);
        self.tr.stats.nfev += 1;
        for (ft, f0) in w.ft.iter_mut().zip(&w.f0) {
            *ft = (*ft - f0) / delta;
        }
    }

    /// The six stages from `(t, y)` with `F_n` in `f0`: `k_1 .. k_6`, and
    /// the new state in `y1`.
    fn stages(&mut self, plan: &Plan) {
        let (h, t) = (plan.h, self.tr.t);
        let times = [C[0], C[1], C[2], 1.0, 1.0];
        let y = &self.tr.y;
        let Work {
            f0,
            ft,
            k,
            arg,
            dy,
            y1,
            jx,
            jy,
            ..
        } = &mut self.w;
        let (lu, sweeps, mut products) = (&mut self.lu, self.sweeps, 0);
        let mut solve = |b: &mut [f64]| match sweeps {
            Some(shift) => products += lu.solve_sweeps(shift, b, jx, jy),
            None => lu.solve(b),
        };
        // k_1 = E^-1 (F_n + h d_1 f_t).
        for i in 0..y.len() {
            k[0][i] = f0[i] + h * D[0] * ft[i];
        }
        solve(&mut k[0]);
        for s in 1..6 {
            // The stage argument y + sum_j a_sj k_j (row 6: row 5 and k_5).
            let a: &[f64] = if s < 5 { A[s - 1] } else { A[3] };
            let (done, rest) = k.split_at_mut(s);
            for i in 0..y.len() {
                let mut v = y[i];
                for (j, aj) in a.iter().enumerate() {
                    v += aj * done[j][i];
                }
                if s == 5 {
                    v += done[4][i];
                }
                arg[i] = v;
            }
            let ts = (t + times[s - 1] * h).min(plan.t_end);
            self.tr.sys.rhs(ts, arg, dy);
            let d = if s < 4 { D[s] } else { 0.0 };
            let cs = CC[s - 1];
            let ks = &mut rest[0];
            for i in 0..y.len() {
                let mut v = dy[i] + h * d * ft[i];
                for (j, cj) in cs.iter().enumerate() {
                    v += cj / h * done[j][i];
                }
                ks[i] = v;
            }
            solve(ks);
        }
        self.tr.stats.nfev += 5;
        self.tr.stats.nmatvec += products;
        self.products = products;
        for i in 0..y.len() {
            y1[i] = arg[i] + k[5][i];
        }
    }

    /// The [`ErrorNorm`] of the estimate `k_6`, scaled by `atol + rtol
    /// max(|y_n|, |y_{n+1}|)`; NaN when the step is not finite.
    fn err_norm(&self) -> f64 {
        let (w, y) = (&self.w, &self.tr.y);
        if !w.y1.iter().all(|v| v.is_finite()) {
            return f64::NAN;
        }
        let r = |i: usize| w.k[5][i] / w.tol.scale(i, y[i].abs().max(w.y1[i].abs()));
        match self.tr.opts.step.error_norm {
            ErrorNorm::Rms => {
                let sum: f64 = (0..self.tr.n).map(|i| r(i).powi(2)).sum();
                (sum / self.tr.n as f64).sqrt()
            }
            norm => error_norm(norm, self.tr.n, r),
        }
    }

    /// Whether any component crossed or reached a kink between `y` and `y1`.
    fn crossed_kink(&self) -> bool {
        let (y, y1) = (&self.tr.y, &self.w.y1);
        self.kinks.iter().any(|&(i, v)| {
            let (a, b) = (y[i] - v, y1[i] - v);
            a == 0.0 || b == 0.0 || (a < 0.0) != (b < 0.0)
        })
    }

    /// Whether the Jacobian at the end of the accepted step of `plan` is
    /// the one held: kinks declared, none crossed or reached, no breakpoint
    /// passed and `f_t` exactly zero.
    fn keeps_jacobian(&self, plan: &Plan) -> bool {
        !self.kinks.is_empty()
            && !plan.is_break
            && self.w.ft.iter().all(|&v| v == 0.0)
            && !self.crossed_kink()
    }

    /// The error estimate of the step of `plan`, after the Jacobian (when
    /// stale), `f_t`, the factors and the stages; a stop when the Jacobian
    /// or the factors do not fit.
    fn estimate(&mut self, plan: &Plan) -> std::result::Result<f64, StopReason> {
        if self.jac_stale {
            self.refresh_jacobian()?;
        }
        self.time_derivative(plan);
        let shift = 1.0 / (plan.h * GAMMA);
        self.sweeps = None;
        // Steps held at this h and J that have spent enough sweeps: factor.
        let rented = matches!(self.swept, Some((s, spent)) if s == shift && spent >= SWEEPS_BEFORE_FACTORING);
        if !rented && self.lu.shift != Some(shift) && self.lu.sweeps_converge(shift) {
            self.sweeps = Some(shift);
            self.stages(plan);
            return Ok(self.err_norm());
        }
        match self.factor(shift) {
            Ok(()) => {
                self.stages(plan);
                Ok(self.err_norm())
            }
            Err(LuFailure::Memory(_)) => Err(self.tr.out_of_memory()),
            Err(LuFailure::Interrupted) => Err(StopReason::Interrupted { t: self.tr.t }),
            Err(LuFailure::Faer(why)) => {
                if !self.lu_warned {
                    self.lu_warned = true;
                    self.tr.warn(format!(
                        "the matrix I / (h gamma) - J could not be factored at t = {} ({why}); the step was cut",
                        self.tr.t
                    ));
                }
                Ok(f64::NAN)
            }
        }
    }
}

impl<'a, S: OdeSystem + ?Sized> Stepper<'a, S> for Run<'_, 'a, S> {
    fn track(&mut self) -> &mut Track<'a, S> {
        self.tr
    }

    /// `F_0`, the steady-state test and the initial step; a stop if `f` is
    /// not finite at `t0`.
    fn start(&mut self) -> std::result::Result<f64, StopReason> {
        self.tr.start_slope(&mut self.w.f0)?;
        let h_max = self.tr.h_max();
        self.c.h_max = h_max;
        self.c.h = match self.tr.first_step() {
            Some(h) => h,
            None => self.initial_step(h_max),
        };
        // The Jacobian at (t0, x0) was taken by `solve_rodas`; take it again
        // (counted) only if the run's first state is not where it was taken.
        self.jac_stale = true;
        Ok(self.c.h)
    }

    fn plan(&mut self, h: f64) -> Plan {
        let plan = self.tr.plan(h, STRETCH);
        self.c.h = plan.h;
        plan
    }

    /// The estimate and `rodas.f`'s controller.
    fn attempt(&mut self, plan: &Plan) -> Attempt {
        let err = match self.estimate(plan) {
            Ok(err) => err,
            Err(stop) => return Attempt::Stop(stop),
        };
        if !(err <= 1.0) {
            self.tr.stats.nreject += 1;
            self.c.h *= if err.is_finite() {
                1.0 / (err.powf(0.25) / SAFE).clamp(1.0 / FAC_UP, FAC_DOWN)
            } else {
                FAC_FAIL
            };
            self.c.rejected = true;
            return Attempt::Retry(self.c.h);
        }
        self.tr.stats.naccept += 1;
        Attempt::Accept(next_step(&mut self.c, err))
    }

    /// Takes the accepted step of `plan`: output, the new state, `F_n` there,
    /// whether the Jacobian must be taken again, the monitors; a stop when
    /// the run ends here.
    fn accept(&mut self, plan: &Plan) -> Option<StopReason> {
        let h = plan.h;
        let keep_jacobian = self.keeps_jacobian(plan);
        let w = &self.w;
        let coeffs = |y: &[f64], i: usize| {
            let q = |d: &[f64; 5]| (0..5).map(|j| d[j] * w.k[j][i]).sum::<f64>();
            [y[i], w.y1[i] - y[i], q(&DENSE[0]), q(&DENSE[1]), 0.0]
        };
        if let Some(stop) = self.tr.record(plan.t_new(self.tr.t), h, &w.y1, coeffs) {
            return Some(stop);
        }
        self.tr.advance(plan, &mut self.w.y1);
        // F_n of the next step (after a breakpoint, of the new segment).
        self.tr.sys.rhs(self.tr.t, &self.tr.y, &mut self.w.f0);
        self.tr.stats.nfev += 1;
        self.jac_stale = !keep_jacobian;
        self.swept = self.sweeps.map(|s| match self.swept {
            Some((held, spent)) if held == s => (s, spent + self.products),
            _ => (s, self.products),
        });
        self.tr.after_step(h, plan.ends_span(), &self.w.f0)
    }
}

/// `rodas.f`'s step-size rule after an accepted step of `c.h` with error
/// `err` (see the module docs), and the hold of a small growth.
fn next_step(c: &mut Control, err: f64) -> f64 {
    let mut fac = (err.powf(0.25) / SAFE).clamp(1.0 / FAC_UP, FAC_DOWN);
    if let Some((h_acc, err_acc)) = c.last {
        let gus = (h_acc / c.h) * (err * err / err_acc).powf(0.25) / SAFE;
        fac = fac.max(gus.clamp(1.0 / FAC_UP, FAC_DOWN));
    }
    c.last = Some((c.h, err.max(1e-2)));
    let mut h_new = (c.h / fac).min(c.h_max);
    if c.rejected {
        h_new = h_new.min(c.h);
    }
    c.rejected = false;
    if h_new >= c.h && h_new <= HOLD * c.h {
        h_new = c.h;
    }
    h_new
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra_sparse::{CooMatrix, CscMatrix};

    /// `y' = lambda y` with its Jacobian.
    struct Linear(f64);
    impl OdeSystem for Linear {
        fn dim(&self) -> usize {
            1
        }
        fn rhs(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
            dx[0] = self.0 * x[0];
        }
        fn jacobian(&self, _t: f64, _x: &[f64]) -> Option<CscMatrix<f64>> {
            let mut j = CooMatrix::new(1, 1);
            j.push(0, 0, self.0);
            Some(CscMatrix::from(&j))
        }
    }

    /// The stability function `R(z)`: one step of size 1 on `y' = z y`.
    fn stability(z: f64) -> f64 {
        let sys = Linear(z);
        let opts = Options::default();
        let mut lu = Factored::new(1, usize::MAX);
        lu.set_jacobian(&sys.jacobian(0.0, &[1.0]).unwrap())
            .unwrap();
        let mut tr = Track::new(&sys, (0.0, 1.0), &[1.0], &opts, "rodas");
        let mut run = Run::new(&mut tr, lu).unwrap();
        run.w.f0[0] = z;
        run.factor(1.0 / GAMMA).unwrap();
        let plan = run.plan(1.0);
        run.stages(&plan);
        run.w.y1[0]
    }

    #[test]
    fn the_stability_function_is_l_stable_and_of_fourth_order() {
        // R(z) - e^z = O(z^5): halving z divides the gap by 32.
        let gap = |z: f64| stability(z) - z.exp();
        let ratio = gap(-0.02) / gap(-0.01);
        assert!((ratio - 32.0).abs() < 1.0, "{ratio}");
        // L-stable: R(-inf) = 0, and |R| <= 1 on the left half-line.
        assert!(stability(-1e12).abs() < 1e-9, "{}", stability(-1e12));
        for z in [-0.5, -3.0, -40.0, -1e3, -1e6] {
            assert!(stability(z).abs() <= 1.0, "R({z}) = {}", stability(z));
        }
    }

    #[test]
    fn the_hold_keeps_the_step_under_small_growth() {
        let mut c = Control {
            h: 1.0,
            h_max: 10.0,
            last: None,
            rejected: false,
        };
        // err = (0.9 / 1.1)^4: the rule asks for 1.1 h, held at h.
        assert_eq!(next_step(&mut c, (0.9f64 / 1.1).powi(4)), 1.0);
        c.last = None;
        // A tiny error grows the step sixfold.
        assert!((next_step(&mut c, 1e-12) - 6.0).abs() < 1e-12);
    }
}
