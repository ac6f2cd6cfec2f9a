//! Time per Dormand–Prince step on a random 6-regular network, best of five
//! runs of ten fixed steps, for A/B comparisons on a noisy machine:
//! `cargo run --release -p satcons-benches --example profile_large [N]`
use std::time::Instant;

use satcons_benches::{fixed_steps, regular_case};
use satcons_core::ode::solve;

fn main() {
    let n: usize = std::env::args()
        .nth(1)
        .map_or(100_000, |a| a.parse().expect("a network size"));
    let (m, x) = regular_case(n);
    let (h, steps) = (0.02, 10);
    let opts = fixed_steps(h, h * steps as f64);
    let best = (0..5)
        .map(|_| {
            let t = Instant::now();
            let sol = solve(&m, (0.0, h * steps as f64), &x, &opts).expect("valid run");
            assert_eq!(sol.stats.naccept, steps);
            t.elapsed().as_secs_f64() / steps as f64
        })
        .fold(f64::INFINITY, f64::min);
    println!("N = {n}: {:.3} ms per step", 1e3 * best);
}
