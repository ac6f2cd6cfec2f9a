//! Ctrl-C inside the core: long calls run with the GIL released and a check
//! installed (`satcons_core::interrupt`) that looks at Python's signals. A
//! signal's exception (normally `KeyboardInterrupt`) is kept here until the
//! call returns, then raised; runs that stop this way keep what they computed.

use std::sync::Mutex;

use pyo3::exceptions::PyKeyboardInterrupt;
use pyo3::prelude::*;

/// The exception raised by the last signal handler seen by a check.
static PENDING: Mutex<Option<PyErr>> = Mutex::new(None);

fn pending() -> std::sync::MutexGuard<'static, Option<PyErr>> {
    PENDING.lock().unwrap_or_else(|p| p.into_inner())
}

/// Runs Python's signal handlers; `true` when one raised (the exception is
/// kept for [`take`]).
fn signalled() -> bool {
    Python::attach(|py| match py.check_signals() {
        Ok(()) => false,
        Err(e) => {
            *pending() = Some(e);
            true
        }
    })
}

/// Runs `f` without the GIL, stoppable by Ctrl-C.
pub fn interruptible<T: Send>(py: Python<'_>, f: impl FnOnce() -> T + Send) -> T {
    py.detach(|| satcons_core::interrupt::with_check(signalled, f))
}

/// The exception of the interrupt that stopped the last call, or a plain
/// `KeyboardInterrupt` naming `what`.
pub fn take(what: &str) -> PyErr {
    pending()
        .take()
        .unwrap_or_else(|| PyKeyboardInterrupt::new_err(format!("{what} was interrupted")))
}
