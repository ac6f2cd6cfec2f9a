//! Runs the small-case solve in a loop, for profilers:
//! `cargo build --release -p satcons-benches --example profile_small && perf record target/release/examples/profile_small [LOOPS]`
use satcons_benches::small_case;
use satcons_core::ode::{solve, Options, Output};

fn main() {
    let p = small_case();
    let (m, x0, span) = (&p.model, &p.x0, p.t_span);
    let opts = Options {
        output: Output {
            t_eval: Some(vec![span.1]),
            ..Output::default()
        },
        ..Options::default()
    };
    let loops: usize = std::env::args()
        .nth(1)
        .map_or(3000, |a| a.parse().expect("a loop count"));
    let mut nfev = 0;
    for _ in 0..loops {
        nfev += solve(m, span, x0, &opts).expect("valid run").stats.nfev;
    }
    println!("{nfev} evaluations");
}
