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

/// Bytes per agent that one DP5 step streams outside its right-hand sides:
/// the five stage combinations `y + h sum a_s k_s` (2 to 6 vectors read, one
/// written), stage 7's `y1` and error part (6 read, 2 written) and the error
/// norm (4 read), at 8 bytes a read and 16 a write (the write-allocate read
/// included, as the triad counts it).
pub const STEP_VECTOR_BYTES: f64 = 352.0;

/// What one right-hand side streams: `n` agents, `nnz` nonzeros, and whether
/// the gathers land on random lines (which [`rhs_stream_bytes`] does not
/// count: they are counted as lines, at [`random_lines`]'s rate).
#[derive(Debug, Clone, Copy)]
pub struct StreamCount {
    /// Agents.
    pub n: usize,
    /// Nonzeros of the adjacency.
    pub nnz: usize,
    /// Gathers on random lines rather than on lines the row pass streams.
    pub random: bool,
}

/// Bytes of contiguous streams in one unit-weight right-hand side, writes
/// counted twice (the write-allocate read) as the triad counts them: `x`
/// read, the offsets, the `u32` columns and `out` written, and, unless
/// `fused` (the clamp done in the row pass, no scratch `y`), the padded `y`
/// written and read back. Where the gathers are not random (`c.random`
/// false) they hit lines of that stream and add nothing.
pub fn rhs_stream_bytes(c: StreamCount, fused: bool) -> f64 {
    let n = c.n as f64;
    let common = 8.0 * n + 8.0 * (n + 1.0) + 4.0 * c.nnz as f64 + 16.0 * n;
    if fused {
        common
    } else {
        common + 16.0 * n + 8.0 * n
    }
}

/// `a = b + 3 c`: the triad, 32 bytes an element (two reads, a write and
/// its write-allocate read).
pub fn triad_pass(a: &mut [f64], b: &[f64], c: &[f64]) {
    for ((ai, bi), ci) in a.iter_mut().zip(b).zip(c) {
        *ai = bi + 3.0 * ci;
    }
}

/// Bytes per second of [`triad_pass`] over three vectors of `n`, best of
/// `reps`.
pub fn triad(n: usize, reps: usize) -> f64 {
    let (mut a, b, c) = (vec![0.0f64; n], vec![1.0f64; n], vec![2.0f64; n]);
    let t = best_of(reps, || {
        triad_pass(&mut a, &b, &c);
        std::hint::black_box(&mut a);
    });
    32.0 * n as f64 / t
}

/// The sum of `y` at `count` (a multiple of 8) hashed indices, in eight
/// independent sums so that one thread keeps as many loads in flight as it
/// can, with no index stream beside them: each load a random cache line of
/// `y` (whose length is a power of two).
pub fn random_line_sum(y: &[f64], count: usize) -> f64 {
    assert!(y.len().is_power_of_two() && y.len() > 1);
    let shift = 64 - y.len().trailing_zeros();
    let mut s = [0.0; 8];
    for k in 0..count / 8 {
        for (l, sl) in s.iter_mut().enumerate() {
            let key = (8 * k + l) as u64;
            // Fibonacci hashing: consecutive keys land far apart.
            let j = key.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> shift;
            *sl += y[j as usize];
        }
    }
    s.iter().sum()
}

/// Random cache lines per second that one thread loads from a vector of
/// `len` values (a power of two; the size of the kernel's padded `y`), by
/// [`random_line_sum`] over `count` loads, best of `reps`.
pub fn random_lines(len: usize, count: usize, reps: usize) -> f64 {
    let y: Vec<f64> = (0..len).map(|i| 1e-6 * i as f64).collect();
    let count = count / 8 * 8;
    let t = best_of(reps, || {
        std::hint::black_box(random_line_sum(&y, count));
    });
    count as f64 / t
}

/// The shortest of `reps` timings of `f`, in seconds.
pub fn best_of(reps: usize, mut f: impl FnMut()) -> f64 {
    (0..reps)
        .map(|_| {
            let t = std::time::Instant::now();
            f();
            t.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min)
}
