//! The conformance suite: every method runs the same checks, on problems
//! whose solutions are known in closed form (a decay with a switch, and
//! unsaturated consensus, where `auto` takes the exact linear tail) or
//! against a tight Dormand–Prince reference (saturated consensus, a
//! switching schedule). A method conforms when it keeps the accuracy it is
//! asked for, the network's linear invariant, and honours every option the
//! driver owns: breakpoints, `t_eval`, dense output, the step limit,
//! interrupts and the memory budget, returning what it computed when it
//! stops.
//!
//! # Adding a method
//!
//! A new method is one stepper file in `ode/` (a type implementing the
//! driver's `Stepper` contract, documented in `ode/run.rs`), one
//! [`Method`] variant dispatched by `ode::solve`, and one line in
//! [`METHODS`] below, with the accuracy its order allows on these
//! problems. Every check here then runs it.

use nalgebra::{DVector, SymmetricEigen};
use nalgebra_sparse::{CooMatrix, CscMatrix};
use satcons_core::graph::Graph;
use satcons_core::interrupt::with_check;
use satcons_core::model::SingleIntegrator;
use satcons_core::ode::{
    solve, Error, Limits, Method, Monitors, OdeSystem, Options, Output, StepControl, StopReason,
};
use satcons_core::problems::{self, uniform_state};
use satcons_core::saturation::Saturation;
use satcons_core::schedule::Schedule;

use crate::problems::{check_partial, max_diff, tol};

/// Every method, and the error it keeps at `rtol = 1e-8`, `atol = 1e-10`
/// on the problems below (RKC is of second order: its global error follows
/// `rtol^(2/3)`).
const METHODS: [(Method, f64); 4] = [
    (Method::Auto, 1e-6),
    (Method::Dopri5, 1e-6),
    (Method::Rkc, 1e-4),
    (Method::Rodas, 1e-6),
];

/// `x_i' = -r_i(t) x_i` with `r_i = (1 + i) a(t)`, `a = 1` before
/// `switch` and `2` from it: `x_i(t) = x_i(0) exp(-(1 + i) A(t))` with
/// `A(t) = t` before the switch and `switch + 2 (t - switch)` after. The
/// switch is a declared breakpoint (none when it is infinite).
struct Decay {
    n: usize,
    switch: f64,
}

impl Decay {
    fn rate(&self, t: f64) -> f64 {
        if t < self.switch {
            1.0
        } else {
            2.0
        }
    }

    fn exact(&self, x0: &[f64], t: f64) -> Vec<f64> {
        let a = if t < self.switch {
            t
        } else {
            self.switch + 2.0 * (t - self.switch)
        };
        x0.iter()
            .enumerate()
            .map(|(i, x)| x * (-(1.0 + i as f64) * a).exp())
            .collect()
    }
}

impl OdeSystem for Decay {
    fn dim(&self) -> usize {
        self.n
    }
    fn rhs(&self, t: f64, x: &[f64], dx: &mut [f64]) {
        let a = self.rate(t);
        for i in 0..self.n {
            dx[i] = -(1.0 + i as f64) * a * x[i];
        }
    }
    fn next_breakpoint(&self, after: f64) -> Option<f64> {
        (after < self.switch && self.switch.is_finite()).then_some(self.switch)
    }
    fn jacobian(&self, t: f64, _x: &[f64]) -> Option<CscMatrix<f64>> {
        let mut j = CooMatrix::new(self.n, self.n);
        for i in 0..self.n {
            j.push(i, i, -(1.0 + i as f64) * self.rate(t));
        }
        Some(CscMatrix::from(&j))
    }
    fn spectral_radius(&self, t: f64) -> Option<f64> {
        Some(self.n as f64 * self.rate(t))
    }
    fn real_spectrum(&self) -> bool {
        true
    }
}

fn opts(method: Method) -> Options {
    Options {
        method,
        rtol: 1e-8,
        atol: 1e-10,
        ..Options::default()
    }
}

