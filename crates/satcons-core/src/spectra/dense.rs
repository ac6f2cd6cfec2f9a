//! The eigenvalues of a dense symmetric matrix, polled for interrupts.
//!
//! Householder reduction to tridiagonal form, then the implicit QL method
//! with Wilkinson shifts (`tred2` and `tqli` without eigenvectors: Press et
//! al., *Numerical Recipes*, 3rd ed., section 11.4, after Wilkinson and
//! Reinsch's *Handbook for Automatic Computation*, vol. II). The reduction
//! costs `4/3 n^3` multiply-adds, a minute for the largest dense size on a
//! slow machine: each of its `n` steps and each eigenvalue of the QL phase
//! polls [`Poll`], so Ctrl-C stops it within a step. Both phases are
//! backward stable: the eigenvalues are exact for a matrix within a small
//! multiple of `n eps |A|` of the input.

use crate::error::{Error, Result};
use crate::interrupt::Poll;

/// What an interrupt names.
const WHAT: &str = "the dense Laplacian spectrum";

/// QL sweeps allowed per eigenvalue (two or three are usual).
const MAX_SWEEPS: usize = 60;

/// The eigenvalues of the symmetric `n x n` matrix whose lower triangle is
/// in `a` (row-major, `a[i * n + j]` for `j <= i`; the upper triangle is
/// neither read nor kept), ascending. `a` is overwritten.
///
/// # Errors
/// [`crate::ode::Error::Interrupted`] when the installed check asks to stop, or
/// [`crate::ode::Error::NotApplicable`] when the QL iteration does not converge (not
/// seen on finite input).
pub fn symmetric_eigenvalues(a: &mut [f64], n: usize) -> Result<Vec<f64>> {
    debug_assert_eq!(a.len(), n * n);
    let mut poll = Poll::new();
    let (mut d, mut e) = tridiagonalise(a, n, &mut poll)?;
    tridiagonal_eigenvalues(&mut d, &mut e, &mut poll)?;
    d.sort_by(f64::total_cmp);
    Ok(d)
}

/// Householder reduction of the lower triangle in `a`: the diagonal `d`
/// and the subdiagonal `e` (`e[i]` couples `i - 1` and `i`; `e[0] = 0`).
fn tridiagonalise(a: &mut [f64], n: usize, poll: &mut Poll) -> Result<(Vec<f64>, Vec<f64>)> {
    let mut d = vec![0.0; n];
    let mut e = vec![0.0; n];
    let mut u = vec![0.0; n];
    for i in (1..n).rev() {
        poll.check(WHAT)?;
        let l = i - 1;
        let (upper, row_i) = a.split_at_mut(i * n);
        let row = &mut row_i[..i];
        if l == 0 {
            e[i] = row[0];
            continue;
        }
        let scale: f64 = row.iter().map(|v| v.abs()).sum();
        if scale == 0.0 {
            e[i] = row[l];
            continue;
        }
        let mut h = 0.0;
        for v in row.iter_mut() {
            *v /= scale;
            h += *v * *v;
        }
        let f = row[l];
        let g = if f >= 0.0 { -h.sqrt() } else { h.sqrt() };
        e[i] = scale * g;
        h -= f * g;
        row[l] = f - g;
        u[..i].copy_from_slice(row);
        // p = A u / h over the leading i x i block, from its lower triangle,
        // row by row (each row read once, contiguously).
        let p = &mut e[..i];
        p.iter_mut().for_each(|v| *v = 0.0);
        for j in 0..i {
            let rj = &upper[j * n..j * n + j + 1];
            let uj = u[j];
            let mut s = rj[j] * uj;
            for k in 0..j {
                s += rj[k] * u[k];
                p[k] += rj[k] * uj;
            }
            p[j] += s;
        }
        let mut f = 0.0;
        for j in 0..i {
            p[j] /= h;
            f += p[j] * u[j];
        }
        let hh = f / (h + h);
        for j in 0..i {
            p[j] -= hh * u[j];
        }
        // A -= u q^T + q u^T on the lower triangle (q = p - hh u).
        for j in 0..i {
            let (fj, gj) = (u[j], p[j]);
            let rj = &mut upper[j * n..j * n + j + 1];
            for k in 0..=j {
                rj[k] -= fj * p[k] + gj * u[k];
            }
        }
    }
    for (i, di) in d.iter_mut().enumerate() {
        *di = a[i * n + i];
    }
    e[0] = 0.0;
    Ok((d, e))
}

