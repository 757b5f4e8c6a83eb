//! Problem 1 as an [`Nlp`] and the `plan` entry point.

use super::blocks::BlockMaxima;
use super::decision::Decision;
use super::evaluator::Evaluator;
use super::nlopt::NloptSolver;
use super::nlp::{NlpSolver, SolveOutcome};
use super::problem_nlp::{Observe, ProblemNlp};
use super::random::{path_rng, random_feasible};
use super::status::Status;
use crate::error::Error;
use crate::gramian::Method;
use crate::model::FlatSystem;
use crate::objective::spectrum;
use crate::problem::Problem;
use crate::problem::{BetweenSamples, ConstraintRows, FINE_REFINEMENT};
use crate::sensor::Sensor;
use crate::trajectory::Trajectory;

/// The result of planning one path.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanOutcome {
    /// the method whose Gramian was maximised
    pub method: Method,
    /// how the solve ended
    pub status: Status,
    /// objective evaluations (the `iterations` of the JSON outputs)
    pub evaluations: usize,
    /// refinement rounds: solver runs again after the plan was found exceeding a bound between
    /// its samples
    pub refinements: usize,
    /// wall time of the solve, s
    pub solve_seconds: f64,
    /// `||G||_mu` of the method's Gramian at the plan
    pub objective: f64,
    /// `lambda_min` of the method's Gramian at the plan
    pub lambda_min: f64,
    /// `lambda_min` of the exact (`as`) Gramian at the plan
    pub lambda_min_as: f64,
    /// largest constraint violation at the plan (>= 0)
    pub max_violation: f64,
    /// the plan's constraints on a grid ten times finer than the samples the solver saw
    /// ([`Problem::check_between_samples`]); `Err` with the reason when that grid cannot be
    /// sampled (a violation too)
    pub between_samples: Result<BetweenSamples, String>,
    /// the decision vector of the plan
    pub x: Vec<f64>,
    /// all `L` control points of the plan
    pub control_points: Vec<Vec<f64>>,
    /// all `L` control points of the initial guess
    pub initial_guess: Vec<Vec<f64>>,
    /// the solver's last evaluation error, if any
    pub message: Option<String>,
}

fn rows<const K: usize>(points: &[nalgebra::SVector<f64, K>]) -> Vec<Vec<f64>> {
    points.iter().map(|p| p.iter().copied().collect()).collect()
}

/// Maximises `||G_c||_mu` of `method` over the decision vector from `x0` with `solver`, handing
/// it the constraint rows as `problem.solver.constraint_rows` says.
pub fn solve<M, S: Sensor, const N: usize, const K: usize, const NE: usize>(
    problem: &Problem<M, N, K, NE, S>,
    method: Method,
    solver: &dyn NlpSolver,
    x0: &[f64],
) -> PlanOutcome
where
    M: FlatSystem<N, K, NE>,
{
    solve_observed(problem, method, solver, x0, None)
}

/// [`solve`], showing every evaluation to `observer` when one is given.
pub fn solve_observed<M, S: Sensor, const N: usize, const K: usize, const NE: usize>(
    problem: &Problem<M, N, K, NE, S>,
    method: Method,
    solver: &dyn NlpSolver,
    x0: &[f64],
    observer: Option<&mut dyn Observe>,
) -> PlanOutcome
where
    M: FlatSystem<N, K, NE>,
{
    let mut evaluator = Evaluator::new(problem, method);
    let initial_guess = rows(&evaluator.control_points(x0));
    let outcome = optimise_with(&mut evaluator, solver, x0, observer);
    let control_points = rows(&evaluator.control_points(&outcome.x));
    let between_samples = problem.check_between_samples(&control_points, FINE_REFINEMENT).map_err(|e| e.to_string());
    // spectra at the plan (the exact Gramian too)
    let (lambda_min, lambda_min_as) = match evaluator.evaluate(&outcome.x) {
        Ok(s) => {
            let traj: &Trajectory<f64, N, K, NE> = evaluator.trajectory();
            let exact = problem.gramian(Method::As, traj).ok().and_then(|g| spectrum(&g, problem.mu).ok());
            (s.lambda_min, exact.map_or(f64::NAN, |e| e.lambda_min))
        }
        Err(_) => (f64::NAN, f64::NAN),
    };
    PlanOutcome {
        method,
        status: outcome.status,
        evaluations: outcome.evaluations,
        refinements: outcome.refinements,
        solve_seconds: outcome.seconds,
        objective: outcome.objective,
        lambda_min,
        lambda_min_as,
        max_violation: outcome.max_violation,
        between_samples,
        x: outcome.x,
        control_points,
        initial_guess,
        message: outcome.message,
    }
}

