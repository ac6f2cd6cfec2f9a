//! The integrator's linear algebra: small vector kernels, the sparse
//! Cholesky and LU wrappers, the Chebyshev propagator of `exp(h M)`, and the
//! shift-and-invert Lanczos and Arnoldi propagators. The rest of the crate
//! (the spectra, the exact sums of the saturation's energy) uses them from
//! here.

pub mod arnoldi;
pub(crate) mod cholesky;
pub mod expmv;
pub(crate) mod jacobi;
pub mod shift_invert;
pub(crate) mod simd;
pub(crate) mod sparse_lu;
pub(crate) mod sums;

/// Matrices with at least this many entries are ordered, analysed and
/// factored on a worker thread while the caller polls for an interrupt
/// ([`super::interrupt::stoppable`]): faer's orderings and factorisations
/// poll nothing and take seconds from this size up, where a thread start
/// (tens of microseconds) is nothing beside them.
pub(crate) const STOPPABLE_FROM: usize = 100_000;

/// `op(&mut state)` for a matrix of `entries` entries: on a worker thread
/// watched for an interrupt from [`STOPPABLE_FROM`] entries, here below;
/// `state` comes back with the result.
///
/// # Errors
/// [`super::Error::Interrupted`] naming `what` on a stop request; a worker
/// thread that cannot start (then `state` is lost with it).
pub(crate) fn polled_if_large<T: Send + 'static, R: Send + 'static>(
    entries: usize,
    what: &'static str,
    mut state: T,
    op: impl FnOnce(&mut T) -> R + Send + 'static,
) -> super::Result<(T, R)> {
    if entries < STOPPABLE_FROM {
        let r = op(&mut state);
        return Ok((state, r));
    }
    super::interrupt::stoppable(what, move || {
        let r = op(&mut state);
        Ok::<_, super::Error>((state, r))
    })
}

/// `h / gamma` when a shift-and-invert factor `I - gamma M` is made ...
pub(crate) const TAU: f64 = 10.0;
/// ... and the range of `h / gamma` over which one factor is reused: the
/// propagators' rational approximations stay accurate there.
const TAU_RANGE: std::ops::RangeInclusive<f64> = 5.0..=20.0;

/// Whether a step of `h` needs a new shift-and-invert factor: none yet
/// (`gamma = 0`), or `h / gamma` outside [`TAU_RANGE`].
pub(crate) fn shift_is_stale(gamma: f64, h: f64) -> bool {
    gamma == 0.0 || !TAU_RANGE.contains(&(h / gamma))
}

/// The dot product, summed left to right.
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// `y += a x`.
pub(crate) fn axpy(a: f64, x: &[f64], y: &mut [f64]) {
    y.iter_mut().zip(x).for_each(|(yi, xi)| *yi += a * xi);
}

/// The 2-norm, as `sqrt(dot(v, v))`.
pub(crate) fn norm(v: &[f64]) -> f64 {
    dot(v, v).sqrt()
}

/// The max norm.
pub(crate) fn norm_inf(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m: f64, x| m.max(x.abs()))
}

/// The 2-norm, scaled by the largest entry against overflow.
pub(crate) fn norm2_scaled(v: &[f64]) -> f64 {
    let big = norm_inf(v);
    if big == 0.0 || !big.is_finite() {
        return big;
    }
    big * v.iter().map(|x| (x / big).powi(2)).sum::<f64>().sqrt()
}

/// `max_i |v(i)|`, NaN when a term is NaN.
pub(crate) fn max_abs(n: usize, v: impl Fn(usize) -> f64) -> f64 {
    let mut big: f64 = 0.0;
    for i in 0..n {
        let a = v(i).abs();
        if a.is_nan() {
            return f64::NAN;
        }
        big = big.max(a);
    }
    big
}

/// `sqrt(sum_i v(i)^2)` without overflow or underflow of the squares:
/// scaled by the largest `|v(i)|` first. Infinite when a term is; NaN when
/// a term is NaN. Two passes; used only where the plain sum overflowed.
pub(crate) fn rss(n: usize, v: impl Fn(usize) -> f64) -> f64 {
    let big = max_abs(n, &v);
    if big == 0.0 || !big.is_finite() {
        return big;
    }
    let mut sum = 0.0;
    for i in 0..n {
        let r = v(i) / big;
        sum += r * r;
    }
    big * sum.sqrt()
}

/// `||v||_2` of `v(0), ..., v(n-1)`: the plain sum of squares, or [`rss`]
/// where it overflows.
pub(crate) fn norm2_of(v: impl Fn(usize) -> f64, n: usize) -> f64 {
    let plain = (0..n).map(|i| v(i) * v(i)).sum::<f64>();
    if plain.is_finite() {
        plain.sqrt()
    } else {
        rss(n, v)
    }
}
