//! Bindings of `hrc_core::safety`: `SafetyController` (SSA), `SeparationMonitor` (ISO/TS 15066),
//! `uncertainty_radii` and `safety_qp`.

use hrc_core::safety::distance::uncertainty_radii as core_radii;
use hrc_core::safety::ssa::{solve_qp, solve_qp_box, SafetyController, SsaConfig};
use hrc_core::safety::ssm::{SeparationMonitor, SsmConfig, SsmState};
use numpy::{IntoPyArray, PyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{flag_arg, float_array, instance_arg, real_arg};
use crate::errors::{IntoPy, ShapeError};
use crate::robot::{PyCapsules, PyDistanceResult, PyRobot};

/// Inflation radii k * sqrt(lambda_max) of each 3x3 diagonal block of X (3M, 3M) -> (M,).
#[pyfunction]
#[pyo3(signature = (covariance, k=2.0))]
fn uncertainty_radii<'py>(
    py: Python<'py>,
    covariance: &Bound<'_, PyAny>,
    #[pyo3(from_py_with = real_arg)] k: f64,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let a = float_array(covariance, "covariance", &[2])?;
    let (r, c) = (a.shape[0], a.shape[1]);
    if r != c || r % 3 != 0 || r == 0 {
        return Err(ShapeError::new_err(format!(
            "covariance: expected shape (3M, 3M), got ({r}, {c})"
        )));
    }
    Ok(core_radii(&a.data, r / 3, k).py()?.into_pyarray(py))
}

/// The SSA QP alone: min ½(u−u_ref)ᵀW(u−u_ref) s.t. A u ≤ b, |u| ≤ vmax -> (u, slack);
/// with `lower`, the box lower ≤ u ≤ vmax instead.
#[pyfunction]
#[pyo3(signature = (u_ref, a, b, vmax, weights=None, *, lower=None))]
#[allow(clippy::too_many_arguments)]
fn safety_qp<'py>(
    py: Python<'py>,
    u_ref: &Bound<'_, PyAny>,
    a: &Bound<'_, PyAny>,
    b: &Bound<'_, PyAny>,
    vmax: &Bound<'_, PyAny>,
    weights: Option<&Bound<'_, PyAny>>,
    lower: Option<&Bound<'_, PyAny>>,
) -> PyResult<(Bound<'py, PyArray1<f64>>, f64)> {
    let u = float_array(u_ref, "u_ref", &[1])?.data;
    let n = u.len();
    if n == 0 {
        return Err(ShapeError::new_err(
            "u_ref: expected at least one joint velocity, got none",
        ));
    }
    let am = float_array(a, "A", &[2])?;
    if am.shape[1] != n {
        return Err(ShapeError::new_err(format!(
            "A: expected shape (m, {n}), got {:?}",
            am.shape
        )));
    }
    let bv = float_array(b, "b", &[1])?.data;
    if bv.len() != am.shape[0] {
        return Err(ShapeError::new_err(format!(
            "b: expected {} values, got {}",
            am.shape[0],
            bv.len()
        )));
    }
    let vm = float_array(vmax, "vmax", &[1])?.data;
    let w = match weights {
        Some(w) => float_array(w, "weights", &[1])?.data,
        None => vec![1.0; n],
    };
    let rows: Vec<(Vec<f64>, f64)> = am
        .data
        .chunks_exact(n.max(1))
        .map(|r| r.to_vec())
        .zip(bv)
        .collect();
    let (x, s) = match lower {
        None => solve_qp(&u, &w, &rows, &vm),
        Some(l) => solve_qp_box(&u, &w, &rows, &float_array(l, "lower", &[1])?.data, &vm),
    }
    .py()?;
    Ok((x.into_pyarray(py), s))
}

/// The safe set algorithm (ref. [51]) on a robot's joint velocities.
#[pyclass(module = "hrc._core", frozen, name = "SafetyController")]
pub struct PySafetyController {
    inner: SafetyController,
}

