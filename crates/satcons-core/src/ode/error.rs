//! The integrator's own errors, so that `ode` depends on nothing of graphs
//! or saturations. They convert into the crate's [`crate::Error`] variant
//! for variant (with `?`), with the same fields and messages.

use thiserror::Error;

use crate::limits::bytes_text;

/// What can go wrong when setting up or reading an integration.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum Error {
    /// A system with no components.
    #[error("the system has no components (dim = 0)")]
    EmptySystem,
    /// A vector of the wrong length.
    #[error("{what} has length {got}, expected {expected}")]
    LengthMismatch {
        /// What was passed.
        what: &'static str,
        /// Its length.
        got: usize,
        /// The length it must have.
        expected: usize,
    },
    /// A NaN or infinity in an input vector.
    #[error("{what}[{index}] is not finite ({value})")]
    NonFinite {
        /// What was passed.
        what: &'static str,
        /// Index of the bad entry.
        index: usize,
        /// The value.
        value: f64,
    },
    /// An argument outside its domain (a span, a time).
    #[error("invalid parameter {name} = {value}: {why}")]
    BadParameter {
        /// Parameter name.
        name: &'static str,
        /// Its value, printed.
        value: String,
        /// What it must satisfy.
        why: String,
    },
    /// An option outside its domain.
    #[error("invalid option {name} = {value}: {why}")]
    BadOption {
        /// Option name.
        name: &'static str,
        /// Its value, printed.
        value: String,
        /// What it must satisfy.
        why: String,
    },
    /// Dense-output arrays that do not fit together.
    #[error("bad matrix shape: {0}")]
    BadShape(String),
    /// An operation the solution cannot do (no dense output kept).
    #[error("{0}")]
    NotApplicable(String),
    /// Storage sized by input that does not fit the memory budget.
    #[error("'{what}' would need {}, above the memory budget of {}", bytes_text(*bytes), bytes_text(*budget))]
    MemoryBudget {
        /// The argument whose size it follows from.
        what: String,
        /// The bytes it would need.
        bytes: usize,
        /// The budget.
        budget: usize,
    },
}

/// Result with the integrator's [`enum@Error`].
pub type Result<T> = std::result::Result<T, Error>;

/// Checks that every entry of `x` is finite.
pub(crate) fn check_finite(what: &'static str, x: &[f64]) -> Result<()> {
    match x.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(Error::NonFinite {
            what,
            index,
            value: x.get(index).copied().unwrap_or(f64::NAN),
        }),
        None => Ok(()),
    }
}

/// Checks that a vector of `got` entries has `expected`.
pub(crate) fn check_len(what: &'static str, got: usize, expected: usize) -> Result<()> {
    if got == expected {
        return Ok(());
    }
    Err(Error::LengthMismatch {
        what,
        got,
        expected,
    })
}

/// The memory helpers of [`crate::limits`] report in the crate's error; their
/// one error, a budget exceeded, is this module's `MemoryBudget`.
impl From<crate::Error> for Error {
    fn from(e: crate::Error) -> Self {
        match e {
            crate::Error::MemoryBudget {
                what,
                bytes,
                budget,
            } => Error::MemoryBudget {
                what,
                bytes,
                budget,
            },
            other => Error::NotApplicable(other.to_string()),
        }
    }
}

impl From<Error> for crate::Error {
    fn from(e: Error) -> Self {
        match e {
            Error::EmptySystem => crate::Error::EmptySystem,
            Error::LengthMismatch {
                what,
                got,
                expected,
            } => crate::Error::LengthMismatch {
                what,
                got,
                expected,
            },
            Error::NonFinite { what, index, value } => {
                crate::Error::NonFinite { what, index, value }
            }
            Error::BadParameter { name, value, why } => {
                crate::Error::BadParameter { name, value, why }
            }
            Error::BadOption { name, value, why } => crate::Error::BadOption { name, value, why },
            Error::BadShape(s) => crate::Error::BadShape(s),
            Error::NotApplicable(s) => crate::Error::NotApplicable(s),
            Error::MemoryBudget {
                what,
                bytes,
                budget,
            } => crate::Error::MemoryBudget {
                what,
                bytes,
                budget,
            },
        }
    }
}
