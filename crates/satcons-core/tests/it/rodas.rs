//! The Rosenbrock integrator (RODAS) against closed forms, a classic stiff
//! problem, and the Dormand–Prince integrator at tight tolerances.

use nalgebra::{DMatrix, DVector};
use nalgebra_sparse::{CooMatrix, CscMatrix};
use satcons_core::graph::Graph;
use satcons_core::interrupt::with_check;
use satcons_core::model::{DoubleIntegrator, SingleIntegrator};
use satcons_core::ode::{solve, solve_rodas, Error, Method, OdeSystem, Options};
use satcons_core::problems::{self, uniform_state};
use satcons_core::saturation::Saturation;

use crate::problems::{at_times, fixed, max_diff, tol};

fn csc(m: &DMatrix<f64>) -> CscMatrix<f64> {
    let mut coo = CooMatrix::new(m.nrows(), m.ncols());
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            if m[(i, j)] != 0.0 {
                coo.push(i, j, m[(i, j)]);
            }
        }
    }
    CscMatrix::from(&coo)
}

/// `x' = M x` for a small dense `M`.
struct Linear(DMatrix<f64>);

impl OdeSystem for Linear {
    fn dim(&self) -> usize {
        self.0.nrows()
    }
    fn rhs(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
        let y = &self.0 * DVector::from_column_slice(x);
        dx.copy_from_slice(y.as_slice());
    }
    fn jacobian(&self, _t: f64, _x: &[f64]) -> Option<CscMatrix<f64>> {
        Some(csc(&self.0))
    }
}

/// A stiff, non-normal `M` with a complex pair: eigenvalues near `-1000`,
/// `-1 +- 2i` and `-0.1`.
fn stiff_matrix() -> DMatrix<f64> {
    DMatrix::from_row_slice(
        4,
        4,
        &[
            -1000.0, 3.0, 0.0, 1.0, //
            0.0, -1.0, 2.0, 0.5, //
            0.0, -2.0, -1.0, 0.0, //
            0.0, 0.0, 0.0, -0.1,
        ],
    )
}

/// `x' = cos(t) x`, `x = exp(sin t)`: depends on `t`, so the stages' `f_t`
/// terms count.
struct Growth;

impl OdeSystem for Growth {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&self, t: f64, x: &[f64], dx: &mut [f64]) {
        dx[0] = t.cos() * x[0];
    }
    fn jacobian(&self, t: f64, _x: &[f64]) -> Option<CscMatrix<f64>> {
        Some(csc(&DMatrix::from_element(1, 1, t.cos())))
    }
}

/// The observed orders `log2(e(h) / e(h/2))` of the errors `err(h)`.
fn orders(err: impl Fn(f64) -> f64, hs: &[f64]) -> Vec<f64> {
    let e: Vec<f64> = hs.iter().map(|&h| err(h)).collect();
    eprintln!("errors {e:?}");
    e.windows(2).map(|w| (w[0] / w[1]).log2()).collect()
}

#[test]
fn fixed_steps_converge_with_order_four_against_expm() {
    let m = stiff_matrix();
    let x0 = [1.0, -1.0, 0.5, 2.0];
    let t1 = 2.0;
    let exact = (&m * t1).exp() * DVector::from_column_slice(&x0);
    let sys = Linear(m);
    let err = |h: f64| {
        let sol = solve_rodas(&sys, (0.0, t1), &x0, &fixed(h, t1)).unwrap();
        assert_eq!(sol.t, [t1]);
        max_diff(sol.last(), exact.as_slice())
    };
    let p = orders(err, &[0.2, 0.1, 0.05, 0.025]);
    for o in &p {
        assert!((3.6..4.6).contains(o), "orders {p:?}");
    }
    // The stiff mode is damped at every step size (L-stability): one step
    // of h = 1 with h * 1000 far outside any explicit stability region.
    let sol = solve_rodas(&sys, (0.0, t1), &x0, &fixed(1.0, t1)).unwrap();
    assert!(max_diff(sol.last(), exact.as_slice()) < 0.05);
}

#[test]
fn the_time_derivative_terms_keep_order_four_and_dense_output_order_three() {
    let exact = |t: f64| t.sin().exp();
    let p = orders(
        |h| {
            let sol = solve_rodas(&Growth, (0.0, 2.0), &[1.0], &fixed(h, 2.0)).unwrap();
            (sol.last()[0] - exact(2.0)).abs()
        },
        &[0.1, 0.05, 0.025, 0.0125],
    );
    // Approaching 4 from below as h falls (3.4, 3.8, 3.9 observed).
    for o in &p {
        assert!((3.3..4.6).contains(o), "orders {p:?}");
    }
    assert!(p[p.len() - 1] > 3.8, "orders {p:?}");
    // Inside steps: the interpolant's error falls at least as h^3.
    let dense = |h: f64| {
        let sol = solve_rodas(&Growth, (0.0, 2.0), &[1.0], &fixed(h, 2.0)).unwrap();
        (0..40)
            .map(|k| {
                let t = 0.013 + 0.049 * k as f64;
                (sol.interpolate(t).unwrap()[0] - exact(t)).abs()
            })
            .fold(0.0, f64::max)
    };
    let p = orders(dense, &[0.2, 0.1, 0.05]);
    for o in &p {
        assert!(*o > 2.7, "dense orders {p:?}");
    }
}

