//! Directed schedules and double integrators on schedules: the fixed
//! directed graph bit for bit, matrix exponentials, the balanced average,
//! and what the theory and the monitors say.

use nalgebra::{DMatrix, DVector};
use satcons_core::graph::Graph;
use satcons_core::model::{DoubleIntegrator, Model, SingleIntegrator};
use satcons_core::ode::{solve, solve_rkc, Method, OdeSystem, Options, StepControl};
use satcons_core::saturation::Saturation;
use satcons_core::schedule::{Schedule, Segment, WeightLaw};
use satcons_core::theory::predict;
use satcons_core::Error;

fn c(a: f64) -> WeightLaw {
    WeightLaw::Const { a }
}

fn sine(offset: f64, amplitude: f64, omega: f64, phase: f64) -> WeightLaw {
    WeightLaw::Sine {
        offset,
        amplitude,
        omega,
        phase,
    }
}

fn seg(duration: f64, edges: Vec<(usize, usize, WeightLaw)>) -> Segment {
    Segment { duration, edges }
}

fn tight() -> Options {
    Options {
        rtol: 1e-11,
        atol: 1e-13,
        ..Options::default()
    }
}

/// Edges of a strongly connected, unbalanced digraph, out of order.
const DIGRAPH: [(usize, usize, f64); 7] = [
    (3, 0, 1.5),
    (0, 1, 2.0),
    (2, 3, 0.5),
    (1, 2, 1.0),
    (0, 2, 1.0),
    (4, 3, 0.75),
    (3, 4, 3.0),
];

fn one_segment(edges: &[(usize, usize, f64)]) -> Schedule {
    let e = edges.iter().map(|&(i, j, w)| (i, j, c(w))).collect();
    Schedule::new_directed(5, vec![seg(7.0, e)], false).unwrap()
}

#[test]
fn one_constant_segment_is_the_fixed_directed_graph_bit_for_bit() {
    let g = Graph::from_edges(5, &DIGRAPH, true).unwrap();
    let s = one_segment(&DIGRAPH);
    let x0 = [2.5, -1.0, 0.3, 1.7, -2.2];
    for sat in [
        Saturation::symmetric(1.0).unwrap(),
        Saturation::heterogeneous(vec![0.5, 1.0, 1.5, 2.0, 0.8]).unwrap(),
        Saturation::Identity,
    ] {
        let fixed = SingleIntegrator::fixed(g.clone(), sat.clone()).unwrap();
        let switching = SingleIntegrator::switching(s.clone(), sat.clone()).unwrap();
        // A fixed graph also gives its kinks' Jacobian columns, which
        // correct crossings (a schedule gives none): bit for bit where
        // kinks are not located, and within the tolerance where they are.
        let plain = Options {
            step: StepControl {
                locate_kinks: false,
                ..StepControl::default()
            },
            ..Options::default()
        };
        let a = solve(&fixed, (0.0, 30.0), &x0, &plain).unwrap();
        let b = solve(&switching, (0.0, 30.0), &x0, &plain).unwrap();
        assert!(a.t.len() > 20);
        assert_eq!(a.t, b.t);
        assert_eq!(a.y, b.y);
        assert_eq!(a.stats, b.stats);
        let opts = Options::default();
        let a = solve(&fixed, (0.0, 30.0), &x0, &opts).unwrap();
        let b = solve(&switching, (0.0, 30.0), &x0, &opts).unwrap();
        let gap = crate::problems::max_diff(a.last(), b.last());
        assert!(gap < 10.0 * opts.rtol * 2.5, "{gap:e}");
    }
    // The same for double integrators.
    let sat = Saturation::symmetric(0.6).unwrap();
    let fixed = DoubleIntegrator::new(g, sat.clone()).unwrap();
    let switching = DoubleIntegrator::switching(s, sat).unwrap();
    let x0 = [2.5, -1.0, 0.3, 1.7, -2.2, 0.4, -0.9, 1.2, 0.0, 0.6];
    let a = solve(&fixed, (0.0, 30.0), &x0, &Options::default()).unwrap();
    let b = solve(&switching, (0.0, 30.0), &x0, &Options::default()).unwrap();
    assert!(a.t.len() > 20);
    assert_eq!((a.t, a.y), (b.t, b.y));
}

