//! The auto method's switch to RKC where Dormand–Prince finds the problem
//! stiff, and back to the exact linear tail where the flow becomes linear.

use satcons_core::graph::Graph;
use satcons_core::model::SingleIntegrator;
use satcons_core::ode::{solve, Limits, Method, Monitors, Options, Output, Solution, StopReason};
use satcons_core::problems::uniform_state;
use satcons_core::saturation::{Levels, Saturation};

use crate::problems::max_diff;

/// A smooth saturation has no linear region, so no linear tail: on a grid
/// the run is held at Dormand–Prince's stability limit to the end.
fn smooth_grid(side: usize) -> (SingleIntegrator, Vec<f64>) {
    let g = Graph::grid(&[side, side]).unwrap();
    let n = g.n();
    let sat = Saturation::smooth(Levels::Uniform(1.0)).unwrap();
    let m = SingleIntegrator::fixed(g, sat).unwrap();
    (m, uniform_state(n, -5.0, 5.0, 0.3, 0))
}

/// The run's options, with the stiffness test every 20 steps so that a
/// short run finds its stiffness.
fn with(method: Method, rtol: f64) -> Options {
    Options {
        method,
        rtol,
        atol: rtol * 1e-3,
        monitor: Monitors {
            stiffness_every: 20,
            ..Monitors::default()
        },
        ..Options::default()
    }
}

fn reference(m: &SingleIntegrator, span: (f64, f64), x0: &[f64], opts: &Options) -> Solution {
    let tight = Options {
        method: Method::Dopri5,
        rtol: 1e-11,
        atol: 1e-14,
        ..opts.clone()
    };
    solve(m, span, x0, &tight).unwrap()
}

#[test]
fn a_stiff_run_goes_on_with_rkc_and_keeps_its_accuracy() {
    let (m, x0) = smooth_grid(14);
    let span = (0.0, 500.0);
    let auto = solve(&m, span, &x0, &with(Method::Auto, 1e-6)).unwrap();
    let dp5 = solve(&m, span, &x0, &with(Method::Dopri5, 1e-6)).unwrap();
    assert_eq!(auto.status, StopReason::Finished);
    assert_eq!(auto.switches.len(), 1, "{}", auto.method());
    let (t_switch, name) = auto.switches[0];
    assert_eq!(name, "rkc");
    assert!(auto.method().starts_with("dopri5, then rkc from t = "));
    // It switched where Dormand-Prince warned, and did not warn itself.
    assert!(dp5.warnings.iter().any(|w| w.contains("stiff")));
    assert!(!auto.warnings.iter().any(|w| w.contains("stiff")));
    assert!(t_switch > 0.0 && t_switch < span.1);
    assert!(
        auto.stats.nfev * 2 < dp5.stats.nfev,
        "{} against {}",
        auto.stats.nfev,
        dp5.stats.nfev
    );
    // Up to the switch the run is Dormand-Prince's, bit for bit.
    let k = auto.t.iter().position(|&t| t == t_switch).unwrap();
    assert_eq!(auto.t[..=k], dp5.t[..=k]);
    assert_eq!(auto.y[..(k + 1) * x0.len()], dp5.y[..(k + 1) * x0.len()]);
    // Against a tight reference: RKC is of second order, so its error
    // follows rtol^(2/3) rather than rtol.
    let r = reference(&m, span, &x0, &with(Method::Auto, 1e-6));
    let err = max_diff(&auto.x_final, &r.x_final);
    assert!(err < 1e-3, "error {err:e}");
    // The outputs are one increasing sequence, the switch recorded once.
    assert!(auto.t.windows(2).all(|w| w[0] < w[1]));
    assert_eq!(auto.y.len(), auto.t.len() * x0.len());
}

