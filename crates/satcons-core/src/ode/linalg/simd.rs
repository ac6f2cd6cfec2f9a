//! Vector loops compiled for the widest instructions the CPU has.
//!
//! Release builds target baseline x86-64, whose SSE2 does two doubles per
//! instruction. [`wide`] runs a loop compiled a second time for AVX2 (four
//! per instruction) when the CPU has it, chosen at run time by `pulp`, which
//! keeps the `unsafe` of calling a `target_feature` function inside itself.
//! Only element-wise arithmetic and explicit lane sums go through here, and
//! Rust never fuses a multiply and an add on its own, so both versions give
//! the same bits (tested in `ode::dopri5` and `sums`). Reductions keep
//! their order the same way: `crate::sums` writes its four partial sums out
//! as `[f64; 4]` accumulators.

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
