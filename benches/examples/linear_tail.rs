//! The 100x100 grid to consensus, dopri5 against the auto method (which
//! hands over to the exact linear propagator): wall time, work, agreement.
//!
//! `cargo run --release -p satcons-benches --example linear_tail [side] [mean] [t_end]`

use std::time::Instant;

use satcons_core::ode::{solve, Method, Monitors, Options};
use satcons_core::problems;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let side: usize = args.get(1).map_or(100, |s| s.parse().unwrap());
    let mean: f64 = args.get(2).map_or(0.3, |s| s.parse().unwrap());
    let t_end: f64 = args.get(3).map_or(15000.0, |s| s.parse().unwrap());
    // GRAPH=ring runs a ring of side agents instead of a side x side grid.
    let p = match std::env::var("GRAPH").as_deref() {
        Ok("ring") => {
            let g = satcons_core::graph::Graph::ring(side, 1).unwrap();
            let s = satcons_core::saturation::Saturation::symmetric(1.0).unwrap();
            let mut p = problems::grid(&[2], mean, t_end).unwrap();
            p.model = satcons_core::model::SingleIntegrator::fixed(g, s).unwrap();
            p.x0 = problems::uniform_state(side, -5.0, 5.0, mean, 0);
            p
        }
        _ => problems::grid(&[side, side], mean, t_end).unwrap(),
    };
    let mut last = None;
    let methods = match std::env::var("ONLY").as_deref() {
        Ok("auto") => vec![Method::Auto],
        Ok("dopri5") => vec![Method::Dopri5],
        _ => vec![Method::Auto, Method::Dopri5],
    };
    for method in methods {
        let opts = Options {
            method,
            monitor: Monitors {
                steady_tol: std::env::var("STEADY").ok().map(|s| s.parse().unwrap()),
                ..Monitors::default()
            },
            ..Options::default()
        };
        let start = Instant::now();
        let sol = solve(&p.model, p.t_span, &p.x0, &opts).unwrap();
        let secs = start.elapsed().as_secs_f64();
        let x = sol.x_final.clone();
        let spread =
            x.iter().copied().fold(f64::MIN, f64::max) - x.iter().copied().fold(f64::MAX, f64::min);
        println!(
            "{:?}: {secs:.3} s, t_final {:.1}, {}, nfev {} nmatvec {} nstep {} nlinear {}, spread {spread:.2e}, {}; invariants {:?}",
            method, sol.t_final, sol.status.message(), sol.stats.nfev, sol.stats.nmatvec, sol.stats.nstep, sol.stats.nlinear, sol.method(), sol.invariants.summary()
        );
        if let Some(prev) = last.replace(x.clone()) {
            let prev: Vec<f64> = prev;
            let d = prev
                .iter()
                .zip(&x)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            println!("max |auto - dopri5| at the ends: {d:.2e}");
        }
    }
}