#[test]
fn outputs_dense_output_and_monitors_run_through_the_switch() {
    let (m, x0) = smooth_grid(14);
    let span = (0.0, 500.0);
    let t_eval: Vec<f64> = (0..=250).map(|k| 2.0 * k as f64).collect();
    let opts = Options {
        output: Output {
            t_eval: Some(t_eval.clone()),
            dense_output: true,
        },
        monitor: Monitors {
            check_invariants: true,
            stiffness_every: 20,
            ..Monitors::default()
        },
        ..with(Method::Auto, 1e-6)
    };
    let auto = solve(&m, span, &x0, &opts).unwrap();
    assert_eq!(auto.switches.len(), 1, "{}", auto.method());
    assert_eq!(auto.t, t_eval);
    let r = reference(&m, span, &x0, &opts);
    for (k, &t) in t_eval.iter().enumerate() {
        let err = max_diff(auto.state(k), r.state(k));
        assert!(err < 1e-3, "t = {t}: {err:e}");
    }
    // The dense output covers the whole span, and agrees with the outputs
    // on both sides of the switch.
    let dense = auto.dense.as_ref().unwrap();
    assert_eq!(dense.span(), span);
    let t_switch = auto.switches[0].0;
    for (k, &t) in t_eval.iter().enumerate() {
        if (t - t_switch).abs() < 20.0 || k % 25 == 0 {
            let x = dense.interpolate(t).unwrap();
            assert!(max_diff(&x, auto.state(k)) < 1e-12, "t = {t}");
        }
    }
    let near = dense.interpolate(t_switch).unwrap();
    assert!(max_diff(&near, &r.interpolate(t_switch).unwrap()) < 1e-3);
    // The monitor watched from t = 0: the sum drifts by round-off only,
    // and its report covers at least the drift at the end.
    let sum0: f64 = x0.iter().sum();
    let sum1: f64 = auto.x_final.iter().sum();
    let (name, abs_drift, rel) = &auto.invariants.linear[0];
    assert!(name.contains("sum") || name.contains("mean"), "{name}");
    // (Both sums are round-off: the test's own naive sum may differ from
    // the monitor's by a few units in the last place of the total.)
    let roundoff = 16.0 * f64::EPSILON * x0.iter().map(|v| v.abs()).sum::<f64>();
    assert!(
        *abs_drift >= (sum1 - sum0).abs() * (1.0 - 1e-12) - roundoff,
        "{abs_drift:e} < {:e}; {}",
        (sum1 - sum0).abs(),
        auto.method()
    );
    assert!(*rel < 1e-12, "{rel:e}");
}

#[test]
fn a_ring_goes_from_rkc_to_the_exact_linear_tail() {
    // Mean 0.3: the agents leave their levels, slowly on a ring (the
    // saturated transient is stiff: tested often, it is found in time),
    // and the rest is linear.
    let g = Graph::ring(500, 1).unwrap();
    let n = g.n();
    let m = SingleIntegrator::fixed(g.clone(), Saturation::symmetric(1.0).unwrap()).unwrap();
    let x0 = uniform_state(n, -5.0, 5.0, 0.3, 3);
    let span = (0.0, 1e5);
    let auto = solve(&m, span, &x0, &with(Method::Auto, 1e-6)).unwrap();
    assert_eq!(auto.status, StopReason::Finished);
    let method = auto.method();
    assert!(
        method.starts_with("dopri5, then rkc from t = ")
            && method.contains(", then the exact linear propagator from t = "),
        "{method}"
    );
    let t_rkc = auto.switches[0].0;
    let t_lin = auto.linear_from.unwrap();
    assert!(t_rkc < t_lin, "{method}");
    assert!(auto.stats.nlinear > 0);
    // The reference: Dormand–Prince at a tight tolerance to t = 3000, where
    // every agent is long inside its level, then the closed form.
    let tight = Options {
        rtol: 1e-11,
        atol: 1e-14,
        ..with(Method::Dopri5, 1e-11)
    };
    let t_mid = 3000.0;
    assert!(t_lin < t_mid);
    let r = solve(&m, (0.0, t_mid), &x0, &tight).unwrap();
    let exact = crate::linear_tail::exact_flow(&g, &r.x_final, span.1 - t_mid);
    let err = max_diff(&auto.x_final, &exact);
    assert!(err < 1e-4, "error {err:e}");
    let at_mid = solve(&m, (0.0, t_mid), &x0, &with(Method::Auto, 1e-6)).unwrap();
    let err_mid = max_diff(&at_mid.x_final, &r.x_final);
    assert!(err_mid < 1e-3, "error at t = {t_mid}: {err_mid:e}");
}

#[test]
fn directed_graphs_and_tight_tolerances_stay_on_dormand_prince() {
    // A directed ring whose mean, 1.3, keeps agents saturated (so no linear
    // tail): its Jacobian has complex eigenvalues, which RKC's stability
    // interval does not cover.
    let n = 200;
    let edges: Vec<(usize, usize, f64)> = (0..n).map(|i| (i, (i + 1) % n, 1.0)).collect();
    let g = Graph::from_edges(n, &edges, true).unwrap();
    let m = SingleIntegrator::fixed(g, Saturation::symmetric(1.0).unwrap()).unwrap();
    let x0 = uniform_state(n, -5.0, 5.0, 1.3, 1);
    let span = (0.0, 3000.0);
    let auto = solve(&m, span, &x0, &with(Method::Auto, 1e-6)).unwrap();
    let dp5 = solve(&m, span, &x0, &with(Method::Dopri5, 1e-6)).unwrap();
    assert!(auto.switches.is_empty());
    assert_eq!(auto.t, dp5.t);
    assert_eq!(auto.y, dp5.y);
    // Below RKC's tolerance range the undirected grid stays too.
    let (m, x0) = smooth_grid(12);
    let rtol = satcons_core::ode::RKC_RTOL / 10.0;
    let auto = solve(&m, (0.0, 300.0), &x0, &with(Method::Auto, rtol)).unwrap();
    let dp5 = solve(&m, (0.0, 300.0), &x0, &with(Method::Dopri5, rtol)).unwrap();
    assert!(
        dp5.warnings.iter().any(|w| w.contains("stiff")),
        "{:?}",
        dp5.warnings
    );
    assert!(auto.switches.is_empty());
    assert_eq!(auto.y, dp5.y);
}

