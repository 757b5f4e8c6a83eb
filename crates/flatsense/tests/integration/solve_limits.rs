//! A solve's limits and statuses mean what they say: `solver.max_evaluations` and
//! `solver.max_seconds` bound the whole solve (every screening round and fallback run), a solve
//! never ends below its feasible start, a problem whose points cannot be evaluated is a
//! numerical failure (never "infeasible" with zero violation), and a converged solve carries no
//! note of the trial points its line searches stepped back from.

use crate::common::{car_problem, quadrotor_problem, unicycle_problem};
use flatsense::gramian::Method;
use flatsense::model::FlatSystem;
use flatsense::plan::{InitialGuess, NloptSolver, Nlp, NlpSolver, Status, plan};
use flatsense::problem::{Problem, SolverConfig};

/// Plans `problem` from three seeded starts with the solver settings changed by `edit`.
fn plans<M, const N: usize, const K: usize, const NE: usize>(
    mut problem: Problem<M, N, K, NE>,
    method: Method,
    edit: impl Fn(&mut SolverConfig),
) -> Vec<flatsense::PlanOutcome>
where
    M: FlatSystem<N, K, NE>,
{
    edit(&mut problem.solver);
    (0..3)
        .map(|index| plan(&problem, method, InitialGuess::Random { seed: 1, index }).expect("a random start"))
        .collect()
}

#[test]
fn max_evaluations_bounds_the_whole_solve() {
    for limit in [1, 7, 40] {
        let set = |s: &mut SolverConfig| s.max_evaluations = Some(limit);
        // the unicycle screens its rows in rounds; the quadrotor hands SLSQP its block maxima
        let unicycle = plans(unicycle_problem(), Method::As, set);
        let quadrotor = plans(quadrotor_problem(), Method::AsFl, set);
        for (case, outcomes) in [("unicycle", unicycle), ("quadrotor", quadrotor)] {
            for o in &outcomes {
                assert!(o.evaluations <= limit, "{case}, limit {limit}: {} evaluations", o.evaluations);
                assert!(o.evaluations >= 1, "{case}, limit {limit}: the start is evaluated");
                // every one of these solves needs more than 40 evaluations to converge
                assert_eq!(o.status, Status::IterationLimit, "{case}, limit {limit}");
                assert!(o.max_violation <= 1e-6 && o.objective.is_finite(), "{case}: {o:?}");
            }
        }
    }
    // the same limit is a bound that does not bind a solve that needs less
    for o in plans(quadrotor_problem(), Method::As, |s| s.max_evaluations = Some(1000)) {
        assert!(o.status == Status::Converged && o.evaluations < 1000, "{o:?}");
    }
}

#[test]
fn max_seconds_bounds_the_whole_solve() {
    // a microsecond leaves NLopt one evaluation at most, and no room for more rounds or runs
    for o in plans(unicycle_problem(), Method::AsFl, |s| s.max_seconds = 1e-6) {
        assert_eq!(o.status, Status::TimeLimit, "{o:?}");
        assert!(o.evaluations <= 3, "{} evaluations after the time ran out", o.evaluations);
        assert!(o.max_violation <= 1e-6 && o.objective.is_finite(), "{o:?}");
    }
}

#[test]
fn a_stalled_solve_is_rescued_within_its_budget() {
    // From this start SLSQP stalls twice (unscaled and scaled) on the car's block maxima; the
    // rescue's capped CCSAQ steps hand it a point it converges from. Uncapped, CCSAQ climbed for
    // its whole share of 300 evaluations (and 6 s in its dual subproblem) to a lower optimum.
    let problem = car_problem();
    let start = InitialGuess::Random { seed: 1, index: 99 };
    let o = plan(&problem, Method::AsFl, start).expect("a random start");
    let f0 = problem.evaluate(&o.initial_guess).expect("the start evaluates").methods[&Method::AsFl].mu_norm;
    assert_eq!(o.status, Status::Converged, "{o:?}");
    assert!(o.evaluations < 300, "{} evaluations", o.evaluations);
    assert!(o.objective > 3.0 * f0 && o.max_violation <= 1e-6, "f0 = {f0}: {o:?}");
}

