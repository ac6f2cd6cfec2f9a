//! Seeded random draws that give the same numbers on every platform.
//!
//! The stream is ChaCha8 (from `rand_chacha`, a fixed, documented algorithm);
//! the conversions to floats and bounded integers are spelled out here so that
//! no change in a distribution crate can alter a generated graph or state.
//! For the same reason the logarithm behind geometric draws ([`ln`]) is
//! built from basic IEEE operations, not taken from the platform's `libm`,
//! whose last bit may differ between systems.

use rand_chacha::ChaCha8Rng;
use rand_core::{Rng, SeedableRng};

/// A reproducible source of uniform draws.
pub struct Draw(ChaCha8Rng);

impl Draw {
    /// A stream determined by `seed` alone.
    pub fn new(seed: u64) -> Self {
        Draw(ChaCha8Rng::seed_from_u64(seed))
    }

    /// Uniform on `[0, 1)` with 53 random bits.
    pub fn uniform(&mut self) -> f64 {
        (self.0.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform on `[lo, hi)`.
    pub fn uniform_in(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }

    /// Uniform integer in `0..m` (unbiased, by rejection); `m` must be positive.
    pub fn below(&mut self, m: usize) -> usize {
        let m = m as u64;
        let zone = u64::MAX - (u64::MAX % m);
        loop {
            let r = self.0.next_u64();
            if r < zone {
                return (r % m) as usize;
            }
        }
    }

    /// The number of failures before the first success in Bernoulli trials
    /// with success probability `p`, given `log_q = ln(1 - p)` (negative;
    /// `-inf` for `p = 1`). A float, since for tiny `p` it can exceed every
    /// integer type; one uniform per draw (inversion: `floor(ln(1 - U) /
    /// ln(1 - p))`).
    pub fn geometric(&mut self, log_q: f64) -> f64 {
        let skip = (ln(1.0 - self.uniform()) / log_q).floor();
        if skip > 0.0 {
            skip
        } else {
            0.0
        }
    }

    /// Fisher–Yates shuffle.
    pub fn shuffle<T>(&mut self, items: &mut [T]) {
        let never = || Ok::<(), std::convert::Infallible>(());
        let Ok(()) = self.shuffle_or_stop(items, never);
    }

    /// [`Draw::shuffle`] that asks `go_on` before every swap and stops with
    /// its error (the order is then partly shuffled). The same draws as
    /// `shuffle`, so a seed gives the same order either way.
    pub fn shuffle_or_stop<T, E>(
        &mut self,
        items: &mut [T],
        mut go_on: impl FnMut() -> Result<(), E>,
    ) -> Result<(), E> {
        for i in (1..items.len()).rev() {
            go_on()?;
            let j = self.below(i + 1);
            items.swap(i, j);
        }
        Ok(())
    }
}

/// The natural logarithm from `+ - * /` only, so that it gives the same bits
/// on every platform (within a few ulps of the true value). `ln(0) = -inf`;
/// negative or NaN arguments give NaN.
pub fn ln(x: f64) -> f64 {
    if x.is_nan() || x < 0.0 {
        return f64::NAN;
    }
    if x == 0.0 {
        return f64::NEG_INFINITY;
    }
    if x.is_infinite() {
        return x;
    }
    let bits = x.to_bits();
    let biased = (bits >> 52) & 0x7ff;
    if biased == 0 {
        // Subnormal: scale by 2^54 into the normal range first.
        return ln(x * f64::from_bits((1023 + 54) << 52)) - 54.0 * std::f64::consts::LN_2;
    }
    // x = m 2^e with m in [sqrt(1/2), sqrt(2)).
    let mut m = f64::from_bits((bits & ((1 << 52) - 1)) | (1023 << 52));
    let mut e = biased as i64 - 1023;
    if m > std::f64::consts::SQRT_2 {
        m *= 0.5;
        e += 1;
    }
    // ln m = 2 atanh(s), s = (m - 1) / (m + 1), |s| <= 0.1716: the series to
    // s^25 is below 1e-19.
    let s = (m - 1.0) / (m + 1.0);
    let s2 = s * s;
    let mut series = 0.0;
    for k in (0..13).rev() {
        series = series * s2 + 1.0 / (2 * k + 1) as f64;
    }
    2.0 * s * series + e as f64 * std::f64::consts::LN_2
}

/// `ln(1 + x)`, accurate for small `x` (Goldberg's correction of [`ln`]).
pub fn ln_1p(x: f64) -> f64 {
    let u = 1.0 + x;
    if u == 1.0 {
        x
    } else {
        ln(u) * x / (u - 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ln_agrees_with_the_platform_to_a_few_ulps() {
        let mut d = Draw::new(7);
        let mut xs: Vec<f64> = (0..10_000).map(|_| d.uniform()).collect();
        xs.extend([1.0, 2.0, 0.5, 1e-300, 5e-324, 1e300, f64::MAX, 1.0 - 1e-16]);
        for x in xs {
            let (a, b) = (ln(x), x.ln());
            assert!(
                (a - b).abs() <= 4.0 * f64::EPSILON * b.abs().max(1e-300),
                "{x}: {a} vs {b}"
            );
        }
        assert_eq!(ln(1.0), 0.0);
        assert_eq!(ln(0.0), f64::NEG_INFINITY);
        assert!(ln(-1.0).is_nan());
        for x in [-1e-20, -1e-10, -0.3, 0.5, 1e-300] {
            let (a, b) = (ln_1p(x), x.ln_1p());
            assert!(
                (a - b).abs() <= 4.0 * f64::EPSILON * b.abs(),
                "{x}: {a} vs {b}"
            );
        }
    }

    #[test]
    fn geometric_draws_have_the_right_mean() {
        let p: f64 = 0.01;
        let mut d = Draw::new(1);
        let k = 20_000;
        let mean = (0..k).map(|_| d.geometric(ln_1p(-p))).sum::<f64>() / k as f64;
        // Mean (1 - p) / p = 99, standard deviation ~99.5 / sqrt(k) = 0.7.
        assert!((mean - 99.0).abs() < 5.0, "{mean}");
        assert_eq!(d.geometric(f64::NEG_INFINITY), 0.0);
    }
}
