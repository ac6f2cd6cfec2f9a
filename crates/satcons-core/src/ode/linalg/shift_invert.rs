//! `exp(h M) y` for a sparse symmetric negative semidefinite `M` by the
//! shift-and-invert Krylov method (Moret & Novati, BIT 44, 2004; van den
//! Eshof & Hochbruck, SIAM J. Sci. Comput. 27, 2006).
//!
//! With `S = (I - gamma M)^{-1}`, whose spectrum lies in `(0, 1]`,
//! `exp(h M) = g(S)` for `g(mu) = exp(-tau (1 / mu - 1))`, `tau = h /
//! gamma`. Lanczos on `S` from `y` builds an orthonormal basis `V_m` and the
//! tridiagonal `T_m = V_m^T S V_m`, and `exp(h M) y ~ |y| V_m g(T_m) e_1`.
//! The function `g` is smooth on `[0, 1]` whatever `h |M|`, so the number
//! of solves needed for a given accuracy does not grow with the stiffness
//! or the step: the bound below asks for 24 to 32 solves for `1e-10` of `|y|`
//! with `tau` between 5 and 20, where the Chebyshev expansion ([`super::expmv`]) needs about
//! `sqrt(2 h |M| ln(1/eps))` products. The price is one sparse Cholesky
//! factorisation of `I - gamma M` per value of `gamma`, kept while `tau`
//! stays in `[TAU_MIN, TAU_MAX]`.
//!
//! The Krylov dimension is set in advance from a bound, not from an
//! estimate (`docs/linear-tail.md` has the argument). (The usual estimate, the change from
//! one dimension to the next, stops too early where both approximations are
//! still near 0 and the slow modes not yet found.) Known
//! directions of the kernel of `M` (the linear invariants) are split off
//! first and returned exactly, and the basis is kept orthogonal to them.

use faer::sparse::{SparseColMat, SymbolicSparseColMat};
use nalgebra::{DMatrix, SymmetricEigen};
use nalgebra_sparse::CscMatrix;

use super::cholesky::SparseCholesky;
use super::polled_if_large;
use super::{axpy, dot, norm, shift_is_stale, TAU};
use crate::ode::error::{Error, Result};
use crate::ode::interrupt::Poll;
use crate::ode::limits;

/// The largest Krylov dimension; a step that needs more is not taken.
pub const MAX_DIM: usize = 64;
/// A factor with more entries than this many times `M`'s is not worth it.
const FILL_RATIO: usize = 20;

/// How a propagation ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// Converged with this many solves.
    Done(usize),
    /// [`MAX_DIM`] solves did not reach the tolerance (a shorter step may).
    NotConverged,
    /// `I - gamma M` was not positive definite: `M` is not what it claims.
    NotDefinite,
    /// The poll asked to stop.
    Interrupted,
}

/// `op(&matrix)`, stoppable where `matrix` is large (see
/// [`polled_if_large`]); `matrix` comes back with the result.
///
/// # Errors
/// What `op` returns; [`Error::Interrupted`] on a stop request.
fn on_worker_if_large<R: Send + 'static>(
    matrix: SparseColMat<usize, f64>,
    op: impl FnOnce(&SparseColMat<usize, f64>) -> Result<R> + Send + 'static,
) -> Result<(SparseColMat<usize, f64>, R)> {
    let entries = matrix.compute_nnz();
    let (matrix, r) = polled_if_large(entries, "the linear tail's factorisation", matrix, |m| {
        op(m)
    })?;
    Ok((matrix, r?))
}

/// An empty matrix, held while the real one is on a worker thread.
fn empty_matrix() -> SparseColMat<usize, f64> {
    SparseColMat::new(
        SymbolicSparseColMat::new_checked(0, 0, vec![0], None, Vec::new()),
        Vec::new(),
    )
}

