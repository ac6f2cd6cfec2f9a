//! The Runge–Kutta–Chebyshev integrator against closed forms, its stability
//! polynomial, and the Dormand–Prince integrator at tight tolerances.

use satcons_core::graph::Graph;
use satcons_core::model::SingleIntegrator;
use satcons_core::ode::rkc::{MAX_STAGES, RKC_DAMPING};
use satcons_core::ode::{
    solve, solve_rkc, Error, Limits, OdeSystem, Options, Output, StopReason, EVALUATIONS_PER_STEP,
};
use satcons_core::problems::uniform_state;
use satcons_core::saturation::Saturation;

use crate::problems::{check_partial, fixed, max_diff, tol};

/// `x' = lambda x`, declaring the spectral radius `rho` (which need not be
/// `|lambda|`: it only sets the stage count).
struct Linear {
    lambda: f64,
    rho: f64,
}

impl OdeSystem for Linear {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
        dx[0] = self.lambda * x[0];
    }
    fn spectral_radius(&self, _t: f64) -> Option<f64> {
        Some(self.rho)
    }
}

/// `x' = cos(t) x`, `x = exp(sin t)`, with a (loose) declared spectral
/// radius that makes every step use many stages.
struct Growth;

impl OdeSystem for Growth {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&self, t: f64, x: &[f64], dx: &mut [f64]) {
        dx[0] = t.cos() * x[0];
    }
    fn spectral_radius(&self, _t: f64) -> Option<f64> {
        Some(1e4)
    }
}

#[test]
fn fixed_steps_converge_with_order_two() {
    let exact = 2f64.sin().exp();
    let err = |h: f64| {
        let sol = solve_rkc(&Growth, (0.0, 2.0), &[1.0], &fixed(h, 2.0)).unwrap();
        assert_eq!(sol.t, [2.0]);
        (sol.last()[0] - exact).abs()
    };
    let e: Vec<f64> = [0.1, 0.05, 0.025, 0.0125].map(err).to_vec();
    for w in e.windows(2) {
        let order = (w[0] / w[1]).log2();
        assert!((order - 2.0).abs() < 0.25, "errors {e:?}");
    }
}

#[test]
fn adaptive_errors_follow_the_tolerance() {
    let exact = 2f64.sin().exp();
    let run = |rtol: f64| {
        let sol = solve_rkc(&Growth, (0.0, 2.0), &[1.0], &tol(rtol, rtol)).unwrap();
        ((sol.last()[0] - exact).abs(), sol.stats)
    };
    // The local error per step is held to the tolerance, so with steps of
    // h ~ tol^(1/3) the global error goes as tol^(2/3): 10^(8/3) = 464 here.
    let (e4, n4) = run(1e-4);
    let (e8, n8) = run(1e-8);
    assert!(e4 < 1e-2 && e8 < 1e-5, "{e4} {e8}");
    assert!((200.0..1000.0).contains(&(e4 / e8)), "{e4} {e8}");
    // ... with steps growing as tol^(-1/3): 21.5 here.
    let ratio = n8.naccept as f64 / n4.naccept as f64;
    assert!((10.0..45.0).contains(&ratio), "{n4:?} {n8:?}");
}

/// `T_s` and its first two derivatives at `x >= 1` (from `x = cosh(theta)`).
fn chebyshev(s: usize, x: f64) -> (f64, f64, f64) {
    let sf = s as f64;
    if x == 1.0 {
        return (1.0, sf * sf, sf * sf * (sf * sf - 1.0) / 3.0);
    }
    let th = x.acosh();
    let t = (sf * th).cosh();
    let u = (sf * th).sinh() / th.sinh();
    (t, sf * u, sf * (sf * t - x * u) / (x * x - 1.0))
}

/// The paper's `s`-stage stability polynomial `R(z) = a + b T_s(w0 + w1 z)`,
/// for `w0 + w1 z <= -1`, and the left end of its stability interval.
struct Polynomial {
    s: usize,
    w0: f64,
    w1: f64,
    a: f64,
    b: f64,
}

