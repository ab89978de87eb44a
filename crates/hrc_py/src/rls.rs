//! Bindings of `hrc_core::rls`: `RlsPaa` and `MseePropagator`.

use hrc_core::rls::{check_covariance, KroneckerMsee, Msee, NoiseEstimate, RlsPaa};
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyBool;

use crate::convert::{float_array, instance_arg, optional_real_arg, real, real_arg, Count};
use crate::errors::IntoPy;

/// A 1-D float vector from any array-like (a 0-d scalar is refused by the length check later).
fn vector(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<f64>> {
    Ok(float_array(obj, what, &[1])?.data)
}

/// A square matrix (`n × n`) given as an array-like of shape (n, n).
fn square(obj: &Bound<'_, PyAny>, what: &str, n: usize) -> PyResult<Vec<f64>> {
    let arr = float_array(obj, what, &[2])?;
    if arr.shape != [n, n] {
        return Err(crate::errors::ShapeError::new_err(format!(
            "{what}: expected shape ({n}, {n}), got {:?}",
            arr.shape
        )));
    }
    Ok(arr.data)
}

fn matrix<'py>(
    py: Python<'py>,
    data: &[f64],
    rows: usize,
    cols: usize,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    PyArray1::from_slice(py, data).reshape([rows, cols])
}

/// RLS-PAA with forgetting for the last layer of the semi-adaptable network (eqs. 4.3–4.7).
/// (φ, Var(w), φ_next), converted.
type MseeArgs = (Vec<f64>, Vec<f64>, Option<Vec<f64>>);

/// The arguments the two MSEE forms share: the regressor, Var(w) (n_out, n_out) and the next
/// regressor, checked and converted.
fn msee_args(
    phi: &Bound<'_, PyAny>,
    noise: &Bound<'_, PyAny>,
    phi_next: Option<&Bound<'_, PyAny>>,
    n_out: usize,
) -> PyResult<MseeArgs> {
    let phi = vector(phi, "phi")?;
    let noise = square(noise, "noise", n_out)?;
    let phi_next = phi_next.map(|p| vector(p, "phi_next")).transpose()?;
    Ok((phi, noise, phi_next))
}

/// Two (n, n) matrices for Python.
fn matrix_pair<'py>(py: Python<'py>, a: &[f64], b: &[f64], n: usize) -> PyResult<MatrixPair<'py>> {
    Ok((matrix(py, a, n, n)?, matrix(py, b, n, n)?))
}

/// RLS-PAA with forgetting for x = (I ⊗ φᵀ) θ, the last layer of the semi-adaptable
/// network (eqs. 4.3–4.7). The gain F = I ⊗ P is kept as P (n_features, n_features).
///
/// Parameters
/// ----------
/// n_features, n_outputs
///     Feature length n_f (hidden width + bias) and output length n_out (3M).
/// forgetting
///     λ1 in (0, 1]. lambda2: λ2 in (0, 2]. init_gain: δ > 0, F₀ = δ I.
/// theta0
///     Initial θ, shape (n_outputs, n_features) (row o = column o of W) or flat; zero if None.
/// max_trace
///     Finite bound on tr P against wind-up (default n_features · init_gain): P is scaled
///     down to it. An ``init_gain`` whose default bound overflows (e.g. 1e308) is an
///     InvalidArgumentError naming ``init_gain``; pass ``max_trace`` to use such a gain.
///
/// Notes
/// -----
/// An update that would overflow (in θ, P, the gain or the error) raises
/// ``NumericalError`` and changes nothing, ``last_*`` included. Should rounding cost P its
/// positive definiteness (φᵀPφ < 0, possible only for gains around 1e16 relative to the
/// features), P is reset to F₀ = δ I before that update (covariance resetting; counted by
/// ``resets``).
#[pyclass(module = "hrc._core", name = "RlsPaa")]
pub struct PyRlsPaa {
    pub inner: RlsPaa,
}

#[pymethods]
impl PyRlsPaa {
    #[new]
    #[pyo3(signature = (n_features, n_outputs, *, forgetting=0.998, lambda2=1.0, init_gain=1000.0, theta0=None, max_trace=None))]
    fn new(
        n_features: Count,
        n_outputs: Count,
        #[pyo3(from_py_with = real_arg)] forgetting: f64,
        #[pyo3(from_py_with = real_arg)] lambda2: f64,
        #[pyo3(from_py_with = real_arg)] init_gain: f64,
        theta0: Option<&Bound<'_, PyAny>>,
        #[pyo3(from_py_with = optional_real_arg)] max_trace: Option<f64>,
    ) -> PyResult<Self> {
        let (n_features, n_outputs) = (n_features.0, n_outputs.0);
        let theta = theta0
            .map(|t| theta_arg(t, n_features, n_outputs))
            .transpose()?;
        let inner = RlsPaa::new(
            n_features,
            n_outputs,
            forgetting,
            lambda2,
            init_gain,
            theta.as_deref(),
            max_trace,
        )
        .py()?;
        Ok(Self { inner })
    }

