//! The libraries' errors as Python exceptions, with the libraries' messages (they name the key
//! at fault and what is allowed) and the front ends' advice: a failed contact case is advised
//! in keyword arguments ([`contact_precompute::hints`]), the simulator's failures as the
//! scenario keys ([`sim_core::io::hints`]).

use contact_precompute::ContactError;
use pyo3::exceptions::{PyKeyboardInterrupt, PyOSError, PyRuntimeError, PyValueError};
use pyo3::PyErr;
use sim_core::SimError;

pyo3::create_exception!(
    railmodal,
    TableError,
    PyValueError,
    "A contact table could not be read: damaged, truncated, not a table, or of a newer format."
);

pyo3::create_exception!(
    railmodal,
    SimulationError,
    pyo3::exceptions::PyRuntimeError,
    "The time integration failed (diverged); `.result` holds what was computed up to then."
);

/// A table error: the OS's refusals as `OSError`, everything else as [`TableError`].
pub fn table(e: tables::TableError) -> PyErr {
    let message = e.to_string();
    match innermost(&e) {
        tables::TableError::Io { error, .. } => os_error(error, message),
        _ => TableError::new_err(message),
    }
}

fn innermost(e: &tables::TableError) -> &tables::TableError {
    match e {
        tables::TableError::InFile { error, .. } => innermost(error),
        e => e,
    }
}

/// An OS error with the library's message, as the matching `OSError` subclass
/// (`FileNotFoundError`, `PermissionError`, ...).
fn os_error(error: &std::io::Error, message: String) -> PyErr {
    use std::io::ErrorKind;
    match error.kind() {
        ErrorKind::NotFound => pyo3::exceptions::PyFileNotFoundError::new_err(message),
        ErrorKind::PermissionDenied => pyo3::exceptions::PyPermissionError::new_err(message),
        _ => PyOSError::new_err(message),
    }
}

/// A contact-precompute error, with the advice for a failed case in Python's words (keyword
/// arguments, not flags: [`contact_precompute::hints`]).
pub fn contact(e: ContactError) -> PyErr {
    let message = contact_precompute::hints::render(&e, contact_precompute::hints::Front::Python);
    match e {
        ContactError::Table(e) => table(e),
        ContactError::Io { ref source, .. } => os_error(source, message),
        ContactError::Interrupted { .. } => PyKeyboardInterrupt::new_err(message),
        ContactError::SolverFailed { .. } | ContactError::BoxDidNotSettle { .. } => {
            PyRuntimeError::new_err(message)
        }
        ContactError::Plot(_) => PyRuntimeError::new_err(message),
        _ => PyValueError::new_err(message),
    }
}

/// A sim-core error.
pub fn sim(e: SimError) -> PyErr {
    match e {
        SimError::Io { ref source, .. } => os_error(source, e.to_string()),
        SimError::Diverged { .. } => SimulationError::new_err(e.to_string()),
        SimError::Interrupted { .. } => PyKeyboardInterrupt::new_err(e.to_string()),
        SimError::Plot(_) => PyRuntimeError::new_err(e.to_string()),
        // Input errors, and (as before they had their own variants) numerical and
        // integration failures, with the front end's advice for their kind.
        _ => PyValueError::new_err(sim_core::io::hints::render(&e)),
    }
}

/// A user error found by the bindings themselves.
pub fn invalid(what: &str, detail: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(format!("invalid {what}: {detail}"))
}
