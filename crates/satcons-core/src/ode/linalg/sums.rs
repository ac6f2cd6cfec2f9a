//! Reductions in four interleaved partial sums.
//!
//! One running sum makes every add wait for the one before it (four cycles
//! each); four independent sums pipeline and vectorise. The result differs
//! from the left-to-right sum only by round-off, and is the same on every run
//! and every CPU: the order of the additions is written out (lane `l` of a
//! `[f64; 4]` sums elements `l, l + 4, l + 8, ...`), and Rust neither
//! reassociates nor fuses floating-point operations, so the wider
//! instructions that [`wide`] picks change the speed, not the bits.
//!
//! The compiler vectorises these loops two lanes at a time, not four. Loops
//! written on explicit four-lane AVX2 vectors did the same sums in ~2% fewer
//! instructions of a 50-agent solve, all of it in the invariant monitors
//! (storage, `p . x`, the order extremes); not worth a second
//! implementation of every reduction.

use super::simd::wide;

/// `sum_i term(a_i, b_i)` for each of the `K` terms, over the common length
/// of `a` and `b`, in four running sums: lane `l` takes elements
/// `l, l + 4, l + 8, ...`, the last `n % 4` elements go into the first
/// lanes, then `(l0 + l1) + (l2 + l3)`. Call it inside [`wide`].
#[inline(always)]
fn sum4<const K: usize>(a: &[f64], b: &[f64], term: impl Fn(f64, f64) -> [f64; K]) -> [f64; K] {
    let n = a.len().min(b.len());
    let (ca, ra) = a[..n].as_chunks::<4>();
    let (cb, rb) = b[..n].as_chunks::<4>();
    let mut acc = [[0.0; 4]; K];
    let mut add = |lane: usize, x: f64, y: f64| {
        for (acc, t) in acc.iter_mut().zip(term(x, y)) {
            acc[lane] += t;
        }
    };
    for (xa, xb) in ca.iter().zip(cb) {
        for lane in 0..4 {
            add(lane, xa[lane], xb[lane]);
        }
    }
    for (lane, (&x, &y)) in ra.iter().zip(rb).enumerate() {
        add(lane, x, y);
    }
    acc.map(|[l0, l1, l2, l3]| (l0 + l1) + (l2 + l3))
}

/// `sum_i term(a_i, b_i)` in four partial sums ([`sum4`]'s order), on the
/// widest instructions the CPU has.
#[inline(always)]
pub(crate) fn zip_sum(a: &[f64], b: &[f64], term: impl Fn(f64, f64) -> f64) -> f64 {
    let [s] = wide(
        #[inline(always)]
        || sum4(a, b, |x, y| [term(x, y)]),
    );
    s
}

/// `sum_i v_i`.
#[inline(always)]
pub(crate) fn lane_sum(v: &[f64]) -> f64 {
    zip_sum(v, v, |x, _| x)
}

/// `(sum_i w_i x_i, sum_i |w_i x_i|)`: a weighted sum and the size of its
/// round-off.
#[inline(always)]
pub(crate) fn dot_and_scale(w: &[f64], x: &[f64]) -> [f64; 2] {
    wide(
        #[inline(always)]
        || {
            sum4(w, x, |w, x| {
                let p = w * x;
                [p, p.abs()]
            })
        },
    )
}

/// `(max_i v_i, min_i v_i)`, `(-inf, inf)` for an empty slice; NaNs are
/// skipped, as `f64::max` does (`max(x, hi)` keeps `hi` when `x` is NaN).
/// Four running extremes, lane `l` taking elements `l, l + 4, ...`.
pub(crate) fn extremes(v: &[f64]) -> (f64, f64) {
    wide(
        #[inline(always)]
        || {
            let (chunks, rest) = v.as_chunks::<4>();
            let mut hi = [f64::NEG_INFINITY; 4];
            let mut lo = [f64::INFINITY; 4];
            let mut see = |lane: usize, x: f64| {
                hi[lane] = if x > hi[lane] { x } else { hi[lane] };
                lo[lane] = if x < lo[lane] { x } else { lo[lane] };
            };
            for c in chunks {
                for lane in 0..4 {
                    see(lane, c[lane]);
                }
            }
            for (lane, &x) in rest.iter().enumerate() {
                see(lane, x);
            }
            (
                hi[0].max(hi[1]).max(hi[2].max(hi[3])),
                lo[0].min(lo[1]).min(lo[2].min(lo[3])),
            )
        },
    )
}

