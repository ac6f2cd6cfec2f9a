//! What the invariant monitors cost per accepted step on the small case,
//! part by part, against one right-hand side (best of five loops of 2·10⁶
//! calls each): `cargo run --release -p satcons-benches --example monitor_cost`
use std::hint::black_box;
use std::time::Instant;

use satcons_benches::small_case;
use satcons_core::ode::monitor::Monitor;
use satcons_core::ode::OdeSystem;

fn per_call(label: &str, mut f: impl FnMut()) {
    let calls = 2_000_000;
    let best = (0..5)
        .map(|_| {
            let t = Instant::now();
            for _ in 0..calls {
                f();
            }
            t.elapsed().as_secs_f64() / calls as f64
        })
        .fold(f64::INFINITY, f64::min);
    println!("{label}: {:.1} ns", 1e9 * best);
}

fn main() {
    let p = small_case();
    let (m, x0) = (p.model, p.x0);
    let sum_x = &m.linear_invariants()[0];
    per_call("linear invariant (sum x and its scale)", || {
        black_box(sum_x.eval(0.0, black_box(&x0)));
    });
    per_call("storage function", || {
        black_box(m.storage(0.0, black_box(&x0)));
    });
    let mut monitor = Monitor::new(&m, 0.0, &x0, false);
    per_call(
        "Monitor::observe (all of them, with the order bounds)",
        || {
            black_box(monitor.observe(&m, 1.0, black_box(&x0), 0.1, None));
        },
    );
    let mut dx = vec![0.0; x0.len()];
    per_call("one right-hand side", || {
        m.rhs(0.0, black_box(&x0), black_box(&mut dx));
    });
}
