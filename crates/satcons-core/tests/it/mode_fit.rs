//! The convergence rate is fitted to the slowest mode itself: on G(50,
//! 0.08, seed 1135), lambda_3 = 0.570 lies 7% above lambda_2 = 0.533, and
//! a fit of the spread over a short linear phase lands between them.

use satcons_core::convergence::{report, ReportOptions};
use satcons_core::graph::Graph;
use satcons_core::model::{Model, SingleIntegrator};
use satcons_core::ode::{solve, Options, Output};
use satcons_core::rng::Draw;
use satcons_core::saturation::Saturation;

#[test]
fn the_fitted_rate_is_lambda_2_on_starts_inside_the_linear_region() {
    let g = Graph::erdos_renyi(50, 0.08, 1135).unwrap();
    let l2 = g.algebraic_connectivity().unwrap();
    let m: Model = SingleIntegrator::fixed(g, Saturation::symmetric(1.0).unwrap())
        .unwrap()
        .into();
    let t_eval: Vec<f64> = (0..=2000).map(|k| k as f64 * 0.02).collect();
    let o = Options {
        rtol: 1e-9,
        output: Output {
            t_eval: Some(t_eval),
            ..Output::default()
        },
        ..Options::default()
    };
    let ro = ReportOptions {
        accuracy: Some((o.rtol, o.atol)),
        ..ReportOptions::default()
    };
    let mut draw = Draw::new(5);
    for start in 0..20 {
        let x0: Vec<f64> = (0..50).map(|_| draw.uniform_in(-0.95, 0.95)).collect();
        let sol = solve(&m, (0.0, 40.0), &x0, &o).unwrap();
        let r = report(&m, &sol.t, &sol.y, &ro).unwrap();
        let fit = r.fit.as_ref().unwrap();
        assert!(
            (fit.rate / l2 - 1.0).abs() < 0.02,
            "start {start}: {} against lambda_2 = {l2}; {:?}",
            fit.rate,
            r.notes
        );
        assert!(
            r.notes.iter().any(|n| n.contains("Fiedler")),
            "{:?}",
            r.notes
        );
    }
}
