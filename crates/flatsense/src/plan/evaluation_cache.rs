//! The evaluations of one NLopt run: one evaluation per point (NLopt asks for the objective and
//! the constraints of a point separately), values alone where they match the derivative passes,
//! and the best feasible point seen.

use super::nlp::Nlp;

/// The evaluations of one run of the solver (see the module doc).
pub(super) struct EvaluationCache {
    /// a point counts as feasible (for the best point returned) within this tolerance
    tolerance: f64,
    /// evaluate values alone where NLopt asks for no derivatives ([`Nlp::values_match_derivatives`])
    lazy: bool,
    /// the constraint values of the cached point
    pub(super) constraints: Vec<f64>,
    /// the objective's gradient at the cached point (when its derivatives were computed)
    pub(super) gradient: Vec<f64>,
    /// the constraint Jacobian at the cached point, `m x n` row-major
    pub(super) jacobian: Vec<f64>,
    /// distinct points evaluated
    pub(super) evaluations: usize,
    /// the solver's requests (NLopt counts each objective request as an evaluation, a point
    /// asked twice too): what the budget of a solve is charged
    pub(super) requests: usize,
    /// whether some point could be evaluated at all
    pub(super) evaluated: bool,
    /// the best feasible point seen: `(x, f, largest constraint value)`
    pub(super) best: Option<(Vec<f64>, f64, f64)>,
    /// the last evaluation error
    pub(super) message: Option<String>,
    cached_x: Vec<f64>,
    /// the cached point's objective (`None`: it could not be evaluated)
    pub(super) cached: Option<f64>,
    /// whether the cached point's gradient and Jacobian were computed
    cached_derivatives: bool,
}

impl EvaluationCache {
    /// An empty cache for `nlp`, counting a point feasible within `tolerance`.
    pub(super) fn new(nlp: &dyn Nlp, tolerance: f64) -> Self {
        let (n, m) = (nlp.dimension(), nlp.constraint_count());
        Self {
            tolerance,
            lazy: nlp.values_match_derivatives(),
            constraints: vec![0.0; m],
            gradient: vec![0.0; n],
            jacobian: vec![0.0; n * m],
            evaluations: 0,
            requests: 0,
            evaluated: false,
            best: None,
            message: None,
            cached_x: Vec::new(),
            cached: None,
            cached_derivatives: false,
        }
    }

    /// Evaluates `nlp` at `x` (with the derivatives when `derivatives` or when values alone could
    /// round differently) unless the cached point has what is asked; records the best feasible
    /// point. A point counts as one evaluation, whether its derivatives come at once or later.
    pub(super) fn at(&mut self, nlp: &mut dyn Nlp, x: &[f64], derivatives: bool) -> Option<f64> {
        let needed = derivatives || !self.lazy;
        let same = self.cached_x.as_slice() == x;
        if same && (self.cached_derivatives || !needed || self.cached.is_none()) {
            return self.cached;
        }
        if !same {
            self.cached_x.clear();
            self.cached_x.extend_from_slice(x);
            self.evaluations += 1;
        }
        self.cached_derivatives = needed;
        let derivatives = needed.then_some((&mut self.gradient[..], &mut self.jacobian[..]));
        let result = nlp.evaluate(x, &mut self.constraints, derivatives);
        self.cached = match result {
            Ok(f) => {
                self.evaluated = true;
                let violation = self.largest_constraint();
                let better = self.best.as_ref().is_none_or(|b| f > b.1);
                if violation <= self.tolerance && better {
                    self.best = Some((x.to_vec(), f, violation));
                }
                Some(f)
            }
            Err(e) => {
                self.message = Some(e);
                None
            }
        };
        self.cached
    }

    /// The largest constraint value of the cached point (0 if none is positive).
    pub(super) fn largest_constraint(&self) -> f64 {
        self.constraints.iter().fold(0.0f64, |a, &c| a.max(c))
    }

    /// The most violated constraint of the cached point (beyond the tolerance) that no variable
    /// free within `(lower, upper)` moves: its Jacobian row is exactly zero there, as it is for a
    /// bound at a sample that the fixed part of the decision alone determines (a replan's thrust
    /// at its start, pinned by the estimate). No point is then feasible; `None` when there is no
    /// such row, or the cached point has no derivatives.
    pub(super) fn unmovable_violation(&self, lower: &[f64], upper: &[f64]) -> Option<(usize, f64)> {
        if self.cached.is_none() || !self.cached_derivatives {
            return None;
        }
        let n = self.gradient.len();
        let free: Vec<usize> = (0..n).filter(|&j| lower[j] < upper[j]).collect();
        let mut worst: Option<(usize, f64)> = None;
        for (i, &value) in self.constraints.iter().enumerate() {
            let row = &self.jacobian[i * n..(i + 1) * n];
            let stuck = value > self.tolerance && free.iter().all(|&j| row[j] == 0.0);
            if stuck && worst.is_none_or(|(_, v)| value > v) {
                worst = Some((i, value));
            }
        }
        worst
    }

    /// Whether the cached point could be evaluated and holds every constraint.
    pub(super) fn cached_is_feasible(&self) -> bool {
        self.cached.is_some() && self.constraints.iter().all(|&c| c <= self.tolerance)
    }
}
