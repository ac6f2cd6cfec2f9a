//! Ctrl-C inside the core: long calls run with the GIL released and a check
//! installed (`satcons_core::interrupt`) that looks at Python's signals. A
//! signal's exception (normally `KeyboardInterrupt`) is kept here until the
//! call returns, then raised; runs that stop this way keep what they computed.
//! The same check can report progress to a Python callable.

use std::cell::Cell;
use std::sync::Mutex;
use std::time::{Duration, Instant};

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

/// The least time between two progress reports.
const REPORT_EVERY: Duration = Duration::from_millis(100);

/// [`interruptible`], reporting progress: `report(t, t_end)` is called with
/// the latest time the core noted (`satcons_core::interrupt::note_progress`)
/// at most every [`REPORT_EVERY`], from the check that already looks for
/// Ctrl-C (so a run too short to be checked pays nothing). An exception
/// from `report` stops the run as Ctrl-C does, and is what [`take`] returns.
pub fn interruptible_reporting<T: Send>(
    py: Python<'_>,
    report: Option<Py<PyAny>>,
    t_end: f64,
    f: impl FnOnce() -> T + Send,
) -> T {
    let Some(report) = report else {
        return interruptible(py, f);
    };
    py.detach(move || {
        let last = Cell::new(Instant::now());
        let reported = Cell::new(f64::NAN);
        let check = move || {
            let due = last.get().elapsed() >= REPORT_EVERY;
            let t = satcons_core::interrupt::progress().filter(|&t| due && t != reported.get());
            Python::attach(|py| {
                let stop = |e: PyErr| {
                    *pending() = Some(e);
                    true
                };
                if let Err(e) = py.check_signals() {
                    return stop(e);
                }
                let Some(t) = t else { return false };
                last.set(Instant::now());
                reported.set(t);
                match report.call1(py, (t, t_end)) {
                    Ok(_) => false,
                    Err(e) => stop(e),
                }
            })
        };
        satcons_core::interrupt::with_check(check, f)
    })
}

/// The exception of the interrupt that stopped the last call, or a plain
/// `KeyboardInterrupt` naming `what`.
pub fn take(what: &str) -> PyErr {
    pending()
        .take()
        .unwrap_or_else(|| PyKeyboardInterrupt::new_err(format!("{what} was interrupted")))
}