fn max_gap(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

const X0: [f64; 3] = [1.0, -0.5, 2.0];
const SPAN: (f64, f64) = (0.0, 3.0);

#[test]
fn every_method_keeps_the_closed_form() {
    let sys = Decay {
        n: 3,
        switch: f64::INFINITY,
    };
    for (method, tol) in METHODS {
        let sol = solve(&sys, SPAN, &X0, &opts(method)).unwrap();
        assert_eq!(sol.status, StopReason::Finished, "{method:?}");
        assert_eq!(sol.t_final, SPAN.1, "{method:?}");
        let err = max_gap(sol.last(), &sys.exact(&X0, SPAN.1));
        assert!(err < tol, "{method:?}: error {err:e}");
        // Every step recorded, starting from the initial state.
        assert_eq!(sol.t.len(), sol.stats.naccept + 1, "{method:?}");
        assert_eq!(sol.state(0), X0, "{method:?}");
    }
}

#[test]
fn every_method_lands_on_breakpoints() {
    let sys = Decay { n: 3, switch: 1.3 };
    for (method, tol) in METHODS {
        let sol = solve(&sys, SPAN, &X0, &opts(method)).unwrap();
        assert_eq!(sol.status, StopReason::Finished, "{method:?}");
        assert_eq!(sol.stats.nbreakpoints, 1, "{method:?}");
        assert!(
            sol.t.contains(&1.3),
            "{method:?}: no step ends on the switch"
        );
        let err = max_gap(sol.last(), &sys.exact(&X0, SPAN.1));
        assert!(err < tol, "{method:?}: error {err:e}");
    }
}

#[test]
fn every_method_records_exactly_the_t_eval_points() {
    let sys = Decay { n: 3, switch: 1.3 };
    let t_eval = vec![0.0, 0.25, 1.3, 2.0, 2.999, 3.0];
    for (method, tol) in METHODS {
        let o = Options {
            output: Output {
                t_eval: Some(t_eval.clone()),
                ..Output::default()
            },
            ..opts(method)
        };
        let sol = solve(&sys, SPAN, &X0, &o).unwrap();
        assert_eq!(sol.t, t_eval, "{method:?}");
        for (k, &t) in t_eval.iter().enumerate() {
            let err = max_gap(sol.state(k), &sys.exact(&X0, t));
            assert!(err < tol, "{method:?} at t = {t}: error {err:e}");
        }
    }
}

#[test]
fn every_method_interpolates_between_its_steps() {
    let sys = Decay { n: 3, switch: 1.3 };
    for (method, tol) in METHODS {
        let o = Options {
            output: Output {
                dense_output: true,
                ..Output::default()
            },
            ..opts(method)
        };
        let sol = solve(&sys, SPAN, &X0, &o).unwrap();
        for w in sol.t.windows(2) {
            let t = 0.5 * (w[0] + w[1]);
            let err = max_gap(&sol.interpolate(t).unwrap(), &sys.exact(&X0, t));
            // The interpolant is of lower order than the steps.
            assert!(err < 10.0 * tol, "{method:?} at t = {t}: error {err:e}");
        }
    }
}

#[test]
fn every_method_stops_at_the_step_limit_with_what_it_computed() {
    let sys = Decay { n: 3, switch: 1.3 };
    for (method, _) in METHODS {
        let o = Options {
            limits: Limits {
                max_steps: 3,
                ..Limits::default()
            },
            ..opts(method)
        };
        let sol = solve(&sys, SPAN, &X0, &o).unwrap();
        assert!(
            matches!(sol.status, StopReason::MaxSteps { max_steps: 3, .. }),
            "{method:?}: {:?}",
            sol.status
        );
        assert_eq!(sol.stats.nstep, 3, "{method:?}");
        assert!(sol.t_final > 0.0 && sol.t_final < SPAN.1, "{method:?}");
    }
}

#[test]
fn every_method_stops_when_interrupted() {
    // A span long enough to outlast the first poll (after 20 ms).
    let sys = Decay { n: 3, switch: 1.3 };
    for (method, _) in METHODS {
        let o = Options {
            step: StepControl {
                max_step: Some(1e-2),
                ..StepControl::default()
            },
            limits: Limits {
                max_steps: usize::MAX,
                ..Limits::default()
            },
            ..opts(method)
        };
        let sol = with_check(|| true, || solve(&sys, (0.0, 1e9), &X0, &o)).unwrap();
        assert!(
            matches!(sol.status, StopReason::Interrupted { .. }),
            "{method:?}: {:?}",
            sol.status
        );
        check_partial(&sol, 1e9);
    }
}

#[test]
fn every_method_refuses_work_beyond_the_memory_budget() {
    let sys = Decay { n: 3, switch: 1.3 };
    for (method, _) in METHODS {
        let o = Options {
            limits: Limits {
                memory_budget: Some(100),
                ..Limits::default()
            },
            ..opts(method)
        };
        let e = solve(&sys, SPAN, &X0, &o).unwrap_err();
        assert!(
            matches!(e, Error::MemoryBudget { budget: 100, .. }),
            "{method:?}: {e}"
        );
    }
}

/// `exp(-L t) x0` from the eigen-decomposition of the Laplacian of `g`.
fn heat_kernel(g: &Graph, x0: &[f64], t: f64) -> Vec<f64> {
    let e = SymmetricEigen::new(g.laplacian_dense().unwrap());
    let decay = e.eigenvalues.map(|mu| (-mu * t).exp());
    let c = e.eigenvectors.transpose() * DVector::from_column_slice(x0);
    (&e.eigenvectors * c.component_mul(&decay))
        .iter()
        .copied()
        .collect()
}

/// Output at `times`, on top of `o`.
fn at_times(times: &[f64], o: Options) -> Options {
    Options {
        output: Output {
            t_eval: Some(times.to_vec()),
            ..Output::default()
        },
        ..o
    }
}

#[test]
fn every_method_follows_unsaturated_consensus_to_the_matrix_exponential() {
    let times = [0.5, 5.0, 50.0, 400.0];
    for g in [Graph::path(30).unwrap(), Graph::grid(&[7, 5]).unwrap()] {
        let n = g.n();
        let x0 = uniform_state(n, -5.0, 5.0, 0.3, 0);
        let exact: Vec<Vec<f64>> = times.iter().map(|&t| heat_kernel(&g, &x0, t)).collect();
        let m = SingleIntegrator::fixed(g, Saturation::Identity).unwrap();
        for (method, _) in METHODS {
            let o = at_times(
                &times,
                Options {
                    method,
                    ..tol(1e-8, 1e-10)
                },
            );
            let sol = solve(&m, (0.0, 400.0), &x0, &o).unwrap();
            assert!(sol.success(), "{method:?}: {:?}", sol.status);
            for (k, want) in exact.iter().enumerate() {
                let err = max_diff(sol.state(k), want);
                assert!(err < 2e-6, "{method:?}, n = {n}, t = {}: {err}", times[k]);
            }
        }
    }
}

#[test]
fn every_method_matches_a_tight_reference_on_saturated_consensus() {
    let times: Vec<f64> = (1..=15).map(|k| 10.0 * k as f64).collect();
    let with_energy = |o: Options| Options {
        monitor: Monitors {
            energy_balance: true,
            ..Monitors::default()
        },
        ..at_times(&times, o)
    };
    for p in [
        problems::paper_fig2a().unwrap(),
        problems::small_case().unwrap(),
    ] {
        let reference = solve(&p.model, p.t_span, &p.x0, &with_energy(tol(1e-13, 1e-15))).unwrap();
        for (method, _) in METHODS {
            let o = with_energy(Options {
                method,
                ..tol(1e-10, 1e-12)
            });
            let sol = solve(&p.model, p.t_span, &p.x0, &o).unwrap();
            assert!(sol.success(), "{method:?}, {}: {:?}", p.name, sol.status);
            // RKC's global error goes as rtol^(2/3), times the state's size
            // (here up to 10).
            let err = max_diff(&sol.y, &reference.y);
            assert!(err < 1e-6, "{method:?}, {}: {err}", p.name);
            let inv = &sol.invariants;
            assert!(inv.linear[0].2 < 1e-12, "{method:?}, {}: {inv:?}", p.name);
            assert!(
                inv.storage_increase.unwrap() < 1e-9,
                "{method:?}, {}: {inv:?}",
                p.name
            );
            let residual = inv.energy_residual.unwrap().abs();
            let allowed = 1e-6 * inv.storage_initial.unwrap();
            assert!(residual < allowed, "{method:?}, {}: {inv:?}", p.name);
        }
    }
}

#[test]
fn every_method_lands_on_every_switch_of_a_schedule() {
    let s = Schedule::paper_section_6_2();
    let m = SingleIntegrator::switching(s, Saturation::symmetric(1.0).unwrap()).unwrap();
    let x0 = [6.0, -3.0, 4.0, -2.0];
    let span = (0.0, 40.0);
    let reference = solve(&m, span, &x0, &tol(1e-13, 1e-15)).unwrap();
    let switches = m.breakpoints(span.0, span.1).unwrap();
    for (method, _) in METHODS {
        let sol = solve(
            &m,
            span,
            &x0,
            &Options {
                method,
                ..tol(1e-10, 1e-12)
            },
        )
        .unwrap();
        assert!(sol.success(), "{method:?}: {:?}", sol.status);
        let err = max_diff(&sol.x_final, &reference.x_final);
        assert!(err < 1e-6, "{method:?}: {err}");
        assert_eq!(sol.stats.nbreakpoints, switches.len(), "{method:?}");
        for b in &switches {
            assert!(sol.t.contains(b), "{method:?}: no step ends at {b}");
        }
    }
}

#[test]
fn every_method_keeps_sum_x_to_round_off_on_a_saturated_grid() {
    let g = Graph::grid(&[10, 10]).unwrap();
    let n = g.n();
    let m = SingleIntegrator::fixed(g, Saturation::symmetric(1.0).unwrap()).unwrap();
    let x0 = uniform_state(n, -5.0, 5.0, 0.3, 0);
    let sum0: f64 = x0.iter().sum();
    for (method, _) in METHODS {
        let sol = solve(
            &m,
            (0.0, 200.0),
            &x0,
            &Options {
                method,
                ..Options::default()
            },
        )
        .unwrap();
        assert!(sol.success(), "{method:?}: {:?}", sol.status);
        let (name, abs, rel) = &sol.invariants.linear[0];
        assert_eq!(name, "sum x");
        assert!(*rel < 1e-12 && *abs < 1e-9, "{method:?}: {abs} {rel}");
        let sum1: f64 = sol.x_final.iter().sum();
        assert!((sum1 - sum0).abs() < 1e-9, "{method:?}: {sum0} {sum1}");
    }
}

#[test]
fn every_method_returns_what_it_computed_at_a_limit() {
    let g = Graph::grid(&[12, 12]).unwrap();
    let n = g.n();
    let m = SingleIntegrator::fixed(g, Saturation::symmetric(1.0).unwrap()).unwrap();
    let x0 = uniform_state(n, -5.0, 5.0, 1.3, 0);
    let t1 = 300.0;
    for (method, _) in METHODS {
        let base = Options {
            method,
            ..Options::default()
        };
        let limited = Options {
            limits: Limits {
                max_steps: 7,
                ..Limits::default()
            },
            ..base.clone()
        };
        let sol = solve(&m, (0.0, t1), &x0, &limited).unwrap();
        // Seven steps, or (RKC) their work in evaluations.
        assert!(
            matches!(
                sol.status,
                StopReason::MaxSteps { max_steps: 7, .. }
                    | StopReason::MaxWork { max_steps: 7, .. }
            ),
            "{method:?}: {:?}",
            sol.status
        );
        assert!(sol.stats.nstep <= 7, "{method:?}: {:?}", sol.stats);
        check_partial(&sol, t1);

        // Half the output the full run stores: it stops on the way, with
        // what it had (the work vectors, and RODAS's matrix and factors,
        // are checked when made).
        let full = solve(&m, (0.0, t1), &x0, &base).unwrap();
        let budget = 8 * n * (full.t.len() / 2).max(40);
        let small = Options {
            limits: Limits {
                memory_budget: Some(budget),
                ..Limits::default()
            },
            ..base.clone()
        };
        let sol = solve(&m, (0.0, t1), &x0, &small).unwrap();
        let stopped = matches!(sol.status, StopReason::MemoryBudget { .. });
        assert!(stopped, "{method:?}: {:?}, budget {budget}", sol.status);
        assert!(sol.stats.naccept > 0, "{method:?}");
        check_partial(&sol, t1);
    }
}