    /// Choice 3 of §4.3.2 (λ1 = 1, λ2 = 0): the gain stays ``gain · I``.
    #[staticmethod]
    #[pyo3(signature = (n_features, n_outputs, *, gain, theta0=None))]
    fn constant_gain(
        n_features: Count,
        n_outputs: Count,
        #[pyo3(from_py_with = real_arg)] gain: f64,
        theta0: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let (n_features, n_outputs) = (n_features.0, n_outputs.0);
        let theta = theta0
            .map(|t| theta_arg(t, n_features, n_outputs))
            .transpose()?;
        let inner = RlsPaa::constant_gain(n_features, n_outputs, gain, theta.as_deref()).py()?;
        Ok(Self { inner })
    }

    /// The prediction Φθ̂ (4.4), shape (n_outputs,).
    fn predict<'py>(
        &self,
        py: Python<'py>,
        phi: &Bound<'_, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let phi = vector(phi, "phi")?;
        let out = self.inner.predict(&phi).py()?;
        Ok(PyArray1::from_vec(py, out))
    }

    /// One update on (regressor, measured target); returns the a-priori error (n_outputs,).
    fn update<'py>(
        &mut self,
        py: Python<'py>,
        phi: &Bound<'_, PyAny>,
        target: &Bound<'_, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let phi = vector(phi, "phi")?;
        let target = vector(target, "target")?;
        let err = self.inner.update(&phi, &target).py()?;
        Ok(PyArray1::from_slice(py, err))
    }

    /// θ as (n_outputs, n_features): row o is column o of the last-layer matrix W.
    #[getter]
    fn theta<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        matrix(
            py,
            self.inner.theta(),
            self.inner.n_outputs(),
            self.inner.n_features(),
        )
    }

    /// P (n_features, n_features); the full gain is F = I ⊗ P.
    #[getter]
    fn gain<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let n = self.inner.n_features();
        matrix(py, self.inner.gain(), n, n)
    }

    /// g = P φ of the last update (the gain of (4.6) is I ⊗ g).
    #[getter]
    fn last_gain_vector<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.inner.last_gain_vector())
    }

    /// dθ of the last update as (n_outputs, n_features).
    #[getter]
    fn last_dtheta<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        matrix(
            py,
            self.inner.last_dtheta(),
            self.inner.n_outputs(),
            self.inner.n_features(),
        )
    }

    #[getter]
    fn n_features(&self) -> usize {
        self.inner.n_features()
    }
    #[getter]
    fn n_outputs(&self) -> usize {
        self.inner.n_outputs()
    }
    #[getter]
    fn forgetting(&self) -> f64 {
        self.inner.forgetting()
    }
    #[getter]
    fn lambda2(&self) -> f64 {
        self.inner.lambda2()
    }
    #[getter]
    fn max_trace(&self) -> f64 {
        self.inner.max_trace()
    }
    #[getter]
    fn updates(&self) -> u64 {
        self.inner.updates()
    }
    #[getter]
    fn resets(&self) -> u64 {
        self.inner.resets()
    }

    fn __repr__(&self) -> String {
        format!(
            "RlsPaa(n_features={}, n_outputs={}, forgetting={}, lambda2={}, updates={})",
            self.inner.n_features(),
            self.inner.n_outputs(),
            self.inner.forgetting(),
            self.inner.lambda2(),
            self.inner.updates()
        )
    }
}

fn theta_arg(obj: &Bound<'_, PyAny>, n_f: usize, n_out: usize) -> PyResult<Vec<f64>> {
    let arr = float_array(obj, "theta0", &[1, 2])?;
    if arr.shape.len() == 2 && arr.shape != [n_out, n_f] {
        return Err(crate::errors::ShapeError::new_err(format!(
            "theta0: expected shape ({n_out}, {n_f}) or ({},), got {:?}",
            n_out * n_f,
            arr.shape
        )));
    }
    Ok(arr.data)
}

type MatrixPair<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>);

/// MSEE propagation of the parameters and the prediction (eqs. 4.8–4.11).
#[pyclass(module = "hrc._core", name = "MseePropagator")]
pub struct PyMsee {
    inner: Msee,
}

