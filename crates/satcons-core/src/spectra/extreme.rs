//! One extreme eigenvalue by Lanczos without reorthogonalisation.
//!
//! When only the largest eigenvalue is wanted (no vector, no multiplicity),
//! the three-term recurrence alone is enough: it keeps three vectors, costs
//! one operator application and a few vector sweeps per step, and never
//! restarts, so it converges as fast as the whole Krylov space allows
//! (a restarted basis of a few dozen vectors needs many times as many steps
//! on a clustered spectral edge, and each of its steps sweeps the basis).
//!
//! Rounding makes the Lanczos vectors lose orthogonality once a Ritz value
//! converges; the effect is extra copies of converged values in `T_j`, never
//! a wrong one (Paige's analysis of the finite-precision recurrence). Two
//! facts keep the answer sound: the largest eigenvalue of `T_j` never
//! decreases with `j` (each `T_j` is a leading block of the next), and the
//! bound `beta_j |s_j|` (the last component of its eigenvector) still
//! bounds the distance to an eigenvalue of the operator, up to rounding of
//! order `eps ||A||`, for which a fixed allowance ([`ROUNDING`]) is added:
//! an estimate, not a proven constant (Paige's constants grow with `j`).

use crate::error::{Error, Result};
use crate::interrupt::Poll;
use crate::limits;
use crate::rng::Draw;

use super::{dot, normalise, Deflation, Op, SEED};

/// The result of [`top_eigenvalue`].
#[derive(Debug, Clone, Copy)]
pub(super) struct Top {
    /// The largest Ritz value.
    pub value: f64,
    /// `beta_j |s_j|`: some eigenvalue of the operator is within this.
    pub bound: f64,
    /// Whether `bound` met the tolerance.
    pub converged: bool,
}

/// Rounding in the recurrence, in units of `eps` times the operator's norm
/// (the top eigenvalue of a positive semidefinite operator): added to the
/// residual bound before it is compared with the tolerance.
const ROUNDING: f64 = 8.0;

/// The rounding floor of the recurrence at a top eigenvalue `value`.
pub(super) fn rounding_floor(value: f64) -> f64 {
    ROUNDING * f64::EPSILON * value.abs()
}

/// A tolerance below the rounding floor cannot be met by more steps: the
/// estimate so far, or an error when `strict`.
fn unreachable_tol(what: &'static str, strict: bool, last: Top, tol: f64) -> Result<Top> {
    if strict {
        return Err(Error::Ode(crate::ode::Error::NotApplicable(format!(
            "{what}: the accuracy asked ({tol:e}) is below the rounding of the unshifted Lanczos iteration"
        ))));
    }
    Ok(last)
}

/// Steps between convergence tests at step `j`: often at first, then a
/// fixed fraction of the steps taken, so the tests (each `O(j)`) cost a
/// bounded share of the run.
fn test_every(j: usize) -> usize {
    (j / 32).max(16)
}

/// The largest eigenvalue of `op` on the complement of `defl`.
///
/// Stops when the residual bound plus the rounding floor is at most
/// `tol(value)` (an absolute distance, so each caller states the accuracy
/// it needs in its own units), or after `max_ops` applications of `op`, or
/// as soon as `tol(value)` falls below the rounding floor: with the
/// estimate so far when `strict` is false, with an error when it is true.
pub(super) fn top_eigenvalue(
    op: &mut Op<'_>,
    defl: &Deflation,
    n: usize,
    what: &'static str,
    max_ops: usize,
    strict: bool,
    tol: &dyn Fn(f64) -> f64,
) -> Result<Top> {
    if defl.dim(n) == 0 {
        return Ok(Top {
            value: 0.0,
            bound: 0.0,
            converged: true,
        });
    }
    limits::check(
        "n (Lanczos vectors)",
        limits::bytes::<f64>(n).saturating_mul(3),
    )?;
    let mut v = limits::vec_of("n (Lanczos vectors)", n, 0.0)?;
    let mut prev = vec![0.0; n];
    let mut w = vec![0.0; n];
    let mut alpha = limits::with_capacity("max_ops (Lanczos coefficients)", max_ops)?;
    let mut beta: Vec<f64> = limits::with_capacity("max_ops (Lanczos coefficients)", max_ops)?;
    let mut draw = Draw::new(SEED);
    for _ in 0..3 {
        v.iter_mut().for_each(|x| *x = draw.uniform_in(-1.0, 1.0));
        defl.apply(&mut v);
        if normalise(&mut v) > 1e-8 {
            break;
        }
    }
    let mut poll = Poll::new();
    let mut b = 0.0;
    let mut next_test = test_every(0);
    let mut last = Top {
        value: 0.0,
        bound: f64::INFINITY,
        converged: false,
    };
    for j in 1..=max_ops {
        poll.check(what)?;
        // Projected before the operator as well as after: a shift-invert
        // operator magnifies what rounding leaves of the deflated
        // directions (its null-space eigenvalue is 1 / shift), and nothing
        // else in the recurrence would take it out again.
        defl.apply(&mut v);
        op(&v, &mut w)?;
        defl.apply(&mut w);
        let scale = dot(&w, &w).sqrt();
        w.iter_mut().zip(&prev).for_each(|(wi, pi)| *wi -= b * pi);
        let a = dot(&w, &v);
        w.iter_mut().zip(&v).for_each(|(wi, vi)| *wi -= a * vi);
        b = dot(&w, &w).sqrt();
        alpha.push(a);
        // An invariant subspace: T_j is exact there, and the start vector,
        // random, has a component along the top eigenvector.
        let breakdown = !(b > 1e-12 * scale.max(a.abs()));
        if breakdown || j >= next_test || j == max_ops {
            if !b.is_finite() {
                return Err(Error::Ode(crate::ode::Error::NotApplicable(format!(
                    "{what}: the Lanczos recurrence stopped being finite at step {j}"
                ))));
            }
            // The bisection's width counts: the top of T_j is within it.
            let (value, s_last, width) = tridiagonal_top(&alpha, &beta);
            let bound = b * s_last.abs() + width;
            let floor = rounding_floor(value);
            last = Top {
                value,
                bound,
                converged: bound + floor <= tol(value),
            };
            if last.converged {
                return Ok(last);
            }
            // An exact invariant subspace (b = 0) cannot be extended: T_j
            // is all there is, known to the bisection's width.
            if tol(value) < floor || b == 0.0 {
                return unreachable_tol(what, strict, last, tol(value));
            }
            next_test = j + test_every(j);
        }
        beta.push(b);
        std::mem::swap(&mut prev, &mut v);
        v.iter_mut().zip(&w).for_each(|(vi, wi)| *vi = wi / b);
    }
    if strict {
        return Err(Error::Ode(crate::ode::Error::NotApplicable(format!(
            "{what} did not converge in {max_ops} Lanczos steps (residual bound {:e} above {:e})",
            last.bound,
            tol(last.value)
        ))));
    }
    Ok(last)
}

