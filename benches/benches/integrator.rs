//! criterion benches: the RHS kernel and one Dormand–Prince step by network
//! size, the small-case whole solve against ode_solvers on the identical RHS,
//! the machine's triad bandwidth and the RHS's gather floor measured in the
//! same run.
//!
//! `cargo bench -p satcons-benches` (numbers in benches/README.md).

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use ode_solvers::{DVector, Dopri5, OutputType, System};
use satcons_benches::{fixed_steps, gather_floor, gather_inputs, regular_case, small_case};
use satcons_core::model::SingleIntegrator;
use satcons_core::ode::{solve, Monitors, OdeSystem, Options, Output, StepControl};

const SIZES: [usize; 4] = [50, 10_000, 100_000, 1_000_000];

fn rhs(c: &mut Criterion) {
    let mut g = c.benchmark_group("rhs");
    g.sample_size(20).measurement_time(Duration::from_secs(3));
    for n in SIZES {
        let (m, x) = regular_case(n);
        let mut dx = vec![0.0; n];
        let kernel = m.kernel().expect("fixed graph");
        g.throughput(Throughput::Elements(n as u64));
        for threads in [1usize, 2] {
            g.bench_with_input(
                BenchmarkId::new(format!("threads_{threads}"), n),
                &n,
                |b, _| {
                    b.iter(|| {
                        kernel.apply_saturated_with(
                            m.saturation(),
                            black_box(&x),
                            black_box(&mut dx),
                            threads,
                        )
                    })
                },
            );
        }
    }
}

fn dp5_step(c: &mut Criterion) {
    let mut g = c.benchmark_group("dp5_step_x10");
    g.sample_size(10).measurement_time(Duration::from_secs(4));
    for n in SIZES {
        let (m, x) = regular_case(n);
        let opts = fixed_steps(0.02, 0.2);
        g.throughput(Throughput::Elements(n as u64));
        g.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| solve(&m, (0.0, 0.2), black_box(&x), &opts).expect("valid run"))
        });
    }
}

/// ode_solvers' view of the same model: the identical right-hand side.
struct Adapter<'a>(&'a SingleIntegrator);

impl System<f64, DVector<f64>> for Adapter<'_> {
    fn system(&self, t: f64, y: &DVector<f64>, dy: &mut DVector<f64>) {
        self.0.rhs(t, y.as_slice(), dy.as_mut_slice());
    }
}

fn small(c: &mut Criterion) {
    let p = small_case();
    let (m, x0) = (&p.model, &p.x0);
    let (t0, t1) = p.t_span;
    let (rtol, atol) = (1e-6, 1e-9);
    let opts = Options {
        rtol,
        atol,
        output: Output {
            t_eval: Some(vec![t1]),
            ..Output::default()
        },
        ..Options::default()
    };
    let kinks = Options {
        step: StepControl {
            locate_kinks: true,
            ..StepControl::default()
        },
        ..opts.clone()
    };
    let bare = Options {
        monitor: Monitors {
            check_invariants: false,
            ..Monitors::default()
        },
        ..opts.clone()
    };
    let sol = solve(m, p.t_span, x0, &opts).expect("valid run");
    println!("small case ({}): satcons nfev = {}", p.name, sol.stats.nfev);
    let mut g = c.benchmark_group("small_case");
    g.bench_function("satcons", |b| {
        b.iter(|| solve(m, p.t_span, black_box(x0), &opts).expect("valid run"))
    });
    g.bench_function("satcons_no_invariant_checks", |b| {
        b.iter(|| solve(m, p.t_span, black_box(x0), &bare).expect("valid run"))
    });
    g.bench_function("satcons_kinks", |b| {
        b.iter(|| solve(m, p.t_span, black_box(x0), &kinks).expect("valid run"))
    });
    g.bench_function("ode_solvers_dopri5", |b| {
        b.iter(|| {
            let mut s = Dopri5::from_param(
                Adapter(m),
                t0,
                t1,
                t1 - t0,
                DVector::from_column_slice(black_box(x0)),
                rtol,
                atol,
                0.9,
                0.04,
                0.2,
                10.0,
                t1 - t0,
                0.0,
                100_000,
                1000,
                OutputType::Sparse,
            );
            let stats = s.integrate().expect("valid run");
            black_box((stats.num_eval, s.y_out().last().map(|y| y[0])))
        })
    });
    let mut dx = vec![0.0; x0.len()];
    g.bench_function("one_rhs", |b| {
        b.iter(|| m.rhs(t0, black_box(x0), black_box(&mut dx)))
    });
}

fn triad(c: &mut Criterion) {
    let mut g = c.benchmark_group("triad");
    g.sample_size(10).measurement_time(Duration::from_secs(3));
    for n in [100_000usize, 1_000_000, 10_000_000] {
        let (mut a, b, d) = (vec![0.0f64; n], vec![1.0f64; n], vec![2.0f64; n]);
        // Bytes moved: read b and d, write a (plus its write-allocate read).
        g.throughput(Throughput::Bytes(32 * n as u64));
        g.bench_with_input(BenchmarkId::from_parameter(n), &n, |bch, _| {
            bch.iter(|| {
                for ((ai, bi), di) in a.iter_mut().zip(&b).zip(&d) {
                    *ai = bi + 3.0 * di;
                }
                black_box(&a);
            })
        });
    }
}

/// The random gathers of one RHS on their own (see
/// `satcons_benches::gather_floor`), on the threads the kernel uses: six of
/// them plus the step's streams at the triad bound a DP5 step from below.
fn gathers(c: &mut Criterion) {
    let mut g = c.benchmark_group("gather_floor");
    g.sample_size(10).measurement_time(Duration::from_secs(3));
    for n in [100_000usize, 1_000_000] {
        let graph = satcons_core::graph::Graph::random_regular(6, n, 1).expect("valid parameters");
        let (cols, y) = gather_inputs(&graph);
        g.throughput(Throughput::Elements(cols.len() as u64));
        for threads in [1usize, 2] {
            g.bench_with_input(
                BenchmarkId::new(format!("threads_{threads}"), n),
                &n,
                |b, _| b.iter(|| gather_floor(black_box(&cols), black_box(&y), threads)),
            );
        }
    }
}

criterion_group!(benches, small, rhs, dp5_step, triad, gathers);
criterion_main!(benches);
