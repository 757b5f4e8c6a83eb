//! The planner of letter Problem 1: from seeded random feasible starts, every optimum
//! satisfies every constraint to 1e-6, starts exactly at `q0`, and is never worse than its start;
//! AS plans beat their random start on the exact Gramian; scenarios that exclude the start or
//! whose input bounds cannot be met give an error or the `infeasible` status, never a panic or a
//! NaN next to a successful status; an initial guess that disagrees with the start is refused with
//! the control point named.
//!
//! Run with `cargo test -p flatsense --release --test integration planner -- --nocapture` to see the counts.
//! The objective gradient against finite differences is in `gradients.rs`, the constraint rows in
//! `constraint_rows.rs`.

use crate::common::{QUADROTOR_PATH, UNICYCLE_PATH, quadrotor_problem, unicycle_problem};
use flatsense::AnyProblem;
use flatsense::Error;
use flatsense::experiment::run_path;
use flatsense::gramian::Method;
use flatsense::linalg::wrap_angle;
use flatsense::model::FlatSystem;
use flatsense::plan::{Evaluator, InitialGuess, NloptSolver, PlanOutcome, Status, initial_decision, solve};
use flatsense::problem::{FEASIBILITY_TOLERANCE, Problem};
use flatsense::scenario::Scenario;

/// The tolerance on the constraints at an optimum (constraint units; the library's feasibility
/// tolerance).
const CONSTRAINT_TOLERANCE: f64 = 1e-6;

/// The tolerance on `q(t0) - q0` (state units, angles wrapped).
const START_TOLERANCE: f64 = 1e-9;

/// `cond(G)` of `method`'s Gramian along the plan of `outcome`.
fn gramian_condition<M, const N: usize, const K: usize, const NE: usize>(
    problem: &Problem<M, N, K, NE>,
    method: Method,
    outcome: &PlanOutcome,
) -> f64
where
    M: FlatSystem<N, K, NE>,
{
    let points = problem.control_points(&outcome.control_points).expect("the plan's control points");
    let mut traj = flatsense::trajectory::Trajectory::new();
    problem.sampler().sample(&problem.model, &points, &mut traj).expect("the plan samples");
    let g = problem.gramian(method, &traj).expect("the plan's Gramian");
    let eigenvalues = nalgebra::DMatrix::from_fn(N, N, |i, k| g[(i, k)]).symmetric_eigenvalues();
    eigenvalues.max() / eigenvalues.min()
}