/// The propagator of one `M`, with its factor and Krylov workspace.
pub struct ShiftInvert {
    n: usize,
    /// `M`'s values, in the layout of `matrix`.
    m_values: Vec<f64>,
    /// Index in `m_values` of each column's diagonal entry.
    diagonal: Vec<usize>,
    /// `I - gamma M`, its values rewritten for each `gamma`.
    matrix: SparseColMat<usize, f64>,
    /// Its factor (`None` only after an interrupted factorisation).
    chol: Option<SparseCholesky>,
    /// The `gamma` of the current factor, 0 before the first.
    gamma: f64,
    /// Orthonormal directions of the kernel of `M`.
    kernel: Vec<Vec<f64>>,
    /// `MAX_DIM + 1` basis vectors, one after another.
    basis: Vec<f64>,
    /// Factorisations made.
    pub factorisations: usize,
}

impl ShiftInvert {
    /// The propagator of `m` (square, symmetric, with every diagonal entry
    /// stored), given vectors of its kernel (orthonormalised here; any that
    /// depend on the others are dropped). `None` when its factor would fill
    /// in too much, or `m` has a column with no diagonal entry.
    ///
    /// # Errors
    /// The memory budget, for the factor or the basis.
    pub fn new(m: &CscMatrix<f64>, kernel: &[Vec<f64>]) -> Result<Option<Self>> {
        let n = m.nrows();
        if m.ncols() != n || n == 0 {
            return Ok(None);
        }
        limits::check(
            "the linear tail's Krylov basis",
            limits::bytes::<f64>(n).saturating_mul(MAX_DIM + 1 + kernel.len()),
        )?;
        let (ptr, idx, val) = (m.col_offsets(), m.row_indices(), m.values());
        let mut diagonal = Vec::with_capacity(n);
        for j in 0..n {
            match (ptr[j]..ptr[j + 1]).find(|&k| idx[k] == j) {
                Some(k) => diagonal.push(k),
                None => return Ok(None),
            }
        }
        let symbolic = SymbolicSparseColMat::new_checked(n, n, ptr.to_vec(), None, idx.to_vec());
        let matrix = SparseColMat::new(symbolic, val.to_vec());
        let (matrix, chol) =
            on_worker_if_large(matrix, |m| SparseCholesky::analyse(m, FILL_RATIO))?;
        let Some(chol) = chol else {
            return Ok(None);
        };
        Ok(Some(Self {
            n,
            m_values: val.to_vec(),
            diagonal,
            matrix,
            chol: Some(chol),
            gamma: 0.0,
            kernel: orthonormal(kernel, n),
            basis: limits::vec_of("the linear tail's Krylov basis", n * (MAX_DIM + 1), 0.0)?,
            factorisations: 0,
        }))
    }

    /// The entries of `M`.
    pub fn matrix_len(&self) -> usize {
        self.m_values.len()
    }

    /// The entries of the Cholesky factor: a solve costs about four flops
    /// per entry.
    pub fn factor_len(&self) -> usize {
        self.chol.as_ref().map_or(0, SparseCholesky::len)
    }

