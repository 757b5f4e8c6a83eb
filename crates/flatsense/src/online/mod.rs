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

mod closed_loop;
mod replan;
mod warm_start;

pub(crate) use closed_loop::{Start, closed_loop};

use crate::error::Error;
use crate::estimate::{EstimatorKind, FilterSetup, TrackingLaw, TruthProtocol};
use crate::experiment::run_rng;
use crate::gramian::Method;
use crate::model::FlatSystem;
use crate::problem::Problem;
use crate::sensor::Sensor;
use crate::trajectory::Trajectory;
use nalgebra::SVector;

/// Default replan period, steps (2 Hz at `dT = 0.1 s`).
pub const DEFAULT_REPLAN_EVERY: usize = 5;
/// Default budget of one replan, ms.
pub const DEFAULT_MAX_REPLAN_MS: f64 = 20.0;
/// Default most objective evaluations of one replan: the deterministic bound of its latency
/// (a warm start near its optimum converges in ~10-25; the tail that needs more, restoring the
/// feasibility of an estimate far from the plan, rarely ends better than the plan it would
/// replace). Measured in docs/decisions.md, "Online replan budget".
pub const DEFAULT_MAX_REPLAN_EVALUATIONS: usize = 50;
/// Default relative tolerance on the objective of a replan: a replan's precision needs to last
/// only until the next one.
pub const DEFAULT_REPLAN_FTOL_REL: f64 = 1e-4;
/// Default tolerance on each constraint of a replan's solve: the library's feasibility tolerance
/// ([`crate::problem::FEASIBILITY_TOLERANCE`]), within which a replan is applied, so that NLopt
/// stops as soon as its iterates are feasible enough to be applied (docs/decisions.md,
/// "Replanning online").
pub const DEFAULT_REPLAN_CONSTRAINT_TOLERANCE: f64 = crate::problem::FEASIBILITY_TOLERANCE;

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
    /// NLopt's tolerance on each constraint in a replan's solve
    pub replan_constraint_tolerance: f64,
    /// the most objective evaluations of one replan (the scenario's `solver.max_evaluations` if
    /// smaller)
    pub max_replan_evaluations: usize,
    /// the filter whose estimate the law tracks and the replans start from
    pub estimator: EstimatorKind,
    /// the tracking law
    pub law: TrackingLaw,
    /// where the truth and the estimate start
    pub truth: TruthProtocol,
    /// the seed of the start and noise draws
    pub seed: u64,
    /// also solve every replan cold, from a random start, to measure what the warm start saves
    /// (never applied; its time is not counted in the replan's)
    pub compare_cold: bool,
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
    /// the same replan solved cold ([`OnlineSettings::compare_cold`])
    pub cold: Option<ColdSolve>,
}

/// A replan solved cold, from a random feasible start, with the fallback runs of a cold solve.
#[derive(Debug, Clone, PartialEq)]
pub struct ColdSolve {
    /// wall time, ms
    pub wall_ms: f64,
    /// objective evaluations
    pub evaluations: usize,
    /// the solver's status name, or why no random start could be drawn
    pub status: String,
    /// `||G||_mu` of its result (NaN when infeasible or absent)
    pub objective: f64,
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
    let start = Start::draw(problem, settings.truth, &mut rng).ok_or_else(|| Error::Invalid {
        field: "estimation.initial_covariance".to_string(),
        message: "is not positive definite".to_string(),
    })?;
    let online = closed_loop(problem, settings, &setup, &traj, &start, &rng, true).run;
    let offline = closed_loop(problem, settings, &setup, &traj, &start, &rng, false).run;
    Ok(OnlineRun { online, offline })
}
