//! The integrator against closed forms, Hairer's counts and theorems.

use nalgebra::DVector;
use satcons_core::graph::Graph;
use satcons_core::model::{DoubleIntegrator, SingleIntegrator};
use satcons_core::ode::{
    solve, Limits, Method, Monitors, OdeSystem, Options, Output, StepControl, StopReason,
};
use satcons_core::saturation::Saturation;
use satcons_core::schedule::Schedule;

use crate::problems::*;

fn tol(rtol: f64, atol: f64) -> Options {
    Options {
        rtol,
        atol,
        ..Options::default()
    }
}

#[test]
fn arenstorf_step_counts_match_hairers_dopri5() {
    // Hairer's dr_dopri5.f log: 238 steps, 217 accepted, 21 rejected and
    // NFCN = 1430 -- which counts the hinit call even when, as in that
    // driver's log, the initial step is given (h = 1e-4): one call fewer here.
    let opts = Options {
        step: StepControl {
            first_step: Some(1e-4),
            ..StepControl::hairer()
        },
        ..tol(1e-7, 1e-7)
    };
    let sol = solve(&Arenstorf, (0.0, ARENSTORF_PERIOD), &ARENSTORF_X0, &opts).unwrap();
    assert_eq!(sol.stats.nstep, 238);
    assert_eq!(sol.stats.naccept, 217);
    assert_eq!(sol.stats.nreject, 21);
    assert_eq!(sol.stats.nfev, 1429);
    // With hinit choosing the first step we take scipy's ode('dopri5') count.
    let hinit = Options {
        step: StepControl::hairer(),
        ..tol(1e-7, 1e-7)
    };
    let sol = solve(&Arenstorf, (0.0, ARENSTORF_PERIOD), &ARENSTORF_X0, &hinit).unwrap();
    assert_eq!(sol.stats.nfev, 1442);
}

#[test]
fn arenstorf_orbit_closes_to_the_tolerance() {
    for (rtol, bound) in [(1e-7, 1e-4), (1e-10, 1e-7), (1e-12, 1e-9)] {
        let sol = solve(
            &Arenstorf,
            (0.0, ARENSTORF_PERIOD),
            &ARENSTORF_X0,
            &tol(rtol, rtol),
        )
        .unwrap();
        // Position error, as in Hairer's demonstration.
        let err = max_diff(&sol.last()[..2], &ARENSTORF_X0[..2]);
        assert!(
            err < bound,
            "rtol {rtol}: returns within {err:e}, wanted < {bound:e}"
        );
    }
}

#[test]
fn global_error_is_proportional_to_the_tolerance() {
    let t1 = 10.0;
    let errs: Vec<f64> = [1e-4, 1e-6, 1e-8, 1e-10]
        .iter()
        .map(|&r| {
            let sol = solve(&Smooth, (0.0, t1), &Smooth::X0, &tol(r, r * 1e-3)).unwrap();
            max_diff(sol.last(), &Smooth::exact(t1))
        })
        .collect();
    for w in errs.windows(2) {
        let ratio = w[0] / w[1];
        // 100x tighter tolerance: error falls by 30x..3000x.
        assert!((30.0..3000.0).contains(&ratio), "errors {errs:?}");
    }
    assert!(errs[3] < 1e-8, "{errs:?}");
}

/// Fixed steps of size `h` (a loose tolerance, `max_step = first_step = h`).
fn fixed_step(h: f64) -> Options {
    Options {
        rtol: 0.5,
        atol: 1e6,
        step: StepControl {
            first_step: Some(h),
            max_step: Some(h),
            ..StepControl::default()
        },
        monitor: Monitors {
            check_invariants: false,
            ..Monitors::default()
        },
        ..Options::default()
    }
}

#[test]
fn fixed_step_order_is_five() {
    let t1 = 4.0;
    let err = |steps: usize| {
        let sol = solve(
            &Smooth,
            (0.0, t1),
            &Smooth::X0,
            &fixed_step(t1 / steps as f64),
        )
        .unwrap();
        assert_eq!(sol.stats.naccept, steps);
        max_diff(sol.last(), &Smooth::exact(t1))
    };
    let (e1, e2) = (err(40), err(80));
    let order = (e1 / e2).log2();
    assert!((4.6..5.5).contains(&order), "observed order {order}");
}

