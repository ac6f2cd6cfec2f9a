//! Entry points shared by the cargo-fuzz targets (`fuzz/`) and the
//! regression tests that replay their corpus: each must return normally on
//! any input, whatever bytes it is given.

use crate::graph::Graph;
use crate::model::SingleIntegrator;
use crate::ode::{solve, Limits, Options, StepControl};
use crate::saturation::Saturation;
use crate::scenario::Scenario;

/// Parses arbitrary bytes as a scenario file and, when it is valid and
/// small, runs it for a bounded number of steps.
pub fn scenario(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(mut s) = Scenario::parse(text, None) {
        if s.model.n() <= 64 {
            s.options.limits.max_steps = 200;
            s.options.output.t_eval = None;
            let _ = solve(&s.model, s.t_span, &s.x0, &s.options);
        }
    }
}

/// Builds a graph from arbitrary bytes (an agent count, then edge triples)
/// and, when that succeeds, a short saturated simulation on it.
pub fn graph_and_run(data: &[u8]) {
    if data.len() < 3 {
        return;
    }
    let n = data[0] as usize % 17;
    let directed = data[1] & 1 == 1;
    let level = f64::from(data[2]) / 16.0;
    let edges: Vec<(usize, usize, f64)> = data[3..]
        .chunks_exact(3)
        .map(|c| {
            (
                c[0] as usize % 20,
                c[1] as usize % 20,
                f64::from(c[2] as i8) / 8.0,
            )
        })
        .collect();
    let Ok(g) = Graph::from_edges(n, &edges, directed) else {
        return;
    };
    let _ = g.is_connected();
    let _ = g.left_null_vector();
    let _ = g.laplacian_spectrum();
    let Ok(sat) = Saturation::symmetric(level) else {
        return;
    };
    let Ok(m) = SingleIntegrator::fixed(g, sat) else {
        return;
    };
    let x0: Vec<f64> = (0..n).map(|i| (i as f64 - 3.0) * level).collect();
    let opts = Options {
        step: StepControl {
            locate_kinks: data[1] & 2 == 2,
            ..StepControl::default()
        },
        limits: Limits {
            max_steps: 500,
            ..Limits::default()
        },
        ..Options::default()
    };
    if let Ok(sol) = solve(&m, (0.0, 5.0), &x0, &opts) {
        assert!(sol.t_final <= 5.0);
    }
}
