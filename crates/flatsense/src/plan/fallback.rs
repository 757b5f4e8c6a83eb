//! The fallback runs of a solve whose first NLopt run stalled: the configured algorithm with a
//! scaled objective, then capped CCSAQ steps handing back to it.

use super::budget::Budget;
use super::nlopt::{NloptSolver, RunSetup, WorkingSet};
use super::nlp::{Nlp, SolveOutcome};
use super::status::Status;
use crate::problem::Algorithm;

/// A run "stalls" when it ends within this fraction of its start's objective.
const STALL: f64 = 1e-3;

/// Most evaluations of one CCSAQ rescue run.
const RESCUE_EVALUATIONS: usize = 20;

/// Keeps the better of `best` and a later run's `next` (`next` on a tie when `ties_to_next`), with
/// both runs' evaluations and the first note.
fn keep_better(best: &mut SolveOutcome, next: SolveOutcome, ties_to_next: bool) {
    let (evaluations, message) = (best.evaluations + next.evaluations, best.message.take());
    if next.objective > best.objective || ties_to_next && next.objective == best.objective {
        *best = next;
    }
    best.evaluations = evaluations;
    best.message = best.message.take().or(message);
}

impl NloptSolver {
    /// The fallback runs of a solve whose first run stalled (ended within 0.1 % of its start
    /// `f0`): the configured algorithm again from the best point with the objective scaled to 10
    /// there; then, while stalled, [`RESCUE_EVALUATIONS`] feasible, monotone CCSAQ steps followed
    /// by the configured algorithm from where they ended, for as long as the CCSAQ steps gain.
    /// CCSAQ alone converges slowly and its dual subproblem (solved by NLopt to a relative 1e-14
    /// over one multiplier per constraint row) is costly: ~17 ms per step on the car's 110 block
    /// rows, some 60 objective evaluations; a few of its steps get the configured algorithm out
    /// of a stall.
    pub(super) fn rescue(
        &self,
        nlp: &mut dyn Nlp,
        f0: f64,
        best: &mut SolveOutcome,
        working: &mut WorkingSet,
        budget: &mut Budget,
    ) {
        let stalled =
            |best: &SolveOutcome, from: f64| best.objective.is_nan() || best.objective <= from + STALL * from.abs();
        let configured = self.settings.algorithm;
        let mut from = f0;
        if !stalled(best, from) || budget.spent.is_some() {
            return;
        }
        let scaled = RunSetup::new(Some(10.0 / f0.abs()), configured);
        let next = self.screened(nlp, &best.x, None, scaled, working, budget);
        keep_better(best, next.outcome, false);
        while stalled(best, from) && budget.spent.is_none() {
            let before = best.objective;
            let steps = RunSetup { max_evaluations: Some(RESCUE_EVALUATIONS), ..RunSetup::new(None, Algorithm::Ccsaq) };
            let mut next = self.screened(nlp, &best.x, None, steps, working, budget).outcome;
            if next.status == Status::IterationLimit && budget.spent.is_none() {
                // the steps' own cap, not a limit of the solve: the rescue's stopping rule decides
                next.status = Status::Converged;
            }
            keep_better(best, next, false);
            let gained = best.objective > before + STALL * before.abs();
            if !gained || budget.spent.is_some() {
                break;
            }
            from = best.objective;
            let next = self.screened(nlp, &best.x, None, RunSetup::new(None, configured), working, budget);
            // the configured algorithm's ending (converged) over the capped steps' on a tie
            keep_better(best, next.outcome, true);
        }
    }
}
