//! The online variant of a plan in the experiment: the plan tracked in closed loop and replanned
//! from the running estimate every few steps ([`crate::online`]), on the same start and noise as
//! the plan's offline runs (common random numbers: run `m` of path `i` draws from
//! `run_rng(seed, i, m)` in both).
//!
//! Replans are not stopped at a wall-clock budget here (only by the scenario's
//! `solver.max_seconds`), so that the results do not depend on the machine or its load; their
//! wall times are recorded, the latency an online robot would see.

use super::metrics::{EstimatorMetrics, FinishedRun, ReplanTally, RunTally};
use super::monte_carlo::{ExperimentSettings, MethodResult, PathPlan, filter_setup, run_rng};
use crate::estimate::{Control, EstimatorKind, TrackingLaw};
use crate::gramian::Method;
use crate::model::FlatSystem;
use crate::online::{
    DEFAULT_MAX_REPLAN_EVALUATIONS, DEFAULT_REPLAN_CONSTRAINT_TOLERANCE, DEFAULT_REPLAN_EVERY, DEFAULT_REPLAN_FTOL_REL,
    OnlineSettings, Start, closed_loop,
};
use crate::problem::{FINE_REFINEMENT, Problem};
use crate::sensor::Sensor;
use crate::trajectory::Trajectory;
use std::collections::BTreeMap;

/// How the online variants replan.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct OnlineVariants {
    /// replan every this many steps
    pub replan_every: usize,
    /// the relative tolerance on the objective of a replan's solve
    pub replan_ftol_rel: f64,
    /// the most objective evaluations of one replan
    #[serde(default = "default_max_replan_evaluations")]
    pub max_replan_evaluations: usize,
    /// NLopt's tolerance on each constraint in a replan's solve (results written before the
    /// setting existed read as 1e-7: their replans used `solver.constraint_tolerance`, 1e-7 in
    /// every shipped scenario)
    #[serde(default = "earlier_replan_constraint_tolerance")]
    pub replan_constraint_tolerance: f64,
}

fn default_max_replan_evaluations() -> usize {
    DEFAULT_MAX_REPLAN_EVALUATIONS
}

fn earlier_replan_constraint_tolerance() -> f64 {
    1e-7
}

impl Default for OnlineVariants {
    fn default() -> Self {
        OnlineVariants {
            replan_every: DEFAULT_REPLAN_EVERY,
            replan_ftol_rel: DEFAULT_REPLAN_FTOL_REL,
            max_replan_evaluations: DEFAULT_MAX_REPLAN_EVALUATIONS,
            replan_constraint_tolerance: DEFAULT_REPLAN_CONSTRAINT_TOLERANCE,
        }
    }
}

/// The online variant of `plan` (a plan of `method`) on path `index`: every estimator of the
/// experiment tracks it and replans from its own estimate, `settings.runs` times. Its
/// `solve_seconds` and `evaluations` are those of the replans, per run on average; its Gramians
/// are not one path's (NaN).
pub(crate) fn measure_online<M, S, const N: usize, const K: usize, const NE: usize>(
    problem: &Problem<M, N, K, NE, S>,
    settings: &ExperimentSettings,
    index: usize,
    method: Method,
    plan: &PathPlan,
) -> MethodResult
where
    M: FlatSystem<N, K, NE>,
    S: Sensor + Clone,
{
    let mut message = plan.message.clone();
    let between_samples =
        problem.check_between_samples(&plan.control_points, FINE_REFINEMENT).map_err(|e| e.to_string());
    let mut estimators = BTreeMap::new();
    let mut traj = Trajectory::<f64, N, K, NE>::new();
    let sampled = problem
        .control_points(&plan.control_points)
        .and_then(|p| problem.sampler().sample(&problem.model, &p, &mut traj).map_err(Into::into));
    let (mut replan_seconds, mut replan_evaluations, mut runs) = (0.0, 0, 0);
    match (sampled, &settings.control) {
        (Err(e), _) => {
            message.get_or_insert(e.to_string());
        }
        (Ok(()), Control::OpenLoop) => {
            message.get_or_insert("an online variant tracks its plans: it needs control = tracking".to_string());
        }
        (Ok(()), Control::Tracking(law)) => {
            for &kind in &settings.estimators {
                let metrics = online_runs(problem, settings, index, (method, kind, law), &traj, &mut message);
                if let Some(tally) = metrics.as_ref().and_then(|m| m.online.as_ref()) {
                    replan_seconds += tally.wall_ms.iter().sum::<f64>() * 1e-3;
                    replan_evaluations += tally.evaluations.iter().sum::<usize>();
                    runs += settings.runs;
                }
                estimators.insert(kind, metrics);
            }
        }
    }
    let per_run = runs.max(1);
    MethodResult {
        control_points: plan.control_points.clone(),
        status: plan.status,
        evaluations: replan_evaluations / per_run,
        refinements: 0,
        solve_seconds: replan_seconds / per_run as f64,
        objective: plan.objective,
        lambda_min_gramian: f64::NAN,
        lambda_min_gramian_as_fl: f64::NAN,
        between_samples,
        estimators,
        message,
    }
}

/// `settings.runs` online runs of estimator `kind` along `traj`, replanning with `method`.
fn online_runs<M, S, const N: usize, const K: usize, const NE: usize>(
    problem: &Problem<M, N, K, NE, S>,
    settings: &ExperimentSettings,
    index: usize,
    (method, kind, law): (Method, EstimatorKind, &TrackingLaw),
    traj: &Trajectory<f64, N, K, NE>,
    message: &mut Option<String>,
) -> Option<EstimatorMetrics>
where
    M: FlatSystem<N, K, NE>,
    S: Sensor + Clone,
{
    let setup = filter_setup(problem, kind, message)?;
    let online = OnlineSettings {
        method,
        replan_every: settings.online.replan_every,
        max_replan_seconds: f64::INFINITY,
        replan_ftol_rel: settings.online.replan_ftol_rel,
        replan_constraint_tolerance: settings.online.replan_constraint_tolerance,
        max_replan_evaluations: settings.online.max_replan_evaluations,
        estimator: kind,
        law: law.clone(),
        truth: settings.truth,
        seed: settings.seed,
        compare_cold: false,
    };
    let mut tally = RunTally::new(kind, settings.runs);
    let mut replans = ReplanTally::default();
    for run in 0..settings.runs {
        let mut rng = run_rng(settings.seed, index, run);
        let start = Start::draw(problem, settings.truth, &mut rng)?;
        let closed = closed_loop(problem, &online, &setup, traj, &start, &rng, true);
        replans.add(&closed.run.replans);
        let finished = match (&closed.end, closed.run.final_metrics) {
            (Some((truth_final, filter)), Some(end)) => {
                Ok(FinishedRun { truth_final: *truth_final, filter, tracking_error: end.tracking_error })
            }
            _ => Err(closed.run.stopped.clone().unwrap_or_else(|| "the online run stopped".to_string())),
        };
        tally.record(&problem.model, finished, message);
    }
    tally.finish(Some(replans))
}
