//! The letter's Monte-Carlo experiment (Sec. IV, Fig. 1; docs/design.md sections 7 and 9).
//!
//! For each path index `i`: a random feasible path (the `random` baseline and the initial guess),
//! then one plan per requested method from that guess; every path is executed on the true system
//! (open-loop or through a tracking law, from `q0` or a perturbed start) and estimated `runs` times
//! by each requested filter, with common random numbers
//! across methods (the same initial-estimate and measurement-noise draws for every method of path
//! `i`, run `m`). Paths run in parallel; every random draw is seeded by `(seed, i, m)`, so results
//! do not depend on the number of threads.

use super::metrics::{EstimatorMetrics, FinishedRun, RunTally};
use super::online_variant::{OnlineVariants, measure_online};
use super::path_method::PathMethod;
use crate::estimate::{
    Control, EstimatorKind, FilterSetup, TruthProtocol, execute, execute_from, measurements, run_filter, run_tracking,
};
use crate::gramian::Method;
use crate::model::FlatSystem;
use crate::objective::spectrum;
use crate::online::Start;
use crate::plan::{Decision, InitialGuess, NloptSolver, Status, initial_decision, solve};
use crate::problem::{BetweenSamples, FINE_REFINEMENT, Problem};
use crate::sensor::Sensor;
use crate::trajectory::Trajectory;
use nalgebra::SVector;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::borrow::Cow;
use std::collections::BTreeMap;

/// What to run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExperimentSettings {
    /// number of paths
    pub paths: usize,
    /// estimator runs per path
    pub runs: usize,
    /// master seed
    pub seed: u64,
    /// methods (the random baseline is always computed: it is the initial guess)
    pub methods: Vec<PathMethod>,
    /// estimators run over every path ([`EstimatorKind::DEFAULT`]: the letter's two)
    pub estimators: Vec<EstimatorKind>,
    /// where the truth and the estimate start
    pub truth: TruthProtocol,
    /// how the truth receives its inputs
    pub control: Control,
    /// how the online variants ([`PathMethod::Online`] in `methods`) replan
    pub online: OnlineVariants,
}

/// One method on one path.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MethodResult {
    /// all `L` control points
    pub control_points: Vec<Vec<f64>>,
    /// solver status (`initial` for the random baseline)
    pub status: Status,
    /// objective evaluations (the `iterations` of the JSON outputs)
    pub evaluations: usize,
    /// refinement rounds of the solve (the plan found exceeding a bound between its samples and
    /// solved again; 0 for the random baseline)
    #[serde(default)]
    pub refinements: usize,
    /// solve wall time, s (0 for the random baseline)
    #[serde(with = "super::nan_as_null")]
    pub solve_seconds: f64,
    /// `||G||_mu` of the method's Gramian (the `as` Gramian for the random baseline)
    #[serde(with = "super::nan_as_null")]
    pub objective: f64,
    /// `lambda_min` of the exact (`as`) Gramian of the path
    #[serde(with = "super::nan_as_null")]
    pub lambda_min_gramian: f64,
    /// `lambda_min` of the path's `as-fl` Gramian (letter eq. 21)
    #[serde(with = "super::nan_as_null")]
    pub lambda_min_gramian_as_fl: f64,
    /// the path's constraints on a grid ten times finer than the solver's samples
    /// ([`Problem::check_between_samples`]; `Err` with the reason when it cannot be sampled)
    pub between_samples: Result<BetweenSamples, String>,
    /// metrics of each estimator (`None` when every run of it failed)
    pub estimators: BTreeMap<EstimatorKind, Option<EstimatorMetrics>>,
    /// the first error met, if any
    pub message: Option<String>,
}

/// One path index: every method's path and metrics, or why the path could not be drawn.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PathResult {
    /// path index
    pub index: usize,
    /// per method
    pub methods: BTreeMap<PathMethod, MethodResult>,
    /// set when no random feasible path could be drawn (then `methods` is empty)
    pub error: Option<String>,
}

/// The RNG of estimator run `run` of path `index`: the same for every method (common random
/// numbers), independent of the thread.
pub fn run_rng(seed: u64, index: usize, run: usize) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x6a09_e667_f3bc_c908);
    rng.set_stream(((index as u64) << 24) | run as u64);
    rng
}