    /// `y1 ~ exp(h M) y` with the estimated error at most `tol` in the
    /// 2-norm.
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
                Err(Error::Interrupted { .. }) => return Outcome::Interrupted,
                // Not definite, or no worker thread: the caller drops the
                // propagator.
                Ok(false) | Err(_) => return Outcome::NotDefinite,
            }
        }
        let tau = h / self.gamma;
        // y = (its part in the kernel, kept) + r.
        let r = &mut self.basis[..n];
        r.copy_from_slice(y);
        project_out(&self.kernel, r);
        for ((out, yi), ri) in y1.iter_mut().zip(y).zip(r.iter()) {
            *out = yi - ri;
        }
        let beta = norm(r);
        if beta == 0.0 {
            return Outcome::Done(0);
        }
        let Some(dim) = krylov_dimension(tau, tol / beta) else {
            return Outcome::NotConverged;
        };
        r.iter_mut().for_each(|v| *v /= beta);
        let (mut alpha, mut off) = (Vec::new(), Vec::new());
        for j in 0..dim {
            if poll.stop() {
                return Outcome::Interrupted;
            }
            let (done, rest) = self.basis.split_at_mut((j + 1) * n);
            let w = &mut rest[..n];
            if let Some(chol) = self.chol.as_mut() {
                chol.solve(&done[j * n..], w);
            }
            // Two passes of classical Gram–Schmidt against the basis and the kernel.
            let mut a = 0.0;
            for _ in 0..2 {
                for (k, v) in done.chunks_exact(n).enumerate() {
                    let c = dot(v, w);
                    if k == j {
                        a += c;
                    }
                    axpy(-c, v, w);
                }
                project_out(&self.kernel, w);
            }
            alpha.push(a);
            let b = norm(w);
            // An invariant subspace (b = 0) makes the approximation exact.
            if j + 1 == dim || b <= 1e-14 {
                let f = exp_of_tridiagonal(&alpha, &off, tau);
                // w is free now: it takes the Krylov part.
                w.fill(0.0);
                for (k, v) in done.chunks_exact(n).enumerate() {
                    axpy(beta * f[k], v, w);
                }
                project_out(&self.kernel, w);
                y1.iter_mut().zip(w.iter()).for_each(|(a, b)| *a += b);
                return Outcome::Done(j + 1);
            }
            w.iter_mut().for_each(|v| *v /= b);
            off.push(b);
        }
        Outcome::NotConverged
    }

    /// Factors `I - gamma M`: `false` if it is not positive definite; an
    /// error when interrupted or when the worker thread cannot start (the
    /// propagator is then left without a factor, and is not used again).
    fn refactor(&mut self, gamma: f64) -> Result<bool> {
        let values = self.matrix.val_mut();
        for (v, m) in values.iter_mut().zip(&self.m_values) {
            *v = -gamma * m;
        }
        for &k in &self.diagonal {
            values[k] += 1.0;
        }
        self.factorisations += 1;
        self.gamma = 0.0;
        let Some(mut chol) = self.chol.take() else {
            return Ok(false);
        };
        let matrix = std::mem::replace(&mut self.matrix, empty_matrix());
        let (matrix, (ok, chol)) = on_worker_if_large(matrix, move |m| Ok((chol.factor(m), chol)))?;
        self.matrix = matrix;
        self.chol = Some(chol);
        self.gamma = if ok { gamma } else { 0.0 };
        Ok(ok)
    }
}

/// Nodes of the Chebyshev interpolant from which the coefficients of `g`
/// are taken; those past it are negligible next to [`FLOOR`] for every
/// `tau` in `[TAU_MIN, TAU_MAX]`.
const NODES: usize = 256;
/// The accuracy (relative to `|y|`) below which the computed coefficients'
/// own round-off would spoil the bound.
const FLOOR: f64 = 1e-12;

/// The Krylov dimension `m` that proves an error of at most `rel |y|`:
/// Lanczos reproduces every polynomial of degree `m - 1` in `S`, and the
/// spectra of `S` and `T_m` lie in `[0, 1]`, so the error is at most `2 |y|
/// min_p max_[0,1] |g - p|` (Saad, SIAM J. Numer. Anal. 29, 1992), which
/// the Chebyshev truncation bounds by `2 |y| sum_{k >= m} |c_k|`. `None`
/// when that needs more than [`MAX_DIM`] or `rel` is below [`FLOOR`].
fn krylov_dimension(tau: f64, rel: f64) -> Option<usize> {
    if rel < FLOOR {
        return None;
    }
    let c = chebyshev_coefficients(tau);
    let mut tail = 0.0;
    let mut tails = vec![0.0; NODES + 1];
    for k in (0..NODES).rev() {
        tail += c[k].abs();
        tails[k] = tail;
    }
    (1..=MAX_DIM).find(|&m| 2.0 * tails[m] <= rel)
}

