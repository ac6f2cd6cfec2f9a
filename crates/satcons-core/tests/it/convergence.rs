//! The convergence report measures what the linear theory says: on runs
//! that are linear from the start, the fitted rate of the spread is
//! `lambda_2` (undirected) or `Re lambda_2` (directed, real), each computed
//! here independently of the report (closed forms, or the eigenvalues of a
//! symmetric matrix).

use nalgebra::DMatrix;
use satcons_core::convergence::{report, study, LinearPhase, ReportOptions};
use satcons_core::graph::Graph;
use satcons_core::model::{Model, SingleIntegrator};
use satcons_core::ode::{solve, Options, Output};
use satcons_core::rng::Draw;
use satcons_core::saturation::Saturation;
use std::f64::consts::PI;

/// A random state of `n` agents, mean `mean`, entries within `mean +- amp`.
fn state(n: usize, mean: f64, amp: f64, seed: u64) -> Vec<f64> {
    let mut d = Draw::new(seed);
    let u: Vec<f64> = (0..n).map(|_| d.uniform_in(-1.0, 1.0)).collect();
    let c = u.iter().sum::<f64>() / n as f64;
    u.iter().map(|v| mean + 0.5 * amp * (v - c)).collect()
}

/// The report of a run of `m` from `x0` over `[0, t_end]` at `samples`
/// evenly spaced output times, tightly integrated.
fn measured(
    m: &Model,
    x0: &[f64],
    t_end: f64,
    samples: usize,
) -> satcons_core::convergence::Report {
    let mut t_eval: Vec<f64> = (0..samples)
        .map(|k| t_end * k as f64 / (samples - 1) as f64)
        .collect();
    t_eval[samples - 1] = t_end;
    let o = Options {
        rtol: 1e-10,
        atol: 1e-14,
        output: Output {
            t_eval: Some(t_eval),
            ..Output::default()
        },
        ..Options::default()
    };
    let sol = solve(m, (0.0, t_end), x0, &o).unwrap();
    let ro = ReportOptions {
        accuracy: Some((o.rtol, o.atol)),
        ..ReportOptions::default()
    };
    report(m, &sol.t, &sol.y, &ro).unwrap()
}

fn single(g: Graph, sat: Saturation) -> Model {
    SingleIntegrator::fixed(g, sat).unwrap().into()
}

/// The fitted rate of a linear run against `exact`, within 2%; the
/// span is `decades / exact` so that the spread falls by `e^decades`.
fn check_rate(m: &Model, x0: &[f64], exact: f64, decades: f64) -> f64 {
    let r = measured(m, x0, decades / exact, 1500);
    assert!(
        matches!(r.linear, LinearPhase::From { sample: 0, .. }),
        "{:?}",
        r.linear
    );
    let fit = r.fit.as_ref().unwrap_or_else(|e| panic!("{e}"));
    let rel = fit.rate / exact - 1.0;
    eprintln!(
        "rate {:.6e} against {exact:.6e}: {rel:+.2e} (drift {:.1e})",
        fit.rate,
        fit.drift()
    );
    assert!(
        rel.abs() < 0.02,
        "rate {} vs {exact} ({rel:+.2e})",
        fit.rate
    );
    if let Some(reference) = r.reference.as_ref().and_then(|p| p.value) {
        assert!(
            (reference / exact - 1.0).abs() < 1e-8,
            "{reference} vs {exact}"
        );
    }
    rel
}

#[test]
fn rate_on_a_ring_is_lambda_2() {
    let n = 30;
    let exact = 2.0 * (1.0 - (2.0 * PI / n as f64).cos());
    let m = single(Graph::ring(n, 1).unwrap(), Saturation::Identity);
    check_rate(&m, &state(n, 0.0, 2.0, 1), exact, 28.0);
    // Inside the linear region of a clamp from t = 0: the same flow.
    let m = single(
        Graph::ring(n, 1).unwrap(),
        Saturation::symmetric(1.0).unwrap(),
    );
    check_rate(&m, &state(n, 0.3, 1.0, 2), exact, 24.0);
}

#[test]
fn rate_on_a_path_is_lambda_2() {
    let n = 25;
    let exact = 2.0 * (1.0 - (PI / n as f64).cos());
    let m = single(Graph::path(n).unwrap(), Saturation::symmetric(2.0).unwrap());
    check_rate(&m, &state(n, -0.5, 2.0, 3), exact, 24.0);
}

#[test]
fn rate_on_a_grid_is_lambda_2() {
    // lambda_2 of the 7 x 11 grid: that of its longer side, 2 (1 - cos(pi / 11)).
    let exact = 2.0 * (1.0 - (PI / 11.0).cos());
    let m = single(Graph::grid(&[7, 11]).unwrap(), Saturation::Identity);
    check_rate(&m, &state(77, 0.0, 2.0, 4), exact, 28.0);
}

