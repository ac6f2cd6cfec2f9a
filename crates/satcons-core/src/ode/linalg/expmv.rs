//! `exp(h M) x` for a symmetric negative semidefinite `M` given only as a
//! product `z -> M z`, by Chebyshev expansion (Tal-Ezer & Kosloff's
//! propagator; Saad, *Iterative methods*, 2nd ed.; Hochbruck & Ostermann,
//! *Exponential integrators*, Acta Numerica 2010, §4).
//!
//! With the spectrum of `A = -M` in `[0, b]`, write `A = (b/2)(I + S)` so
//! that `S` has its spectrum in `[-1, 1]`, and `z = h b / 2`. Then
//!
//! `exp(-h A) = e^{-z} exp(-z S) = sum_k c_k T_k(S)`, `c_0 = e^{-z} I_0(z)`,
//! `c_k = 2 (-1)^k e^{-z} I_k(z)`,
//!
//! with `I_k` the modified Bessel functions. Because `|T_k| <= 1` on the
//! spectrum, cutting the sum after degree `m` errs by at most
//! `sum_{k>m} |c_k|` times `||x||_2` in the 2-norm, and the coefficients
//! fall like `exp(-k^2 / 2z)`: about `sqrt(2 z ln(1/eps))` products reach
//! `eps`, against the `h b / 3.3` steps of an explicit Runge–Kutta method.
//! The truncated polynomial is rescaled so that `p(0) = 1` exactly: vectors
//! in the kernel of `M` (the consensus direction, and every linear
//! invariant `w` with `w^T M = 0`) are then kept to round-off.

use crate::ode::interrupt::Poll;

/// The largest `z = h b / 2` one expansion takes (degree about 1.4e5);
/// callers cut their step to stay below it, and below [`round_off_z`].
pub const MAX_Z: f64 = 1.0e8;

/// The largest `z` whose round-off stays within `share` of the relative
/// accuracy `rel`: the three-term recurrence carries errors of about `k u`
/// into `T_k` near the spectrum's ends, and the coefficients, spread over
/// `k ~ sqrt(z)`, weigh them to about `z u` in all.
pub fn round_off_z(rel: f64, share: f64) -> f64 {
    (share * rel / (4.0 * f64::EPSILON)).clamp(1.0, MAX_Z)
}

/// The Chebyshev coefficients of `exp(-z (1 + s))` on `[-1, 1]`, cut where
/// the rest sums to at most `eps`, and rescaled to equal 1 at `s = -1`.
///
/// # Panics
/// Never for `0 <= z <= MAX_Z` and `eps > 0`; other values are clamped.
pub fn coefficients(z: f64, eps: f64) -> Vec<f64> {
    let z = z.clamp(0.0, MAX_Z);
    if z == 0.0 {
        return vec![1.0];
    }
    let beta = scaled_bessel(z);
    // tail[k] = 2 sum_{j >= k} beta_j
    let mut tail = vec![0.0; beta.len() + 1];
    for k in (0..beta.len()).rev() {
        tail[k] = tail[k + 1] + 2.0 * beta[k];
    }
    let eps = eps.max(f64::EPSILON * 1e-3);
    let m = (1..beta.len())
        .find(|&k| tail[k] <= eps)
        .unwrap_or(beta.len())
        - 1;
    let mut c: Vec<f64> = (0..=m)
        .map(|k| match k {
            0 => beta[0],
            _ if k % 2 == 0 => 2.0 * beta[k],
            _ => -2.0 * beta[k],
        })
        .collect();
    // p(-1) = sum c_k (-1)^k = beta_0 + 2 sum_{k=1..m} beta_k.
    let at_zero: f64 = c
        .iter()
        .enumerate()
        .map(|(k, ck)| if k % 2 == 0 { *ck } else { -ck })
        .sum();
    for ck in &mut c {
        *ck /= at_zero;
    }
    c
}

/// `e^{-z} I_k(z)` for `k = 0, 1, ...` until it is below `1e-40`, by
/// Miller's backward recurrence `I_{k-1} = (2k / z) I_k + I_{k+1}`,
/// normalised by `I_0 + 2 sum_k I_k = e^z`.
fn scaled_bessel(z: f64) -> Vec<f64> {
    // exp(-k^2 / 2z) < 1e-40 past k = sqrt(184 z); small z converges sooner.
    let start = (184.0 * z).sqrt().ceil() as usize + 30;
    let mut b = vec![0.0; start + 2];
    b[start] = 1e-280;
    for k in (1..=start).rev() {
        b[k - 1] = (2.0 * k as f64 / z) * b[k] + b[k + 1];
        if b[k - 1] > 1e200 {
            for v in &mut b[k - 1..] {
                *v *= 1e-200;
            }
        }
    }
    let total = b[0] + 2.0 * b[1..].iter().sum::<f64>();
    let mut beta: Vec<f64> = b.iter().map(|v| v / total).collect();
    let keep = beta.iter().rposition(|&v| v > 1e-40).map_or(1, |k| k + 1);
    beta.truncate(keep);
    beta
}