#[test]
fn the_edge_direction_is_the_fixed_graphs() {
    // Agent 0 listens to agent 1: only x_0 moves, towards y_1.
    let s = Schedule::new_directed(2, vec![seg(1.0, vec![(0, 1, c(2.0))])], false).unwrap();
    let m = SingleIntegrator::switching(s, Saturation::symmetric(1.0).unwrap()).unwrap();
    let mut dx = [0.0; 2];
    m.rhs(0.0, &[0.25, 3.0], &mut dx);
    assert_eq!(dx, [2.0 * (1.0 - 0.25), 0.0]);
    let g = Graph::from_edges(2, &[(0, 1, 2.0)], true).unwrap();
    let mut fx = [0.0; 2];
    SingleIntegrator::fixed(g, Saturation::symmetric(1.0).unwrap())
        .unwrap()
        .rhs(0.0, &[0.25, 3.0], &mut fx);
    assert_eq!(dx, fx);
}

/// `L` of directed constant edges (`a_ij = w`, row sums on the diagonal).
fn laplacian(n: usize, edges: &[(usize, usize, f64)]) -> DMatrix<f64> {
    let mut l = DMatrix::zeros(n, n);
    for &(i, j, w) in edges {
        l[(i, j)] -= w;
        l[(i, i)] += w;
    }
    l
}

#[test]
fn constant_segments_in_the_linear_region_compose_matrix_exponentials() {
    let e0 = [(0, 1, 1.0), (1, 2, 0.5), (3, 2, 2.0)];
    let e1 = [(2, 0, 1.5), (1, 3, 1.0), (0, 3, 0.25)];
    let as_laws = |e: &[(usize, usize, f64)]| e.iter().map(|&(i, j, w)| (i, j, c(w))).collect();
    let s = Schedule::new_directed(
        4,
        vec![seg(1.25, as_laws(&e0)), seg(0.75, as_laws(&e1))],
        true,
    )
    .unwrap();
    assert!(!s.is_balanced());
    // Levels above every state: the flow is linear throughout.
    let m = SingleIntegrator::switching(s, Saturation::symmetric(10.0).unwrap()).unwrap();
    let x0 = [1.0, -2.0, 0.5, 3.0];
    let t_end = 5.0; // two periods and a half: ends inside segment 0
    let sol = solve(&m, (0.0, t_end), &x0, &tight()).unwrap();
    let (p0, p1) = (
        (-laplacian(4, &e0) * 1.25).exp(),
        (-laplacian(4, &e1) * 0.75).exp(),
    );
    let mut x = DVector::from_column_slice(&x0);
    for _ in 0..2 {
        x = &p1 * (&p0 * x);
    }
    x = (-laplacian(4, &e0) * 1.0).exp() * x;
    let err = (DVector::from_column_slice(sol.last()) - &x).amax();
    assert!(err < 1e-9, "{err}: {:?} vs {x}", sol.last());
    // The plain sum moves: a directed schedule conserves no average.
    let drift = (sol.last().iter().sum::<f64>() - x0.iter().sum::<f64>()).abs();
    assert!(drift > 0.1, "{drift}");
}

/// A directed 6-ring one way with constant weights, then the other way with
/// a balanced sinusoid, then a balanced pair of 3-cycles.
fn balanced() -> Schedule {
    let ring = |k: usize, law| (k, (k + 1) % 6, law);
    let back = |k: usize, law| ((k + 1) % 6, k, law);
    let w = sine(1.5, 1.0, 2.0, 0.3);
    Schedule::new_directed(
        6,
        vec![
            seg(1.0, (0..6).map(|k| ring(k, c(2.0))).collect()),
            seg(1.5, (0..6).map(|k| back(k, w)).collect()),
            seg(
                0.5,
                vec![
                    (0, 2, c(1.0)),
                    (2, 4, c(1.0)),
                    (4, 0, c(1.0)),
                    (1, 3, c(0.5)),
                    (3, 5, c(0.5)),
                    (5, 1, c(0.5)),
                ],
            ),
        ],
        true,
    )
    .unwrap()
}

