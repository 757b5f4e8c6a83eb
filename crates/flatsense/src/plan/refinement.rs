//! Refinement rounds: after the solve's runs the plan is checked between the samples it was
//! constrained at ([`Nlp::refine`]); where it exceeds a bound there, rows at the located maxima
//! join the problem and the solver runs again warm from its point, until the plan holds every
//! bound between its samples or the rounds or the budget run out.

use super::budget::Budget;
use super::nlopt::{Attempt, NloptSolver, RunSetup, WorkingSet};
use super::nlp::{Nlp, SolveOutcome};
use super::status::Status;

/// Refinement rounds of one solve at most.
pub(super) const REFINEMENT_ROUNDS: usize = 8;

/// The trust region of a refinement round's first run: each variable within this share of its
/// range of the plan (the rows added are restored near it, not by a jump that SLSQP's identity
/// Hessian does not come back from).
const REFINEMENT_TRUST: f64 = 0.03;

/// The share of the objective a refinement round may lose with the objective scaled to 1 before
/// the unscaled objective is tried from the same point too.
const REFINEMENT_LOSS: f64 = 0.01;

impl NloptSolver {
    /// Refines `best` until it holds every bound between its samples: each round adds the rows
    /// [`Nlp::refine`] finds at `best` (they join the working set) and runs the solver from
    /// `best` on the budget left. `None` when `best` ends clean; otherwise the reason, and `best`
    /// becomes `start` (the start, with its objective and largest constraint, when it is
    /// feasible at the rows) if that holds every bound between its samples.
    pub(super) fn refinements(
        &self,
        nlp: &mut dyn Nlp,
        best: &mut SolveOutcome,
        start: Option<(&[f64], (f64, f64))>,
        working: &mut WorkingSet,
        budget: &mut Budget,
    ) -> Option<String> {
        let tolerance = self.feasibility_tolerance();
        if best.status == Status::Infeasible || best.max_violation.is_nan() || best.max_violation > tolerance {
            // no feasible point at the rows: nothing to refine (the status says so)
            return None;
        }
        let mut round = 0;
        let reason = loop {
            let found = nlp.refine(&best.x);
            if found.violation <= tolerance {
                return None;
            }
            let stop = if found.added == 0 {
                Some("no row can be added there")
            } else if round == REFINEMENT_ROUNDS {
                Some("the refinement rounds are used up")
            } else if budget.spent.is_some() {
                Some("the budget is used up")
            } else {
                None
            };
            if let Some(stop) = stop {
                break format!(
                    "{} is exceeded by {:e} between the samples after {round} refinement rounds ({stop})",
                    found.worst, found.violation
                );
            }
            round += 1;
            best.refinements = round;
            let m = nlp.constraint_count();
            working.rows.extend(m - found.added..m);
            match nlp.constraint_scales().filter(|s| s.len() == m) {
                Some(scales) => working.scales = scales,
                None => working.scales.resize(m, f64::INFINITY),
            }
            // the objective scaled to 1 within a trust region first: SLSQP's first step from its
            // identity Hessian then mostly restores the rows added, near the plan; if that finds
            // no feasible point or loses more than REFINEMENT_LOSS of the objective, the unscaled
            // objective from the same point too, and the better of the two
            let before = best.objective;
            let mut attempt: Option<Attempt> = None;
            for scale in [Some(1.0 / before.abs()), None] {
                if budget.spent.is_some() {
                    break;
                }
                let trust = scale.map(|_| REFINEMENT_TRUST);
                let setup =
                    RunSetup { trust, ..RunSetup::new(scale.filter(|s| s.is_finite()), self.settings.algorithm) };
                let next = self.screened(nlp, &best.x, None, setup, working, budget);
                best.evaluations += next.outcome.evaluations;
                best.seconds += next.outcome.seconds;
                let better = |a: &Attempt| a.outcome.status != Status::Infeasible && a.outcome.objective.is_finite();
                attempt = match attempt {
                    Some(kept)
                        if better(&kept) && (!better(&next) || kept.outcome.objective >= next.outcome.objective) =>
                    {
                        Some(kept)
                    }
                    _ => Some(next),
                };
                if attempt
                    .as_ref()
                    .is_some_and(|a| better(a) && a.outcome.objective >= before - REFINEMENT_LOSS * before.abs())
                {
                    break;
                }
            }
            let Some(attempt) = attempt.filter(|a| a.outcome.status != Status::Infeasible) else {
                break format!(
                    "{} is exceeded by {:e} between the samples, and no point of refinement round {round} holds the rows added there",
                    found.worst, found.violation
                );
            };
            let (evaluations, seconds) = (best.evaluations, best.seconds);
            *best = SolveOutcome {
                evaluations,
                seconds,
                refinements: round,
                message: attempt.outcome.message.clone().or(best.message.take()),
                ..attempt.outcome
            };
        };
        if let Some((x, (objective, max_violation))) = start
            && nlp.refine(x).violation <= tolerance
        {
            best.x = x.to_vec();
            best.objective = objective;
            best.max_violation = max_violation;
        }
        Some(reason)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::nlp::{NlpSolver, Refinement};
    use crate::problem::SolverConfig;

    /// Maximise `x` on `[-2, 2]` subject to `x <= 1` at the rows; between them the bound is
    /// `x <= limit` (a continuous-time bound the rows sample), which `refine` adds as a row when
    /// `adds` (else it only reports it).
    struct Toy {
        limit: f64,
        adds: bool,
        rows: usize,
    }

    impl Nlp for Toy {
        fn dimension(&self) -> usize {
            1
        }
        fn constraint_count(&self) -> usize {
            1 + self.rows
        }
        fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
            (vec![-2.0], vec![2.0])
        }
        fn evaluate(&mut self, x: &[f64], g: &mut [f64], d: Option<(&mut [f64], &mut [f64])>) -> Result<f64, String> {
            g[0] = x[0] - 1.0;
            for row in g.iter_mut().skip(1) {
                *row = x[0] - self.limit;
            }
            if let Some((gradient, jacobian)) = d {
                gradient[0] = 1.0;
                jacobian.fill(1.0);
            }
            Ok(x[0])
        }
        fn refine(&mut self, x: &[f64]) -> Refinement {
            let violation = (x[0] - self.limit).max(0.0);
            let added = usize::from(self.adds && violation > 0.0 && self.rows == 0);
            self.rows += added;
            Refinement { violation, added, worst: "the bound between the rows".into() }
        }
    }

