//! One closed loop: the truth driven by the tracking law on its filter's estimate, measured and
//! filtered step by step, the plan replanned every few steps or never.

use super::replan::replan_at;
use super::{FinalMetrics, LoopRun, OnlineSettings, OnlineStep};
use crate::estimate::tracking::Controller;
use crate::estimate::{AppliedStep, EstimateError, Estimator, Filter, FilterSetup, TruthProtocol, measure};
use crate::model::{FlatSystem, rk4_step};
use crate::problem::Problem;
use crate::sensor::Sensor;
use crate::trajectory::Trajectory;
use nalgebra::{DMatrix, SVector, SymmetricEigen};
use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

/// The plan being tracked: its trajectory and the global step it starts at.
pub(crate) struct CurrentPlan<const N: usize, const K: usize, const NE: usize> {
    pub traj: Trajectory<f64, N, K, NE>,
    pub first_step: usize,
}

/// Where the truth and the estimate start.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Start<const N: usize> {
    pub truth: SVector<f64, N>,
    pub q_hat0: SVector<f64, N>,
}

impl<const N: usize> Start<N> {
    /// The start of one run: `q0 + L0 xi` (`L0 L0^T = P0`, `xi` drawn from `rng`) is the
    /// estimate's start on the plan (the truth at `q0`), or the truth's under
    /// [`TruthProtocol::Perturbed`] (the estimate at `q0`). `None` when `P0` is not positive
    /// definite.
    pub(crate) fn draw<M, S, const K: usize, const NE: usize>(
        problem: &Problem<M, N, K, NE, S>,
        truth: TruthProtocol,
        rng: &mut ChaCha8Rng,
    ) -> Option<Self>
    where
        M: FlatSystem<N, K, NE>,
        S: Sensor,
    {
        let l0 = problem.info.prior.try_inverse()?.cholesky()?.l();
        let drawn = problem.initial_state + l0 * SVector::<f64, N>::from_fn(|_, _| rng.sample(StandardNormal));
        Some(match truth {
            TruthProtocol::OnPlan => Start { truth: problem.initial_state, q_hat0: drawn },
            TruthProtocol::Perturbed => Start { truth: drawn, q_hat0: problem.initial_state },
        })
    }
}

/// A closed loop's record and, when it ran to `t_f`, its final true state and filter.
pub(crate) struct ClosedLoop<const N: usize, const K: usize, const NE: usize> {
    pub run: LoopRun,
    pub end: Option<(SVector<f64, N>, Filter<N, K, NE>)>,
}

/// One closed loop from `start`, its measurement noise drawn from `rng`, replanning or not.
pub(crate) fn closed_loop<M, S, const N: usize, const K: usize, const NE: usize>(
    problem: &Problem<M, N, K, NE, S>,
    settings: &OnlineSettings,
    setup: &FilterSetup<'_, M, N, NE, S>,
    offline: &Trajectory<f64, N, K, NE>,
    start: &Start<N>,
    rng: &ChaCha8Rng,
    replanning: bool,
) -> ClosedLoop<N, K, NE>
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
    let mut rng = rng.clone();
    let mut filter = match Filter::start(kind, setup, offline, &start.q_hat0) {
        Ok(f) => f,
        Err(e) => {
            run.stopped = Some(e.to_string());
            return ClosedLoop { run, end: None };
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
            return ClosedLoop { run, end: None };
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
    ClosedLoop { run, end: Some((q, filter)) }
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
