//! Online active sensing: receding-horizon replanning from the running estimate, in closed loop
//! (the letter's future work, "the online implementation").
//!
//! The robot starts on the offline plan and tracks it with the flat tracking law on its filter's
//! estimate ([`crate::estimate::tracking`]); every `replan_every` steps Problem 1 is solved again
//! for the rest of the horizon from the estimate (`q_hat(t_i)` and the compensator's extension
//! pinned as the start, `P^-1(t_i)` as the prior: letter eqs. 10 and 12), warm-started from the
//! current plan re-fitted onto the shorter horizon ([`replan`]). A replan is applied only when it
//! ends feasible and better than the current plan re-anchored at the estimate; otherwise the
//! current plan is kept, so there is always a command to apply. Replans stop when fewer steps
//! remain than the spline has control points. The same start and noise run without replanning
//! give the offline reference.

mod replan;

use crate::error::Error;
use crate::estimate::tracking::Controller;
use crate::estimate::{
    AppliedStep, EstimateError, Estimator, EstimatorKind, Filter, FilterSetup, TrackingLaw, TruthProtocol, measure,
};
use crate::experiment::run_rng;
use crate::gramian::Method;
use crate::model::{FlatSystem, rk4_step};
use crate::plan::{Decision, Evaluator, NloptSolver, solve};
use crate::problem::{FEASIBILITY_TOLERANCE, Problem};
use crate::sensor::Sensor;
use crate::trajectory::Trajectory;
use nalgebra::{DMatrix, SVector, SymmetricEigen};
use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use replan::{ReplanStart, block_diagonal, extension_covariance, feasible_objective, replan_problem, warm_start};
use std::time::Instant;

/// Default replan period, steps (2 Hz at `dT = 0.1 s`).
pub const DEFAULT_REPLAN_EVERY: usize = 5;
/// Default budget of one replan, ms.
pub const DEFAULT_MAX_REPLAN_MS: f64 = 20.0;
/// Default relative tolerance on the objective of a replan: a replan's precision needs to last
/// only until the next one.
pub const DEFAULT_REPLAN_FTOL_REL: f64 = 1e-4;

/// What an online run does.
#[derive(Debug, Clone, PartialEq)]
pub struct OnlineSettings {
    /// the Gramian method of every plan
    pub method: Method,
    /// replan every this many steps (at least 1)
    pub replan_every: usize,
    /// the budget of one replan, s (the scenario's `solver.max_seconds` if smaller)
    pub max_replan_seconds: f64,
    /// the relative tolerance on the objective of a replan's solve
    pub replan_ftol_rel: f64,
    /// the filter whose estimate the law tracks and the replans start from
    pub estimator: EstimatorKind,
    /// the tracking law
    pub law: TrackingLaw,
    /// where the truth and the estimate start
    pub truth: TruthProtocol,
    /// the seed of the start and noise draws
    pub seed: u64,
}

/// Why a replan was or was not applied.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReplanDecision {
    /// feasible and better than the current plan: applied
    Applied,
    /// feasible but not better than the current plan
    NotBetter,
    /// the solve ended infeasible or failed
    Infeasible,
    /// the replan problem could not be built or warm-started
    Failed,
}

impl ReplanDecision {
    /// The JSON name.
    pub fn name(self) -> &'static str {
        match self {
            ReplanDecision::Applied => "applied",
            ReplanDecision::NotBetter => "not_better",
            ReplanDecision::Infeasible => "infeasible",
            ReplanDecision::Failed => "failed",
        }
    }
}

/// One replan.
#[derive(Debug, Clone, PartialEq)]
pub struct Replan {
    /// `t_i`, s
    pub time: f64,
    /// wall time of the replan (problem, warm start, solve), ms
    pub wall_ms: f64,
    /// objective evaluations of the solve
    pub evaluations: usize,
    /// the solver's status name (`converged`, `time_limit`, ...), or `error`
    pub status: String,
    /// `||G||_mu` of the current plan re-anchored at the estimate (NaN when infeasible there)
    pub objective_before: f64,
    /// `||G||_mu` of the replan's result (NaN when it has none)
    pub objective_after: f64,
    /// whether the loop switched to it
    pub decision: ReplanDecision,
    /// why the replan failed, if it did
    pub message: Option<String>,
}

/// The robot and its filter after one step.
#[derive(Debug, Clone, PartialEq)]
pub struct OnlineStep {
    /// `t_(i+1)`, s
    pub time: f64,
    /// the true state
    pub state: Vec<f64>,
    /// the estimate `q_hat`
    pub estimate: Vec<f64>,
    /// the eigenvalues of the covariance `P` of `q_hat`, ascending
    pub covariance_eigenvalues: Vec<f64>,
}

