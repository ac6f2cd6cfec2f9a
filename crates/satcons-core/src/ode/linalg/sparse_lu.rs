//! A shifted sparse matrix `E = shift I - J` and its LU factors: for a
//! Rosenbrock step (`shift = 1 / (h gamma)`, `J` the Jacobian) and for the
//! directed linear tail's shift-and-invert steps (`J = M`). faer makes the
//! symbolic analysis once per sparsity pattern and the numeric one per new
//! shift or `J`.
//!
//! Where the shift dominates `J` (short Rosenbrock steps), `E` is solved
//! without factors by Jacobi sweeps instead ([`super::jacobi`]):
//! a few products with `J` cost less than a new factorisation, and a
//! saturated network's Jacobian changes at nearly every short step.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::cholesky::{factorize_symbolic_cholesky, SymmetricOrdering};
use faer::sparse::linalg::lu::{
    factorize_symbolic_lu, LuRef, LuSymbolicParams, NumericLu, SymbolicLu,
};
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par, Side};
use nalgebra_sparse::CscMatrix;

use crate::ode::error::Error;
use crate::ode::limits;

use super::jacobi::OffDiagonalRows;
use super::polled_if_large;

/// Why a factorisation could not be made.
#[derive(Debug)]
pub(crate) enum LuFailure {
    /// The factor (estimated) or faer's workspace would not fit the budget.
    Memory(Error),
    /// faer refused the matrix (structurally singular, or out of memory).
    Faer(String),
    /// The caller asked to stop while it ran.
    Interrupted,
}

/// `E = I / (h gamma) - J` in compressed columns (the pattern of `J` with
/// the whole diagonal) and its LU factors.
pub(crate) struct Factored {
    n: usize,
    /// The run's memory budget, in bytes.
    budget: usize,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    /// Where each column's diagonal entry sits in `row_idx`.
    diag: Vec<usize>,
    /// `-J` on the pattern (the diagonal shift is added per factorisation).
    minus_j: Vec<f64>,
    values: Vec<f64>,
    symbolic: Option<SymbolicLu<usize>>,
    /// The factors' entries estimated by the analysis.
    estimate: usize,
    numeric: NumericLu<usize, f64>,
    solve_mem: Option<MemBuffer>,
    /// The shift `1 / (h gamma)` of the factors held, if any.
    pub(crate) shift: Option<f64>,
    /// `-J` by rows for the Jacobi solves; made when first asked for
    /// after a new `J`.
    rows: Option<OffDiagonalRows>,
}

impl Factored {
    pub(crate) fn new(n: usize, budget: usize) -> Self {
        Factored {
            n,
            budget,
            col_ptr: Vec::new(),
            row_idx: Vec::new(),
            diag: Vec::new(),
            minus_j: Vec::new(),
            values: Vec::new(),
            symbolic: None,
            estimate: 0,
            numeric: NumericLu::new(),
            solve_mem: None,
            shift: None,
            rows: None,
        }
    }

    /// `Ok` when `bytes` for `what` fit the budget.
    fn fits(&self, what: &str, bytes: usize) -> Result<(), LuFailure> {
        if bytes > self.budget {
            return Err(LuFailure::Memory(Error::MemoryBudget {
                what: what.into(),
                bytes,
                budget: self.budget,
            }));
        }
        Ok(())
    }

