//! [`ProblemNlp`]: letter Problem 1 at the decision vector as an [`Nlp`], over an [`Evaluator`] —
//! what [`super::solve`] hands the solver — with an optional [`Observe`]r of every evaluation
//! (for tracing a solve, or counting what it asked for).

use super::evaluator::Evaluator;
use super::nlp::{Nlp, Refinement};
use crate::error::Error;
use crate::model::FlatSystem;
use crate::objective::Spectrum;
use crate::sensor::{BuiltinSensor, Sensor};

/// One evaluation as an observer sees it.
#[derive(Debug)]
pub struct EvaluationRecord<'a> {
    /// the decision vector
    pub x: &'a [f64],
    /// the objective's spectrum, or why the point could not be evaluated
    pub result: Result<Spectrum, &'a Error>,
    /// the constraint values (empty when the point could not be evaluated)
    pub constraints: &'a [f64],
    /// the objective's gradient, when the solver asked for derivatives
    pub gradient: Option<&'a [f64]>,
}

/// A per-evaluation hook (argmin's `Observe`): called after every evaluation of a solve.
pub trait Observe {
    /// Sees one evaluation.
    fn observe(&mut self, evaluation: &EvaluationRecord<'_>);
}

/// Problem 1 over an [`Evaluator`], as an [`Nlp`]: maximise `||G||_mu` subject to the constraints,
/// within the decision vector's bounds.
pub struct ProblemNlp<'a, 'p, M, const N: usize, const K: usize, const NE: usize, S = BuiltinSensor> {
    evaluator: &'a mut Evaluator<'p, M, N, K, NE, S>,
    screened: bool,
    lazy: bool,
    observer: Option<&'a mut dyn Observe>,
}

impl<'a, 'p, M: FlatSystem<N, K, NE>, S: Sensor, const N: usize, const K: usize, const NE: usize>
    ProblemNlp<'a, 'p, M, N, K, NE, S>
{
    /// The NLP of `evaluator`'s method and problem: every constraint row, values alone where the
    /// solver asks for no derivatives when they match the derivative passes bit for bit, no
    /// observer.
    pub fn new(evaluator: &'a mut Evaluator<'p, M, N, K, NE, S>) -> Self {
        Self { evaluator, screened: false, lazy: true, observer: None }
    }

    /// Offers the solver the constraint scales, so that it screens out the rows far from active
    /// (`solver.constraint_rows = "screened"`).
    pub fn screened(mut self, screened: bool) -> Self {
        self.screened = screened;
        self
    }

    /// Whether values alone may serve where the solver asks for no derivatives
    /// ([`Nlp::values_match_selected`]; true by default, where the passes allow it).
    pub fn values_alone(mut self, lazy: bool) -> Self {
        self.lazy = lazy;
        self
    }

    /// Shows every evaluation to `observer`.
    pub fn observed(mut self, observer: &'a mut dyn Observe) -> Self {
        self.observer = Some(observer);
        self
    }

    /// Hands the outcome of an evaluation to the observer and to the solver.
    fn finish(
        &mut self,
        x: &[f64],
        result: Result<Spectrum, Error>,
        constraints: &mut [f64],
        gradient: Option<&[f64]>,
    ) -> Result<f64, String> {
        if result.is_ok() {
            constraints.copy_from_slice(self.evaluator.constraints());
        }
        if let Some(observer) = self.observer.as_deref_mut() {
            let shown = if result.is_ok() { &constraints[..] } else { &[] };
            observer.observe(&EvaluationRecord { x, result: result.as_ref().copied(), constraints: shown, gradient });
        }
        result.map(|s| s.mu_norm).map_err(|e| e.to_string())
    }
}

impl<M: FlatSystem<N, K, NE>, S: Sensor, const N: usize, const K: usize, const NE: usize> Nlp
    for ProblemNlp<'_, '_, M, N, K, NE, S>
{
    fn dimension(&self) -> usize {
        self.evaluator.decision().len()
    }
    fn constraint_count(&self) -> usize {
        self.evaluator.constraint_count()
    }
    fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
        let d = self.evaluator.decision();
        (d.lower.clone(), d.upper.clone())
    }
    fn constraint_name(&self, i: usize) -> Option<String> {
        self.evaluator.constraint_name(i)
    }
    fn evaluate(
        &mut self,
        x: &[f64],
        constraints: &mut [f64],
        derivatives: Option<(&mut [f64], &mut [f64])>,
    ) -> Result<f64, String> {
        match derivatives {
            Some((gradient, jacobian)) => {
                let result = self.evaluator.evaluate_with_gradient(x, gradient, jacobian);
                self.finish(x, result, constraints, Some(gradient))
            }
            None => {
                let result = self.evaluator.evaluate(x);
                self.finish(x, result, constraints, None)
            }
        }
    }
    fn evaluate_selected(
        &mut self,
        x: &[f64],
        constraints: &mut [f64],
        gradient: &mut [f64],
        select: &mut dyn FnMut(&[f64], &mut Vec<usize>),
        jacobian: &mut [f64],
    ) -> Result<f64, String> {
        let result = self.evaluator.evaluate_with_selected_rows(x, gradient, select, jacobian);
        self.finish(x, result, constraints, Some(gradient))
    }
    fn constraint_scales(&self) -> Option<Vec<f64>> {
        self.screened.then(|| self.evaluator.constraint_scales())
    }
    /// The bounds between the samples ([`Evaluator::refine`]).
    fn refine(&mut self, x: &[f64]) -> Refinement {
        self.evaluator.refine(x)
    }
    fn values_match_selected(&self) -> bool {
        self.lazy && self.evaluator.values_match_selected_rows()
    }
}