/// The eigenvalues of the tridiagonal matrix `(d, e)` into `d` (unsorted),
/// by implicit QL with Wilkinson shifts; `e` is destroyed.
fn tridiagonal_eigenvalues(d: &mut [f64], e: &mut [f64], poll: &mut Poll) -> Result<()> {
    let n = d.len();
    if n < 2 {
        return Ok(());
    }
    for i in 1..n {
        e[i - 1] = e[i];
    }
    e[n - 1] = 0.0;
    for l in 0..n {
        poll.check(WHAT)?;
        let mut sweeps = 0;
        loop {
            let mut m = l;
            while m + 1 < n {
                let dd = d[m].abs() + d[m + 1].abs();
                if e[m].abs() <= f64::EPSILON * dd {
                    break;
                }
                m += 1;
            }
            if m == l {
                break;
            }
            sweeps += 1;
            if sweeps > MAX_SWEEPS {
                return Err(Error::Ode(crate::ode::Error::NotApplicable(
                    "the dense eigenvalue iteration did not converge".into(),
                )));
            }
            let mut g = (d[l + 1] - d[l]) / (2.0 * e[l]);
            let mut r = g.hypot(1.0);
            g = d[m] - d[l] + e[l] / (g + r.copysign(g));
            let (mut s, mut c, mut p) = (1.0, 1.0, 0.0);
            let mut underflow = false;
            for i in (l..m).rev() {
                let f = s * e[i];
                let b = c * e[i];
                r = f.hypot(g);
                e[i + 1] = r;
                if r == 0.0 {
                    d[i + 1] -= p;
                    e[m] = 0.0;
                    underflow = true;
                    break;
                }
                s = f / r;
                c = g / r;
                g = d[i + 1] - p;
                r = (d[i] - g) * s + 2.0 * c * b;
                p = s * r;
                d[i + 1] = g + p;
                g = c * r - b;
            }
            if underflow {
                continue;
            }
            d[l] -= p;
            e[l] = g;
            e[m] = 0.0;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DMatrix;

    fn lower(m: &DMatrix<f64>) -> Vec<f64> {
        let n = m.nrows();
        let mut a = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..=i {
                a[i * n + j] = m[(i, j)];
            }
        }
        a
    }

    #[test]
    fn matches_nalgebra_on_random_symmetric_matrices() {
        let mut state = 0x9e37_79b9_7f4a_7c15_u64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for n in [1, 2, 3, 7, 40, 121] {
            let r = DMatrix::from_fn(n, n, |_, _| next());
            let m = &r + r.transpose();
            let mut want: Vec<f64> = m.symmetric_eigenvalues().iter().copied().collect();
            want.sort_by(f64::total_cmp);
            let got = symmetric_eigenvalues(&mut lower(&m), n).unwrap();
            let scale = want.iter().fold(1.0_f64, |s, v| s.max(v.abs()));
            for (g, w) in got.iter().zip(&want) {
                assert!(
                    (g - w).abs() <= 1e-12 * scale * n as f64,
                    "n = {n}: {g} vs {w}"
                );
            }
        }
    }

    #[test]
    fn a_path_laplacian_has_its_closed_form_spectrum() {
        let n = 50;
        let mut m = DMatrix::zeros(n, n);
        for i in 0..n - 1 {
            m[(i, i + 1)] = -1.0;
            m[(i + 1, i)] = -1.0;
            m[(i, i)] += 1.0;
            m[(i + 1, i + 1)] += 1.0;
        }
        let got = symmetric_eigenvalues(&mut lower(&m), n).unwrap();
        for (k, g) in got.iter().enumerate() {
            let want = 2.0 - 2.0 * (std::f64::consts::PI * k as f64 / n as f64).cos();
            assert!((g - want).abs() < 1e-13, "k = {k}: {g} vs {want}");
        }
    }

    #[test]
    fn diagonal_and_zero_matrices() {
        let mut a = vec![3.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 2.0];
        assert_eq!(
            symmetric_eigenvalues(&mut a, 3).unwrap(),
            vec![-1.0, 2.0, 3.0]
        );
        let mut z = vec![0.0; 16];
        assert_eq!(symmetric_eigenvalues(&mut z, 4).unwrap(), vec![0.0; 4]);
    }
}