/// `f = -(x - 2)^2` on `[-5, 5]`, one constraint `g = x - 4 <= 0`; evaluations fail as
/// `fails` says (given the point and whether derivatives were asked).
struct Toy<F: Fn(f64, bool) -> bool> {
    fails: F,
    infeasible: bool,
    /// evaluations that failed
    failures: usize,
}

impl<F: Fn(f64, bool) -> bool> Nlp for Toy<F> {
    fn dimension(&self) -> usize {
        1
    }
    fn constraint_count(&self) -> usize {
        1
    }
    fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
        (vec![-5.0], vec![5.0])
    }
    fn evaluate(&mut self, x: &[f64], g: &mut [f64], d: Option<(&mut [f64], &mut [f64])>) -> Result<f64, String> {
        if (self.fails)(x[0], d.is_some()) {
            self.failures += 1;
            return Err("non-finite value in the toy Gramian".into());
        }
        // infeasible: g = 1 everywhere
        g[0] = if self.infeasible { 1.0 } else { x[0] - 4.0 };
        if let Some((gradient, jacobian)) = d {
            gradient[0] = -2.0 * (x[0] - 2.0);
            jacobian[0] = if self.infeasible { 0.0 } else { 1.0 };
        }
        Ok(-(x[0] - 2.0).powi(2))
    }
}

#[test]
fn a_solve_never_ends_below_its_feasible_start() {
    // the start's derivatives cannot be computed (its values can): NLopt cannot move from it
    let mut toy = Toy { fails: |x: f64, derivatives| derivatives && x == 1.5, infeasible: false, failures: 0 };
    let o = NloptSolver { settings: SolverConfig::default() }.solve(&mut toy, &[1.5]);
    assert!(o.objective >= -0.25, "{o:?}");
    assert_eq!(o.x, vec![1.5]);
    assert!(o.max_violation <= 0.0);
    // an evaluable start: the optimum
    let mut toy = Toy { fails: |_: f64, _| false, infeasible: false, failures: 0 };
    let o = NloptSolver { settings: SolverConfig::default() }.solve(&mut toy, &[1.5]);
    assert_eq!(o.status, Status::Converged);
    assert!((o.x[0] - 2.0).abs() < 1e-3 && o.objective >= -0.25, "{o:?}");
}

#[test]
fn points_that_cannot_be_evaluated_are_a_numerical_failure_not_infeasibility() {
    let mut toy = Toy { fails: |_: f64, _| true, infeasible: false, failures: 0 };
    let o = NloptSolver { settings: SolverConfig::default() }.solve(&mut toy, &[1.5]);
    assert_eq!(o.status, Status::NumericalFailure, "{o:?}");
    assert!(o.max_violation.is_nan(), "no point was evaluated: the violation is unknown, {o:?}");
    assert!(o.message.is_some_and(|m| m.contains("non-finite")));
    // points that evaluate but violate a constraint everywhere: infeasible, with the violation
    let mut toy = Toy { fails: |_: f64, _| false, infeasible: true, failures: 0 };
    let o = NloptSolver { settings: SolverConfig::default() }.solve(&mut toy, &[1.5]);
    assert_eq!(o.status, Status::Infeasible, "{o:?}");
    assert_eq!(o.max_violation, 1.0);
}

/// `f = -(x0 - 2)^2 - x1^2`, `g = (x1 - 0.5, x0 - 4)`, with `x1` between `pinned` bounds.
struct Pinned {
    pinned: (f64, f64),
}

