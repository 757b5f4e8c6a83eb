//! The budget of one solve: `solver.max_evaluations` and `solver.max_seconds` bound the whole
//! solve, every screening round and fallback run together.

use super::status::Status;
use crate::problem::SolverConfig;
use std::time::{Duration, Instant};

/// The share of a solve's evaluations one NLopt run (a screening round) may use, so that a first
/// run that wanders cannot starve the fallback runs that exist to rescue it (with the default
/// `solver.max_evaluations = 1000`, 300 per run); a solve without them
/// (`SolverConfig::rescue_stalls` false, as a replan) gives a run all of it.
const RUN_SHARE: f64 = 0.3;

/// What is left of a solve's limits (`solver.max_evaluations`, `solver.max_seconds`): every
/// screening round and fallback run draws on the same budget, so that the limits bound the whole
/// solve.
pub(super) struct Budget {
    /// objective evaluations left
    evaluations: usize,
    /// most evaluations of one NLopt run: [`RUN_SHARE`] of the solve's
    per_run: usize,
    /// when the time runs out (`None`: later than the clock can say)
    deadline: Option<Instant>,
    /// the limit that stopped a run, once one did
    pub(super) spent: Option<Status>,
}

impl Budget {
    pub(super) fn new(settings: &SolverConfig, start: Instant) -> Self {
        let deadline = Duration::try_from_secs_f64(settings.max_seconds).ok().and_then(|d| start.checked_add(d));
        let evaluations = settings.evaluation_limit();
        // without fallback runs to rescue it a run may use the whole budget (screening rounds
        // after it start from its best point)
        let share = if settings.rescue_stalls { RUN_SHARE } else { 1.0 };
        let per_run = ((evaluations as f64 * share).ceil() as usize).max(1);
        Self { evaluations, per_run, deadline, spent: None }
    }

    /// NLopt's limits for the next run, `(evaluations, seconds)`; `Err` with the limit's status
    /// when nothing is left.
    pub(super) fn next(&mut self) -> Result<(usize, f64), Status> {
        if let Some(spent) = self.spent {
            return Err(spent);
        }
        let seconds =
            self.deadline.map_or(f64::INFINITY, |d| d.saturating_duration_since(Instant::now()).as_secs_f64());
        let limit = if self.evaluations == 0 {
            Status::IterationLimit
        } else if seconds <= 0.0 {
            Status::TimeLimit
        } else {
            return Ok((self.evaluations.min(self.per_run), seconds));
        };
        self.spent = Some(limit);
        Err(limit)
    }

    /// Charges a run's evaluations (`charged`: its distinct points or the solver's requests,
    /// whichever is more), and remembers the solve's limit once it is reached (a run that used up
    /// its own share only ends that run).
    pub(super) fn charge(&mut self, charged: usize, status: Status) {
        self.evaluations = self.evaluations.saturating_sub(charged);
        if self.evaluations == 0 {
            self.spent.get_or_insert(Status::IterationLimit);
        } else if status == Status::TimeLimit {
            self.spent.get_or_insert(Status::TimeLimit);
        }
    }
}
