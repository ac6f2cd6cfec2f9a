//! Reductions in four interleaved partial sums.
//!
//! One running sum makes every add wait for the one before it (four cycles
//! each); four independent sums pipeline and vectorise. The result differs
//! from the left-to-right sum only by round-off, and is the same on every run.

use crate::simd::wide;

/// `sum_i f(a_i, b_i)` for each of the `K` outputs of `f`, over the common
/// length of `a` and `b`.
#[inline(always)]
pub(crate) fn zip_sum<const K: usize>(
    a: &[f64],
    b: &[f64],
    f: impl Fn(f64, f64) -> [f64; K],
) -> [f64; K] {
    wide(
        #[inline(always)]
        || {
            let n = a.len().min(b.len());
            let (ca, cb) = (a[..n].chunks_exact(4), b[..n].chunks_exact(4));
            let (ra, rb) = (ca.remainder(), cb.remainder());
            let mut acc = [[0.0; K]; 4];
            let mut add = |lane: usize, t: [f64; K]| {
                for (a, t) in acc[lane].iter_mut().zip(t) {
                    *a += t;
                }
            };
            for (xa, xb) in ca.zip(cb) {
                for l in 0..4 {
                    add(l, f(xa[l], xb[l]));
                }
            }
            for (l, (&xa, &xb)) in ra.iter().zip(rb).enumerate() {
                add(l, f(xa, xb));
            }
            std::array::from_fn(|k| (acc[0][k] + acc[1][k]) + (acc[2][k] + acc[3][k]))
        },
    )
}

/// `sum_i v_i`.
#[inline(always)]
pub(crate) fn lane_sum(v: &[f64]) -> f64 {
    zip_sum(v, v, |x, _| [x])[0]
}

/// `(max_i v_i, min_i v_i)`, `(-inf, inf)` for an empty slice; NaNs are
/// skipped, as `f64::max` does. Written as comparisons of whole four-lane
/// arrays, which compile to one vector max and one min per four elements
/// (`f64::max` costs a compare and a blend more, and updating one lane at a
/// time compiled to blends and lane shuffles: 5x slower on 50 agents).
pub(crate) fn extremes(v: &[f64]) -> (f64, f64) {
    wide(
        #[inline(always)]
        || {
            let mut hi = [f64::NEG_INFINITY; 4];
            let mut lo = [f64::INFINITY; 4];
            let (chunks, rest) = v.as_chunks::<4>();
            for c in chunks {
                hi = std::array::from_fn(|l| if c[l] > hi[l] { c[l] } else { hi[l] });
                lo = std::array::from_fn(|l| if c[l] < lo[l] { c[l] } else { lo[l] });
            }
            for (l, &x) in rest.iter().enumerate() {
                hi[l] = if x > hi[l] { x } else { hi[l] };
                lo[l] = if x < lo[l] { x } else { lo[l] };
            }
            (
                hi[0].max(hi[1]).max(hi[2].max(hi[3])),
                lo[0].min(lo[1]).min(lo[2].min(lo[3])),
            )
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sums_match_the_plain_sum_for_every_remainder() {
        for n in 0..13 {
            let v: Vec<f64> = (0..n).map(|i| (i * i) as f64 - 3.0).collect();
            let w: Vec<f64> = (0..n).map(|i| 0.5 * i as f64).collect();
            assert_eq!(lane_sum(&v), v.iter().sum::<f64>(), "n = {n}");
            let [dot, abs] = zip_sum(&v, &w, |a, b| [a * b, (a * b).abs()]);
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
