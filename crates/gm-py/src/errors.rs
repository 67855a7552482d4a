//! The exception tree and the one mapping from gm-core's errors to it.
//!
//! ```text
//! Exception
//!  └── GrasplessError
//!       ├── SceneError       bad scene (.field, .reason, .file, .location)
//!       ├── ArgumentError    bad query argument (.name, .reason)
//!       ├── PlanFileError    unreadable plan JSON (.path, .reason)
//!       └── InternalError    a bug: a panic caught at the boundary
//! ```
//!
//! A file that cannot be read raises the built-in `OSError` subclass for its
//! errno (`FileNotFoundError`, `PermissionError`, ...) with `.filename` set,
//! as `open()` does; a cancelled plan raises `KeyboardInterrupt`.

use std::panic::{AssertUnwindSafe, catch_unwind};

use gm_core::Error;
use pyo3::exceptions::{PyException, PyKeyboardInterrupt, PyOSError};
use pyo3::prelude::*;

pyo3::create_exception!(
    graspless,
    GrasplessError,
    PyException,
    "Base class of every error graspless raises (file errors are OSError, a cancelled plan is KeyboardInterrupt)."
);
pyo3::create_exception!(
    graspless,
    SceneError,
    GrasplessError,
    "The scene is malformed or inconsistent.\n\nAttributes: `field` (dotted path such as `state[0].theta.step`, or `\"\"`), `reason`, `file` (or None) and `location` ((line, column), 1-based, for TOML syntax errors, or None)."
);
pyo3::create_exception!(
    graspless,
    ArgumentError,
    GrasplessError,
    "A query argument (state name, coordinates, fingers, velocity, threads, solver) is wrong.\n\nAttributes: `name` (the argument) and `reason`."
);
pyo3::create_exception!(
    graspless,
    PlanFileError,
    GrasplessError,
    "Plan JSON that cannot be read.\n\nAttributes: `path` and `reason`."
);
pyo3::create_exception!(
    graspless,
    InternalError,
    GrasplessError,
    "A bug in graspless: the native code panicked. Please report it with the scene."
);

/// Builds the exception `T(message)` and sets `attrs` on it.
fn with_attributes<'py, T: pyo3::PyTypeInfo>(
    py: Python<'py>,
    message: String,
    attrs: &[(&str, Bound<'py, PyAny>)],
) -> PyErr {
    let err = PyErr::new::<T, _>(message);
    let value = err.value(py);
    for (name, v) in attrs {
        if let Err(e) = value.setattr(*name, v) {
            return e;
        }
    }
    err
}

/// The Python exception for a gm-core error: the one place errors are mapped.
pub fn to_py_err(py: Python<'_>, error: Error) -> PyErr {
    let message = error.to_string();
    let s = |text: &str| text.into_pyobject(py).map(Bound::into_any);
    let built = (|| -> PyResult<PyErr> {
        Ok(match error {
            Error::Scene(e) => with_attributes::<SceneError>(
                py,
                message,
                &[
                    ("field", s(&e.field)?),
                    ("reason", s(&e.reason)?),
                    ("file", e.file.into_pyobject(py)?.into_any()),
                    ("location", e.location.into_pyobject(py)?.into_any()),
                ],
            ),
            Error::Argument { name, reason } => with_attributes::<ArgumentError>(
                py,
                message,
                &[("name", s(&name)?), ("reason", s(&reason)?)],
            ),
            Error::PlanFile { path, reason } => with_attributes::<PlanFileError>(
                py,
                message,
                &[("path", s(&path)?), ("reason", s(&reason)?)],
            ),
            // OSError(errno, strerror, filename) picks the errno's subclass.
            Error::Io { path, source } => match source.raw_os_error() {
                Some(errno) => PyOSError::new_err((errno, source.to_string(), path)),
                None => PyOSError::new_err(message),
            },
            Error::Cancelled => PyKeyboardInterrupt::new_err(message),
        })
    })();
    built.unwrap_or_else(|e| e)
}

/// Runs `f`, mapping its error through [`to_py_err`] and a panic to
/// [`InternalError`], so that no panic crosses into Python.
pub fn guard<T>(py: Python<'_>, f: impl FnOnce() -> Result<T, Error>) -> PyResult<T> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(result) => result.map_err(|e| to_py_err(py, e)),
        Err(payload) => Err(internal_error(payload)),
    }
}

/// An [`InternalError`] for a caught panic's payload.
pub fn internal_error(payload: Box<dyn std::any::Any + Send>) -> PyErr {
    let what = payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".to_string());
    InternalError::new_err(format!("internal error (a bug in graspless): {what}"))
}

/// Adds the exception classes to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("GrasplessError", py.get_type::<GrasplessError>())?;
    m.add("SceneError", py.get_type::<SceneError>())?;
    m.add("ArgumentError", py.get_type::<ArgumentError>())?;
    m.add("PlanFileError", py.get_type::<PlanFileError>())?;
    m.add("InternalError", py.get_type::<InternalError>())?;
    Ok(())
}
