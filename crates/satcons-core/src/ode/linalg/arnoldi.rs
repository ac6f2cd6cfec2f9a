//! `exp(h M) y` for a sparse `M` whose off-diagonal entries are
//! nonnegative and whose rows sum to zero (minus the Laplacian of a
//! directed graph), by shift-and-invert Arnoldi with an a posteriori
//! error bound.
//!
//! Such an `exp(t M)` is a stochastic matrix (nonnegative, rows summing to
//! 1), so it does not expand the max norm. With `S = (I - gamma M)^{-1}`
//! (one sparse LU solve per vector), Arnoldi from `r` gives `S V_m = V_m
//! H_m + w e_m^T` and the approximation `u(s) = |r| V_m exp(s B) e_1`,
//! `B = (I - H_m^{-1}) / gamma`. Its residual is exactly
//! `rho(s) = M u - u' = (|r| / gamma) (I - gamma M) w psi(s)` with the
//! scalar `psi(s) = e_m^T H_m^{-1} exp(s B) e_1`, and since the error `e`
//! solves `e' = M e + rho`, `e(0) = 0`,
//!
//! ```text
//! ||e(h)||_inf <= int_0^h ||rho(s)||_inf ds
//!              = |r| ||(I - gamma M) w||_inf int_0^tau |psi| d sigma,
//! ```
//!
//! (`sigma = s / gamma`, `tau = h / gamma`), whatever the spectrum of `M`
//! or the conditioning of its eigenvectors. The last integral is bounded
//! by Cauchy–Schwarz on the pieces `[0, a_0], [a_0, 2 a_0], ..., [tau / 2,
//! tau]`, each piece's `int psi^2` being a quadratic form in the
//! observability Gramian of `(C, H_m^{-T} e_m)`, `C = I - H_m^{-1}`, which
//! doubles from piece to piece (Van Loan's block exponential gives the
//! first). `docs/linear-tail.md` has the argument.
//!
//! The state is split as `y = c 1 + r` (`M 1 = 0`, so `c 1` stays), with
//! `c = p . y` for the left null vector `p` (`p^T M = 0`, `p . 1 = 1`):
//! then `r`, and every Krylov vector, has `p . v = 0`, which
//! the basis is kept to, and `p . x` is kept to round-off.

use nalgebra::{DMatrix, DVector};
use nalgebra_sparse::CscMatrix;

use super::shift_invert::Outcome;
use super::sparse_lu::{Factored, LuFailure};
use super::{axpy, dot, norm, shift_is_stale, TAU};
use crate::ode::error::{Error, Result};
use crate::ode::interrupt::Poll;
use crate::ode::limits;

/// The largest Krylov dimension; a step that needs more is not taken.
pub const MAX_DIM: usize = 64;
/// The dimensions at which the bound is evaluated.
const CHECK_AT: [usize; 13] = [4, 8, 12, 16, 20, 24, 28, 32, 40, 48, 56, 60, 64];
/// LU factors with more entries than this many times `M`'s are not made.
const FILL_RATIO: usize = 20;
/// The size of the next vector, relative to the solve's, at which the
/// Krylov space is taken as invariant.
const BREAKDOWN: f64 = 1e-12;
/// `u` times this is the round-off of one solve relative to its size, per
/// unit of `1 + gamma |M|` (the condition of `I - gamma M` in the max norm).
const ROUND_OFF: f64 = 64.0 * f64::EPSILON;
/// The most pieces the bound's integral is split into.
const MAX_PIECES: i32 = 60;

/// The propagator of one `M`, with its LU factors and Krylov workspace.
pub struct ShiftInvertArnoldi {
    n: usize,
    m: CscMatrix<f64>,
    lu: Factored,
    /// The `gamma` of the current factors, 0 before the first.
    gamma: f64,
    /// The left null vector scaled to `p . 1 = 1`.
    left: Vec<f64>,
    /// `MAX_DIM + 1` basis vectors, one after another.
    basis: Vec<f64>,
    /// `(I - gamma M) w` for the bound.
    scratch: Vec<f64>,
    /// `||M||_inf`.
    norm_inf: f64,
    /// Numeric factorisations made.
    pub factorisations: usize,
}