#[pymethods]
impl PyMsee {
    #[new]
    #[pyo3(signature = (n_features, n_outputs, *, window=Count(10)),
            text_signature = "(n_features, n_outputs, *, window=10)")]
    fn new(n_features: Count, n_outputs: Count, window: Count) -> PyResult<Self> {
        let (n_f, n_out) = (n_features.0, n_outputs.0);
        Ok(Self {
            inner: Msee::new(n_f, n_out, window.0).py()?,
        })
    }

    /// One step of (4.10)–(4.11) after ``rls.update(phi, ...)``; ``noise`` is Var(w)
    /// (n_outputs, n_outputs). Returns Φ X_θ̃θ̃ Φᵀ before the step (n_outputs, n_outputs).
    fn propagate<'py>(
        &mut self,
        py: Python<'py>,
        #[pyo3(from_py_with = instance_arg::<PyRlsPaa>)] rls: PyRef<'_, PyRlsPaa>,
        phi: &Bound<'_, PyAny>,
        noise: &Bound<'_, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let n_out = rls.inner.n_outputs();
        let phi = vector(phi, "phi")?;
        let noise = square(noise, "noise", n_out)?;
        let out = self.inner.propagate(&rls.inner, &phi, &noise).py()?;
        matrix(py, &out, n_out, n_out)
    }

    /// ``propagate`` fused with the parameter part of (4.8) for the next regressor: returns
    /// (Φ X_θ̃θ̃(k) Φᵀ, Φ_next X_θ̃θ̃(k+1) Φ_nextᵀ), both (n_outputs, n_outputs), in one pass.
    fn propagate_predict<'py>(
        &mut self,
        py: Python<'py>,
        #[pyo3(from_py_with = instance_arg::<PyRlsPaa>)] rls: PyRef<'_, PyRlsPaa>,
        phi: &Bound<'_, PyAny>,
        noise: &Bound<'_, PyAny>,
        phi_next: &Bound<'_, PyAny>,
    ) -> PyResult<MatrixPair<'py>> {
        let n_out = rls.inner.n_outputs();
        let (phi, noise, phi_next) = msee_args(phi, noise, Some(phi_next), n_out)?;
        let (used, next) = self
            .inner
            .propagate_and_predict(&rls.inner, &phi, &noise, phi_next.as_deref())
            .py()?;
        matrix_pair(py, &used, &next.unwrap_or_default(), n_out)
    }

    /// X_x̃x̃ = Φ X_θ̃θ̃ Φᵀ + Var(w) (4.8), (n_outputs, n_outputs).
    fn prediction_msee<'py>(
        &mut self,
        py: Python<'py>,
        phi: &Bound<'_, PyAny>,
        noise: &Bound<'_, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let n = self.inner.n_outputs();
        let (phi, noise, _) = msee_args(phi, noise, None, n)?;
        matrix(py, &self.inner.prediction_msee(&phi, &noise).py()?, n, n)
    }

    /// X_θ̃θ̃ (n, n), n = n_outputs · n_features.
    #[getter]
    fn param_msee<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let n = self.inner.param_bias().len();
        matrix(py, &self.inner.param_msee(), n, n)
    }

    /// E[θ̃] (n,).
    #[getter]
    fn param_bias<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.inner.param_bias())
    }

    /// δθ, the mean of the last n_w parameter changes (n,).
    #[getter]
    fn delta_theta<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.inner.delta_theta())
    }
}

/// MSEE (4.8)–(4.11) in Kronecker form X_θ̃θ̃ = V ⊗ Q + E Eᵀ (exact for a constant Var(w) = V).
#[pyclass(module = "hrc._core", name = "KroneckerMsee")]
pub struct PyKroneckerMsee {
    inner: KroneckerMsee,
}

