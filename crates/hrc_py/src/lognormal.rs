//! Bindings of `hrc_core::lognormal`: `SigmaLognormal` (model and offline fit) and
//! `LognormalAdapter` (online adaptation, Algorithm 3 lines 8-15).

use hrc_core::error::checked_size;
use hrc_core::lognormal::{self as core, AdaptOptions, Adapter, AxisModel, FitOptions};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArrayDyn, PyArrayMethods};
use pyo3::prelude::*;

use crate::convert::{float_array, instance_arg, optional_real_arg, real_arg, Count, Triple};
use crate::errors::{IntoPy, InvalidArgumentError, NumericalError, ShapeError};

// `fit`'s text signature spells this default out
const _: () = assert!(
    core::DEFAULT_MAX_ITER == 30,
    "update the text_signature of fit"
);

/// (lower, upper) bound arrays.
type BoundsPair<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>);

/// Samples above which a fit runs with the GIL released.
const DETACH_SAMPLES: usize = 2_000;

/// A sigma-lognormal velocity model (eq. 5.1): one set of N components per axis.
#[pyclass(
    module = "hrc._core",
    frozen,
    name = "SigmaLognormal",
    skip_from_py_object
)]
#[derive(Clone)]
pub struct PySigmaLognormal {
    pub axes: Vec<AxisModel>,
    /// True when the model is of a 1-D velocity (params (N, 4), evaluate -> (T,)).
    pub scalar: bool,
    cost: Option<f64>,
    iterations: usize,
    initial: Option<Vec<Vec<f64>>>,
}

