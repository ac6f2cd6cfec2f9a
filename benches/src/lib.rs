//! Shared fixtures for the criterion benches (`cargo bench -p satcons-benches`).

use satcons_core::model::SingleIntegrator;
use satcons_core::ode::{Options, Output, StepControl};
use satcons_core::problems::{self, Problem};

/// The small case: the named problem `fig2b` of [`satcons_core::problems`]
/// (the paper's Section 6.1 graph ER(50, 0.08, seed 1135), s = 1, x0 uniform
/// on [-10, 10] with seed 2024 shifted to mean 1.306, t in [0, 150]), the
/// same problem `benches/compare.py` and the tests integrate.
pub fn small_case() -> Problem<SingleIntegrator> {
    problems::small_case().expect("the named problem builds")
}

/// The named problem `regular6` of [`satcons_core::problems`]: a random
/// 6-regular network of `n` saturated agents.
pub fn regular_case(n: usize) -> (SingleIntegrator, Vec<f64>) {
    let p = problems::regular(n).expect("the named problem builds");
    (p.model, p.x0)
}

/// Options for `steps` fixed steps of size `h` (tolerances too loose to reject).
pub fn fixed_steps(h: f64, end: f64) -> Options {
    Options {
        rtol: 0.5,
        atol: 1e6,
        step: StepControl {
            first_step: Some(h),
            max_step: Some(h),
            ..StepControl::default()
        },
        output: Output {
            t_eval: Some(vec![end]),
            ..Output::default()
        },
        ..Options::default()
    }
}

/// The column indices of `g` as `u32` and a power-of-two `y` above them: the
/// inputs of [`gather_floor`].
pub fn gather_inputs(g: &satcons_core::graph::Graph) -> (Vec<u32>, Vec<f64>) {
    let cols = g
        .adjacency()
        .col_indices()
        .iter()
        .map(|&j| j as u32)
        .collect();
    let y = (0..g.n().next_power_of_two())
        .map(|i| 1e-6 * i as f64)
        .collect();
    (cols, y)
}

/// `sum_k y[cols[k]]` in four independent sums on `threads` threads, with no
/// rows, no saturation and no output: the fastest any CSR kernel over these
/// columns can visit its nonzeros, the floor of the RHS's random gathers
/// (the streaming triad does not describe them).
pub fn gather_floor(cols: &[u32], y: &[f64], threads: usize) -> f64 {
    assert!(y.len().is_power_of_two());
    let mask = y.len() - 1;
    let sum = |cols: &[u32]| {
        let mut s = [0.0; 4];
        let (quads, rest) = cols.as_chunks::<4>();
        for q in quads {
            for l in 0..4 {
                s[l] += y[q[l] as usize & mask];
            }
        }
        for (l, &j) in rest.iter().enumerate() {
            s[l] += y[j as usize & mask];
        }
        (s[0] + s[1]) + (s[2] + s[3])
    };
    if threads <= 1 {
        return sum(cols);
    }
    let per = cols.len().div_ceil(threads);
    std::thread::scope(|sc| {
        let parts: Vec<_> = cols
            .chunks(per)
            .skip(1)
            .map(|c| sc.spawn(move || sum(c)))
            .collect();
        let first = sum(&cols[..per.min(cols.len())]);
        first
            + parts
                .into_iter()
                .map(|p| p.join().expect("no panic"))
                .sum::<f64>()
    })
}
