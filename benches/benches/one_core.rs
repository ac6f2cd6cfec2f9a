//! criterion, `rhs_one_core`: the right-hand side and one fixed DP5 step at
//! 10^6 agents on one core, on the random 6-regular `regular6` and on the
//! 100x100x100 grid, beside the same core's triad and random-line rates,
//! the two rates that bound them (`examples/one_core` turns them into the
//! bound; `benches/compare.py --only onecore` tabulates it beside scipy).
//!
//! `taskset -c 0 cargo bench -p satcons-benches --bench one_core`: the RHS is
//! forced to one thread whatever the affinity, the step takes its thread
//! count from the cores the process may use (its id names the count).

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use satcons_benches::{fixed_steps, random_line_sum, triad_pass};
use satcons_core::ode::solve;
use satcons_core::problems;

const N: usize = 1_000_000;

fn rhs_one_core(c: &mut Criterion) {
    let mut g = c.benchmark_group("rhs_one_core");
    g.sample_size(10).measurement_time(Duration::from_secs(3));
    // The triad over the RHS's footprint (about 56 bytes an agent).
    let len = 56 * N / 24;
    let (mut a, b, d) = (vec![0.0f64; len], vec![1.0f64; len], vec![2.0f64; len]);
    g.throughput(Throughput::Bytes(32 * len as u64));
    g.bench_function("triad", |bch| {
        bch.iter(|| {
            triad_pass(&mut a, &b, &d);
            black_box(&a);
        })
    });
    // Six random lines an agent from a y the size of the kernel's padded y.
    let y: Vec<f64> = (0..N.next_power_of_two())
        .map(|i| 1e-6 * i as f64)
        .collect();
    g.throughput(Throughput::Elements(6 * N as u64));
    g.bench_function("random_lines", |bch| {
        bch.iter(|| random_line_sum(black_box(&y), 6 * N))
    });
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let cases = [
        (
            "regular6",
            problems::regular(N).expect("the named problem builds"),
        ),
        (
            "grid100x100x100",
            problems::grid(&[100, 100, 100], 0.3, 0.2).expect("the named problem builds"),
        ),
    ];
    g.throughput(Throughput::Elements(N as u64));
    for (name, p) in &cases {
        let kernel = p.model.kernel().expect("fixed graph");
        let mut out = vec![0.0; N];
        g.bench_function(BenchmarkId::new("rhs", name), |bch| {
            bch.iter(|| {
                kernel.apply_saturated_with(p.model.saturation(), black_box(&p.x0), &mut out, 1)
            })
        });
        // Solves of 1 and of 6 fixed steps: a step is a fifth of the
        // difference (a solve's work vectors and first stage come once).
        for steps in [1usize, 6] {
            let t = 0.02 * steps as f64;
            let opts = fixed_steps(0.02, t);
            let id = format!("dp5_{steps}_steps_on_{cores}_cores");
            g.bench_function(BenchmarkId::new(id, name), |bch| {
                bch.iter(|| solve(&p.model, (0.0, t), black_box(&p.x0), &opts).expect("valid run"))
            });
        }
    }
}

criterion_group!(benches, rhs_one_core);
criterion_main!(benches);
