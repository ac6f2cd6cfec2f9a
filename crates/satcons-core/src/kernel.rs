//! The right-hand-side kernel: `out_i = sum_j a_ij y_j - d_i y_i` with
//! `y = sigma(x)`, laid out for speed.
//!
//! The kernel keeps its own copy of the adjacency with `u32` column indices
//! and, when every weight is 1, no weight array at all (4 bytes per nonzero
//! instead of 16). `y` is written first into a scratch vector whose length is
//! a power of two, so the gather `y[j & mask]` needs no bounds check: three
//! instructions per nonzero instead of seven with the clamp and the check
//! done per nonzero, at every size from 50 to 10^6 agents. Large networks
//! split both passes, `y` and the rows, over scoped threads.

use std::cell::RefCell;

use crate::error::{Error, Result};
use crate::graph::Graph;
use crate::limits;
use crate::saturation::Saturation;

/// Networks with at least this many agents split the right-hand side over
/// threads; below it, starting threads costs more than the second core saves
/// (the `rhs/threads_k/N` group of `cargo bench -p satcons-benches` compares
/// both).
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
    /// Lays out `g` (which must have fewer than 2^32 agents; models check).
    /// Not checked against the memory budget: see [`Kernel::try_new`].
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

    /// The bytes a kernel for `g` takes, with the padded `y` that its
    /// right-hand side allocates on first use.
    pub fn bytes_for(g: &Graph) -> usize {
        let n = g.n();
        let nnz = g.adjacency().nnz();
        let unit = g.adjacency().values().iter().all(|&w| w == 1.0);
        [
            limits::bytes::<usize>(n.saturating_add(1)),
            limits::bytes::<u32>(nnz),
            if unit { 0 } else { limits::bytes::<f64>(nnz) },
            limits::bytes::<f64>(n),
            limits::bytes::<f64>(n.checked_next_power_of_two().unwrap_or(usize::MAX)),
        ]
        .into_iter()
        .fold(0, usize::saturating_add)
    }

    /// [`Kernel::new`], after checking the copy (and the padded `y`) against
    /// the memory budget and the agent count against the `u32` columns.
    ///
    /// # Errors
    /// [`crate::ode::Error::MemoryBudget`] naming the graph's size; [`Error::TooLarge`]
    /// for 2^32 agents or more.
    pub fn try_new(g: &Graph) -> Result<Self> {
        if g.n() > u32::MAX as usize {
            return Err(Error::TooLarge {
                what: "a right-hand-side kernel",
                n: g.n(),
                limit: u32::MAX as usize,
            });
        }
        limits::check("graph (right-hand-side layout)", Self::bytes_for(g))?;
        Ok(Self::new(g))
    }

    /// Rows `row0..row0 + out.len()`: `sum_j a_ij y[j] - d_i y[i]`, where
    /// `y` has a power-of-two length above every column index.
    ///
    /// Written so that the compiler can prove every index in bounds: the
    /// row ranges come from `windows(2)` and the gather is `y[j & mask]`
    /// with `mask = y.len() - 1`, which is below `y.len()` whatever `j` is.
    #[inline(always)]
    fn rows<const WEIGHTED: bool, const DIFF: bool>(
        &self,
        row0: usize,
        out: &mut [f64],
        y: &[f64],
    ) {
        assert!(y.len().is_power_of_two() && y.len() >= self.degrees.len());
        let mask = y.len() - 1;
        let w = self.weights.as_deref().unwrap_or(&[]);
        let ranges = self.offsets[row0..=row0 + out.len()].windows(2);
        for ((r, o), ab) in out.iter_mut().enumerate().zip(ranges) {
            let (a, b) = (ab[0], ab[1]);
            let i = row0 + r;
            let mut acc = 0.0;
            let yi = y[i & mask];
            if DIFF {
                for (k, &j) in self.cols[a..b].iter().enumerate() {
                    let wk = if WEIGHTED { w[a + k] } else { 1.0 };
                    acc += wk * (y[j as usize & mask] - yi);
                }
                *o = acc;
                continue;
            }
            // Two nonzeros a loop trip, still added one at a time in column
            // order (the same bits as one a trip): on a random graph, where
            // each gather misses the cache, fewer instructions a nonzero let
            // the core hold more rows' gathers in flight (`rhs_one_core` in
            // benches/benches/one_core.rs measures it).
            let degree = if WEIGHTED {
                let (wp, wr) = w[a..b].as_chunks::<2>();
                let (cp, cr) = self.cols[a..b].as_chunks::<2>();
                for (&[w0, w1], &[j0, j1]) in wp.iter().zip(cp) {
                    acc += w0 * y[j0 as usize & mask];
                    acc += w1 * y[j1 as usize & mask];
                }
                for (&wk, &j) in wr.iter().zip(cr) {
                    acc += wk * y[j as usize & mask];
                }
                self.degrees[i]
            } else {
                let (pairs, rest) = self.cols[a..b].as_chunks::<2>();
                for &[j0, j1] in pairs {
                    acc += y[j0 as usize & mask];
                    acc += y[j1 as usize & mask];
                }
                for &j in rest {
                    acc += y[j as usize & mask];
                }
                // With unit weights the degree is the row's length, exactly:
                // one stream less to read. (Through i64: one instruction
                // on x86-64, where usize to f64 takes six.)
                (b - a) as i64 as f64
            };
            *o = acc - degree * yi;
        }
    }

    /// Threads worth using for a right-hand side of this size.
    fn threads(&self) -> usize {
        if self.degrees.len() < PARALLEL_ROWS {
            1
        } else {
            std::thread::available_parallelism().map_or(1, |n| n.get().min(MAX_THREADS))
        }
    }

    /// `out = -L sigma(x)`; `x` and `out` have one entry per agent (other
    /// lengths give NaN in `out`).
    pub fn apply_saturated(&self, sat: &Saturation, x: &[f64], out: &mut [f64]) {
        self.apply_saturated_with(sat, x, out, self.threads());
    }

    /// [`Kernel::apply_saturated`] on a given number of threads.
    pub fn apply_saturated_with(
        &self,
        sat: &Saturation,
        x: &[f64],
        out: &mut [f64],
        threads: usize,
    ) {
        if x.len() != self.degrees.len() {
            // Not a state of this network: no answer, rather than a panic.
            out.fill(f64::NAN);
            return;
        }
        self.filled(out, threads, |first, y| {
            let xs = x.get(first..first + y.len()).unwrap_or_default();
            sat.apply_from(first, xs, y)
        });
    }

    /// `out = -L y` where `fill(first, chunk)` writes the values of `y` for
    /// the agents `first..first + chunk.len()` (for right-hand sides that
    /// build `y` from the state, such as `x + sigma(v)`).
    pub fn apply_filled(&self, out: &mut [f64], fill: impl Fn(usize, &mut [f64]) + Sync) {
        self.filled(out, self.threads(), fill);
    }

    /// `out` must have one entry per agent; any other length gets NaN (the
    /// integrator's right-hand sides always pass the system's dimension).
    fn filled(&self, out: &mut [f64], threads: usize, fill: impl Fn(usize, &mut [f64]) + Sync) {
        self.filled_as(out, threads, false, fill);
    }

    /// `out = -L z` as `sum_j a_ij (z_j - z_i)`: slower by a subtraction
    /// per nonzero than the right-hand side's `sum_j a_ij z_j - d_i z_i`,
    /// but its round-off is relative to the differences, not to the
    /// values, so that near consensus (`z_i` all close to `c`) the products
    /// and their powers are not swamped by `u |c|` noise.
    pub fn apply_differences(&self, z: &[f64], out: &mut [f64]) {
        if z.len() != self.degrees.len() {
            out.fill(f64::NAN);
            return;
        }
        self.filled_as(out, self.threads(), true, |first, y| {
            y.copy_from_slice(&z[first..first + y.len()]);
        });
    }

    /// [`Self::filled`], in difference form when `diff`.
    fn filled_as(
        &self,
        out: &mut [f64],
        threads: usize,
        diff: bool,
        fill: impl Fn(usize, &mut [f64]) + Sync,
    ) {
        let n = self.degrees.len();
        if out.len() != n {
            out.fill(f64::NAN);
            return;
        }
        let cap = n.next_power_of_two();
        PADDED.with(|cell| {
            let mut buf = cell.borrow_mut();
            if buf.len() != cap {
                buf.clear();
                buf.resize(cap, 0.0);
            }
            split(&mut buf[..n], threads, &fill);
            let y = &buf[..];
            let rows = |row0: usize, chunk: &mut [f64]| match (self.weights.is_some(), diff) {
                (true, false) => self.rows::<true, false>(row0, chunk, y),
                (false, false) => self.rows::<false, false>(row0, chunk, y),
                (true, true) => self.rows::<true, true>(row0, chunk, y),
                (false, true) => self.rows::<false, true>(row0, chunk, y),
            };
            split(out, threads, &rows);
        })
    }
}

