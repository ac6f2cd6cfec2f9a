//! Dormand–Prince 5(4), a stepper after Hairer's `dopri5.f`: his
//! controller, stiffness test and dense output, with kink landing.

use super::common::{check_problem, error_norm, Tolerances};
use super::error::Result;
use super::linalg::rss;
use crate::ode::linalg::simd::wide;
use crate::ode::linalg::sums::lane_sum;

use super::options::{ErrorNorm, Options, RKC_RTOL};
use super::run::{drive, Attempt, Ended, LinearTest, Observed, Plan, Stepper, Track};
use super::solution::{Solution, StopReason};
use super::system::OdeSystem;
use super::tableau::*;

/// A step this close to a stop (as a fraction of it) is stretched to it
/// (Hairer's `1.01`).
const STRETCH: f64 = 1.01;
/// Hairer's controller constants.
const SAFE: f64 = 0.9;
const FAC1: f64 = 0.2;
const FAC2: f64 = 10.0;
const BETA: f64 = 0.04;
/// A kink closer than this fraction of a step to its start is not located:
/// it is the one the previous step just landed on.
const KINK_MIN_THETA: f64 = 1e-6;
/// The fraction of the tolerance the next step's crossings are aimed at.
const KINK_SAFE: f64 = 0.5;
/// A corrected crossing's error is taken as this times `h lambda` times
/// its leading term (`lambda` the Lipschitz bound of `f`). Single steps
/// across kinks on rings and grids leave up to 1.5 `h lambda` of it; the
/// margin covers neighbours that cross in the same step, whose errors add.
const KINK_RESIDUAL: f64 = 4.0;
/// Components per block of the error norm's sum.
const ERR_BLOCK: usize = 256;
/// Vectors of the state's length a run holds besides its output: the seven
/// stages, `y1`, `ysti`, `err_part`, `y`, the energy midpoint, two tolerance
/// vectors, a dense step's coefficients (5), the final state, up to four
/// for the invariant monitor, four for the kink list (two `(index, value)`
/// pairs a component), one for the kinks' jumps and six for one step's
/// crossings (at most two a component, each an index, a place and a
/// slope). Checked against the budget before any is made.
pub(super) const WORK_VECTORS: usize = 35;

/// Stage vectors and scratch, allocated once per run.
struct Work {
    k: [Vec<f64>; 7],
    y1: Vec<f64>,
    ysti: Vec<f64>,
    /// The error estimate's first five terms, `sum_{s<7} e_s k_s`, written
    /// with stage 7 (which reads the same stages) so that the error norm
    /// reads two stage-sized vectors (this and `k_7`) instead of six.
    err_part: Vec<f64>,
    tol: Tolerances,
    /// One block of squared scaled errors (see `err_norm`).
    sq: Vec<f64>,
}

impl Work {
    /// The work vectors, allocated fallibly (their total was checked against
    /// the budget by [`solve`]).
    fn new(n: usize, opts: &Options) -> Result<Self> {
        let v = || crate::ode::limits::vec_of("x0", n, 0.0);
        Ok(Work {
            k: [v()?, v()?, v()?, v()?, v()?, v()?, v()?],
            y1: v()?,
            ysti: v()?,
            err_part: v()?,
            tol: Tolerances::new(n, opts),
            sq: vec![0.0; n.min(ERR_BLOCK)],
        })
    }

    /// Dense-output coefficients of component `i` for the step just taken.
    #[inline]
    fn dense(&self, y: &[f64], i: usize, h: f64) -> [f64; 5] {
        let k = &self.k;
        let ydiff = self.y1[i] - y[i];
        let bspl = h * k[0][i] - ydiff;
        let hermite = ydiff - h * k[6][i] - bspl;
        [
            y[i],
            ydiff,
            bspl,
            hermite,
            h * (D1 * k[0][i]
                + D3 * k[2][i]
                + D4 * k[3][i]
                + D5 * k[4][i]
                + D6 * k[5][i]
                + D7 * k[6][i]),
        ]
    }
}

/// Integrates `sys` over `span` from `x0` with Dormand–Prince; see
/// [`crate::ode`].
pub fn solve_dopri5<S: OdeSystem + ?Sized>(
    sys: &S,
    span: (f64, f64),
    x0: &[f64],
    opts: &Options,
) -> Result<Solution> {
    check_problem(sys, span, x0, opts, WORK_VECTORS)?;
    let mut tr = Track::new(sys, span, x0, opts, "dopri5");
    let ended = drive(&mut Run::new(&mut tr, false, None)?);
    Ok(tr.finish(ended.stop()))
}

