//! Agents in `R^d`: the componentwise model against `d` scalar runs, the
//! radial model against closed forms where it has them (inside the ball,
//! and along a line through the origin), and the invariants of both.

use nalgebra::{DMatrix, DVector};
use satcons_core::batch::{run_batch, spread, BatchOptions};
use satcons_core::graph::Graph;
use satcons_core::model::vector::{VectorIntegrator, VectorOutput};
use satcons_core::model::{Model, SingleIntegrator};
use satcons_core::ode::{solve, Method, Options, Output, StopReason};
use satcons_core::saturation::{Levels, Saturation};
use satcons_core::scenario::Scenario;
use satcons_core::theory::{self, predict, Theorem};

/// Tight tolerances, kinks located (so that a run's step sequence does not
/// decide its accuracy at the saturation's corners).
fn tight(times: &[f64]) -> Options {
    let step = satcons_core::ode::StepControl {
        locate_kinks: true,
        ..Default::default()
    };
    Options {
        rtol: 1e-11,
        atol: 1e-13,
        step,
        output: Output {
            t_eval: Some(times.to_vec()),
            dense_output: false,
        },
        ..Options::default()
    }
}

fn interleave(cols: &[Vec<f64>]) -> Vec<f64> {
    let n = cols[0].len();
    (0..n)
        .flat_map(|i| cols.iter().map(move |c| c[i]))
        .collect()
}

