//! Runs the small-case solve in a loop, for profilers:
//! `cargo build --release -p satcons-benches --example profile_small && perf record target/release/examples/profile_small [LOOPS]`
use satcons_benches::small_case;
use satcons_core::ode::{solve, Options, Output};

fn main() {
    let (m, x0) = small_case();
    let opts = Options {
        output: Output {
            t_eval: Some(vec![50.0]),
            ..Output::default()
        },
        ..Options::default()
    };
    let loops: usize = std::env::args()
        .nth(1)
        .map_or(3000, |a| a.parse().expect("a loop count"));
    let mut nfev = 0;
    for _ in 0..loops {
        nfev += solve(&m, (0.0, 50.0), &x0, &opts)
            .expect("valid run")
            .stats
            .nfev;
    }
    println!("{nfev} evaluations");
}