#[test]
fn dense_output_has_order_four() {
    // One step from the exact state: the interpolant's local error at the
    // midpoint is O(h^5) (order 4), the step's own O(h^6) (order 5).
    let local = |h: f64| {
        let opts = Options {
            output: Output {
                t_eval: Some(vec![0.5 * h, h]),
                ..Output::default()
            },
            ..fixed_step(h)
        };
        let sol = solve(&Smooth, (0.0, h), &Smooth::X0, &opts).unwrap();
        (
            max_diff(sol.state(0), &Smooth::exact(0.5 * h)),
            max_diff(sol.state(1), &Smooth::exact(h)),
        )
    };
    let (m1, e1) = local(0.4);
    let (m2, e2) = local(0.2);
    let dense_order = (m1 / m2).log2() - 1.0;
    let step_order = (e1 / e2).log2() - 1.0;
    assert!(
        (3.6..4.6).contains(&dense_order),
        "dense output order {dense_order}"
    );
    assert!((4.5..5.6).contains(&step_order), "step order {step_order}");
}

#[test]
fn t_eval_and_dense_output_cost_no_evaluations() {
    let plain = solve(&Smooth, (0.0, 10.0), &Smooth::X0, &tol(1e-8, 1e-10)).unwrap();
    let te: Vec<f64> = (0..=1000).map(|k| k as f64 * 0.01).collect();
    let opts = Options {
        output: Output {
            t_eval: Some(te.clone()),
            dense_output: true,
        },
        ..tol(1e-8, 1e-10)
    };
    let sol = solve(&Smooth, (0.0, 10.0), &Smooth::X0, &opts).unwrap();
    assert_eq!(sol.stats.nfev, plain.stats.nfev);
    assert_eq!(sol.t, te);
    for (k, &t) in te.iter().enumerate() {
        assert!(max_diff(sol.state(k), &Smooth::exact(t)) < 1e-6);
        assert!(max_diff(&sol.interpolate(t).unwrap(), sol.state(k)) < 1e-12);
    }
    assert!(sol.interpolate(10.5).is_err());
}

#[test]
fn linear_consensus_matches_the_matrix_exponential() {
    let graphs = [
        Graph::path(6).unwrap(),
        Graph::watts_strogatz(12, 4, 0.2, 3).unwrap(),
        connected_er(20, 0.2, 1),
        Graph::from_edges(
            4,
            &[(0, 1, 2.0), (1, 2, 0.5), (2, 3, 1.0), (3, 0, 3.0)],
            true,
        )
        .unwrap(),
    ];
    for g in graphs {
        let n = g.n();
        let x0 = states_with_mean(n, -5.0, 5.0, 0.7, n as u64);
        let t1 = 2.0;
        let l = g.laplacian_dense().unwrap();
        let exact = (-l * t1).exp() * DVector::from_column_slice(&x0);
        let m = SingleIntegrator::fixed(g, Saturation::Identity).unwrap();
        let sol = solve(&m, (0.0, t1), &x0, &tol(1e-11, 1e-13)).unwrap();
        let err = max_diff(sol.last(), exact.as_slice());
        assert!(err < 1e-9, "n = {n}: error {err:e}");
    }
}

#[test]
fn sum_x_is_kept_to_round_off_over_ten_thousand_steps() {
    // The small case (Fig. 2(b)), over [0, 100] in steps of at most 0.01.
    let p = satcons_core::problems::small_case().unwrap();
    let (m, x0) = (p.model, p.x0);
    let opts = Options {
        step: StepControl {
            max_step: Some(0.01),
            ..StepControl::default()
        },
        ..tol(1e-8, 1e-10)
    };
    let sol = solve(&m, (0.0, 100.0), &x0, &opts).unwrap();
    assert!(sol.stats.naccept >= 10_000);
    let (name, abs, rel) = &sol.invariants.linear[0];
    assert_eq!(name, "sum x");
    // A few hundred ulps of sum |x|.
    assert!(
        *rel < 300.0 * f64::EPSILON,
        "drift {abs:e}, relative {rel:e}"
    );
    // Homogeneous: max never rises, min never falls (up to round-off).
    assert!(sol.invariants.order_violation.unwrap() < 1e-9);
    // The storage function never rises by more than the local error.
    assert!(sol.invariants.storage_increase.unwrap() < 1e-7);
}

#[test]
fn energy_balance_closes_across_the_switches_of_a_schedule() {
    // The paper's Section 6.2 schedule switches every few time units between
    // edge sets with their own weights: each step that ends on a switch
    // integrates the dissipation of the segment it crossed.
    let m = SingleIntegrator::switching(
        satcons_core::schedule::Schedule::paper_section_6_2(),
        Saturation::symmetric(1.0).unwrap(),
    )
    .unwrap();
    let x0 = [2.5, -1.5, 0.8, -0.4];
    let opts = Options {
        monitor: Monitors {
            energy_balance: true,
            ..Monitors::default()
        },
        ..tol(1e-10, 1e-12)
    };
    let sol = solve(&m, (0.0, 60.0), &x0, &opts).unwrap();
    assert!(sol.stats.nbreakpoints > 10);
    let w0 = sol.invariants.storage_initial.unwrap();
    let res = sol.invariants.energy_residual.unwrap();
    assert!(res.abs() < 1e-7 * w0, "residual {res:e} of W0 = {w0}");
}