#[pymethods]
impl PySafetyController {
    #[new]
    #[pyo3(signature = (robot, *, d_min=0.15, k_phi=0.2, eta=0.01, dt=0.05, weights=None, joint_limits=true))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        #[pyo3(from_py_with = instance_arg::<PyRobot>)] robot: PyRef<'_, PyRobot>,
        #[pyo3(from_py_with = real_arg)] d_min: f64,
        #[pyo3(from_py_with = real_arg)] k_phi: f64,
        #[pyo3(from_py_with = real_arg)] eta: f64,
        #[pyo3(from_py_with = real_arg)] dt: f64,
        weights: Option<&Bound<'_, PyAny>>,
        #[pyo3(from_py_with = flag_arg)] joint_limits: bool,
    ) -> PyResult<Self> {
        let weights = match weights {
            Some(w) => float_array(w, "weights", &[1])?.data,
            None => Vec::new(),
        };
        let cfg = SsaConfig {
            d_min,
            k_phi,
            eta,
            dt,
            weights,
            joint_limits,
        };
        Ok(PySafetyController {
            inner: SafetyController::new((*robot.inner).clone(), cfg).py()?,
        })
    }

    /// One step: returns (u (dof,), info dict with phi, distance, distance_rate, constraints,
    /// slack, modified, joint_limited). `v0`, `v1` (n, 3): velocities of the capsules' end points (m/s);
    /// None means a static human.
    #[pyo3(signature = (q, dq, u_ref, capsules, v0=None, v1=None))]
    #[allow(clippy::too_many_arguments)]
    fn step<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'_, PyAny>,
        dq: &Bound<'_, PyAny>,
        u_ref: &Bound<'_, PyAny>,
        #[pyo3(from_py_with = instance_arg::<PyCapsules>)] capsules: PyRef<'_, PyCapsules>,
        v0: Option<&Bound<'_, PyAny>>,
        v1: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<(Bound<'py, PyArray1<f64>>, Bound<'py, PyDict>)> {
        let n = capsules.inner.len();
        let vel = |v: Option<&Bound<'_, PyAny>>, what: &str| -> PyResult<Vec<f64>> {
            match v {
                None => Ok(vec![0.0; 3 * n]),
                Some(o) => Ok(float_array(o, what, &[1, 2])?.data),
            }
        };
        let (a0, a1) = (vel(v0, "v0")?, vel(v1, "v1")?);
        let (qv, dqv, ur) = (
            float_array(q, "q", &[1])?.data,
            float_array(dq, "dq", &[1])?.data,
            float_array(u_ref, "u_ref", &[1])?.data,
        );
        let s = self
            .inner
            .step(&qv, &dqv, &ur, &capsules.inner, &a0, &a1)
            .py()?;
        let d = PyDict::new(py);
        d.set_item("phi", s.phi)?;
        d.set_item("distance", s.distance)?;
        d.set_item("distance_rate", s.distance_rate)?;
        d.set_item("constraints", s.constraints)?;
        d.set_item("slack", s.slack)?;
        d.set_item("modified", s.modified)?;
        d.set_item("joint_limited", s.joint_limited)?;
        Ok((s.u.into_pyarray(py), d))
    }

    /// The distance result at q against `capsules`.
    fn distance(
        &self,
        q: &Bound<'_, PyAny>,
        #[pyo3(from_py_with = instance_arg::<PyCapsules>)] capsules: PyRef<'_, PyCapsules>,
    ) -> PyResult<PyDistanceResult> {
        let qv = float_array(q, "q", &[1])?.data;
        let r = self.inner.distance(&qv, &capsules.inner).py()?;
        Ok(PyDistanceResult::new(
            self.inner.robot(),
            &capsules.inner,
            r,
        ))
    }

    #[getter]
    fn d_min(&self) -> f64 {
        self.inner.config().d_min
    }
    #[getter]
    fn k_phi(&self) -> f64 {
        self.inner.config().k_phi
    }
    #[getter]
    fn eta(&self) -> f64 {
        self.inner.config().eta
    }
    #[getter]
    fn dt(&self) -> f64 {
        self.inner.config().dt
    }
    #[getter]
    fn joint_limits(&self) -> bool {
        self.inner.config().joint_limits
    }
    fn __repr__(&self) -> String {
        let c = self.inner.config();
        let limits = if c.joint_limits { "True" } else { "False" };
        format!(
            "SafetyController(d_min={}, k_phi={}, eta={}, dt={}, joint_limits={limits})",
            c.d_min, c.k_phi, c.eta, c.dt
        )
    }
}