/// An exact sum of doubles and of products of two doubles, whatever their
/// order: a fixed-point accumulator wide enough for every finite product
/// (Kulisch's long accumulator).
///
/// Every term is an integer multiple of `2^BASE`, so the sum is an integer
/// held in 32-bit limbs (stored in `i64`, whose spare bits absorb the carries
/// of up to 2^30 terms between normalisations). Integer addition is exact
/// and commutative, so the accumulated value does not depend on the order of
/// the terms, and everything read from it (a rounded value, a mean, a
/// ratio) is the same to the last bit for every permutation. It cannot
/// overflow: the limbs reach 2^64 times the largest product.
#[derive(Clone)]
pub(crate) struct ExactSum {
    limbs: Vec<i64>,
    /// Terms added since the last carry propagation.
    pending: u32,
}

/// The weight of limb 0: the smallest product of two subnormals is 2^-2148.
const BASE: i32 = -2148;
/// Bits 0..4196 hold one product (2^1942 times a 106-bit mantissa); 64 more
/// bits for the count of terms, and a sign.
const LIMBS: usize = 134;
/// Carries are propagated after this many terms (each adds below 2^33 to a
/// limb, as a product's two halves may meet in one; an `i64` holds 2^63).
const FLUSH: u32 = 1 << 29;

/// `x = m 2^e` with `m < 2^53` (zero gives `m = 0`); `x` finite.
fn decompose(x: f64) -> (u64, i32) {
    let bits = x.to_bits();
    let exp = ((bits >> 52) & 0x7ff) as i32;
    let frac = bits & ((1 << 52) - 1);
    if exp == 0 {
        (frac, -1074)
    } else {
        (frac | (1 << 52), exp - 1075)
    }
}

impl Default for ExactSum {
    fn default() -> Self {
        Self::new()
    }
}

impl ExactSum {
    /// Zero.
    pub(crate) fn new() -> Self {
        ExactSum {
            limbs: vec![0; LIMBS],
            pending: 0,
        }
    }

    /// The exact sum of `x`.
    pub(crate) fn of(x: &[f64]) -> Self {
        let mut s = Self::new();
        for &v in x {
            s.add(v);
        }
        s
    }

    /// The exact sum `sum_i a_i b_i`.
    #[cfg(test)]
    pub(crate) fn dot(a: &[f64], b: &[f64]) -> Self {
        let mut s = Self::new();
        for (&u, &v) in a.iter().zip(b) {
            s.add_product(u, v);
        }
        s
    }

    /// Adds `x` exactly; a non-finite `x` is skipped (callers check
    /// finiteness first: it has no place in a fixed-point sum).
    pub(crate) fn add(&mut self, x: f64) {
        self.add_product(x, 1.0);
    }

    /// Adds `a b` exactly (no rounding, no overflow); non-finite factors are
    /// skipped as in [`ExactSum::add`].
    pub(crate) fn add_product(&mut self, a: f64, b: f64) {
        if !(a.is_finite() && b.is_finite()) {
            return;
        }
        let (ma, ea) = decompose(a);
        let (mb, eb) = decompose(b);
        let m = u128::from(ma) * u128::from(mb);
        if m == 0 {
            return;
        }
        let negative = a.is_sign_negative() != b.is_sign_negative();
        // ea + eb >= 2 * -1074 = BASE, so the shift is not negative.
        let shift = (ea + eb - BASE) as u32;
        self.add_shifted(m as u64, shift, negative);
        self.add_shifted((m >> 64) as u64, shift + 64, negative);
        self.pending += 1;
        if self.pending >= FLUSH {
            self.normalise();
        }
    }

    /// Adds `m 2^(BASE + shift)`, spread over the three limbs it touches.
    fn add_shifted(&mut self, m: u64, shift: u32, negative: bool) {
        if m == 0 {
            return;
        }
        let (k, b) = ((shift / 32) as usize, shift % 32);
        let v = u128::from(m) << b;
        for (j, limb) in self.limbs.iter_mut().skip(k).take(3).enumerate() {
            let part = ((v >> (32 * j)) & 0xffff_ffff) as i64;
            *limb += if negative { -part } else { part };
        }
    }