#[test]
fn energy_balance_closes() {
    let g = connected_er(30, 0.15, 3);
    let x0 = states_with_mean(30, -4.0, 4.0, 0.3, 5);
    let m = SingleIntegrator::fixed(
        g.clone(),
        Saturation::heterogeneous((0..30).map(|i| 1.0 + (i % 4) as f64).collect()).unwrap(),
    )
    .unwrap();
    let opts = Options {
        monitor: Monitors {
            energy_balance: true,
            ..Monitors::default()
        },
        ..tol(1e-10, 1e-12)
    };
    let sol = solve(&m, (0.0, 20.0), &x0, &opts).unwrap();
    let w0 = sol.invariants.storage_initial.unwrap();
    let res = sol.invariants.energy_residual.unwrap();
    assert!(res.abs() < 1e-6 * w0, "residual {res:e} of W0 = {w0}");
    // Double integrators: E is non-increasing and its balance closes too.
    let d = DoubleIntegrator::new(g, Saturation::symmetric(1.0).unwrap()).unwrap();
    let mut z0 = states_with_mean(30, -3.0, 3.0, 0.0, 8);
    z0.extend(states_with_mean(30, -3.0, 3.0, 0.5, 9));
    let sol = solve(&d, (0.0, 20.0), &z0, &opts).unwrap();
    let e0 = sol.invariants.storage_initial.unwrap();
    assert!(sol.invariants.storage_increase.unwrap() < 1e-8 * e0);
    assert!(sol.invariants.energy_residual.unwrap().abs() < 1e-6 * e0);
    for (name, _, rel) in &sol.invariants.linear {
        assert!(*rel < 1e-12, "{name}: {rel:e}");
    }
}

#[test]
fn paper_schedule_boundaries_are_hit_and_match_a_reference() {
    let s = Schedule::paper_section_6_2();
    let t1 = 40.0;
    for sat in [
        Saturation::symmetric(1.0).unwrap(),
        Saturation::heterogeneous(vec![1.0, 2.0, 3.0, 4.0]).unwrap(),
    ] {
        let m = SingleIntegrator::switching(s.clone(), sat).unwrap();
        let x0 = [6.0, -3.0, 4.0, -2.0]; // mean 1.25
        let sol = solve(&m, (0.0, t1), &x0, &tol(1e-10, 1e-12)).unwrap();
        let bps = m.breakpoints(0.0, t1).unwrap();
        assert_eq!(bps.len(), 11);
        for b in &bps {
            assert!(sol.t.contains(b), "boundary {b} not in the step sequence");
        }
        assert_eq!(sol.stats.nbreakpoints, bps.len());
        // RK4 on a 1e-3 grid lands on every boundary too.
        let reference = rk4(&m, 0.0, t1, &x0, 40_000);
        let err = max_diff(sol.last(), &reference);
        assert!(err < 1e-6, "error against RK4 reference: {err:e}");
        assert!(sol.invariants.linear[0].2 < 1e-13);
    }
}

#[test]
fn kink_location_lands_on_the_saturation_levels() {
    // Fig. 2(a) (consensus, mean -0.9821) over [0, 30].
    let p = satcons_core::problems::paper_fig2a().unwrap();
    let (m, x0) = (p.model, p.x0);
    let reference = solve(&m, (0.0, 30.0), &x0, &tol(1e-13, 1e-15)).unwrap();
    for locate in [false, true] {
        let opts = Options {
            step: StepControl {
                locate_kinks: locate,
                ..StepControl::default()
            },
            ..tol(1e-8, 1e-10)
        };
        let sol = solve(&m, (0.0, 30.0), &x0, &opts).unwrap();
        let err = max_diff(sol.last(), reference.last());
        assert!(err < 1e-6, "locate_kinks = {locate}: error {err:e}");
        assert_eq!(sol.stats.nkinks > 0, locate);
    }
}

#[test]
fn failures_keep_the_trajectory_and_say_when() {
    // Blow-up: x' = x^2, x(0) = 1 explodes at t = 1.
    struct Blow;
    impl OdeSystem for Blow {
        fn dim(&self) -> usize {
            1
        }
        fn rhs(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
            dx[0] = x[0] * x[0];
        }
    }
    let sol = solve(&Blow, (0.0, 2.0), &[1.0], &Options::default()).unwrap();
    assert!(!sol.success());
    match sol.status {
        StopReason::StepSizeTooSmall { t, .. } | StopReason::NonFinite { t, .. } => {
            assert!((t - 1.0).abs() < 1e-3, "stopped at {t}")
        }
        ref s => panic!("unexpected {s:?}"),
    }
    assert!(sol.t.len() > 10 && sol.x_final[0] > 1e3);
    // Max steps.
    let opts = Options {
        limits: Limits {
            max_steps: 5,
            ..Limits::default()
        },
        ..Options::default()
    };
    let sol = solve(&Smooth, (0.0, 100.0), &Smooth::X0, &opts).unwrap();
    assert!(matches!(
        sol.status,
        StopReason::MaxSteps { max_steps: 5, .. }
    ));
    assert_eq!(sol.t.len(), sol.stats.naccept + 1);
    assert!(sol.status.message().contains("max_steps"));
}