#[pymethods]
impl PyKroneckerMsee {
    #[new]
    #[pyo3(signature = (n_features, n_outputs, *, window=Count(10)),
            text_signature = "(n_features, n_outputs, *, window=10)")]
    fn new(n_features: Count, n_outputs: Count, window: Count) -> PyResult<Self> {
        let (n_f, n_out) = (n_features.0, n_outputs.0);
        Ok(Self {
            inner: KroneckerMsee::new(n_f, n_out, window.0).py()?,
        })
    }

    /// As ``MseePropagator.propagate_predict``: (Φ X(k) Φᵀ, Φ_next X(k+1) Φ_nextᵀ) with
    /// X = noise ⊗ Q + E Eᵀ, both (n_outputs, n_outputs).
    fn propagate_predict<'py>(
        &mut self,
        py: Python<'py>,
        #[pyo3(from_py_with = instance_arg::<PyRlsPaa>)] rls: PyRef<'_, PyRlsPaa>,
        phi: &Bound<'_, PyAny>,
        noise: &Bound<'_, PyAny>,
        phi_next: &Bound<'_, PyAny>,
    ) -> PyResult<MatrixPair<'py>> {
        let n_out = rls.inner.n_outputs();
        let (phi, noise, phi_next) = msee_args(phi, noise, Some(phi_next), n_out)?;
        let (used, next) = self
            .inner
            .propagate_and_predict(&rls.inner, &phi, &noise, phi_next.as_deref())
            .py()?;
        matrix_pair(py, &used, &next.unwrap_or_default(), n_out)
    }

    /// X_x̃x̃ = Φ X_θ̃θ̃ Φᵀ + Var(w) (4.8), (n_outputs, n_outputs).
    fn prediction_msee<'py>(
        &mut self,
        py: Python<'py>,
        phi: &Bound<'_, PyAny>,
        noise: &Bound<'_, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let n = self.inner.n_outputs();
        let (phi, noise, _) = msee_args(phi, noise, None, n)?;
        matrix(py, &self.inner.prediction_msee(&phi, &noise).py()?, n, n)
    }

    /// X_θ̃θ̃ = noise ⊗ Q + E Eᵀ (n, n), n = n_outputs · n_features.
    fn param_msee<'py>(
        &self,
        py: Python<'py>,
        noise: &Bound<'_, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let n = self.inner.param_bias().len();
        let noise = square(noise, "noise", self.inner.n_outputs())?;
        matrix(py, &self.inner.param_msee(&noise).py()?, n, n)
    }

    /// Q (n_features, n_features).
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let n_f = self.inner.n_features();
        matrix(py, self.inner.q(), n_f, n_f)
    }

    /// E[θ̃] (n,).
    #[getter]
    fn param_bias<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.inner.param_bias())
    }
}

/// The Var(w) estimate of (4.8): EWMA of e eᵀ − Φ X_θ̃θ̃ Φᵀ, eigenvalues floored.
#[pyclass(module = "hrc._core", name = "NoiseEstimator")]
pub struct PyNoise {
    inner: NoiseEstimate,
}

#[pymethods]
impl PyNoise {
    #[new]
    #[pyo3(signature = (n, *, memory=0.98, init=None, floor=1e-8))]
    fn new(
        n: Count,
        #[pyo3(from_py_with = real_arg)] memory: f64,
        init: Option<&Bound<'_, PyAny>>,
        #[pyo3(from_py_with = real_arg)] floor: f64,
    ) -> PyResult<Self> {
        let n = n.0;
        // init: a scalar (init · I) or an (n, n) matrix; default 1e-4 · I. A number is read
        // by `real`, which refuses a bool (True was init = 1.0).
        let inner = match init {
            None => NoiseEstimate::new(n, memory, 1e-4, floor),
            Some(obj) if obj.extract::<f64>().is_ok() || obj.is_instance_of::<PyBool>() => {
                NoiseEstimate::new(n, memory, real(obj, "init")?, floor)
            }
            Some(obj) => NoiseEstimate::with_matrix(n, memory, &square(obj, "init", n)?, floor),
        };
        Ok(Self { inner: inner.py()? })
    }

    /// One a-priori error (n,) and the parameter part of its MSEE (n, n; symmetric PSD) or
    /// None (zeros); returns the new estimate (n, n).
    #[pyo3(signature = (error, param_part=None))]
    fn update<'py>(
        &mut self,
        py: Python<'py>,
        error: &Bound<'_, PyAny>,
        param_part: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let e = vector(error, "error")?;
        let n = e.len();
        // Φ X_θ̃θ̃ Φᵀ is a covariance: an asymmetric or indefinite one was symmetrized and
        // subtracted silently. (The predictors' own calls skip the check: theirs is built so.)
        let pp = match param_part {
            Some(obj) => {
                let pp = square(obj, "param_part", n)?;
                check_covariance("param_part", &pp, n).py()?;
                pp
            }
            None => vec![0.0; n * n],
        };
        let out = self.inner.update(&e, &pp).py()?;
        matrix(py, out, n, n)
    }

    /// The current estimate (n, n), eigenvalues floored.
    #[getter]
    fn value<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let v = self.inner.value();
        let n = (v.len() as f64).sqrt().round() as usize;
        matrix(py, v, n, n)
    }
}

/// Registers the rls bindings.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyRlsPaa>()?;
    m.add_class::<PyMsee>()?;
    m.add_class::<PyKroneckerMsee>()?;
    m.add_class::<PyNoise>()?;
    Ok(())
}
