//! What the random gathers of the right-hand side cost on their own, against
//! the whole kernel, on random 6-regular networks (one thread, best of 20):
//! `cargo run --release -p satcons-benches --example gather_floor`
//!
//! The floor sums `y[j]` over every column index in four independent sums
//! (no row structure, no dependency chain), so it is the fastest any CSR
//! kernel over this graph can visit its nonzeros; the streaming triad
//! bound in benches/README.md does not describe this part of the step.
use std::hint::black_box;
use std::time::Instant;

use satcons_core::graph::Graph;
use satcons_core::kernel::Kernel;
use satcons_core::saturation::Saturation;

fn best(mut f: impl FnMut() -> f64) -> f64 {
    (0..20)
        .map(|_| {
            let t = Instant::now();
            black_box(f());
            t.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min)
}

fn main() {
    let sat = Saturation::symmetric(1.0).expect("valid level");
    for n in [10_000usize, 100_000, 1_000_000] {
        let g = Graph::random_regular(n, 6, 1).expect("valid parameters");
        let cols: Vec<u32> = g
            .adjacency()
            .col_indices()
            .iter()
            .map(|&j| j as u32)
            .collect();
        let y: Vec<f64> = (0..n.next_power_of_two())
            .map(|i| 1e-6 * i as f64)
            .collect();
        let mask = y.len() - 1;
        let gathers = best(|| {
            let mut s = [0.0; 4];
            let (quads, _) = cols.as_chunks::<4>();
            for q in quads {
                for l in 0..4 {
                    s[l] += y[q[l] as usize & mask];
                }
            }
            (s[0] + s[1]) + (s[2] + s[3])
        });
        let kernel = Kernel::new(&g);
        let x = &y[..n];
        let mut out = vec![0.0; n];
        let rhs = best(|| {
            kernel.apply_saturated_with(&sat, black_box(x), &mut out, 1);
            out[0]
        });
        let per = |s: f64| 1e9 * s / cols.len() as f64;
        println!(
            "N = {n}: per nonzero, gathers alone {:.2} ns, whole RHS {:.2} ns ({:.2}x); \
             six RHS gathers per step at the floor: {:.2} ms",
            per(gathers),
            per(rhs),
            rhs / gathers,
            6e3 * gathers
        );
    }
}
