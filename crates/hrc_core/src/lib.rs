//! hrc_core: the arithmetic of hrc, free of Python types so that `cargo test` needs no
//! libpython. Every public function that takes user input returns [`error::Result`].

pub mod dtw;
pub mod error;
pub mod lognormal;
pub mod plan;
pub mod rls;
pub mod robot;
pub mod safety;
pub mod task;

pub use error::{HrcError, Result};