/// Dormand–Prince as a stepper of the run `tr` from where it stands. With
/// `hand_off_when_stiff` it hands off where the stiffness test fires while
/// the state moves, and with a [`LinearTest`] where that holds after a step
/// (see [`super::auto`]); driven again after the tail handed back, it goes
/// on with its controller's memory.
pub(super) struct Run<'t, 'a, S: OdeSystem + ?Sized> {
    /// The state, its time and everything the run records.
    tr: &'t mut Track<'a, S>,
    w: Work,
    c: Control,
    kinks: Vec<(usize, f64)>,
    /// [`OdeSystem::kink_jumps`] (one per component), when kinks are
    /// located.
    kink_jumps: Option<Vec<f64>>,
    /// The Lipschitz bound `lambda` of `f`, where the system gives the
    /// Jacobian's change across its kinks ([`OdeSystem::add_kink_column`]):
    /// then a crossing's leading error is removed in steps with
    /// `KINK_RESIDUAL h lambda < 1` (see [`crate::ode`]).
    kink_fix: Option<f64>,
    /// The crossings of the step just computed that it keeps and will
    /// correct: the kink's index in `kinks`, where in the step (a
    /// fraction) and the component's slope there.
    crossed: Vec<(usize, f64, f64)>,
    /// Whether the stiffness warning has been given.
    stiff_warned: bool,
    stiff: Stiffness,
    /// The stepper hands off where the stiffness test fires while the state
    /// moves (an auto run then goes on with a stabilised method) ...
    hand_off_when_stiff: bool,
    /// ... and it did.
    stiff_now: bool,
    /// The stepper hands off where this holds after a step.
    to_tail: Option<LinearTest<'t, 'a, S>>,
    /// The stepper has started (a later start goes on from where the last
    /// turn left its controller).
    started: bool,
    /// The step count from which it may hand off to the tail: after a
    /// later start, not before it has taken a step of its own.
    linear_from_step: usize,
}

/// Step-size control carried from step to step.
struct Control {
    /// The step to try next.
    h: f64,
    /// The largest step.
    h_max: f64,
    /// Hairer's `facold ** beta` (Lund stabilisation), from the last
    /// accepted step.
    facold_beta: f64,
    /// Whether the last attempt was rejected (the next step may not grow).
    reject: bool,
    /// Whether this attempt was already shortened to a kink.
    kink_landing: bool,
    /// The largest ratio of a crossing's error to the tolerance in the
    /// step just accepted, before any correction (0 without crossings).
    kink_ratio: f64,
}

/// Hairer's stiffness detector: steps in a row with `h lambda > 3.25`
/// (`iasti`), and without (`nonsti`).
#[derive(Default)]
struct Stiffness {
    suspect: usize,
    clear: usize,
}

/// Hairer's `expo1 = 0.2 - beta * 0.75`.
const EXPO1: f64 = 0.2 - BETA * 0.75;

impl<'t, 'a, S: OdeSystem + ?Sized> Run<'t, 'a, S> {
    /// The stepper, its work vectors checked against what the budget leaves
    /// beside the run's output and then allocated.
    ///
    /// # Errors
    /// [`crate::ode::Error::MemoryBudget`] where they do not fit.
    pub(super) fn new(
        tr: &'t mut Track<'a, S>,
        hand_off_when_stiff: bool,
        to_tail: Option<LinearTest<'t, 'a, S>>,
    ) -> Result<Self> {
        tr.room_for(WORK_VECTORS)?;
        let (sys, opts) = (tr.sys, tr.opts);
        let mut run = Run {
            w: Work::new(sys.dim(), opts)?,
            tr,
            c: Control {
                h: 0.0,
                h_max: 0.0,
                facold_beta: 1e-4f64.powf(BETA),
                reject: false,
                kink_landing: false,
                kink_ratio: 0.0,
            },
            kinks: if opts.step.locate_kinks {
                sys.kinks()
            } else {
                Vec::new()
            },
            kink_jumps: if opts.step.locate_kinks {
                sys.kink_jumps()
                    .filter(|j| j.len() == sys.dim() && j.iter().all(|v| v.is_finite()))
            } else {
                None
            },
            kink_fix: None,
            crossed: Vec::new(),
            stiff_warned: false,
            stiff: Stiffness::default(),
            hand_off_when_stiff,
            stiff_now: false,
            to_tail,
            started: false,
            linear_from_step: 0,
        };
        run.kink_fix = run.kink_fix_bound();
        Ok(run)
    }

    /// `lambda` for [`Self::kink_fix`]: the system's Lipschitz bound where it
    /// gives kink jumps and corrections (asked once, with a zero scale,
    /// which adds nothing).
    fn kink_fix_bound(&mut self) -> Option<f64> {
        let &(c, v) = self.kinks.first()?;
        self.kink_jumps.as_ref()?;
        let lambda = self
            .tr
            .sys
            .lipschitz_bound()
            .filter(|l| l.is_finite() && *l > 0.0)?;
        let known = self
            .tr
            .sys
            .add_kink_column(self.tr.t, c, v, true, 0.0, &mut self.w.y1);
        known.then_some(lambda)
    }