#[test]
fn rate_on_a_random_regular_graph_is_lambda_2() {
    let g = Graph::random_regular(4, 60, 5).unwrap();
    let l = g.laplacian_dense().unwrap();
    let mut ev: Vec<f64> = l.symmetric_eigenvalues().iter().copied().collect();
    ev.sort_by(f64::total_cmp);
    let m = single(g, Saturation::Identity);
    check_rate(&m, &state(60, 0.0, 2.0, 6), ev[1], 28.0);
}

#[test]
fn rate_on_a_directed_graph_is_re_lambda_2() {
    // A directed path whose agents listen forwards with weight a and
    // backwards with weight b: L is tridiagonal with products ab > 0 off
    // the diagonal, so similar to the symmetric S with -sqrt(ab) there.
    let (n, a, b) = (20, 1.0, 2.5);
    let mut edges = Vec::new();
    for i in 0..n - 1 {
        edges.push((i, i + 1, a));
        edges.push((i + 1, i, b));
    }
    let g = Graph::from_edges(n, &edges, true).unwrap();
    let mut s = DMatrix::<f64>::zeros(n, n);
    for i in 0..n {
        s[(i, i)] = if i > 0 { b } else { 0.0 } + if i + 1 < n { a } else { 0.0 };
        if i + 1 < n {
            s[(i, i + 1)] = -(a * b).sqrt();
            s[(i + 1, i)] = -(a * b).sqrt();
        }
    }
    let mut ev: Vec<f64> = s.symmetric_eigenvalues().iter().copied().collect();
    ev.sort_by(f64::total_cmp);
    let m = single(g, Saturation::symmetric(1.0).unwrap());
    check_rate(&m, &state(n, 0.2, 1.0, 7), ev[1], 24.0);
}

#[test]
fn a_saturated_run_has_a_saturated_phase_and_the_same_final_rate() {
    // Mean 0.5 with agents out to +-4: saturated first, then linear, and
    // the final linear phase decays at lambda_2; the auto method's
    // hand-over time is a proven bound on T_lin.
    let n = 16;
    let exact = 2.0 * (1.0 - (2.0 * PI / n as f64).cos());
    let m = single(
        Graph::ring(n, 1).unwrap(),
        Saturation::symmetric(1.0).unwrap(),
    );
    let x0 = state(n, 0.5, 8.0, 8);
    let t_end = 60.0 + 24.0 / exact;
    let r = measured(&m, &x0, t_end, 3000);
    let LinearPhase::From { t: t_lin, .. } = r.linear else {
        panic!("{:?}", r.linear)
    };
    assert!(t_lin > 0.0);
    assert_eq!(r.saturated_duration, Some(t_lin));
    let fit = r.fit.unwrap();
    assert!(
        (fit.rate / exact - 1.0).abs() < 0.02,
        "{} vs {exact}",
        fit.rate
    );
    // The times to eps increase with 1/eps.
    let ts: Vec<f64> = r.eps_times.iter().map(|e| e.t).collect();
    assert!(ts.windows(2).all(|w| w[0] <= w[1]), "{ts:?}");
    assert_eq!(r.eps_times.len(), 5);
}

#[test]
fn sparse_tails_get_a_note_not_a_rate() {
    // The auto method's exact tail records few samples without t_eval.
    let m = single(
        Graph::ring(12, 1).unwrap(),
        Saturation::symmetric(1.0).unwrap(),
    );
    let x0 = state(12, 0.1, 1.0, 9);
    let sol = solve(&m, (0.0, 400.0), &x0, &Options::default()).unwrap();
    let r = report(&m, &sol.t, &sol.y, &ReportOptions::default()).unwrap();
    if let Err(why) = &r.fit {
        assert!(why.contains("too few samples"), "{why}");
    } else {
        panic!("fitted a rate to {} samples", sol.t.len());
    }
}

#[test]
fn a_study_measures_each_case() {
    let g = Graph::ring(10, 1).unwrap();
    let exact = g.algebraic_connectivity().unwrap();
    let m = single(g, Saturation::symmetric(1.0).unwrap());
    let cases: Vec<_> = [0.0, 0.6, 0.9]
        .iter()
        .map(|&mean| study::Case {
            model: 0,
            mean,
            width: 2.0,
            seed: 1,
        })
        .collect();
    let rows = study::run(&[m], &cases, &study::StudyOptions::default(), None, None).unwrap();
    assert_eq!(rows.len(), 3);
    for r in &rows {
        assert_eq!(r.status, "finished", "{r:?}");
        assert!((r.rate / exact - 1.0).abs() < 0.02, "{r:?}");
        assert!(r.t_lin <= r.t_consensus, "{r:?}");
        // The sampled T_lin is within a sample of the proven bound or before it.
        assert!(r.t_lin <= r.linear_from + r.resolution, "{r:?}");
    }
    // Closer to the level, slower.
    assert!(rows[0].t_consensus < rows[1].t_consensus);
    assert!(rows[1].t_consensus < rows[2].t_consensus);
}
