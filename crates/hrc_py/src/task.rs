//! Bindings of `hrc_core::task` (reserved for its issue).

use pyo3::prelude::*;

/// Registers the task bindings.
pub fn register(_m: &Bound<'_, PyModule>) -> PyResult<()> {
    Ok(())
}