    /// How much of a crossing's error is left after its correction in a
    /// step of `h`: `KINK_RESIDUAL h lambda` where corrections are made
    /// (below 1), all of it otherwise. The correction takes the leading
    /// term `e(theta) h^2 [J] x'`; what it misses is of order `h^3` and
    /// comes from the other components' coupling and the stages' offsets,
    /// which `h lambda` bounds relative to it.
    fn kink_residual(&self, h: f64) -> f64 {
        match self.kink_fix {
            Some(lambda) if KINK_RESIDUAL * h * lambda < 1.0 => KINK_RESIDUAL * h * lambda,
            _ => 1.0,
        }
    }

    /// The longest step whose crossings would stay within `KINK_SAFE` of
    /// the tolerance, where the step of `h` just taken had the largest
    /// (uncorrected) ratio `r`: the error grows as `h^2`, and as `h^3`
    /// while it is corrected.
    fn kink_step(&self, h: f64, r: f64) -> f64 {
        let plain = h * (KINK_SAFE / r).sqrt();
        match self.kink_fix {
            Some(lambda) => {
                let lambda = KINK_RESIDUAL * lambda;
                // (KINK_SAFE h^2 / (r lambda))^(1/3), without squaring
                // `h` (steps of 1e-160 arise on weights of 1e150).
                let corrected = h * (KINK_SAFE / (r * lambda * h)).cbrt();
                if corrected * lambda < 1.0 {
                    corrected
                } else {
                    plain.max(1.0 / lambda)
                }
            }
            None => plain,
        }
    }

    /// Removes the leading error of each crossing kept in the step of `h`
    /// just accepted, `e(theta) h^2 [J] x'` (`tableau::ramp_error`), from
    /// `y1`, and evaluates `f` there again for the last stage; nothing
    /// where the step is too long for the correction.
    fn correct_kinks(&mut self, h: f64, t_end: f64) {
        if self.crossed.is_empty() {
            return;
        }
        self.tr.stats.ncorrected += 1;
        let t = self.tr.t;
        for k in 0..self.crossed.len() {
            let (kink, th, slope) = self.crossed[k];
            let (c, v) = self.kinks[kink];
            let rising = slope > 0.0;
            let scale = -ramp_error(th) * (h * slope) * h;
            self.tr
                .sys
                .add_kink_column(t + th * h, c, v, rising, scale, &mut self.w.y1);
        }
        self.f(t_end, 6, true);
    }

    /// The step it would try next.
    pub(super) fn step(&self) -> f64 {
        self.c.h
    }

    fn f(&mut self, t: f64, stage: usize, from_y1: bool) {
        let x = if from_y1 { &self.w.y1 } else { &self.w.ysti };
        self.tr.sys.rhs(t, x, &mut self.w.k[stage]);
        self.tr.stats.nfev += 1;
    }

    /// The error norm of the step just computed (Hairer's RMS, or the
    /// largest scaled error), and whether
    /// every component of `y1` is finite (checked in the same pass: a
    /// separate search costs as much again on small systems).
    fn err_norm(&mut self, h: f64) -> (f64, bool) {
        let (err, finite) = self.err_norm_plain(h);
        if err.is_infinite() {
            return (self.err_norm_scaled(h), finite);
        }
        (err, finite)
    }

    /// [`Self::err_norm`] from the plain squares.
    #[inline(always)]
    fn err_norm_plain(&mut self, h: f64) -> (f64, bool) {
        let w = &mut self.w;
        let n = self.tr.n;
        let vecs = [&self.tr.y, &w.y1, &w.err_part, &w.k[6]].map(|v| &v[..n]);
        let (tol, sq) = (&w.tol, &mut w.sq);
        let rms = self.tr.opts.step.error_norm == ErrorNorm::Rms;
        // Squares a block at a time into a small buffer that stays in L1,
        // then sums the blocks in order: no vector-sized scratch to stream.
        wide(
            #[inline(always)]
            move || {
                let (mut sum, mut finite) = (0.0, true);
                for start in (0..n).step_by(ERR_BLOCK) {
                    let end = (start + ERR_BLOCK).min(n);
                    let (sq, v) = (&mut sq[..end - start], vecs.map(|v| &v[start..end]));
                    // `Tolerances::scale`, with the match taken outside the
                    // loop so that each case vectorises on its own.
                    finite &= match tol {
                        Tolerances::Scalar { atol, rtol } => {
                            err_block(h, sq, v, |_, size| atol + rtol * size)
                        }
                        Tolerances::PerComponent { atol, rtol } => {
                            let (sa, sr) = (&atol[start..end], &rtol[start..end]);
                            err_block(h, sq, v, |i, size| sa[i] + sr[i] * size)
                        }
                    };
                    if rms {
                        sum += lane_sum(sq);
                    } else {
                        sum = sq
                            .iter()
                            .fold(sum, |m, &v| if v > m || v.is_nan() { v } else { m });
                    }
                }
                let mean = if rms { sum / n as f64 } else { sum };
                (mean.sqrt(), finite)
            },
        )
    }