/// A path to measure: the random start itself or a plan from it.
#[derive(Debug, Clone)]
pub(crate) struct PathPlan {
    pub control_points: Vec<Vec<f64>>,
    pub status: Status,
    pub evaluations: usize,
    pub refinements: usize,
    pub solve_seconds: f64,
    /// `||G||_mu` of the plan's method (NaN for the random start: its `as` value is computed)
    pub objective: f64,
    pub message: Option<String>,
}

/// Runs path `index` of the experiment on `problem`: the random feasible path drawn with
/// `path_rng(settings.seed, index)`, a plan of each requested method from it, and every path
/// executed and estimated `settings.runs` times.
pub fn run_path<M, S: Sensor, const N: usize, const K: usize, const NE: usize>(
    problem: &Problem<M, N, K, NE, S>,
    settings: &ExperimentSettings,
    index: usize,
) -> PathResult
where
    M: FlatSystem<N, K, NE>,
{
    let decision = Decision::new(problem);
    let x0 = match initial_decision(problem, InitialGuess::Random { seed: settings.seed, index: index as u64 }) {
        Ok(x) => x,
        Err(e) => return PathResult { index, methods: BTreeMap::new(), error: Some(e.to_string()) },
    };
    let solver = NloptSolver { settings: problem.solver.clone() };
    // the offline paths: the random start, every requested plan and the plan of each online variant
    let mut offline = vec![PathMethod::Random];
    for m in settings.methods.iter().map(|m| m.offline()) {
        if !offline.contains(&m) {
            offline.push(m);
        }
    }
    let mut methods = BTreeMap::new();
    let mut plans = BTreeMap::new();
    for method in offline {
        let path = match method {
            PathMethod::Plan(m) | PathMethod::Online(m) => {
                let o = solve(problem, m, &solver, &x0);
                PathPlan {
                    control_points: o.control_points,
                    status: o.status,
                    evaluations: o.evaluations,
                    refinements: o.refinements,
                    solve_seconds: o.solve_seconds,
                    objective: o.objective,
                    message: o.message,
                }
            }
            PathMethod::Random => {
                let mut pts = Vec::new();
                decision.control_points(problem, &x0, &mut pts);
                let control_points: Vec<Vec<f64>> = pts.iter().map(|p| p.iter().copied().collect()).collect();
                let (status, evaluations, solve_seconds, objective) = (Status::Initial, 0, 0.0, f64::NAN);
                PathPlan {
                    control_points,
                    status,
                    evaluations,
                    refinements: 0,
                    solve_seconds,
                    objective,
                    message: None,
                }
            }
        };
        if settings.methods.contains(&method) {
            methods.insert(method, measure_path(problem, settings, index, &path));
        }
        plans.insert(method, path);
    }
    for &method in &settings.methods {
        if let (PathMethod::Online(m), Some(plan)) = (method, plans.get(&method.offline())) {
            methods.insert(method, measure_online(problem, settings, index, m, plan));
        }
    }
    PathResult { index, methods, error: None }
}

/// The exact Gramian's spectrum and every estimator's metrics along one path.
fn measure_path<M, S: Sensor, const N: usize, const K: usize, const NE: usize>(
    problem: &Problem<M, N, K, NE, S>,
    settings: &ExperimentSettings,
    index: usize,
    path: &PathPlan,
) -> MethodResult
where
    M: FlatSystem<N, K, NE>,
{
    let PathPlan { control_points, status, evaluations, refinements, solve_seconds, objective, message } = path.clone();
    let (mut objective, mut message) = (objective, message);
    let between_samples = problem.check_between_samples(&control_points, FINE_REFINEMENT).map_err(|e| e.to_string());
    let mut traj = Trajectory::<f64, N, K, NE>::new();
    let mut estimators = BTreeMap::new();
    let (mut lambda_min_gramian, mut lambda_min_gramian_as_fl) = (f64::NAN, f64::NAN);
    let sampled = problem
        .control_points(&control_points)
        .and_then(|p| problem.sampler().sample(&problem.model, &p, &mut traj).map_err(Into::into));
    match sampled {
        Err(e) => {
            message.get_or_insert(e.to_string());
        }
        Ok(()) => {
            match problem
                .gramian(Method::As, &traj)
                .map_err(crate::Error::from)
                .and_then(|g| Ok(spectrum(&g, problem.mu)?))
            {
                Ok(s) => {
                    lambda_min_gramian = s.lambda_min;
                    if status == Status::Initial {
                        objective = s.mu_norm;
                    }
                }
                Err(e) => {
                    message.get_or_insert(e.to_string());
                }
            }
            let as_fl = problem.gramian(Method::AsFl, &traj).map_err(crate::Error::from);
            match as_fl.and_then(|g| Ok(spectrum(&g, problem.mu)?)) {
                Ok(s) => lambda_min_gramian_as_fl = s.lambda_min,
                Err(e) => {
                    message.get_or_insert(e.to_string());
                }
            }
            let truth = execute(&problem.model, &traj);
            for &kind in &settings.estimators {
                let m = estimate_runs(problem, settings, index, kind, &traj, &truth, &mut message);
                estimators.insert(kind, m);
            }
        }
    }
    MethodResult {
        control_points,
        status,
        evaluations,
        refinements,
        solve_seconds,
        objective,
        lambda_min_gramian,
        lambda_min_gramian_as_fl,
        between_samples,
        estimators,
        message,
    }
}

