//! `Plan`: the outcome of `Scenario.plan`, the fields of `flatsense plan --json`.

use crate::arrays::matrix_of_rows;
use crate::errors::{detached, value_error};
use crate::trajectory::{sample, samples_dict};
use flatsense::{AnyProblem, PlanOutcome};
use numpy::PyArray2;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::sync::Arc;

/// A solution of letter Problem 1: the path that maximises the mu-norm of one method's
/// Constructibility Gramian, with how the solve ended (`Scenario.plan` returns it).
#[pyclass(frozen, module = "flatsense", name = "Plan")]
pub struct PyPlan {
    /// what the solver returned
    outcome: PlanOutcome,
    /// the problem solved, to sample the plan's trajectory
    problem: Arc<AnyProblem>,
}

impl PyPlan {
    /// The plan `outcome` of `problem`.
    pub fn new(outcome: PlanOutcome, problem: Arc<AnyProblem>) -> Self {
        Self { outcome, problem }
    }

    /// The width `k` of a control point (the flat output's dimension).
    fn width(&self) -> usize {
        self.outcome.control_points.first().map_or(2, Vec::len)
    }
}

#[pymethods]
impl PyPlan {
    /// The method whose Gramian was maximised (`as`, `as-fl`, `as-fl-brunovsky`, `as-fl-corrected`).
    #[getter]
    fn method(&self) -> &'static str {
        self.outcome.method.name()
    }

    /// How the solve ended: `converged`, `iteration_limit`, `time_limit`, `infeasible`,
    /// `infeasible_between_samples`, `numerical_failure` or `initial`.
    #[getter]
    fn status(&self) -> &'static str {
        self.outcome.status.name()
    }

    /// Objective evaluations of the solve (the `iterations` and `evaluations` of the JSON).
    #[getter]
    fn evaluations(&self) -> usize {
        self.outcome.evaluations
    }

    /// Re-solves that added rows where the plan broke a bound between its samples.
    #[getter]
    fn refinements(&self) -> usize {
        self.outcome.refinements
    }

    /// Wall time of the solve, s.
    #[getter]
    fn solve_seconds(&self) -> f64 {
        self.outcome.solve_seconds
    }

    /// `||G_c||_mu`, the mu-norm of the method's Gramian at the plan (the objective maximised).
    #[getter]
    fn objective(&self) -> f64 {
        self.outcome.objective
    }

    /// `lambda_min` of the method's Gramian `G_c(-inf, t_f)` at the plan (NaN if it cannot be
    /// computed).
    #[getter]
    fn lambda_min(&self) -> f64 {
        self.outcome.lambda_min
    }

    /// `lambda_min` of the exact (`as`) Gramian at the plan (NaN if it cannot be computed).
    #[getter]
    fn lambda_min_as(&self) -> f64 {
        self.outcome.lambda_min_as
    }

    /// Largest constraint violation at the samples the solver saw (constraint units, >= 0).
    #[getter]
    fn max_violation(&self) -> f64 {
        self.outcome.max_violation
    }

    /// Largest constraint violation on a grid ten times finer than the samples, or `None` when
    /// that grid cannot be sampled (`worst_constraint_fine` says why).
    #[getter]
    fn max_violation_fine(&self) -> Option<f64> {
        self.outcome.between_samples.as_ref().ok().map(|b| b.max_violation)
    }

    /// The constraint most violated on the fine grid, or why that grid cannot be sampled.
    #[getter]
    fn worst_constraint_fine(&self) -> String {
        match &self.outcome.between_samples {
            Ok(b) => b.worst_constraint.clone(),
            Err(reason) => reason.clone(),
        }
    }

    /// Whether every constraint holds on the fine grid too (to 1e-6).
    #[getter]
    fn feasible_between_samples(&self) -> bool {
        self.outcome.between_samples.as_ref().is_ok_and(|b| b.feasible())
    }

    /// The solver's last evaluation error, if any.
    #[getter]
    fn message(&self) -> Option<&str> {
        self.outcome.message.as_deref()
    }

    /// All `L` control points of the plan: a `float64` array of shape `(L, 2)`, m.
    #[getter]
    fn control_points<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        matrix_of_rows(py, &self.outcome.control_points, self.width())
    }

    /// All `L` control points the solve started from: a `float64` array of shape `(L, 2)`, m.
    #[getter]
    fn initial_guess<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        matrix_of_rows(py, &self.outcome.initial_guess, self.width())
    }

    /// The plan at the `S = 2N + 1` half-step samples `t = j dT / 2`: a dict of `float64`
    /// arrays `t` (S,) in s, `q` (S, n) the state, `u` (S, m) the input, `eta` (S, r k) the
    /// Brunovsky state and `v` (S, k) the flat input (right limits on a spline knot).
    /// Raises `ValueError` when the plan cannot be sampled (a flatness singularity).
    fn trajectory<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let (problem, points) = (&self.problem, &self.outcome.control_points);
        let samples = detached(py, || sample(problem, points))?.map_err(|e| value_error(&e))?;
        samples_dict(py, &samples)
    }

    fn __repr__(&self) -> String {
        let o = &self.outcome;
        format!(
            "Plan(method='{}', status='{}', evaluations={}, objective={}, lambda_min={}, lambda_min_as={}, \
             max_violation={:e})",
            o.method.name(),
            o.status.name(),
            o.evaluations,
            o.objective,
            o.lambda_min,
            o.lambda_min_as,
            o.max_violation
        )
    }
}