impl Nlp for Pinned {
    fn dimension(&self) -> usize {
        2
    }
    fn constraint_count(&self) -> usize {
        2
    }
    fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
        (vec![-5.0, self.pinned.0], vec![5.0, self.pinned.1])
    }
    fn evaluate(&mut self, x: &[f64], g: &mut [f64], d: Option<(&mut [f64], &mut [f64])>) -> Result<f64, String> {
        g.copy_from_slice(&[x[1] - 0.5, x[0] - 4.0]);
        if let Some((gradient, jacobian)) = d {
            gradient.copy_from_slice(&[-2.0 * (x[0] - 2.0), -2.0 * x[1]]);
            jacobian.copy_from_slice(&[0.0, 1.0, 1.0, 0.0]);
        }
        Ok(-(x[0] - 2.0).powi(2) - x[1] * x[1])
    }
    fn constraint_name(&self, i: usize) -> Option<String> {
        Some(["x1 at most 0.5", "x0 at most 4"][i].to_string())
    }
}

#[test]
fn a_violated_constraint_that_no_free_variable_moves_ends_the_solve_at_its_start() {
    // a constant violated row (zero gradient everywhere): one evaluation, the row named
    let mut toy = Toy { fails: |_: f64, _| false, infeasible: true, failures: 0 };
    let o = NloptSolver { settings: SolverConfig::default() }.solve(&mut toy, &[1.5]);
    assert_eq!((o.status, o.evaluations), (Status::Infeasible, 1), "{o:?}");
    let message = o.message.expect("a message");
    assert!(
        message.contains("constraint 0 is violated by 1e0") && message.contains("no decision variable"),
        "{message}"
    );
    // the row moves only with a variable its bounds pin: the same, named by the problem
    let mut pinned = Pinned { pinned: (1.0, 1.0) };
    let o = NloptSolver { settings: SolverConfig::default() }.solve(&mut pinned, &[4.5, 1.0]);
    assert_eq!((o.status, o.evaluations), (Status::Infeasible, 1), "{o:?}");
    assert!(o.message.as_deref().is_some_and(|m| m.starts_with("x1 at most 0.5 is violated by 5e-1")), "{o:?}");
    // the same variable free: SLSQP moves it and converges to the optimum
    let mut free = Pinned { pinned: (-5.0, 5.0) };
    let o = NloptSolver { settings: SolverConfig::default() }.solve(&mut free, &[4.5, 1.0]);
    assert_eq!(o.status, Status::Converged, "{o:?}");
    assert!(o.evaluations > 1 && (o.x[0] - 2.0).abs() < 1e-3 && o.x[1].abs() < 1e-3, "{o:?}");
    // a violated row that a free variable moves (x0 = 4.5 > 4) does not end the solve either
    let mut movable = Pinned { pinned: (0.25, 0.25) };
    let o = NloptSolver { settings: SolverConfig::default() }.solve(&mut movable, &[4.5, 0.25]);
    assert_eq!(o.status, Status::Converged, "{o:?}");
    assert!(o.evaluations > 1 && (o.x[0] - 2.0).abs() < 1e-3, "{o:?}");
}

#[test]
fn a_start_that_cannot_be_evaluated_ends_the_solve_there() {
    // NLopt's SLSQP reads no constraint at a point without a finite objective: run from such a
    // start it would step on constraint values never written (what the heap held before)
    let mut toy = Toy { fails: |x: f64, _| x == 4.5, infeasible: false, failures: 0 };
    let o = NloptSolver { settings: SolverConfig::default() }.solve(&mut toy, &[4.5]);
    assert_eq!(o.status, Status::NumericalFailure, "{o:?}");
    assert_eq!(toy.failures, o.evaluations, "no point but the start was evaluated: {o:?}");
    assert_eq!(o.x, vec![4.5]);
    assert!(o.message.is_some_and(|m| m.contains("non-finite")));
}

#[test]
fn a_converged_solve_carries_no_note_of_failed_trial_points() {
    // a trial point beyond x = 3 fails: SLSQP's first step from 0 overshoots there, steps back
    let mut toy = Toy { fails: |x: f64, _| x > 3.0, infeasible: false, failures: 0 };
    let o = NloptSolver { settings: SolverConfig::default() }.solve(&mut toy, &[0.0]);
    assert_eq!(o.status, Status::Converged, "{o:?}");
    assert!((o.x[0] - 2.0).abs() < 1e-3, "{o:?}");
    assert!(toy.failures > 0, "the line search must have met a failing point for this test");
    assert_eq!(o.message, None);
}