#[test]
fn the_parts_share_the_step_limit_and_keep_what_they_computed() {
    let (m, x0) = smooth_grid(14);
    let span = (0.0, 500.0);
    let free = solve(&m, span, &x0, &with(Method::Auto, 1e-6)).unwrap();
    let t_switch = free.switches[0].0;
    let k = free.t.iter().position(|&t| t == t_switch).unwrap();
    // A limit a few steps past the switch: RKC takes those and stops.
    let max_steps = free.stats.nstep - 3;
    let opts = Options {
        limits: Limits {
            max_steps,
            ..Limits::default()
        },
        ..with(Method::Auto, 1e-6)
    };
    let limited = solve(&m, span, &x0, &opts).unwrap();
    assert!(
        matches!(limited.status, StopReason::MaxSteps { .. }),
        "{:?}",
        limited.status
    );
    assert_eq!(limited.stats.nstep, max_steps);
    assert_eq!(limited.t[..=k], free.t[..=k]);
    assert_eq!(limited.last(), &limited.x_final[..]);
    assert!(limited.t_final < span.1);
}

#[test]
fn the_paper_cases_that_switch_keep_their_accuracy_and_their_predictions() {
    // Section 6.1 at rtol 1e-6: each of the four runs is
    // found stiff on the way (agents settling onto their levels, or into
    // the linear region), goes on with RKC, and ends no less accurate
    // against a tight reference (within 2x of Dormand–Prince's error; RKC
    // runs at a hundredth of the tolerances), in fewer evaluations, with the verdict
    // Theorem 3.1 predicts.
    let opts = |method| Options {
        method,
        rtol: 1e-6,
        atol: 1e-8,
        ..Options::default()
    };
    let tight = Options {
        rtol: 1e-12,
        atol: 1e-14,
        ..opts(Method::Dopri5)
    };
    for p in [
        satcons_core::problems::paper_fig2a(),
        satcons_core::problems::paper_fig2b(),
        satcons_core::problems::paper_fig3a(),
        satcons_core::problems::paper_fig3b(),
    ] {
        let p = p.unwrap();
        let auto = solve(&p.model, p.t_span, &p.x0, &opts(Method::Auto)).unwrap();
        let dp5 = solve(&p.model, p.t_span, &p.x0, &opts(Method::Dopri5)).unwrap();
        assert_eq!(
            auto.switches.first().map(|s| s.1),
            Some("rkc"),
            "{}: {}",
            p.name,
            auto.method()
        );
        let r = solve(&p.model, p.t_span, &p.x0, &tight).unwrap();
        let (e_auto, e_dp5) = (
            max_diff(&auto.x_final, &r.x_final),
            max_diff(&dp5.x_final, &r.x_final),
        );
        assert!(
            e_auto <= 2.0 * e_dp5,
            "{}: auto {e_auto:e} against dopri5 {e_dp5:e}",
            p.name
        );
        assert!(auto.stats.nfev < dp5.stats.nfev, "{}", p.name);
        let spread = auto
            .x_final
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max)
            - auto.x_final.iter().copied().fold(f64::INFINITY, f64::min);
        match p.prediction().unwrap().consensus {
            Some(true) => assert!(spread < 1e-6, "{}: {spread}", p.name),
            // The agents at the lowest level and the others apart.
            Some(false) => assert!(spread > 0.1, "{}: {spread}", p.name),
            None => panic!("{}: Theorem 3.1 decides every Section 6.1 case", p.name),
        }
    }
}

#[test]
fn a_raised_steady_tolerance_is_reported_once_across_the_parts() {
    // Each part raises the steady-state tolerance to the floor at its own
    // start, so the numbers differ; the run says it once.
    let (m, x0) = smooth_grid(14);
    let mut opts = with(Method::Auto, 1e-6);
    opts.monitor.steady_tol = Some(1e-300);
    let auto = solve(&m, (0.0, 500.0), &x0, &opts).unwrap();
    assert!(
        auto.switches.iter().any(|&(_, name)| name == "rkc"),
        "{}",
        auto.method()
    );
    let raised: Vec<_> = auto
        .warnings
        .iter()
        .filter(|w| w.starts_with("steady_tol = "))
        .collect();
    assert_eq!(raised.len(), 1, "{raised:#?}");
}
