//! Reductions in four interleaved partial sums.
//!
//! One running sum makes every add wait for the one before it (four cycles
//! each); four independent sums pipeline and vectorise. The result differs
//! from the left-to-right sum only by round-off, and is the same on every run
//! and every CPU: the loops are written over [`Lanes`], one vector operation
//! per four elements (see `crate::simd` for why the compiler's own
//! vectorisation of these loops was not enough).

use crate::simd::{with_lanes, Lanes, LanesOp, Portable};

/// Per-element terms to be summed, `K` of them, written over four lanes of
/// the two inputs.
pub(crate) trait SumTerms<const K: usize>: Copy {
    /// The terms for four elements `a`, `b` at once.
    fn terms<L: Lanes>(self, lanes: L, a: L::V, b: L::V) -> [L::V; K];
}

/// `sum_i terms(a_i, b_i)` for each of the `K` terms, over the common length
/// of `a` and `b`. Lane `l` sums elements `l, l + 4, l + 8, ...`; the last
/// `n % 4` elements go into the first lanes; then `(l0 + l1) + (l2 + l3)`.
#[inline(always)]
pub(crate) fn zip_sum<const K: usize>(a: &[f64], b: &[f64], t: impl SumTerms<K>) -> [f64; K] {
    struct Op<'a, T, const K: usize>(&'a [f64], &'a [f64], T);
    impl<const K: usize, T: SumTerms<K>> LanesOp for Op<'_, T, K> {
        type Output = [f64; K];
        #[inline(always)]
        fn run<L: Lanes>(self, lanes: L) -> [f64; K] {
            let Op(a, b, t) = self;
            let n = a.len().min(b.len());
            let (ca, ra) = a[..n].as_chunks::<4>();
            let (cb, rb) = b[..n].as_chunks::<4>();
            let mut acc = [lanes.splat(0.0); K];
            for (xa, xb) in ca.iter().zip(cb) {
                let terms = t.terms(lanes, lanes.load(xa), lanes.load(xb));
                for (acc, term) in acc.iter_mut().zip(terms) {
                    *acc = lanes.add(*acc, term);
                }
            }
            // The remainder, padded to four lanes; only its real lanes are added.
            let pad = |r: &[f64]| std::array::from_fn(|l| r.get(l).copied().unwrap_or(0.0));
            let rest = t.terms(Portable, pad(ra), pad(rb));
            std::array::from_fn(|k| {
                let mut v = lanes.array(acc[k]);
                for (v, term) in v.iter_mut().zip(rest[k]).take(ra.len()) {
                    *v += term;
                }
                (v[0] + v[1]) + (v[2] + v[3])
            })
        }
    }
    with_lanes(Op::<_, K>(a, b, t))
}

/// `sum_i v_i`.
#[inline(always)]
pub(crate) fn lane_sum(v: &[f64]) -> f64 {
    #[derive(Clone, Copy)]
    struct Plain;
    impl SumTerms<1> for Plain {
        #[inline(always)]
        fn terms<L: Lanes>(self, _: L, a: L::V, _: L::V) -> [L::V; 1] {
            [a]
        }
    }
    zip_sum(v, v, Plain)[0]
}

/// `(sum_i w_i x_i, sum_i |w_i x_i|)`: a weighted sum and the size of its
/// round-off.
#[inline(always)]
pub(crate) fn dot_and_scale(w: &[f64], x: &[f64]) -> [f64; 2] {
    #[derive(Clone, Copy)]
    struct DotAbs;
    impl SumTerms<2> for DotAbs {
        #[inline(always)]
        fn terms<L: Lanes>(self, l: L, w: L::V, x: L::V) -> [L::V; 2] {
            let p = l.mul(w, x);
            [p, l.abs(p)]
        }
    }
    zip_sum(w, x, DotAbs)
}