#[test]
fn steady_state_stops_early() {
    let g = Graph::complete(5).unwrap();
    let m = SingleIntegrator::fixed(g, Saturation::symmetric(1.0).unwrap()).unwrap();
    let opts = Options {
        monitor: Monitors {
            steady_tol: Some(1e-5),
            ..Monitors::default()
        },
        ..Options::default()
    };
    let sol = solve(&m, (0.0, 1e4), &[3.0, -1.0, 0.5, 0.0, -2.0], &opts).unwrap();
    let StopReason::SteadyState { t } = sol.status else {
        panic!("{:?}", sol.status)
    };
    assert!(t < 100.0);
    assert!(sol.x_final.iter().all(|x| (x - 0.1).abs() < 1e-5));
}

#[test]
fn stiffness_is_detected_and_only_warned_about() {
    // Eigenvalues -1000 +- 1000i about a slowly moving target. (On a real
    // negative eigenvalue the PI controller settles at h*lambda ~ 3.07, below
    // Hairer's 3.25, and the test rightly stays quiet; see the notes.)
    struct Stiff;
    impl OdeSystem for Stiff {
        fn dim(&self) -> usize {
            2
        }
        fn rhs(&self, t: f64, x: &[f64], dx: &mut [f64]) {
            let (u, v) = (x[0] - t.cos(), x[1] - t.sin());
            dx[0] = 1000.0 * (-u + v);
            dx[1] = 1000.0 * (-u - v);
        }
    }
    let opts = Options {
        monitor: Monitors {
            stiffness_every: 1,
            ..Monitors::default()
        },
        ..Options::default()
    };
    let sol = solve(&Stiff, (0.0, 10.0), &[1.0, 0.0], &opts).unwrap();
    assert!(sol.success());
    assert!(sol.stats.nstiff >= 1);
    assert!(sol.warnings[0].contains("stiff"));
    assert!((sol.last()[0] - 10f64.cos()).abs() < 1e-2);
}

#[test]
fn bad_input_is_refused_with_a_clear_error() {
    let o = Options::default();
    assert!(solve(&Smooth, (0.0, 1.0), &[1.0, 2.0], &o).is_err());
    assert!(solve(&Smooth, (0.0, 1.0), &[1.0, f64::NAN, 0.0], &o).is_err());
    assert!(solve(&Smooth, (1.0, 0.0), &Smooth::X0, &o).is_err());
    assert!(solve(&Smooth, (0.0, f64::INFINITY), &Smooth::X0, &o).is_err());
    for bad in [
        Options {
            rtol: -1.0,
            ..o.clone()
        },
        Options {
            rtol: 2.0,
            ..o.clone()
        },
        Options {
            atol: f64::NAN,
            ..o.clone()
        },
        Options {
            limits: Limits {
                max_steps: 0,
                ..Limits::default()
            },
            ..o.clone()
        },
        Options {
            output: Output {
                t_eval: Some(vec![0.5, 0.2]),
                ..Output::default()
            },
            ..o.clone()
        },
        Options {
            output: Output {
                t_eval: Some(vec![2.0]),
                ..Output::default()
            },
            ..o.clone()
        },
        Options {
            atol_vec: Some(vec![1e-9]),
            ..o.clone()
        },
        Options {
            output: Output {
                t_eval: Some((0..1000).map(|k| k as f64 * 1e-3).collect()),
                ..Output::default()
            },
            limits: Limits {
                memory_budget: Some(1000),
                ..Limits::default()
            },
            ..o.clone()
        },
    ] {
        let e = solve(&Smooth, (0.0, 1.0), &Smooth::X0, &bad).unwrap_err();
        assert!(!e.to_string().is_empty());
    }
}