    /// [`Self::err_norm`] computed without squaring overflow, for when the
    /// plain sum of squares is infinite: states of 1e155 and more have
    /// scaled errors whose squares are not representable though the errors
    /// themselves are.
    #[cold]
    fn err_norm_scaled(&self, h: f64) -> f64 {
        let (w, y) = (&self.w, &self.tr.y);
        let r = |i: usize| {
            let e = h * (w.err_part[i] + E7 * w.k[6][i]);
            e / w.tol.scale(i, y[i].abs().max(w.y1[i].abs()))
        };
        error_norm(self.tr.opts.step.error_norm, self.tr.n, r)
    }

    /// Hairer's `hinit`: one extra evaluation (into stage 1's slot). Where
    /// a sum of squares overflows (states of 1e155 and more), the same norms
    /// are computed scaled (see [`rss`]); otherwise Hairer's expressions.
    fn hinit(&mut self, h_max: f64) -> f64 {
        let (mut dnf, mut dny) = (0.0, 0.0);
        for i in 0..self.tr.n {
            let sk = self.w.tol.scale(i, self.tr.y[i].abs());
            dnf += (self.w.k[0][i] / sk).powi(2);
            dny += (self.tr.y[i] / sk).powi(2);
        }
        let (w, y) = (&self.w, &self.tr.y);
        let scaled = |v: &[f64]| rss(self.tr.n, |i| v[i] / w.tol.scale(i, y[i].abs()));
        // `sqrt(dnf)`, without overflow.
        let norm_f = if dnf.is_finite() {
            dnf.sqrt()
        } else {
            scaled(&w.k[0])
        };
        let mut h = if dnf.is_finite() && dny.is_finite() {
            if dnf <= 1e-10 || dny <= 1e-10 {
                1e-6
            } else {
                (dny / dnf).sqrt() * 0.01
            }
        } else {
            let norm_y = if dny.is_finite() {
                dny.sqrt()
            } else {
                scaled(y)
            };
            if norm_f <= 1e-5 || norm_y <= 1e-5 {
                1e-6
            } else {
                norm_y / norm_f * 0.01
            }
        };
        h = h.min(h_max);
        for i in 0..self.tr.n {
            self.w.y1[i] = self.tr.y[i] + h * self.w.k[0][i];
        }
        self.f(self.tr.t + h, 1, true);
        let mut der2: f64 = 0.0;
        for i in 0..self.tr.n {
            let sk = self.w.tol.scale(i, self.tr.y[i].abs());
            der2 += ((self.w.k[1][i] - self.w.k[0][i]) / sk).powi(2);
        }
        let der2 = if der2.is_finite() {
            der2.sqrt() / h
        } else {
            let (w, y) = (&self.w, &self.tr.y);
            rss(self.tr.n, |i| {
                (w.k[1][i] - w.k[0][i]) / w.tol.scale(i, y[i].abs())
            }) / h
        };
        let der12 = der2.abs().max(norm_f);
        let h1 = if der12 <= 1e-15 || !der12.is_finite() {
            (h * 1e-3).max(1e-6)
        } else {
            (0.01 / der12).powf(0.2)
        };
        (100.0 * h).min(h1).min(h_max)
    }

    /// Computes stages 2..7 and `y1` for a step of size `h`; `t_end` is the
    /// time used for the stages at the step's end (just before a breakpoint).
    fn stages(&mut self, h: f64, t_end: f64) {
        let t = self.tr.t;
        let stage_t = |c: f64| (t + c * h).min(t_end);
        macro_rules! combo {
            ($dst:ident, $( $a:expr => $k:expr ),+) => {{
                let Work { k, $dst, .. } = &mut self.w;
                combine($dst, &self.tr.y, h, [$( ($a, &k[$k][..]) ),+]);
            }};
        }
        combo!(y1, A21 => 0);
        self.f(stage_t(C2), 1, true);
        combo!(y1, A31 => 0, A32 => 1);
        self.f(stage_t(C3), 2, true);
        combo!(y1, A41 => 0, A42 => 1, A43 => 2);
        self.f(stage_t(C4), 3, true);
        combo!(y1, A51 => 0, A52 => 1, A53 => 2, A54 => 3);
        self.f(stage_t(C5), 4, true);
        combo!(ysti, A61 => 0, A62 => 1, A63 => 2, A64 => 3, A65 => 4);
        self.f(t_end, 5, false);
        let Work {
            k, y1, err_part, ..
        } = &mut self.w;
        let ks = [&k[0], &k[2], &k[3], &k[4], &k[5]].map(|v| &v[..]);
        let y = &self.tr.y;
        wide(
            #[inline(always)]
            move || {
                let (a, e) = ([A71, A73, A74, A75, A76], [E1, E3, E4, E5, E6]);
                stage7_with_error([y1, err_part], y, h, ks, a, e)
            },
        );
        self.f(t_end, 6, true);
    }