#[test]
fn a_balanced_directed_schedule_conserves_the_average_and_the_monitors_say_so() {
    let s = balanced();
    assert!(s.directed() && s.is_balanced());
    let m = SingleIntegrator::switching(s, Saturation::symmetric(1.0).unwrap()).unwrap();
    assert_eq!(m.invariant_weights(), Some(&[1.0; 6][..]));
    let inv = m.linear_invariants();
    assert_eq!(inv.len(), 1);
    assert_eq!(inv[0].name, "sum x");
    let x0 = [3.0, -2.0, 0.5, 1.0, -1.5, 0.2];
    let mean0 = x0.iter().sum::<f64>() / 6.0;
    let sol = solve(&m, (0.0, 60.0), &x0, &Options::default()).unwrap();
    let report = &sol.invariants;
    assert_eq!(report.linear.len(), 1);
    let (name, abs, rel) = &report.linear[0];
    assert_eq!(name, "sum x");
    assert!(*rel < 1e-14 && *abs < 1e-13, "{abs} {rel}");
    let mean = sol.last().iter().sum::<f64>() / 6.0;
    assert!((mean - mean0).abs() < 1e-14, "{mean} vs {mean0}");
    // W = 2 sum Phi(x_i) never rises (balanced at every instant).
    assert!(report.storage_increase.unwrap() < 1e-9);
    assert!(report.order_violation.unwrap() < 1e-12);
    // |mean x0| = 0.0333 < 1: the run reaches consensus on it, though no
    // theorem says so.
    assert!(sol.last().iter().all(|x| (x - mean0).abs() < 1e-5));
    let model: Model = m.into();
    assert_eq!(model.decision_value(&x0), Some(mean0));
    let p = predict(&model, &x0).unwrap();
    assert_eq!((p.theorem, p.consensus), (None, None));
    assert!((p.decision_value.unwrap() - mean0).abs() <= 1e-16);
    assert!(
        p.reason.contains("plain average is invariant"),
        "{}",
        p.reason
    );
    assert!(p.reason.contains("no theorem is proven"), "{}", p.reason);
}

#[test]
fn the_energy_balance_of_a_balanced_schedule_closes() {
    // One balanced segment with moving weights (no switch, where the
    // monitor's Simpson rule would straddle two dissipation laws): the
    // dissipation sum_ij a_ij(t) (y_i - y_j)^2 integrates to the fall of W.
    let w = sine(1.5, 1.0, 2.0, 0.3);
    let edges = (0..5)
        .map(|k| (k, (k + 1) % 5, w))
        .chain((0..5).map(|k| (k, (k + 2) % 5, c(0.5))))
        .collect();
    let s = Schedule::new_directed(5, vec![seg(1.0, edges)], false).unwrap();
    assert!(s.is_balanced());
    let m = SingleIntegrator::switching(s, Saturation::symmetric(0.7).unwrap()).unwrap();
    let x0 = [2.0, -1.0, 0.4, 1.1, -0.3];
    let mut opts = tight();
    opts.monitor.energy_balance = true;
    let sol = solve(&m, (0.0, 12.0), &x0, &opts).unwrap();
    let w0 = sol.invariants.storage_initial.unwrap();
    let residual = sol.invariants.energy_residual.unwrap();
    assert!(residual.abs() < 1e-7 * w0, "{residual} of {w0}");
    // Counting each directed edge twice, as an undirected one, would not close.
    let fall = w0 - m.storage(12.0, sol.last()).unwrap();
    assert!(fall > 0.5 * w0, "{fall} of {w0}");
}

