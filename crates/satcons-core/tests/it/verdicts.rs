//! Verdicts against the theorem's prediction, on both sides of the
//! boundary: double integrators (Theorem 5.1), spreads resolved at their own
//! scale, loose tolerances, and runs without a span that end once settled.

use satcons_core::batch::solve_until_settled;
use satcons_core::graph::Graph;
use satcons_core::model::{DoubleIntegrator, Model, SingleIntegrator};
use satcons_core::ode::{solve, Options};
use satcons_core::rng::Draw;
use satcons_core::saturation::Saturation;
use satcons_core::theory::predict;
use satcons_core::verdict::{judge_solution, Verdict};

fn double(g: Graph) -> Model {
    DoubleIntegrator::new(g, Saturation::symmetric(1.0).unwrap())
        .unwrap()
        .into()
}

fn single(g: Graph) -> Model {
    SingleIntegrator::fixed(g, Saturation::symmetric(1.0).unwrap())
        .unwrap()
        .into()
}

/// Positions and velocities uniform in (-5, 5), the velocities shifted to
/// the mean `v_mean`.
fn start(n: usize, seed: u64, v_mean: f64) -> Vec<f64> {
    let mut rng = Draw::new(seed);
    let mut x: Vec<f64> = (0..2 * n).map(|_| rng.uniform_in(-5.0, 5.0)).collect();
    let shift = v_mean - x[n..].iter().sum::<f64>() / n as f64;
    x[n..].iter_mut().for_each(|v| *v += shift);
    x
}

fn verdict_until_settled(m: &Model, x0: &[f64]) -> (Verdict, String, f64) {
    let run = solve_until_settled(m, x0, 0.0, &Options::default()).unwrap();
    (
        run.judgement.verdict,
        run.judgement.reason,
        run.solution.t_final,
    )
}

#[test]
fn double_integrators_are_judged_as_the_theorem_predicts_on_both_sides_of_the_level() {
    let m = double(Graph::erdos_renyi(12, 0.4, 2).unwrap());
    for seed in 0..3 {
        for v_mean in [1.01, 0.99, -1.02, 1.003] {
            let x0 = start(12, seed, v_mean);
            let predicted = predict(&m, &x0).unwrap().consensus.unwrap();
            assert_eq!(predicted, v_mean.abs() <= 1.0);
            let (v, why, _) = verdict_until_settled(&m, &x0);
            assert_eq!(
                v.decided(),
                Some(predicted),
                "seed {seed}, mean v0 {v_mean}: {why}"
            );
            if !predicted {
                assert!(why.contains("periods of the slowest mode"), "{why}");
            }
        }
    }
}

#[test]
fn an_oscillation_is_not_judged_before_it_has_shown_several_periods() {
    let m = double(Graph::erdos_renyi(12, 0.4, 2).unwrap());
    let x0 = start(12, 0, 1.01);
    let sol = solve(&m, (0.0, 5.0), &x0, &Options::default()).unwrap();
    let j = judge_solution(&m, &sol, (1e-6, 1e-9), None, false).unwrap();
    assert_eq!(j.verdict, Verdict::Undecided, "{}", j.reason);
    assert!(
        j.reason.contains("periods of the slowest mode"),
        "{}",
        j.reason
    );
}

#[test]
fn agents_at_rest_far_from_zero_and_apart_are_no_consensus() {
    // Every agent saturated at +1: the outputs agree, nothing moves, and the
    // positions stay 30 apart around 1e6.
    let m = single(Graph::path(3).unwrap());
    let x0 = [1e6, 1e6 + 30.0, 1e6 + 10.0];
    let sol = solve(&m, (0.0, 10.0), &x0, &Options::default()).unwrap();
    let j = judge_solution(&m, &sol, (1e-6, 1e-9), None, false).unwrap();
    assert_eq!(predict(&m, &x0).unwrap().consensus, Some(false));
    assert_eq!(j.verdict, Verdict::NoConsensus, "{}", j.reason);
    assert!(j.tol < 1e-2, "{}", j.tol);
}

#[test]
fn a_loose_rtol_never_calls_a_spread_consensus_that_it_cannot_resolve() {
    let m = single(Graph::erdos_renyi(50, 0.08, 1135).unwrap());
    let mut rng = Draw::new(7);
    let mut x0: Vec<f64> = (0..50).map(|_| rng.uniform_in(-5.0, 5.0)).collect();
    let shift = 2.0 - x0.iter().sum::<f64>() / 50.0;
    x0.iter_mut().for_each(|x| *x += shift); // mean 2 > s = 1: no consensus
    assert_eq!(predict(&m, &x0).unwrap().consensus, Some(false));
    for rtol in [1e-2, 2e-2, 5e-2] {
        let o = Options {
            rtol,
            ..Options::default()
        };
        let sol = solve(&m, (0.0, 200.0), &x0, &o).unwrap();
        let j = judge_solution(&m, &sol, (rtol, o.atol), None, false).unwrap();
        assert_eq!(j.verdict, Verdict::NoConsensus, "rtol {rtol}: {}", j.reason);
    }
    // A consensus run at a loose rtol is undecided, and says why.
    let mut y0 = x0.clone();
    y0.iter_mut().for_each(|x| *x -= 1.8); // mean 0.2
    let o = Options {
        rtol: 1e-2,
        ..Options::default()
    };
    let sol = solve(&m, (0.0, 200.0), &y0, &o).unwrap();
    let j = judge_solution(&m, &sol, (1e-2, o.atol), None, false).unwrap();
    assert_eq!(j.verdict, Verdict::Undecided, "{}", j.reason);
    assert!(j.reason.contains("too loose"), "{}", j.reason);
}

#[test]
fn a_run_without_a_span_ends_within_a_few_time_constants_of_settling() {
    // lambda_2 of a 6-ring is 1: a time constant of 1.
    let m = single(Graph::ring(6, 1).unwrap());
    let x0 = [3.0, -2.0, 0.5, 1.0, -1.5, 0.2];
    let run = solve_until_settled(&m, &x0, 0.0, &Options::default()).unwrap();
    assert_eq!(
        run.judgement.verdict,
        Verdict::Consensus,
        "{}",
        run.judgement.reason
    );
    let s = run.settling.as_ref().expect("decided well before the cap");
    assert!(run.solution.t_final <= s.decided_at + 3.0, "{s:?}");
    assert!(run.solution.t_final < 40.0, "{}", run.solution.t_final);
    assert!(run.message().contains("settled"), "{}", run.message());
}
