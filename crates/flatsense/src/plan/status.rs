//! The outcome of a solve: a status, never an error (docs/design.md section 6).

use std::fmt;

/// How an optimisation ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// The solver's tolerances were met at a feasible point.
    Converged,
    /// `solver.max_evaluations` objective evaluations were used.
    IterationLimit,
    /// `solver.max_seconds` elapsed.
    TimeLimit,
    /// No feasible point was found.
    Infeasible,
    /// The solver's points exceeded a bound between the samples after every refinement round
    /// (or its budget ran out first): the point returned is the best one that holds every bound
    /// between its samples (the start, when it does), else the last one.
    InfeasibleBetweenSamples,
    /// The solver failed (NaN, singular subproblem, or a path through a singularity it could not
    /// leave); the best feasible point found is returned.
    NumericalFailure,
    /// The point is the initial guess itself (the `random` baseline).
    Initial,
}

impl Status {
    /// The JSON name (`converged`, `iteration_limit`, `time_limit`, `infeasible`,
    /// `infeasible_between_samples`, `numerical_failure`, `initial`).
    pub fn name(self) -> &'static str {
        match self {
            Status::Converged => "converged",
            Status::IterationLimit => "iteration_limit",
            Status::TimeLimit => "time_limit",
            Status::Infeasible => "infeasible",
            Status::InfeasibleBetweenSamples => "infeasible_between_samples",
            Status::NumericalFailure => "numerical_failure",
            Status::Initial => "initial",
        }
    }
}

impl fmt::Display for Status {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}