/// Van der Pol's oscillator `y1' = y2, y2' = mu (1 - y1^2) y2 - y1`: from
/// `(2, 0)` it creeps along its slow branch (period about `1.6 mu`), with a
/// Jacobian eigenvalue near `mu (1 - y1^2) = -3 mu`.
struct VanDerPol(f64);

impl OdeSystem for VanDerPol {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&self, _t: f64, y: &[f64], dy: &mut [f64]) {
        dy[0] = y[1];
        dy[1] = self.0 * (1.0 - y[0] * y[0]) * y[1] - y[0];
    }
    fn jacobian(&self, _t: f64, y: &[f64]) -> Option<CscMatrix<f64>> {
        let mu = self.0;
        Some(csc(&DMatrix::from_row_slice(
            2,
            2,
            &[
                0.0,
                1.0,
                -2.0 * mu * y[0] * y[1] - 1.0,
                mu * (1.0 - y[0] * y[0]),
            ],
        )))
    }
}

#[test]
fn van_der_pol_at_mu_1000_matches_a_tight_reference_in_few_steps() {
    let sys = VanDerPol(1000.0);
    let (span, x0) = ((0.0, 300.0), [2.0, 0.0]);
    let times: Vec<f64> = (1..=30).map(|k| 10.0 * k as f64).collect();
    let at = |o: Options| at_times(o, &times);
    let reference = solve(&sys, span, &x0, &at(tol(1e-12, 1e-12))).unwrap();
    assert!(reference.success(), "{:?}", reference.status);
    let sol = solve_rodas(&sys, span, &x0, &at(tol(1e-9, 1e-11))).unwrap();
    assert!(sol.success(), "{:?}", sol.status);
    let err = max_diff(&sol.y, &reference.y);
    eprintln!(
        "van der Pol: {err:.2e}, {:?} vs {:?}",
        sol.stats, reference.stats
    );
    assert!(err < 1e-6, "{err}");
    // Stiff: the explicit method is held to its stability limit.
    assert!(
        50 * sol.stats.nstep < reference.stats.nstep,
        "{:?} vs {:?}",
        sol.stats,
        reference.stats
    );
    assert!(sol.stats.njev > 0 && sol.stats.nlu > 0);
    assert_eq!(sol.integrator, "rodas");
}

#[test]
fn between_kinks_the_factors_are_reused() {
    let p = problems::small_case().unwrap();
    let sol = solve_rodas(&p.model, p.t_span, &p.x0, &tol(1e-9, 1e-11)).unwrap();
    assert!(sol.success(), "{:?}", sol.status);
    assert!(sol.stats.nlu < sol.stats.nstep, "{:?}", sol.stats);
    assert!(sol.stats.njev < sol.stats.nstep, "{:?}", sol.stats);
}

#[test]
fn short_steps_across_kinks_are_solved_by_sweeps_within_the_tolerance() {
    // Agents crossing their levels keep the steps short and the Jacobian
    // changing: most stages are solved without a new factorisation.
    let g = Graph::grid(&[12, 12]).unwrap();
    let n = g.n();
    let m = SingleIntegrator::fixed(g, Saturation::symmetric(1.0).unwrap()).unwrap();
    let x0 = uniform_state(n, -5.0, 5.0, 1.3, 5);
    let span = (0.0, 100.0);
    let times: Vec<f64> = (1..=20).map(|k| 5.0 * k as f64).collect();
    let with = |o: Options| at_times(o, &times);
    let reference = solve(&m, span, &x0, &with(tol(1e-12, 1e-14))).unwrap();
    let rtol = 1e-6;
    let sol = solve_rodas(&m, span, &x0, &with(tol(rtol, 1e-9))).unwrap();
    assert!(sol.success(), "{:?}", sol.status);
    let size = x0.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let err = max_diff(&sol.y, &reference.y);
    assert!(err < 10.0 * rtol * size, "{err} {:?}", sol.stats);
    let s = &sol.stats;
    assert!(s.nmatvec > 6 * s.naccept / 2, "{s:?}");
    assert!(10 * s.nlu < s.nstep, "{s:?}");
}

