//! Solves of `E = shift I + M` by Jacobi sweeps, for a Rosenbrock
//! step short enough that the shift dominates `M` (minus the Jacobian):
//! there a few sparse products cost less than a new LU factorisation.
//!
//! The iteration's contraction in the max norm is `q = max_i sum_{j != i}
//! |M_ij| / |shift + M_ii|`; where `q < 1` (`E` strictly diagonally
//! dominant by rows) a sweep that moves the solution by `d` leaves an error
//! of at most `q d / (1 - q)`. Jacobi rather than Gauss–Seidel sweeps: the
//! rows of a sweep do not wait on each other, which made a sweep of a
//! 40x40 grid's matrix about 1.7 times as fast, for 7% more sweeps.

/// A sweep moving the solution by at most this much relative to its
/// largest entry ends the iteration; at a contraction of at most
/// [`MAX_CONTRACTION`] the error left is below `1e-13` relative.
const TOL: f64 = 1e-13;

/// The largest contraction for which the sweeps are used.
pub(crate) const MAX_CONTRACTION: f64 = 0.5;

/// The sweeps that [`MAX_CONTRACTION`] needs to reach [`TOL`] from any
/// start, and a margin: a solve never takes more.
fn max_sweeps() -> usize {
    ((TOL * (1.0 - MAX_CONTRACTION)).ln() / MAX_CONTRACTION.ln()).ceil() as usize + 2
}

/// The off-diagonal part of `M` by rows, its diagonal, and each row's sum
/// of absolute off-diagonal entries.
pub(crate) struct OffDiagonalRows {
    ptr: Vec<usize>,
    col: Vec<usize>,
    val: Vec<f64>,
    diag: Vec<f64>,
    abs_sum: Vec<f64>,
    /// `1 / (shift + diag)` for the shift of the last solve.
    inv: Vec<f64>,
    inv_shift: f64,
}

impl OffDiagonalRows {
    /// The bytes [`Self::new`] allocates for an `n x n` matrix of `nnz`
    /// entries (the diagonal included).
    pub(crate) fn bytes(n: usize, nnz: usize) -> usize {
        nnz.saturating_mul(16).saturating_add(n.saturating_mul(40))
    }

    /// From `M` in compressed columns, `diag[c]` the position of column
    /// `c`'s diagonal entry (every column has one).
    pub(crate) fn new(
        col_ptr: &[usize],
        row_idx: &[usize],
        values: &[f64],
        diag: &[usize],
    ) -> Self {
        let n = col_ptr.len() - 1;
        let mut ptr = vec![0usize; n + 1];
        for c in 0..n {
            for k in col_ptr[c]..col_ptr[c + 1] {
                if k != diag[c] {
                    ptr[row_idx[k] + 1] += 1;
                }
            }
        }
        for i in 0..n {
            ptr[i + 1] += ptr[i];
        }
        let off = ptr[n];
        let (mut col, mut val) = (vec![0usize; off], vec![0.0; off]);
        let mut next = ptr.clone();
        let mut abs_sum = vec![0.0; n];
        for c in 0..n {
            for k in col_ptr[c]..col_ptr[c + 1] {
                if k != diag[c] {
                    let r = row_idx[k];
                    col[next[r]] = c;
                    val[next[r]] = values[k];
                    next[r] += 1;
                    abs_sum[r] += values[k].abs();
                }
            }
        }
        let diag = (0..n).map(|c| values[diag[c]]).collect();
        OffDiagonalRows {
            ptr,
            col,
            val,
            diag,
            abs_sum,
            inv: vec![0.0; n],
            inv_shift: f64::NAN,
        }
    }

    /// Jacobi's contraction `q` for `E = shift I + M` (infinite where a
    /// diagonal entry of `E` is zero).
    pub(crate) fn contraction(&self, shift: f64) -> f64 {
        self.abs_sum
            .iter()
            .zip(&self.diag)
            .map(|(s, d)| s / (shift + d).abs())
            .fold(0.0, f64::max)
    }

    /// `b <- E^-1 b` by Jacobi sweeps from `b / diag(E)`, `x` and `y` work
    /// vectors of `b`'s length; the sweeps taken. For a
    /// [`Self::contraction`] of at most [`MAX_CONTRACTION`]; `b` becomes NaN
    /// if the sweeps do not settle within what that contraction needs (a
    /// non-finite `b`, or a larger contraction).
    pub(crate) fn solve(
        &mut self,
        shift: f64,
        b: &mut [f64],
        x: &mut [f64],
        y: &mut [f64],
    ) -> usize {
        if self.inv_shift != shift {
            for (v, d) in self.inv.iter_mut().zip(&self.diag) {
                *v = 1.0 / (shift + d);
            }
            self.inv_shift = shift;
        }
        for ((xi, v), bi) in x.iter_mut().zip(&self.inv).zip(b.iter()) {
            *xi = bi * v;
        }
        let (mut cur, mut next) = (x, y);
        let limit = max_sweeps();
        for sweep in 1..=limit {
            let (mut moved, mut size) = (0.0f64, 0.0f64);
            for (i, out) in next.iter_mut().enumerate() {
                let (a, e) = (self.ptr[i], self.ptr[i + 1]);
                let s: f64 = self.col[a..e]
                    .iter()
                    .zip(&self.val[a..e])
                    .map(|(&j, &m)| m * cur[j])
                    .sum();
                let v = (b[i] - s) * self.inv[i];
                moved = moved.max((v - cur[i]).abs());
                size = size.max(v.abs());
                *out = v;
            }
            std::mem::swap(&mut cur, &mut next);
            if !(moved.is_finite() && size.is_finite()) {
                break;
            }
            if moved <= TOL * size {
                b.copy_from_slice(cur);
                return sweep;
            }
        }
        b.fill(f64::NAN);
        limit
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sweep_limit_reaches_the_tolerance_at_the_largest_contraction() {
        let m = max_sweeps() - 2;
        let left = |k: usize| MAX_CONTRACTION.powi(k as i32) / (1.0 - MAX_CONTRACTION);
        assert!(left(m) <= TOL && left(m - 1) > TOL, "{m}");
    }
}
