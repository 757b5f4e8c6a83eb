//! Library errors and panics as Python exceptions.
//!
//! A `ValueError` carries the library's message, the line `flatsense` prints for the same
//! mistake (its last `caused by:` line); an error about a Python argument starts with the
//! argument's name. A scenario file that does not exist raises `FileNotFoundError`, and a panic
//! of the library is caught before it reaches Python and raised as `RuntimeError`.

use flatsense::Error;
use flatsense::scenario::ScenarioError;
use pyo3::PyErr;
use pyo3::exceptions::{PyFileNotFoundError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use std::any::Any;
use std::fmt::Display;
use std::panic::{AssertUnwindSafe, catch_unwind};

/// A `ValueError` with the library's message.
pub fn value_error(error: &impl Display) -> PyErr {
    PyValueError::new_err(error.to_string())
}

/// A `ValueError` about the Python argument `argument`: the library's message, after the
/// argument's name unless the message starts with it (`control_points[0]: ...`).
pub fn argument_error(argument: &str, error: &impl Display) -> PyErr {
    let message = error.to_string();
    if message.starts_with(argument) {
        PyValueError::new_err(message)
    } else {
        PyValueError::new_err(format!("{argument}: {message}"))
    }
}

/// The exception of a scenario that cannot be read or is not valid: `FileNotFoundError` when
/// the file does not exist, else `ValueError`.
pub fn scenario_error(error: &ScenarioError) -> PyErr {
    match error {
        ScenarioError::Io { path, .. } if is_missing(path) => PyFileNotFoundError::new_err(error.to_string()),
        other => value_error(other),
    }
}

/// The exception of a scenario whose Problem 1 cannot be built.
pub fn problem_error(error: &Error) -> PyErr {
    match error {
        Error::Scenario(scenario) => scenario_error(scenario),
        other => value_error(other),
    }
}

/// Whether nothing exists at `path`.
fn is_missing(path: &str) -> bool {
    matches!(std::fs::metadata(path), Err(e) if e.kind() == std::io::ErrorKind::NotFound)
}

/// Runs `work` without the GIL, so that other Python threads run meanwhile; a panic inside is
/// caught there and raised as `RuntimeError`.
pub fn detached<T: Send>(py: Python<'_>, work: impl FnOnce() -> T + Send) -> PyResult<T> {
    py.detach(|| catch_unwind(AssertUnwindSafe(work))).map_err(|payload| panic_error(payload.as_ref()))
}

/// The `RuntimeError` of a caught panic.
fn panic_error(payload: &(dyn Any + Send)) -> PyErr {
    let message = payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "a panic without a message".to_string());
    PyRuntimeError::new_err(format!("internal error in flatsense (a bug; please report it): {message}"))
}

/// Panics inside the library's boundary (`detached`), without the GIL: the tests' check that a
/// panic reaches Python as `RuntimeError` and the interpreter goes on. Not part of the API.
#[pyfunction]
pub fn _panic_inside(py: Python<'_>, message: String) -> PyResult<()> {
    detached(py, move || -> () { panic!("{message}") })
}