/// The solver's run alone: maximises `||G_c||_mu` of `method` from `x0` as [`solve`] does, without
/// the analysis of the plan (its spectra, the finer grid of [`Problem::check_between_samples`]),
/// which costs about as much as ten evaluations: what a replan, which needs only the point, its
/// objective and its feasibility on the samples, runs.
pub fn optimise<M, S: Sensor, const N: usize, const K: usize, const NE: usize>(
    problem: &Problem<M, N, K, NE, S>,
    method: Method,
    solver: &dyn NlpSolver,
    x0: &[f64],
) -> SolveOutcome
where
    M: FlatSystem<N, K, NE>,
{
    optimise_on(&mut Evaluator::new(problem, method), solver, x0)
}

/// [`optimise`] on `evaluator`'s problem and method: the evaluator, its sampler and work memory
/// stay the caller's (an online replan samples the trajectory of its solution with them).
pub fn optimise_on<M, S: Sensor, const N: usize, const K: usize, const NE: usize>(
    evaluator: &mut Evaluator<'_, M, N, K, NE, S>,
    solver: &dyn NlpSolver,
    x0: &[f64],
) -> SolveOutcome
where
    M: FlatSystem<N, K, NE>,
{
    optimise_with(evaluator, solver, x0, None)
}

/// The solver on `evaluator`'s problem, handed the constraint rows as
/// `problem.solver.constraint_rows` says.
fn optimise_with<M, S: Sensor, const N: usize, const K: usize, const NE: usize>(
    evaluator: &mut Evaluator<'_, M, N, K, NE, S>,
    solver: &dyn NlpSolver,
    x0: &[f64],
    observer: Option<&mut dyn Observe>,
) -> SolveOutcome
where
    M: FlatSystem<N, K, NE>,
{
    let problem = evaluator.problem();
    let handling = problem.solver.constraint_rows;
    let mut nlp = ProblemNlp::new(evaluator).screened(handling == ConstraintRows::Screened);
    if let Some(observer) = observer {
        nlp = nlp.observed(observer);
    }
    match handling {
        ConstraintRows::Screened | ConstraintRows::All => solver.solve(&mut nlp, x0),
        ConstraintRows::Blocks => solver.solve(&mut BlockMaxima::new(&mut nlp, problem.solver_blocks()), x0),
    }
}

/// Where the solver starts.
#[derive(Debug, Clone, Copy)]
pub enum InitialGuess<'a> {
    /// a random feasible path drawn with `path_rng(seed, index)`
    Random {
        /// master seed
        seed: u64,
        /// path index (stream)
        index: u64,
    },
    /// all `L` control points of a plan (the pinned ones must agree with the start)
    Points(&'a [Vec<f64>]),
}

/// The decision vector of an initial guess for `problem`.
pub fn initial_decision<M, S: Sensor, const N: usize, const K: usize, const NE: usize>(
    problem: &Problem<M, N, K, NE, S>,
    guess: InitialGuess<'_>,
) -> Result<Vec<f64>, Error>
where
    M: FlatSystem<N, K, NE>,
{
    let decision = Decision::new(problem);
    match guess {
        InitialGuess::Random { seed, index } => {
            random_feasible(problem, &decision, &problem.random, &mut path_rng(seed, index))
        }
        InitialGuess::Points(points) => decision.from_control_points(problem, &problem.control_points(points)?),
    }
}

/// Plans `problem` with its NLopt settings from `guess`: maximises `||G_c||_mu` of `method`
/// ([`solve`] with [`NloptSolver`]). `Err` only when the guess cannot be made (no random feasible
/// path, or control points that do not fit the problem); a solve that fails is a status.
pub fn plan<M, S: Sensor, const N: usize, const K: usize, const NE: usize>(
    problem: &Problem<M, N, K, NE, S>,
    method: Method,
    guess: InitialGuess<'_>,
) -> Result<PlanOutcome, Error>
where
    M: FlatSystem<N, K, NE>,
{
    let x0 = initial_decision(problem, guess)?;
    let solver = NloptSolver { settings: problem.solver.clone() };
    Ok(solve(problem, method, &solver, &x0))
}
