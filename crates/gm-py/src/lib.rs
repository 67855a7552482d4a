//! Python bindings of gm-core: the native module `graspless._graspless`.

use pyo3::prelude::*;

/// The native module.
#[pymodule]
fn _graspless(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
