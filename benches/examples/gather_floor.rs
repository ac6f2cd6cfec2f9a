//! What the random gathers of the right-hand side cost on their own, against
//! the whole kernel, on random 6-regular networks (one thread, best of 20):
//! `cargo run --release -p satcons-benches --example gather_floor`
//!
//! The floor is [`satcons_benches::gather_floor`]: `y[j]` summed over every
//! column index in four independent sums (no rows, no dependency chain), the
//! fastest any CSR kernel over this graph can visit its nonzeros; the
//! streaming triad bound in benches/README.md does not describe this part of
//! the step. criterion's `gather_floor` group measures the same next to the
//! step.
use std::hint::black_box;
use std::time::Instant;

use satcons_benches::{gather_floor, gather_inputs};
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
        let g = Graph::random_regular(6, n, 1).expect("valid parameters");
        let (cols, y) = gather_inputs(&g);
        let gathers = best(|| gather_floor(&cols, &y, 1));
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