fn time_vector(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<f64>> {
    crate::convert::reject_bool_scalar(obj, what)?;
    if let Ok(v) = obj.extract::<f64>() {
        return Ok(vec![v]);
    }
    Ok(float_array(obj, what, &[1])?.data)
}

/// `initial_guesses`' log-time widths: a 1-D array-like of floats, read as every float array
/// argument is (pyo3's own list conversion raised its TypeError on text, outside hrc's errors).
fn sigmas_arg(obj: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
    Ok(float_array(obj, "sigmas", &[1])?.data)
}

fn check_finite(what: &str, v: &[f64]) -> PyResult<()> {
    hrc_core::error::ensure_finite(what, v).py()
}

/// Fails with `NumericalError` when a result computed from finite input is not finite: a
/// model whose amplitudes or shapes are extreme overflows (`D Λ` past 1e308, or two such
/// components of opposite sign giving `inf - inf = NaN`), which must not pass as a number.
fn check_output(what: &str, v: &[f64]) -> PyResult<()> {
    match v.iter().position(|x| !x.is_finite()) {
        None => Ok(()),
        Some(i) => Err(NumericalError::new_err(format!(
            "numerical failure: {what} overflows double precision ({} at index {i}); the \
             model's amplitudes or shapes are too extreme to evaluate",
            v[i]
        ))),
    }
}

impl PySigmaLognormal {
    fn n_components(&self) -> usize {
        self.axes.first().map(|a| a.len()).unwrap_or(0)
    }
}

#[pymethods]
impl PySigmaLognormal {
    /// A model from parameters (N, 4) (one axis) or (d, N, 4), columns (D, t0, mu, sigma).
    #[new]
    fn new(params: &Bound<'_, PyAny>) -> PyResult<Self> {
        let arr = float_array(params, "params", &[2, 3])?;
        let (d, n) = match arr.shape.as_slice() {
            [n, 4] => (1, *n),
            [d, n, 4] => (*d, *n),
            s => {
                return Err(ShapeError::new_err(format!(
                    "params: expected shape (N, 4) or (d, N, 4), got {s:?}"
                )))
            }
        };
        if n == 0 || d == 0 {
            return Err(ShapeError::new_err(
                "params: expected at least one axis and one component",
            ));
        }
        let axes = arr
            .data
            .chunks_exact(4 * n)
            .map(AxisModel::from_params)
            .collect::<Result<Vec<_>, _>>()
            .py()?;
        Ok(PySigmaLognormal {
            axes,
            scalar: arr.shape.len() == 2,
            cost: None,
            iterations: 0,
            initial: None,
        })
    }

    /// Offline fit (§5.3.2) of `n_components` lognormals per axis to velocity samples.
    ///
    /// `t` (T,) strictly increasing seconds; `v` (T,) or (T, d) m/s; `max_iter` the LM budget
    /// per axis (all starts; the default meets the 100 µs budget, 300 converges further).
    // text signatures spell defaults out: pyo3 shows `...` for a non-literal one
    #[staticmethod]
    #[pyo3(signature = (t, v, *, n_components=Count(3), n_starts=Count(3), max_iter=Count(core::DEFAULT_MAX_ITER)),
            text_signature = "(t, v, *, n_components=3, n_starts=3, max_iter=30)")]
    fn fit(
        py: Python<'_>,
        t: &Bound<'_, PyAny>,
        v: &Bound<'_, PyAny>,
        n_components: Count,
        n_starts: Count,
        max_iter: Count,
    ) -> PyResult<Self> {
        let (n_components, n_starts, max_iter) = (n_components.0, n_starts.0, max_iter.0);
        let t = float_array(t, "t", &[1])?.data;
        let v = float_array(v, "v", &[1, 2])?;
        let (rows, d) = match v.shape.as_slice() {
            [r] => (*r, 1),
            [r, d] => (*r, *d),
            _ => unreachable!("float_array checked the dimensions"),
        };
        if rows != t.len() {
            return Err(ShapeError::new_err(format!(
                "v: expected {} rows (one per time sample), got {rows}",
                t.len()
            )));
        }
        if d == 0 {
            return Err(ShapeError::new_err("v: expected at least one column"));
        }
        if max_iter == 0 {
            return Err(InvalidArgumentError::new_err(
                "invalid max_iter: must be at least 1",
            ));
        }
        let opts = FitOptions {
            n_components,
            max_iter,
            n_starts,
            ..FitOptions::default()
        };
        let cols: Vec<Vec<f64>> = (0..d)
            .map(|k| (0..rows).map(|i| v.data[i * d + k]).collect())
            .collect();
        let run = || -> Result<Vec<core::FitResult>, hrc_core::HrcError> {
            cols.iter().map(|c| core::fit_axis(&t, c, &opts)).collect()
        };
        let fits = if rows * d > DETACH_SAMPLES {
            py.detach(run)
        } else {
            run()
        }
        .py()?;
        // Each axis's cost is finite, but their sum overflows for velocities near 1e154.
        let cost: f64 = fits.iter().map(|f| f.cost).sum();
        if !cost.is_finite() {
            return Err(NumericalError::new_err(format!(
                "numerical failure: the fit's total cost over the {d} axes overflows double \
                 precision (velocities too large to fit)"
            )));
        }
        Ok(PySigmaLognormal {
            cost: Some(cost),
            iterations: fits.iter().map(|f| f.iterations).sum(),
            initial: Some(fits.iter().map(|f| f.initial.clone()).collect()),
            axes: fits.into_iter().map(|f| f.model).collect(),
            scalar: d == 1 && v.shape.len() == 1,
        })
    }

    /// Parameters (N, 4) or (d, N, 4), columns (D, t0, mu, sigma).
    #[getter]
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let flat: Vec<f64> = self.axes.iter().flat_map(|a| a.params()).collect();
        let n = self.n_components();
        let shape: Vec<usize> = if self.scalar {
            vec![n, 4]
        } else {
            vec![self.axes.len(), n, 4]
        };
        flat.into_pyarray(py).reshape(shape)
    }

    /// Final least-squares cost of the fit (sum over axes), None for a model built from params.
    #[getter]
    fn cost(&self) -> Option<f64> {
        self.cost
    }

    /// LM iterations of the fit (all axes and starts).
    #[getter]
    fn iterations(&self) -> usize {
        self.iterations
    }

    /// The starting point of the kept fit per axis, in internal parameters (d, 4N): see
    /// `fit_bounds`.
    #[getter]
    fn initial<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyArray2<f64>>>> {
        match &self.initial {
            None => Ok(None),
            Some(v) => {
                let w = v.first().map(|x| x.len()).unwrap_or(0);
                let flat: Vec<f64> = v.iter().flatten().copied().collect();
                Ok(Some(flat.into_pyarray(py).reshape([v.len(), w])?))
            }
        }
    }

    /// Number of components per axis.
    #[getter(n_components)]
    fn n_components_getter(&self) -> usize {
        self.n_components()
    }

    /// Number of axes (1 for a scalar model).
    #[getter]
    fn n_axes(&self) -> usize {
        self.axes.len()
    }

    /// Velocity at times `t`: (T,) for a scalar model, else (T, d).
    fn evaluate<'py>(
        &self,
        py: Python<'py>,
        t: &Bound<'_, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let t = time_vector(t, "t")?;
        check_finite("t", &t)?;
        let d = self.axes.len();
        let mut out =
            Vec::with_capacity(checked_size("t (times × axes of the output)", t.len(), d).py()?);
        for &s in &t {
            for a in &self.axes {
                out.push(a.velocity(s));
            }
        }
        check_output("velocity", &out)?;
        let shape: Vec<usize> = if self.scalar {
            vec![t.len()]
        } else {
            vec![t.len(), d]
        };
        out.into_pyarray(py).reshape(shape)
    }

    /// Displacement `∫_{t0}^{t1} v dt` in closed form: a float (scalar model) or (d,).
    fn displacement<'py>(
        &self,
        py: Python<'py>,
        #[pyo3(from_py_with = real_arg)] t0: f64,
        #[pyo3(from_py_with = real_arg)] t1: f64,
    ) -> PyResult<Py<PyAny>> {
        check_finite("t0, t1", &[t0, t1])?;
        let v: Vec<f64> = self.axes.iter().map(|a| a.displacement(t0, t1)).collect();
        check_output("displacement", &v)?;
        if self.scalar {
            Ok(v[0].into_pyobject(py)?.into_any().unbind())
        } else {
            Ok(PyArray1::from_vec(py, v).into_any().unbind())
        }
    }

    /// Jacobian of the velocity of axis `axis` w.r.t. (D, t0, mu, sigma) of each component:
    /// (T, 4N).
    #[pyo3(signature = (t, axis=Count(0)), text_signature = "($self, t, axis=0)")]
    fn jacobian<'py>(
        &self,
        py: Python<'py>,
        t: &Bound<'_, PyAny>,
        axis: Count,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let a = self.axis(axis.0)?;
        let t = time_vector(t, "t")?;
        check_finite("t", &t)?;
        let w = 4 * a.len();
        let mut out =
            vec![0.0; checked_size("t (times × columns of the Jacobian)", t.len(), w).py()?];
        for (s, row) in t.iter().zip(out.chunks_exact_mut(w)) {
            a.gradient_into(*s, row);
        }
        check_output("jacobian", &out)?;
        out.into_pyarray(py).reshape([t.len(), w])
    }

    /// Jacobian of the adapted velocity of axis `axis` w.r.t. beta = (C_s, t_s, D_s) per
    /// component (eqs. 5.2-5.4), at `beta` (3N,): (T, 3N).
    #[pyo3(signature = (t, beta, axis=Count(0)), text_signature = "($self, t, beta, axis=0)")]
    fn beta_jacobian<'py>(
        &self,
        py: Python<'py>,
        t: &Bound<'_, PyAny>,
        beta: &Bound<'_, PyAny>,
        axis: Count,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let a = self.axis(axis.0)?;
        let beta = self.check_beta(a, beta)?;
        let t = time_vector(t, "t")?;
        check_finite("t", &t)?;
        let w = 3 * a.len();
        let mut out =
            vec![0.0; checked_size("t (times × columns of the Jacobian)", t.len(), w).py()?];
        for (s, row) in t.iter().zip(out.chunks_exact_mut(w)) {
            a.beta_gradient_into(&beta, *s, row);
        }
        check_output("beta jacobian", &out)?;
        out.into_pyarray(py).reshape([t.len(), w])
    }

    /// The model adapted by beta (eqs. 5.2-5.4): (3N,) for a scalar model, else (d, 3N), a
    /// row (C_s, t_s, D_s) × N per axis.
    fn adapted(&self, beta: &Bound<'_, PyAny>) -> PyResult<Self> {
        let n3 = 3 * self.n_components();
        let d = self.axes.len();
        let expected = if self.scalar {
            format!("({n3},) for a scalar model")
        } else {
            format!("(d, 3N) = ({d}, {n3}) for a model of {d} axes")
        };
        let b = float_array(beta, "beta", &[1, 2]).map_err(|e| {
            if e.is_instance_of::<ShapeError>(beta.py()) {
                let why = e.value(beta.py()).to_string();
                ShapeError::new_err(format!("beta: expected shape {expected} ({why})"))
            } else {
                e
            }
        })?;
        // The shape, not only the count: a transposed (3N, d) beta (a column per axis) has as
        // many values and was read as rows, mixing the axes' factors.
        let ok = if self.scalar {
            b.shape == [n3]
        } else {
            b.shape == [d, n3]
        };
        if !ok {
            return Err(ShapeError::new_err(format!(
                "beta: expected shape {expected} (C_s, t_s, D_s per component), got {:?}",
                b.shape
            )));
        }
        let mut axes = Vec::new();
        for (a, bb) in self.axes.iter().zip(b.data.chunks_exact(n3)) {
            let bb = self.check_beta(a, &PyArray1::from_slice(beta.py(), bb).into_any())?;
            let ad = a.adapted(&bb);
            // C_s t0 + t_s, μ + ln C_s and D_s D can overflow for finite beta: a model with
            // infinite parameters evaluates to NaN.
            check_finite(
                "adapted parameters (D_s D, C_s t0 + t_s, mu + ln C_s)",
                &ad.params(),
            )?;
            axes.push(ad);
        }
        Ok(PySigmaLognormal {
            axes,
            scalar: self.scalar,
            cost: None,
            iterations: 0,
            initial: None,
        })
    }

    /// Box bounds (lower, upper), each (4N,), of the offline fit in its internal parameters
    /// (D, t0, w = mu + ln sigma, s = ln sigma) per component, for samples `(t, v)` of one axis.
    #[staticmethod]
    #[pyo3(signature = (t, v, n_components=Count(3)), text_signature = "(t, v, n_components=3)")]
    fn fit_bounds<'py>(
        py: Python<'py>,
        t: &Bound<'_, PyAny>,
        v: &Bound<'_, PyAny>,
        n_components: Count,
    ) -> PyResult<BoundsPair<'py>> {
        let n_components = n_components.0;
        let t = float_array(t, "t", &[1])?.data;
        let v = float_array(v, "v", &[1])?.data;
        core::validate_samples(&t, &v, n_components).py()?;
        let b = core::FitBounds::for_samples(&t, &v, n_components);
        Ok((
            PyArray1::from_vec(py, b.lower),
            PyArray1::from_vec(py, b.upper),
        ))
    }

    /// Peak-based starting points of the fit (internal parameters), one row per sigma: (k, 4N).
    #[staticmethod]
    #[pyo3(signature = (t, v, n_components=Count(3), sigmas=vec![0.3, 0.18, 0.5]),
            text_signature = "(t, v, n_components=3, sigmas=[0.3, 0.18, 0.5])")]
    fn initial_guesses<'py>(
        py: Python<'py>,
        t: &Bound<'_, PyAny>,
        v: &Bound<'_, PyAny>,
        n_components: Count,
        #[pyo3(from_py_with = sigmas_arg)] sigmas: Vec<f64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let n_components = n_components.0;
        let t = float_array(t, "t", &[1])?.data;
        let v = float_array(v, "v", &[1])?.data;
        core::validate_samples(&t, &v, n_components).py()?;
        check_finite("sigmas", &sigmas)?;
        let g = core::initial_guesses(&t, &v, n_components, &sigmas);
        let flat: Vec<f64> = g.iter().flatten().copied().collect();
        flat.into_pyarray(py).reshape([g.len(), 4 * n_components])
    }

    /// Internal fit parameters (4N,), (D, t0, w, s) per component, to model parameters (4N,),
    /// (D, t0, mu, sigma) per component (one axis: a row of `initial` or `initial_guesses`).
    #[staticmethod]
    fn from_internal<'py>(
        py: Python<'py>,
        q: &Bound<'_, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let q = float_array(q, "q", &[1])?.data;
        if q.len() % 4 != 0 || q.is_empty() {
            return Err(ShapeError::new_err(format!(
                "q: expected a non-empty multiple of 4 values, got {}",
                q.len()
            )));
        }
        check_finite("q", &q)?;
        let p = core::from_internal(&q);
        // sigma = exp(s) overflows for s > 709 and underflows to 0 below -745; mu = w - s can
        // overflow: the result must be a valid model.
        AxisModel::from_params(&p).py()?;
        Ok(PyArray1::from_vec(py, p))
    }

    fn __repr__(&self) -> String {
        format!(
            "SigmaLognormal(axes={}, n_components={}, cost={:?})",
            self.axes.len(),
            self.n_components(),
            self.cost
        )
    }
}

