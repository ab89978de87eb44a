//! Bindings of `hrc_core::rls` (reserved for its issue).

use pyo3::prelude::*;

/// Registers the rls bindings.
pub fn register(_m: &Bound<'_, PyModule>) -> PyResult<()> {
    Ok(())
}