    /// The kinks crossed in the step of `h` just computed, each located by
    /// Illinois regula falsi on the dense output and its error estimated
    /// with [`ramp_error_bound`]: the earliest crossing (as a fraction of
    /// the step) whose error exceeds the tolerance, and the largest ratio
    /// of error to tolerance among those that do not.
    fn crossings(&mut self, h: f64) -> (Option<f64>, f64) {
        let (mut land, mut worst): (Option<f64>, f64) = (None, 0.0);
        let residual = self.kink_residual(h);
        let mut crossed = std::mem::take(&mut self.crossed);
        crossed.clear();
        let (y, w) = (&self.tr.y, &self.w);
        for (kink, &(c, v)) in self.kinks.iter().enumerate() {
            let (g0, g1) = (y[c] - v, w.y1[c] - v);
            if g0 == 0.0 || g0.signum() == g1.signum() || g1 == 0.0 {
                continue;
            }
            let r = w.dense(y, c, h);
            let th = crossing(r, v, g0, g1);
            if th <= KINK_MIN_THETA || th >= 1.0 - KINK_MIN_THETA {
                continue;
            }
            let ratio = match self.kink_jumps.as_ref().map(|j| j[c]) {
                Some(jump) => {
                    let speed = w.k[0][c].abs().max(w.k[6][c].abs());
                    let scale = w.tol.scale(c, y[c].abs().max(w.y1[c].abs()));
                    ramp_error_bound(th) * jump * speed * h * h / scale
                }
                None => f64::INFINITY,
            };
            if ratio * residual > 1.0 {
                land = Some(land.map_or(th, |l| l.min(th)));
            } else {
                worst = worst.max(ratio);
                if residual < 1.0 {
                    crossed.push((kink, th, contd5_slope(r, th) / h));
                }
            }
        }
        self.crossed = crossed;
        (land, worst)
    }

    /// Hairer's controller on the error `err` of a step of `self.c.h`:
    /// `Some((next step, ln err))` when the step is accepted; `None` with
    /// `self.c.h` set for the retry when it is rejected (or its stages were not
    /// finite: then shrunk hard).
    fn control(&mut self, err: f64) -> Option<(f64, f64)> {
        let c = &mut self.c;
        if !err.is_finite() {
            c.h *= FAC1;
            c.reject = true;
            self.tr.stats.nreject += 1;
            return None;
        }
        // Hairer's err**expo1 and (next step's) max(err, 1e-4)**beta from
        // one logarithm and two exponentials, cheaper than two pow calls.
        let ln_err = err.ln();
        let fac11 = (EXPO1 * ln_err).exp();
        if err > 1.0 {
            c.h /= (1.0 / FAC1).min(fac11 / SAFE);
            c.reject = true;
            if self.tr.stats.naccept >= 1 {
                self.tr.stats.nreject += 1;
            }
            return None;
        }
        let fac = (fac11 / c.facold_beta / SAFE).clamp(1.0 / FAC2, 1.0 / FAC1);
        Some((c.h / fac, ln_err))
    }

    /// The crossings of the step of `h` just computed (when kinks are
    /// located, and the step was not already shortened to one): where the
    /// first whose error would exceed the tolerance lies, if any; the
    /// largest error ratio of the others in `self.c.kink_ratio`, and they in
    /// `self.crossed`. Where they will be corrected, the embedded
    /// estimate's response to them is taken out of it: their error is
    /// judged by its own model, and the estimate is left to judge the rest.
    fn locate_crossings(&mut self, h: f64) -> Option<f64> {
        self.c.kink_ratio = 0.0;
        self.crossed.clear();
        if self.kinks.is_empty() || self.c.kink_landing {
            return None;
        }
        let (land, worst) = self.crossings(h);
        self.c.kink_ratio = worst;
        let t = self.tr.t;
        for &(kink, th, slope) in &self.crossed {
            let (c, v) = self.kinks[kink];
            let scale = -embedded_ramp_response(th) * h * slope;
            let err_part = &mut self.w.err_part;
            self.tr
                .sys
                .add_kink_column(t + th * h, c, v, slope > 0.0, scale, err_part);
        }
        land
    }

    /// Shortens a good step to `land` (a fraction of it), the first kink it
    /// crosses whose error would exceed the tolerance; `true` when it did,
    /// and the shortened step is to be taken.
    fn land_on_kink(&mut self, land: Option<f64>) -> bool {
        if let Some(th) = land {
            self.c.h *= th;
            self.c.kink_landing = true;
            self.tr.stats.nkinks += 1;
            return true;
        }
        self.c.kink_landing = false;
        false
    }

