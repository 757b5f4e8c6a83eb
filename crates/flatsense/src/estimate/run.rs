//! Offline execution of a plan (docs/design.md section 7, the letter's Sec. IV): the true robot starts
//! at `q0` and receives the planned physical inputs open-loop (no process noise), the sensor
//! measures at `t_1 .. t_N` with noise `N(0, R)`, and an estimator runs over them from
//! `q_hat0 ~ N(q0, P0)`; truth and predictions share one integrator ([`crate::model::rk4_step`]).
//! The closed loop, where the inputs come from a tracking law on the estimate, is
//! [`crate::estimate::tracking`]'s.

use super::filter::{AppliedStep, Filter};
use super::{EstimateError, Estimator, EstimatorKind, state_error};
use crate::linalg::spd_inverse;
use crate::model::{FlatSystem, rk4_step};
use crate::sensor::{BuiltinSensor, Sensor};
use crate::trajectory::Trajectory;
use nalgebra::{DMatrix, DVector, SMatrix, SVector, SymmetricEigen};
use rand::{Rng, RngExt};
use rand_distr::StandardNormal;

/// The true states at `t_0 .. t_N`: from `traj.state[0]` (the plan's `q(t0) = q0`), the planned
/// physical inputs `traj.input` applied open-loop, integrated by [`rk4_step`] with step `dT`.
pub fn execute<M, const N: usize, const K: usize, const NE: usize>(
    model: &M,
    traj: &Trajectory<f64, N, K, NE>,
) -> Vec<SVector<f64, N>>
where
    M: FlatSystem<N, K, NE>,
{
    match traj.state.first() {
        Some(&q0) => execute_from(model, traj, &q0),
        None => Vec::new(),
    }
}

/// [`execute`] from the true start `q_start` (the plan's inputs, open-loop, whatever the start).
pub fn execute_from<M, const N: usize, const K: usize, const NE: usize>(
    model: &M,
    traj: &Trajectory<f64, N, K, NE>,
    q_start: &SVector<f64, N>,
) -> Vec<SVector<f64, N>>
where
    M: FlatSystem<N, K, NE>,
{
    let steps = traj.horizon.steps.min(traj.len().saturating_sub(1) / 2);
    let dt = traj.horizon.step;
    let mut truth = Vec::with_capacity(steps + 1);
    if traj.is_empty() {
        return truth;
    }
    truth.push(*q_start);
    let mut q = *q_start;
    for i in 0..steps {
        q = rk4_step(model, &q, &traj.input[2 * i], &traj.input[2 * i + 1], traj.input_left(2 * i + 2), dt);
        truth.push(q);
    }
    truth
}

/// Noisy measurements `z_i = h(pose(q_i)) + w_i`, `w_i ~ N(0, R)` (`R` = the sensor's per-sample
/// covariance), at `t_1 .. t_N`: one vector per state of `truth` after the first. `w_i = F n_i`
/// with `F` the Cholesky factor of `R` ([`crate::sensor::Noise::correlate`]) and `n_i` standard
/// normal draws of `rng` (deterministic given it). Angle measurements are not wrapped after the
/// noise is added (the filters wrap the innovations).
pub fn measurements<M, S, R, const N: usize, const K: usize, const NE: usize>(
    model: &M,
    sensor: &S,
    truth: &[SVector<f64, N>],
    rng: &mut R,
) -> Vec<DVector<f64>>
where
    M: FlatSystem<N, K, NE>,
    S: Sensor,
    R: Rng + ?Sized,
{
    truth.iter().skip(1).map(|q| measure(model, sensor, q, rng)).collect()
}

/// One noisy measurement `h(pose(q)) + w`, `w ~ N(0, R)`, drawing the sensor's `p` standard
/// normals from `rng` (the draws of [`measurements`] for one sample).
pub fn measure<M, S, R, const N: usize, const K: usize, const NE: usize>(
    model: &M,
    sensor: &S,
    q: &SVector<f64, N>,
    rng: &mut R,
) -> DVector<f64>
where
    M: FlatSystem<N, K, NE>,
    S: Sensor,
    R: Rng + ?Sized,
{
    let noise = DVector::<f64>::from_fn(sensor.len(), |_, _| rng.sample(StandardNormal));
    sensor.measure(&model.pose_of_state(q)) + sensor.noise().correlate(&noise)
}

/// The outcome of one estimator run at `t_f` (docs/design.md section 7 metrics).
#[derive(Debug, Clone, PartialEq)]
pub struct FilterRun<const N: usize> {
    /// `q(t_f) - q_hat(t_f)`, angles wrapped to `(-pi, pi]` (state units)
    pub final_error: SVector<f64, N>,
    /// `RMS(e_f)`: root mean square over the `n` components of the final error (mixed units, as in
    /// the letter)
    pub rms_final: f64,
    /// root mean square over the position components `(x, y)` of the final error (the model's
    /// [`FlatSystem::position_components`]), m
    pub rms_position_final: f64,
    /// `lambda_min(P^-1(t_f))` of the estimator's covariance of `q`
    pub lambda_min_info: f64,
    /// normalised estimation error squared `e_f^T P^-1(t_f) e_f` (no unit; `~ chi^2_n` for a
    /// consistent filter)
    pub nees_final: f64,
}

