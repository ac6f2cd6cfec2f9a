//! Seeded random draws that give the same numbers on every platform.
//!
//! The stream is ChaCha8 (from `rand_chacha`, a fixed, documented algorithm);
//! the conversions to floats and bounded integers are spelled out here so that
//! no change in a distribution crate can alter a generated graph or state.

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

    /// Fisher–Yates shuffle.
    pub fn shuffle<T>(&mut self, items: &mut [T]) {
        for i in (1..items.len()).rev() {
            let j = self.below(i + 1);
            items.swap(i, j);
        }
    }
}