    /// Propagates carries: limbs below the top in `0..2^32`, the top one
    /// signed (the sign of the sum).
    fn normalise(&mut self) {
        let mut carry = 0i64;
        let last = self.limbs.len() - 1;
        for (k, limb) in self.limbs.iter_mut().enumerate() {
            let v = *limb + carry;
            if k == last {
                *limb = v;
            } else {
                carry = v >> 32;
                *limb = v - (carry << 32);
            }
        }
        self.pending = 0;
    }

    /// `(negative, m, e)` with `|sum| ~ m 2^e`: `m` holds the leading 64 to
    /// 96 bits, its lowest bit also set when any bit below was dropped (a
    /// sticky bit, enough for a correct rounding to 53 bits); `None` for 0.
    fn leading(&self) -> Option<(bool, u128, i32)> {
        let mut s = self.clone();
        s.normalise();
        let negative = s.limbs.last().is_some_and(|&t| t < 0);
        if negative {
            for limb in &mut s.limbs {
                *limb = -*limb;
            }
            s.normalise();
        }
        let top = s.limbs.iter().rposition(|&l| l != 0)?;
        let low = top.saturating_sub(2);
        let mut m = 0u128;
        for &l in s.limbs[low..=top].iter().rev() {
            m = (m << 32) | l as u128;
        }
        if s.limbs[..low].iter().any(|&l| l != 0) {
            m |= 1;
        }
        Some((negative, m, BASE + 32 * low as i32))
    }

    /// The sign of the sum, exactly.
    pub(crate) fn signum(&self) -> std::cmp::Ordering {
        match self.leading() {
            None => std::cmp::Ordering::Equal,
            Some((true, ..)) => std::cmp::Ordering::Less,
            Some((false, ..)) => std::cmp::Ordering::Greater,
        }
    }

    /// The sum rounded to the nearest double; `None` when it is beyond the
    /// doubles' range.
    pub(crate) fn value(&self) -> Option<f64> {
        match self.leading() {
            None => Some(0.0),
            Some((neg, m, e)) => round(neg, m, e),
        }
    }

    /// `sum / n` rounded to the nearest double (`None` for `n = 0`, or out
    /// of range): a mean without overflow, the same for every order.
    pub(crate) fn div_count(&self, n: u64) -> Option<f64> {
        if n == 0 {
            return None;
        }
        let Some((neg, m, e)) = self.leading() else {
            return Some(0.0);
        };
        // m << z has its top bit at 127; the quotient keeps at least
        // 127 - 64 = 63 bits, and the remainder goes into a sticky bit.
        let z = m.leading_zeros();
        let num = m << z;
        let d = u128::from(n);
        let q = num / d;
        let sticky = u128::from(num % d != 0);
        round(neg, q | sticky, e - z as i32)
    }

    /// `self / other`, from the leading bits of both (within two units in the
    /// last place of the exact ratio, and a function of the exact sums
    /// alone, hence the same for every order); `None` when `other` is 0 or
    /// the ratio is out of range.
    pub(crate) fn ratio(&self, other: &ExactSum) -> Option<f64> {
        let (nd, md, ed) = other.leading()?;
        let Some((nn, mn, en)) = self.leading() else {
            return Some(0.0);
        };
        let zn = mn.leading_zeros();
        let num = mn << zn;
        // The divisor's leading 64 bits (its sticky bit dropped with them).
        let drop = 64u32.saturating_sub(md.leading_zeros());
        let den = (md >> drop).max(1);
        let q = num / den;
        let sticky = u128::from(num % den != 0);
        round(nn != nd, q | sticky, en - zn as i32 - (ed + drop as i32))
    }
}