fn max_gap(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

fn ring_with_chords() -> Graph {
    Graph::from_edges(
        6,
        &[
            (0, 1, 1.0),
            (1, 2, 2.0),
            (2, 3, 0.5),
            (3, 4, 1.0),
            (4, 5, 1.5),
            (5, 0, 1.0),
            (0, 3, 0.7),
        ],
        false,
    )
    .unwrap()
}

#[test]
fn a_componentwise_run_is_d_scalar_runs() {
    let directed = Graph::from_edges(
        5,
        &[
            (0, 1, 1.0),
            (1, 2, 2.0),
            (2, 3, 1.0),
            (3, 4, 0.5),
            (4, 0, 1.0),
            (1, 3, 1.0),
        ],
        true,
    )
    .unwrap();
    let graphs = [ring_with_chords(), directed];
    let sats = [
        Saturation::symmetric(1.0).unwrap(),
        Saturation::heterogeneous(vec![1.0, 0.6, 2.0, 1.4, 0.9, 1.1]).unwrap(),
        Saturation::smooth(Levels::Uniform(0.8)).unwrap(),
    ];
    let times: Vec<f64> = (0..=20).map(|k| k as f64).collect();
    for g in &graphs {
        let n = g.n();
        for sat in &sats {
            let sat = match sat {
                Saturation::Symmetric {
                    levels: Levels::PerAgent(v),
                } => Saturation::heterogeneous(v[..n].to_vec()).unwrap(),
                s => s.clone(),
            };
            let cols: Vec<Vec<f64>> = vec![
                (0..n).map(|i| 3.0 - 1.3 * i as f64).collect(),
                (0..n).map(|i| ((i * 5) % 7) as f64 * 0.8 - 1.0).collect(),
            ];
            let scalar = SingleIntegrator::fixed(g.clone(), sat.clone()).unwrap();
            let vector =
                VectorIntegrator::new(g.clone(), 2, VectorOutput::componentwise(sat.clone()))
                    .unwrap();
            let x0 = interleave(&cols);
            let opts = tight(&times);
            let sol = solve(&vector, (0.0, 20.0), &x0, &opts).unwrap();
            assert_eq!(sol.status, StopReason::Finished);
            // The storage W = 2 sum_i p_i sum_k Phi_i(x_ik) never rises.
            assert!(sol.invariants.storage_increase.unwrap() <= 1e-9);
            let runs: Vec<_> = cols
                .iter()
                .map(|c| solve(&scalar, (0.0, 20.0), c, &opts).unwrap())
                .collect();
            for k in 0..times.len() {
                let want = interleave(&[runs[0].state(k).to_vec(), runs[1].state(k).to_vec()]);
                let gap = max_gap(sol.state(k), &want);
                assert!(
                    gap < 1e-9,
                    "{sat:?} directed={}: t = {}: {gap}",
                    g.directed(),
                    times[k]
                );
            }
            // The theory per component is the scalar theory.
            let whole = predict(&vector.clone().into(), &x0).unwrap();
            let parts = theory::vector::predict_components(&vector, &x0)
                .unwrap()
                .unwrap();
            for (k, c) in cols.iter().enumerate() {
                // Compared as text: the limits hold NaN for open agents.
                let want = predict(&scalar.clone().into(), c).unwrap();
                assert_eq!(format!("{:?}", parts[k]), format!("{want:?}"));
            }
            let all = parts.iter().all(|p| p.consensus == Some(true));
            assert_eq!(whole.consensus == Some(true), all);
            assert_eq!(whole.decision_value, None);
            assert!(whole.reason.contains("per component"), "{}", whole.reason);
        }
    }
}

#[test]
fn per_component_predictions_decide_each_component() {
    // Component 0 has mean 0.5 (consensus with s = 1), component 1 mean 2.
    let g = Graph::path(4).unwrap();
    let m = VectorIntegrator::new(
        g,
        2,
        VectorOutput::componentwise(Saturation::symmetric(1.0).unwrap()),
    )
    .unwrap();
    let x0 = [2.0, 4.0, 0.0, 1.0, -1.0, 3.0, 1.0, 0.0];
    let parts = theory::vector::predict_components(&m, &x0)
        .unwrap()
        .unwrap();
    assert_eq!(parts[0].theorem, Some(Theorem::T3_1));
    assert_eq!(parts[0].consensus, Some(true));
    assert_eq!(parts[0].decision_value, Some(0.5));
    assert_eq!(parts[1].consensus, Some(false));
    assert_eq!(parts[1].decision_value, Some(2.0));
    assert_eq!(m.decision_values(&x0), Some(vec![0.5, 2.0]));
    let whole = theory::vector::predict(&m, &x0).unwrap();
    assert_eq!(whole.theorem, Some(Theorem::T3_1));
    assert_eq!(whole.consensus, Some(false));
    // Simulated: component 0 agrees on 0.5, component 1 does not agree.
    let sol = solve(&m, (0.0, 200.0), &x0, &Options::default()).unwrap();
    let x = sol.last();
    let c0 = m.component(x, 0).unwrap();
    let c1 = m.component(x, 1).unwrap();
    assert!(c0.iter().all(|v| (v - 0.5).abs() < 1e-5), "{c0:?}");
    let range = c1.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
        - c1.iter().cloned().fold(f64::INFINITY, f64::min);
    assert!(range > 0.5, "{c1:?}");
}

/// `exp(-(L kron I) t) x0` by the eigen-decomposition of the Laplacian,
/// one component at a time.
fn exact_flow(g: &Graph, d: usize, x0: &[f64], t: f64) -> Vec<f64> {
    let eig = g.laplacian_dense().unwrap().symmetric_eigen();
    let decay = DMatrix::from_diagonal(&eig.eigenvalues.map(|l| (-l * t).exp()));
    let prop = &eig.eigenvectors * decay * eig.eigenvectors.transpose();
    let cols: Vec<Vec<f64>> = (0..d)
        .map(|k| {
            let xk: Vec<f64> = x0.iter().skip(k).step_by(d).copied().collect();
            (&prop * DVector::from_column_slice(&xk))
                .as_slice()
                .to_vec()
        })
        .collect();
    interleave(&cols)
}

#[test]
fn agents_inside_the_linear_region_follow_the_linear_flow() {
    let g = ring_with_chords();
    let n = g.n();
    for output in [
        VectorOutput::radial(Levels::Uniform(1.0)).unwrap(),
        VectorOutput::componentwise(Saturation::symmetric(1.0).unwrap()),
    ] {
        linear_flow_case(&g, n, output);
    }
}

fn linear_flow_case(g: &Graph, n: usize, output: VectorOutput) {
    let m = VectorIntegrator::new(g.clone(), 3, output).unwrap();
    // Every ||x_i|| < 1.
    let x0: Vec<f64> = (0..3 * n)
        .map(|c| ((c * 7) % 11) as f64 / 20.0 - 0.25)
        .collect();
    assert!(x0
        .chunks(3)
        .all(|a| a.iter().map(|v| v * v).sum::<f64>() < 1.0));
    let times = [0.0, 0.5, 2.0, 7.0, 30.0];
    for method in [Method::Dopri5, Method::Auto] {
        let opts = Options {
            method,
            ..tight(&times)
        };
        let sol = solve(&m, (0.0, 30.0), &x0, &opts).unwrap();
        if method == Method::Auto {
            // Provably linear from the start: the exact propagator takes over.
            assert_eq!(sol.linear_from, Some(0.0), "{}", sol.method());
        } else {
            assert_eq!(sol.linear_from, None);
        }
        for (k, &t) in times.iter().enumerate() {
            let gap = max_gap(sol.state(k), &exact_flow(g, 3, &x0, t));
            assert!(gap < 1e-9, "{method:?} t = {t}: {gap}");
        }
    }
}

#[test]
fn radial_agents_on_a_line_are_the_scalar_clamp_along_it() {
    // x_i = a_i u with |u| = 1: ||x_i|| = |a_i|, so y_i = clamp(a_i, -s_i, s_i) u.
    let g = ring_with_chords();
    let n = g.n();
    let levels = vec![1.0, 0.5, 2.0, 0.8, 1.5, 1.2];
    let u = [0.6, -0.8];
    let a: Vec<f64> = (0..n).map(|i| 4.0 - 1.7 * i as f64).collect();
    let radial = VectorIntegrator::new(
        g.clone(),
        2,
        VectorOutput::radial(Levels::PerAgent(levels.clone())).unwrap(),
    )
    .unwrap();
    let scalar = SingleIntegrator::fixed(g, Saturation::heterogeneous(levels).unwrap()).unwrap();
    let x0: Vec<f64> = a.iter().flat_map(|&ai| u.map(|uk| ai * uk)).collect();
    let times: Vec<f64> = (0..=30).map(|k| k as f64).collect();
    let opts = tight(&times);
    let sol = solve(&radial, (0.0, 30.0), &x0, &opts).unwrap();
    let line = solve(&scalar, (0.0, 30.0), &a, &opts).unwrap();
    let mut saturated = false;
    for k in 0..times.len() {
        let ak = line.state(k);
        saturated |= ak.iter().any(|v| v.abs() > 0.5);
        let want: Vec<f64> = ak.iter().flat_map(|&ai| u.map(|uk| ai * uk)).collect();
        let gap = max_gap(sol.state(k), &want);
        assert!(gap < 1e-9, "t = {}: {gap}", times[k]);
    }
    assert!(saturated);
}

#[test]
fn a_radial_run_conserves_the_mean_and_never_raises_its_storage() {
    let directed = Graph::from_edges(
        4,
        &[
            (0, 1, 1.0),
            (1, 2, 2.0),
            (2, 3, 1.0),
            (3, 0, 0.5),
            (0, 2, 1.0),
        ],
        true,
    )
    .unwrap();
    for g in [ring_with_chords(), directed] {
        let n = g.n();
        let m = VectorIntegrator::new(
            g.clone(),
            2,
            VectorOutput::radial(Levels::Uniform(0.7)).unwrap(),
        )
        .unwrap();
        let x0: Vec<f64> = (0..2 * n)
            .map(|c| 3.0 * (((c * 13) % 9) as f64 - 4.0))
            .collect();
        let sol = solve(&m, (0.0, 40.0), &x0, &tight(&[0.0, 40.0])).unwrap();
        let p = m.invariant_weights().unwrap();
        for k in 0..2 {
            let w = |x: &[f64]| -> f64 { (0..n).map(|i| p[i] * x[i * 2 + k]).sum() };
            let (a, b) = (w(&x0), w(sol.last()));
            assert!((a - b).abs() < 1e-9 * (1.0 + a.abs()), "{k}: {a} vs {b}");
        }
        let inv = &sol.invariants;
        assert_eq!(inv.linear.len(), 2);
        assert!(inv.storage_increase.unwrap() <= 1e-9, "{inv:?}");
        assert!(inv.storage_initial.unwrap() > 0.0);
        // Radial saturation claims no order preservation and no kinks.
        assert_eq!(inv.order_violation, None);
        assert_eq!(sol.stats.nkinks, 0);
    }
}

#[test]
fn rodas_with_the_radial_jacobian_agrees_with_dormand_prince() {
    let g = ring_with_chords();
    let m = VectorIntegrator::new(
        g.clone(),
        2,
        VectorOutput::radial(Levels::Uniform(1.0)).unwrap(),
    )
    .unwrap();
    let x0: Vec<f64> = (0..12)
        .map(|c| 2.5 * (((c * 5) % 7) as f64 - 3.0))
        .collect();
    let times = [0.0, 1.0, 5.0, 20.0];
    let dp = solve(&m, (0.0, 20.0), &x0, &tight(&times)).unwrap();
    let ro = solve(
        &m,
        (0.0, 20.0),
        &x0,
        &Options {
            method: Method::Rodas,
            rtol: 1e-9,
            atol: 1e-11,
            ..tight(&times)
        },
    )
    .unwrap();
    assert!(ro.stats.njev > 0);
    for k in 0..times.len() {
        let gap = max_gap(dp.state(k), ro.state(k));
        assert!(gap < 1e-6, "t = {}: {gap}", times[k]);
    }
}

#[test]
fn batches_judge_vector_runs_by_the_largest_component_spread() {
    let g = Graph::complete(4).unwrap();
    let m: Model = VectorIntegrator::new(
        g,
        2,
        VectorOutput::componentwise(Saturation::symmetric(1.0).unwrap()),
    )
    .unwrap()
    .into();
    assert_eq!(spread(&m, &[0.0, 1.0, 3.0, 1.0, 1.0, 0.5, 2.0, 0.0]), 3.0);
    // Run 0: both means inside [-1, 1]; run 1: component 1 has mean 3.
    let x0s = [
        [0.5, -0.2, 0.1, 0.9, -0.4, 0.3, 0.2, -0.8],
        [0.5, 3.0, 0.1, 4.0, -0.4, 2.0, 0.2, 3.0],
    ]
    .concat();
    let out = run_batch(&m, &x0s, (0.0, 60.0), &BatchOptions::default()).unwrap();
    assert!(out[0].consensus && out[0].predicted == Some(true));
    assert!(!out[1].consensus && out[1].predicted == Some(false));
    // Until settled: a horizon from the per-component caps.
    let settled = BatchOptions {
        until_settled: true,
        ..BatchOptions::default()
    };
    let out = run_batch(&m, &x0s, (0.0, 0.0), &settled).unwrap();
    assert!(out[0].consensus, "{:?}", out[0]);
}

const VECTOR_SCENARIO: &str = r#"
model = "single"
dim = 2
t_span = [0.0, 40.0]
[graph]
kind = "generator"
generator = "ring"
n = 5
[saturation]
kind = "radial"
levels = 1.0
[initial]
kind = "uniform"
lo = -3.0
hi = 3.0
seed = 4
mean = 0.25
"#;

#[test]
fn scenarios_take_dim_and_radial_saturation() {
    let s = Scenario::parse(VECTOR_SCENARIO, None).unwrap();
    let Model::Vector(m) = &s.model else {
        panic!("{:?}", s.model)
    };
    assert_eq!((m.n(), m.components(), s.model.agent_dim()), (5, 2, 2));
    assert!(m.output().is_radial());
    assert_eq!(s.x0.len(), 10);
    for k in 0..2 {
        let mean = m.component(&s.x0, k).unwrap().iter().sum::<f64>() / 5.0;
        assert!((mean - 0.25).abs() < 1e-12, "{mean}");
    }
    let sol = solve(&s.model, s.t_span, &s.x0, &s.options).unwrap();
    assert!(spread(&s.model, sol.last()) < 1e-3);
    // A componentwise one.
    let comp = VECTOR_SCENARIO.replace("\"radial\"", "\"symmetric\"");
    let s = Scenario::parse(&comp, None).unwrap();
    assert!(matches!(&s.model, Model::Vector(m) if !m.output().is_radial()));

    let problems = |src: &str| Scenario::parse(src, None).unwrap_err().to_string();
    let e = problems(&VECTOR_SCENARIO.replace("dim = 2\n", ""));
    assert!(e.contains("needs dim >= 2"), "{e}");
    let e = problems(&VECTOR_SCENARIO.replace("model = \"single\"", "model = \"double\""));
    assert!(e.contains("model = \"single\""), "{e}");
    let e = problems(&VECTOR_SCENARIO.replace("dim = 2", "dim = 0"));
    assert!(e.contains("dim must be a positive integer"), "{e}");
    let e = problems(&comp.replace("dim = 2", "dim = 0"));
    assert!(e.contains("dim"), "{e}");
    let e = problems(&VECTOR_SCENARIO.replace("levels = 1.0", "levels = -1.0"));
    assert!(e.contains("saturation.levels"), "{e}");
    let e = problems(&VECTOR_SCENARIO.replace("dim = 2", "dim = 100000000000000"));
    assert!(
        e.contains("memory budget") || e.contains("not supported"),
        "{e}"
    );
    let e = problems(&VECTOR_SCENARIO.replace("mean = 0.25", "velocity_mean = 0.25"));
    assert!(e.contains("velocity_mean"), "{e}");
}

/// Each problem at its own key: radii for another number of agents at
/// `saturation.levels` (not `dim`), and a `dim` below 1, in either
/// saturation, as "positive" once.
#[test]
fn scenario_problems_name_their_own_key() {
    let problems = |src: &str| Scenario::parse(src, None).unwrap_err().to_string();
    let e = problems(&VECTOR_SCENARIO.replace("levels = 1.0", "levels = [1.0, 2.0]"));
    assert!(e.contains("key 'saturation.levels'"), "{e}");
    assert!(e.contains("length 2, expected 5"), "{e}");
    assert!(!e.contains("key 'dim'"), "{e}");
    let comp = VECTOR_SCENARIO.replace("\"radial\"", "\"symmetric\"");
    let e = problems(&comp.replace("levels = 1.0", "levels = [1.0, 2.0]"));
    assert!(
        e.contains("key 'saturation.levels'") && !e.contains("key 'dim'"),
        "{e}"
    );
    for src in [&VECTOR_SCENARIO, &comp.as_str()] {
        for bad in ["-1", "0"] {
            let e = problems(&src.replace("dim = 2", &format!("dim = {bad}")));
            assert!(e.contains("1 problem"), "{e}");
            assert!(
                e.contains(&format!(
                    "positive integer (the components of each agent), got {bad}"
                )),
                "{e}"
            );
            assert!(!e.contains("non-negative") && !e.contains("usize"), "{e}");
        }
    }
}

/// A componentwise report is the scalar reports of its components put
/// together: its spread the largest of theirs (so its times to `eps` and
/// `T_lin` the latest of theirs), and, where one component's spread is the
/// largest at every sample, that component's fitted rate.
#[test]
fn convergence_reports_of_componentwise_runs_are_the_scalar_ones_combined() {
    use satcons_core::convergence::{report, LinearPhase, ReportOptions};
    let g = ring_with_chords();
    let sat = Saturation::heterogeneous(vec![1.0, 0.6, 2.0, 1.4, 0.9, 1.1]).unwrap();
    let m = Model::from(
        VectorIntegrator::new(g.clone(), 2, VectorOutput::componentwise(sat.clone())).unwrap(),
    );
    let scalar = Model::from(SingleIntegrator::fixed(g.clone(), sat).unwrap());
    // Component 0 saturates; component 1 is a tenth of it, inside every
    // linear interval, so its spread stays below component 0's.
    let c0 = [3.0, -2.5, 4.0, 0.5, -1.0, -3.5];
    let c1: Vec<f64> = c0.iter().map(|v| 0.1 * v).collect();
    let x0 = interleave(&[c0.to_vec(), c1.clone()]);
    let times: Vec<f64> = (0..=300).map(|k| k as f64 * 0.1).collect();
    let o = tight(&times);
    let sol = solve(&m, (0.0, 30.0), &x0, &o).unwrap();
    let ro = ReportOptions {
        accuracy: Some((o.rtol, o.atol)),
        ..ReportOptions::default()
    };
    let r = report(&m, &sol.t, &sol.y, &ro).unwrap();
    let parts: Vec<_> = (0..2)
        .map(|k| {
            let y: Vec<f64> = sol.y.iter().skip(k).step_by(2).copied().collect();
            report(&scalar, &sol.t, &y, &ro).unwrap()
        })
        .collect();
    assert!(r.quantity.contains("components"));
    let largest =
        |f: &dyn Fn(&satcons_core::convergence::Report) -> f64| f(&parts[0]).max(f(&parts[1]));
    assert_eq!(r.initial_spread, largest(&|p| p.initial_spread));
    assert_eq!(r.final_spread, largest(&|p| p.final_spread));
    for e in &r.eps_times {
        let want = parts
            .iter()
            .map(|p| p.eps_times.iter().find(|q| q.eps == e.eps).unwrap().sample)
            .max();
        assert_eq!(Some(e.sample), want, "eps = {}", e.eps);
    }
    let sample = |l: &LinearPhase| match *l {
        LinearPhase::From { sample, .. } => sample,
        _ => panic!("{l:?}"),
    };
    assert_eq!(
        sample(&r.linear),
        sample(&parts[0].linear).max(sample(&parts[1].linear))
    );
    assert!(sample(&r.linear) > 0, "component 0 starts saturated");
    // Component 0 dominates at every sample: its fit is the report's.
    let range = |k: usize, j: usize| {
        let v: Vec<f64> = sol.y[j * 12..(j + 1) * 12]
            .iter()
            .skip(k)
            .step_by(2)
            .copied()
            .collect();
        v.iter().copied().fold(f64::NEG_INFINITY, f64::max)
            - v.iter().copied().fold(f64::INFINITY, f64::min)
    };
    assert!((0..sol.t.len()).all(|j| range(0, j) >= range(1, j)));
    let (f, f0) = (r.fit.as_ref().unwrap(), parts[0].fit.as_ref().unwrap());
    assert_eq!(f, f0);
    // The theory's rate is the graph's lambda_2, as for each component.
    let l2 = g.algebraic_connectivity().unwrap();
    let reference = r.reference.as_ref().unwrap();
    assert_eq!(reference.value, Some(l2));
    assert!((f.rate / l2 - 1.0).abs() < 0.02, "{} vs {l2}", f.rate);
}

/// A radial report's `T_lin` is the first sample from which every
/// `||x_i|| <= s_i`, found here from the samples directly; the smooth
/// componentwise map has no linear region.
#[test]
fn convergence_reports_of_radial_runs_time_the_ball() {
    use satcons_core::convergence::{report, LinearPhase, ReportOptions};
    let g = ring_with_chords();
    let levels = vec![1.0, 0.8, 1.5, 1.2, 0.9, 1.1];
    let out = VectorOutput::radial(Levels::PerAgent(levels.clone())).unwrap();
    let m = Model::from(VectorIntegrator::new(g.clone(), 2, out).unwrap());
    let x0 = [
        3.0, 0.5, -2.0, 1.0, 0.2, -2.5, 1.0, 1.0, -1.5, 0.0, 0.5, 2.0,
    ];
    let times: Vec<f64> = (0..=200).map(|k| k as f64 * 0.1).collect();
    let sol = solve(&m, (0.0, 20.0), &x0, &tight(&times)).unwrap();
    let r = report(&m, &sol.t, &sol.y, &ReportOptions::default()).unwrap();
    let inside = |j: usize| {
        (0..6).all(|i| {
            let (a, b) = (sol.y[j * 12 + 2 * i], sol.y[j * 12 + 2 * i + 1]);
            a.hypot(b) <= levels[i]
        })
    };
    let first = (0..sol.t.len())
        .rev()
        .take_while(|&j| inside(j))
        .last()
        .unwrap();
    assert!(first > 0);
    assert_eq!(
        r.linear,
        LinearPhase::From {
            t: sol.t[first],
            sample: first,
            resolution: sol.t[first] - sol.t[first - 1]
        }
    );
    let comp_spread = |j: usize| {
        (0..2)
            .map(|k| {
                let v: Vec<f64> = (0..6).map(|i| sol.y[j * 12 + 2 * i + k]).collect();
                v.iter().copied().fold(f64::NEG_INFINITY, f64::max)
                    - v.iter().copied().fold(f64::INFINITY, f64::min)
            })
            .fold(0.0, f64::max)
    };
    assert_eq!(r.initial_spread, comp_spread(0));
    assert_eq!(r.final_spread, comp_spread(sol.t.len() - 1));
    let smooth = VectorOutput::componentwise(Saturation::smooth(Levels::Uniform(1.0)).unwrap());
    let m = Model::from(VectorIntegrator::new(g, 2, smooth).unwrap());
    let sol = solve(&m, (0.0, 5.0), &x0, &tight(&times[..51])).unwrap();
    let r = report(&m, &sol.t, &sol.y, &ReportOptions::default()).unwrap();
    assert_eq!(r.linear, LinearPhase::NoRegion);
}
