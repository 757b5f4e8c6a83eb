//! The planner: letter Problem 1 solved with exact gradients (docs/design.md section 6).

pub mod blocks;
mod budget;
pub mod decision;
mod evaluation_cache;
pub mod evaluator;
mod fallback;
pub mod nlopt;
pub mod nlp;
mod planner;
mod problem_nlp;
pub mod random;
mod refinement;
mod screening;
pub mod status;

pub use decision::Decision;
pub use evaluator::Evaluator;
pub use nlopt::NloptSolver;
pub use nlp::{Nlp, NlpSolver, Refinement, SolveOutcome};
pub use planner::{InitialGuess, PlanOutcome, initial_decision, optimise, optimise_on, plan, solve, solve_observed};
pub use problem_nlp::{EvaluationRecord, Observe, ProblemNlp};
pub use status::Status;