    fn solve(toy: &mut Toy, x0: f64) -> SolveOutcome {
        NloptSolver { settings: SolverConfig::default() }.solve(toy, &[x0])
    }

    #[test]
    fn a_plan_that_exceeds_a_bound_between_its_rows_is_refined_until_it_holds() {
        let mut toy = Toy { limit: 0.5, adds: true, rows: 0 };
        let outcome = solve(&mut toy, 0.0);
        assert_eq!(outcome.status, Status::Converged, "{outcome:?}");
        assert!((outcome.x[0] - 0.5).abs() <= 1e-6, "{outcome:?}");
        assert_eq!(toy.rows, 1, "one row added");
    }

    #[test]
    fn a_plan_that_cannot_be_refined_ends_with_the_status_that_says_so_at_its_clean_start() {
        // nothing can be added: the optimum at the rows (x = 1) stays violated between them,
        // and the solve returns its start, which holds the bound
        let mut toy = Toy { limit: 0.5, adds: false, rows: 0 };
        let outcome = solve(&mut toy, 0.25);
        assert_eq!(outcome.status, Status::InfeasibleBetweenSamples, "{outcome:?}");
        assert_eq!(outcome.x, vec![0.25], "the start, which holds every bound");
        assert!(outcome.message.as_deref().is_some_and(|m| m.contains("the bound between the rows")), "{outcome:?}");
        // a start that violates the bound too: the last point, still with the honest status
        let mut toy = Toy { limit: -1.0, adds: false, rows: 0 };
        let outcome = solve(&mut toy, 0.25);
        assert_eq!(outcome.status, Status::InfeasibleBetweenSamples, "{outcome:?}");
    }
}
