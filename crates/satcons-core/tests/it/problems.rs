//! Reference problems with known answers, shared by the tests.

use satcons_core::graph::Graph;
use satcons_core::ode::{OdeSystem, Options, Output, StepControl};

// The named problems live in the library (`satcons_core::problems`), where
// the benches and `benches/compare.py` draw on them too.
pub use satcons_core::problems::{Arenstorf, Smooth, ARENSTORF_PERIOD, ARENSTORF_X0};

/// The default options at `rtol` and `atol`.
pub fn tol(rtol: f64, atol: f64) -> Options {
    Options {
        rtol,
        atol,
        ..Options::default()
    }
}

/// `o` with its output at `times` (and no dense output).
pub fn at_times(o: Options, times: &[f64]) -> Options {
    Options {
        output: Output {
            t_eval: Some(times.to_vec()),
            ..Output::default()
        },
        ..o
    }
}

/// Steps of exactly `h` (tolerances too loose to reject), output at `end`,
/// with dense output.
pub fn fixed(h: f64, end: f64) -> Options {
    Options {
        rtol: 0.5,
        atol: 1e300,
        step: StepControl {
            first_step: Some(h),
            max_step: Some(h),
            ..StepControl::default()
        },
        output: Output {
            t_eval: Some(vec![end]),
            dense_output: true,
        },
        ..Options::default()
    }
}

/// A stopped run's output is what it computed up to `t_final`.
pub fn check_partial(sol: &satcons_core::ode::Solution, t1: f64) {
    assert!(sol.t_final < t1, "{:?}", sol.status);
    assert_eq!(sol.t.len(), sol.stats.naccept + 1);
    assert_eq!(sol.t.last(), Some(&sol.t_final));
    assert_eq!(sol.last(), &sol.x_final[..]);
    assert!(sol.x_final.iter().all(|v| v.is_finite()));
}

/// Largest absolute difference.
pub fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// Uniform draws on `[lo, hi)` shifted so their mean is `mean`
/// ([`satcons_core::problems::uniform_state`]).
pub fn states_with_mean(n: usize, lo: f64, hi: f64, mean: f64, seed: u64) -> Vec<f64> {
    satcons_core::problems::uniform_state(n, lo, hi, mean, seed)
}

/// A connected G(n, p) graph: the first seed from `seed` on that is connected.
pub fn connected_er(n: usize, p: f64, seed: u64) -> Graph {
    (seed..)
        .map(|s| Graph::erdos_renyi(n, p, s).unwrap())
        .find(|g| g.is_connected())
        .unwrap()
}

/// Classical RK4 with a fixed step that lands on every multiple of `h`:
/// an independent reference for problems with breakpoints on that grid.
pub fn rk4<S: OdeSystem>(sys: &S, t0: f64, t1: f64, x0: &[f64], steps: usize) -> Vec<f64> {
    let n = x0.len();
    let h = (t1 - t0) / steps as f64;
    let mut x = x0.to_vec();
    let (mut k1, mut k2, mut k3, mut k4, mut tmp) = (
        vec![0.0; n],
        vec![0.0; n],
        vec![0.0; n],
        vec![0.0; n],
        vec![0.0; n],
    );
    for s in 0..steps {
        let t = t0 + s as f64 * h;
        // Right-continuous schedules: evaluate the step's end just before it.
        let t_end = (t + h).next_down();
        sys.rhs(t, &x, &mut k1);
        for i in 0..n {
            tmp[i] = x[i] + 0.5 * h * k1[i];
        }
        sys.rhs(t + 0.5 * h, &tmp, &mut k2);
        for i in 0..n {
            tmp[i] = x[i] + 0.5 * h * k2[i];
        }
        sys.rhs(t + 0.5 * h, &tmp, &mut k3);
        for i in 0..n {
            tmp[i] = x[i] + h * k3[i];
        }
        sys.rhs(t_end, &tmp, &mut k4);
        for i in 0..n {
            x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }
    x
}

/// The named problems that are scenario files build the same problem as the
/// file, bit for bit: the Python side (`benches/compare.py`, the Python
/// tests' `small_case`) loads the file, the Rust side calls the module.
#[test]
fn the_paper_problems_are_their_scenario_files() {
    use satcons_core::model::Model;
    use satcons_core::problems;
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/scenarios");
    for p in [
        problems::paper_fig2a(),
        problems::paper_fig2b(),
        problems::paper_fig3a(),
        problems::paper_fig3b(),
    ] {
        let p = p.unwrap();
        let s =
            satcons_core::scenario::Scenario::load(&dir.join(format!("{}.toml", p.name))).unwrap();
        assert_eq!(s.name, p.name);
        assert_eq!(s.model, Model::from(p.model.clone()), "{}", p.name);
        assert_eq!(s.t_span, p.t_span, "{}", p.name);
        let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&s.x0), bits(&p.x0), "{}", p.name);
    }
    assert_eq!(problems::small_case().unwrap().name, "fig2b");
}

#[test]
fn the_named_problems_carry_their_references() {
    use satcons_core::ode::{solve, Options};
    use satcons_core::problems;
    use satcons_core::theory::Theorem;
    let g = problems::paper_graph().unwrap();
    assert!((g.algebraic_connectivity().unwrap() - 0.5331).abs() < 5e-5);
    for (p, consensus) in [
        (problems::paper_fig2a().unwrap(), true),
        (problems::paper_fig2b().unwrap(), false),
        (problems::paper_fig3a().unwrap(), true),
        (problems::paper_fig3b().unwrap(), false),
        (problems::regular(1000).unwrap(), true),
    ] {
        let pred = p.prediction().unwrap();
        assert_eq!(pred.theorem, Some(Theorem::T3_1), "{}", p.name);
        assert_eq!(pred.consensus, Some(consensus), "{}", p.name);
        let mean = p.x0.iter().sum::<f64>() / p.x0.len() as f64;
        assert!((pred.decision_value.unwrap() - mean).abs() < 1e-12);
    }
    // Fig. 2(a) reaches the predicted consensus within its span.
    let p = problems::paper_fig2a().unwrap();
    let sol = solve(&p.model, p.t_span, &p.x0, &Options::default()).unwrap();
    let c = p.prediction().unwrap().decision_value.unwrap();
    assert!(max_diff(sol.last(), &vec![c; 50]) < 1e-4);
    // The closed forms.
    let tight = Options {
        rtol: 1e-10,
        atol: 1e-10,
        ..Options::default()
    };
    let p = problems::arenstorf();
    let sol = solve(&p.model, p.t_span, &p.x0, &tight).unwrap();
    assert!(max_diff(&sol.last()[..2], &p.exact_final().unwrap()[..2]) < 1e-7);
    let p = problems::smooth();
    let sol = solve(&p.model, p.t_span, &p.x0, &tight).unwrap();
    assert!(max_diff(sol.last(), p.exact_final().unwrap()) < 1e-8);
}