#[test]
fn an_unbalanced_directed_schedule_has_no_invariant_to_drift_from() {
    let s = Schedule::new_directed(
        3,
        vec![
            seg(1.0, vec![(0, 1, c(1.0)), (1, 2, c(1.0))]),
            seg(1.0, vec![(2, 0, sine(1.0, 0.5, 1.0, 0.0))]),
        ],
        true,
    )
    .unwrap();
    assert!(!s.is_balanced());
    let m = SingleIntegrator::switching(s.clone(), Saturation::symmetric(1.0).unwrap()).unwrap();
    assert_eq!(m.invariant_weights(), None);
    assert!(m.linear_invariants().is_empty());
    assert_eq!(m.storage(0.0, &[1.0, 0.0, -1.0]), None);
    let x0 = [3.0, 0.0, -1.0];
    let sol = solve(&m, (0.0, 20.0), &x0, &Options::default()).unwrap();
    assert!(sol.invariants.linear.is_empty());
    assert_eq!(sol.invariants.storage_increase, None);
    // Homogeneous levels: the order bounds hold on any nonnegative weights.
    assert!(sol.invariants.order_violation.unwrap() < 1e-12);
    let model: Model = m.into();
    assert_eq!(model.decision_value(&x0), None);
    let p = predict(&model, &x0).unwrap();
    assert_eq!(
        (p.theorem, p.consensus, p.decision_value),
        (None, None, None)
    );
    assert!(
        p.reason
            .contains("the weighted average is not invariant on a time-varying directed graph"),
        "{}",
        p.reason
    );
    // The order bounds are not claimed for heterogeneous levels.
    let het =
        SingleIntegrator::switching(s, Saturation::heterogeneous(vec![1.0, 2.0, 3.0]).unwrap())
            .unwrap();
    assert_eq!(het.order_range(), None);
}

/// Central differences of the right-hand side, column by column.
fn assert_jacobian(sys: &dyn OdeSystem, t: f64, x: &[f64]) {
    let n = x.len();
    let j = DMatrix::from(&sys.jacobian(t, x).unwrap());
    let (mut up, mut down) = (vec![0.0; n], vec![0.0; n]);
    for col in 0..n {
        let h = 1e-6;
        let mut z = x.to_vec();
        z[col] = x[col] + h;
        sys.rhs(t, &z, &mut up);
        z[col] = x[col] - h;
        sys.rhs(t, &z, &mut down);
        for r in 0..n {
            let fd = (up[r] - down[r]) / (2.0 * h);
            assert!(
                (j[(r, col)] - fd).abs() < 1e-7,
                "({r}, {col}) at t = {t}: {} vs {fd}",
                j[(r, col)]
            );
        }
    }
    // Every eigenvalue lies within the bound a Chebyshev method sizes its
    // stages from (a bound on the modulus: the spectrum is complex). The
    // spectral radius is at most ||J^k||^(1/k) for every k.
    let rho = sys.spectral_radius(t).unwrap();
    let mut power = j.clone();
    for _ in 0..7 {
        power = &power * &power;
    }
    let upper = power.norm().powf(1.0 / 128.0);
    assert!(upper <= rho, "{upper} above {rho}");
}

#[test]
fn jacobians_match_differences_and_the_spectral_bound() {
    let sat = Saturation::symmetric(1.0).unwrap();
    let single = SingleIntegrator::switching(balanced(), sat.clone()).unwrap();
    let x = [-2.0, 0.5, 0.9, -0.25, 1.7, 0.1];
    for t in [0.3, 1.7, 2.8] {
        assert_jacobian(&single, t, &x);
    }
    let xv: Vec<f64> = (0..12)
        .map(|k| [-2.0, 0.5, 0.9, -0.25, 1.7, -0.6, 0.3][k % 7])
        .collect();
    for s in [balanced(), Schedule::paper_section_6_2()] {
        let n = s.n();
        let d = DoubleIntegrator::switching(s, sat.clone()).unwrap();
        for t in [0.3, 1.7, 2.8, 7.5] {
            assert_jacobian(&d, t, &xv[..2 * n]);
        }
    }
}

#[test]
fn rkc_and_rodas_agree_with_dopri5_on_a_directed_schedule() {
    let m = SingleIntegrator::switching(balanced(), Saturation::symmetric(1.0).unwrap()).unwrap();
    let x0 = [3.0, -2.0, 0.5, 1.0, -1.5, 0.2];
    let reference = solve(&m, (0.0, 8.0), &x0, &tight()).unwrap();
    let loose = Options {
        rtol: 1e-7,
        atol: 1e-9,
        ..Options::default()
    };
    let rkc = solve_rkc(&m, (0.0, 8.0), &x0, &loose).unwrap();
    let rodas = solve(
        &m,
        (0.0, 8.0),
        &x0,
        &Options {
            method: Method::Rodas,
            ..loose.clone()
        },
    )
    .unwrap();
    for sol in [rkc, rodas] {
        let err = sol
            .last()
            .iter()
            .zip(reference.last())
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(err < 1e-4, "{}: {err}", sol.integrator);
    }
}

