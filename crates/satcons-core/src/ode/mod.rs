//! A generic adaptive Dormand–Prince 5(4) integrator. It knows nothing of
//! graphs: a problem is anything that implements [`OdeSystem`].
//!
//! Method and defaults follow Hairer's DOPRI5 (Hairer, Nørsett & Wanner,
//! *Solving ODEs I*, 2nd ed., §II.4–II.6): FSAL stages, the PI (Lund)
//! controller, `hinit`, Shampine's 4th-order dense output and the
//! `h * lambda > 3.25` stiffness test. On top of it: exact stops at declared
//! breakpoints, optional location of declared kinks, and invariant monitors.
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
mod solution;
mod system;
mod tableau;

pub use dopri5::solve;
pub use options::Options;
pub use solution::{DenseOutput, Solution, Stats, StopReason};
pub use system::{LinearInvariant, OdeSystem};
