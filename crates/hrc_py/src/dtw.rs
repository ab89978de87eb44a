//! Bindings of `hrc_core::dtw`: `dtw`, `oedtw`, `OpenEndDtw`, `DtwResult`.

use hrc_core::dtw::{self as core, DtwOptions, SampleRef, Series, StepPattern};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;

use crate::convert::{
    flag_arg, float_array, float_vector, labels, optional_text_arg, saturating_count, text_arg,
    FloatArray,
};
use crate::errors::{IntoPy, InvalidArgumentError, ShapeError, UnknownNameError};

/// Above this many cells a batch alignment runs with the GIL released.
const DETACH_CELLS: usize = 200_000;

/// The default step pattern, as in dtw-python.
const SYMMETRIC2: &str = "symmetric2";

const METRICS: [&str; 3] = ["euclidean", "mismatch", "precomputed"];

#[derive(Clone, Copy, PartialEq)]
enum Metric {
    Euclidean,
    Mismatch,
    Precomputed,
}

fn parse_metric(metric: Option<&str>) -> PyResult<Metric> {
    match metric {
        None | Some("euclidean") => Ok(Metric::Euclidean),
        Some("mismatch") => Ok(Metric::Mismatch),
        Some("precomputed") => Ok(Metric::Precomputed),
        Some(other) => Err(UnknownNameError::new_err(format!(
            "unknown metric '{other}'; expected one of: None, {}",
            METRICS.join(", ")
        ))),
    }
}

fn parse_window(window: Option<&Bound<'_, PyAny>>) -> PyResult<Option<usize>> {
    window
        .map(|w| saturating_count(w, "window", "a half-width >= 0 or None"))
        .transpose()
}

fn parse_step(name: &str) -> PyResult<StepPattern> {
    StepPattern::parse(name).py()
}

/// An owned series converted from Python.
fn series(obj: &Bound<'_, PyAny>, what: &str, metric: Metric) -> PyResult<Series> {
    match metric {
        Metric::Mismatch => Ok(Series::Labels(labels(obj, what)?)),
        _ => {
            let FloatArray { data, shape } = float_array(obj, what, &[1, 2])?;
            Ok(if shape.len() == 1 {
                Series::Scalar(data)
            } else {
                Series::Vector {
                    data,
                    dim: shape[1],
                }
            })
        }
    }
}

/// The result of an alignment.
#[pyclass(module = "hrc._core", frozen, name = "DtwResult")]
pub struct PyDtwResult {
    /// Normalized distance (the raw one for symmetric1).
    #[pyo3(get)]
    distance: f64,
    /// Accumulated cost at the end cell.
    #[pyo3(get)]
    raw: f64,
    /// 0-based reference index j* where the alignment ends.
    #[pyo3(get)]
    end: usize,
    row: Vec<f64>,
    path: Option<Vec<(usize, usize)>>,
}

#[pymethods]
impl PyDtwResult {
    /// The normalized last row (m,), NaN where no path reaches.
    #[getter]
    fn row<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.row)
    }

    /// The warping path (L, 2) of (query, reference) indices, or None if not requested.
    #[getter]
    fn path<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyArray2<i64>>>> {
        match &self.path {
            None => Ok(None),
            Some(p) => {
                let flat: Vec<i64> = p.iter().flat_map(|&(i, j)| [i as i64, j as i64]).collect();
                Ok(Some(flat.into_pyarray(py).reshape([p.len(), 2])?))
            }
        }
    }

    fn __repr__(&self) -> String {
        format!(
            "DtwResult(distance={}, raw={}, end={}, len(row)={})",
            self.distance,
            self.raw,
            self.end,
            self.row.len()
        )
    }
}

impl From<core::DtwResult> for PyDtwResult {
    fn from(r: core::DtwResult) -> Self {
        PyDtwResult {
            distance: r.distance,
            raw: r.raw,
            end: r.end,
            row: r.row,
            path: r.path,
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn align(
    py: Python<'_>,
    query: &Bound<'_, PyAny>,
    reference: Option<&Bound<'_, PyAny>>,
    step_pattern: &str,
    metric: Option<&str>,
    window: Option<&Bound<'_, PyAny>>,
    path: bool,
    open_end: bool,
) -> PyResult<PyDtwResult> {
    let window = parse_window(window)?;
    let opts = DtwOptions {
        step: parse_step(step_pattern)?,
        window,
        open_end,
        path,
    };
    let metric = parse_metric(metric)?;
    if metric == Metric::Precomputed {
        if reference.is_some() {
            return Err(InvalidArgumentError::new_err(
                "metric='precomputed' takes the (n, m) cost matrix as query and reference=None",
            ));
        }
        let FloatArray { data, shape } = float_array(query, "cost matrix", &[2])?;
        let (n, m) = (shape[0], shape[1]);
        let run = move || core::dtw_cost_matrix(&data, n, m, opts);
        let r = if n * m > DETACH_CELLS {
            py.detach(run)
        } else {
            run()
        };
        return r.py().map(Into::into);
    }
    let reference = reference.ok_or_else(|| {
        ShapeError::new_err(
            "reference: expected a series, got None (None only with metric='precomputed')",
        )
    })?;
    let q = series(query, "query", metric)?;
    let r = series(reference, "reference", metric)?;
    let cells = q.len().saturating_mul(r.len());
    let run = move || core::dtw(q.as_ref(), r.as_ref(), opts);
    let res = if cells > DETACH_CELLS {
        py.detach(run)
    } else {
        run()
    };
    res.py().map(Into::into)
}

/// Closed-end DTW; see the stub for the full documentation.
#[pyfunction]
#[pyo3(signature = (query, reference=None, *, step_pattern=SYMMETRIC2.into(), metric=None, window=None, path=false),
        text_signature = "(query, reference=None, *, step_pattern='symmetric2', metric=None, window=None, path=False)")]
pub fn dtw(
    py: Python<'_>,
    query: &Bound<'_, PyAny>,
    reference: Option<&Bound<'_, PyAny>>,
    #[pyo3(from_py_with = text_arg)] step_pattern: String,
    #[pyo3(from_py_with = optional_text_arg)] metric: Option<String>,
    window: Option<&Bound<'_, PyAny>>,
    #[pyo3(from_py_with = flag_arg)] path: bool,
) -> PyResult<PyDtwResult> {
    align(
        py,
        query,
        reference,
        &step_pattern,
        metric.as_deref(),
        window,
        path,
        false,
    )
}

/// Open-end DTW; see the stub for the full documentation.
#[pyfunction]
#[pyo3(signature = (query, reference=None, *, step_pattern=SYMMETRIC2.into(), metric=None, window=None, path=false),
        text_signature = "(query, reference=None, *, step_pattern='symmetric2', metric=None, window=None, path=False)")]