impl ShiftInvertArnoldi {
    /// The propagator of `m` (square, off-diagonal entries nonnegative, rows
    /// summing to zero: this is not checked, the caller's system proves
    /// it), with its left null vector `p` (any scaling). `None` when `p` is
    /// not finite with a nonzero sum, the LU factors would fill in too much
    /// or faer refuses the pattern.
    ///
    /// `p` is required: the kernel direction `1` is split off with it.
    /// Without it, the LU factors' backward error (of the order of `u
    /// gamma |M|`) moves the eigenvalue 1 of `S`, and the consensus value
    /// with it, by an amount that grows with the step and that no bound
    /// here accounts for.
    ///
    /// # Errors
    /// The memory budget, for the basis or the factors.
    pub fn new(m: &CscMatrix<f64>, left: &[f64]) -> Result<Option<Self>> {
        let n = m.nrows();
        if m.ncols() != n || n == 0 {
            return Ok(None);
        }
        limits::check(
            "the linear tail's Krylov basis",
            limits::bytes::<f64>(n).saturating_mul(MAX_DIM + 2),
        )?;
        let mut lu = Factored::new(n, limits::budget());
        let entries = lu
            .set_jacobian(m)
            .and_then(|_| lu.factor_entries_polled())
            .map_err(|e| match e {
                LuFailure::Memory(e) => Some(e),
                LuFailure::Interrupted => Some(Error::Interrupted {
                    what: "the directed linear tail's factorisation",
                }),
                LuFailure::Faer(_) => None,
            });
        let entries = match entries {
            Ok(k) => k,
            Err(Some(e)) => return Err(e),
            Err(None) => return Ok(None),
        };
        if entries > FILL_RATIO.saturating_mul(lu.matrix_entries()) {
            return Ok(None);
        }
        let sum: f64 = left.iter().sum();
        if left.len() != n || sum == 0.0 || !sum.is_finite() || left.iter().any(|v| !v.is_finite())
        {
            return Ok(None);
        }
        let left = left.iter().map(|v| v / sum).collect();
        let mut rows = vec![0.0; n];
        for (r, v) in m.row_indices().iter().zip(m.values()) {
            rows[*r] += v.abs();
        }
        let norm_inf = rows.into_iter().fold(0.0, f64::max);
        Ok(Some(Self {
            n,
            m: m.clone(),
            lu,
            gamma: 0.0,
            left,
            norm_inf,
            basis: limits::vec_of("the linear tail's Krylov basis", n * (MAX_DIM + 1), 0.0)?,
            scratch: limits::vec_of("the linear tail's Krylov basis", n, 0.0)?,
            factorisations: 0,
        }))
    }

    /// The entries of `M`.
    pub fn matrix_len(&self) -> usize {
        self.m.nnz()
    }

    /// The entries of the LU factors (estimated): a solve costs about two
    /// flops per entry.
    pub fn factor_len(&mut self) -> usize {
        self.lu.factor_entries().unwrap_or(usize::MAX)
    }

    /// The first basis vector: `y` less its invariant part `c = p . y`
    /// (which `y1` starts from), projected and normalised; `(c, beta)`
    /// with `beta` its length before (0: `y` is at rest).
    fn start_basis(&mut self, y: &[f64], y1: &mut [f64]) -> (f64, f64) {
        let c = dot(&self.left, y);
        y1.fill(c);
        let r = &mut self.basis[..self.n];
        r.iter_mut().zip(y).for_each(|(ri, yi)| *ri = yi - c);
        project_left(&self.left, r);
        let beta = norm(r);
        if beta != 0.0 {
            r.iter_mut().for_each(|v| *v /= beta);
        }
        (c, beta)
    }

