//! One replan: Problem 1 for the rest of the horizon from the running estimate, with the
//! filter's information as the prior (letter eqs. 10 and 12), warm-started from the current plan
//! re-fitted onto the shorter horizon's spline.

use super::closed_loop::CurrentPlan;
use super::warm_start::warm_start;
use super::{ColdSolve, OnlineSettings, Replan, ReplanDecision};
use crate::error::Error;
use crate::estimate::tracking::Controller;
use crate::estimate::{Estimator, Filter};
use crate::horizon::Horizon;
use crate::linalg::spd_inverse;
use crate::model::FlatSystem;
use crate::plan::{Decision, Evaluator, InitialGuess, NloptSolver, Status, initial_decision, optimise, optimise_on};
use crate::problem::{FEASIBILITY_TOLERANCE, Problem, SolverConfig};
use crate::sensor::Sensor;
use crate::trajectory::Trajectory;
use nalgebra::{DMatrix, SMatrix, SVector};
use std::time::{Duration, Instant};

/// Where a replan starts: the estimate at `t_i` and what the controller knows.
pub(crate) struct ReplanStart<'a, const N: usize, const NE: usize> {
    /// steps left in the horizon
    pub remaining_steps: usize,
    /// `q_hat(t_i)`
    pub q_hat: SVector<f64, N>,
    /// the compensator's extension states (the extended states absent from `q`)
    pub extension: &'a [f64],
    /// the covariance of `q_hat`
    pub covariance: SMatrix<f64, N, N>,
    /// the covariance of the extended estimate `(q_hat, extension)`
    pub extended_covariance: SMatrix<f64, NE, NE>,
    /// the budget of the solve, s
    pub max_seconds: f64,
    /// the solve's relative tolerance on the objective
    pub ftol_rel: f64,
    /// the solve's tolerance on each constraint
    pub constraint_tolerance: f64,
    /// the solve's most objective evaluations
    pub max_evaluations: usize,
}

/// Problem 1 over the last `start.remaining_steps` steps from `start`: the same robot, sensor,
/// bounds, spline (degree and count) and settings, the horizon shortened, the start and its
/// extension pinned to the estimate, the priors the filter's information; the solve's budget the
/// smaller of the scenario's and the replan's (time and evaluations), its `ftol_rel` and
/// `constraint_tolerance` the replan's, no fallback runs.
pub(crate) fn replan_problem<M, S, const N: usize, const K: usize, const NE: usize>(
    problem: &Problem<M, N, K, NE, S>,
    start: &ReplanStart<'_, N, NE>,
) -> Result<Problem<M, N, K, NE, S>, Error>
where
    M: FlatSystem<N, K, NE>,
    S: Sensor + Clone,
{
    let not_positive = |name: &str| Error::Invalid {
        field: name.to_string(),
        message: "the running filter's covariance is not positive definite".to_string(),
    };
    let mut replan = problem.clone();
    let dt = problem.horizon.step;
    replan.horizon = Horizon::new(start.remaining_steps as f64 * dt, dt);
    replan.initial_state = start.q_hat;
    replan.initial_extension = Some(start.extension.to_vec());
    replan.info.prior = spd_inverse(&start.covariance).ok_or_else(|| not_positive("P(t)"))?;
    replan.info.extended_prior = spd_inverse(&start.extended_covariance).ok_or_else(|| not_positive("P_e(t)"))?;
    replan.solver.max_seconds = replan.solver.max_seconds.min(start.max_seconds);
    replan.solver.ftol_rel = start.ftol_rel;
    replan.solver.constraint_tolerance = start.constraint_tolerance;
    replan.solver.max_evaluations = Some(replan.solver.evaluation_limit().min(start.max_evaluations));
    // the warm start lies next to the optimum: a run that ends near it has converged
    replan.solver.rescue_stalls = false;
    Ok(replan)
}

