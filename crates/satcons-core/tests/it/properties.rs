//! proptest laws on random graphs, levels and states.

use proptest::prelude::*;
use satcons_core::graph::Graph;
use satcons_core::model::{DoubleIntegrator, Model, SingleIntegrator};
use satcons_core::ode::{solve, OdeSystem, Options, StepControl};
use satcons_core::saturation::{Levels, Saturation};
use satcons_core::theory::{predict, Theorem};

/// A random graph: a spanning path (so it is connected) plus random extra
/// edges, positive weights; directed graphs also get a return edge so they
/// are strongly connected.
fn graph(directed: bool) -> impl Strategy<Value = Graph> {
    (2usize..12).prop_flat_map(move |n| {
        (
            prop::collection::vec(0.2f64..3.0, n),
            prop::collection::vec((0..n, 0..n, 0.2f64..3.0), 0..2 * n),
        )
            .prop_map(move |(path_w, extra)| {
                let mut edges: Vec<(usize, usize, f64)> =
                    (1..n).map(|i| (i - 1, i, path_w[i - 1])).collect();
                if directed {
                    edges.push((n - 1, 0, path_w[n - 1]));
                }
                for (i, j, w) in extra {
                    let dup = edges
                        .iter()
                        .any(|&(a, b, _)| (a, b) == (i, j) || (!directed && (b, a) == (i, j)));
                    if i != j && !dup {
                        edges.push((i, j, w));
                    }
                }
                Graph::from_edges(n, &edges, directed).unwrap()
            })
    })
}

fn state(n: usize) -> impl Strategy<Value = Vec<f64>> {
    prop::collection::vec(-10.0f64..10.0, n)
}

fn levels(n: usize) -> impl Strategy<Value = Saturation> {
    prop_oneof![
        (0.3f64..5.0).prop_map(|s| Saturation::symmetric(s).unwrap()),
        prop::collection::vec(0.3f64..5.0, n).prop_map(|s| Saturation::heterogeneous(s).unwrap()),
        prop::collection::vec(0.3f64..5.0, n)
            .prop_map(|s| Saturation::smooth(Levels::PerAgent(s)).unwrap()),
        (
            prop::collection::vec(-4.0f64..-0.1, n),
            prop::collection::vec(0.1f64..4.0, n)
        )
            .prop_map(|(lo, hi)| Saturation::asymmetric(
                Levels::PerAgent(lo),
                Levels::PerAgent(hi)
            )
            .unwrap()),
    ]
}

