//! Core errors as Python exceptions: one hierarchy rooted at `SatconsError`
//! (a `ValueError`), reached through a newtype because the orphan rule forbids
//! `impl From<satcons_core::Error> for PyErr` here.

use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::PyErr;
use satcons_core::ode::Error as OdeError;
use satcons_core::Error;

create_exception!(
    satcons,
    SatconsError,
    PyValueError,
    "Base of every satcons error (a ValueError)."
);
create_exception!(
    satcons,
    GraphError,
    SatconsError,
    "A graph or schedule that cannot be built."
);
create_exception!(
    satcons,
    SaturationError,
    SatconsError,
    "Saturation parameters that are not valid."
);
create_exception!(
    satcons,
    StateError,
    SatconsError,
    "An initial state of the wrong length or with NaN/inf."
);
create_exception!(
    satcons,
    OptionError,
    SatconsError,
    "Integrator or sweep options that are not valid."
);
create_exception!(
    satcons,
    ScenarioError,
    SatconsError,
    "A scenario file with problems (all listed)."
);

/// A core error on its way to Python.
pub struct PyCoreError(pub Error);

impl From<Error> for PyCoreError {
    fn from(e: Error) -> Self {
        PyCoreError(e)
    }
}

impl From<satcons_core::ode::Error> for PyCoreError {
    fn from(e: satcons_core::ode::Error) -> Self {
        PyCoreError(e.into())
    }
}

impl From<PyCoreError> for PyErr {
    fn from(e: PyCoreError) -> PyErr {
        let msg = e.0.to_string();
        match e.0 {
            Error::Ode(OdeError::Interrupted { what }) => crate::interrupt::take(what),
            Error::Ode(OdeError::MemoryBudget { .. }) => SatconsError::new_err(msg),
            Error::File { .. } => ScenarioError::new_err(msg),
            Error::EmptyGraph
            | Error::EdgeOutOfRange { .. }
            | Error::SelfLoop { .. }
            | Error::DuplicateEdge { .. }
            | Error::BadWeight { .. }
            | Error::DegreeOverflow { .. }
            | Error::BadWeightLaw { .. }
            | Error::NotSymmetric { .. }
            | Error::Ode(OdeError::NotApplicable(_))
            | Error::TooLarge { .. } => GraphError::new_err(msg),
            Error::BadLevel { .. } | Error::BadBounds { .. } => SaturationError::new_err(msg),
            Error::Ode(OdeError::LengthMismatch { .. })
            | Error::Ode(OdeError::NonFinite { .. }) => StateError::new_err(msg),
            Error::Ode(OdeError::BadOption { .. }) => OptionError::new_err(msg),
            Error::Scenario(_) => ScenarioError::new_err(msg),
            Error::Ode(OdeError::BadShape(_)) | Error::Ode(OdeError::BadParameter { .. }) => {
                SatconsError::new_err(msg)
            }
            _ => SatconsError::new_err(msg),
        }
    }
}

/// `Result` whose error converts into a Python exception with `?`.
pub type CoreResult<T> = Result<T, PyCoreError>;

/// A `SatconsError` with this message.
pub fn satcons_err(msg: impl Into<String>) -> PyErr {
    SatconsError::new_err(msg.into())
}
