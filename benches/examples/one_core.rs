//! The right-hand side and one fixed Dormand–Prince step at 10^6 agents on
//! one core, beside that core's streaming and random-gather rates and the
//! bound they give for each graph:
//! `taskset -c 0 cargo run --release -p satcons-benches --example one_core`
//! (`--json` prints the numbers for `benches/compare.py --only onecore`).
//!
//! Two graphs of 10^6 agents: the random 6-regular `regular6`, whose
//! gathers `y[j]` land on a random cache line each, and the 100x100x100
//! grid, whose neighbours `i +- 1, +- 100, +- 10^4` sit in lines that the
//! row pass has just streamed (within 160 kB, in L2). The bound of one RHS
//! is `stream bytes / triad rate + random lines / gather rate`: the bytes of
//! the contiguous streams as [`satcons_benches::rhs_stream_bytes`] counts
//! them, and for `regular6` one line per nonzero at the rate of
//! [`satcons_benches::random_lines`] over a `y` of the same size. A step's
//! bound adds the stage combinations' streams to six of those.
//!
//! The step runs on one thread only where the process has one core
//! (`taskset -c 0`): the kernel takes its thread count from the cores it may
//! run on. The RHS alone is forced to one thread whatever the affinity.
use std::hint::black_box;

use satcons_benches::{
    best_of as best, fixed_steps, random_lines, rhs_stream_bytes, triad, StreamCount, STEP_VECTOR_BYTES,
};
use satcons_core::model::{SingleIntegrator, Topology};
use satcons_core::ode::{solve, Method};
use satcons_core::problems;

struct Case {
    name: &'static str,
    model: SingleIntegrator,
    x0: Vec<f64>,
    /// Whether the gathers land on random lines (else on streamed ones).
    random: bool,
}

fn main() {
    let json = std::env::args().any(|a| a == "--json");
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let n = 1_000_000usize;
    let reg = problems::regular(n).expect("the named problem builds");
    let grid = problems::grid(&[100, 100, 100], 0.3, 0.2).expect("the named problem builds");
    let cases = [
        Case {
            name: "regular6",
            model: reg.model,
            x0: reg.x0,
            random: true,
        },
        Case {
            name: "grid100^3",
            model: grid.model,
            x0: grid.x0,
            random: false,
        },
    ];
    // The triad over the RHS's footprint (x, y, out, offsets, 6 columns per
    // agent: about 56 B per agent) and over the step's (twelve vectors
    // more), so that each runs from the memory level its kernel runs from.
    let triad_rhs = triad(56 * n / 24, 10);
    let triad_step = triad(150 * n / 24, 5);
    // Random lines of a y the size of the kernel's padded y.
    let lines = random_lines(n.next_power_of_two(), 6 * n, 10);
    let mut rows = Vec::new();
    for c in &cases {
        let Topology::Fixed(g) = c.model.topology() else {
            unreachable!("both cases are fixed graphs")
        };
        let kernel = c.model.kernel().expect("fixed graph");
        let sat = c.model.saturation();
        let mut out = vec![0.0; n];
        let rhs = best(20, || {
            kernel.apply_saturated_with(sat, black_box(&c.x0), &mut out, 1);
            black_box(&out);
        });
        // Per step, from runs of 2 and 7 fixed steps: the difference leaves
        // out what a solve costs once (its work vectors, its first stage).
        // `bare`: Hairer's step and nothing else: `method = dopri5` (the
        // default `auto` tests every step for the linear tail and for
        // stiffness), no kink location and no invariant checks.
        let h = 0.02;
        let run = |steps: usize, bare: bool| {
            let mut opts = fixed_steps(h, h * steps as f64);
            if bare {
                opts.method = Method::Dopri5;
                opts.monitor.check_invariants = false;
                opts.step.locate_kinks = false;
            }
            best(3, || {
                let sol =
                    solve(&c.model, (0.0, h * steps as f64), &c.x0, &opts).expect("valid run");
                assert_eq!(sol.stats.naccept, steps);
                black_box(sol);
            })
        };
        let step = (run(7, false) - run(2, false)) / 5.0;
        let step_bare = (run(7, true) - run(2, true)) / 5.0;
        let nnz = g.adjacency().nnz();
        let count = StreamCount {
            n,
            nnz,
            random: c.random,
        };
        let stream = rhs_stream_bytes(count, false);
        let fused = rhs_stream_bytes(count, true);
        let gathered = if c.random { nnz as f64 } else { 0.0 };
        let bound = |bytes: f64, rate: f64| bytes / rate + gathered / lines;
        let rhs_bound = bound(stream, triad_rhs);
        let rhs_bound_fused = bound(fused, triad_rhs);
        let step_bound = 6.0 * (stream / triad_step + gathered / lines)
            + STEP_VECTOR_BYTES * n as f64 / triad_step;
        rows.push((c.name, nnz, rhs, step, stream, fused, gathered, rhs_bound, rhs_bound_fused, step_bound, step_bare));
    }
    if json {
        let cases: Vec<String> = rows
            .iter()
            .map(|r| {
                format!(
                    "{{\"name\": \"{}\", \"nnz\": {}, \"rhs_s\": {:e}, \"step_s\": {:e}, \
                     \"stream_bytes\": {:e}, \"stream_bytes_fused\": {:e}, \"random_lines\": {:e}, \
                     \"rhs_bound_s\": {:e}, \"rhs_bound_fused_s\": {:e}, \"step_bound_s\": {:e}, \
                     \"step_bare_s\": {:e}}}",
                    r.0, r.1, r.2, r.3, r.4, r.5, r.6, r.7, r.8, r.9, r.10
                )
            })
            .collect();
        println!(
            "{{\"n\": {n}, \"cores\": {cores}, \"triad_rhs_bytes_per_s\": {triad_rhs:e}, \
             \"triad_step_bytes_per_s\": {triad_step:e}, \"lines_per_s\": {lines:e}, \
             \"step_vector_bytes_per_agent\": {STEP_VECTOR_BYTES}, \"cases\": [{}]}}",
            cases.join(", ")
        );
        return;
    }
    println!(
        "one core ({cores} available to the step); triad {:.1} GB/s over the RHS's footprint, \
         {:.1} GB/s over the step's; random lines {:.0} M/s",
        triad_rhs / 1e9,
        triad_step / 1e9,
        lines / 1e6
    );
    for r in rows {
        println!(
            "{}: RHS {:.2} ms, bound {:.2} ms ({:.0} B/agent of streams + {:.0} random lines/agent), \
             {:.2}x; fused bound {:.2} ms; step {:.2} ms (dopri5 alone {:.2} ms), bound {:.2} ms, {:.2}x",
            r.0,
            1e3 * r.2,
            1e3 * r.7,
            r.4 / n as f64,
            r.6 / n as f64,
            r.2 / r.7,
            1e3 * r.8,
            1e3 * r.3,
            1e3 * r.10,
            1e3 * r.9,
            r.3 / r.9
        );
    }
}