    /// Hairer's stiffness test, every `stiffness_every` accepted steps and
    /// then at every step while it suspects stiffness: stiff after 15
    /// steps with `h lambda > 3.25`, cleared after 6 without. A part that
    /// hands off when stiff tests at every step: two norms a step cost far
    /// less than the up to `stiffness_every` steps held at the stability
    /// limit before a sparser test would notice.
    fn test_stiffness(&mut self, h: f64) {
        let every = if self.hand_off_when_stiff {
            1
        } else {
            self.tr.opts.monitor.stiffness_every
        };
        if !(self.tr.stats.naccept.is_multiple_of(every) || self.stiff.suspect > 0) {
            return;
        }
        if self.stiffness_ratio(h) > 3.25 {
            self.stiff.clear = 0;
            self.stiff.suspect += 1;
            if self.stiff.suspect == 15 {
                self.tr.stats.nstiff += 1;
                if self.hand_off_when_stiff && self.still_moving() {
                    self.stiff_now = true;
                } else if !self.stiff_warned && self.still_moving() {
                    self.stiff_warned = true;
                    let instead = if self.tr.sys.real_spectrum() {
                        format!("method = \"rkc\" (a stabilised explicit method, which method = \"auto\" switches to at rtol >= {RKC_RTOL:e}) steps past that limit")
                    } else {
                        "method = \"rodas\" (an implicit method) steps past that limit".into()
                    };
                    self.tr.warn(format!(
                        "the problem is stiff from t = {}: steps are held at the stability limit of this explicit method (h*lambda > 3.25 for 15 steps) while the state still moves; the run costs about 3.3/lambda_max per step whatever the tolerance; {instead}, and a shorter span, or steady_tol to stop once it settles, ends it sooner",
                        self.tr.t
                    ));
                }
                self.stiff.suspect = 0;
            }
        } else {
            self.stiff.clear += 1;
            if self.stiff.clear == 6 {
                self.stiff.suspect = 0;
            }
        }
    }

    /// `h lambda` estimated from the last two stages (Hairer's
    /// `||k7 - k6|| / ||y1 - ysti||`), scaled where the squares overflow.
    fn stiffness_ratio(&self, h: f64) -> f64 {
        let (n, w) = (self.tr.n, &self.w);
        let (mut num, mut den) = (0.0, 0.0);
        for i in 0..n {
            num += (w.k[6][i] - w.k[5][i]).powi(2);
            den += (w.y1[i] - w.ysti[i]).powi(2);
        }
        if !(num.is_finite() && den.is_finite()) {
            let num = rss(n, |i| w.k[6][i] - w.k[5][i]);
            let den = rss(n, |i| w.y1[i] - w.ysti[i]);
            if den > 0.0 {
                h * (num / den)
            } else {
                0.0
            }
        } else if den > 0.0 {
            h * (num / den).sqrt()
        } else {
            0.0
        }
    }

    /// Takes the accepted step of `plan`: output, the new state, a fresh
    /// first stage after a breakpoint, the monitors; a stop when the run
    /// ends here (finished, steady, out of memory, an invariant broken).
    fn take_step(&mut self, plan: &Plan) -> Option<StopReason> {
        let h = plan.h;
        let w = &self.w;
        let t_new = plan.t_new(self.tr.t);
        if let Some(stop) = self.tr.record(t_new, h, &w.y1, |y, i| w.dense(y, i, h)) {
            return Some(stop);
        }
        // y1 is rewritten by the next step before it is read again.
        self.tr.advance(plan, &mut self.w.y1);
        self.w.k.swap(0, 6);
        if plan.is_break {
            // Right-hand side changes here: fresh first stage.
            self.tr.sys.rhs(self.tr.t, &self.tr.y, &mut self.w.k[0]);
            self.tr.stats.nfev += 1;
        }
        self.tr.after_step(h, plan.ends_span(), &self.w.k[0])
    }

    /// Whether the accepted step still moved the state by more
    /// than the error tolerance: a stiffness warning on a solution that has
    /// settled would only be noise.
    fn still_moving(&self) -> bool {
        let w = &self.w;
        (0..self.tr.n).any(|i| {
            let moved = (w.y1[i] - self.tr.y[i]).abs();
            moved > w.tol.scale(i, self.tr.y[i].abs().max(w.y1[i].abs()))
        })
    }
}

