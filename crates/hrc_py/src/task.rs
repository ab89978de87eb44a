//! Bindings of `hrc_core::task`: `solve_separation` (the separation MILP, eq. 6.1).

use hrc_core::task;
use pyo3::prelude::*;

use crate::convert::{float_array, integers, real};
use crate::errors::IntoPy;

/// Indices from any sequence of non-negative integers (not bools, see [`integers`]).
fn indices(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<usize>> {
    integers(
        obj,
        what,
        "a sequence of non-negative integer subtask indices",
    )
}

/// The exact optimum of the separation MILP (6.1): the completion time `t` of the planning
/// horizon and the human's assignment vector `x_h` (list of bool; the robot's is its negation).
#[pyfunction]
#[pyo3(signature = (t1, t2, t_o, *, forbid_human=None, forbid_robot=None))]
fn solve_separation(
    py: Python<'_>,
    t1: &Bound<'_, PyAny>,
    t2: &Bound<'_, PyAny>,
    t_o: &Bound<'_, PyAny>,
    forbid_human: Option<&Bound<'_, PyAny>>,
    forbid_robot: Option<&Bound<'_, PyAny>>,
) -> PyResult<(f64, Vec<bool>)> {
    let a = float_array(t1, "t1", &[1])?.data;
    let b = float_array(t2, "t2", &[1])?.data;
    let t_o = real(t_o, "t_o (s)")?;
    let fh = match forbid_human {
        Some(o) => indices(o, "forbid_human")?,
        None => Vec::new(),
    };
    let fr = match forbid_robot {
        Some(o) => indices(o, "forbid_robot")?,
        None => Vec::new(),
    };
    // Microseconds for k <= 20: not worth releasing the GIL; large horizons take longer.
    let s = if a.len() > 24 {
        py.detach(|| task::solve_separation(&a, &b, t_o, &fh, &fr))
            .py()?
    } else {
        task::solve_separation(&a, &b, t_o, &fh, &fr).py()?
    };
    Ok((s.makespan, s.human))
}

/// Registers the task bindings.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(solve_separation, m)?)?;
    Ok(())
}