/// `(-1)^neg m 2^e` rounded to nearest, ties to even, where the lowest bit
/// of `m` may be a sticky bit (`m` has at least 55 significant bits when
/// any rounding happens); `None` beyond the largest double.
fn round(neg: bool, mut m: u128, mut e: i32) -> Option<f64> {
    if m == 0 {
        return Some(if neg { -0.0 } else { 0.0 });
    }
    // Far below the subnormals: fold the low bits into a sticky bit first,
    // so that the shift below stays under 128.
    while -1074 - e > 100 && m > 1 {
        m = (m >> 64) | u128::from(m & u128::from(u64::MAX) != 0);
        e += 64;
    }
    let bits = 128 - m.leading_zeros() as i32;
    let r = (bits - 53).max(-1074 - e);
    let q = if r > 0 {
        if r >= 128 {
            0
        } else {
            let q = m >> r;
            let rem = m & ((1u128 << r) - 1);
            let half = 1u128 << (r - 1);
            q + u128::from(rem > half || (rem == half && q & 1 == 1))
        }
    } else {
        m << (-r)
    };
    let e = e + r;
    // q <= 2^53; its value q 2^e is a double unless it is too large.
    let lead = e + 127 - q.leading_zeros() as i32;
    if q != 0 && lead > 1023 {
        return None;
    }
    let mut v = q as f64 * pow2(e.clamp(-1000, 1000));
    let mut rest = e - e.clamp(-1000, 1000);
    while rest != 0 {
        let step = rest.clamp(-1000, 1000);
        v *= pow2(step);
        rest -= step;
    }
    Some(if neg { -v } else { v })
}