impl OnlineStep {
    /// `lambda_min(P^-1) = 1 / lambda_max(P)`.
    pub fn lambda_min_info(&self) -> f64 {
        self.covariance_eigenvalues.last().map_or(f64::NAN, |v| 1.0 / v)
    }
}

/// The metrics of a closed-loop run at `t_f`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FinalMetrics {
    /// `RMS(e_f)` over the `n` components of the final estimation error
    pub rms_final: f64,
    /// `lambda_min(P^-1(t_f))`
    pub lambda_min_info: f64,
    /// `|p(t_f) - p_plan(t_f)|` against the plan applied last, m
    pub tracking_error: f64,
}

/// One closed-loop run (online or offline).
#[derive(Debug, Clone, PartialEq)]
pub struct LoopRun {
    /// one entry per step done
    pub steps: Vec<OnlineStep>,
    /// the replans (none offline)
    pub replans: Vec<Replan>,
    /// each plan applied: its start time and its sampled positions
    pub plans: Vec<(f64, Vec<[f64; 2]>)>,
    /// `None` when the run stopped early (the filter or the law failed)
    pub final_metrics: Option<FinalMetrics>,
    /// why the run stopped early
    pub stopped: Option<String>,
}

/// An online run and its offline reference on the same start and noise.
#[derive(Debug, Clone, PartialEq)]
pub struct OnlineRun {
    /// with replanning
    pub online: LoopRun,
    /// the offline plan tracked without replanning
    pub offline: LoopRun,
}

/// The plan being tracked: its trajectory and the global step it starts at.
struct CurrentPlan<const N: usize, const K: usize, const NE: usize> {
    traj: Trajectory<f64, N, K, NE>,
    first_step: usize,
}

/// Runs `offline` (all `L` control points of a plan of `problem`) online and offline.
pub fn run_online<M, S, const N: usize, const K: usize, const NE: usize>(
    problem: &Problem<M, N, K, NE, S>,
    settings: &OnlineSettings,
    offline: &[SVector<f64, K>],
) -> Result<OnlineRun, Error>
where
    M: FlatSystem<N, K, NE>,
    S: Sensor + Clone,
{
    let degree = problem.model.relative_degree();
    settings
        .law
        .check_degree(degree)
        .map_err(|e| Error::Invalid { field: "execution.poles".to_string(), message: e.to_string() })?;
    let mut traj = Trajectory::new();
    problem.sampler().sample(&problem.model, offline, &mut traj)?;
    let info = &problem.info;
    let setup = FilterSetup::from_information(&problem.model, &info.sensor, &info.prior, &info.extended_prior)
        .map_err(|e| Error::Invalid { field: "estimation.initial_covariance".to_string(), message: e.to_string() })?;
    let mut rng = run_rng(settings.seed, 0, 0);
    let l0 = setup.covariance.cholesky().map(|c| c.l()).ok_or_else(|| Error::Invalid {
        field: "estimation.initial_covariance".to_string(),
        message: "is not positive definite".to_string(),
    })?;
    let drawn = problem.initial_state + l0 * SVector::<f64, N>::from_fn(|_, _| rng.sample(StandardNormal));
    let (truth, q_hat0) = match settings.truth {
        TruthProtocol::OnPlan => (traj.state[0], drawn),
        TruthProtocol::Perturbed => (drawn, problem.initial_state),
    };
    let start = Start { truth, q_hat0, rng };
    let online = closed_loop(problem, settings, &setup, &traj, &start, true);
    let offline = closed_loop(problem, settings, &setup, &traj, &start, false);
    Ok(OnlineRun { online, offline })
}

/// The true start, the estimate's and the noise stream after the start draw.
struct Start<const N: usize> {
    truth: SVector<f64, N>,
    q_hat0: SVector<f64, N>,
    rng: ChaCha8Rng,
}