/// The Chebyshev coefficients of `g(mu) = exp(-tau (1/mu - 1))` on `[0, 1]`
/// (`mu = (1 + s) / 2`), by interpolation at [`NODES`] Chebyshev points.
fn chebyshev_coefficients(tau: f64) -> Vec<f64> {
    let values: Vec<(f64, f64)> = (0..NODES)
        .map(|k| {
            let s = (std::f64::consts::PI * (k as f64 + 0.5) / NODES as f64).cos();
            let mu = 0.5 * (1.0 + s);
            (
                s,
                if mu > 0.0 {
                    (-tau * (1.0 / mu - 1.0)).exp()
                } else {
                    0.0
                },
            )
        })
        .collect();
    let mut c = vec![0.0; NODES];
    for &(s, g) in &values {
        // T_j(s) by the three-term recurrence.
        let (mut prev, mut cur) = (1.0, s);
        c[0] += g;
        for cj in c.iter_mut().skip(1) {
            *cj += g * cur;
            let next = 2.0 * s * cur - prev;
            prev = cur;
            cur = next;
        }
    }
    let scale = 2.0 / NODES as f64;
    c.iter_mut().for_each(|cj| *cj *= scale);
    c[0] *= 0.5;
    c
}

/// `g(T) e_1` for the symmetric tridiagonal `T` (diagonal `alpha`, off
/// diagonal `off`) and `g(mu) = exp(-tau (1/mu - 1))`, with the spectrum
/// clamped to `(0, 1]`, where the exact `S` has it.
fn exp_of_tridiagonal(alpha: &[f64], off: &[f64], tau: f64) -> Vec<f64> {
    let m = alpha.len();
    let t = DMatrix::from_fn(m, m, |i, j| match i.abs_diff(j) {
        0 => alpha[i],
        1 => off[i.min(j)],
        _ => 0.0,
    });
    let eig = SymmetricEigen::new(t);
    let q = &eig.eigenvectors;
    let g: Vec<f64> = eig
        .eigenvalues
        .iter()
        .map(|&mu| {
            if mu <= 0.0 {
                0.0
            } else {
                (-tau * (1.0 / mu.min(1.0) - 1.0)).exp()
            }
        })
        .collect();
    (0..m)
        .map(|i| (0..m).map(|k| q[(i, k)] * g[k] * q[(0, k)]).sum())
        .collect()
}

/// Gram–Schmidt on `vectors`, dropping those that depend on the earlier ones.
fn orthonormal(vectors: &[Vec<f64>], n: usize) -> Vec<Vec<f64>> {
    let mut out: Vec<Vec<f64>> = Vec::new();
    for v in vectors.iter().filter(|v| v.len() == n) {
        let mut u = v.clone();
        let size = norm(&u);
        for _ in 0..2 {
            project_out(&out, &mut u);
        }
        let rest = norm(&u);
        if rest > 1e-8 * size {
            u.iter_mut().for_each(|x| *x /= rest);
            out.push(u);
        }
    }
    out
}

