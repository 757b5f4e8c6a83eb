//! The dict of `Scenario.evaluate`: the content of `flatsense evaluate --json`, with numpy
//! arrays for the Gramians and states, and NaN where the JSON has `null`.

use crate::arrays::{matrix_of_rows, vector};
use flatsense::problem::Evaluation;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// `{"methods": {name: {"gramian", "lambda_min", "mu_norm", "error"}}, "feasible",
/// "max_violation", "worst_constraint", "path_length", "initial_state", "final_state",
/// "check_grid", "max_violation_fine", "worst_constraint_fine", "feasible_between_samples"}`; a
/// method's `gramian` is `None` when its `error` says why it could not be computed, and
/// `max_violation_fine` NaN when the finer grid cannot be sampled (`worst_constraint_fine` says
/// why).
pub fn evaluation_dict<'py>(py: Python<'py>, e: &Evaluation) -> PyResult<Bound<'py, PyDict>> {
    let methods = PyDict::new(py);
    for (method, m) in &e.methods {
        let entry = PyDict::new(py);
        let gramian = match m.error {
            None => Some(matrix_of_rows(py, &m.gramian, m.gramian.len())?),
            Some(_) => None,
        };
        entry.set_item("gramian", gramian)?;
        entry.set_item("lambda_min", m.lambda_min)?;
        entry.set_item("mu_norm", m.mu_norm)?;
        entry.set_item("error", m.error.as_deref())?;
        methods.set_item(method.name(), entry)?;
    }
    let dict = PyDict::new(py);
    dict.set_item("methods", methods)?;
    dict.set_item("feasible", e.feasible)?;
    dict.set_item("max_violation", e.max_violation)?;
    dict.set_item("worst_constraint", &e.worst_constraint)?;
    dict.set_item("path_length", e.path_length)?;
    dict.set_item("initial_state", vector(py, &e.initial_state))?;
    dict.set_item("final_state", vector(py, &e.final_state))?;
    dict.set_item("check_grid", e.check_grid)?;
    let (fine, worst) = match &e.between_samples {
        Ok(b) => (b.max_violation, b.worst_constraint.clone()),
        Err(reason) => (f64::NAN, reason.clone()),
    };
    dict.set_item("max_violation_fine", fine)?;
    dict.set_item("worst_constraint_fine", worst)?;
    dict.set_item("feasible_between_samples", e.between_samples.as_ref().is_ok_and(|b| b.feasible()))?;
    Ok(dict)
}