/// `(max_i v_i, min_i v_i)`, `(-inf, inf)` for an empty slice; NaNs are
/// skipped, as `f64::max` does (`max(x, hi)` keeps `hi` when `x` is NaN).
pub(crate) fn extremes(v: &[f64]) -> (f64, f64) {
    struct Op<'a>(&'a [f64]);
    impl LanesOp for Op<'_> {
        type Output = (f64, f64);
        #[inline(always)]
        fn run<L: Lanes>(self, l: L) -> (f64, f64) {
            let (chunks, rest) = self.0.as_chunks::<4>();
            let mut hi = l.splat(f64::NEG_INFINITY);
            let mut lo = l.splat(f64::INFINITY);
            for c in chunks {
                let x = l.load(c);
                hi = l.max(x, hi);
                lo = l.min(x, lo);
            }
            let (mut hi, mut lo) = (l.array(hi), l.array(lo));
            for (l, &x) in rest.iter().enumerate() {
                hi[l] = if x > hi[l] { x } else { hi[l] };
                lo[l] = if x < lo[l] { x } else { lo[l] };
            }
            (
                hi[0].max(hi[1]).max(hi[2].max(hi[3])),
                lo[0].min(lo[1]).min(lo[2].min(lo[3])),
            )
        }
    }
    with_lanes(Op(v))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::saturation::Saturation;
    use crate::simd::{is_wider, narrow};

    #[test]
    fn vector_and_portable_lanes_give_the_same_bits() {
        eprintln!("wider vector instructions in use: {}", is_wider());
        let x: Vec<f64> = (0..41)
            .map(|i| ((i * 7919) % 101) as f64 / 7.3 - 6.1)
            .collect();
        let p: Vec<f64> = (0..41)
            .map(|i| 0.1 + ((i * 31) % 17) as f64 / 9.7)
            .collect();
        let sat = Saturation::symmetric(1.7).expect("valid level");
        let all = |n: usize| {
            let (x, p) = (&x[..n], &p[..n]);
            let [dot, scale] = dot_and_scale(p, x);
            let (hi, lo) = extremes(x);
            [
                lane_sum(x),
                dot,
                scale,
                hi,
                lo,
                sat.weighted_antiderivative_sum(None, x),
                sat.weighted_antiderivative_sum(Some(p), x),
            ]
            .map(f64::to_bits)
        };
        for n in 0..x.len() {
            assert_eq!(all(n), narrow(|| all(n)), "n = {n}");
        }
        // And the storage terms are the clamp's antiderivative, term by term.
        let plain: f64 = (0..x.len())
            .map(|i| p[i] * sat.antiderivative(i, x[i]))
            .sum();
        let lanes = sat.weighted_antiderivative_sum(Some(&p), &x);
        assert!(
            (lanes - plain).abs() <= 1e-13 * plain.abs(),
            "{lanes} vs {plain}"
        );
    }

    #[test]
    fn sums_match_the_plain_sum_for_every_remainder() {
        for n in 0..13 {
            let v: Vec<f64> = (0..n).map(|i| (i * i) as f64 - 3.0).collect();
            let w: Vec<f64> = (0..n).map(|i| 0.5 * i as f64).collect();
            assert_eq!(lane_sum(&v), v.iter().sum::<f64>(), "n = {n}");
            let [dot, abs] = dot_and_scale(&v, &w);
            assert_eq!(dot, v.iter().zip(&w).map(|(a, b)| a * b).sum::<f64>());
            assert_eq!(
                abs,
                v.iter().zip(&w).map(|(a, b)| (a * b).abs()).sum::<f64>()
            );
            let plain = v
                .iter()
                .fold((f64::NEG_INFINITY, f64::INFINITY), |(h, l), &x| {
                    (h.max(x), l.min(x))
                });
            assert_eq!(extremes(&v), plain, "n = {n}");
            // A NaN is skipped, as f64::max and f64::min skip it.
            let mut with_nan = v.clone();
            if let Some(x) = with_nan.get_mut(n / 2) {
                *x = f64::NAN;
            }
            let plain = with_nan
                .iter()
                .fold((f64::NEG_INFINITY, f64::INFINITY), |(h, l), &x| {
                    (h.max(x), l.min(x))
                });
            assert_eq!(extremes(&with_nan), plain, "n = {n}, with a NaN");
        }
    }
}
