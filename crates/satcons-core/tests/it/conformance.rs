//! The conformance suite: every method runs the same checks, on problems
//! whose solutions are known in closed form. A method conforms when it
//! keeps the accuracy it is asked for and honours every option the driver
//! owns: breakpoints, `t_eval`, dense output, the step limit, interrupts
//! and the memory budget.
//!
//! # Adding a method
//!
//! A new method is one stepper file in `ode/` (a type implementing the
//! driver's `Stepper` contract, documented in `ode/run.rs`), one
//! [`Method`] variant dispatched by `ode::solve`, and one line in
//! [`METHODS`] below, with the accuracy its order allows on these
//! problems. Every check here then runs it.

use nalgebra_sparse::{CooMatrix, CscMatrix};
use satcons_core::interrupt::with_check;
use satcons_core::ode::{
    solve, Error, Limits, Method, OdeSystem, Options, Output, StepControl, StopReason,
};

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
