//! # satcons-core
//!
//! Consensus networks whose agents see each other through saturating
//! outputs (Lim & Ahn, *Consensus with Output Saturations*): graphs and
//! time-varying schedules, saturation nonlinearities, single- and
//! double-integrator models, an ODE integrator that knows nothing of graphs
//! (Dormand–Prince 5(4), Runge–Kutta–Chebyshev, RODAS and the exact linear
//! tail, switched automatically), invariant monitors, and the paper's theorems as
//! predictions.
//!
//! ```
//! use satcons_core::{graph::Graph, model::SingleIntegrator, saturation::Saturation};
//! use satcons_core::{ode::{solve, Options}, theory::predict};
//! let g = Graph::ring(6, 1).unwrap();
//! let m = SingleIntegrator::fixed(g, Saturation::symmetric(1.0).unwrap()).unwrap();
//! let x0 = [3.0, -2.0, 0.5, 1.0, -1.5, 0.2];
//! let p = predict(&m.clone().into(), &x0).unwrap();
//! assert_eq!(p.consensus, Some(true)); // |mean x0| = 0.0333 <= 1
//! let sol = solve(&m, (0.0, 60.0), &x0, &Options::default()).unwrap();
//! let c = p.decision_value.unwrap();
//! assert!(sol.last().iter().all(|x| (x - c).abs() < 1e-4));
//! ```
//!
//! Limits: the full Laplacian spectrum is dense and refused above
//! [`graph::DENSE_LIMIT`] agents; `lambda_2`, `lambda_max`, the smallest
//! eigenvalues and the directed left null vector go sparse for large graphs
//! (see [`spectra`]).

#![forbid(unsafe_code)]

pub mod batch;
pub mod convergence;
pub mod error;
#[doc(hidden)]
pub mod fuzzing;
pub mod generator;
pub mod graph;
pub mod horizon;
pub use ode::interrupt;
pub mod kernel;
pub mod limits;
pub mod model;
pub mod ode;
pub mod problems;
pub mod rng;
pub mod saturation;
pub mod scenario;
pub mod schedule;
use ode::linalg::simd;
pub mod spectra;
use ode::linalg::sums;
pub mod theory;
pub mod verdict;

pub use error::{Error, Result};