/// Removes from `w` its components along the orthonormal `kernel`.
fn project_out(kernel: &[Vec<f64>], w: &mut [f64]) {
    for k in kernel {
        let c = dot(k, w);
        axpy(-c, k, w);
    }
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;
    use crate::graph::Graph;
    use crate::ode::interrupt::with_check;
    use nalgebra::DVector;

    /// `-L` of `g` as the sparse matrix the propagator takes.
    pub(in crate::ode) fn minus_laplacian(g: &Graph) -> CscMatrix<f64> {
        let l = g.laplacian();
        let mut coo = nalgebra_sparse::CooMatrix::new(g.n(), g.n());
        for (i, j, &v) in l.triplet_iter() {
            coo.push(i, j, -v);
        }
        CscMatrix::from(&coo)
    }

    fn exact(g: &Graph, h: f64, y: &[f64]) -> Vec<f64> {
        let eig = g.laplacian_dense().unwrap().symmetric_eigen();
        let decay = DMatrix::from_diagonal(&eig.eigenvalues.map(|l| (-l * h).exp()));
        let x = &eig.eigenvectors
            * decay
            * eig.eigenvectors.transpose()
            * DVector::from_column_slice(y);
        x.as_slice().to_vec()
    }

    #[test]
    fn the_analysis_of_a_large_factor_stops_at_a_request() {
        // A 300 x 300 grid: the ordering and analysis of its 4.5e5-entry
        // pattern poll nothing and run on a worker thread that the caller
        // watches; a stop request ends the call before they do.
        let g = Graph::grid(&[300, 300]).unwrap();
        let ones = vec![1.0 / (g.n() as f64).sqrt(); g.n()];
        let m = minus_laplacian(&g);
        let r = with_check(
            || true,
            || ShiftInvert::new(&m, std::slice::from_ref(&ones)),
        );
        assert!(
            matches!(r, Err(Error::Interrupted { .. })),
            "{:?}",
            r.map(|s| s.is_some())
        );
        assert!(ShiftInvert::new(&m, &[ones]).unwrap().is_some());
    }

    #[test]
    fn steps_of_any_length_match_the_matrix_exponential() {
        let g = Graph::ring(120, 1).unwrap();
        let y: Vec<f64> = (0..120)
            .map(|i| ((i * 37) % 11) as f64 / 5.0 - 1.0)
            .collect();
        let ones = [vec![1.0; 120]];
        for kernel in [&[], &ones[..]] {
            let mut si = ShiftInvert::new(&minus_laplacian(&g), kernel)
                .unwrap()
                .unwrap();
            for h in [0.01, 1.0, 100.0, 1e4, 1e8] {
                let mut y1 = vec![0.0; 120];
                let outcome = si.propagate(h, &y, &mut y1, 1e-10, &mut Poll::new());
                let Outcome::Done(solves) = outcome else {
                    panic!("h = {h}: {outcome:?}");
                };
                assert!(solves <= MAX_DIM);
                let want = exact(&g, h, &y);
                let err = y1
                    .iter()
                    .zip(&want)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max);
                assert!(
                    err < 1e-9,
                    "h = {h}, kernel {}: error {err:e}",
                    kernel.len()
                );
                let drift = (y1.iter().sum::<f64>() - y.iter().sum::<f64>()).abs();
                // Kept to round-off where the kernel is given, to the tolerance where not.
                let allowed = if kernel.is_empty() {
                    1e-10 * 120f64.sqrt()
                } else {
                    1e-12
                };
                assert!(drift < allowed, "h = {h}: sum x moved by {drift:e}");
            }
        }
    }

    #[test]
    fn a_matrix_that_is_not_negative_semidefinite_is_refused() {
        let g = Graph::path(10).unwrap();
        let m = minus_laplacian(&g);
        let plus = CscMatrix::try_from_csc_data(
            10,
            10,
            m.col_offsets().to_vec(),
            m.row_indices().to_vec(),
            m.values().iter().map(|v| -v).collect(),
        )
        .unwrap();
        let mut si = ShiftInvert::new(&plus, &[]).unwrap().unwrap();
        let (y, mut y1) = (vec![1.0; 10], vec![0.0; 10]);
        let y: Vec<f64> = y.iter().enumerate().map(|(i, v)| v * i as f64).collect();
        // gamma = h / 10 past 1 / lambda_max(L) makes I + gamma L... indefinite.
        assert_eq!(
            si.propagate(100.0, &y, &mut y1, 1e-10, &mut Poll::new()),
            Outcome::NotDefinite
        );
    }

    #[test]
    fn a_matrix_without_its_diagonal_is_not_taken_and_a_poll_stops_a_step() {
        let mut coo = nalgebra_sparse::CooMatrix::new(2, 2);
        coo.push(0, 1, 1.0);
        coo.push(1, 0, 1.0);
        assert!(ShiftInvert::new(&CscMatrix::from(&coo), &[])
            .unwrap()
            .is_none());
        let g = Graph::ring(200, 1).unwrap();
        let mut si = ShiftInvert::new(&minus_laplacian(&g), &[])
            .unwrap()
            .unwrap();
        let y: Vec<f64> = (0..200).map(|i| (i as f64).sin()).collect();
        let mut y1 = vec![0.0; 200];
        let mut poll = Poll::new();
        std::thread::sleep(Poll::PERIOD * 2);
        let outcome = with_check(
            || true,
            || si.propagate(50.0, &y, &mut y1, 1e-10, &mut poll),
        );
        assert_eq!(outcome, Outcome::Interrupted);
    }
}