    /// `y1 ~ exp(h M) y` with the error bound at most `tol` in the max norm.
    pub fn propagate(
        &mut self,
        h: f64,
        y: &[f64],
        y1: &mut [f64],
        tol: f64,
        poll: &mut Poll,
    ) -> Outcome {
        let n = self.n;
        if shift_is_stale(self.gamma, h) {
            match self.refactor(h / TAU) {
                Ok(true) => {}
                Ok(false) => return Outcome::NotDefinite,
                Err(LuFailure::Interrupted) => return Outcome::Interrupted,
                Err(_) => return Outcome::NotDefinite,
            }
        }
        let (gamma, tau) = (self.gamma, h / self.gamma);
        let (c, beta) = self.start_basis(y, y1);
        if beta == 0.0 {
            return Outcome::Done(0);
        }
        let mut hess = DMatrix::<f64>::zeros(MAX_DIM + 1, MAX_DIM);
        for j in 0..MAX_DIM {
            if poll.stop() {
                return Outcome::Interrupted;
            }
            let (done, rest) = self.basis.split_at_mut((j + 1) * n);
            let w = &mut rest[..n];
            w.copy_from_slice(&done[j * n..]);
            self.lu.solve(w);
            w.iter_mut().for_each(|v| *v /= gamma);
            let solved = norm(w);
            orthogonalise(done, &self.left, w, &mut hess, j);
            let eta = norm(w);
            hess[(j + 1, j)] = eta;
            let m = j + 1;
            // The space p . v = 0 has n - 1 dimensions: a basis that fills
            // it, or an invariant subspace, makes the next vector round-off.
            let exhausted = eta <= BREAKDOWN * solved || m + 1 >= n;
            // ... and whether that next vector is no more than the solve's
            // own round-off, `u (1 + gamma |M|)` of its size.
            let round_off = ROUND_OFF * (1.0 + gamma * self.norm_inf) * solved;
            let invariant = eta <= round_off || m + 1 >= n;
            if CHECK_AT.contains(&m) || exhausted {
                // A singular H at this dimension may not be at the next.
                let small = small_problem(&hess.view((0, 0), (m, m)), tau);
                if let Some((u, integral)) = small {
                    let size = shifted_size(&self.m, gamma, w, &mut self.scratch);
                    // A basis that fills the space, or a next vector that is
                    // the solves' round-off, spans an invariant subspace to
                    // working precision: the residual is then that
                    // round-off (which the bound leaves out, see the
                    // module docs), and `(I - gamma M) w` would only
                    // amplify it.
                    let bound = if invariant {
                        0.0
                    } else {
                        beta * size * integral
                    };
                    if bound <= tol {
                        for (k, v) in done.chunks_exact(n).enumerate() {
                            axpy(beta * u[k], v, y1);
                        }
                        return match settle(&self.left, c, y, y1, tol) {
                            true => Outcome::Done(m),
                            false => Outcome::NotConverged,
                        };
                    }
                }
            }
            if exhausted || !eta.is_finite() {
                return Outcome::NotConverged;
            }
            w.iter_mut().for_each(|v| *v /= eta);
        }
        Outcome::NotConverged
    }

    /// Factors `I / gamma - M`: `false` if faer fails; an error when
    /// interrupted.
    fn refactor(&mut self, gamma: f64) -> std::result::Result<bool, LuFailure> {
        self.factorisations += 1;
        let ok = gamma > 0.0 && gamma.is_finite() && {
            match self.lu.factor_polled(1.0 / gamma) {
                Ok(()) => true,
                Err(LuFailure::Interrupted) => return Err(LuFailure::Interrupted),
                Err(_) => false,
            }
        };
        self.gamma = if ok { gamma } else { 0.0 };
        Ok(ok)
    }
}

