//! Solves of `E = shift I + M` by Jacobi sweeps, for a Rosenbrock
//! step short enough that the shift dominates `M` (minus the Jacobian):
//! there a few sparse products cost less than a new LU factorisation.
//!
//! The iteration's contraction in the max norm is `q = max_i sum_{j != i}
//! |M_ij| / |shift + M_ii|`; where `q < 1` (`E` strictly diagonally
//! dominant by rows) a sweep that moves the solution by `d` leaves an error
//! of at most `q d / (1 - q)`. Rows that no other row reads (column `i` of
//! `M` zero off the diagonal: a saturated agent's, whose output does not
//! move) do not feed the iteration, so the maximum runs over the others;
//! such a row's error is its own ratio times the largest of theirs, which
//! is asked to be at most one (so at most `d / (1 - q)`).
//!
//! Jacobi rather than Gauss–Seidel sweeps: the rows of a sweep do not wait
//! on each other, which pays for the few more sweeps Jacobi needs.

/// A sweep moving the solution by at most this much relative to its
/// largest entry ends the iteration; at a contraction of at most
/// [`MAX_CONTRACTION`] the error left is below `1e-13` relative (`2e-13`
/// in rows no other row reads).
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
    /// Whether another row reads row `i` (column `i` has a non-zero entry
    /// off the diagonal).
    read: Vec<bool>,
    /// `1 / (shift + diag)` for the shift of the last solve.
    inv: Vec<f64>,
    inv_shift: f64,
}

impl OffDiagonalRows {
    /// The bytes [`Self::new`] allocates for an `n x n` matrix of `nnz`
    /// entries (the diagonal included).
    pub(crate) fn bytes(n: usize, nnz: usize) -> usize {
        nnz.saturating_mul(16).saturating_add(n.saturating_mul(41))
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
        let mut read = vec![false; n];
        for c in 0..n {
            for k in col_ptr[c]..col_ptr[c + 1] {
                if k != diag[c] {
                    read[c] |= values[k] != 0.0;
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
            read,
            inv: vec![0.0; n],
            inv_shift: f64::NAN,
        }
    }

    /// Jacobi's contraction for `E = shift I + M` over the rows other rows
    /// read, and the largest ratio of the others (see the module docs;
    /// both infinite where a diagonal entry of `E` is zero or an entry is
    /// not finite).
    pub(crate) fn contraction(&self, shift: f64) -> (f64, f64) {
        let (mut read, mut unread) = (0.0f64, 0.0f64);
        for ((s, d), &r) in self.abs_sum.iter().zip(&self.diag).zip(&self.read) {
            let ratio = s / (shift + d).abs();
            if ratio.is_nan() || !(shift + d).is_finite() || shift + d == 0.0 {
                return (f64::INFINITY, f64::INFINITY);
            }
            if r {
                read = read.max(ratio);
            } else {
                unread = unread.max(ratio);
            }
        }
        (read, unread)
    }

    /// Whether [`Self::solve`] converges to its tolerance for `shift`: a
    /// contraction of at most [`MAX_CONTRACTION`], and rows no other row
    /// reads at most as far off as the rest.
    pub(crate) fn converges(&self, shift: f64) -> bool {
        let (read, unread) = self.contraction(shift);
        read <= MAX_CONTRACTION && unread <= 1.0
    }

    /// `b <- E^-1 b` by Jacobi sweeps from `b / diag(E)`, `x` and `y` work
    /// vectors of `b`'s length; the sweeps taken. Where
    /// [`Self::converges`]; `b` becomes NaN if the sweeps do not settle
    /// within what [`MAX_CONTRACTION`] needs (a non-finite `b`, or a larger
    /// contraction).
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
                // Written so that a NaN is kept (f64::max would drop it).
                let step = (v - cur[i]).abs();
                if !(step <= moved) {
                    moved = step;
                }
                if !(v.abs() <= size) {
                    size = v.abs();
                }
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
    fn rows_no_other_row_reads_are_left_out_of_the_contraction() {
        // M = [[1, -1, 0], [-1, 2, 0], [0, -1, 0]] by columns: column 2 is
        // zero, so row 2 (ratio 1 / 1.5 at shift 1.5) feeds no other row.
        let (col_ptr, row_idx) = ([0, 2, 5, 6], [0, 1, 0, 1, 2, 2]);
        let values = [1.0, -1.0, -1.0, 2.0, -1.0, 0.0];
        let rows = OffDiagonalRows::new(&col_ptr, &row_idx, &values, &[0, 3, 5]);
        let shift = 1.5;
        let (read, unread) = rows.contraction(shift);
        assert!((read - 0.4).abs() < 1e-15 && (unread - 1.0 / 1.5).abs() < 1e-15);
        assert!(unread > MAX_CONTRACTION && rows.converges(shift));
        assert!(!rows.converges(0.5), "row 0's ratio is 1 / 1.5 there");
        let mut rows = rows;
        let b = [1.0, -2.0, 0.5];
        let (mut x, mut work, mut y) = (b, [0.0; 3], [0.0; 3]);
        rows.solve(shift, &mut x, &mut work, &mut y);
        // E x = b with E = shift I + M.
        let e = [
            [shift + 1.0, -1.0, 0.0],
            [-1.0, shift + 2.0, 0.0],
            [0.0, -1.0, shift],
        ];
        for (row, bi) in e.iter().zip(b) {
            let r: f64 = row.iter().zip(&x).map(|(a, v)| a * v).sum::<f64>() - bi;
            assert!(r.abs() < 1e-13, "{x:?}");
        }
    }

    #[test]
    fn a_zero_diagonal_or_a_nan_refuses_the_sweeps_and_a_nan_is_not_converged() {
        // M = [[0, 1], [1, 0]]: at shift 0 the diagonal of E is zero.
        let rows = OffDiagonalRows::new(&[0, 2, 4], &[0, 1, 0, 1], &[0.0, 1.0, 1.0, 0.0], &[0, 3]);
        assert!(!rows.converges(0.0) && rows.converges(4.0));
        let nan = OffDiagonalRows::new(
            &[0, 2, 4],
            &[0, 1, 0, 1],
            &[0.0, f64::NAN, 1.0, 0.0],
            &[0, 3],
        );
        assert!(!nan.converges(4.0));
        let mut rows = rows;
        let (mut b, mut x, mut y) = ([1.0, f64::NAN], [0.0; 2], [0.0; 2]);
        rows.solve(4.0, &mut b, &mut x, &mut y);
        assert!(b.iter().all(|v| v.is_nan()), "{b:?}");
    }

    #[test]
    fn the_sweep_limit_reaches_the_tolerance_at_the_largest_contraction() {
        let m = max_sweeps() - 2;
        let left = |k: usize| MAX_CONTRACTION.powi(k as i32) / (1.0 - MAX_CONTRACTION);
        assert!(left(m) <= TOL && left(m - 1) > TOL, "{m}");
    }
}