    /// Takes a new Jacobian `j` (`n x n`); `true` when it differs from the
    /// one held (then the factors are dropped). A new sparsity pattern
    /// drops the symbolic analysis too.
    pub(crate) fn set_jacobian(&mut self, j: &CscMatrix<f64>) -> Result<bool, LuFailure> {
        let n = self.n;
        let (ptr, idx, val) = (j.col_offsets(), j.row_indices(), j.values());
        let same_pattern = self.has_pattern(ptr, idx);
        if same_pattern {
            let mut changed = false;
            for c in 0..n {
                let mut k_e = self.col_ptr[c];
                for k in ptr[c]..ptr[c + 1] {
                    while self.row_idx[k_e] != idx[k] {
                        k_e += 1;
                    }
                    let v = -val[k];
                    if self.minus_j[k_e].to_bits() != v.to_bits() {
                        self.minus_j[k_e] = v;
                        changed = true;
                    }
                }
            }
            if changed {
                self.shift = None;
                self.rows = None;
            }
            return Ok(changed);
        }
        let nnz = idx.len().saturating_add(n);
        let bytes = limits::bytes::<f64>(nnz)
            .saturating_mul(2)
            .saturating_add(limits::bytes::<usize>(nnz.saturating_add(2 * n)));
        self.fits("jacobian (Rosenbrock matrix)", bytes)?;
        self.col_ptr.clear();
        self.row_idx.clear();
        self.diag.clear();
        self.minus_j.clear();
        self.col_ptr.push(0);
        for c in 0..n {
            let rows = &idx[ptr[c]..ptr[c + 1]];
            let vals = &val[ptr[c]..ptr[c + 1]];
            let mut placed = false;
            for (&r, &v) in rows.iter().zip(vals) {
                if !placed && r >= c {
                    self.diag.push(self.row_idx.len());
                    placed = true;
                    if r > c {
                        self.row_idx.push(c);
                        self.minus_j.push(0.0);
                    }
                }
                self.row_idx.push(r);
                self.minus_j.push(-v);
            }
            if !placed {
                self.diag.push(self.row_idx.len());
                self.row_idx.push(c);
                self.minus_j.push(0.0);
            }
            self.col_ptr.push(self.row_idx.len());
        }
        self.values = self.minus_j.clone();
        self.symbolic = None;
        self.solve_mem = None;
        self.shift = None;
        self.rows = None;
        Ok(true)
    }

    /// Whether `j`'s pattern (plus the diagonal) is the one held.
    fn has_pattern(&self, ptr: &[usize], idx: &[usize]) -> bool {
        if self.col_ptr.len() != self.n + 1 || ptr.len() != self.n + 1 {
            return false;
        }
        (0..self.n).all(|c| {
            let e = &self.row_idx[self.col_ptr[c]..self.col_ptr[c + 1]];
            let j = &idx[ptr[c]..ptr[c + 1]];
            // `e` is `j` with the diagonal inserted where it was missing.
            (e.len() == j.len() && e == j)
                || (e.len() == j.len() + 1
                    && e[self.diag[c] - self.col_ptr[c]] == c
                    && !j.contains(&c)
                    && e.iter().filter(|&&r| r != c).eq(j.iter()))
        })
    }