impl<'a, S: OdeSystem + ?Sized> Stepper<'a, S> for Run<'_, 'a, S> {
    fn track(&mut self) -> &mut Track<'a, S> {
        self.tr
    }

    /// The first stage, the steady-state test and the initial step
    /// (`hinit`); a stop if the right-hand side is not finite where the
    /// stepper starts. A later turn (after the linear tail handed back)
    /// takes a fresh first stage and goes on with the step it had.
    fn start(&mut self) -> std::result::Result<f64, StopReason> {
        self.tr.start_slope(&mut self.w.k[0])?;
        if std::mem::replace(&mut self.started, true) {
            self.linear_from_step = self.tr.stats.nstep + 1;
            return Ok(self.c.h);
        }
        let h_max = self.tr.h_max();
        self.c.h_max = h_max;
        self.c.h = match self.tr.first_step() {
            Some(h) => h,
            None => self.hinit(h_max),
        };
        Ok(self.c.h)
    }

    fn before(&mut self, _h: f64) -> std::result::Result<f64, Ended> {
        Ok(self.c.h)
    }

    fn plan(&mut self, h: f64) -> Plan {
        let plan = self.tr.plan(h, STRETCH);
        self.c.h = plan.h;
        plan
    }

    /// The stages, the error norm and Hairer's controller, then (in
    /// Hairer's order) the kink landing, the finiteness of `y1`, the
    /// controller's memory and the stiffness test.
    fn attempt(&mut self, plan: &Plan) -> Attempt {
        self.stages(plan.h, plan.t_end);
        let land = self.locate_crossings(plan.h);
        let (err, y1_finite) = self.err_norm(plan.h);
        let Some((h_new, ln_err)) = self.control(err) else {
            return Attempt::Retry(self.c.h);
        };
        if self.land_on_kink(land) {
            return Attempt::Retry(self.c.h);
        }
        if !y1_finite {
            let index = self.w.y1.iter().position(|v| !v.is_finite());
            return Attempt::Stop(StopReason::NonFinite {
                t: self.tr.t + plan.h,
                index: index.unwrap_or(0),
            });
        }
        self.correct_kinks(plan.h, plan.t_end);
        self.c.facold_beta = (BETA * ln_err.max(1e-4f64.ln())).exp();
        self.tr.stats.naccept += 1;
        self.test_stiffness(plan.h);
        let next = if self.c.reject {
            h_new.min(self.c.h_max).min(plan.h)
        } else {
            h_new.min(self.c.h_max)
        };
        // Keep the next step's crossings within the tolerance instead of
        // landing on them.
        let next = match self.c.kink_ratio {
            r if r > 0.0 => next.min(self.kink_step(plan.h, r)),
            _ => next,
        };
        self.c.reject = false;
        self.c.h = next;
        Attempt::Accept(next)
    }

    fn accept(&mut self, plan: &Plan) -> Option<StopReason> {
        self.take_step(plan)
    }

    /// Where the stiffness test fired on a stepper that hands off when
    /// stiff; otherwise where its [`LinearTest`] holds.
    fn hands_off(&mut self) -> Option<Observed> {
        if self.stiff_now {
            return Some(Observed::Stiff);
        }
        let linear = self.tr.stats.nstep >= self.linear_from_step
            && self.to_tail.is_some_and(|proven| proven(self.tr));
        linear.then_some(Observed::Linear)
    }
}

/// Where the dense output `r` of a step crosses `v`, as a fraction of the
/// step, by Illinois regula falsi from the ends' offsets `g0` and `g1`
/// (of opposite signs); the end of the last bracket on the far side of
/// the crossing, so that a step shortened to it starts the next one past it.
fn crossing(r: [f64; 5], v: f64, g0: f64, g1: f64) -> f64 {
    let g = |th: f64| contd5(r, th) - v;
    let (mut a, mut b, mut ga, mut gb) = (0.0, 1.0, g0, g1);
    let mut side = 0;
    for _ in 0..60 {
        let m = (a * gb - b * ga) / (gb - ga);
        let gm = g(m);
        if gm == 0.0 || (b - a) < 1e-13 {
            return m;
        }
        if gm.signum() == ga.signum() {
            a = m;
            ga = gm;
            if side == -1 {
                gb *= 0.5;
            }
            side = -1;
        } else {
            b = m;
            gb = gm;
            if side == 1 {
                ga *= 0.5;
            }
            side = 1;
        }
    }
    b
}

/// One block of the error norm: `sq_i = (err_i / sk_i)^2` with
/// `err_i = h (err_part_i + E7 k7_i)` and `sk_i = scale(i, max(|y_i|,
/// |y1_i|))`, and whether every `y1_i` is finite. (`sq` is a `&mut` argument
/// so that the vector loop needs no run-time overlap checks.)
#[inline(always)]
fn err_block(
    h: f64,
    sq: &mut [f64],
    [y, y1, err_part, k7]: [&[f64]; 4],
    scale: impl Fn(usize, f64) -> f64,
) -> bool {
    let n = sq.len();
    let (y, y1, err_part, k7) = (&y[..n], &y1[..n], &err_part[..n], &k7[..n]);
    let mut finite = true;
    for i in 0..n {
        let e = h * (err_part[i] + E7 * k7[i]);
        let r = e / scale(i, y[i].abs().max(y1[i].abs()));
        sq[i] = r * r;
        finite &= y1[i].is_finite();
    }
    finite
}