/// `2^k` for `-1022 <= k <= 1023`.
fn pow2(k: i32) -> f64 {
    f64::from_bits(((k + 1023) as u64) << 52)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ode::linalg::simd::{is_wider, narrow};
    use crate::saturation::Saturation;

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
    #[test]
    fn sums_keep_their_documented_order() {
        // Terms of very different sizes, so that another order of the
        // additions (or a fused multiply-add) gives other bits.
        let mut d = crate::rng::Draw::new(5);
        let mut draw = || d.uniform_in(-1.0, 1.0) * 10f64.powi((d.below(17) as i32) - 8);
        let x: Vec<f64> = (0..45).map(|_| draw()).collect();
        let p: Vec<f64> = (0..45).map(|_| draw().abs()).collect();
        let sat = Saturation::symmetric(0.3).expect("valid level");
        // Lane i % 4 takes element i, then (l0 + l1) + (l2 + l3).
        let ordered = |n: usize, term: &dyn Fn(usize) -> f64| {
            let mut acc = [0.0; 4];
            for i in 0..n {
                acc[i % 4] += term(i);
            }
            ((acc[0] + acc[1]) + (acc[2] + acc[3])).to_bits()
        };
        for n in 0..x.len() {
            let (xs, ps) = (&x[..n], &p[..n]);
            let [dot, scale] = dot_and_scale(ps, xs);
            let got = [
                lane_sum(xs),
                dot,
                scale,
                sat.weighted_antiderivative_sum(None, xs),
                sat.weighted_antiderivative_sum(Some(ps), xs),
            ]
            .map(f64::to_bits);
            let want = [
                ordered(n, &|i| x[i]),
                ordered(n, &|i| p[i] * x[i]),
                ordered(n, &|i| (p[i] * x[i]).abs()),
                ordered(n, &|i| sat.antiderivative(i, x[i])),
                ordered(n, &|i| p[i] * sat.antiderivative(i, x[i])),
            ];
            assert_eq!(got, want, "n = {n}");
        }
    }

    /// `m 2^e` exactly (`m` below 2^53 in magnitude, `e` in the normal range).
    fn scaled(m: i64, e: i32) -> f64 {
        m as f64 * pow2(e)
    }

    #[test]
    fn exact_sums_do_not_overflow_or_lose_small_terms() {
        let big = [1.7e308, 1.7e308, -1.7e308, -1.7e308];
        assert_eq!(ExactSum::of(&big).value(), Some(0.0));
        assert_eq!(ExactSum::of(&[1.7e308, 1.7e308]).value(), None);
        assert_eq!(
            ExactSum::of(&[1.7e308, 1.7e308]).div_count(2),
            Some(1.7e308)
        );
        assert_eq!(ExactSum::of(&[f64::MAX; 5]).div_count(5), Some(f64::MAX));
        assert_eq!(ExactSum::of(&[1.0, 1e-300, -1.0]).value(), Some(1e-300));
        assert_eq!(ExactSum::of(&[1e300, 1.0, -1e300]).value(), Some(1.0));
        // Subnormals, and ties to even at the smallest one.
        let tiny = f64::from_bits(1);
        assert_eq!(ExactSum::of(&[tiny]).value(), Some(tiny));
        assert_eq!(ExactSum::of(&[tiny]).div_count(2), Some(0.0));
        assert_eq!(ExactSum::of(&[tiny; 3]).div_count(2), Some(2.0 * tiny));
        assert_eq!(ExactSum::of(&[-0.5, -0.25]).value(), Some(-0.75));
        assert_eq!(ExactSum::of(&[]).div_count(0), None);
        // Mean 1/3 rounds like the division of the exact sum.
        assert_eq!(ExactSum::of(&[1.0, 0.0, 0.0]).div_count(3), Some(1.0 / 3.0));
        assert_eq!(ExactSum::of(&[0.1, 0.2, 0.3]).div_count(3), Some(0.2));
        // A product of two tiny numbers is kept exactly, far below any double.
        let mut p = ExactSum::new();
        p.add_product(1e-300, 1e-300);
        assert_eq!(p.signum(), std::cmp::Ordering::Greater);
        assert_eq!(p.value(), Some(0.0));
        p.add_product(-1e-300, 1e-300);
        assert_eq!(p.signum(), std::cmp::Ordering::Equal);
        // Products of huge numbers too.
        let mut q = ExactSum::new();
        q.add_product(1e300, 1e300);
        q.add_product(-1e300, 1e300);
        q.add(3.0);
        assert_eq!(q.value(), Some(3.0));
        let w = ExactSum::of(&[0.25, 0.75]);
        assert_eq!(
            ExactSum::dot(&[0.25, 0.75], &[4.0, 8.0]).ratio(&w),
            Some(7.0)
        );
        assert_eq!(q.ratio(&ExactSum::new()), None);
    }

    #[test]
    fn exact_sum_rounds_correctly_against_integer_arithmetic() {
        let mut d = crate::rng::Draw::new(11);
        for trial in 0..2000 {
            let e = (trial % 37) * 50 - 900;
            let n = 1 + d.below(40);
            let m: Vec<i64> = (0..n)
                .map(|_| (d.uniform_in(-1.0, 1.0) * 9.0e15) as i64)
                .collect();
            let x: Vec<f64> = m.iter().map(|&m| scaled(m, e)).collect();
            let exact: i128 = m.iter().map(|&m| i128::from(m)).sum();
            // i128 -> f64 rounds to nearest, ties to even; 2^e scales exactly.
            let want = exact as f64 * pow2(e);
            assert_eq!(ExactSum::of(&x).value(), Some(want), "{x:?}");
            // The mean: the quotient with 60 more bits and a sticky bit for
            // the remainder, rounded once by the conversion.
            let big = exact.unsigned_abs() << 60;
            let (q, r) = (big / n as u128, big % n as u128);
            let q = if r != 0 { q | 1 } else { q };
            let want = (q as f64 * pow2(e - 60)).copysign(exact as f64);
            assert_eq!(ExactSum::of(&x).div_count(n as u64), Some(want), "{x:?}");
        }
    }

    proptest::proptest! {
        #[test]
        fn exact_sums_are_the_same_for_every_order(
            x in proptest::collection::vec(
                proptest::prop_oneof![
                    proptest::num::f64::NORMAL | proptest::num::f64::SUBNORMAL | proptest::num::f64::ZERO,
                    (-3.0f64..3.0),
                ],
                1..40,
            ),
            seed in 0u64..1000,
        ) {
            let mut y = x.clone();
            crate::rng::Draw::new(seed).shuffle(&mut y);
            let w: Vec<f64> = x.iter().map(|v| v.abs().min(1e10) + 0.5).collect();
            let mut wy = w.clone();
            crate::rng::Draw::new(seed).shuffle(&mut wy);
            let (a, b) = (ExactSum::of(&x), ExactSum::of(&y));
            let bits = |v: Option<f64>| v.map(f64::to_bits);
            proptest::prop_assert_eq!(bits(a.value()), bits(b.value()));
            proptest::prop_assert_eq!(bits(a.div_count(x.len() as u64)), bits(b.div_count(y.len() as u64)));
            proptest::prop_assert_eq!(a.signum(), b.signum());
            let (ra, rb) = (
                ExactSum::dot(&w, &x).ratio(&ExactSum::of(&w)),
                ExactSum::dot(&wy, &y).ratio(&ExactSum::of(&wy)),
            );
            proptest::prop_assert_eq!(bits(ra), bits(rb));
            // The mean of finite numbers is always a double, between the extremes.
            let mean = a.div_count(x.len() as u64).unwrap();
            let (hi, lo) = extremes(&x);
            proptest::prop_assert!(lo <= mean && mean <= hi);
        }
    }
}