#[test]
fn invariant_drift_is_relative_to_the_largest_scale_seen() {
    // Agents spread over [-9, 9] with a sum near zero reach a consensus near
    // 0: the sum's round-off comes from the early steps, whose terms were
    // ~9, while `sum |x|` at the end is ~1e-6. Measured against the current
    // scale, that round-off read as a drift of 1e-10 and more, and
    // `strict_invariants` stopped a correct run.
    let g = Graph::ring(11, 2).unwrap();
    let m = SingleIntegrator::fixed(g, Saturation::symmetric(1.9).unwrap()).unwrap();
    let mut x0 = vec![
        -8.27, 5.05, 5.78, 6.72, 5.77, 2.45, -9.48, -2.02, -1.59, 3.69, 0.0,
    ];
    x0[10] = -x0.iter().sum::<f64>() + 1e-7;
    let opts = Options {
        monitor: Monitors {
            strict_invariants: Some(1e-12),
            ..Monitors::default()
        },
        ..tol(1e-9, 1e-12)
    };
    let sol = solve(&m, (0.0, 40.0), &x0, &opts).unwrap();
    assert!(sol.success(), "{:?}", sol.status);
    let (_, drift, rel) = &sol.invariants.linear[0];
    let scale_end: f64 = sol.last().iter().map(|v| v.abs()).sum();
    let scale_0: f64 = x0.iter().map(|v| v.abs()).sum();
    assert!(
        scale_end < 1e-4 * scale_0,
        "the state did not contract: {scale_end}"
    );
    assert!(
        *rel <= drift / scale_0 * (1.0 + 1e-12),
        "{rel} vs {drift} / {scale_0}"
    );
    assert!(*rel < 1e-14, "{rel}");
}

/// A periodic schedule on two agents: segments of `d` with the edge on, off.
fn blinking(d: f64) -> SingleIntegrator {
    use satcons_core::schedule::{Segment, WeightLaw};
    let on = Segment {
        duration: d,
        edges: vec![(0, 1, WeightLaw::Const { a: 1.0 })],
    };
    let off = Segment {
        duration: d,
        edges: vec![],
    };
    let s = Schedule::new(2, vec![on, off], true).unwrap();
    SingleIntegrator::switching(s, Saturation::symmetric(1.0).unwrap()).unwrap()
}

#[test]
fn a_schedule_switching_every_nanosecond_costs_no_memory_up_front() {
    // 2e12 breakpoints in the span: listing them first needed 16 TB.
    let m = blinking(5e-10);
    let opts = Options {
        limits: Limits {
            max_steps: 2000,
            ..Limits::default()
        },
        ..Options::default()
    };
    let sol = solve(&m, (0.0, 1e3), &[1.0, -1.0], &opts).unwrap();
    assert!(
        matches!(sol.status, StopReason::MaxSteps { .. }),
        "{:?}",
        sol.status
    );
    // Every step but the first ended on a boundary, in order.
    assert!(sol.stats.nbreakpoints >= 1990, "{:?}", sol.stats);
    assert!(sol.t.windows(2).all(|w| w[1] > w[0]));
    assert!((sol.t_final - 1e-9 * sol.stats.nbreakpoints as f64 / 2.0).abs() < 1e-9);
}

#[test]
fn spans_beyond_the_schedules_time_resolution_are_refused() {
    // At t = 1e17, t / period = 1e16: the old listing looped forever.
    let m = SingleIntegrator::switching(
        Schedule::paper_section_6_2(),
        Saturation::symmetric(1.0).unwrap(),
    )
    .unwrap();
    let x0 = [6.0, -3.0, 4.0, -2.0];
    let e = solve(&m, (1e17, 1e17 + 100.0), &x0, &Options::default()).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("t_span") && msg.contains("time resolution"),
        "{msg}"
    );
    // Where the segments are long enough, large times run.
    let sol = solve(&m, (1e6, 1e6 + 40.0), &x0, &Options::default()).unwrap();
    assert!(sol.success(), "{:?}", sol.status);
    assert_eq!(sol.stats.nbreakpoints, 11);
    assert!(solve(&m, (1e12, 1e12 + 40.0), &x0, &Options::default()).is_ok());
    // A fixed graph has no breakpoints: nothing to refuse (the run ends on
    // its own step-size floor, 22 at t = 1e17).
    let g = SingleIntegrator::fixed(Graph::path(4).unwrap(), Saturation::symmetric(1.0).unwrap())
        .unwrap();
    assert!(solve(&g, (1e17, 1e17 + 1e4), &x0, &Options::default()).is_ok());
}

