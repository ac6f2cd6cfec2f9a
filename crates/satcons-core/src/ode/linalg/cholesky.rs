//! A sparse Cholesky factorisation `A = L L^T` of a symmetric positive
//! definite matrix, through faer: the ordering and symbolic analysis once
//! per sparsity pattern, the numeric factor as often as the values change
//! (for shifted or scaled copies of one matrix), and solves. Every buffer is
//! checked against the memory budget before it is made.
//!
//! The factorisations are not interruptible; callers poll between solves.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, LltRef, SymbolicCholesky, SymmetricOrdering,
};
use faer::sparse::SparseColMat;
use faer::{Conj, MatMut, Par, Side};

use crate::ode::error::{Error, Result};
use crate::ode::limits;

/// The factor of one sparsity pattern, with its workspaces.
pub(crate) struct SparseCholesky {
    symbolic: SymbolicCholesky<usize>,
    values: Vec<f64>,
    factor_work: MemBuffer,
    solve_work: MemBuffer,
    /// Whether `values` holds a complete factor.
    factored: bool,
}

impl SparseCholesky {
    /// Orders and analyses the pattern of `a` (its lower triangle is read),
    /// or `None` when the factor would have more than `fill_ratio` times
    /// the entries of `a`.
    ///
    /// # Errors
    /// The memory budget, for the ordering or for the factor.
    pub fn analyse(a: &SparseColMat<usize, f64>, fill_ratio: usize) -> Result<Option<Self>> {
        let nnz = a.compute_nnz();
        limits::check(
            "n (Cholesky ordering)",
            limits::bytes::<usize>(nnz + a.nrows()).saturating_mul(12),
        )?;
        let symbolic = factorize_symbolic_cholesky(
            a.symbolic(),
            Side::Lower,
            SymmetricOrdering::Amd,
            Default::default(),
        )
        .map_err(|e| Error::NotApplicable(format!("sparse Cholesky ordering failed: {e:?}")))?;
        if symbolic.len_val() > fill_ratio.saturating_mul(nnz) {
            return Ok(None);
        }
        let factor = symbolic.factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default());
        let solve = symbolic.solve_in_place_scratch::<f64>(1, Par::Seq);
        let bytes = limits::bytes::<f64>(symbolic.len_val())
            .saturating_add(factor.size_bytes())
            .saturating_add(solve.size_bytes());
        limits::check("n (Cholesky factor)", bytes)?;
        let budget = |_| Error::MemoryBudget {
            what: "n (Cholesky workspace)".into(),
            bytes,
            budget: limits::budget(),
        };
        Ok(Some(Self {
            values: limits::vec_of("n (Cholesky factor)", symbolic.len_val(), 0.0)?,
            factor_work: MemBuffer::try_new(factor).map_err(budget)?,
            solve_work: MemBuffer::try_new(solve).map_err(budget)?,
            symbolic,
            factored: false,
        }))
    }

    /// The number of entries of the factor.
    pub fn len(&self) -> usize {
        self.symbolic.len_val()
    }

    /// Factors `a`, which must have the pattern given to
    /// [`SparseCholesky::analyse`]: `false` when it is not positive definite.
    pub fn factor(&mut self, a: &SparseColMat<usize, f64>) -> bool {
        self.factored = self
            .symbolic
            .factorize_numeric_llt::<f64>(
                &mut self.values,
                a.as_ref(),
                Side::Lower,
                Default::default(),
                Par::Seq,
                MemStack::new(&mut self.factor_work),
                Default::default(),
            )
            .is_ok();
        self.factored
    }

    /// `y = A^{-1} x` with the last factor (`x` and `y` of the matrix's size;
    /// NaN before a successful [`SparseCholesky::factor`]).
    pub fn solve(&mut self, x: &[f64], y: &mut [f64]) {
        if !self.factored {
            y.fill(f64::NAN);
            return;
        }
        y.copy_from_slice(x);
        let n = y.len();
        let llt = LltRef::new(&self.symbolic, &self.values);
        llt.solve_in_place_with_conj(
            Conj::No,
            MatMut::from_column_major_slice_mut(y, n, 1),
            Par::Seq,
            MemStack::new(&mut self.solve_work),
        );
    }
}