/// Plans `method` on `problem` from the random feasible start `(seed, index)` and checks the
/// outcome against the start; returns the outcome and `lambda_min` of the start's exact Gramian.
pub(crate) fn plan_from_random_start<M, const N: usize, const K: usize, const NE: usize>(
    case: &str,
    problem: &Problem<M, N, K, NE>,
    method: Method,
    seed: u64,
    index: u64,
) -> (PlanOutcome, f64)
where
    M: FlatSystem<N, K, NE>,
{
    let label = format!("{case} {method} start ({seed}, {index})");
    let x0 = initial_decision(problem, InitialGuess::Random { seed, index })
        .unwrap_or_else(|e| panic!("{label}: no random feasible start: {e}"));
    // the start as the method's evaluator sees it: feasible, with a finite objective
    let mut evaluator = Evaluator::new(problem, method);
    let start = evaluator.evaluate(&x0).unwrap_or_else(|e| panic!("{label}: the start cannot be evaluated: {e}"));
    let start_violation = evaluator.constraints().iter().fold(0.0f64, |m, &g| m.max(g));
    assert!(start_violation <= 1e-9, "{label}: the random start violates a constraint by {start_violation:e}");
    assert!(start.mu_norm.is_finite() && start.mu_norm > 0.0, "{label}: start objective {}", start.mu_norm);
    let start_lambda_as = Evaluator::new(problem, Method::As)
        .evaluate(&x0)
        .unwrap_or_else(|e| panic!("{label}: the start's exact Gramian: {e}"))
        .lambda_min;

    let solver = NloptSolver { settings: problem.solver.clone() };
    let outcome = solve(problem, method, &solver, &x0);
    let numbers = [outcome.objective, outcome.lambda_min, outcome.lambda_min_as, outcome.max_violation];
    assert!(numbers.iter().all(|v| v.is_finite()), "{label}: non-finite number in {numbers:?}");
    assert!(outcome.solve_seconds.is_finite() && outcome.solve_seconds >= 0.0);
    assert!(outcome.evaluations >= 1, "{label}: no evaluation counted");

    // a feasible start gives a feasible result
    assert!(
        !matches!(outcome.status, Status::Infeasible | Status::Initial),
        "{label}: status {} from a feasible start ({:?})",
        outcome.status,
        outcome.message
    );
    assert!(
        outcome.max_violation <= CONSTRAINT_TOLERANCE,
        "{label}: the plan violates a constraint by {:e}",
        outcome.max_violation
    );
    // the objective never falls below the start's
    // (to rounding: the solver's values are the real parts of the dual-number pass)
    assert!(
        outcome.objective >= start.mu_norm * (1.0 - 1e-12),
        "{label}: objective {} below the start's {}",
        outcome.objective,
        start.mu_norm
    );
    assert_eq!(outcome.initial_guess, rows_of(&evaluator.control_points(&x0)), "{label}: initial_guess");

    // the plan's control points, re-evaluated from scratch: every constraint (and the initial
    // state mismatch) within tolerance, the same objective
    let e = problem.evaluate(&outcome.control_points).unwrap_or_else(|e| panic!("{label}: the plan: {e}"));
    assert!(
        e.max_violation <= CONSTRAINT_TOLERANCE && e.feasible,
        "{label}: evaluate finds a violation {:e} ({})",
        e.max_violation,
        e.worst_constraint
    );
    let own = &e.methods[&method];
    // the solver's values come from the gradient pass, `evaluate`'s from the f64 pass: the same
    // formulas rounded differently, which the mu-norm and lambda_min amplify by up to cond(G)
    // (~1e8 at some quadrotor optima)
    let tolerance = 1e-9_f64.max(10.0 * f64::EPSILON * gramian_condition(problem, method, &outcome));
    assert!(
        (own.mu_norm - outcome.objective).abs() <= tolerance * outcome.objective,
        "{label}: objective {} but evaluate gives {} (tolerance {tolerance:.1e})",
        outcome.objective,
        own.mu_norm
    );
    assert!((own.lambda_min - outcome.lambda_min).abs() <= tolerance * own.lambda_min.abs());
    let exact = e.methods[&Method::As].lambda_min;
    assert!((exact - outcome.lambda_min_as).abs() <= 1e-9 * exact.abs(), "{label}: lambda_min_as");

    // the planned initial state is q0 (angles wrapped)
    assert_eq!(e.initial_state.len(), N);
    for c in 0..N {
        let d = e.initial_state[c] - problem.initial_state[c];
        let d = if problem.model.angle_components().contains(&c) { wrap_angle(d) } else { d };
        assert!(
            d.abs() <= START_TOLERANCE,
            "{label}: q(t0)[{c}] = {} but q0[{c}] = {}",
            e.initial_state[c],
            problem.initial_state[c]
        );
    }
    for d in 0..K {
        assert!((outcome.control_points[0][d] - problem.initial_state[d]).abs() <= START_TOLERANCE);
    }
    (outcome, start_lambda_as)
}

fn rows_of<const K: usize>(points: &[nalgebra::SVector<f64, K>]) -> Vec<Vec<f64>> {
    points.iter().map(|p| p.iter().copied().collect()).collect()
}

#[test]
fn unicycle_optima_are_feasible_start_at_q0_and_improve_on_the_start() {
    let problem = unicycle_problem();
    for method in [Method::As, Method::AsFl] {
        for index in 0..3 {
            plan_from_random_start("unicycle", &problem, method, 7, index);
        }
    }
    for method in [Method::AsFlBrunovsky, Method::AsFlCorrected] {
        plan_from_random_start("unicycle", &problem, method, 7, 0);
    }
}