#[test]
fn huge_velocities_are_integrated() {
    // x' = v, v' = (x_j - x_i) + (sigma(v_j) - sigma(v_i)) with v ~ 1e150:
    // the squares in hinit's norms overflowed and the first step was 0.
    let m = DoubleIntegrator::new(Graph::path(3).unwrap(), Saturation::symmetric(1.0).unwrap())
        .unwrap();
    let x0 = [0.0, 1.0, -1.0, 1e150, -2e150, 1e150];
    let sol = solve(&m, (0.0, 1.0), &x0, &tol(1e-8, 1e-10)).unwrap();
    assert!(sol.success(), "{:?}", sol.status);
    // sum v is invariant, and stays 0 to round-off of the 1e150 terms.
    let v: f64 = sol.last()[3..].iter().sum();
    assert!(v.abs() < 1e-10 * 4e150, "{v:e}");
    // The same system scaled down by 1e150 (saturation level 1e-150).
    let small: Vec<f64> = x0.iter().map(|v| v / 1e150).collect();
    let m_lin = DoubleIntegrator::new(
        Graph::path(3).unwrap(),
        Saturation::symmetric(1e-150).unwrap(),
    )
    .unwrap();
    let reference = solve(&m_lin, (0.0, 1.0), &small, &tol(1e-12, 1e-14)).unwrap();
    for (a, b) in sol.last().iter().zip(reference.last()) {
        assert!(
            (a / 1e150 - b).abs() < 1e-6 * (1.0 + b.abs()),
            "{a:e} vs {b:e}"
        );
    }
}

#[test]
fn work_vectors_are_checked_against_the_budget() {
    let g = Graph::path(100_000).unwrap();
    let m = SingleIntegrator::fixed(g, Saturation::symmetric(1.0).unwrap()).unwrap();
    let opts = Options {
        limits: Limits {
            memory_budget: Some(1 << 20),
            ..Limits::default()
        },
        ..Options::default()
    };
    let e = solve(&m, (0.0, 1.0), &vec![0.5; 100_000], &opts).unwrap_err();
    assert!(
        matches!(&e, satcons_core::ode::Error::MemoryBudget { what, .. } if what == "x0"),
        "{e}"
    );
}

#[test]
fn a_system_whose_breakpoints_do_not_advance_still_finishes() {
    // next_breakpoint answering `after` itself (or NaN) is ignored.
    struct Stuck(f64);
    impl OdeSystem for Stuck {
        fn dim(&self) -> usize {
            1
        }
        fn rhs(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
            dx[0] = -x[0];
        }
        fn next_breakpoint(&self, after: f64) -> Option<f64> {
            Some(if self.0.is_nan() { f64::NAN } else { after })
        }
    }
    for s in [Stuck(0.0), Stuck(f64::NAN)] {
        let sol = solve(&s, (0.0, 1.0), &[1.0], &Options::default()).unwrap();
        assert!(
            sol.success() && sol.stats.nbreakpoints == 0,
            "{:?}",
            sol.status
        );
    }
}

#[test]
fn an_empty_dense_output_answers_without_panicking() {
    let d = satcons_core::ode::DenseOutput::default();
    assert!(d.span().0.is_nan());
    assert!(d.interpolate(0.0).is_err());
    assert!(
        satcons_core::ode::DenseOutput::from_parts(usize::MAX, vec![0.0, 1.0], vec![]).is_err()
    );
}

/// The paper's Fig. 5(a) scenario, as shipped.
fn fig5a() -> satcons_core::scenario::Scenario {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/scenarios/fig5a.toml"
    );
    satcons_core::scenario::Scenario::load(std::path::Path::new(path)).unwrap()
}

#[test]
fn steady_state_on_a_schedule_waits_for_every_edge_that_can_become_active() {
    // At t = 2.71 the active edge joins agents 0 and 1, which agree, so
    // x' = 0 there although agents 2 and 3 are far away; the test must
    // look at the edges of the segments to come.
    let s = fig5a();
    let opts = Options {
        monitor: Monitors {
            steady_tol: Some(1e-6),
            ..Monitors::default()
        },
        ..s.options.clone()
    };
    let sol = solve(&s.model, s.t_span, &s.x0, &opts).unwrap();
    assert!(sol.success(), "{:?}", sol.status);
    if let StopReason::SteadyState { t } = sol.status {
        assert!(t > 10.0, "stopped at t = {t}");
    }
    for x in &sol.x_final {
        assert!(
            (x + 0.75).abs() < 1e-3,
            "{:?} at {:?}",
            sol.x_final,
            sol.status
        );
    }
}

#[test]
fn a_passing_zero_of_the_motion_does_not_stop_a_run() {
    // x' = (t - 1)^2 vanishes at t = 1 only: with small steps the test sees
    // |x'| <= 1e-3 on |t - 1| < 0.032, a few steps, not STEADY_HOLD of them.
    struct Passing;
    impl OdeSystem for Passing {
        fn dim(&self) -> usize {
            1
        }
        fn rhs(&self, t: f64, _x: &[f64], dx: &mut [f64]) {
            dx[0] = (t - 1.0).powi(2);
        }
    }
    let opts = Options {
        monitor: Monitors {
            steady_tol: Some(1e-3),
            ..Monitors::default()
        },
        step: StepControl {
            max_step: Some(0.01),
            ..StepControl::default()
        },
        ..Options::default()
    };
    let sol = solve(&Passing, (0.0, 3.0), &[0.0], &opts).unwrap();
    assert_eq!(sol.status, StopReason::Finished);
}

