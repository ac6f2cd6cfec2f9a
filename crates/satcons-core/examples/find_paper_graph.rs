//! Searches seeded Erdős–Rényi graphs G(50, p) for one whose Laplacian has
//! lambda_2 and lambda_50 close to the paper's Section 6.1 values (0.5327 and
//! 12.3631); this is how `examples/scenarios/6_1_*.toml` got their seed.
//!
//! `cargo run --release -p satcons-core --example find_paper_graph`
use satcons_core::graph::Graph;

fn main() {
    let (l2_paper, lmax_paper) = (0.5327, 12.3631);
    let mut best = (f64::INFINITY, 0.0, 0, 0.0, 0.0);
    for &p in &[0.08, 0.09, 0.10, 0.11, 0.12] {
        for seed in 0..4000u64 {
            let g = Graph::erdos_renyi(50, p, seed).expect("valid parameters");
            if !g.is_connected() {
                continue;
            }
            let ev = g.laplacian_spectrum().expect("small graph");
            let (l2, lmax) = (ev[1], ev[49]);
            let d = ((l2 - l2_paper) / l2_paper).abs() + ((lmax - lmax_paper) / lmax_paper).abs();
            if d < best.0 {
                best = (d, p, seed, l2, lmax);
            }
        }
    }
    let (d, p, seed, l2, lmax) = best;
    println!("p = {p}, seed = {seed}: lambda_2 = {l2:.4}, lambda_50 = {lmax:.4} (relative distance {d:.2e})");
}
