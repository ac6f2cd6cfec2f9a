//! criterion benches: `lambda_2` and `lambda_max` of the sparse spectral
//! path (the 300 x 300 grid, a random 6-regular graph of 10^5 agents) and the
//! directed left null vector of a ring of 10^5 agents.
//!
//! `cargo bench -p satcons-benches --bench spectra`; `benches/spectra.py`
//! times the same through Python against scipy's `eigsh` and writes
//! `benches/results/spectra.md`.

use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use satcons_core::graph::Graph;
use satcons_core::spectra;

fn spectra(c: &mut Criterion) {
    let mut g = c.benchmark_group("spectra");
    g.sample_size(10).measurement_time(Duration::from_secs(10));
    let grid = Graph::grid(&[300, 300]).expect("grid");
    let regular = Graph::random_regular(6, 100_000, 1).expect("random regular graph");
    g.bench_function("lambda2_grid_300x300", |b| {
        b.iter(|| grid.algebraic_connectivity().expect("lambda_2"))
    });
    g.bench_function("lambda2_regular6_1e5", |b| {
        b.iter(|| regular.algebraic_connectivity().expect("lambda_2"))
    });
    g.bench_function("lambda_max_regular6_1e5", |b| {
        b.iter(|| regular.lambda_max().expect("lambda_max"))
    });
    let n = 100_000;
    let edges: Vec<_> = (0..n).map(|i| (i, (i + 1) % n, 1.0)).collect();
    let ring = Graph::from_edges(n, &edges, true).expect("directed ring");
    g.bench_function("left_null_vector_directed_ring_1e5", |b| {
        b.iter(|| ring.left_null_vector().expect("p"))
    });
    g.finish();
}

/// Dense against sparse `lambda_2` by size: where `spectra::SPARSE_FROM` comes from.
fn crossover(c: &mut Criterion) {
    let mut g = c.benchmark_group("crossover");
    g.sample_size(10).measurement_time(Duration::from_secs(2));
    for side in [10usize, 14, 20, 28] {
        let grid = Graph::grid(&[side, side]).expect("grid");
        let n = side * side;
        let regular = Graph::random_regular(6, n, 1).expect("random regular graph");
        for (name, graph) in [("grid", &grid), ("regular6", &regular)] {
            g.bench_function(format!("dense_{name}_{n}"), |b| {
                b.iter(|| graph.laplacian_spectrum().expect("spectrum")[1])
            });
            g.bench_function(format!("sparse_{name}_{n}"), |b| {
                b.iter(|| spectra::smallest_eigenvalues(graph, 2).expect("lambda_2")[1])
            });
        }
    }
    g.finish();
}

criterion_group!(benches, spectra, crossover);
criterion_main!(benches);
