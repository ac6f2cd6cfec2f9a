//! The integrator's own errors: `ode` depends on nothing of graphs or
//! saturations, so its errors are its own. They are also the input errors
//! the rest of the crate raises (lengths, finiteness, parameters, options,
//! the memory budget, interrupts): the crate's error wraps them
//! (`Error::Ode`, converted with `?`).

use thiserror::Error;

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
    #[error("{what}[{index}] is not finite ({})", short_float(*value))]
    NonFinite {
        /// What was passed.
        what: &'static str,
        /// Index of the bad entry.
        index: usize,
        /// The value.
        value: f64,
    },
    /// An argument outside its domain (a span, a time).
    #[error(
        "invalid parameter {name} = {}: {}",
        short_numbers(value),
        short_numbers(why)
    )]
    BadParameter {
        /// Parameter name.
        name: &'static str,
        /// Its value, printed.
        value: String,
        /// What it must satisfy.
        why: String,
    },
    /// An option outside its domain.
    #[error(
        "invalid option {name} = {}: {}",
        short_numbers(value),
        short_numbers(why)
    )]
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
    /// An operation that does not apply (no dense output kept; a graph or
    /// model it does not serve).
    #[error("{}", short_numbers(.0))]
    NotApplicable(String),
    /// Storage sized by input that does not fit the memory budget.
    #[error("{}", budget_message(what, *bytes, *budget))]
    MemoryBudget {
        /// The argument whose size it follows from.
        what: String,
        /// The bytes it would need.
        bytes: usize,
        /// The budget.
        budget: usize,
    },
    /// A long computation stopped because its caller asked (Ctrl-C); see
    /// [`crate::ode::interrupt`].
    #[error("{what} was interrupted")]
    Interrupted {
        /// What was running.
        what: &'static str,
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

/// The message of a refused allocation of `bytes` for `what`: above the
/// memory `budget`, or (where the budget allowed it) refused by the
/// allocator, which is a different limit and says so.
pub fn budget_message(what: &str, bytes: usize, budget: usize) -> String {
    if bytes > budget {
        format!(
            "'{what}' would need {}, above the memory budget of {} (raise it with satcons.set_memory_budget, or use a smaller size)",
            bytes_text(bytes),
            bytes_text(budget)
        )
    } else {
        format!(
            "'{what}' would need {}, which the system could not allocate (within the memory budget of {}: the machine or the process has less memory; use a smaller size, or lower the budget with satcons.set_memory_budget to be refused up front)",
            bytes_text(bytes),
            bytes_text(budget)
        )
    }
}

/// A byte count for a message: the count and, from a KiB up, its size in
/// binary units (`160000800008 bytes (149.0 GiB)`). A count saturated at
/// `usize::MAX` (a product of sizes that overflowed) is no count a user
/// could act on, and says so.
///
/// ```
/// use satcons_core::limits::bytes_text;
/// assert_eq!(bytes_text(512), "512 bytes");
/// assert_eq!(bytes_text(3 << 30), "3221225472 bytes (3.0 GiB)");
/// ```
pub fn bytes_text(bytes: usize) -> String {
    if bytes == usize::MAX {
        return "more bytes than this machine can address (the size overflows)".into();
    }
    const UNITS: [&str; 6] = ["KiB", "MiB", "GiB", "TiB", "PiB", "EiB"];
    let mut size = bytes as f64;
    let mut unit = None;
    for u in UNITS {
        if size < 1024.0 {
            break;
        }
        size /= 1024.0;
        unit = Some(u);
    }
    match unit {
        Some(u) => format!("{bytes} bytes ({size:.1} {u})"),
        None => format!("{bytes} bytes"),
    }
}
/// `x` for a message: as Rust prints it where that is short, in scientific
/// notation where it would run to many digits (`1e308`, not 309 of them;
/// `1e-300`, not 300 zeros). Every digit that tells `x` apart is kept.
pub fn short_float(x: f64) -> String {
    let plain = x.to_string();
    if plain.len() <= 24 {
        plain
    } else {
        format!("{x:e}")
    }
}

/// `text` with every number written out to many digits (as Rust prints
/// `1e308` or `1e-300` in full) in scientific notation instead, so that a
/// message built from a value printed anywhere in the crate stays short.
pub fn short_numbers(text: &str) -> String {
    let b = text.as_bytes();
    let mut out = String::with_capacity(text.len());
    let mut k = 0;
    while k < b.len() {
        if b[k].is_ascii_digit() {
            let start = k;
            while k < b.len() && (b[k].is_ascii_digit() || b[k] == b'.') {
                k += 1;
            }
            let token = &text[start..k];
            match token.parse::<f64>() {
                Ok(x) if token.len() > 24 => out.push_str(&format!("{x:e}")),
                _ => out.push_str(token),
            }
        } else {
            let c = text[k..].chars().next().unwrap_or(' ');
            out.push(c);
            k += c.len_utf8();
        }
    }
    out
}
