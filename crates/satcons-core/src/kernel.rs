//! The right-hand-side kernel: `out_i = sum_j a_ij y_j - d_i y_i` with
//! `y = sigma(x)`, laid out for speed.
//!
//! The kernel keeps its own copy of the adjacency with `u32` column indices
//! and, when every weight is 1, no weight array at all (4 bytes per nonzero
//! instead of 16). On one thread `y` is written first into a scratch vector
//! whose length is a power of two, so the gather `y[j & mask]` needs no bounds
//! check: three instructions per nonzero instead of seven (measured 10–20%
//! faster from 50 to 10^6 agents). On several threads the clamp is applied
//! inside the row pass instead, which spares the serial pass that writes `y`.

use std::cell::RefCell;

use crate::graph::Graph;
use crate::saturation::{Levels, Saturation};

/// Networks with at least this many agents split the right-hand side over
/// threads (measured: see benches/README.md).
pub const PARALLEL_ROWS: usize = 200_000;
/// At most this many threads for one right-hand side.
const MAX_THREADS: usize = 4;

thread_local! {
    /// This thread's padded `y` (see the module docs).
    static PADDED: RefCell<Vec<f64>> = const { RefCell::new(Vec::new()) };
}

/// The adjacency of a fixed graph, ready for the right-hand side.
#[derive(Debug, Clone, PartialEq)]
pub struct Kernel {
    offsets: Vec<usize>,
    cols: Vec<u32>,
    /// `None` when every weight is 1.
    weights: Option<Vec<f64>>,
    degrees: Vec<f64>,
}

impl Kernel {
    /// Lays out `g` (which must have fewer than 2^32 agents).
    pub fn new(g: &Graph) -> Self {
        let a = g.adjacency();
        let unit = a.values().iter().all(|&w| w == 1.0);
        Kernel {
            offsets: a.row_offsets().to_vec(),
            cols: a.col_indices().iter().map(|&j| j as u32).collect(),
            weights: (!unit).then(|| a.values().to_vec()),
            degrees: g.degrees().to_vec(),
        }
    }

    /// Rows `row0..row0 + out.len()`: `sum_j a_ij f(j) - d_i f(i)`, with `f`
    /// evaluated on the fly.
    #[inline(always)]
    fn rows<const WEIGHTED: bool>(&self, row0: usize, out: &mut [f64], f: &impl Fn(usize) -> f64) {
        let w = self.weights.as_deref().unwrap_or(&[]);
        for (r, o) in out.iter_mut().enumerate() {
            let i = row0 + r;
            let (a, b) = (self.offsets[i], self.offsets[i + 1]);
            let mut acc = 0.0;
            if WEIGHTED {
                for (k, &j) in self.cols[a..b].iter().enumerate() {
                    acc += w[a + k] * f(j as usize);
                }
            } else {
                for &j in &self.cols[a..b] {
                    acc += f(j as usize);
                }
            }
            *o = acc - self.degrees[i] * f(i);
        }
    }

    /// Splits the rows over `threads` scoped threads (no pool outlives the
    /// call, so forking stays safe). Each row is computed exactly as in one
    /// thread: the result is bitwise the same.
    fn dispatch(&self, out: &mut [f64], threads: usize, f: impl Fn(usize) -> f64 + Sync) {
        let run = |row0: usize, chunk: &mut [f64]| {
            if self.weights.is_some() {
                self.rows::<true>(row0, chunk, &f)
            } else {
                self.rows::<false>(row0, chunk, &f)
            }
        };
        if threads <= 1 {
            return run(0, out);
        }
        let per = out.len().div_ceil(threads);
        std::thread::scope(|s| {
            for (k, chunk) in out.chunks_mut(per).enumerate() {
                let run = &run;
                s.spawn(move || run(k * per, chunk));
            }
        });
    }

    /// Threads worth using for a right-hand side over `n` rows.
    fn threads_for(&self) -> usize {
        if self.degrees.len() < PARALLEL_ROWS {
            1
        } else {
            std::thread::available_parallelism().map_or(1, |n| n.get().min(MAX_THREADS))
        }
    }

    /// `out = -L z`.
    pub fn apply(&self, z: &[f64], out: &mut [f64]) {
        self.apply_filled(out, |y| y.copy_from_slice(z));
    }

    /// `out = -L y` where `fill` writes `y` (one value per agent) into this
    /// thread's padded scratch; for right-hand sides that build `y` first.
    pub fn apply_filled(&self, out: &mut [f64], fill: impl FnOnce(&mut [f64])) {
        self.filled(out, self.threads_for(), fill);
    }

    fn filled(&self, out: &mut [f64], threads: usize, fill: impl FnOnce(&mut [f64])) {
        let n = self.degrees.len();
        let cap = n.next_power_of_two();
        PADDED.with(|cell| {
            let mut buf = cell.borrow_mut();
            if buf.len() != cap {
                buf.clear();
                buf.resize(cap, 0.0);
            }
            fill(&mut buf[..n]);
            // Every column index is below n <= cap, so the mask never changes it.
            let (y, mask) = (&buf[..cap], cap - 1);
            self.dispatch(out, threads, |j| y[j & mask]);
        })
    }

    /// `out = -L sigma(x)`.
    pub fn apply_saturated(&self, sat: &Saturation, x: &[f64], out: &mut [f64]) {
        self.apply_saturated_with(sat, x, out, self.threads_for())
    }

    /// [`Kernel::apply_saturated`] on a given number of threads.
    pub fn apply_saturated_with(
        &self,
        sat: &Saturation,
        x: &[f64],
        out: &mut [f64],
        threads: usize,
    ) {
        if threads > 1 {
            // The clamp inside the row pass, on every thread.
            match sat {
                Saturation::Identity => return self.dispatch(out, threads, |j| x[j]),
                Saturation::Symmetric {
                    levels: Levels::Uniform(s),
                } => {
                    let s = *s;
                    return self.dispatch(out, threads, |j| x[j].clamp(-s, s));
                }
                Saturation::Symmetric {
                    levels: Levels::PerAgent(s),
                } => return self.dispatch(out, threads, |j| x[j].clamp(-s[j], s[j])),
                Saturation::Asymmetric { lo, hi } => {
                    return self.dispatch(out, threads, |j| x[j].clamp(lo.get(j), hi.get(j)))
                }
                Saturation::Smooth { .. } => {}
            }
        }
        self.filled(out, threads, |y| sat.apply(x, y));
    }
}
