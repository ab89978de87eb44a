//! Bindings of `hrc_core::robot` (reserved for its issue).

use pyo3::prelude::*;

/// Registers the robot bindings.
pub fn register(_m: &Bound<'_, PyModule>) -> PyResult<()> {
    Ok(())
}