impl Polynomial {
    fn new(s: usize) -> Self {
        let w0 = 1.0 + RKC_DAMPING / (s * s) as f64;
        let (t, dt, ddt) = chebyshev(s, w0);
        let b = ddt / (dt * dt);
        Polynomial {
            s,
            w0,
            w1: dt / ddt,
            a: 1.0 - b * t,
            b,
        }
    }

    /// `R(z)` for `w0 + w1 z <= 1`.
    fn at(&self, z: f64) -> f64 {
        let x = -(self.w0 + self.w1 * z);
        let t = if x <= 1.0 {
            (self.s as f64 * (-x).acos()).cos()
        } else {
            let sign = if self.s.is_multiple_of(2) { 1.0 } else { -1.0 };
            sign * chebyshev(self.s, x).0
        };
        self.a + self.b * t
    }

    /// The most negative `z` with `|R| <= 1` on `[z, 0]`: where `R = 1`
    /// (even `s`) or `R = -1` (odd `s`) beyond `w = -1`.
    fn edge(&self) -> f64 {
        let target = if self.s.is_multiple_of(2) {
            (1.0 - self.a) / self.b
        } else {
            (1.0 + self.a) / self.b
        };
        let x = (target.acosh() / self.s as f64).cosh();
        -(self.w0 + x) / self.w1
    }
}

#[test]
fn the_stability_interval_ends_where_the_polynomial_says() {
    for s in [3, 4, 10, 51, 250] {
        let p = Polynomial::new(s);
        let beta = (1.0 + p.w0) / p.w1;
        // The damped interval, (2/3)(s^2 - 1)(1 - 2 eps / 15) = 0.653 s^2
        // for large s.
        let ratio = beta / (s * s) as f64;
        let approx = 2.0 / 3.0 * (1.0 - 1.0 / (s * s) as f64) * (1.0 - 2.0 * RKC_DAMPING / 15.0);
        assert!(
            (ratio / approx - 1.0).abs() < 0.01,
            "s = {s}: {ratio} {approx}"
        );
        let edge = p.edge();
        assert!(edge <= -beta, "s = {s}");
        // A declared radius whose stage rule gives exactly s stages at h = 1.
        let rho = ((s as f64 - 0.5).powi(2) - 1.0) / 1.54;
        for (scale, stable) in [(0.99, true), (1.01, false)] {
            let z = scale * edge;
            let r = p.at(z);
            assert_eq!(r.abs() <= 1.0, stable, "s = {s}: R = {r}");
            // Enough steps to see a growth, few enough to keep it finite.
            let steps = (100.0f64).min((100.0 / r.abs().ln()).ceil()).max(3.0) as usize;
            let sys = Linear { lambda: z, rho };
            let t1 = steps as f64;
            let sol = solve_rkc(&sys, (0.0, t1), &[1.0], &fixed(1.0, t1)).unwrap();
            assert_eq!(
                sol.stats.naccept, steps,
                "s = {s}, {scale}: {:?}",
                sol.stats
            );
            let y = sol.last()[0];
            assert_eq!(y.abs() <= 1.0, stable, "s = {s}, z = {z}: y = {y}");
            // The step is that polynomial: y_N = R(z)^N.
            let want = steps as f64 * r.abs().ln();
            assert!(
                (y.abs().ln() - want).abs() < 1e-6 * want.abs().max(1.0),
                "s = {s}"
            );
        }
    }
}

/// A saturated 30 x 30 grid from a spread-out state: a run of many steps.
fn long_case() -> (SingleIntegrator, Vec<f64>) {
    let g = Graph::grid(&[30, 30]).unwrap();
    let n = g.n();
    let m = SingleIntegrator::fixed(g, Saturation::symmetric(1.0).unwrap()).unwrap();
    (m, uniform_state(n, -5.0, 5.0, 0.3, 0))
}