fn case(directed: bool) -> impl Strategy<Value = (Graph, Saturation, Vec<f64>)> {
    graph(directed).prop_flat_map(|g| {
        let n = g.n();
        (Just(g), levels(n), state(n))
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn laplacian_null_vectors(g in graph(false), d in graph(true)) {
        let l = g.laplacian_dense().unwrap();
        for j in 0..g.n() {
            prop_assert!(l.column(j).sum().abs() < 1e-12);      // 1^T L = 0
        }
        let p = d.left_null_vector().unwrap();
        let ld = d.laplacian_dense().unwrap();
        for j in 0..d.n() {
            let s: f64 = (0..d.n()).map(|i| p[i] * ld[(i, j)]).sum();
            prop_assert!(s.abs() < 1e-12);                       // p^T L = 0
        }
        prop_assert!((p.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        prop_assert!(p.iter().all(|&v| v > 0.0));
        // Sparse and dense Laplacians agree.
        let ls = g.laplacian();
        for (i, j, &v) in ls.triplet_iter() {
            prop_assert_eq!(v, l[(i, j)]);
        }
    }

    #[test]
    fn kink_columns_are_the_right_hand_sides_one_sided_slopes(
        (g, sat, x) in case(false), (d, dsat, dx0) in case(true), rising in any::<bool>()
    ) {
        // Each side of a clamp's kink f is linear in x_c, so a difference
        // quotient inside it is the column exactly (up to rounding).
        for (g, sat, x) in [(g, sat, x), (d, dsat, dx0)] {
            let m = SingleIntegrator::fixed(g, sat).unwrap();
            let n = x.len();
            let slope = |xc: f64, c: usize| {
                let (mut a, mut b) = (x.clone(), x.clone());
                a[c] = xc;
                b[c] = xc + 5e-4;
                let (mut fa, mut fb) = (vec![0.0; n], vec![0.0; n]);
                m.rhs(0.0, &a, &mut fa);
                m.rhs(0.0, &b, &mut fb);
                fa.iter().zip(&fb).map(|(p, q)| (q - p) / 5e-4).collect::<Vec<f64>>()
            };
            for (c, v) in m.kinks() {
                let (above, below) = (slope(v + 1e-3, c), slope(v - 2e-3, c));
                let (after, before) = if rising { (above, below) } else { (below, above) };
                let mut out = vec![0.0; n];
                prop_assert!(m.add_kink_column(0.0, c, v, rising, 1.0, &mut out));
                for i in 0..n {
                    let expected = after[i] - before[i];
                    prop_assert!((out[i] - expected).abs() < 1e-6 * (1.0 + expected.abs()),
                        "agent {}, kink {}, row {}: {} against {}", c, v, i, out[i], expected);
                }
            }
        }
    }

    #[test]
    fn rhs_keeps_the_weighted_sum((g, sat, x) in case(false), (d, dsat, dx0) in case(true)) {
        for (g, sat, x) in [(g, sat, x), (d, dsat, dx0)] {
            let m = SingleIntegrator::fixed(g, sat).unwrap();
            let mut dx = vec![0.0; x.len()];
            m.rhs(0.0, &x, &mut dx);
            let p = m.invariant_weights().unwrap();
            let scale: f64 = dx.iter().zip(p).map(|(a, b)| (a * b).abs()).sum::<f64>() + 1.0;
            let s: f64 = dx.iter().zip(p).map(|(a, b)| a * b).sum();
            prop_assert!(s.abs() < 1e-12 * scale, "p . dx = {}", s);
        }
    }

    #[test]
    fn storage_derivative_is_minus_dissipation((g, sat, x) in case(false), (d, dsat, x2) in case(true)) {
        for (g, sat, x) in [(g, sat, x), (d, dsat, x2)] {
            let m = SingleIntegrator::fixed(g, sat).unwrap();
            let mut dx = vec![0.0; x.len()];
            m.rhs(0.0, &x, &mut dx);
            let h = 1e-6;
            let xp: Vec<f64> = x.iter().zip(&dx).map(|(a, b)| a + h * b).collect();
            let xm: Vec<f64> = x.iter().zip(&dx).map(|(a, b)| a - h * b).collect();
            let dw = (m.storage(0.0, &xp).unwrap() - m.storage(0.0, &xm).unwrap()) / (2.0 * h);
            let diss = m.dissipation(0.0, &x).unwrap();
            prop_assert!(diss >= 0.0);
            prop_assert!((dw + diss).abs() < 1e-5 * (1.0 + diss), "W' = {}, -D = {}", dw, -diss);
        }
    }

    #[test]
    fn double_integrator_energy_law(g in graph(false), seed in 0u64..1000) {
        let n = g.n();
        let mut d = satcons_core::rng::Draw::new(seed);
        let x: Vec<f64> = (0..2 * n).map(|_| d.uniform_in(-4.0, 4.0)).collect();
        let m = DoubleIntegrator::new(g, Saturation::symmetric(1.0).unwrap()).unwrap();
        let mut dx = vec![0.0; 2 * n];
        m.rhs(0.0, &x, &mut dx);
        prop_assert!(dx[n..].iter().sum::<f64>().abs() < 1e-10);
        let h = 1e-6;
        let xp: Vec<f64> = x.iter().zip(&dx).map(|(a, b)| a + h * b).collect();
        let xm: Vec<f64> = x.iter().zip(&dx).map(|(a, b)| a - h * b).collect();
        let de = (m.storage(0.0, &xp).unwrap() - m.storage(0.0, &xm).unwrap()) / (2.0 * h);
        let diss = m.dissipation(0.0, &x).unwrap();
        prop_assert!((de + diss).abs() < 1e-5 * (1.0 + diss));
    }

    #[test]
    fn predict_follows_the_table((g, sat, x) in case(false), (d, dsat, dx0) in case(true)) {
        let n = x.len();
        let c = x.iter().sum::<f64>() / n as f64;
        let model: Model = SingleIntegrator::fixed(g, sat.clone()).unwrap().into();
        let p = predict(&model, &x).unwrap();
        match &sat {
            Saturation::Symmetric { .. } => {
                let s_min = (0..n).map(|i| sat.bounds(i).unwrap().1).fold(f64::INFINITY, f64::min);
                prop_assert_eq!(p.theorem, Some(Theorem::T3_1));
                prop_assert_eq!(p.consensus, Some(c.abs() <= s_min));
                prop_assert!((p.decision_value.unwrap() - c).abs() < 1e-12);
            }
            Saturation::Asymmetric { .. } => {
                let lo = (0..n).map(|i| sat.bounds(i).unwrap().0).fold(f64::NEG_INFINITY, f64::max);
                let hi = (0..n).map(|i| sat.bounds(i).unwrap().1).fold(f64::INFINITY, f64::min);
                prop_assert_eq!(p.theorem, Some(Theorem::T3_1Asym));
                prop_assert_eq!(p.consensus, Some(lo <= c && c <= hi));
            }
            _ => prop_assert_eq!(p.theorem, None),
        }
        let m = SingleIntegrator::fixed(d, dsat.clone()).unwrap();
        let pw = m.invariant_weights().unwrap().to_vec();
        let pd = predict(&m.into(), &dx0).unwrap();
        if matches!(dsat, Saturation::Symmetric { .. }) {
            let c: f64 = pw.iter().zip(&dx0).map(|(a, b)| a * b).sum();
            let s_min = (0..dx0.len()).map(|i| dsat.bounds(i).unwrap().1).fold(f64::INFINITY, f64::min);
            prop_assert_eq!(pd.theorem, Some(Theorem::T5_2));
            prop_assert_eq!(pd.consensus, Some(c.abs() <= s_min));
        }
    }

    #[test]
    fn runs_keep_invariants_and_are_deterministic(g in graph(false), s in 0.5f64..3.0, x in state(12)) {
        let n = g.n();
        let x0 = &x[..n];
        let m = SingleIntegrator::fixed(g, Saturation::symmetric(s).unwrap()).unwrap();
        let opts = Options {
            rtol: 1e-8,
            atol: 1e-10,
            step: StepControl {
                locate_kinks: true,
                ..StepControl::default()
            },
            ..Options::default()
        };
        let a = solve(&m, (0.0, 20.0), x0, &opts).unwrap();
        let b = solve(&m, (0.0, 20.0), x0, &opts).unwrap();
        prop_assert_eq!(&a, &b);
        prop_assert!(a.success());
        prop_assert!(a.invariants.linear[0].2 < 1e-12);
        prop_assert!(a.invariants.order_violation.unwrap() < 1e-8);
        let w0 = a.invariants.storage_initial.unwrap();
        prop_assert!(a.invariants.storage_increase.unwrap() <= 1e-7 * (1.0 + w0));
    }
}