#[test]
fn quadrotor_optima_are_feasible_start_at_q0_and_improve_on_the_start() {
    let problem = quadrotor_problem();
    for method in [Method::As, Method::AsFl] {
        for index in 0..3 {
            plan_from_random_start("quadrotor", &problem, method, 7, index);
        }
    }
    for method in [Method::AsFlBrunovsky, Method::AsFlCorrected] {
        plan_from_random_start("quadrotor", &problem, method, 7, 0);
    }
}

/// The planner's target: `lambda_min_as` of the AS plan above that of its random start on >= 95 % of
/// starts (here >= 18 of 20 seeded starts of the unicycle).
#[test]
fn unicycle_as_plans_beat_their_random_start_on_the_exact_gramian() {
    let problem = unicycle_problem();
    let starts = 20;
    let mut better = 0;
    for index in 0..starts {
        let (outcome, start) = plan_from_random_start("unicycle", &problem, Method::As, 1, index);
        println!(
            "start {index:>2}: {:<16} {:>4} evaluations, lambda_min_as {:>10.4} from {start:>10.4}",
            outcome.status.name(),
            outcome.evaluations,
            outcome.lambda_min_as
        );
        if outcome.lambda_min_as > start {
            better += 1;
        } else {
            println!("start {index}: lambda_min_as {} <= start's {start} ({})", outcome.lambda_min_as, outcome.status);
        }
    }
    println!("unicycle AS: lambda_min_as above the random start's on {better} of {starts} starts");
    assert!(better >= 18, "only {better} of {starts} AS plans beat their random start");
}

/// The shipped scenario's text with `from` replaced by `to` (which must occur).
fn edited(name: &str, edits: &[(&str, &str)]) -> String {
    let mut text = Scenario::builtin(name).expect("shipped scenario").to_owned();
    for (from, to) in edits {
        assert!(text.contains(from), "{from:?} is not in the {name} scenario");
        text = text.replace(from, to);
    }
    text
}

/// Asserts the documented shape of an outcome: numbers finite unless the status says the solve
/// failed, and a violation above the tolerance only when the status is `infeasible`.
fn assert_honest(label: &str, o: &PlanOutcome) {
    assert!(o.max_violation.is_finite() && o.max_violation >= 0.0, "{label}: max_violation {}", o.max_violation);
    assert!(o.solve_seconds.is_finite());
    assert!(o.control_points.iter().flatten().all(|v| v.is_finite()), "{label}: non-finite control point");
    let failed = matches!(o.status, Status::Infeasible | Status::NumericalFailure);
    if !failed {
        let numbers = [o.objective, o.lambda_min, o.lambda_min_as];
        assert!(numbers.iter().all(|v| v.is_finite()), "{label}: status {} with {numbers:?}", o.status);
    }
    if o.max_violation > FEASIBILITY_TOLERANCE {
        assert_eq!(o.status, Status::Infeasible, "{label}: violation {:e}", o.max_violation);
    }
}

#[test]
fn bounds_that_exclude_the_start_are_rejected_by_validation_and_by_the_constructor() {
    let text = edited("unicycle", &[("x = [0.0, 15.0]", "x = [0.0, 5.0]")]);
    let error = Scenario::from_toml_str(&text).expect_err("q0 x = 14 lies outside x = [0, 5]");
    assert_eq!(error.field(), Some("estimation.initial_state[0]"), "{error}");
    assert!(error.to_string().contains("bounds.state.x"), "{error}");

    // the same scenario without validation (a library user may skip it): the problem's
    // constructor runs the same check
    let unchecked: Scenario = toml::from_str(&text).expect("the text is well formed");
    match AnyProblem::from_scenario(&unchecked) {
        Err(Error::Scenario(e)) => assert_eq!(e, error),
        other => panic!("a start outside x = [0, 5] built a problem: {:?}", other.map(|_| ())),
    }
}