/// The first bound of the state box that `q` lies outside of (beyond the feasibility
/// tolerance), as a message naming it, the value and the bound.
pub(crate) fn outside_state_box<M, S, const N: usize, const K: usize, const NE: usize>(
    problem: &Problem<M, N, K, NE, S>,
    q: &SVector<f64, N>,
) -> Option<String>
where
    M: FlatSystem<N, K, NE>,
{
    problem.state_bounds.iter().find_map(|&(c, lo, hi)| {
        let name = &problem.model.state_names()[c];
        let value = q[c];
        if value < lo - FEASIBILITY_TOLERANCE {
            Some(format!("the estimate's {name} = {value} lies below bounds.state.{name}'s lower bound {lo}"))
        } else if value > hi + FEASIBILITY_TOLERANCE {
            Some(format!("the estimate's {name} = {value} lies above bounds.state.{name}'s upper bound {hi}"))
        } else {
            None
        }
    })
}

/// The extras block `(P_e)_{N.., N..}` of the covariance whose information is `extended_prior`.
pub(crate) fn extension_covariance<const N: usize, const NE: usize>(
    extended_prior: &SMatrix<f64, NE, NE>,
) -> Option<DMatrix<f64>> {
    let p = spd_inverse(extended_prior)?;
    Some(DMatrix::from_fn(NE - N, NE - N, |i, j| p[(N + i, N + j)]))
}

/// `blkdiag(P, extras)` as an `NE x NE` covariance.
pub(crate) fn block_diagonal<const N: usize, const NE: usize>(
    p: &SMatrix<f64, N, N>,
    extras: &DMatrix<f64>,
) -> SMatrix<f64, NE, NE> {
    SMatrix::from_fn(|i, j| match (i < N, j < N) {
        (true, true) => p[(i, j)],
        (false, false) => extras[(i - N, j - N)],
        _ => 0.0,
    })
}

/// Replans at global step `i`; the new plan's trajectory when it is applied.
pub(crate) fn replan_at<M, S, const N: usize, const K: usize, const NE: usize>(
    problem: &Problem<M, N, K, NE, S>,
    settings: &OnlineSettings,
    plan: &CurrentPlan<N, K, NE>,
    i: usize,
    filter: &Filter<N, K, NE>,
    controller: &Controller<NE>,
) -> (Replan, Option<Trajectory<f64, N, K, NE>>)
where
    M: FlatSystem<N, K, NE>,
    S: Sensor + Clone,
{
    let clock = Instant::now();
    let mut record = Replan {
        time: i as f64 * problem.horizon.step,
        wall_ms: 0.0,
        evaluations: 0,
        status: "error".to_string(),
        objective_before: f64::NAN,
        objective_after: f64::NAN,
        decision: ReplanDecision::Failed,
        message: None,
        cold: None,
    };
    let mut cold_time = Duration::ZERO;
    let outcome = (|| -> Result<Option<Trajectory<f64, N, K, NE>>, Error> {
        let extension: Vec<f64> = controller.extended_state().iter().skip(N).copied().collect();
        let covariance = filter.covariance();
        let extended_covariance = match filter.as_flat() {
            Some(flat) => flat.extended_covariance(),
            None => {
                let extras = extension_covariance::<N, NE>(&problem.info.extended_prior).ok_or_else(|| {
                    Error::Invalid { field: "P_e".into(), message: "the extended prior is not invertible".into() }
                })?;
                block_diagonal::<N, NE>(&covariance, &extras)
            }
        };
        let start = ReplanStart {
            remaining_steps: problem.horizon.steps - i,
            q_hat: filter.q_hat(),
            extension: &extension,
            covariance,
            extended_covariance,
            max_seconds: settings.max_replan_seconds,
            ftol_rel: settings.replan_ftol_rel,
            constraint_tolerance: settings.replan_constraint_tolerance,
            max_evaluations: settings.max_replan_evaluations,
        };
        if let Some(message) = outside_state_box(problem, &start.q_hat) {
            // every path of the replan starts at the estimate: none is feasible
            record.status = Status::Infeasible.name().to_string();
            record.decision = ReplanDecision::Infeasible;
            record.message = Some(message);
            return Ok(None);
        }
        let replan = replan_problem(problem, &start)?;
        let decision = Decision::new(&replan);
        let x0 = warm_start(&replan, &decision, &plan.traj, i - plan.first_step)?;
        let solver = NloptSolver { settings: replan.solver.clone() };
        let mut evaluator = Evaluator::new(&replan, settings.method);
        let outcome = optimise_on(&mut evaluator, &solver, &x0);
        if settings.compare_cold {
            let cold_clock = Instant::now();
            record.cold = Some(cold_solve(&replan, settings, &problem.solver, i));
            cold_time = cold_clock.elapsed();
        }
        // the solver's own evaluation of the warm start, feasible or not
        record.objective_before = outcome.start_objective.unwrap_or(f64::NAN);
        record.evaluations = outcome.evaluations;
        record.status = outcome.status.name().to_string();
        record.message = outcome.message.clone();
        // a replan applies only a plan that holds every bound between its samples too
        let feasible = outcome.max_violation <= FEASIBILITY_TOLERANCE
            && outcome.objective.is_finite()
            && outcome.status != Status::InfeasibleBetweenSamples;
        record.objective_after = if feasible { outcome.objective } else { f64::NAN };
        if !feasible {
            record.decision = ReplanDecision::Infeasible;
            return Ok(None);
        }
        if record.objective_before.is_finite() && outcome.objective <= record.objective_before {
            record.decision = ReplanDecision::NotBetter;
            return Ok(None);
        }
        // sampled by the solve's own sampler (its maps are built once per replan problem)
        let traj = evaluator.sample(&outcome.x)?.clone();
        record.decision = ReplanDecision::Applied;
        Ok(Some(traj))
    })();
    record.wall_ms = clock.elapsed().saturating_sub(cold_time).as_secs_f64() * 1e3;
    match outcome {
        Ok(traj) => (record, traj),
        Err(e) => {
            record.decision = ReplanDecision::Failed;
            record.message = Some(e.to_string());
            (record, None)
        }
    }
}

