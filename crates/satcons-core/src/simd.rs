//! Vector loops compiled for the widest instructions the CPU has.
//!
//! Release builds target baseline x86-64, whose SSE2 does two doubles per
//! instruction. [`wide`] runs a loop compiled a second time for AVX2 (four
//! per instruction) when the CPU has it, chosen at run time by `pulp`, which
//! keeps the `unsafe` of calling a `target_feature` function inside itself.
//! Only element-wise arithmetic and explicit lane sums go through here, and
//! Rust never fuses a multiply and an add on its own, so both versions give
//! the same bits (tested in `ode::dopri5`).
//!
//! Reductions with several running sums are another matter: the compiler
//! packs their lanes two at a time, or in the wrong pairs, however the loop
//! is written. [`Lanes`] spells the four lanes out: [`with_lanes`] runs a
//! [`LanesOp`] on AVX2 registers when the CPU has them and on plain arrays
//! otherwise, with the same operations in the same order, so the two again
//! give the same bits.

/// Runs `f`, compiled for AVX2 when the CPU has it. Pass a closure marked
/// `#[inline(always)]` holding a plain loop over slices: only what is
/// inlined into the dispatched function gets the wider instructions.
#[inline(always)]
pub(crate) fn wide<R>(f: impl FnOnce() -> R) -> R {
    #[cfg(test)]
    if NARROW.with(std::cell::Cell::get) {
        return f();
    }
    pulp::Arch::new().dispatch(f)
}

/// Four `f64` lanes and the operations the reductions need, lane by lane.
pub(crate) trait Lanes: Copy {
    /// Four lanes.
    type V: Copy;
    /// Every lane `x`.
    fn splat(self, x: f64) -> Self::V;
    /// Four consecutive elements.
    fn load(self, a: &[f64; 4]) -> Self::V;
    /// The lanes as an array.
    fn array(self, v: Self::V) -> [f64; 4];
    /// `a + b`.
    fn add(self, a: Self::V, b: Self::V) -> Self::V;
    /// `a - b`.
    fn sub(self, a: Self::V, b: Self::V) -> Self::V;
    /// `a * b`.
    fn mul(self, a: Self::V, b: Self::V) -> Self::V;
    /// `|a|`.
    fn abs(self, a: Self::V) -> Self::V;
    /// `if a > b { a } else { b }` (AVX's `max`: `b` when either is NaN).
    fn max(self, a: Self::V, b: Self::V) -> Self::V;
    /// `if a < b { a } else { b }` (AVX's `min`: `b` when either is NaN).
    fn min(self, a: Self::V, b: Self::V) -> Self::V;
}

/// A computation over [`Lanes`], run by [`with_lanes`].
pub(crate) trait LanesOp {
    /// What it returns.
    type Output;
    /// Runs it on `lanes`.
    fn run<L: Lanes>(self, lanes: L) -> Self::Output;
}

/// Runs `op` on AVX2 registers when the CPU has them, on arrays otherwise.
#[inline(always)]
pub(crate) fn with_lanes<Op: LanesOp>(op: Op) -> Op::Output {
    #[cfg(test)]
    if NARROW.with(std::cell::Cell::get) {
        return op.run(Portable);
    }
    #[cfg(target_arch = "x86_64")]
    if let Some(v3) = pulp::x86::V3::try_new() {
        struct Avx2<Op>(pulp::x86::V3, Op);
        impl<Op: LanesOp> pulp::NullaryFnOnce for Avx2<Op> {
            type Output = Op::Output;
            #[inline(always)]
            fn call(self) -> Op::Output {
                self.1.run(self.0)
            }
        }
        return v3.vectorize(Avx2(v3, op));
    }
    op.run(Portable)
}

/// [`Lanes`] as plain arrays, for any CPU.
#[derive(Clone, Copy)]
pub(crate) struct Portable;

impl Lanes for Portable {
    type V = [f64; 4];
    #[inline(always)]
    fn splat(self, x: f64) -> Self::V {
        [x; 4]
    }
    #[inline(always)]
    fn load(self, a: &[f64; 4]) -> Self::V {
        *a
    }
    #[inline(always)]
    fn array(self, v: Self::V) -> [f64; 4] {
        v
    }
    #[inline(always)]
    fn add(self, a: Self::V, b: Self::V) -> Self::V {
        std::array::from_fn(|l| a[l] + b[l])
    }
    #[inline(always)]
    fn sub(self, a: Self::V, b: Self::V) -> Self::V {
        std::array::from_fn(|l| a[l] - b[l])
    }
    #[inline(always)]
    fn mul(self, a: Self::V, b: Self::V) -> Self::V {
        std::array::from_fn(|l| a[l] * b[l])
    }
    #[inline(always)]
    fn abs(self, a: Self::V) -> Self::V {
        a.map(f64::abs)
    }
    #[inline(always)]
    fn max(self, a: Self::V, b: Self::V) -> Self::V {
        std::array::from_fn(|l| if a[l] > b[l] { a[l] } else { b[l] })
    }
    #[inline(always)]
    fn min(self, a: Self::V, b: Self::V) -> Self::V {
        std::array::from_fn(|l| if a[l] < b[l] { a[l] } else { b[l] })
    }
}

#[cfg(target_arch = "x86_64")]
impl Lanes for pulp::x86::V3 {
    type V = pulp::f64x4;
    #[inline(always)]
    fn splat(self, x: f64) -> Self::V {
        self.splat_f64x4(x)
    }
    #[inline(always)]
    fn load(self, a: &[f64; 4]) -> Self::V {
        pulp::f64x4(a[0], a[1], a[2], a[3])
    }
    #[inline(always)]
    fn array(self, v: Self::V) -> [f64; 4] {
        [v.0, v.1, v.2, v.3]
    }
    #[inline(always)]
    fn add(self, a: Self::V, b: Self::V) -> Self::V {
        self.add_f64x4(a, b)
    }
    #[inline(always)]
    fn sub(self, a: Self::V, b: Self::V) -> Self::V {
        self.sub_f64x4(a, b)
    }
    #[inline(always)]
    fn mul(self, a: Self::V, b: Self::V) -> Self::V {
        self.mul_f64x4(a, b)
    }
    #[inline(always)]
    fn abs(self, a: Self::V) -> Self::V {
        self.abs_f64x4(a)
    }
    #[inline(always)]
    fn max(self, a: Self::V, b: Self::V) -> Self::V {
        self.max_f64x4(a, b)
    }
    #[inline(always)]
    fn min(self, a: Self::V, b: Self::V) -> Self::V {
        self.min_f64x4(a, b)
    }
}

#[cfg(test)]
thread_local! {
    static NARROW: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Runs `f` with [`wide`] turned off on this thread (for tests comparing
/// the two).
#[cfg(test)]
pub(crate) fn narrow<R>(f: impl FnOnce() -> R) -> R {
    NARROW.with(|c| c.set(true));
    let r = f();
    NARROW.with(|c| c.set(false));
    r
}

/// Whether [`wide`] picks wider instructions than the build's baseline here.
#[cfg(test)]
pub(crate) fn is_wider() -> bool {
    !matches!(pulp::Arch::new(), pulp::Arch::Scalar)
}
