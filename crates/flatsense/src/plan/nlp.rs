//! The solver interface: a smooth NLP ([`Nlp`]), a solver of it ([`NlpSolver`]) and what a solve
//! returns ([`SolveOutcome`]): always a status and the best feasible point, never an error
//! (docs/design.md section 6). A thin interface, so that another backend (a pure-Rust one) can be added.

use super::status::Status;

/// A smooth NLP: maximise `f(x)` subject to `g(x) <= 0` and `lower <= x <= upper`.
pub trait Nlp {
    /// Number of variables `n`.
    fn dimension(&self) -> usize;
    /// Number of inequality constraints `m`.
    fn constraint_count(&self) -> usize;
    /// Variable bounds `(lower, upper)`.
    fn bounds(&self) -> (Vec<f64>, Vec<f64>);
    /// Evaluates `f(x)` (returned), `g(x)` into `constraints`, and when asked the gradient of `f`
    /// (`n`) and the Jacobian of `g` (`m x n` row-major). `Err` when the point cannot be evaluated
    /// (singular path, non-finite value).
    fn evaluate(
        &mut self,
        x: &[f64],
        constraints: &mut [f64],
        derivatives: Option<(&mut [f64], &mut [f64])>,
    ) -> Result<f64, String>;
    /// Like [`Self::evaluate`] with derivatives, but only the Jacobian rows that `select` picks:
    /// `select` receives every constraint value (once) and pushes the indices of the rows wanted
    /// onto its second argument (cleared), and row `k` of `jacobian` (`n` entries) is the
    /// gradient of the `k`-th of them. The default evaluates the whole Jacobian and copies those
    /// rows; an `Nlp` whose full Jacobian is costly to write overrides it.
    fn evaluate_selected(
        &mut self,
        x: &[f64],
        constraints: &mut [f64],
        gradient: &mut [f64],
        select: &mut dyn FnMut(&[f64], &mut Vec<usize>),
        jacobian: &mut [f64],
    ) -> Result<f64, String> {
        let n = self.dimension();
        let mut full = vec![0.0; n * self.constraint_count()];
        let f = self.evaluate(x, constraints, Some((gradient, &mut full)))?;
        let mut rows = Vec::new();
        select(constraints, &mut rows);
        for (k, &i) in rows.iter().enumerate() {
            jacobian[k * n..(k + 1) * n].copy_from_slice(&full[i * n..(i + 1) * n]);
        }
        Ok(f)
    }
    /// A typical magnitude of each constraint (e.g. the width of the bound it encodes), in the
    /// constraint's units. When given, the solver may leave out the constraints that are far from
    /// active (`g_i < -SCREENING * scale_i`) and adds them back once they come close; `None` (the
    /// default) hands every constraint to the solver.
    fn constraint_scales(&self) -> Option<Vec<f64>> {
        None
    }
    /// A readable name of constraint `i` (at the last evaluation, for an adaptor whose rows
    /// stand for different constraints at different points), for messages; `None` by default.
    fn constraint_name(&self, i: usize) -> Option<String> {
        let _ = i;
        None
    }
    /// Whether [`Self::evaluate`] without derivatives gives bit for bit the values (objective and
    /// constraints) of an evaluation with them, so that a solver may evaluate the values alone
    /// where it asks for no derivatives (SLSQP's line-search trial points, half of which it
    /// rejects) and the derivatives later at the same point. False by default.
    fn values_match_derivatives(&self) -> bool {
        false
    }
    /// Whether [`Self::evaluate`] without derivatives gives bit for bit the values of
    /// [`Self::evaluate_selected`] (for an adaptor that differentiates through it). False by
    /// default.
    fn values_match_selected(&self) -> bool {
        false
    }
    /// Checks `x` against the constraints the rows only sample (a bound that must hold at every
    /// instant, constrained at some), and appends rows where it fails (after the others, so that
    /// the indices of the rows before stay valid). The default: no such constraint, nothing added.
    fn refine(&mut self, x: &[f64]) -> Refinement {
        let _ = x;
        Refinement::default()
    }
}

/// What [`Nlp::refine`] found at a point.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Refinement {
    /// the largest violation of the constraints between the rows (0 when none; infinite when
    /// they cannot be checked there)
    pub violation: f64,
    /// how many rows were appended
    pub added: usize,
    /// which constraint the violation is of, where (empty when none)
    pub worst: String,
}

/// What a solver returns: always a status and the best point it knows.
#[derive(Debug, Clone, PartialEq)]
pub struct SolveOutcome {
    /// how the solve ended
    pub status: Status,
    /// the best feasible point found (the initial point if nothing better was feasible)
    pub x: Vec<f64>,
    /// `f(x)`
    pub objective: f64,
    /// largest `max(0, g_i(x))`
    pub max_violation: f64,
    /// objective evaluations used
    pub evaluations: usize,
    /// `f` at the start (clamped to the bounds) when it is feasible (`None`: infeasible, or it
    /// could not be evaluated)
    pub start_objective: Option<f64>,
    /// wall time, s
    pub seconds: f64,
    /// the last evaluation error, if any
    pub message: Option<String>,
    /// refinement rounds run ([`Nlp::refine`] found the point violating a constraint between
    /// the rows and the solver ran again)
    pub refinements: usize,
}

/// A constrained NLP solver.
pub trait NlpSolver {
    /// Maximises `nlp` from `x0`.
    fn solve(&self, nlp: &mut dyn Nlp, x0: &[f64]) -> SolveOutcome;
}