/// One closed loop from `start`, replanning or not.
fn closed_loop<M, S, const N: usize, const K: usize, const NE: usize>(
    problem: &Problem<M, N, K, NE, S>,
    settings: &OnlineSettings,
    setup: &FilterSetup<'_, M, N, NE, S>,
    offline: &Trajectory<f64, N, K, NE>,
    start: &Start<N>,
    replanning: bool,
) -> LoopRun
where
    M: FlatSystem<N, K, NE>,
    S: Sensor + Clone,
{
    let (model, kind, steps) = (&problem.model, settings.estimator, problem.horizon.steps);
    let mut run = LoopRun {
        steps: Vec::with_capacity(steps),
        replans: Vec::new(),
        plans: vec![(0.0, offline.positions())],
        final_metrics: None,
        stopped: None,
    };
    let mut rng = start.rng.clone();
    let mut filter = match Filter::start(kind, setup, offline, &start.q_hat0) {
        Ok(f) => f,
        Err(e) => {
            run.stopped = Some(e.to_string());
            return run;
        }
    };
    let mut controller = Controller::new(&settings.law, offline);
    let mut plan = CurrentPlan { traj: offline.clone(), first_step: 0 };
    let mut q = start.truth;
    let every = settings.replan_every.max(1);
    for i in 0..steps {
        if replanning && i > 0 && i % every == 0 && steps - i >= problem.spline.count() {
            let (record, applied) = replan_at(problem, settings, &plan, i, &filter, &controller);
            if let Some(traj) = applied {
                run.plans.push((i as f64 * problem.horizon.step, traj.positions()));
                plan = CurrentPlan { traj, first_step: i };
            }
            run.replans.push(record);
        }
        let local = i - plan.first_step;
        let stepped = (|| -> Result<(), EstimateError> {
            let applied: AppliedStep<K, NE> = controller.step(model, &plan.traj, local, &filter.q_hat(), kind)?;
            let [u0, u_mid, u1] = &applied.inputs;
            q = rk4_step(model, &q, u0, u_mid, u1, problem.horizon.step);
            let z = measure(model, setup.sensor, &q, &mut rng);
            filter.predict(model, &plan.traj, local, &applied)?;
            filter.update(model, setup.sensor, &z)
        })();
        if let Err(e) = stepped {
            run.stopped = Some(e.to_string());
            return run;
        }
        run.steps.push(step_record((i + 1) as f64 * problem.horizon.step, &q, &filter));
    }
    let final_metrics = crate::estimate::final_metrics(model, &q, &filter).map(|m| {
        let end = model.pose_of_state(&plan.traj.state[plan.traj.last()]);
        let tracking_error = (model.pose_of_state(&q) - end).fixed_rows::<2>(0).norm();
        FinalMetrics { rms_final: m.rms_final, lambda_min_info: m.lambda_min_info, tracking_error }
    });
    match final_metrics {
        Ok(m) => run.final_metrics = Some(m),
        Err(e) => run.stopped = Some(e.to_string()),
    }
    run
}

fn step_record<const N: usize, const K: usize, const NE: usize>(
    time: f64,
    q: &SVector<f64, N>,
    filter: &Filter<N, K, NE>,
) -> OnlineStep {
    let p = filter.covariance();
    let mut eigenvalues: Vec<f64> =
        SymmetricEigen::new(DMatrix::from_fn(N, N, |i, j| p[(i, j)])).eigenvalues.iter().copied().collect();
    eigenvalues.sort_by(f64::total_cmp);
    OnlineStep {
        time,
        state: q.iter().copied().collect(),
        estimate: filter.q_hat().iter().copied().collect(),
        covariance_eigenvalues: eigenvalues,
    }
}

/// Replans at global step `i`; the new plan's trajectory when it is applied.
fn replan_at<M, S, const N: usize, const K: usize, const NE: usize>(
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
    };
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
        };
        let replan = replan_problem(problem, &start)?;
        let decision = Decision::new(&replan);
        let x0 = warm_start(&replan, &decision, &plan.traj, i - plan.first_step)?;
        let mut evaluator = Evaluator::new(&replan, settings.method);
        record.objective_before = feasible_objective(&mut evaluator, &x0).unwrap_or(f64::NAN);
        let solver = NloptSolver { settings: replan.solver.clone() };
        let outcome = solve(&replan, settings.method, &solver, &x0);
        record.evaluations = outcome.evaluations;
        record.status = outcome.status.name().to_string();
        record.message = outcome.message.clone();
        let feasible = outcome.max_violation <= FEASIBILITY_TOLERANCE && outcome.objective.is_finite();
        record.objective_after = if feasible { outcome.objective } else { f64::NAN };
        if !feasible {
            record.decision = ReplanDecision::Infeasible;
            return Ok(None);
        }
        if record.objective_before.is_finite() && outcome.objective <= record.objective_before {
            record.decision = ReplanDecision::NotBetter;
            return Ok(None);
        }
        let points = replan.control_points(&outcome.control_points)?;
        let mut traj = Trajectory::new();
        replan.sampler().sample(&replan.model, &points, &mut traj)?;
        record.decision = ReplanDecision::Applied;
        Ok(Some(traj))
    })();
    record.wall_ms = clock.elapsed().as_secs_f64() * 1e3;
    match outcome {
        Ok(traj) => (record, traj),
        Err(e) => {
            record.decision = ReplanDecision::Failed;
            record.message = Some(e.to_string());
            (record, None)
        }
    }
}