/// For the `m x m` Hessenberg `H`: `exp(tau C) e_1` and a bound on
/// `int_0^tau |q^T exp(sigma C) e_1| d sigma`, `C = I - H^{-1}`, `q =
/// H^{-T} e_m` (see the module docs). `None` where `H` is singular or the
/// exponentials are not finite.
fn small_problem(h: &nalgebra::DMatrixView<'_, f64>, tau: f64) -> Option<(DVector<f64>, f64)> {
    let m = h.nrows();
    let inv = h.clone_owned().try_inverse()?;
    let c = DMatrix::identity(m, m) - &inv;
    let q = inv.row(m - 1).transpose();
    // Pieces short enough that the first one sees the fastest modes.
    let norm1 = c
        .column_iter()
        .map(|col| col.abs().sum())
        .fold(0.0, f64::max);
    let pieces = (tau * norm1).log2().ceil().clamp(0.0, MAX_PIECES as f64) as i32;
    let mut a = tau * 2f64.powi(-pieces);
    // Van Loan: exp([[-C^T, q q^T], [0, C]] a) = [[., F12], [0, exp(C a)]],
    // and int_0^a exp(C^T s) q q^T exp(C s) ds = exp(C a)^T F12.
    let mut z = DMatrix::zeros(2 * m, 2 * m);
    z.view_mut((0, 0), (m, m)).copy_from(&(-c.transpose() * a));
    z.view_mut((0, m), (m, m))
        .copy_from(&(&q * q.transpose() * a));
    z.view_mut((m, m), (m, m)).copy_from(&(&c * a));
    let f = z.exp();
    let mut e = f.view((m, m), (m, m)).clone_owned();
    let mut gram = e.transpose() * f.view((0, m), (m, m));
    let mut u = DVector::zeros(m);
    u[0] = 1.0;
    let piece = |gram: &DMatrix<f64>, u: &DVector<f64>, a: f64| {
        (a * (u.transpose() * gram * u)[0].max(0.0)).sqrt()
    };
    let mut integral = piece(&gram, &u, a);
    u = &e * u;
    for _ in 0..pieces {
        integral += piece(&gram, &u, a);
        gram = &gram + e.transpose() * &gram * &e;
        u = &e * u;
        e = &e * &e;
        a *= 2.0;
    }
    (integral.is_finite() && u.iter().all(|v| v.is_finite())).then_some((u, integral))
}

/// Two passes of classical Gram–Schmidt of `w` against the basis `done`
/// (vectors of `w`'s length) and the left null vector `p`, adding the
/// coefficients to column `j` of `hess`.
fn orthogonalise(done: &[f64], p: &[f64], w: &mut [f64], hess: &mut DMatrix<f64>, j: usize) {
    for _ in 0..2 {
        for (k, v) in done.chunks_exact(w.len()).enumerate() {
            let h_kj = dot(v, w);
            hess[(k, j)] += h_kj;
            axpy(-h_kj, v, w);
        }
        project_left(p, w);
    }
}

/// `||(I - gamma M) w||_inf`, for the residual's size (`s` scratch).
fn shifted_size(m: &CscMatrix<f64>, gamma: f64, w: &[f64], s: &mut [f64]) -> f64 {
    s.fill(0.0);
    let (ptr, idx, val) = (m.col_offsets(), m.row_indices(), m.values());
    for (col, &wc) in w.iter().enumerate() {
        for k in ptr[col]..ptr[col + 1] {
            s[idx[k]] -= gamma * val[k] * wc;
        }
    }
    s.iter()
        .zip(w.iter())
        .fold(0.0, |a: f64, (si, wi)| a.max((si + wi).abs()))
}

/// Restores `p . y1 = c` (up to the round-off of this correction, which
/// does not build up from step to step); `false` where `y1` leaves the
/// range of `y` by more than `tol`: each exact component is a convex
/// combination of `y`'s (`exp(h M)` is stochastic), so that is round-off
/// the bound did not see.
fn settle(p: &[f64], c: f64, y: &[f64], y1: &mut [f64], tol: f64) -> bool {
    let drift = dot(p, y1) - c;
    y1.iter_mut().for_each(|v| *v -= drift);
    let (lo, hi) = range(y);
    y1.iter().all(|&v| v >= lo - tol && v <= hi + tol)
}

/// `(min, max)` of `v`.
fn range(v: &[f64]) -> (f64, f64) {
    v.iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        })
}

/// `v -= (p . v) 1`: the oblique projection on `p . v = 0` along `1`.
fn project_left(p: &[f64], v: &mut [f64]) {
    let c = dot(p, v);
    v.iter_mut().for_each(|x| *x -= c);
}