#[test]
fn unicycle_forced_to_turn_has_no_random_path_and_plans_infeasible() {
    // omega >= 0.5 rad/s at v = 1 m/s: a left turn of radius <= 2 m from (14, 1) heading -x dips
    // below y = 1 - 2 = -1 m within the horizon, out of the box
    let text = edited(
        "unicycle",
        &[("omega = [-1.0, 1.0]", "omega = [0.5, 1.0]"), ("max_attempts = 20000", "max_attempts = 2000")],
    );
    let scenario = Scenario::from_toml_str(&text).expect("the edit passes validation");
    let problem = AnyProblem::from_scenario(&scenario).expect("the problem builds");
    let error = problem.plan(Method::As, InitialGuess::Random { seed: 1, index: 0 }).expect_err("no random path");
    assert!(error.to_string().contains("random.max_attempts"), "{error}");
    let path: Vec<Vec<f64>> = UNICYCLE_PATH.iter().map(|p| p.to_vec()).collect();
    for method in [Method::As, Method::AsFl] {
        let o = problem.plan(method, InitialGuess::Points(&path)).expect("the guess agrees with the start");
        assert_honest("omega = [0.5, 1]", &o);
        assert_eq!(o.status, Status::Infeasible, "{method}: max_violation {:e}", o.max_violation);
    }
    // the experiment records the path as failed instead of aborting
    let AnyProblem::Unicycle(p) = &problem else { panic!("a unicycle") };
    let settings = flatsense::experiment::ExperimentSettings {
        paths: 1,
        runs: 1,
        seed: 1,
        methods: vec![flatsense::experiment::PathMethod::Random],
        estimators: flatsense::estimate::EstimatorKind::DEFAULT.to_vec(),
        truth: flatsense::estimate::TruthProtocol::OnPlan,
        control: flatsense::estimate::Control::OpenLoop,
        online: Default::default(),
    };
    let r = run_path(p, &settings, 0);
    assert!(r.methods.is_empty());
    assert!(r.error.as_deref().is_some_and(|e| e.contains("random.max_attempts")), "{:?}", r.error);
}

#[test]
fn quadrotor_that_cannot_hover_has_no_random_path_and_plans_infeasible() {
    // thrust >= 6.5 N > m g = 4.905 N: the quadrotor accelerates at >= 3.2 m/s^2 at all times
    let text = edited(
        "quadrotor",
        &[("thrust = [4.0, 7.0]", "thrust = [6.5, 7.0]"), ("max_attempts = 20000", "max_attempts = 2000")],
    );
    let scenario = Scenario::from_toml_str(&text).expect("the edit passes validation");
    let problem = AnyProblem::from_scenario(&scenario).expect("the problem builds");
    let error = problem.plan(Method::AsFl, InitialGuess::Random { seed: 1, index: 0 }).expect_err("no random path");
    assert!(error.to_string().contains("random.max_attempts"), "{error}");
    let path: Vec<Vec<f64>> = QUADROTOR_PATH.iter().map(|p| p.to_vec()).collect();
    for method in [Method::As, Method::AsFl] {
        let o = problem.plan(method, InitialGuess::Points(&path)).expect("the guess agrees with the start");
        assert_honest("thrust = [6.5, 7]", &o);
        assert_eq!(o.status, Status::Infeasible, "{method}: max_violation {:e}", o.max_violation);
    }
}

/// The first error of planning from `points`.
fn guess_error(problem: &AnyProblem, points: &[[f64; 2]]) -> String {
    let rows: Vec<Vec<f64>> = points.iter().map(|p| p.to_vec()).collect();
    match problem.plan(Method::AsFl, InitialGuess::Points(&rows)) {
        Ok(o) => {
            panic!("accepted the guess {points:?}, which disagrees with the start (planned from {:?})", o.initial_guess)
        }
        Err(e) => e.to_string(),
    }
}