/// A strongly connected digraph: a directed ring with chords, uneven weights.
fn digraph(n: usize) -> Graph {
    let mut edges = Vec::new();
    for i in 0..n {
        edges.push((i, (i + 1) % n, 1.0 + 0.5 * (i % 3) as f64));
        edges.push((i, (i + 7) % n, 0.3));
    }
    Graph::from_edges(n, &edges, true).unwrap()
}

#[test]
fn a_directed_graph_matches_dopri5_and_keeps_p_dot_x() {
    let g = digraph(20);
    let n = g.n();
    let m = SingleIntegrator::fixed(g, Saturation::symmetric(1.0).unwrap()).unwrap();
    let x0 = uniform_state(n, -5.0, 5.0, 0.8, 2);
    let span = (0.0, 30.0);
    let times: Vec<f64> = (1..=6).map(|k| 5.0 * k as f64).collect();
    let with = |o: Options| at_times(o, &times);
    let reference = solve(&m, span, &x0, &with(tol(1e-13, 1e-15))).unwrap();
    let sol = solve_rodas(&m, span, &x0, &with(tol(1e-10, 1e-12))).unwrap();
    assert!(sol.success(), "{:?}", sol.status);
    let err = max_diff(&sol.y, &reference.y);
    assert!(err < 1e-7, "{err}");
    let (name, _, rel) = &sol.invariants.linear[0];
    assert_eq!(name, "p . x");
    assert!(*rel < 1e-12, "{rel}");
}

#[test]
fn a_double_integrator_matches_dopri5() {
    let g = Graph::grid(&[4, 3]).unwrap();
    let n = g.n();
    let m = DoubleIntegrator::new(g, Saturation::symmetric(1.0).unwrap()).unwrap();
    let mut x0 = uniform_state(n, -2.0, 2.0, 0.0, 3);
    x0.extend(uniform_state(n, -2.0, 2.0, 0.5, 4));
    let span = (0.0, 30.0);
    let reference = solve(&m, span, &x0, &tol(1e-12, 1e-14)).unwrap();
    let sol = solve_rodas(&m, span, &x0, &tol(1e-9, 1e-11)).unwrap();
    assert!(sol.success(), "{:?}", sol.status);
    let err = max_diff(&sol.x_final, &reference.x_final);
    assert!(err < 1e-6, "{err} {:?}", sol.stats);
}

#[test]
fn a_system_without_a_jacobian_is_refused_by_name() {
    struct Bare;
    impl OdeSystem for Bare {
        fn dim(&self) -> usize {
            1
        }
        fn rhs(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
            dx[0] = -x[0];
        }
    }
    let opts = Options {
        method: Method::Rodas,
        ..Options::default()
    };
    let err = solve(&Bare, (0.0, 1.0), &[1.0], &opts).unwrap_err();
    assert!(matches!(err, Error::NotApplicable(_)), "{err:?}");
    assert!(err.to_string().contains("rodas"), "{err}");
    assert!(err.to_string().contains("Jacobian"), "{err}");
    // The checks every method makes come first.
    let err = solve(&Bare, (1.0, 0.0), &[1.0], &opts).unwrap_err();
    assert!(matches!(err, Error::BadParameter { .. }), "{err:?}");
    // And `solve` dispatches to it.
    let m = SingleIntegrator::fixed(Graph::path(3).unwrap(), Saturation::Identity).unwrap();
    let sol = solve(&m, (0.0, 1.0), &[1.0, 0.0, -1.0], &opts).unwrap();
    assert_eq!(sol.integrator, "rodas");
    // Its stages solved by factors or, on short steps, by sweeps.
    assert!(sol.stats.njev > 0 && sol.stats.nlu + sol.stats.nmatvec > 0);
}

#[test]
fn the_first_factorisation_of_a_large_system_stops_at_a_request() {
    // A 300 x 300 grid: a pattern of 4.5e5 entries, whose first LU
    // (ordering, analysis and factor) takes about a second and polls
    // nothing. It runs on a worker thread that the caller watches, so a
    // stop request ends the call within a poll period, before any step.
    let g = Graph::grid(&[300, 300]).unwrap();
    let n = g.n();
    let m = SingleIntegrator::fixed(g, Saturation::symmetric(1.0).unwrap()).unwrap();
    let x0 = uniform_state(n, -3.0, 3.0, 0.3, 0);
    let start = std::time::Instant::now();
    let r = with_check(
        || true,
        || solve_rodas(&m, (0.0, 1.0), &x0, &Options::default()),
    );
    assert!(
        matches!(r, Err(Error::Interrupted { .. })),
        "{:?}",
        r.map(|s| s.status)
    );
    assert!(start.elapsed().as_secs_f64() < 5.0, "{:?}", start.elapsed());
}