    fn pattern(&self) -> SymbolicSparseColMatRef<'_, usize> {
        SymbolicSparseColMatRef::new_checked(self.n, self.n, &self.col_ptr, None, &self.row_idx)
    }

    /// The fill-reducing analysis of the pattern, once per pattern, after
    /// checking an estimate of the factors' size against the budget: twice
    /// the Cholesky factor of the symmetrised pattern `E + E^T` (exact for
    /// a symmetric pattern without pivoting).
    fn analyse(&mut self) -> Result<(), LuFailure> {
        if self.symbolic.is_some() {
            return Ok(());
        }
        let faer = |e: &dyn std::fmt::Debug| LuFailure::Faer(format!("{e:?}"));
        let nnz = self.row_idx.len();
        self.fits(
            "jacobian (LU ordering)",
            limits::bytes::<usize>(nnz.saturating_mul(2) + self.n).saturating_mul(8),
        )?;
        // The symmetrised pattern, for the estimate.
        let p = CscMatrix::try_from_pattern_and_values(
            nalgebra_sparse::pattern::SparsityPattern::try_from_offsets_and_indices(
                self.n,
                self.n,
                self.col_ptr.clone(),
                self.row_idx.clone(),
            )
            .map_err(|e| faer(&e))?,
            vec![1.0; nnz],
        )
        .map_err(|e| faer(&e))?;
        let sym = &p + &p.transpose();
        let (sp, si, _) = sym.disassemble();
        let chol = factorize_symbolic_cholesky(
            SymbolicSparseColMatRef::new_checked(self.n, self.n, &sp, None, &si),
            Side::Lower,
            SymmetricOrdering::Amd,
            Default::default(),
        )
        .map_err(|e| faer(&e))?;
        let estimate = chol.len_val().saturating_mul(2);
        self.fits(
            "jacobian (LU factor)",
            limits::bytes::<f64>(estimate).saturating_mul(2),
        )?;
        // faer's own choice is the simplicial (column by column) numeric
        // factorisation for a 2-D grid's pattern; the supernodal one (dense
        // blocks) is 2.4 times faster there, and no slower on the directed
        // tail's matrices.
        let params = LuSymbolicParams {
            supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SUPERNODAL,
            ..Default::default()
        };
        let symbolic = factorize_symbolic_lu(self.pattern(), params).map_err(|e| faer(&e))?;
        let solve = symbolic.solve_in_place_scratch::<f64>(1, Par::Seq);
        self.fits("jacobian (LU solve workspace)", solve.size_bytes())?;
        self.solve_mem = Some(MemBuffer::try_new(solve).map_err(|e| faer(&e))?);
        self.symbolic = Some(symbolic);
        self.estimate = estimate;
        Ok(())
    }

    /// `op` on these factors, on a worker thread watched for an interrupt
    /// where the pattern is large ([`super::STOPPABLE_FROM`]), here otherwise. When
    /// interrupted, `self` is left without its pattern or factors (the run
    /// that holds it stops); so too when no worker thread can start, which
    /// is reported as faer's failure (and every later factorisation fails).
    fn polled<R: Send + 'static>(
        &mut self,
        op: impl FnOnce(&mut Factored) -> Result<R, LuFailure> + Send + 'static,
    ) -> Result<R, LuFailure> {
        let entries = self.row_idx.len();
        let held = std::mem::replace(self, Factored::new(self.n, self.budget));
        match polled_if_large(entries, "the sparse LU factorisation", held, op) {
            Ok((held, r)) => {
                *self = held;
                r
            }
            Err(Error::Interrupted { .. }) => Err(LuFailure::Interrupted),
            Err(e) => Err(LuFailure::Faer(e.to_string())),
        }
    }

    /// [`Self::factor`], stoppable (see [`Self::polled`]).
    pub(crate) fn factor_polled(&mut self, shift: f64) -> Result<(), LuFailure> {
        self.polled(move |f| f.factor(shift))
    }

    /// [`Self::factor_entries`], stoppable (see [`Self::polled`]).
    pub(crate) fn factor_entries_polled(&mut self) -> Result<usize, LuFailure> {
        self.polled(Factored::factor_entries)
    }

    /// The entries the LU factors of the pattern held are estimated to
    /// have (see [`Self::analyse`], which this runs).
    pub(crate) fn factor_entries(&mut self) -> Result<usize, LuFailure> {
        self.analyse()?;
        Ok(self.estimate)
    }

    /// The entries of `J` with the diagonal.
    pub(crate) fn matrix_entries(&self) -> usize {
        self.row_idx.len()
    }

    /// Factors `E = shift I - J` for the Jacobian held.
    pub(crate) fn factor(&mut self, shift: f64) -> Result<(), LuFailure> {
        self.analyse()?;
        let faer = |e: &dyn std::fmt::Debug| LuFailure::Faer(format!("{e:?}"));
        self.values.copy_from_slice(&self.minus_j);
        for &k in &self.diag {
            self.values[k] += shift;
        }
        let Some(symbolic) = self.symbolic.as_ref() else {
            return Err(LuFailure::Faer("no symbolic analysis".into()));
        };
        let req = symbolic.factorize_numeric_lu_scratch::<f64>(Par::Seq, Default::default());
        self.fits("jacobian (LU workspace)", req.size_bytes())?;
        let mut mem = MemBuffer::try_new(req).map_err(|e| faer(&e))?;
        let a = SparseColMatRef::new(
            SymbolicSparseColMatRef::new_checked(
                self.n,
                self.n,
                &self.col_ptr,
                None,
                &self.row_idx,
            ),
            &self.values,
        );
        self.shift = None;
        symbolic
            .factorize_numeric_lu(
                &mut self.numeric,
                a,
                Par::Seq,
                MemStack::new(&mut mem),
                Default::default(),
            )
            .map_err(|e| faer(&e))?;
        self.shift = Some(shift);
        Ok(())
    }

    /// Whether [`Self::solve_sweeps`] converges for `E = shift I - J` at
    /// the `J` held (see [`super::jacobi`]).
    pub(crate) fn sweeps_converge(&mut self, shift: f64) -> bool {
        if self.col_ptr.len() != self.n + 1 {
            return false;
        }
        let bytes = OffDiagonalRows::bytes(self.n, self.row_idx.len());
        if self.rows.is_none() && self.fits("jacobian (rows for the sweeps)", bytes).is_err() {
            return false;
        }
        let rows = self.rows.get_or_insert_with(|| {
            OffDiagonalRows::new(&self.col_ptr, &self.row_idx, &self.minus_j, &self.diag)
        });
        rows.converges(shift)
    }

    /// `b <- E^-1 b` by Jacobi sweeps, `x` and `y` work vectors `n` long;
    /// the sweeps taken. Only where [`Self::sweeps_converge`] at this `J`
    /// and `shift` (otherwise `b` may become NaN).
    pub(crate) fn solve_sweeps(
        &mut self,
        shift: f64,
        b: &mut [f64],
        x: &mut [f64],
        y: &mut [f64],
    ) -> usize {
        match &mut self.rows {
            Some(rows) => rows.solve(shift, b, x, y),
            None => {
                b.fill(f64::NAN);
                0
            }
        }
    }

    /// `b <- E^-1 b` with the factors held (made by [`Self::factor`]).
    pub(crate) fn solve(&mut self, b: &mut [f64]) {
        let (Some(symbolic), Some(mem)) = (self.symbolic.as_ref(), self.solve_mem.as_mut()) else {
            b.fill(f64::NAN);
            return;
        };
        let lu = LuRef::new_unchecked(symbolic, &self.numeric);
        lu.solve_in_place_with_conj(
            Conj::No,
            MatMut::from_column_major_slice_mut(b, self.n, 1),
            Par::Seq,
            MemStack::new(mem),
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{DMatrix, DVector};
    use nalgebra_sparse::CooMatrix;

    #[test]
    fn solves_agree_with_dense_ones_also_without_stored_diagonals() {
        // A directed pattern, one column without its diagonal.
        let n = 5;
        let mut coo = CooMatrix::new(n, n);
        for &(i, j, v) in &[
            (0, 0, -2.0),
            (1, 0, 1.0),
            (2, 1, 0.7),
            (1, 1, -1.5),
            (3, 2, 2.0),
            (4, 3, -0.3),
            (3, 3, -1.0),
            (0, 4, 1.1),
            (4, 4, -0.5),
        ] {
            coo.push(i, j, v);
        }
        let j = CscMatrix::from(&coo);
        let mut f = Factored::new(n, usize::MAX);
        assert!(f.set_jacobian(&j).unwrap());
        assert!(!f.set_jacobian(&j).unwrap(), "the same Jacobian again");
        for shift in [4.0, 0.5] {
            f.factor(shift).unwrap();
            let e = DMatrix::identity(n, n) * shift - DMatrix::from(&j);
            let b = DVector::from_fn(n, |i, _| (i as f64 + 1.0).sin());
            let mut x: Vec<f64> = b.iter().copied().collect();
            f.solve(&mut x);
            let r = &e * DVector::from_vec(x) - &b;
            assert!(r.amax() < 1e-13, "{r}");
        }
        // Where the shift dominates, Jacobi sweeps give the same solve.
        let shift = 12.0;
        assert!(f.sweeps_converge(shift) && !f.sweeps_converge(2.0));
        f.factor(shift).unwrap();
        let b: Vec<f64> = (0..n).map(|i| (i as f64 + 1.0).cos()).collect();
        let (mut by_lu, mut by_sweeps) = (b.clone(), b.clone());
        f.solve(&mut by_lu);
        let (mut x, mut y) = (vec![0.0; n], vec![0.0; n]);
        let sweeps = f.solve_sweeps(shift, &mut by_sweeps, &mut x, &mut y);
        assert!((2..40).contains(&sweeps), "{sweeps}");
        for (a, b) in by_lu.iter().zip(&by_sweeps) {
            assert!((a - b).abs() < 1e-15, "{by_lu:?} {by_sweeps:?}");
        }
        let mut j2 = j.clone();
        j2.values_mut()[0] = -3.0;
        assert!(f.set_jacobian(&j2).unwrap());
        assert!(f.shift.is_none(), "new values drop the factors");
        // ... and the rows the sweeps use: they solve with the new J.
        assert!(f.sweeps_converge(shift));
        let mut by_sweeps = b.clone();
        f.solve_sweeps(shift, &mut by_sweeps, &mut x, &mut y);
        let e = DMatrix::identity(n, n) * shift - DMatrix::from(&j2);
        let r = &e * DVector::from_vec(by_sweeps) - DVector::from_vec(b);
        assert!(r.amax() < 1e-12, "{r}");
    }
}