#[test]
fn double_integrators_on_an_undirected_schedule_keep_their_invariants() {
    let s = Schedule::paper_section_6_2();
    let d = DoubleIntegrator::switching(s.clone(), Saturation::symmetric(1.0).unwrap()).unwrap();
    let names: Vec<_> = d.linear_invariants().into_iter().map(|l| l.name).collect();
    assert_eq!(names, ["sum v", "sum x - t sum v"]);
    assert_eq!(d.storage(0.0, &[0.0; 8]), None);
    assert_eq!(d.breakpoints(0.0, 12.0).unwrap(), vec![3.0, 6.0, 10.0]);
    let x0 = [1.0, -1.0, 0.5, 2.0, 0.8, -0.4, 0.1, 0.3];
    let sol = solve(&d, (0.0, 25.0), &x0, &Options::default()).unwrap();
    for (name, _, rel) in &sol.invariants.linear {
        assert!(*rel < 1e-13, "{name}: {rel}");
    }
    // v' = -L(t) (x + sigma(v)) by hand, at a time in each segment.
    let mut dx = [0.0; 8];
    let x: [f64; 8] = [0.2, -0.7, 1.4, 0.0, 1.5, -0.3, 0.6, -2.0];
    let z = |j: usize| x[j] + x[4 + j].clamp(-1.0, 1.0);
    for (t, i, j, w) in [(1.0, 0, 1, 3.0 + 1f64.sin()), (4.0, 0, 2, 2.0 - 4f64.cos())] {
        d.rhs(t, &x, &mut dx);
        assert_eq!(&dx[..4], &x[4..]);
        assert!((dx[4 + i] - w * (z(j) - z(i))).abs() < 1e-14);
        assert!((dx[4 + j] + w * (z(j) - z(i))).abs() < 1e-14);
    }
    let model: Model = d.into();
    let p = predict(&model, &x0).unwrap();
    assert_eq!((p.theorem, p.consensus), (None, None));
    assert!(p
        .reason
        .contains("Theorem 5.1 covers double integrators on a fixed graph"));
    assert!((p.decision_value.unwrap() - 0.2).abs() < 1e-15);
    assert_eq!(model.breakpoints(0.0, 7.0).unwrap(), vec![3.0, 6.0]);
}

#[test]
fn double_integrators_on_an_unbalanced_directed_schedule_have_no_invariant() {
    let s = Schedule::new_directed(
        3,
        vec![seg(1.0, vec![(0, 1, c(1.0)), (1, 2, c(1.0))])],
        true,
    )
    .unwrap();
    let d = DoubleIntegrator::switching(s, Saturation::symmetric(1.0).unwrap()).unwrap();
    assert!(d.linear_invariants().is_empty());
    let x0 = [0.0, 1.0, 2.0, 0.5, -0.5, 0.25];
    let model: Model = d.into();
    assert_eq!(model.decision_value(&x0), None);
    let p = predict(&model, &x0).unwrap();
    assert_eq!(p.decision_value, None);
    assert!(p.reason.contains("not invariant"), "{}", p.reason);
    // Balanced: both invariants, and the mean velocity as the value.
    let d = DoubleIntegrator::switching(balanced(), Saturation::symmetric(1.0).unwrap()).unwrap();
    assert_eq!(d.linear_invariants().len(), 2);
    let x0: Vec<f64> = (0..12).map(|k| k as f64 * 0.25 - 1.0).collect();
    let sol = solve(&d, (0.0, 10.0), &x0, &Options::default()).unwrap();
    for (name, _, rel) in &sol.invariants.linear {
        assert!(*rel < 1e-13, "{name}: {rel}");
    }
}

