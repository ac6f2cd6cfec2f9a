//! Shared fixtures for the criterion benches (`cargo bench -p satcons-benches`).

use satcons_core::graph::Graph;
use satcons_core::model::SingleIntegrator;
use satcons_core::ode::{Options, Output, StepControl};
use satcons_core::rng::Draw;
use satcons_core::saturation::Saturation;

/// Uniform draws on `[lo, hi)` shifted to mean `mean`.
pub fn state(n: usize, lo: f64, hi: f64, mean: f64, seed: u64) -> Vec<f64> {
    let mut d = Draw::new(seed);
    let mut x: Vec<f64> = (0..n).map(|_| d.uniform_in(lo, hi)).collect();
    let m = x.iter().sum::<f64>() / n as f64;
    x.iter_mut().for_each(|v| *v += mean - m);
    x
}

/// The small case of the performance issue: 50 agents on a seeded G(50, 0.09)
/// (the first connected draw from seed 42), s = 1, mean x0 = 1.3060.
pub fn small_case() -> (SingleIntegrator, Vec<f64>) {
    let g = (42u64..)
        .map(|s| Graph::erdos_renyi(50, 0.09, s).expect("valid parameters"))
        .find(Graph::is_connected)
        .expect("a connected draw exists");
    let m = SingleIntegrator::fixed(g, Saturation::symmetric(1.0).expect("valid level"))
        .expect("valid model");
    (m, state(50, -10.0, 10.0, 1.306, 2024))
}

/// A random 6-regular network of `n` saturated agents.
pub fn regular_case(n: usize) -> (SingleIntegrator, Vec<f64>) {
    let g = Graph::random_regular(n, 6, 1).expect("valid parameters");
    let m = SingleIntegrator::fixed(g, Saturation::symmetric(1.0).expect("valid level"))
        .expect("valid model");
    (m, state(n, -5.0, 5.0, 0.3, 0))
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