#[test]
fn a_steady_tolerance_below_the_noise_floor_is_raised_with_a_warning() {
    // rtol 1e-6 on a complete graph of 20 agents: the right-hand side cannot
    // be resolved below about 2 * 19 * 1e-6 * 3; 1e-8 would run to max_steps.
    let g = Graph::complete(20).unwrap();
    let m = SingleIntegrator::fixed(g, Saturation::symmetric(1.0).unwrap()).unwrap();
    let x0: Vec<f64> = (0..20).map(|i| 0.3 * (i as f64 - 9.5)).collect();
    let opts = Options {
        monitor: Monitors {
            steady_tol: Some(1e-8),
            ..Monitors::default()
        },
        limits: Limits {
            max_steps: 20_000,
            ..Limits::default()
        },
        ..Options::default()
    };
    let sol = solve(&m, (0.0, 1e6), &x0, &opts).unwrap();
    assert!(
        matches!(sol.status, StopReason::SteadyState { .. }),
        "{:?}",
        sol.status
    );
    assert!(
        sol.warnings
            .iter()
            .any(|w| w.contains("steady_tol = 1e-8") && w.contains("raised")),
        "{:?}",
        sol.warnings
    );
    // A reachable tolerance gets no warning.
    let opts = Options {
        monitor: Monitors {
            steady_tol: Some(1e-3),
            ..Monitors::default()
        },
        ..opts
    };
    assert!(solve(&m, (0.0, 1e6), &x0, &opts)
        .unwrap()
        .warnings
        .is_empty());
}

#[test]
fn no_stiffness_warning_once_the_solution_has_settled() {
    // A complete graph converges by t ~ 1; afterwards the step grows to the
    // stability limit 3.3 / 50 and Hairer's test fires, but nothing moves.
    let g = Graph::complete(50).unwrap();
    let m = SingleIntegrator::fixed(g, Saturation::symmetric(1.0).unwrap()).unwrap();
    let x0: Vec<f64> = (0..50).map(|i| 0.02 * (i as f64 - 24.5)).collect();
    // Dormand–Prince alone: the auto method hands the linear rest over to
    // the exact propagator, which has no stability limit to warn about.
    let dp5 = Options {
        method: Method::Dopri5,
        ..Options::default()
    };
    let sol = solve(&m, (0.0, 2000.0), &x0, &dp5).unwrap();
    assert!(sol.stats.nstiff > 0, "the test should fire here");
    assert!(sol.warnings.is_empty(), "{:?}", sol.warnings);
    // A long path still moving at the stability limit is warned about.
    let p = SingleIntegrator::fixed(
        Graph::path(200).unwrap(),
        Saturation::symmetric(1.0).unwrap(),
    )
    .unwrap();
    let x0: Vec<f64> = (0..200).map(|i| 0.005 * (i as f64 - 99.5)).collect();
    let sol = solve(&p, (0.0, 3000.0), &x0, &dp5).unwrap();
    assert!(
        sol.warnings.iter().any(|w| w.contains("stiff")),
        "{:?}",
        sol.warnings
    );
    // Every agent starts inside its level: the auto method propagates the
    // whole run exactly, in a few dozen steps instead of thousands.
    let auto = solve(&p, (0.0, 3000.0), &x0, &Options::default()).unwrap();
    assert_eq!(auto.linear_from, Some(0.0));
    assert!(auto.warnings.is_empty(), "{:?}", auto.warnings);
    assert!(
        auto.stats.nstep * 20 < sol.stats.nstep,
        "{:?} vs {:?}",
        auto.stats,
        sol.stats
    );
    let gap = auto
        .x_final
        .iter()
        .zip(&sol.x_final)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(gap < 1e-6, "auto and dopri5 differ by {gap:e}");
}

/// A ring of 6 whose every edge weighs `w`, from a spread of 4.
fn weighted_ring(w: f64) -> (SingleIntegrator, Vec<f64>) {
    let edges: Vec<(usize, usize, f64)> = (0..6).map(|i| (i, (i + 1) % 6, w)).collect();
    let g = Graph::from_edges(6, &edges, false).unwrap();
    let m = SingleIntegrator::fixed(g, Saturation::symmetric(1.0).unwrap()).unwrap();
    (m, (0..6).map(|i| -2.0 + 0.8 * i as f64).collect())
}

#[test]
fn the_exact_tail_ends_a_settled_run_however_large_the_weights() {
    // |M| = 4e300: a state settled below the tolerance moves by at most
    // twice its distance to consensus, so the tail stands for the rest.
    let (m, x0) = weighted_ring(1e300);
    let sol = solve(&m, (0.0, 1.0), &x0, &Options::default()).unwrap();
    assert_eq!(sol.status, StopReason::Finished, "{}", sol.status.message());
    assert!(sol.stats.nstep < 200, "{:?}", sol.stats);
    // The mean (0) is kept.
    assert!(
        sol.x_final.iter().all(|v| v.abs() < 1e-6),
        "{:?}",
        sol.x_final
    );
}