#[test]
fn bad_arguments_give_the_errors_of_dopri5() {
    let (m, x0) = long_case();
    let o = Options::default();
    let cases: [(&[f64], (f64, f64), Options); 4] = [
        (&x0[..3], (0.0, 1.0), o.clone()),
        (&x0, (1.0, 1.0), o.clone()),
        (&x0, (0.0, f64::INFINITY), o.clone()),
        (&x0, (0.0, 1.0), tol(-1.0, 1e-9)),
    ];
    for (x, span, opts) in cases {
        let a = solve(&m, span, x, &opts).unwrap_err();
        let b = solve_rkc(&m, span, x, &opts).unwrap_err();
        assert_eq!(a, b);
    }
    let tiny = Options {
        limits: Limits {
            memory_budget: Some(100),
            ..Limits::default()
        },
        ..o
    };
    // The work vectors differ (so do the bytes named), the error does not.
    for e in [
        solve(&m, (0.0, 1.0), &x0, &tiny).unwrap_err(),
        solve_rkc(&m, (0.0, 1.0), &x0, &tiny).unwrap_err(),
    ] {
        assert!(
            matches!(e, Error::MemoryBudget { budget: 100, .. }),
            "{e:?}"
        );
    }
}

/// The heat equation `u_t = u_xx` on `(0, 1)`, `u = 0` at both ends, by
/// central differences on `n` interior points; no spectral radius declared
/// (the integrator estimates it, about `4 / dx^2`).
struct Heat {
    n: usize,
}

impl Heat {
    fn dx(&self) -> f64 {
        1.0 / (self.n + 1) as f64
    }
    /// Mode `k` at the grid points.
    fn mode(&self, k: f64) -> Vec<f64> {
        let dx = self.dx();
        (1..=self.n)
            .map(|i| (k * std::f64::consts::PI * i as f64 * dx).sin())
            .collect()
    }
    /// The decay rate of mode `k`: `4 / dx^2 sin^2(k pi dx / 2)` for the
    /// discretisation, `k^2 pi^2` for the equation.
    fn rate(&self, k: f64) -> f64 {
        let dx = self.dx();
        4.0 / (dx * dx) * (k * std::f64::consts::PI * dx / 2.0).sin().powi(2)
    }
}

impl OdeSystem for Heat {
    fn dim(&self) -> usize {
        self.n
    }
    fn rhs(&self, _t: f64, u: &[f64], du: &mut [f64]) {
        let c = 1.0 / (self.dx() * self.dx());
        for i in 0..self.n {
            let left = if i > 0 { u[i - 1] } else { 0.0 };
            let right = if i + 1 < self.n { u[i + 1] } else { 0.0 };
            du[i] = c * (left - 2.0 * u[i] + right);
        }
    }
}

#[test]
fn the_heat_equation_matches_its_closed_form() {
    let heat = Heat { n: 199 };
    let (m1, m3) = (heat.mode(1.0), heat.mode(3.0));
    let u0: Vec<f64> = m1.iter().zip(&m3).map(|(a, b)| a + 0.5 * b).collect();
    let exact = |t: f64, r1: f64, r3: f64| -> Vec<f64> {
        let (e1, e3) = ((-r1 * t).exp(), (-r3 * t).exp());
        m1.iter()
            .zip(&m3)
            .map(|(a, b)| e1 * a + 0.5 * e3 * b)
            .collect()
    };
    let (t1, times) = (0.2, vec![0.01, 0.05, 0.2]);
    let opts = Options {
        output: Output {
            t_eval: Some(times.clone()),
            dense_output: true,
        },
        ..tol(1e-6, 1e-9)
    };
    let sol = solve_rkc(&heat, (0.0, t1), &u0, &opts).unwrap();
    assert!(sol.success(), "{:?}", sol.status);
    let pi2 = std::f64::consts::PI.powi(2);
    for (k, &t) in times.iter().enumerate() {
        // The semi-discrete system's solution, to the tolerance ...
        let err = max_diff(sol.state(k), &exact(t, heat.rate(1.0), heat.rate(3.0)));
        assert!(err < 2e-5, "t = {t}: {err}");
        // ... and the equation's, to the discretisation's O(dx^2) too.
        let err = max_diff(sol.state(k), &exact(t, pi2, 9.0 * pi2));
        assert!(err < 1e-4, "t = {t}: {err}");
    }
    let mid = sol.interpolate(0.123).unwrap();
    let err = max_diff(&mid, &exact(0.123, heat.rate(1.0), heat.rate(3.0)));
    assert!(err < 5e-5, "{err}");
    // Stability costs an explicit method 3.3 / lambda_max a step, about
    // 6 * 0.2 * 1.6e5 / 3.3 = 58000 evaluations for Dormand–Prince.
    assert!(sol.stats.nfev < 6000, "{:?}", sol.stats);
}