#[test]
fn serialised_forms_keep_the_old_ones_and_round_trip() {
    let old = toml::to_string(&Schedule::paper_section_6_2()).unwrap();
    assert!(!old.contains("directed"), "{old}");
    let s = balanced();
    let text = toml::to_string(&s).unwrap();
    assert!(text.contains("directed = true"), "{text}");
    assert_eq!(toml::from_str::<Schedule>(&text).unwrap(), s);
    let fixed: Model = DoubleIntegrator::new(Graph::path(3).unwrap(), Saturation::Identity)
        .unwrap()
        .into();
    let text = toml::to_string(&fixed).unwrap();
    assert!(
        text.contains("graph") && !text.contains("schedule"),
        "{text}"
    );
    assert_eq!(toml::from_str::<Model>(&text).unwrap(), fixed);
    let switching: Model = DoubleIntegrator::switching(s, Saturation::Identity)
        .unwrap()
        .into();
    let text = toml::to_string(&switching).unwrap();
    assert!(!text.contains("graph"), "{text}");
    assert_eq!(toml::from_str::<Model>(&text).unwrap(), switching);
    // Neither: refused, naming it.
    let e = toml::from_str::<Model>("kind = \"double\"\n[saturation]\nkind = \"identity\"\n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("exactly one of a graph or a schedule"), "{e}");
}

#[test]
fn bad_directed_schedules_are_refused_naming_the_fault() {
    let one = |edges| Schedule::new_directed(3, vec![seg(1.0, edges)], false);
    // (i, j) and (j, i) are two directed edges, one undirected edge twice.
    assert!(one(vec![(0, 1, c(1.0)), (1, 0, c(1.0))]).is_ok());
    assert!(matches!(
        Schedule::new(
            3,
            vec![seg(1.0, vec![(0, 1, c(1.0)), (1, 0, c(1.0))])],
            false
        ),
        Err(Error::DuplicateEdge { .. })
    ));
    assert!(matches!(
        one(vec![(0, 1, c(1.0)), (0, 1, c(2.0))]),
        Err(Error::DuplicateEdge { i: 0, j: 1 })
    ));
    assert!(matches!(
        one(vec![(1, 1, c(1.0))]),
        Err(Error::SelfLoop { i: 1 })
    ));
    assert!(matches!(
        one(vec![(0, 3, c(1.0))]),
        Err(Error::EdgeOutOfRange { i: 0, j: 3, n: 3 })
    ));
    assert!(matches!(
        one(vec![(0, 1, sine(1.0, 2.0, 1.0, 0.0))]),
        Err(Error::BadWeightLaw { segment: 0, .. })
    ));
    // A double integrator on a directed schedule has no decay rate: a
    // run "until settled" is refused, asking for a span.
    let d: Model = DoubleIntegrator::switching(balanced(), Saturation::Identity)
        .unwrap()
        .into();
    let e = satcons_core::horizon::linear_rate(&d)
        .unwrap_err()
        .to_string();
    assert!(e.contains("t_span"), "{e}");
}

#[test]
fn degrees_and_the_decay_rate_follow_the_direction() {
    let s = Schedule::new_directed(
        3,
        vec![seg(
            1.0,
            vec![(0, 1, c(2.0)), (0, 2, c(1.0)), (2, 1, c(4.0))],
        )],
        false,
    )
    .unwrap();
    // Row sums: agent 0 hears two, agent 2 one, agent 1 none.
    assert_eq!(s.max_degree(), &[3.0, 0.0, 4.0]);
    let m = SingleIntegrator::switching(s.clone(), Saturation::Identity).unwrap();
    assert_eq!(m.lipschitz_bound(), Some(8.0));
    // Not strongly connected: no rate, as for the fixed digraph.
    assert!(satcons_core::horizon::linear_rate(&m.into()).is_err());
    // The balanced ring's averaged digraph: a directed ring whose rate is
    // the fixed ring's.
    let ring = Schedule::new_directed(
        4,
        vec![seg(2.0, (0..4).map(|k| (k, (k + 1) % 4, c(1.0))).collect())],
        true,
    )
    .unwrap();
    let g = Graph::from_edges(
        4,
        &(0..4).map(|k| (k, (k + 1) % 4, 1.0)).collect::<Vec<_>>(),
        true,
    )
    .unwrap();
    let sat = Saturation::symmetric(1.0).unwrap();
    let a = satcons_core::horizon::linear_rate(
        &SingleIntegrator::switching(ring, sat.clone())
            .unwrap()
            .into(),
    )
    .unwrap();
    let b = satcons_core::horizon::linear_rate(&SingleIntegrator::fixed(g, sat).unwrap().into())
        .unwrap();
    assert!((a - b).abs() < 1e-12 * b, "{a} vs {b}");
}

#[test]
fn scenario_files_take_directed_schedules_and_double_integrators_on_them() {
    let src = r#"
model = "double"
t_span = [0.0, 6.0]
[schedule]
n = 3
periodic = true
directed = true
[[schedule.segments]]
duration = 1.0
edges = [[0, 1, { law = "const", a = 1.0 }], [1, 2, { law = "const", a = 1.0 }], [2, 0, { law = "const", a = 1.0 }]]
[[schedule.segments]]
duration = 0.5
edges = [[1, 0, { law = "sine", offset = 2.0, amplitude = 1.0 }]]
[saturation]
kind = "symmetric"
levels = 1.0
[initial]
kind = "uniform"
lo = -1
hi = 1
seed = 3
"#;
    let s = satcons_core::scenario::Scenario::parse(src, None).unwrap();
    let Model::Double(d) = &s.model else {
        panic!("a double integrator")
    };
    let sched = d.schedule().unwrap();
    assert!(sched.directed() && !sched.is_balanced());
    assert_eq!(s.model.breakpoints(0.0, 3.0).unwrap(), vec![1.0, 1.5, 2.5]);
    let e = satcons_core::scenario::Scenario::parse(
        &src.replace("directed = true", "directed = 1"),
        None,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("schedule.directed"), "{e}");
}

/// Directed integral connectivity is a rooted union graph, not a weakly
/// connected one: agent 1 listening to 0 and 2 is weakly connected, but 0
/// and 2 hear no one and keep their states; 0 listening to 1 and 1 to 2,
/// in alternate segments (neither rooted alone, the union rooted at 2),
/// reaches consensus. Both checked by a linear run.
#[test]
fn directed_integral_connectivity_is_a_rooted_union_graph() {
    let x0 = [1.0, 0.3, -0.5];
    let run = |s: &Schedule| {
        let m = Model::from(SingleIntegrator::switching(s.clone(), Saturation::Identity).unwrap());
        let sol = solve(&m, (0.0, 40.0), &x0, &tight()).unwrap();
        let x = sol.last().to_vec();
        x.iter().copied().fold(f64::NEG_INFINITY, f64::max)
            - x.iter().copied().fold(f64::INFINITY, f64::min)
    };
    let split = Schedule::new_directed(
        3,
        vec![
            seg(1.0, vec![(1, 0, c(1.0))]),
            seg(1.0, vec![(1, 2, c(1.0))]),
        ],
        true,
    )
    .unwrap();
    assert!(split.integral_graph().is_connected(), "weakly connected");
    assert!(!split.is_integrally_connected());
    assert_eq!(split.integral_root(), None);
    assert!(
        (run(&split) - 1.5).abs() < 1e-9,
        "agents 0 and 2 keep 1 and -0.5"
    );
    let chain = Schedule::new_directed(
        3,
        vec![
            seg(1.0, vec![(0, 1, c(1.0))]),
            seg(1.0, vec![(1, 2, c(1.0))]),
        ],
        true,
    )
    .unwrap();
    assert!(chain.is_integrally_connected());
    assert_eq!(chain.integral_root(), Some(2));
    assert!(run(&chain) < 1e-6);
    // Undirected schedules: connected, as before.
    let undirected = Schedule::new(
        3,
        vec![
            seg(1.0, vec![(1, 0, c(1.0))]),
            seg(1.0, vec![(1, 2, c(1.0))]),
        ],
        true,
    )
    .unwrap();
    assert!(undirected.is_integrally_connected() && undirected.integral_root().is_some());
}
