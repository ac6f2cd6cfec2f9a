//! The memory budget, as the rest of the crate uses it: the budget itself
//! and the arithmetic on bytes are the integrator's ([`crate::ode::limits`],
//! which documents how the default is derived); the fallible helpers here
//! report in the crate's [`Error`].

use crate::ode::limits as ode_limits;
pub use crate::ode::limits::{
    available, budget, bytes, bytes_text, default_budget, is_user_set, set_budget,
};

use crate::error::{Error, Result};

/// [`crate::ode::limits::check`] in the crate's error.
///
/// # Errors
/// [`crate::ode::Error::MemoryBudget`] naming `what`, the bytes and the budget.
pub fn check(what: &str, bytes: usize) -> Result<()> {
    ode_limits::check(what, bytes).map_err(Error::from)
}

/// [`crate::ode::limits::vec_of`] in the crate's error.
///
/// # Errors
/// [`crate::ode::Error::MemoryBudget`] when it does not fit.
pub fn vec_of<T: Clone>(what: &str, count: usize, value: T) -> Result<Vec<T>> {
    ode_limits::vec_of(what, count, value).map_err(Error::from)
}

/// [`crate::ode::limits::with_capacity`] in the crate's error.
///
/// # Errors
/// [`crate::ode::Error::MemoryBudget`] when it does not fit.
pub fn with_capacity<T>(what: &str, count: usize) -> Result<Vec<T>> {
    ode_limits::with_capacity(what, count).map_err(Error::from)
}

/// [`crate::ode::limits::try_reserve`] in the crate's error.
///
/// # Errors
/// [`crate::ode::Error::MemoryBudget`] when it does not fit.
pub fn try_reserve<T>(what: &str, v: &mut Vec<T>, additional: usize) -> Result<()> {
    ode_limits::try_reserve(what, v, additional).map_err(Error::from)
}
