//! The crate's one error type.
//!
//! Every variant names what was wrong and where, so that a message can be
//! shown to a user as is (the Python layer maps each variant to an exception).

use thiserror::Error;

use crate::ode;
pub use crate::ode::error::{short_float, short_numbers};

/// Everything that can go wrong when building or simulating a network.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum Error {
    /// A graph or model with no agents.
    #[error("the graph has no agents (n = 0)")]
    EmptyGraph,
    /// An edge whose endpoint is not an agent.
    #[error("edge ({i}, {j}) is out of range for a graph of {n} agents")]
    EdgeOutOfRange {
        /// Listening agent.
        i: usize,
        /// Heard agent.
        j: usize,
        /// Number of agents.
        n: usize,
    },
    /// An edge from an agent to itself.
    #[error("edge ({i}, {i}) is a self-loop; agents do not listen to themselves")]
    SelfLoop {
        /// The agent.
        i: usize,
    },
    /// The same edge given twice.
    #[error("edge ({i}, {j}) is given more than once")]
    DuplicateEdge {
        /// Listening agent.
        i: usize,
        /// Heard agent.
        j: usize,
    },
    /// A weight that is zero, negative or not finite.
    #[error("weight {} on edge ({i}, {j}) is not a positive finite number", short_float(*weight))]
    BadWeight {
        /// Listening agent.
        i: usize,
        /// Heard agent.
        j: usize,
        /// The offending weight.
        weight: f64,
    },
    /// Weights whose sum at one agent (its degree) leaves the model without
    /// a finite time scale: the Laplacian's spectrum lies in
    /// `[0, 2 max_i d_i]`, the bound every step size and stiffness estimate
    /// starts from ([`crate::graph::DEGREE_HEADROOM`]).
    #[error(
        "the weights agent {i} listens with sum to {degree:e}, too large for the bounds built \
         on it (up to 8 d_{i}) to be finite numbers; scale the weights down (and time up by the \
         same factor)"
    )]
    DegreeOverflow {
        /// The agent.
        i: usize,
        /// Its weighted degree `sum_j a_ij`.
        degree: f64,
    },
    /// A time-varying weight law that becomes negative or is not finite.
    #[error("weight law on edge ({i}, {j}) in segment {segment} {why}")]
    BadWeightLaw {
        /// Segment index.
        segment: usize,
        /// Listening agent.
        i: usize,
        /// Heard agent.
        j: usize,
        /// What is wrong with it.
        why: String,
    },
    /// An undirected graph built from a matrix that is not symmetric.
    #[error(
        "the adjacency is not symmetric at ({i}, {j}): {a_ij} != {a_ji}; pass directed = true"
    )]
    NotSymmetric {
        /// Row.
        i: usize,
        /// Column.
        j: usize,
        /// `a_ij`.
        a_ij: f64,
        /// `a_ji`.
        a_ji: f64,
    },
    /// A saturation level that is not positive and finite.
    #[error("saturation level s[{index}] = {} must be positive and finite", short_float(*value))]
    BadLevel {
        /// Agent index.
        index: usize,
        /// The level.
        value: f64,
    },
    /// An asymmetric saturation with `lo >= hi`.
    #[error("asymmetric saturation of agent {index} needs lo < hi, got lo = {}, hi = {}", short_float(*lo), short_float(*hi))]
    BadBounds {
        /// Agent index.
        index: usize,
        /// Lower bound.
        lo: f64,
        /// Upper bound.
        hi: f64,
    },
    /// A computation that is not supported at this size.
    #[error("{what} is not supported for n = {n} (limit {limit})")]
    TooLarge {
        /// The computation.
        what: &'static str,
        /// The size asked for.
        n: usize,
        /// The largest supported size.
        limit: usize,
    },
    /// A file that may not or cannot be read.
    #[error("file '{path}': {why}")]
    File {
        /// The path as given.
        path: String,
        /// Why it is refused.
        why: String,
    },
    /// What the integrator's layer reports and the rest of the crate raises
    /// too: empty systems, lengths, non-finite values, parameters and
    /// options outside their domain, bad shapes, operations that do not
    /// apply, the memory budget and interrupts ([`ode::Error`], with its
    /// message).
    #[error(transparent)]
    Ode(#[from] ode::Error),
    /// A scenario file that cannot be used; every problem is listed.
    #[error("scenario has {} problem(s):\n{}", .0.len(), .0.iter().map(|p| format!("  - {p}")).collect::<Vec<_>>().join("\n"))]
    Scenario(Vec<String>),
}

/// Result with the crate's [`enum@Error`].
pub type Result<T> = std::result::Result<T, Error>;

/// Checks that every entry of `x` is finite (the integrator's check, in the
/// crate's error).
pub(crate) fn check_finite(what: &'static str, x: &[f64]) -> Result<()> {
    ode::error::check_finite(what, x).map_err(Error::from)
}

/// Checks that `x` has `expected` entries (the integrator's check, in the
/// crate's error).
pub(crate) fn check_len(what: &'static str, got: usize, expected: usize) -> Result<()> {
    ode::error::check_len(what, got, expected).map_err(Error::from)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_numbers_are_written_short() {
        assert_eq!(short_float(1e308), "1e308");
        assert_eq!(short_float(-1e-300), "-1e-300");
        assert_eq!(short_float(0.5), "0.5");
        let e = Error::Ode(ode::Error::BadParameter {
            name: "t_span",
            value: format!("(0, {})", -1e308),
            why: format!("ends at {} before it starts", 1e-300),
        });
        assert_eq!(
            e.to_string(),
            "invalid parameter t_span = (0, -1e308): ends at 1e-300 before it starts"
        );
        assert_eq!(
            short_numbers("k = 12, p = 0.25 (edge 3)"),
            "k = 12, p = 0.25 (edge 3)"
        );
    }
}