/// The metrics of `estimator` against the true final state.
pub fn final_metrics<M, E, const N: usize, const K: usize, const NE: usize>(
    model: &M,
    truth_final: &SVector<f64, N>,
    estimator: &E,
) -> Result<FilterRun<N>, EstimateError>
where
    M: FlatSystem<N, K, NE>,
    E: Estimator<N>,
{
    let non_finite = |quantity| EstimateError::NonFinite { filter: estimator.kind(), quantity, step: estimator.step() };
    let info = estimator.information()?;
    let e = state_error(model, truth_final, &estimator.q_hat());
    if e.iter().any(|x| !x.is_finite()) {
        return Err(non_finite("final error"));
    }
    // dynamic storage: nalgebra's eigen-decomposition of a generic `SMatrix<N, N>` needs typenum
    let lambda_min_info = SymmetricEigen::new(DMatrix::from_fn(N, N, |i, j| info[(i, j)])).eigenvalues.min();
    let nees_final = (e.transpose() * info * e)[(0, 0)];
    if !lambda_min_info.is_finite() || !nees_final.is_finite() {
        return Err(non_finite("information"));
    }
    // the inverse of a covariance conditioned beyond 1 / eps can come out indefinite
    if lambda_min_info <= 0.0 {
        let name = "the information P^-1(t_f) (its covariance is too ill-conditioned to invert)";
        return Err(EstimateError::NotPositiveDefinite { name, step: estimator.step() });
    }
    let rms_final = (e.norm_squared() / N as f64).sqrt();
    let [x, y] = model.position_components();
    let rms_position_final = ((e[x] * e[x] + e[y] * e[y]) / 2.0).sqrt();
    Ok(FilterRun { final_error: e, rms_final, rms_position_final, lambda_min_info, nees_final })
}

/// Checks the lengths of the trajectory and the measurements against the horizon and the sensor.
fn check_inputs<S: Sensor, const N: usize, const K: usize, const NE: usize>(
    sensor: &S,
    traj: &Trajectory<f64, N, K, NE>,
    measurements: &[DVector<f64>],
) -> Result<(), EstimateError> {
    let steps = traj.horizon.steps;
    let dimension = |what, expected, found| EstimateError::Dimension { what, expected, found };
    if traj.len() != 2 * steps + 1 {
        return Err(dimension("trajectory samples", 2 * steps + 1, traj.len()));
    }
    if measurements.len() != steps {
        return Err(dimension("measurements", steps, measurements.len()));
    }
    if let Some(z) = measurements.iter().find(|z| z.len() != sensor.len()) {
        return Err(dimension("measurements per sample", sensor.len(), z.len()));
    }
    Ok(())
}

/// What a filter run reads besides the path and the measurements: the model, the sensor and the
/// initial covariances.
#[derive(Debug, Clone)]
pub struct FilterSetup<'a, M, const N: usize, const NE: usize, S = BuiltinSensor> {
    /// the robot
    pub model: &'a M,
    /// the sensor
    pub sensor: &'a S,
    /// `P0`, the covariance of the initial estimate of `q` (squared state units)
    pub covariance: SMatrix<f64, N, N>,
    /// `blkdiag(P0, extra variances)`, the covariance of the initial extended state
    pub extended_covariance: SMatrix<f64, NE, NE>,
}

impl<'a, M, S, const N: usize, const NE: usize> FilterSetup<'a, M, N, NE, S> {
    /// The setup of a problem's filters from the prior information of `q` and of `q_e` (their
    /// inverses, which must be symmetric positive definite).
    pub fn from_information(
        model: &'a M,
        sensor: &'a S,
        prior: &SMatrix<f64, N, N>,
        extended_prior: &SMatrix<f64, NE, NE>,
    ) -> Result<Self, EstimateError> {
        let covariance = spd_inverse(prior).ok_or(EstimateError::NotPositiveDefinite { name: "P0", step: 0 })?;
        let extended_covariance = spd_inverse(extended_prior)
            .ok_or(EstimateError::NotPositiveDefinite { name: "blkdiag(P0, extra variances)", step: 0 })?;
        Ok(Self { model, sensor, covariance, extended_covariance })
    }
}

/// Runs the estimator `kind` over `t_1 .. t_N` from `q_hat0` ([`Filter::start`]): predict with
/// the plan's inputs open-loop, update with `measurements[i]` at `t_{i+1}`.
pub fn run_filter<M, S, const N: usize, const K: usize, const NE: usize>(
    kind: EstimatorKind,
    setup: &FilterSetup<'_, M, N, NE, S>,
    traj: &Trajectory<f64, N, K, NE>,
    measurements: &[DVector<f64>],
    q_hat0: &SVector<f64, N>,
) -> Result<Filter<N, K, NE>, EstimateError>
where
    M: FlatSystem<N, K, NE>,
    S: Sensor,
{
    check_inputs(setup.sensor, traj, measurements)?;
    let mut filter = Filter::start(kind, setup, traj, q_hat0)?;
    for (i, z) in measurements.iter().enumerate() {
        filter.predict(setup.model, traj, i, &AppliedStep::planned(traj, i))?;
        filter.update(setup.model, setup.sensor, z)?;
    }
    Ok(filter)
}

/// Runs the estimator `kind` over the executed plan (`truth` from [`execute`], `measurements`
/// from [`measurements`]) from the initial estimate `q_hat0`, and returns its metrics at `t_f`.
pub fn run_estimator<M, S, const N: usize, const K: usize, const NE: usize>(
    kind: EstimatorKind,
    setup: &FilterSetup<'_, M, N, NE, S>,
    traj: &Trajectory<f64, N, K, NE>,
    truth: &[SVector<f64, N>],
    measurements: &[DVector<f64>],
    q_hat0: &SVector<f64, N>,
) -> Result<FilterRun<N>, EstimateError>
where
    M: FlatSystem<N, K, NE>,
    S: Sensor,
{
    let steps = traj.horizon.steps;
    let Some(truth_final) = truth.get(steps).filter(|_| truth.len() == steps + 1) else {
        return Err(EstimateError::Dimension { what: "true states", expected: steps + 1, found: truth.len() });
    };
    final_metrics(setup.model, truth_final, &run_filter(kind, setup, traj, measurements, q_hat0)?)
}