/// Eigenvalues of the symmetric tridiagonal `(alpha, beta)` below `x`: the
/// negative pivots of the `LDL^T` factorisation of `T - x I` (Sylvester).
fn count_below(alpha: &[f64], beta: &[f64], x: f64) -> usize {
    let mut count = 0;
    let mut d = 1.0;
    for (i, &a) in alpha.iter().enumerate() {
        let off = if i == 0 {
            0.0
        } else {
            beta[i - 1] * beta[i - 1] / d
        };
        d = a - x - off;
        if d == 0.0 {
            d = -f64::MIN_POSITIVE.sqrt();
        }
        count += usize::from(d < 0.0);
    }
    count
}

/// The largest eigenvalue of the symmetric tridiagonal matrix with
/// diagonal `alpha` and off-diagonal `beta` (one shorter), by bisection (an
/// upper end, and the width of the last bracket), and the last component
/// of its unit eigenvector, by inverse iteration.
pub(super) fn tridiagonal_top(alpha: &[f64], beta: &[f64]) -> (f64, f64, f64) {
    let j = alpha.len();
    debug_assert_eq!(beta.len() + 1, j);
    let off = |i: usize| {
        let l = if i > 0 { beta[i - 1].abs() } else { 0.0 };
        let r = if i + 1 < j { beta[i].abs() } else { 0.0 };
        l + r
    };
    // Gershgorin above, the largest diagonal entry (a Rayleigh quotient) below.
    let mut hi = (0..j).map(|i| alpha[i] + off(i)).fold(f64::MIN, f64::max);
    let mut lo = alpha.iter().copied().fold(f64::MIN, f64::max);
    let norm = (0..j).map(|i| alpha[i].abs() + off(i)).fold(0.0, f64::max);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if hi - lo <= 4.0 * f64::EPSILON * norm || mid <= lo || mid >= hi {
            break;
        }
        if count_below(alpha, beta, mid) == j {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    // theta I - T, with theta at or just above the top, is positive
    // (semi)definite: its LDL^T needs no pivoting.
    let theta = hi + 2.0 * f64::EPSILON * norm.max(f64::MIN_POSITIVE);
    let mut x = vec![1.0; j];
    let mut l = vec![0.0; j];
    let mut d = vec![0.0; j];
    let tiny = f64::EPSILON * norm.max(f64::MIN_POSITIVE);
    for i in 0..j {
        let m = theta - alpha[i];
        d[i] = if i == 0 {
            m
        } else {
            m - l[i - 1] * (-beta[i - 1])
        };
        if !(d[i] > tiny * 1e-3) {
            d[i] = tiny * 1e-3;
        }
        if i + 1 < j {
            l[i] = -beta[i] / d[i];
        }
    }
    for _ in 0..3 {
        for i in 1..j {
            x[i] -= l[i - 1] * x[i - 1];
        }
        for i in 0..j {
            x[i] /= d[i];
        }
        for i in (0..j - 1).rev() {
            x[i] -= l[i] * x[i + 1];
        }
        // Scaled by the largest entry first, so that the sum of squares
        // cannot overflow; a pass that did (a zero or tiny T, whose pivots
        // underflow) gives the bound's most cautious value, |s_j| = 1.
        let big = x.iter().fold(0.0, |m: f64, v| m.max(v.abs()));
        if !(big.is_finite() && big > 0.0) {
            return (hi, 1.0, hi - lo);
        }
        x.iter_mut().for_each(|v| *v /= big);
        let r = x.iter().map(|v| v * v).sum::<f64>().sqrt();
        x.iter_mut().for_each(|v| *v /= r);
    }
    (hi, x[j - 1], hi - lo)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{DMatrix, SymmetricEigen};

    /// The dense symmetric tridiagonal matrix of `(alpha, beta)`.
    fn dense(alpha: &[f64], beta: &[f64]) -> DMatrix<f64> {
        let j = alpha.len();
        let mut t = DMatrix::<f64>::zeros(j, j);
        for i in 0..j {
            t[(i, i)] = alpha[i];
            if i + 1 < j {
                t[(i, i + 1)] = beta[i];
                t[(i + 1, i)] = beta[i];
            }
        }
        t
    }

    #[test]
    fn tridiagonal_top_matches_a_dense_eigensolver() {
        let mut draw = Draw::new(3);
        for j in [1, 2, 5, 40, 200] {
            let alpha: Vec<f64> = (0..j).map(|_| draw.uniform_in(-2.0, 5.0)).collect();
            let beta: Vec<f64> = (1..j).map(|_| draw.uniform_in(0.01, 2.0)).collect();
            let eig = SymmetricEigen::new(dense(&alpha, &beta));
            let top = eig.eigenvalues.imax();
            let (value, last, width) = tridiagonal_top(&alpha, &beta);
            let exact = eig.eigenvalues[top];
            // The bracket holds the top, up to the dense solver's rounding.
            let slack = 1e-14 * exact.abs().max(1.0);
            assert!(value - width - slack <= exact && exact <= value + slack);
            assert!(
                (value - exact).abs() <= 1e-13 * exact.abs().max(1.0),
                "{j}: {value} vs {exact}"
            );
            let s = eig.eigenvectors[(j - 1, top)].abs();
            assert!((last.abs() - s).abs() <= 1e-10, "{j}: {last} vs {s}");
        }
    }

    #[test]
    fn tridiagonal_top_with_zero_couplings_and_ties() {
        // Decoupled blocks, and a top shared by two of them.
        for (alpha, beta) in [
            (vec![3.0, 1.0, 3.0], vec![0.0, 0.0]),
            (vec![1.0, 2.0, 5.0, 0.0], vec![0.5, 0.0, 1.0]),
            (vec![2.0, 2.0, 2.0, 2.0], vec![1.0, 0.0, 1.0]),
            (vec![0.0; 6], vec![0.0; 5]),
        ] {
            let (value, last, width) = tridiagonal_top(&alpha, &beta);
            let exact = SymmetricEigen::new(dense(&alpha, &beta)).eigenvalues.max();
            assert!(
                value - width - 1e-14 <= exact && exact <= value + 1e-14,
                "{alpha:?} {beta:?}: {value} (width {width:e}) vs {exact}"
            );
            assert!(last.is_finite() && last.abs() <= 1.0 + 1e-12);
        }
    }

    #[test]
    fn top_of_a_diagonal_operator() {
        // Eigenvalues 1..=n/2 twice over and a clustered top: n - 1e-3, n.
        let n = 3000;
        let d: Vec<f64> = (0..n)
            .map(|i| match i {
                0 => n as f64,
                1 => n as f64 - 1e-3,
                _ => (i / 2) as f64 + 1.0,
            })
            .collect();
        let mut op = |x: &[f64], y: &mut [f64]| -> Result<()> {
            y.iter_mut()
                .zip(x)
                .zip(&d)
                .for_each(|((yi, xi), di)| *yi = di * xi);
            Ok(())
        };
        let defl = Deflation {
            labels: None,
            locked: vec![],
        };
        let tol = |v: f64| 1e-11 * v.abs();
        let top = top_eigenvalue(&mut op, &defl, n, "test", 20_000, true, &tol).unwrap();
        assert!(top.converged);
        assert!(
            (top.value - n as f64).abs() <= 1e-11 * n as f64,
            "{}",
            top.value
        );
        // Too few steps: an error when strict, the estimate so far when not.
        assert!(top_eigenvalue(&mut op, &defl, n, "test", 10, true, &tol).is_err());
        let rough = top_eigenvalue(&mut op, &defl, n, "test", 10, false, &tol).unwrap();
        assert!(!rough.converged && rough.value <= n as f64 * (1.0 + 1e-14));
        // The bound's promise: an eigenvalue within it.
        assert!(d
            .iter()
            .any(|&e| (e - rough.value).abs() <= rough.bound * (1.0 + 1e-9)));
    }
}