/// Stage 7 and the error estimate's first five terms in one pass over the
/// stages they share: `y1 = y + h * sum_s a_s k_s` as in [`combine_loop`], and
/// `err_part = sum_s e_s k_s` summed left to right from the first term, as
/// the whole estimate `e_1 k_1 + ... + e_7 k_7` was. (Its own function, run
/// through `wide`, for the reason given at [`combine_loop`].)
#[inline(always)]
fn stage7_with_error(
    [y1, err_part]: [&mut [f64]; 2],
    y: &[f64],
    h: f64,
    k: [&[f64]; 5],
    a: [f64; 5],
    e: [f64; 5],
) {
    let n = y1.len();
    let (y, err_part) = (&y[..n], &mut err_part[..n]);
    let k = k.map(|v| &v[..n]);
    for i in 0..n {
        let mut acc = 0.0;
        for s in 0..5 {
            acc += a[s] * k[s][i];
        }
        y1[i] = y[i] + h * acc;
        let mut part = e[0] * k[0][i];
        for s in 1..5 {
            part += e[s] * k[s][i];
        }
        err_part[i] = part;
    }
}

/// `dst = y + h * (a_1 k_1 + ... + a_S k_S)`, summed left to right as in
/// Hairer's code.
#[inline(always)]
fn combine<const S: usize>(dst: &mut [f64], y: &[f64], h: f64, terms: [(f64, &[f64]); S]) {
    wide(
        #[inline(always)]
        move || combine_loop(dst, y, h, terms),
    )
}

/// The loop of [`combine`], a function of its own because only a `&mut`
/// argument tells the compiler that `dst` overlaps nothing else (without it,
/// the vector loop checks for overlap at run time); the slices are cut to one
/// length first so the loop runs without bounds checks.
#[inline(always)]
fn combine_loop<const S: usize>(dst: &mut [f64], y: &[f64], h: f64, terms: [(f64, &[f64]); S]) {
    let n = dst.len();
    let y = &y[..n];
    let a: [f64; S] = terms.map(|t| t.0);
    let k: [&[f64]; S] = terms.map(|t| &t.1[..n]);
    for i in 0..n {
        let mut acc = 0.0;
        for s in 0..S {
            acc += a[s] * k[s][i];
        }
        dst[i] = y[i] + h * acc;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::graph::Graph;
    use crate::model::SingleIntegrator;
    use crate::ode::linalg::simd::{is_wider, narrow};
    use crate::ode::{solve, Output, StepControl};
    use crate::rng::Draw;
    use crate::saturation::Saturation;

    /// Agents on `g` with s = 1, from a seeded uniform state on `[-r, r]`.
    fn saturated(g: Graph, r: f64, seed: u64) -> (SingleIntegrator, Vec<f64>) {
        let n = g.n();
        let m = SingleIntegrator::fixed(g, Saturation::symmetric(1.0).expect("valid"))
            .expect("valid model");
        let mut d = Draw::new(seed);
        (m, (0..n).map(|_| d.uniform_in(-r, r)).collect())
    }

    #[test]
    fn wide_and_baseline_vector_code_give_the_same_bits() {
        // 61 agents: the vector loops run their main part and a remainder.
        let (m, x0) = saturated(
            Graph::erdos_renyi(61, 0.1, 4).expect("valid graph"),
            5.0,
            11,
        );
        let opts = Options {
            output: Output {
                dense_output: true,
                ..Output::default()
            },
            step: StepControl {
                locate_kinks: true,
                ..StepControl::default()
            },
            ..Options::default()
        };
        let wide = solve(&m, (0.0, 20.0), &x0, &opts).expect("valid run");
        let base = narrow(|| solve(&m, (0.0, 20.0), &x0, &opts).expect("valid run"));
        eprintln!("wider vector instructions in use: {}", is_wider());
        assert!(wide.stats.nkinks > 0, "{:?}", wide.stats);
        assert_eq!(wide, base);
    }

    #[test]
    fn tolerance_vectors_equal_to_the_scalars_give_the_same_run() {
        // Scalars and vectors take different paths through the error norm
        // (no tolerance vectors are read in the scalar case); 300 agents
        // make it run over two blocks.
        let n = 300;
        let (m, x0) = saturated(Graph::random_regular(4, n, 2).expect("valid graph"), 3.0, 5);
        let scalar = Options {
            rtol: 1e-7,
            atol: 1e-10,
            ..Options::default()
        };
        let vectors = Options {
            rtol_vec: Some(vec![1e-7; n]),
            atol_vec: Some(vec![1e-10; n]),
            ..scalar.clone()
        };
        let a = solve(&m, (0.0, 5.0), &x0, &scalar).expect("valid run");
        let b = solve(&m, (0.0, 5.0), &x0, &vectors).expect("valid run");
        assert_eq!(a, b);
        // A vector that loosens every component but the first changes the run.
        let mut loose = vec![1e-3; n];
        loose[0] = 1e-7;
        let c = solve(
            &m,
            (0.0, 5.0),
            &x0,
            &Options {
                rtol_vec: Some(loose),
                ..vectors
            },
        )
        .expect("valid run");
        assert!(
            c.stats.nfev < a.stats.nfev,
            "{:?} vs {:?}",
            c.stats,
            a.stats
        );
    }
}