#[cfg(test)]
mod tests {
    use super::super::shift_invert::tests::minus_laplacian;
    use super::*;
    use crate::graph::Graph;

    /// `exp(h M) y` densely (nalgebra's scaling and squaring).
    fn exact(m: &CscMatrix<f64>, h: f64, y: &[f64]) -> Vec<f64> {
        let e = (DMatrix::from(m) * h).exp();
        (e * DVector::from_column_slice(y)).as_slice().to_vec()
    }

    fn max_gap(a: &[f64], b: &[f64]) -> f64 {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
    }

    /// A directed ring with a chord and unequal weights: strongly
    /// connected, far from normal, with a nonuniform left null vector.
    fn digraph(n: usize) -> Graph {
        let mut edges: Vec<(usize, usize, f64)> = (0..n)
            .map(|i| (i, (i + 1) % n, 1.0 + (i % 3) as f64))
            .collect();
        edges.push((0, n / 2, 0.5));
        Graph::from_edges(n, &edges, true).unwrap()
    }

    /// A chain whose forward edges weigh 1 and backward ones 0.05: strongly
    /// non-normal, with `p` varying over orders of magnitude.
    fn skewed_chain(n: usize) -> Graph {
        let mut edges = Vec::new();
        for i in 0..n - 1 {
            edges.push((i + 1, i, 1.0));
            edges.push((i, i + 1, 0.05));
        }
        Graph::from_edges(n, &edges, true).unwrap()
    }

    #[test]
    fn steps_of_any_length_match_the_matrix_exponential_within_the_bound() {
        for g in [digraph(60), skewed_chain(40)] {
            let n = g.n();
            let m = minus_laplacian(&g);
            let p = g.left_null_vector().unwrap();
            let y: Vec<f64> = (0..n).map(|i| ((i * 37) % 11) as f64 / 5.0 - 1.0).collect();
            {
                let mut si = ShiftInvertArnoldi::new(&m, &p).unwrap().unwrap();
                for (h, tol) in [
                    (0.01, 1e-12),
                    (1.0, 1e-10),
                    (30.0, 1e-10),
                    (1e3, 1e-8),
                    (1e6, 1e-10),
                ] {
                    let mut y1 = vec![0.0; n];
                    let outcome = si.propagate(h, &y, &mut y1, tol, &mut Poll::new());
                    assert!(matches!(outcome, Outcome::Done(_)), "h = {h}: {outcome:?}");
                    let err = max_gap(&y1, &exact(&m, h, &y));
                    assert!(err <= tol, "h = {h}: error {err:e} > {tol:e}");
                    let before: f64 = p.iter().zip(&y).map(|(a, b)| a * b).sum();
                    let after: f64 = p.iter().zip(&y1).map(|(a, b)| a * b).sum();
                    assert!(
                        (after - before).abs() < 1e-14 * before.abs().max(1.0),
                        "h = {h}: p . x moved by {:e}",
                        after - before
                    );
                }
            }
        }
    }

    #[test]
    fn an_unreachable_tolerance_is_not_converged_and_a_poll_stops_a_step() {
        let g = digraph(300);
        let m = minus_laplacian(&g);
        let y: Vec<f64> = (0..300).map(|i| (i as f64 * 0.3).sin()).collect();
        let mut y1 = vec![0.0; 300];
        let p = g.left_null_vector().unwrap();
        let mut si = ShiftInvertArnoldi::new(&m, &p).unwrap().unwrap();
        let outcome = si.propagate(100.0, &y, &mut y1, 0.0, &mut Poll::new());
        assert_eq!(outcome, Outcome::NotConverged);
        let mut poll = Poll::new();
        std::thread::sleep(Poll::PERIOD * 2);
        let outcome = crate::ode::interrupt::with_check(
            || true,
            || si.propagate(100.0, &y, &mut y1, 1e-10, &mut poll),
        );
        assert_eq!(outcome, Outcome::Interrupted);
    }
}
