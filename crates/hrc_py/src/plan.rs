//! Bindings of `hrc_core::plan`: `PlanLibrary`, `PlanRecognizer`.

use hrc_core::dtw::StepPattern;
use hrc_core::plan::{PlanLibrary, PlanRecognizer};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyMapping};

use crate::convert::{
    instance_arg, label, labels, real, real_arg, text_arg, type_name, utf8, Count,
};
use crate::errors::{IntoPy, ShapeError};

/// Named reference action sequences (plan name → integer action labels).
/// The (key, value) pairs of a dict or any other `collections.abc.Mapping`, in its iteration
/// order; None when `obj` is not a mapping.
#[allow(clippy::type_complexity)]
fn mapping_items<'py>(
    obj: &Bound<'py, PyAny>,
) -> Option<PyResult<Vec<(Bound<'py, PyAny>, Bound<'py, PyAny>)>>> {
    if let Ok(d) = obj.cast::<PyDict>() {
        return Some(Ok(d.iter().collect()));
    }
    let m = obj.cast::<PyMapping>().ok()?;
    Some(
        m.items()
            .and_then(|items| items.iter().map(|item| item.extract()).collect()),
    )
}

/// Named reference action sequences: plan name -> integer action labels.
///
/// Raises
/// ------
/// EmptyInputError
///     No plan, or an empty plan.
/// InvalidArgumentError
///     A duplicate plan name.
#[pyclass(module = "hrc._core", frozen, name = "PlanLibrary")]
pub struct PyPlanLibrary {
    inner: PlanLibrary,
}

#[pymethods]
impl PyPlanLibrary {
    #[new]
    fn new(plans: &Bound<'_, PyAny>) -> PyResult<Self> {
        let items = mapping_items(plans).ok_or_else(|| {
            ShapeError::new_err(format!(
                "plans: expected a mapping (dict) of plan name -> list of integer actions, got {}",
                type_name(plans)
            ))
        })??;
        let mut entries = Vec::with_capacity(items.len());
        for (k, v) in items {
            let name = utf8(&k, "plans: plan name")?.ok_or_else(|| {
                ShapeError::new_err(format!(
                    "plans: plan names must be str, got {}",
                    type_name(&k)
                ))
            })?;
            let actions = labels(&v, &format!("plan '{name}'"))?;
            entries.push((name, actions));
        }
        Ok(PyPlanLibrary {
            inner: PlanLibrary::new(entries).py()?,
        })
    }

    /// The plan names in library order.
    #[getter]
    fn names(&self) -> Vec<String> {
        self.inner.names().to_vec()
    }

    /// The reference action sequence of plan `name`.
    fn __getitem__(&self, #[pyo3(from_py_with = text_arg)] name: String) -> PyResult<Vec<i64>> {
        let g = self.inner.index_of(&name).py()?;
        Ok(self.inner.plan(g).to_vec())
    }

    /// Whether `name` is a plan of the library; an object that is not a str is not one.
    fn __contains__(&self, name: &Bound<'_, PyAny>) -> bool {
        utf8(name, "plan name")
            .ok()
            .flatten()
            .is_some_and(|n| self.inner.index_of(&n).is_ok())
    }

    fn __len__(&self) -> usize {
        self.inner.len()
    }

    /// The library as a plain dict.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (g, name) in self.inner.names().iter().enumerate() {
            d.set_item(name, self.inner.plan(g).to_vec())?;
        }
        Ok(d)
    }

    fn __repr__(&self) -> String {
        format!(
            "PlanLibrary({} plans: {})",
            self.inner.len(),
            self.inner.names().join(", ")
        )
    }
}

/// The online plan posterior P(g | a_1:k) ∝ exp(−β·D_OE(a_1:k, R_g))·P(g).
#[pyclass(module = "hrc._core", name = "PlanRecognizer")]
pub struct PyPlanRecognizer {
    inner: PlanRecognizer,
}

impl PyPlanRecognizer {
    fn posterior_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (name, p) in self
            .inner
            .library()
            .names()
            .iter()
            .zip(self.inner.posterior())
        {
            d.set_item(name, *p)?;
        }
        Ok(d)
    }
}

