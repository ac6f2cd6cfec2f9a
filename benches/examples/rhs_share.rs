//! The small case's time outside right-hand-side calls, from paired runs:
//! each round times one whole solve and then `nfev` calls of the RHS, so
//! both see the same machine load (criterion times them minutes apart,
//! which on a shared machine moves the share by several points).
//! `cargo run --release -p satcons-benches --example rhs_share [ROUNDS]`
use std::hint::black_box;
use std::time::Instant;

use satcons_benches::small_case;
use satcons_core::ode::{solve, Monitors, OdeSystem, Options, Output};

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let rounds: usize = std::env::args()
        .nth(1)
        .map_or(400, |a| a.parse().expect("a round count"));
    let p = small_case();
    let (m, x0, span) = (&p.model, &p.x0, p.t_span);
    let mut dx = vec![0.0; x0.len()];
    for (label, check_invariants) in [
        ("invariant monitors on (default)", true),
        ("monitors off", false),
    ] {
        let opts = Options {
            output: Output {
                t_eval: Some(vec![span.1]),
                ..Output::default()
            },
            monitor: Monitors {
                check_invariants,
                ..Monitors::default()
            },
            ..Options::default()
        };
        let nfev = solve(m, span, x0, &opts).expect("valid run").stats.nfev;
        let (mut whole, mut rhs) = (Vec::new(), Vec::new());
        for _ in 0..rounds {
            let t = Instant::now();
            black_box(solve(m, span, black_box(x0), &opts).expect("valid run"));
            whole.push(t.elapsed().as_secs_f64());
            let t = Instant::now();
            for _ in 0..nfev {
                m.rhs(span.0, black_box(x0), black_box(&mut dx));
            }
            rhs.push(t.elapsed().as_secs_f64());
        }
        let shares: Vec<f64> = whole.iter().zip(&rhs).map(|(w, r)| 1.0 - r / w).collect();
        let (w, r) = (median(whole), median(rhs));
        println!(
            "{label}: solve {:.1} us, {nfev} x RHS {:.1} us ({:.0} ns each); \
             outside RHS {:.1}% (median of {rounds} paired rounds)",
            1e6 * w,
            1e6 * r,
            1e9 * r / nfev as f64,
            100.0 * median(shares)
        );
    }
}