impl PySigmaLognormal {
    fn axis(&self, axis: usize) -> PyResult<&AxisModel> {
        self.axes.get(axis).ok_or_else(|| {
            InvalidArgumentError::new_err(format!(
                "invalid axis: expected 0..{}, got {axis}",
                self.axes.len()
            ))
        })
    }

    fn check_beta(&self, a: &AxisModel, beta: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
        let b = float_array(beta, "beta", &[1])?.data;
        if b.len() != 3 * a.len() {
            return Err(ShapeError::new_err(format!(
                "beta: expected {} values (C_s, t_s, D_s per component), got {}",
                3 * a.len(),
                b.len()
            )));
        }
        check_finite("beta", &b)?;
        if let Some(i) = b.chunks_exact(3).position(|c| c[0] <= 0.0) {
            return Err(InvalidArgumentError::new_err(format!(
                "invalid beta: C_s of component {i} must be > 0"
            )));
        }
        Ok(b)
    }
}

/// Online adaptation of a three-axis sigma-lognormal model (Algorithm 3, lines 8-15).
#[pyclass(module = "hrc._core", name = "LognormalAdapter", skip_from_py_object)]
#[derive(Clone)]
pub struct PyLognormalAdapter {
    inner: Adapter,
}

fn vec3(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<[f64; 3]> {
    let v = float_array(obj, what, &[1])?.data;
    if v.len() != 3 {
        return Err(ShapeError::new_err(format!(
            "{what}: expected 3 values (x, y, z), got {}",
            v.len()
        )));
    }
    check_finite(what, &v)?;
    Ok([v[0], v[1], v[2]])
}

#[pymethods]
impl PyLognormalAdapter {
    #[new]
    #[pyo3(signature = (model, *, lam=Triple([1.0, 10.0, 0.1]), lam_goal=Triple([100.0, 100.0, 1e-3]), gamma=Triple([1.0, 1.0, 0.01]), iters_sample=Count(1), iters_goal=Count(10), threshold=1e-4, horizon=10.0, prior=Triple([0.0, 0.0, 0.0]), threshold_fraction=0.0, goal_scale=1000.0, forget=1.0, distance_fraction=0.0),
            text_signature = "(model, *, lam=(1.0, 10.0, 0.1), lam_goal=(100.0, 100.0, 0.001), gamma=(1.0, 1.0, 0.01), iters_sample=1, iters_goal=10, threshold=0.0001, horizon=10.0, prior=(0.0, 0.0, 0.0), threshold_fraction=0.0, goal_scale=1000.0, forget=1.0, distance_fraction=0.0)")]
    #[allow(clippy::too_many_arguments)]
    fn new(
        #[pyo3(from_py_with = instance_arg::<PySigmaLognormal>)] model: PyRef<'_, PySigmaLognormal>,
        lam: Triple,
        lam_goal: Triple,
        gamma: Triple,
        iters_sample: Count,
        iters_goal: Count,
        #[pyo3(from_py_with = real_arg)] threshold: f64,
        #[pyo3(from_py_with = real_arg)] horizon: f64,
        prior: Triple,
        #[pyo3(from_py_with = real_arg)] threshold_fraction: f64,
        #[pyo3(from_py_with = real_arg)] goal_scale: f64,
        #[pyo3(from_py_with = real_arg)] forget: f64,
        #[pyo3(from_py_with = real_arg)] distance_fraction: f64,
    ) -> PyResult<Self> {
        if model.axes.len() != 3 {
            return Err(ShapeError::new_err(format!(
                "model: expected a three-axis SigmaLognormal, got {} axis/axes",
                model.axes.len()
            )));
        }
        let opts = AdaptOptions {
            lambda: lam.0,
            lambda_goal: lam_goal.0,
            gamma: gamma.0,
            iters_sample: iters_sample.0,
            iters_goal: iters_goal.0,
            threshold,
            horizon,
            prior: prior.0,
            threshold_fraction,
            goal_scale,
            forget,
            distance_fraction,
            ..AdaptOptions::default()
        };
        let axes = [
            model.axes[0].clone(),
            model.axes[1].clone(),
            model.axes[2].clone(),
        ];
        Ok(PyLognormalAdapter {
            inner: Adapter::new(axes, opts).py()?,
        })
    }

    /// Lines 8-10: update beta with the measured velocity `v` (3,) at time `t` (eqs. 5.5-5.7).
    fn update_sample(
        &mut self,
        #[pyo3(from_py_with = real_arg)] t: f64,
        v: &Bound<'_, PyAny>,
    ) -> PyResult<()> {
        check_finite("t", &[t])?;
        let v = vec3(v, "v")?;
        self.inner.update_sample(t, v);
        Ok(())
    }

    /// Lines 11-15: the goal-aware update (eqs. 5.8-5.13); returns t_f. `t_v`: the time the
    /// velocity `v` belongs to (default `t`; the midpoint of the last interval for a
    /// backward difference).
    #[pyo3(signature = (t, v, d_togo, t_v=None))]
    fn update_goal(
        &mut self,
        #[pyo3(from_py_with = real_arg)] t: f64,
        v: &Bound<'_, PyAny>,
        d_togo: &Bound<'_, PyAny>,
        #[pyo3(from_py_with = optional_real_arg)] t_v: Option<f64>,
    ) -> PyResult<f64> {
        let t_v = t_v.unwrap_or(t);
        check_finite("t", &[t, t_v])?;
        let v = vec3(v, "v")?;
        let d = vec3(d_togo, "d_togo")?;
        Ok(self.inner.update_goal_at(t, t_v, v, d))
    }

    /// Lines 8-15 in one call: the sample update (velocity `v` at `t_v`, default `t`), then
    /// (with `d_togo`) the goal update at the current time `t`; returns t_f.
    #[pyo3(signature = (t, v, d_togo=None, t_v=None))]
    fn step(
        &mut self,
        #[pyo3(from_py_with = real_arg)] t: f64,
        v: &Bound<'_, PyAny>,
        d_togo: Option<&Bound<'_, PyAny>>,
        #[pyo3(from_py_with = optional_real_arg)] t_v: Option<f64>,
    ) -> PyResult<f64> {
        let t_v = t_v.unwrap_or(t);
        check_finite("t", &[t, t_v])?;
        let v = vec3(v, "v")?;
        let d = d_togo.map(|d| vec3(d, "d_togo")).transpose()?;
        self.inner.update_sample(t_v, v);
        Ok(match d {
            Some(d) => self.inner.update_goal_at(t, t_v, v, d),
            None => self.inner.final_time(t),
        })
    }

    /// The stable zero crossing of the adapted speed after `t` (threshold, line 11).
    fn final_time(&self, #[pyo3(from_py_with = real_arg)] t: f64) -> PyResult<f64> {
        check_finite("t", &[t])?;
        Ok(self.inner.final_time(t))
    }

    /// Adapted velocity at times `t`: (T, 3).
    fn velocity<'py>(
        &self,
        py: Python<'py>,
        t: &Bound<'_, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let t = time_vector(t, "t")?;
        check_finite("t", &t)?;
        let flat: Vec<f64> = t.iter().flat_map(|&s| self.inner.velocity(s)).collect();
        check_output("velocity", &flat)?;
        flat.into_pyarray(py).reshape([t.len(), 3])
    }

    /// Adapted displacement from `a` to each time in `t`: (T, 3), closed form (line 17).
    fn displacement<'py>(
        &self,
        py: Python<'py>,
        #[pyo3(from_py_with = real_arg)] a: f64,
        t: &Bound<'_, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let t = time_vector(t, "t")?;
        check_finite("t", &t)?;
        check_finite("a", &[a])?;
        let flat: Vec<f64> = t
            .iter()
            .flat_map(|&s| self.inner.displacement(a, s))
            .collect();
        check_output("displacement", &flat)?;
        flat.into_pyarray(py).reshape([t.len(), 3])
    }

    /// The adaptation factors (3, 3N): (C_s, t_s, D_s) per component, per axis.
    #[getter]
    fn beta<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let n3 = self.inner.beta[0].len();
        let flat: Vec<f64> = self.inner.beta.iter().flatten().copied().collect();
        flat.into_pyarray(py).reshape([3, n3])
    }

    /// The current adapted model (three axes).
    fn model(&self) -> PySigmaLognormal {
        PySigmaLognormal {
            axes: (0..3)
                .map(|k| self.inner.axes[k].adapted(&self.inner.beta[k]))
                .collect(),
            scalar: false,
            cost: None,
            iterations: 0,
            initial: None,
        }
    }

    /// An independent copy of the whole adaptation state (a caller can try a step on it and
    /// keep the original if the step fails).
    fn copy(&self) -> Self {
        self.clone()
    }

    fn __copy__(&self) -> Self {
        self.clone()
    }

    fn __deepcopy__(&self, memo: &Bound<'_, PyAny>) -> Self {
        let _ = memo; // nothing shared to memoize: the copy owns all its state
        self.clone()
    }

    /// Back to the offline model (beta = identity).
    fn reset(&mut self) {
        self.inner.reset();
    }

    /// A new action of the same kind: keep beta, forget the samples' curvature (§5.4.6 H3).
    fn restart(&mut self) {
        self.inner.restart();
    }

    /// Sets the starting curvature of every axis from `info` (3, 3N, 3N), symmetric positive
    /// definite per axis (the prior information `r Σ⁻¹` of the factors).
    fn set_prior_info(&mut self, info: &Bound<'_, PyAny>) -> PyResult<()> {
        let n3 = self.inner.beta[0].len();
        let a = float_array(info, "info", &[3])?;
        if a.shape != [3, n3, n3] {
            return Err(ShapeError::new_err(format!(
                "info: expected shape (3, {n3}, {n3}), got {:?}",
                a.shape
            )));
        }
        // All three axes or none: a bad third axis must not leave the first two replaced.
        let mut next = self.inner.clone();
        for k in 0..3 {
            next.set_prior_info(k, &a.data[k * n3 * n3..(k + 1) * n3 * n3])
                .py()?;
        }
        self.inner = next;
        Ok(())
    }
}

/// Registers the lognormal bindings.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PySigmaLognormal>()?;
    m.add_class::<PyLognormalAdapter>()?;
    Ok(())
}
