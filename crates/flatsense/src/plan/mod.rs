//! The planner: letter Problem 1 solved with exact gradients (DESIGN.md section 6).

pub mod blocks;
pub mod decision;
pub mod evaluator;
mod planner;
pub mod random;
pub mod solver;
pub mod status;

pub use decision::Decision;
pub use evaluator::Evaluator;
pub use planner::{InitialGuess, PlanOutcome, initial_decision, plan, solve};
pub use solver::{NloptSolver, Nlp, NlpSolver, SolveOutcome};
pub use status::Status;