/// Runs `f(first, chunk)` over `threads` contiguous chunks of `v` on scoped
/// threads (no pool outlives the call, so forking stays safe); each element
/// is computed as on one thread, so the result is bitwise the same.
fn split(v: &mut [f64], threads: usize, f: &(impl Fn(usize, &mut [f64]) + Sync)) {
    if threads <= 1 {
        return f(0, v);
    }
    let per = v.len().div_ceil(threads);
    std::thread::scope(|s| {
        let mut chunks = v.chunks_mut(per).enumerate();
        let mine = chunks.next();
        for (k, chunk) in chunks {
            s.spawn(move || f(k * per, chunk));
        }
        // The calling thread takes the first chunk itself.
        if let Some((_, chunk)) = mine {
            f(0, chunk);
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::DoubleIntegrator;
    use crate::ode::OdeSystem;
    use crate::rng::Draw;
    use crate::saturation::Levels;

    /// `-L sigma(x)` from the dense Laplacian, independently of the kernel.
    fn dense_reference(g: &Graph, sat: &Saturation, x: &[f64]) -> Vec<f64> {
        let l = g.laplacian_dense().expect("small graph");
        let y: Vec<f64> = x
            .iter()
            .enumerate()
            .map(|(i, &v)| sat.value(i, v))
            .collect();
        (0..g.n())
            .map(|i| -(0..g.n()).map(|j| l[(i, j)] * y[j]).sum::<f64>())
            .collect()
    }

    #[test]
    fn every_thread_count_gives_the_same_bits_and_the_dense_result() {
        let mut d = Draw::new(3);
        let n = 37;
        let mut seen = std::collections::HashSet::new();
        let edges: Vec<_> = (0..90)
            .map(|_| (d.below(n), d.below(n), d.uniform_in(0.5, 2.0)))
            .filter(|&(i, j, _)| i != j && seen.insert((i.min(j), i.max(j))))
            .collect();
        for directed in [false, true] {
            let g = Graph::from_edges(n, &edges, directed).expect("valid edges");
            let k = Kernel::new(&g);
            let levels: Vec<f64> = (0..n).map(|_| d.uniform_in(0.5, 3.0)).collect();
            let sats = [
                Saturation::symmetric(1.0).expect("valid"),
                Saturation::heterogeneous(levels.clone()).expect("valid"),
                Saturation::smooth(Levels::PerAgent(levels)).expect("valid"),
                Saturation::Identity,
            ];
            let x: Vec<f64> = (0..n).map(|_| d.uniform_in(-4.0, 4.0)).collect();
            for sat in &sats {
                let mut one = vec![0.0; n];
                k.apply_saturated_with(sat, &x, &mut one, 1);
                let want = dense_reference(&g, sat, &x);
                for (a, b) in one.iter().zip(&want) {
                    assert!((a - b).abs() < 1e-12, "{sat:?}: {a} vs {b}");
                }
                for threads in 2..=4 {
                    let mut many = vec![0.0; n];
                    k.apply_saturated_with(sat, &x, &mut many, threads);
                    assert_eq!(many, one, "{threads} threads, {sat:?}");
                }
            }
        }
    }

    #[test]
    fn each_row_is_summed_one_term_at_a_time_in_column_order() {
        // Rows of every length from 0 to 9, so that the loop's pairs and its
        // odd last term both occur; the result must be the plain left-to-right
        // sum's, bit for bit, with and without weights.
        let mut d = Draw::new(5);
        let n = 60;
        let mut edges = Vec::new();
        for i in 0..n {
            for _ in 0..i % 10 {
                let j = d.below(n);
                if j != i && !edges.iter().any(|&(a, b, _)| (a, b) == (i, j)) {
                    edges.push((i, j, d.uniform_in(0.5, 2.0)));
                }
            }
        }
        let sat = Saturation::symmetric(1.0).expect("valid");
        let x: Vec<f64> = (0..n).map(|_| d.uniform_in(-3.0, 3.0)).collect();
        for unit in [true, false] {
            let e: Vec<_> = edges
                .iter()
                .map(|&(i, j, w)| (i, j, if unit { 1.0 } else { w }))
                .collect();
            let g = Graph::from_edges(n, &e, true).expect("valid edges");
            let mut out = vec![0.0; n];
            Kernel::new(&g).apply_saturated_with(&sat, &x, &mut out, 1);
            let a = g.adjacency();
            let y = |j: usize| sat.value(j, x[j]);
            for i in 0..n {
                let (lo, hi) = (a.row_offsets()[i], a.row_offsets()[i + 1]);
                let mut acc = 0.0;
                for k in lo..hi {
                    acc += a.values()[k] * y(a.col_indices()[k]);
                }
                let want = acc - g.degrees()[i] * y(i);
                assert_eq!(out[i].to_bits(), want.to_bits(), "row {i}, unit {unit}");
            }
        }
    }

    #[test]
    fn wrong_lengths_give_nan_not_a_panic() {
        let k = Kernel::new(&Graph::path(4).expect("valid"));
        let sat = Saturation::symmetric(1.0).expect("valid");
        for (nx, nout) in [(3, 4), (5, 4), (4, 3), (4, 6), (0, 0)] {
            let mut out = vec![0.0; nout];
            k.apply_saturated(&sat, &vec![1.0; nx], &mut out);
            assert!(out.iter().all(|v| v.is_nan()), "{nx}, {nout}: {out:?}");
        }
        let mut out = vec![0.0; 2];
        k.apply_filled(&mut out, |_, y| y.fill(1.0));
        assert!(out.iter().all(|v| v.is_nan()));
        let mut out = vec![1.0; 4];
        k.apply_saturated(&sat, &[0.0, 1.0, 2.0, 3.0], &mut out);
        assert_eq!(out, [1.0, -1.0, 0.0, 0.0]);
    }

    #[test]
    fn the_layout_is_sized_before_it_is_made() {
        let g = Graph::ring(1000, 2).expect("valid");
        // 1001 offsets, 4000 u32 columns, 1000 degrees, 1024 padded values.
        assert_eq!(
            Kernel::bytes_for(&g),
            1001 * 8 + 4000 * 4 + 1000 * 8 + 1024 * 8
        );
        assert_eq!(Kernel::try_new(&g).expect("fits"), Kernel::new(&g));
    }

    #[test]
    fn a_large_double_integrator_ring_splits_its_fill_correctly() {
        // Large enough for several threads, where z = x + sigma(v) is built in chunks.
        let n = PARALLEL_ROWS + 7;
        let sat = Saturation::symmetric(0.5).expect("valid");
        let m = DoubleIntegrator::new(Graph::ring(n, 1).expect("valid"), sat.clone())
            .expect("valid model");
        let mut d = Draw::new(9);
        let x: Vec<f64> = (0..2 * n).map(|_| d.uniform_in(-2.0, 2.0)).collect();
        let mut dx = vec![0.0; 2 * n];
        m.rhs(0.0, &x, &mut dx);
        let z = |i: usize| x[i] + sat.value(i, x[n + i]);
        for i in 0..n {
            let (prev, next) = ((i + n - 1) % n, (i + 1) % n);
            assert_eq!(dx[i], x[n + i]);
            let want = z(prev) + z(next) - 2.0 * z(i);
            assert!((dx[n + i] - want).abs() < 1e-12, "agent {i}");
        }
    }
}
