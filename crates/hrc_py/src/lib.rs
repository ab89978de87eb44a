//! hrc._core: the Python face of hrc_core. Bindings only: argument checks, conversion, GIL
//! release on long calls and error mapping; one file per core module.

use pyo3::prelude::*;

mod convert;
mod dtw;
mod errors;
mod lognormal;
mod plan;
mod rls;
mod robot;
mod safety;
mod task;

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    errors::register(m)?;
    dtw::register(m)?;
    plan::register(m)?;
    rls::register(m)?;
    lognormal::register(m)?;
    robot::register(m)?;
    safety::register(m)?;
    task::register(m)?;
    Ok(())
}
