//! Bindings of `hrc_core::lognormal` (reserved for its issue).

use pyo3::prelude::*;

/// Registers the lognormal bindings.
pub fn register(_m: &Bound<'_, PyModule>) -> PyResult<()> {
    Ok(())
}