#[test]
fn an_initial_guess_that_disagrees_with_the_start_names_the_control_point() {
    let unicycle = AnyProblem::from_scenario(&Scenario::load("unicycle").expect("shipped")).expect("valid");
    let mut moved = UNICYCLE_PATH;
    moved[0] = [13.0, 1.0];
    assert!(guess_error(&unicycle, &moved).starts_with("control_points[0]:"), "{}", guess_error(&unicycle, &moved));
    let mut off_ray = UNICYCLE_PATH;
    off_ray[1] = [12.5, 2.0];
    let message = guess_error(&unicycle, &off_ray);
    assert!(message.starts_with("control_points[1]:") && message.contains("heading"), "{message}");
    let mut behind = UNICYCLE_PATH;
    behind[1] = [15.0, 1.0];
    assert!(guess_error(&unicycle, &behind).starts_with("control_points[1]:"));
    // far enough that |P1|^2 overflows: the relative tolerance must not become infinite
    let mut far = UNICYCLE_PATH;
    far[0] = [1e300, 1.0];
    assert!(guess_error(&unicycle, &far).starts_with("control_points[0]:"), "{}", guess_error(&unicycle, &far));

    let quadrotor = AnyProblem::from_scenario(&Scenario::load("quadrotor").expect("shipped")).expect("valid");
    let mut moved = QUADROTOR_PATH;
    moved[0] = [10.0, 2.0];
    assert!(guess_error(&quadrotor, &moved).starts_with("control_points[0]:"), "{}", guess_error(&quadrotor, &moved));
    let mut moving = QUADROTOR_PATH;
    moving[1] = [10.5, 1.0];
    let message = guess_error(&quadrotor, &moving);
    assert!(message.starts_with("control_points[1]:"), "{message}");
    let mut far = QUADROTOR_PATH;
    far[0] = [1e300, 1.0];
    assert!(guess_error(&quadrotor, &far).starts_with("control_points[0]:"), "{}", guess_error(&quadrotor, &far));

    // the shipped paths themselves are accepted
    for (problem, path) in [(&unicycle, &UNICYCLE_PATH[..]), (&quadrotor, &QUADROTOR_PATH[..])] {
        let rows: Vec<Vec<f64>> = path.iter().map(|p| p.to_vec()).collect();
        let o = problem.plan(Method::AsFl, InitialGuess::Points(&rows)).expect("agrees with the start");
        assert_eq!(o.initial_guess.len(), rows.len());
        assert!(o.max_violation <= CONSTRAINT_TOLERANCE, "{}", o.max_violation);
    }
}

/// `optimise` (the solver alone, what a replan runs) ends where `solve` does: the same point,
/// objective, status and evaluations, on both constraint-row handlings.
fn optimise_matches_solve<M, const N: usize, const K: usize, const NE: usize>(
    case: &str,
    problem: &Problem<M, N, K, NE>,
) where
    M: FlatSystem<N, K, NE>,
{
    let solver = NloptSolver { settings: problem.solver.clone() };
    for method in [Method::As, Method::AsFl] {
        let x0 = initial_decision(problem, InitialGuess::Random { seed: 3, index: 1 }).expect("a random start");
        let full = solve(problem, method, &solver, &x0);
        let bare = flatsense::plan::optimise(problem, method, &solver, &x0);
        let label = format!("{case} {method}");
        assert_eq!(bare.x, full.x, "{label}: the point");
        assert_eq!(bare.objective.to_bits(), full.objective.to_bits(), "{label}: the objective");
        assert_eq!((bare.status, bare.evaluations), (full.status, full.evaluations), "{label}");
        assert_eq!(bare.max_violation.to_bits(), full.max_violation.to_bits(), "{label}: the violation");
    }
}

#[test]
fn the_solver_alone_ends_where_a_solve_does() {
    optimise_matches_solve("unicycle", &unicycle_problem());
    optimise_matches_solve("quadrotor", &quadrotor_problem());
}
