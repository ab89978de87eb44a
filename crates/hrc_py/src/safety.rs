//! Bindings of `hrc_core::safety` (reserved for its issue).

use pyo3::prelude::*;

/// Registers the safety bindings.
pub fn register(_m: &Bound<'_, PyModule>) -> PyResult<()> {
    Ok(())
}