pub fn oedtw(
    py: Python<'_>,
    query: &Bound<'_, PyAny>,
    reference: Option<&Bound<'_, PyAny>>,
    #[pyo3(from_py_with = text_arg)] step_pattern: String,
    #[pyo3(from_py_with = optional_text_arg)] metric: Option<String>,
    window: Option<&Bound<'_, PyAny>>,
    #[pyo3(from_py_with = flag_arg)] path: bool,
) -> PyResult<PyDtwResult> {
    align(
        py,
        query,
        reference,
        &step_pattern,
        metric.as_deref(),
        window,
        path,
        true,
    )
}

/// Streaming open-end DTW against a fixed reference.
#[pyclass(module = "hrc._core", name = "OpenEndDtw")]
pub struct PyOpenEndDtw {
    inner: core::StreamingOeDtw,
    metric: Metric,
}

#[pymethods]
impl PyOpenEndDtw {
    #[new]
    #[pyo3(signature = (reference, *, step_pattern=SYMMETRIC2.into(), metric=None, window=None),
            text_signature = "(reference, *, step_pattern='symmetric2', metric=None, window=None)")]
    fn new(
        reference: &Bound<'_, PyAny>,
        #[pyo3(from_py_with = text_arg)] step_pattern: String,
        #[pyo3(from_py_with = optional_text_arg)] metric: Option<String>,
        window: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let metric = parse_metric(metric.as_deref())?;
        if metric == Metric::Precomputed {
            return Err(InvalidArgumentError::new_err(
                "OpenEndDtw needs a reference series; metric='precomputed' is for batch calls",
            ));
        }
        let window = parse_window(window)?;
        let reference = series(reference, "reference", metric)?;
        let inner =
            core::StreamingOeDtw::new(reference, parse_step(&step_pattern)?, window).py()?;
        Ok(PyOpenEndDtw { inner, metric })
    }

    /// Appends one query sample (a float, a (d,) vector, or an integer label).
    fn push(&mut self, x: &Bound<'_, PyAny>) -> PyResult<PyDtwResult> {
        let step = match (self.metric, self.inner.reference()) {
            (Metric::Mismatch, _) => {
                let label = crate::convert::label(x, "query sample")?;
                self.inner.push(SampleRef::Label(label))
            }
            (_, Series::Scalar(_)) => {
                let v = crate::convert::real(x, "query sample (the reference is 1-D)")?;
                self.inner.push(SampleRef::Scalar(v))
            }
            _ => {
                let v = float_vector(x, "query sample")?;
                self.inner.push(SampleRef::Vector(&v))
            }
        }
        .py()?;
        Ok(PyDtwResult {
            distance: step.distance,
            raw: step.raw,
            end: step.end,
            row: self.inner.normalized_row(),
            path: None,
        })
    }

    /// Forgets every pushed sample.
    fn reset(&mut self) {
        self.inner.reset();
    }

    /// The number of samples pushed since creation or the last reset.
    fn __len__(&self) -> usize {
        self.inner.len()
    }

    /// The reference length m.
    #[getter]
    fn reference_length(&self) -> usize {
        self.inner.reference_len()
    }

    /// The step pattern's name.
    #[getter]
    fn step_pattern(&self) -> &'static str {
        self.inner.step_pattern().name()
    }

    fn __repr__(&self) -> String {
        format!(
            "OpenEndDtw(reference_length={}, step_pattern='{}', pushed={})",
            self.inner.reference_len(),
            self.inner.step_pattern().name(),
            self.inner.len()
        )
    }
}

/// Registers the DTW bindings.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(dtw, m)?)?;
    m.add_function(wrap_pyfunction!(oedtw, m)?)?;
    m.add_class::<PyDtwResult>()?;
    m.add_class::<PyOpenEndDtw>()?;
    Ok(())
}