/// Runs estimator `kind` `settings.runs` times over the executed path (common random numbers:
/// run `m` of path `index` draws the same start offset and noise for every method and
/// estimator). `truth` is the plan executed open-loop from its start; under
/// [`TruthProtocol::Perturbed`] each run starts the truth at `q0 + N(0, P0)` instead and the
/// estimate at `q0`; under [`Control::Tracking`] each run's truth is driven by the law on its
/// filter's estimate.
fn estimate_runs<M, S: Sensor, const N: usize, const K: usize, const NE: usize>(
    problem: &Problem<M, N, K, NE, S>,
    settings: &ExperimentSettings,
    index: usize,
    kind: EstimatorKind,
    traj: &Trajectory<f64, N, K, NE>,
    truth: &[SVector<f64, N>],
    message: &mut Option<String>,
) -> Option<EstimatorMetrics>
where
    M: FlatSystem<N, K, NE>,
{
    let setup = filter_setup(problem, kind, message)?;
    let plan_end = problem.model.pose_of_state(&traj.state[traj.last()]);
    let mut tally = RunTally::new(kind, settings.runs);
    for run in 0..settings.runs {
        let mut rng = run_rng(settings.seed, index, run);
        let start = Start::draw(problem, settings.truth, &mut rng)?;
        let executed = match &settings.control {
            Control::OpenLoop => {
                // the open-loop truth on the plan is the same for every run
                let truth = match settings.truth {
                    TruthProtocol::OnPlan => Cow::Borrowed(truth),
                    TruthProtocol::Perturbed => Cow::Owned(execute_from(&problem.model, traj, &start.truth)),
                };
                let z = measurements(&problem.model, &problem.info.sensor, &truth, &mut rng);
                run_filter(kind, &setup, traj, &z, &start.q_hat0).map(|filter| (truth, filter))
            }
            Control::Tracking(law) => run_tracking(kind, &setup, traj, law, &start.truth, &start.q_hat0, &mut rng)
                .map(|run| (Cow::Owned(run.truth), run.filter)),
        };
        let finished = executed.as_ref().map_err(ToString::to_string).map(|(truth, filter)| {
            let truth_final = truth.last().copied().unwrap_or(start.truth);
            let tracking_error = (problem.model.pose_of_state(&truth_final) - plan_end).fixed_rows::<2>(0).norm();
            FinishedRun { truth_final, filter, tracking_error }
        });
        tally.record(&problem.model, finished, message);
    }
    tally.finish(None)
}

/// The filters' setup from `problem`'s information; why it cannot be built is noted in
/// `message` for `kind`.
pub(crate) fn filter_setup<'p, M, S: Sensor, const N: usize, const K: usize, const NE: usize>(
    problem: &'p Problem<M, N, K, NE, S>,
    kind: EstimatorKind,
    message: &mut Option<String>,
) -> Option<FilterSetup<'p, M, N, NE, S>>
where
    M: FlatSystem<N, K, NE>,
{
    let info = &problem.info;
    FilterSetup::from_information(&problem.model, &info.sensor, &info.prior, &info.extended_prior)
        .map_err(|e| {
            message.get_or_insert(format!("{kind}: {e}"));
        })
        .ok()
}