#[test]
fn a_double_integrator_stays_stable_off_the_real_axis_and_is_warned_about() {
    // Complex eigenvalues: outside what the method is for. The run stays
    // stable and near the reference (within 5e-6, far looser than its
    // tolerance asks), and says that the method does not suit it.
    use satcons_core::model::DoubleIntegrator;
    let g = Graph::grid(&[4, 3]).unwrap();
    let n = g.n();
    let m = DoubleIntegrator::new(g, Saturation::symmetric(1.0).unwrap()).unwrap();
    let mut x0 = uniform_state(n, -2.0, 2.0, 0.0, 3);
    x0.extend(uniform_state(n, -2.0, 2.0, 0.5, 4));
    let span = (0.0, 30.0);
    let reference = solve(&m, span, &x0, &tol(1e-12, 1e-14)).unwrap();
    let sol = solve_rkc(&m, span, &x0, &tol(1e-8, 1e-10)).unwrap();
    assert!(sol.success(), "{:?}", sol.status);
    let err = max_diff(&sol.x_final, &reference.x_final);
    assert!(err < 5e-6, "{err} {:?}", sol.stats);
    assert!(
        sol.warnings.iter().any(|w| w.contains("real spectrum")),
        "{:?}",
        sol.warnings
    );
    let single = SingleIntegrator::fixed(
        Graph::ring(8, 1).unwrap(),
        Saturation::symmetric(1.0).unwrap(),
    )
    .unwrap();
    let x = uniform_state(8, -2.0, 2.0, 0.0, 5);
    let sol = solve_rkc(&single, (0.0, 1.0), &x, &tol(1e-6, 1e-9)).unwrap();
    assert!(sol.warnings.is_empty(), "{:?}", sol.warnings);
}

#[test]
fn max_steps_bounds_the_work_of_a_very_stiff_problem() {
    // Weights of 1e9 on a ring of 20: the spectral radius is 4e9, so even
    // steps of MAX_STAGES stages cover about 1e-5 of the span (0, 10), and
    // the step count alone would allow some 2.5e8 evaluations. The run stops
    // once it has spent the work of max_steps steps, and says what to use.
    let n = 20;
    let edges: Vec<(usize, usize, f64)> = (0..n).map(|i| (i, (i + 1) % n, 1e9)).collect();
    let g = Graph::from_edges(n, &edges, false).unwrap();
    let m = SingleIntegrator::fixed(g, Saturation::symmetric(1.0).unwrap()).unwrap();
    let x0 = uniform_state(n, -3.0, 3.0, 0.3, 1);
    let opts = Options {
        limits: Limits {
            max_steps: 2000,
            ..Limits::default()
        },
        ..Options::default()
    };
    let sol = solve_rkc(&m, (0.0, 10.0), &x0, &opts).unwrap();
    let StopReason::MaxWork { evaluations, .. } = sol.status else {
        panic!("{:?}", sol.status);
    };
    assert!(
        evaluations < 2000 * EVALUATIONS_PER_STEP + 2 * MAX_STAGES,
        "{evaluations}"
    );
    assert!(
        sol.status.message().contains("rodas"),
        "{}",
        sol.status.message()
    );
    check_partial(&sol, 10.0);
}