#[test]
fn rodas_starts_on_weights_whose_slopes_square_past_the_float_range() {
    let (m, x0) = weighted_ring(1e150);
    let o = Options {
        method: Method::Rodas,
        ..Options::default()
    };
    let sol = solve(&m, (0.0, 1.0), &x0, &o).unwrap();
    assert_eq!(sol.status, StopReason::Finished, "{}", sol.status.message());
    assert!(
        sol.x_final.iter().all(|v| v.abs() < 1e-6),
        "{:?}",
        sol.x_final
    );
}

#[test]
fn stop_messages_write_long_numbers_short() {
    let s = StopReason::MaxSteps {
        t: 8.26e305,
        max_steps: 10,
    };
    assert!(
        s.message()
            .starts_with("stopped at t = 8.26e305: more than max_steps = 10 steps needed;"),
        "{}",
        s.message()
    );
    let s = StopReason::SteadyState { t: 2.5e-300 };
    assert_eq!(s.message(), "reached a steady state at t = 2.5e-300");
}

/// A system as `inner`, without the kinks' Jacobian columns: Dormand–Prince
/// can only size its steps around the crossings, not correct them.
struct WithoutKinkColumns<'a>(&'a dyn OdeSystem);

impl OdeSystem for WithoutKinkColumns<'_> {
    fn dim(&self) -> usize {
        self.0.dim()
    }
    fn rhs(&self, t: f64, x: &[f64], dx: &mut [f64]) {
        self.0.rhs(t, x, dx)
    }
    fn kinks(&self) -> Vec<(usize, f64)> {
        self.0.kinks()
    }
    fn kink_jumps(&self) -> Option<Vec<f64>> {
        self.0.kink_jumps()
    }
    fn lipschitz_bound(&self) -> Option<f64> {
        self.0.lipschitz_bound()
    }
}

/// Solves `sys` with its kink corrections and without (sized only): both
/// within `2 rtol size` of a tight reference at the end, the corrected run
/// with under `share` of the other's evaluations.
fn corrections_pay(sys: &dyn OdeSystem, x0: &[f64], span: (f64, f64), size: f64, share: f64) {
    let reference = solve(sys, span, x0, &tol(1e-13, 1e-16)).unwrap();
    let rtol = 1e-6;
    let opts = tol(rtol, 1e-3 * rtol);
    let corrected = solve(sys, span, x0, &opts).unwrap();
    let sized = solve(&WithoutKinkColumns(sys), span, x0, &opts).unwrap();
    for (name, sol) in [("corrected", &corrected), ("sized only", &sized)] {
        let err = max_diff(sol.last(), reference.last());
        assert!(err < 2.0 * rtol * size, "{name}: error {err:e}");
    }
    assert!(
        (corrected.stats.nfev as f64) < share * sized.stats.nfev as f64,
        "{} against {} evaluations",
        corrected.stats.nfev,
        sized.stats.nfev
    );
}

#[test]
fn correcting_crossings_keeps_the_tolerance_with_fewer_steps() {
    // A ring where agents cross their levels all through [0, 40].
    let m = SingleIntegrator::fixed(
        Graph::ring(200, 1).unwrap(),
        Saturation::symmetric(1.0).unwrap(),
    )
    .unwrap();
    let x0 = states_with_mean(200, -3.0, 3.0, 0.3, 2);
    corrections_pay(&m, &x0, (0.0, 40.0), 3.0, 0.8);
}

#[test]
fn double_integrators_on_directed_graphs_correct_their_crossings_too() {
    // A directed 20x20 grid (weight 1 to the right and down, 0.5 back):
    // velocities keep crossing their levels over [0, 20].
    let side = 20;
    let mut edges = Vec::new();
    for k in 0..side * side {
        if (k + 1) % side != 0 {
            edges.extend([(k, k + 1, 1.0), (k + 1, k, 0.5)]);
        }
        if k + side < side * side {
            edges.extend([(k, k + side, 1.0), (k + side, k, 0.5)]);
        }
    }
    let n = side * side;
    let g = Graph::from_edges(n, &edges, true).unwrap();
    let m = DoubleIntegrator::new(g, Saturation::symmetric(1.0).unwrap()).unwrap();
    let x0 = [
        states_with_mean(n, -2.0, 2.0, 0.0, 3),
        states_with_mean(n, -3.0, 3.0, 0.0, 4),
    ]
    .concat();
    corrections_pay(&m, &x0, (0.0, 20.0), 3.0, 0.85);
}