/// `out = p(S) x` for the coefficients `c` (from [`coefficients`]) with
/// `S z = -(2 / b) M z - z`, `M z` computed by `apply(z, out)`, in three
/// scratch vectors of the state's length. Returns the number of products
/// taken, or `None` when `poll` asked to stop (then `out` is not the answer).
pub fn propagate(
    mut apply: impl FnMut(&[f64], &mut [f64]),
    b: f64,
    c: &[f64],
    x: &[f64],
    out: &mut [f64],
    [prev, cur, prod]: [&mut [f64]; 3],
    poll: &mut Poll,
) -> Option<usize> {
    let n = x.len();
    let (mut prev, mut cur, prod) = (&mut prev[..n], &mut cur[..n], &mut prod[..n]);
    let out = &mut out[..n];
    for (o, xi) in out.iter_mut().zip(x) {
        *o = c[0] * xi;
    }
    if c.len() == 1 {
        return Some(0);
    }
    let g = -2.0 / b;
    // T_0 = x, T_1 = S x.
    prev.copy_from_slice(x);
    apply(x, prod);
    for i in 0..n {
        cur[i] = g * prod[i] - x[i];
        out[i] += c[1] * cur[i];
    }
    for &ck in &c[2..] {
        if poll.stop() {
            return None;
        }
        apply(cur, prod);
        // T_{k+1} = 2 S T_k - T_{k-1}, written over T_{k-1}.
        for i in 0..n {
            let next = 2.0 * (g * prod[i] - cur[i]) - prev[i];
            prev[i] = next;
            out[i] += ck * next;
        }
        std::mem::swap(&mut prev, &mut cur);
    }
    Some(c.len() - 1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{DMatrix, DVector};

    /// `exp(-z (1 + s))` from the coefficients, by Clenshaw's sum.
    fn series(c: &[f64], s: f64) -> f64 {
        let (mut b1, mut b2) = (0.0, 0.0);
        for &ck in c.iter().skip(1).rev() {
            let b0 = 2.0 * s * b1 - b2 + ck;
            b2 = b1;
            b1 = b0;
        }
        s * b1 - b2 + c[0]
    }

    #[test]
    fn the_series_is_the_exponential_on_the_interval() {
        for z in [1e-3, 0.5, 3.0, 40.0, 900.0, 1e5, MAX_Z] {
            let c = coefficients(z, 1e-14);
            // Round-off of the sum grows like z u (see `round_off_z`).
            let roundoff = 1e-14 + 4.0 * z * f64::EPSILON;
            let at_zero = series(&c, -1.0);
            assert!((at_zero - 1.0).abs() < roundoff, "z {z}: p(0) = {at_zero}");
            for s in [-1.0, -0.999, -0.5, 0.0, 0.3, 1.0] {
                let exact = (-z * (1.0 + s)).exp();
                let got = series(&c, s);
                assert!(
                    (got - exact).abs() < roundoff + 2e-14,
                    "z {z} s {s}: {got} vs {exact}"
                );
            }
            // The degree grows like sqrt(z), not like z.
            assert!(
                c.len() as f64 <= 12.0 * z.sqrt() + 20.0,
                "z {z}: {}",
                c.len()
            );
        }
    }

    #[test]
    fn bessel_values_match_scipy() {
        // scipy.special.ive(k, z) = e^{-z} I_k(z).
        let cases = [
            (1.0, 0, 0.465_759_607_593_640_4),
            (1.0, 1, 0.207_910_415_349_708_42),
            (10.0, 0, 0.127_833_337_163_428_62),
            (900.0, 5, 0.013_116_378_964_364_224),
        ];
        for (z, k, want) in cases {
            let got = scaled_bessel(z)[k];
            assert!(
                (got - want).abs() < 1e-15 * want.max(1e-2) * 10.0,
                "z {z} k {k}: {got}"
            );
        }
    }

    /// The path Laplacian on `n` agents, dense.
    fn path_laplacian(n: usize) -> DMatrix<f64> {
        let mut l = DMatrix::zeros(n, n);
        for i in 1..n {
            l[(i, i)] += 1.0;
            l[(i - 1, i - 1)] += 1.0;
            l[(i, i - 1)] -= 1.0;
            l[(i - 1, i)] -= 1.0;
        }
        l
    }

    #[test]
    fn propagation_matches_the_matrix_exponential() {
        let n = 30;
        let l = path_laplacian(n);
        let eig = l.clone().symmetric_eigen();
        let x = DVector::from_fn(n, |i, _| ((i * 7919) % 13) as f64 - 6.0);
        for h in [0.01, 1.0, 50.0, 2000.0] {
            let exp = &eig.eigenvectors
                * DMatrix::from_diagonal(&eig.eigenvalues.map(|v| (-h * v).exp()))
                * eig.eigenvectors.transpose();
            let exact = exp * &x;
            let b = 4.0;
            let c = coefficients(h * b / 2.0, 1e-14);
            let mut out = vec![0.0; n];
            let (mut a, mut b2, mut c2) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
            let apply = |z: &[f64], o: &mut [f64]| {
                let r = -(&l * DVector::from_column_slice(z));
                o.copy_from_slice(r.as_slice());
            };
            let scratch = [&mut a[..], &mut b2[..], &mut c2[..]];
            let used = propagate(
                apply,
                b,
                &c,
                x.as_slice(),
                &mut out,
                scratch,
                &mut Poll::new(),
            );
            assert_eq!(used, Some(c.len() - 1));
            let err = (DVector::from_vec(out.clone()) - &exact).amax();
            assert!(err < 1e-12, "h {h}: error {err}");
            // The sum (the kernel direction) is kept to round-off.
            let drift = (out.iter().sum::<f64>() - x.sum()).abs();
            assert!(drift < 1e-12 * x.abs().sum(), "h {h}: drift {drift}");
        }
    }
}