/// The replan solved cold, from a random feasible start of its own (seeded by the step `i`), as
/// an offline solve is (the fallback runs of a solve from a random start, the scenario's
/// `offline` limits of time and evaluations): what the warm start saves.
fn cold_solve<M, S, const N: usize, const K: usize, const NE: usize>(
    replan: &Problem<M, N, K, NE, S>,
    settings: &OnlineSettings,
    offline: &SolverConfig,
    i: usize,
) -> ColdSolve
where
    M: FlatSystem<N, K, NE>,
    S: Sensor,
{
    let clock = Instant::now();
    let limits = SolverConfig {
        rescue_stalls: true,
        max_seconds: offline.max_seconds,
        max_evaluations: Some(offline.evaluation_limit()),
        ..replan.solver.clone()
    };
    let solver = NloptSolver { settings: limits };
    match initial_decision(replan, InitialGuess::Random { seed: settings.seed, index: i as u64 }) {
        Ok(x0) => {
            let outcome = optimise(replan, settings.method, &solver, &x0);
            let feasible = outcome.max_violation <= FEASIBILITY_TOLERANCE && outcome.objective.is_finite();
            ColdSolve {
                wall_ms: clock.elapsed().as_secs_f64() * 1e3,
                evaluations: outcome.evaluations,
                status: outcome.status.name().to_string(),
                objective: if feasible { outcome.objective } else { f64::NAN },
            }
        }
        Err(e) => ColdSolve {
            wall_ms: clock.elapsed().as_secs_f64() * 1e3,
            evaluations: 0,
            status: format!("no random start: {e}"),
            objective: f64::NAN,
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::estimate::test_paths::quadrotor_example;

    #[test]
    fn an_estimate_outside_the_state_box_is_named_before_any_solve() {
        let (problem, traj) = quadrotor_example();
        let mut q = traj.state[40];
        assert_eq!(outside_state_box(&problem, &q), None, "the plan's own state lies inside the box");
        q[0] = 15.25; // bounds.state.x = [0, 15]
        let message = outside_state_box(&problem, &q).expect("x above its bound");
        assert!(
            message.contains("bounds.state.x") && message.contains("15.25") && message.contains("upper"),
            "{message}"
        );
        q[0] = 15.0 + 0.5 * FEASIBILITY_TOLERANCE;
        assert_eq!(outside_state_box(&problem, &q), None, "within the feasibility tolerance");
        q[1] = -0.5;
        let message = outside_state_box(&problem, &q).expect("y below its bound");
        assert!(message.contains("bounds.state.y") && message.contains("lower"), "{message}");
    }
}
