//! Python bindings of gm-core: the native module `graspless._graspless`,
//! re-exported by the `graspless` package.
//!
//! A thin layer: [`scene`] wraps `Scene`, [`stability`] the stability query,
//! [`plan`] the planner (GIL released, cancellable) and its `Plan`, [`report`]
//! what `gm check` prints as a `Check`; [`errors`]
//! maps gm-core's errors to the Python exception tree in one place.

use pyo3::prelude::*;

mod errors;
mod plan;
mod report;
mod scene;
mod stability;

/// Native part of graspless; import `graspless` instead.
#[pymodule]
fn _graspless(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<scene::Scene>()?;
    m.add_class::<stability::Stability>()?;
    m.add_class::<stability::Contacts>()?;
    m.add_class::<plan::Plan>()?;
    m.add_class::<report::Check>()?;
    m.add_function(wrap_pyfunction!(stability::stability, m)?)?;
    m.add_function(wrap_pyfunction!(plan::plan, m)?)?;
    m.add_function(wrap_pyfunction!(report::check, m)?)?;
    errors::register(m)?;
    Ok(())
}
