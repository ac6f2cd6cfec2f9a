//! criterion benches: the Runge–Kutta–Chebyshev and RODAS integrators
//! against Dormand–Prince on a large geometric network, where Dormand–Prince is held
//! to its stability limit: a saturated 100 x 100 grid (s = 1), x0 uniform
//! on [-5, 5] (seed 0) shifted to mean 0.3 (consensus) or 1.3 (no consensus:
//! agents stay saturated), rtol 1e-6, atol 1e-9.
//!
//! `cargo bench -p satcons-benches --bench stiff` times the three on [0, 1000].
//! With `SATCONS_STIFF_TABLE=1` it instead prints, for each mean, a table of
//! wall time, evaluations, steps and errors against a tight Dormand–Prince
//! reference, on [0, 1000] and on [0, 15000].

use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{criterion_group, BenchmarkId, Criterion};
use satcons_core::graph::Graph;
use satcons_core::model::SingleIntegrator;
use satcons_core::ode::{solve, solve_rkc, solve_rodas, Monitors, Options, Output, Solution};
use satcons_core::problems::uniform_state;
use satcons_core::saturation::Saturation;

/// The grid model and its initial state at `mean`.
fn grid_case(mean: f64) -> (SingleIntegrator, Vec<f64>) {
    let g = Graph::grid(&[100, 100]).expect("valid grid");
    let n = g.n();
    let s = Saturation::symmetric(1.0).expect("valid level");
    let m = SingleIntegrator::fixed(g, s).expect("valid model");
    (m, uniform_state(n, -5.0, 5.0, mean, 0))
}

/// rtol 1e-6, atol 1e-9, output at `t_eval` only, no monitors.
fn options(t_eval: Vec<f64>, steady_tol: Option<f64>) -> Options {
    Options {
        rtol: 1e-6,
        atol: 1e-9,
        output: Output {
            t_eval: Some(t_eval),
            ..Output::default()
        },
        monitor: Monitors {
            steady_tol,
            check_invariants: false,
            ..Monitors::default()
        },
        ..Options::default()
    }
}

fn grid(c: &mut Criterion) {
    let mut g = c.benchmark_group("grid100x100_to_1000");
    g.sample_size(10).measurement_time(Duration::from_secs(20));
    for mean in [0.3, 1.3] {
        let (m, x0) = grid_case(mean);
        let opts = options(vec![1000.0], None);
        g.bench_with_input(BenchmarkId::new("rkc", mean), &mean, |b, _| {
            b.iter(|| solve_rkc(&m, (0.0, 1000.0), black_box(&x0), &opts).expect("valid run"))
        });
        g.bench_with_input(BenchmarkId::new("dopri5", mean), &mean, |b, _| {
            b.iter(|| solve(&m, (0.0, 1000.0), black_box(&x0), &opts).expect("valid run"))
        });
        g.bench_with_input(BenchmarkId::new("rodas", mean), &mean, |b, _| {
            b.iter(|| solve_rodas(&m, (0.0, 1000.0), black_box(&x0), &opts).expect("valid run"))
        });
    }
}

criterion_group!(benches, grid);

/// One timed run.
fn timed(f: impl FnOnce() -> Solution) -> (Solution, f64) {
    let start = Instant::now();
    let sol = f();
    (sol, start.elapsed().as_secs_f64())
}

/// Largest absolute difference.
fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

fn row(name: &str, sol: &Solution, secs: f64, err: f64, mean: f64) {
    let s = &sol.stats;
    let spread = sol
        .last()
        .iter()
        .map(|v| (v - mean).abs())
        .fold(0.0, f64::max);
    println!(
        "| {name} | {:.1} | {secs:.2} | {} | {} | {} | {err:.2e} | {spread:.2e} |",
        sol.t_final, s.nfev, s.naccept, s.nreject,
    );
}

/// The table for one mean: on [0, 1000] and [0, 15000], the error against a
/// tight Dormand–Prince reference at the end, and the distance to the mean
/// of x0 (the consensus value at mean 0.3).
fn table_for(mean: f64) {
    let (m, x0) = grid_case(mean);
    for t1 in [1000.0, 15000.0] {
        let span = (0.0, t1);
        let opts = options(vec![t1], None);
        let reference = Options {
            rtol: 1e-11,
            atol: 1e-13,
            ..opts.clone()
        };
        let exact = solve(&m, span, &x0, &reference).expect("valid run");
        println!("\nmean {mean}: [0, {t1}], error = max |x - x_ref| at t = {t1}");
        println!("| method | t_final | time (s) | nfev | accepted | rejected | error | max abs(x - mean) |");
        println!("|---|---|---|---|---|---|---|---|");
        let (r, secs) = timed(|| solve_rkc(&m, span, &x0, &opts).expect("valid run"));
        row("rkc", &r, secs, max_diff(r.last(), exact.last()), mean);
        let (d, secs) = timed(|| solve(&m, span, &x0, &opts).expect("valid run"));
        row("dopri5", &d, secs, max_diff(d.last(), exact.last()), mean);
        println!("(reference: {:?})", exact.stats);
    }
}

fn main() {
    if std::env::var_os("SATCONS_STIFF_TABLE").is_some() {
        for mean in [0.3, 1.3] {
            table_for(mean);
        }
        return;
    }
    benches();
    Criterion::default().configure_from_args().final_summary();
}