/// ISO/TS 15066 speed-and-separation monitor.
#[pyclass(module = "hrc._core", frozen, name = "SeparationMonitor")]
pub struct PySeparationMonitor {
    inner: SeparationMonitor,
}

#[pymethods]
impl PySeparationMonitor {
    #[new]
    #[pyo3(signature = (*, human_speed=1.6, reaction_time=0.1, deceleration=5.0, intrusion=0.0, human_uncertainty=0.05, robot_uncertainty=0.01, stop_speed=0.01))]
    fn new(
        #[pyo3(from_py_with = real_arg)] human_speed: f64,
        #[pyo3(from_py_with = real_arg)] reaction_time: f64,
        #[pyo3(from_py_with = real_arg)] deceleration: f64,
        #[pyo3(from_py_with = real_arg)] intrusion: f64,
        #[pyo3(from_py_with = real_arg)] human_uncertainty: f64,
        #[pyo3(from_py_with = real_arg)] robot_uncertainty: f64,
        #[pyo3(from_py_with = real_arg)] stop_speed: f64,
    ) -> PyResult<Self> {
        let cfg = SsmConfig {
            human_speed,
            reaction_time,
            deceleration,
            intrusion,
            human_uncertainty,
            robot_uncertainty,
            stop_speed,
        };
        Ok(PySeparationMonitor {
            inner: SeparationMonitor::new(cfg).py()?,
        })
    }

    /// S_p (m) for robot speed v_r (m/s).
    fn protective_distance(&self, #[pyo3(from_py_with = real_arg)] v_r: f64) -> PyResult<f64> {
        self.inner.checked_protective_distance(v_r).py()
    }

    /// Largest allowed robot speed (m/s) at `separation` (m).
    fn speed_limit(&self, #[pyo3(from_py_with = real_arg)] separation: f64) -> PyResult<f64> {
        Ok(self.inner.evaluate(separation, 0.0).py()?.speed_limit)
    }

    /// {"state": "run"|"slow"|"stop", "protective_distance", "speed_limit", "scale"}.
    fn evaluate<'py>(
        &self,
        py: Python<'py>,
        #[pyo3(from_py_with = real_arg)] separation: f64,
        #[pyo3(from_py_with = real_arg)] robot_speed: f64,
    ) -> PyResult<Bound<'py, PyDict>> {
        let v = self.inner.evaluate(separation, robot_speed).py()?;
        let d = PyDict::new(py);
        d.set_item(
            "state",
            match v.state {
                SsmState::Run => "run",
                SsmState::Slow => "slow",
                SsmState::Stop => "stop",
            },
        )?;
        d.set_item("protective_distance", v.protective_distance)?;
        d.set_item("speed_limit", v.speed_limit)?;
        d.set_item("scale", v.scale)?;
        Ok(d)
    }

    #[getter]
    fn human_speed(&self) -> f64 {
        self.inner.config().human_speed
    }
    fn __repr__(&self) -> String {
        let c = self.inner.config();
        format!(
            "SeparationMonitor(human_speed={}, reaction_time={}, deceleration={})",
            c.human_speed, c.reaction_time, c.deceleration
        )
    }
}

/// Registers the safety bindings.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PySafetyController>()?;
    m.add_class::<PySeparationMonitor>()?;
    m.add_function(wrap_pyfunction!(uncertainty_radii, m)?)?;
    m.add_function(wrap_pyfunction!(safety_qp, m)?)?;
    Ok(())
}