#[pymethods]
impl PyPlanRecognizer {
    #[new]
    #[pyo3(signature = (library, *, beta=1.0, prior=None, step_pattern="symmetric2".into()),
            text_signature = "(library, *, beta=1.0, prior=None, step_pattern='symmetric2')")]
    fn new(
        #[pyo3(from_py_with = instance_arg::<PyPlanLibrary>)] library: PyRef<'_, PyPlanLibrary>,
        #[pyo3(from_py_with = real_arg)] beta: f64,
        prior: Option<&Bound<'_, PyAny>>,
        #[pyo3(from_py_with = text_arg)] step_pattern: String,
    ) -> PyResult<Self> {
        let lib = library.inner.clone();
        let prior = match prior {
            None => None,
            Some(p) => Some(if let Some(items) = mapping_items(p) {
                let mut w = vec![0.0; lib.len()];
                for (k, v) in items? {
                    let name = utf8(&k, "prior: plan name")?.ok_or_else(|| {
                        ShapeError::new_err("prior: dict keys must be plan names (str)")
                    })?;
                    let g = lib.index_of(&name).py()?;
                    w[g] = real(&v, &format!("prior: weight of '{name}'"))?;
                }
                w
            } else {
                let items: Vec<Bound<'_, PyAny>> = p
                    .extract()
                    .ok()
                    .filter(|_| !p.is_instance_of::<pyo3::types::PyString>())
                    .ok_or_else(|| {
                        ShapeError::new_err(format!(
                            "prior: expected a mapping (dict) plan -> weight or a sequence of \
                             weights in library order, got {}",
                            type_name(p)
                        ))
                    })?;
                items
                    .iter()
                    .enumerate()
                    .map(|(i, v)| real(v, &format!("prior[{i}]")))
                    .collect::<PyResult<Vec<f64>>>()?
            }),
        };
        let step = StepPattern::parse(&step_pattern).py()?;
        Ok(PyPlanRecognizer {
            inner: PlanRecognizer::new(lib, beta, prior, step).py()?,
        })
    }

    /// Observes one action label; returns the posterior as a dict plan → probability.
    fn update<'py>(
        &mut self,
        py: Python<'py>,
        action: &Bound<'_, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let a = label(action, "action")?;
        self.inner.update(a).py()?;
        self.posterior_dict(py)
    }

    /// The current posterior as a dict plan → probability.
    #[getter]
    fn posterior<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        self.posterior_dict(py)
    }

    /// The k most probable plans as (name, probability), most probable first.
    #[pyo3(signature = (k=Count(2)), text_signature = "($self, k=2)")]
    fn best<'py>(&self, py: Python<'py>, k: Count) -> PyResult<Bound<'py, PyList>> {
        let Count(k) = k;
        let names = self.inner.library().names();
        let items: Vec<(String, f64)> = self
            .inner
            .best(k)
            .into_iter()
            .map(|(g, p)| (names[g].clone(), p))
            .collect();
        PyList::new(py, items)
    }

    /// Posterior action correction R*(j*) of the most probable plan; None before any update.
    fn corrected_action(&self) -> Option<i64> {
        self.inner.corrected_action()
    }

    /// The actions of `plan` after its match point (the whole plan before any update).
    fn next_actions(&self, #[pyo3(from_py_with = text_arg)] plan: String) -> PyResult<Vec<i64>> {
        let g = self.inner.library().index_of(&plan).py()?;
        Ok(self.inner.next_actions(g).to_vec())
    }

    /// The 0-based index j* where `plan` is matched so far; None before any update.
    fn match_end(&self, #[pyo3(from_py_with = text_arg)] plan: String) -> PyResult<Option<usize>> {
        let g = self.inner.library().index_of(&plan).py()?;
        Ok(self.inner.match_end(g))
    }

    /// The open-end distances D_OE per plan; empty before any update.
    #[getter]
    fn distances<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (g, name) in self.inner.library().names().iter().enumerate() {
            if let Some(v) = self.inner.distance(g) {
                d.set_item(name, v)?;
            }
        }
        Ok(d)
    }

    /// Boltzmann rationality β.
    #[getter]
    fn beta(&self) -> f64 {
        self.inner.beta()
    }

    /// The prior P(g) as a dict plan → probability (normalized).
    #[getter]
    fn prior<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (name, p) in self.inner.library().names().iter().zip(self.inner.prior()) {
            d.set_item(name, *p)?;
        }
        Ok(d)
    }

    /// The DTW step pattern's dtw-python name.
    #[getter]
    fn step_pattern(&self) -> &'static str {
        self.inner.step_pattern().name()
    }

    /// The number of actions observed since creation or the last reset.
    #[getter]
    fn steps(&self) -> usize {
        self.inner.steps()
    }

    /// The plan library.
    #[getter]
    fn library(&self) -> PyPlanLibrary {
        PyPlanLibrary {
            inner: self.inner.library().clone(),
        }
    }

    /// Forgets every observation.
    fn reset(&mut self) {
        self.inner.reset();
    }

    fn __repr__(&self) -> String {
        format!(
            "PlanRecognizer({} plans, beta={}, steps={})",
            self.inner.library().len(),
            self.inner.beta(),
            self.inner.steps()
        )
    }
}

/// Registers the plan bindings.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyPlanLibrary>()?;
    m.add_class::<PyPlanRecognizer>()?;
    Ok(())
}
