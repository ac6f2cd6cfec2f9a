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
    best_of as best, fixed_steps, random_lines, rhs_stream_bytes, triad, StreamCount,
    STEP_VECTOR_BYTES,
};
use satcons_core::model::{SingleIntegrator, Topology};
use satcons_core::ode::{solve, Method};
use satcons_core::problems;

/// One graph's measurements (seconds, bytes, lines) and bounds (seconds).
struct Row {
    name: &'static str,
    nnz: usize,
    rhs: f64,
    step: f64,
    step_bare: f64,
    stream: f64,
    fused: f64,
    lines_gathered: f64,
    rhs_bound: f64,
    rhs_bound_fused: f64,
    step_bound: f64,
}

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
    // more), so that each runs from the memory level its kernel runs from,
    // and random lines of a y the size of the kernel's padded y. Measured
    // before and after the cases, the faster kept: on a shared machine the
    // rates move, and the faster gives the lower (safer) bound.
    let rates = || {
        (
            triad(56 * n / 24, 10),
            triad(150 * n / 24, 5),
            random_lines(n.next_power_of_two(), 6 * n, 10),
        )
    };
    let before = rates();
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
        // Per step, from runs of 2 and 12 fixed steps: the difference leaves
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
            best(5, || {
                let sol =
                    solve(&c.model, (0.0, h * steps as f64), &c.x0, &opts).expect("valid run");
                assert_eq!(sol.stats.naccept, steps);
                black_box(sol);
            })
        };
        let step = (run(12, false) - run(2, false)) / 10.0;
        let step_bare = (run(12, true) - run(2, true)) / 10.0;
        let nnz = g.adjacency().nnz();
        let count = StreamCount {
            n,
            nnz,
            random: c.random,
        };
        let (stream, fused) = (
            rhs_stream_bytes(count, false),
            rhs_stream_bytes(count, true),
        );
        let lines_gathered = if c.random { nnz as f64 } else { 0.0 };
        rows.push(Row {
            name: c.name,
            nnz,
            rhs,
            step,
            step_bare,
            stream,
            fused,
            lines_gathered,
            // Set below, from the rates.
            rhs_bound: 0.0,
            rhs_bound_fused: 0.0,
            step_bound: 0.0,
        });
    }
    let after = rates();
    let (triad_rhs, triad_step, lines) = (
        before.0.max(after.0),
        before.1.max(after.1),
        before.2.max(after.2),
    );
    for r in &mut rows {
        let lines_time = r.lines_gathered / lines;
        r.rhs_bound = r.stream / triad_rhs + lines_time;
        r.rhs_bound_fused = r.fused / triad_rhs + lines_time;
        r.step_bound =
            6.0 * (r.stream / triad_step + lines_time) + STEP_VECTOR_BYTES * n as f64 / triad_step;
    }
    if json {
        let cases: Vec<String> = rows
            .iter()
            .map(|r| {
                format!(
                    "{{\"name\": \"{}\", \"nnz\": {}, \"rhs_s\": {:e}, \"step_s\": {:e}, \
                     \"step_bare_s\": {:e}, \"stream_bytes\": {:e}, \"stream_bytes_fused\": {:e}, \
                     \"random_lines\": {:e}, \"rhs_bound_s\": {:e}, \"rhs_bound_fused_s\": {:e}, \
                     \"step_bound_s\": {:e}}}",
                    r.name,
                    r.nnz,
                    r.rhs,
                    r.step,
                    r.step_bare,
                    r.stream,
                    r.fused,
                    r.lines_gathered,
                    r.rhs_bound,
                    r.rhs_bound_fused,
                    r.step_bound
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
    let ms = |s: f64| 1e3 * s;
    for r in rows {
        println!(
            "{}: RHS {:.2} ms, bound {:.2} ms ({:.0} B/agent of streams + {:.0} random lines/agent), \
             {:.2}x; fused bound {:.2} ms; step {:.2} ms (Hairer's step alone {:.2} ms), \
             bound {:.2} ms, {:.2}x",
            r.name,
            ms(r.rhs),
            ms(r.rhs_bound),
            r.stream / n as f64,
            r.lines_gathered / n as f64,
            r.rhs / r.rhs_bound,
            ms(r.rhs_bound_fused),
            ms(r.step),
            ms(r.step_bare),
            ms(r.step_bound),
            r.step / r.step_bound
        );
    }
}
