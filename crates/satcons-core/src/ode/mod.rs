//! A generic adaptive Dormand–Prince 5(4) integrator. It knows nothing of
//! graphs: a problem is anything that implements [`OdeSystem`].
//!
//! Method and defaults follow Hairer's DOPRI5 (Hairer, Nørsett & Wanner,
//! *Solving ODEs I*, 2nd ed., §II.4–II.6): FSAL stages, the PI (Lund)
//! controller, `hinit`, Shampine's 4th-order dense output and the
//! `h * lambda > 3.25` stiffness test. On top of it: exact stops at declared
//! breakpoints, optional location of declared kinks, and invariant monitors.
//!
//! # Kink location: measured, and off by default
//!
//! With [`Options::locate_kinks`] a step that crosses a declared kink (for a
//! saturation, `x_i = ±s_i`) is shortened to end at the crossing, found by
//! Illinois regula falsi on the dense output, so that no step straddles it.
//! Each located kink costs one shortened step (6 evaluations). Measured with
//! `benches/compare.py` on the performance issue's 50-agent network (networkx
//! G(50, 0.09), seed 42) over `t in [0, 50]`, error against scipy's DOP853 at
//! `1e-13` (`atol = rtol / 1000`; RHS evaluations / error):
//!
//! | case | rtol | plain | kinks located |
//! |---|---|---|---|
//! | homogeneous, consensus | 1e-6 | 2114 / 4.7e-7 | 3392 / 5.0e-7 |
//! | homogeneous, consensus | 1e-10 | 9188 / 3.3e-10 | 10412 / 1.6e-10 |
//! | homogeneous, no consensus | 1e-6 | 1886 / 9.4e-7 | 3044 / 1.5e-6 |
//! | homogeneous, no consensus | 1e-10 | 8024 / 5.5e-11 | 8918 / 2.2e-10 |
//! | heterogeneous, consensus | 1e-6 | 1868 / 1.7e-6 | 2498 / 1.2e-6 |
//! | heterogeneous, consensus | 1e-10 | 6290 / 5.5e-11 | 7034 / 9.6e-11 |
//! | heterogeneous, no consensus | 1e-6 | 1514 / 1.5e-6 | 2042 / 5.3e-7 |
//! | heterogeneous, no consensus | 1e-10 | 5234 / 1.5e-8 | 5732 / 2.0e-10 |
//!
//! For a given accuracy plain stepping is cheaper in three cases of four;
//! kink location pays where agents come to rest exactly on a kink (the
//! heterogeneous non-consensus case, whose limit is `x_i = s_min`): there the
//! plain error stops following the tolerance (1.5e-8 at `rtol = 1e-10`) while
//! located kinks keep it proportional. The default is therefore `false`;
//! turn it on when the limit sits on a saturation level and accuracy
//! matters. (`benches/compare.py` regenerates the comparison.)
//!
//! # Steady state
//!
//! With [`Options::steady_tol`] a run stops once the state can no longer
//! move by more than the tolerance, held for [`STEADY_HOLD`] accepted steps
//! in a row so that a passing zero of `x'` does not end it. What "can no
//! longer move" means is the system's to say
//! ([`OdeSystem::motion_bound`]): for a system that does not change with
//! time it is `||x'||_inf`; for a consensus network on a switching graph it
//! is the motion that any edge of any segment, at its largest weight, would
//! cause. That is sound because of the theory of time-varying graphs
//! (Theorem 4.1): only the edges that are active often enough (integral
//! connectivity) move the state, and each of them is in the bound, so a
//! state where none of them moves it is at rest for every segment to come,
//! whereas `x' = 0` at one instant (the active edge joins two agents that
//! already agree) says nothing about the next segment.
//!
//! ```
//! use satcons_core::ode::{solve, OdeSystem, Options};
//! struct Decay;
//! impl OdeSystem for Decay {
//!     fn dim(&self) -> usize { 1 }
//!     fn rhs(&self, _t: f64, x: &[f64], dx: &mut [f64]) { dx[0] = -x[0]; }
//! }
//! let opts = Options { rtol: 1e-9, atol: 1e-12, ..Options::default() };
//! let sol = solve(&Decay, (0.0, 1.0), &[1.0], &opts).unwrap();
//! assert!((sol.last()[0] - (-1.0f64).exp()).abs() < 1e-9);
//! assert!(sol.stats.nfev > 0 && sol.success());
//! ```

mod dopri5;
mod options;
mod settings;
mod solution;
mod system;
mod tableau;

pub use dopri5::{check_breakpoint_gap, solve, steady_floor, STEADY_HOLD};
pub use options::{Limits, Monitors, Options, Output, StepControl};
pub use settings::{Setting, SettingProblem};
pub use solution::{DenseOutput, Solution, Stats, StopReason};
pub use system::{LinearInvariant, OdeSystem};
