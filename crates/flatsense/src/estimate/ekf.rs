//! The `ekf` estimator (DESIGN.md section 7): a discrete-time extended Kalman filter on the
//! nonlinear model `q' = f(q, u)`, with the RK4 step as prediction, the exact Jacobian of that
//! step for the covariance, no process noise, and a Joseph-form range update. Also what both
//! estimators share: the [`Estimator`] trait, the error type and the wrapped state error.

use super::execution::rk4_step;
use crate::linalg::{spd_inverse, wrap_angle};
use crate::model::FlatSystem;
use crate::sensor::{MARKER_CLEARANCE, RangeSensor};
use nalgebra::{DMatrix, DVector, SMatrix, SVector};
use num_dual::{DualSVec64, jacobian};
use std::fmt;
use std::str::FromStr;
use thiserror::Error;

/// Which estimator runs over the executed plan.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum EstimatorKind {
    /// `ekf`: EKF on the original nonlinear model ([`Ekf`]).
    Ekf,
    /// `flat_ekf`: EKF on the Brunovsky state `eta` ([`super::FlatEkf`]).
    FlatEkf,
}

impl EstimatorKind {
    /// Both estimators, in report order.
    pub const ALL: [EstimatorKind; 2] = [EstimatorKind::Ekf, EstimatorKind::FlatEkf];

    /// The estimator's name in scenarios, on the command line and in JSON.
    pub fn name(self) -> &'static str {
        match self {
            EstimatorKind::Ekf => "ekf",
            EstimatorKind::FlatEkf => "flat_ekf",
        }
    }
}

impl fmt::Display for EstimatorKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// An unknown estimator name.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("unknown estimator `{0}` (expected ekf or flat_ekf)")]
pub struct UnknownEstimator(pub String);

impl FromStr for EstimatorKind {
    type Err = UnknownEstimator;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::ALL.into_iter().find(|k| k.name() == s).ok_or_else(|| UnknownEstimator(s.to_string()))
    }
}

/// Why an estimator run stopped. `step` counts the predictions done: the failure happened at or
/// just after `t_step = step dT`.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum EstimateError {
    /// A non-finite number appeared in the estimate or its covariance.
    #[error("{filter}: non-finite {quantity} at step {step}")]
    NonFinite {
        /// the estimator
        filter: EstimatorKind,
        /// which quantity (`covariance`, `estimate`, ...)
        quantity: &'static str,
        /// predictions done
        step: usize,
    },
    /// The innovation covariance `H P H^T + R` is not positive definite.
    #[error("{filter}: singular innovation covariance at step {step}")]
    SingularInnovation {
        /// the estimator
        filter: EstimatorKind,
        /// predictions done
        step: usize,
    },
    /// The estimated position is on a marker, where the range Jacobian is undefined.
    #[error("{filter}: the estimated position is within 1e-9 m of a marker at step {step}")]
    ThroughMarker {
        /// the estimator
        filter: EstimatorKind,
        /// predictions done
        step: usize,
    },
    /// The flat EKF's estimate reached the flatness singularity, where `E(q_e)` is singular.
    #[error("flat_ekf: the decoupling matrix E is singular at step {step} (singularity margin {margin:.3e})")]
    SingularDecoupling {
        /// predictions done
        step: usize,
        /// the model's singularity margin at the estimate
        margin: f64,
    },
    /// A covariance that must be inverted is not symmetric positive definite.
    #[error("{name} is not positive definite at step {step}")]
    NotPositiveDefinite {
        /// which matrix
        name: &'static str,
        /// predictions done
        step: usize,
    },
    /// Inputs of a run whose lengths do not fit the horizon or the sensor.
    #[error("{what}: expected {expected}, found {found}")]
    Dimension {
        /// which input
        what: &'static str,
        /// expected length
        expected: usize,
        /// length found
        found: usize,
    },
}

/// What the experiment reads from an estimator: the estimate of `q`, its covariance and
/// information (letter eq. 6 and 10: `P^-1(t)` is the estimator's `G_c(-inf, t)`).
pub trait Estimator<const N: usize> {
    /// Which estimator this is.
    fn kind(&self) -> EstimatorKind;
    /// Predictions done (`t = step dT`).
    fn step(&self) -> usize;
    /// The estimate `q_hat(t)` (state units).
    fn q_hat(&self) -> SVector<f64, N>;
    /// The covariance `P(t)` of `q_hat` (squared state units).
    fn covariance(&self) -> SMatrix<f64, N, N>;
    /// The information `P^-1(t)`; an error if `P` is not positive definite.
    fn information(&self) -> Result<SMatrix<f64, N, N>, EstimateError> {
        let name = match self.kind() {
            EstimatorKind::Ekf => "the ekf covariance",
            EstimatorKind::FlatEkf => "the flat_ekf covariance of q (letter eq. 11)",
        };
        spd_inverse(&self.covariance()).ok_or(EstimateError::NotPositiveDefinite { name, step: self.step() })
    }
}

/// `q_true - q_hat` with the model's angle components wrapped to `(-pi, pi]`.
pub fn state_error<M, const N: usize, const K: usize, const NE: usize>(
    model: &M,
    truth: &SVector<f64, N>,
    estimate: &SVector<f64, N>,
) -> SVector<f64, N>
where
    M: FlatSystem<N, K, NE>,
{
    let mut e = truth - estimate;
    for &c in model.angle_components() {
        if c < N {
            e[c] = wrap_angle(e[c]);
        }
    }
    e
}

/// Work memory of a range update (the range gradients and the innovations), reused from update
/// to update so that an update allocates nothing; not part of a filter's state (any two compare
/// equal).
#[derive(Debug, Clone, Default)]
pub(crate) struct RangeScratch {
    /// gradients `h_p` of the ranges over the planar position (rows of `H_p`)
    pub(crate) rows: Vec<SVector<f64, 2>>,
    /// innovations `z - h(p)`, m
    pub(crate) innovation: Vec<f64>,
}

impl PartialEq for RangeScratch {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

/// The range gradients and innovations `z - h(p)` at the estimated position `p`, written to
/// `scratch`; errors on a wrong number of ranges or a position on a marker.
pub(crate) fn range_innovation(
    sensor: &RangeSensor,
    z: &DVector<f64>,
    p: &SVector<f64, 2>,
    filter: EstimatorKind,
    step: usize,
    scratch: &mut RangeScratch,
) -> Result<(), EstimateError> {
    if z.len() != sensor.len() {
        return Err(EstimateError::Dimension {
            what: "ranges per measurement",
            expected: sensor.len(),
            found: z.len(),
        });
    }
    let clearance = sensor.clearance(p);
    if clearance.is_nan() || clearance < MARKER_CLEARANCE {
        return Err(EstimateError::ThroughMarker { filter, step });
    }
    scratch.rows.clear();
    scratch.rows.extend((0..sensor.len()).map(|i| sensor.range_gradient(i, p)));
    scratch.innovation.clear();
    scratch.innovation.extend((0..sensor.len()).map(|i| z[i] - sensor.range(i, p)));
    Ok(())
}

/// Kalman update of `(x, P)` with the range Jacobian `H = H_p M`: the range gradients `h_p` (rows
/// of `H_p`, p x 2) and the map `M` (2 x D) from the state to the planar position's differential
/// (`[I 0]` for `q`, the position rows of `J_eta` for `eta`); innovation `z - h(x)` and measurement
/// covariance `R = (C^T C)^-1` given by its whitening `C` ([`RangeSensor::whitening`]). The whitened
/// measurements `C z` have unit covariance, so they are taken one at a time, each by the Joseph
/// form `P = (I - k h) P (I - k h)^T + k k^T`, `k = P h^T / (h P h^T + 1)`, against the same
/// linearisation (the innovation of row `i` is corrected by `h_i` times the update so far): in
/// exact arithmetic this is the batch update `K = P H^T S^-1`, `S = H P H^T + R`, with fixed-size
/// arithmetic only. `None` if an innovation variance is not positive and finite.
pub(crate) fn joseph_update<const D: usize>(
    x: &mut SVector<f64, D>,
    p: &mut SMatrix<f64, D, D>,
    h_position: &[SVector<f64, 2>],
    position_map: &SMatrix<f64, 2, D>,
    innovation: &[f64],
    whitening: &DMatrix<f64>,
) -> Option<()> {
    let prior = *x;
    for i in 0..h_position.len() {
        // row i of C H_p and of C (z - h(x)); C is upper triangular
        let mut row_position = SVector::<f64, 2>::zeros();
        let mut nu = 0.0;
        for j in i..h_position.len() {
            let c = whitening[(i, j)];
            if c != 0.0 {
                row_position += h_position[j] * c;
                nu += c * innovation[j];
            }
        }
        let row = position_map.transpose() * row_position;
        nu -= row.dot(&(*x - prior));
        let ph = *p * row;
        let s = row.dot(&ph) + 1.0;
        if !(s.is_finite() && s > 0.0) {
            return None;
        }
        let gain = ph / s;
        *x += gain * nu;
        let a = SMatrix::<f64, D, D>::identity() - gain * row.transpose();
        let updated = a * *p * a.transpose() + gain * gain.transpose();
        *p = (updated + updated.transpose()) * 0.5;
    }
    Some(())
}

/// The `ekf`: estimate `q_hat` and covariance `P` of the original state.
#[derive(Debug, Clone, PartialEq)]
pub struct Ekf<const N: usize> {
    q_hat: SVector<f64, N>,
    covariance: SMatrix<f64, N, N>,
    step: usize,
    scratch: RangeScratch,
}

impl<const N: usize> Ekf<N> {
    /// A filter at `t0` with estimate `q_hat0` and covariance `P0` (squared state units).
    pub fn new(q_hat0: SVector<f64, N>, p0: SMatrix<f64, N, N>) -> Self {
        Self { q_hat: q_hat0, covariance: p0, step: 0, scratch: RangeScratch::default() }
    }

    /// Prediction over one step of `dt` seconds with the physical inputs `u0`, `u_mid`, `u1` at
    /// the step's start, middle and end: `q_hat <- Phi_dT(q_hat)` (the RK4 step of the nonlinear
    /// model) and `P <- F P F^T` with `F = d Phi_dT / d q` at `q_hat`, exact by dual numbers
    /// pushed through the same RK4 step. No process noise.
    pub fn predict<M, const K: usize, const NE: usize>(
        &mut self,
        model: &M,
        u0: &SVector<f64, K>,
        u_mid: &SVector<f64, K>,
        u1: &SVector<f64, K>,
        dt: f64,
    ) -> Result<(), EstimateError>
    where
        M: FlatSystem<N, K, NE>,
    {
        let (q, f) = step_jacobian(model, &self.q_hat, u0, u_mid, u1, dt);
        self.step += 1;
        let p = f * self.covariance * f.transpose();
        self.q_hat = q;
        self.covariance = (p + p.transpose()) * 0.5;
        self.check()
    }

    /// Update with the ranges `z` (m) measured now: `H = dh/dq` at `q_hat` (range gradients by
    /// automatic differentiation), Joseph form with the sensor's per-sample covariance `R`.
    pub fn update(&mut self, sensor: &RangeSensor, z: &DVector<f64>) -> Result<(), EstimateError> {
        let (filter, step) = (EstimatorKind::Ekf, self.step);
        let p = SVector::from([self.q_hat[0], self.q_hat[1]]);
        range_innovation(sensor, z, &p, filter, step, &mut self.scratch)?;
        let RangeScratch { rows, innovation } = &self.scratch;
        // H = [H_p 0]
        let position = SMatrix::<f64, 2, N>::from_fn(|i, j| if i == j { 1.0 } else { 0.0 });
        joseph_update(&mut self.q_hat, &mut self.covariance, rows, &position, innovation, sensor.whitening())
            .ok_or(EstimateError::SingularInnovation { filter, step })?;
        self.check()
    }

    fn check(&self) -> Result<(), EstimateError> {
        let non_finite = |quantity| EstimateError::NonFinite { filter: EstimatorKind::Ekf, quantity, step: self.step };
        if self.q_hat.iter().any(|x| !x.is_finite()) {
            return Err(non_finite("estimate"));
        }
        if self.covariance.iter().any(|x| !x.is_finite()) {
            return Err(non_finite("covariance"));
        }
        Ok(())
    }
}

impl<const N: usize> Estimator<N> for Ekf<N> {
    fn kind(&self) -> EstimatorKind {
        EstimatorKind::Ekf
    }
    fn step(&self) -> usize {
        self.step
    }
    fn q_hat(&self) -> SVector<f64, N> {
        self.q_hat
    }
    fn covariance(&self) -> SMatrix<f64, N, N> {
        self.covariance
    }
}

/// The RK4 step `Phi_dT(q)` and its exact Jacobian `F = d Phi_dT / d q` (dual numbers through
/// [`rk4_step`]).
pub fn step_jacobian<M, const N: usize, const K: usize, const NE: usize>(
    model: &M,
    q: &SVector<f64, N>,
    u0: &SVector<f64, K>,
    u_mid: &SVector<f64, K>,
    u1: &SVector<f64, K>,
    dt: f64,
) -> (SVector<f64, N>, SMatrix<f64, N, N>)
where
    M: FlatSystem<N, K, NE>,
{
    let lift = |u: &SVector<f64, K>| u.map(DualSVec64::<N>::from_re);
    let (u0, u_mid, u1) = (lift(u0), lift(u_mid), lift(u1));
    jacobian(|q| rk4_step(model, &q, &u0, &u_mid, &u1, dt), q)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::AnyProblem;
    use crate::estimate::execution::{execute, measurements, run_ekf};
    use crate::model::{PlanarQuadrotor, Unicycle};
    use crate::problem::Problem;
    use crate::scenario::Scenario;
    use crate::trajectory::Trajectory;
    use approx::assert_relative_eq;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    /// The unicycle scenario and the feasible example path of `examples/evaluate_path.rs`.
    fn unicycle_example() -> (Problem<Unicycle, 3, 2, 4>, Trajectory<f64, 3, 2, 4>) {
        let scenario = Scenario::load("unicycle").expect("built-in scenario");
        let Ok(AnyProblem::Unicycle(problem)) = AnyProblem::from_scenario(&scenario) else {
            panic!("the unicycle scenario builds a unicycle problem")
        };
        let path = [[14.0, 1.0], [12.5, 1.0], [10.0, 2.0], [7.0, 5.0], [5.0, 8.0], [3.0, 10.0]];
        let points: Vec<_> = path.iter().map(|p| SVector::from(*p)).collect();
        let mut traj = Trajectory::new();
        problem.sampler().sample(&problem.model, &points, &mut traj).expect("feasible path");
        (problem, traj)
    }

    /// `d Phi_dT / dq` by the chain rule through the RK4 stages with `A = df/dq`: a code path
    /// independent of the dual numbers pushed through the step.
    fn variational_step<M: FlatSystem<N, K, NE>, const N: usize, const K: usize, const NE: usize>(
        model: &M,
        q: &SVector<f64, N>,
        u: [&SVector<f64, K>; 3],
        h: f64,
    ) -> SMatrix<f64, N, N> {
        let id = SMatrix::<f64, N, N>::identity();
        let k1 = model.dynamics(q, u[0]);
        let d1 = model.dynamics_jacobian(q, u[0]);
        let q2 = q + k1 * (h / 2.0);
        let k2 = model.dynamics(&q2, u[1]);
        let d2 = model.dynamics_jacobian(&q2, u[1]) * (id + d1 * (h / 2.0));
        let q3 = q + k2 * (h / 2.0);
        let k3 = model.dynamics(&q3, u[1]);
        let d3 = model.dynamics_jacobian(&q3, u[1]) * (id + d2 * (h / 2.0));
        let q4 = q + k3 * h;
        let d4 = model.dynamics_jacobian(&q4, u[2]) * (id + d3 * h);
        id + (d1 + (d2 + d3) * 2.0 + d4) * (h / 6.0)
    }

    #[test]
    fn step_jacobian_matches_the_chain_rule_and_finite_differences() {
        let model = PlanarQuadrotor::default();
        let q = SVector::from([3.0, 2.0, 0.4, -0.3, 0.2, -0.5]);
        let u = [SVector::from([5.1, 0.2]), SVector::from([5.0, -0.1]), SVector::from([4.8, 0.3])];
        let (value, f) = step_jacobian(&model, &q, &u[0], &u[1], &u[2], 0.1);
        assert_eq!(value, rk4_step(&model, &q, &u[0], &u[1], &u[2], 0.1));
        assert_relative_eq!(f, variational_step(&model, &q, [&u[0], &u[1], &u[2]], 0.1), epsilon = 1e-13);
        for j in 0..6 {
            let mut dq = SVector::<f64, 6>::zeros();
            dq[j] = 1e-6;
            let plus = rk4_step(&model, &(q + dq), &u[0], &u[1], &u[2], 0.1);
            let minus = rk4_step(&model, &(q - dq), &u[0], &u[1], &u[2], 0.1);
            assert_relative_eq!(f.column(j).into_owned(), (plus - minus) / 2e-6, epsilon = 1e-7);
        }
    }

    #[test]
    fn information_equals_the_discrete_information_recursion() {
        let (problem, traj) = unicycle_example();
        let truth = execute(&problem.model, &traj);
        // noise-free ranges and an exact start: the EKF linearises along the true path
        let z: Vec<_> =
            truth.iter().skip(1).map(|q| problem.info.sensor.measure(&SVector::from([q[0], q[1]]))).collect();
        let ekf = run_ekf(&problem, &traj, &z, &truth[0]).expect("the filter runs");
        let r_inv = problem.info.sensor.covariance().clone().try_inverse().expect("R is regular");
        let mut y = problem.info.prior;
        for i in 0..traj.horizon.steps {
            let u = [&traj.input[2 * i], &traj.input[2 * i + 1], &traj.input[2 * i + 2]];
            let f_inv = variational_step(&problem.model, &truth[i], u, traj.horizon.step).try_inverse().unwrap();
            y = f_inv.transpose() * y * f_inv;
            // H = unit vectors from the markers to the position, in the position columns
            let q = truth[i + 1];
            let mut h = DMatrix::<f64>::zeros(2, 3);
            for (m, marker) in problem.info.sensor.markers().iter().enumerate() {
                let d = SVector::from([q[0] - marker[0], q[1] - marker[1]]);
                h[(m, 0)] = d[0] / d.norm();
                h[(m, 1)] = d[1] / d.norm();
            }
            let hrh = h.transpose() * &r_inv * h;
            y += SMatrix::<f64, 3, 3>::from_fn(|a, b| hrh[(a, b)]);
        }
        let info = ekf.information().expect("P is positive definite");
        assert!((info - y).norm() <= 1e-9 * y.norm(), "information {info} vs recursion {y}");
        assert_relative_eq!(ekf.q_hat(), truth[truth.len() - 1], epsilon = 1e-12);
    }

    #[test]
    fn with_tiny_noise_and_an_exact_start_the_ekf_stays_on_the_truth() {
        let (mut problem, traj) = unicycle_example();
        let markers = problem.info.sensor.markers().to_vec();
        let r = DMatrix::<f64>::identity(2, 2) * 1e-14;
        problem.info.sensor = RangeSensor::new(markers, r, traj.horizon.step).expect("valid sensor");
        let truth = execute(&problem.model, &traj);
        let z = measurements(&problem.info.sensor, &truth, &mut ChaCha8Rng::seed_from_u64(7)).expect("R is SPD");
        let mut ekf = Ekf::new(truth[0], problem.info.prior.try_inverse().unwrap());
        for (i, z) in z.iter().enumerate() {
            let u = &traj.input;
            ekf.predict(&problem.model, &u[2 * i], &u[2 * i + 1], &u[2 * i + 2], traj.horizon.step).unwrap();
            ekf.update(&problem.info.sensor, z).unwrap();
            let e = state_error(&problem.model, &truth[i + 1], &ekf.q_hat());
            assert!(e.norm() < 1e-5, "error {e} at step {}", i + 1);
        }
        // the ranges pin the position: its variance is of the order of R
        assert!(ekf.covariance()[(0, 0)] < 1e-12 && ekf.covariance()[(1, 1)] < 1e-12);
    }

    #[test]
    fn sequential_whitened_updates_equal_the_batch_kalman_update() {
        // three markers with correlated noise: the whitening C is a full upper triangle
        let markers = vec![[0.0, 0.0], [0.0, 5.0], [4.0, 1.0]];
        let r = DMatrix::from_row_slice(3, 3, &[0.1, 0.03, -0.02, 0.03, 0.2, 0.05, -0.02, 0.05, 0.15]);
        let sensor = RangeSensor::new(markers, r.clone(), 0.1).expect("R is SPD");
        let c = sensor.whitening();
        assert_relative_eq!(c * &r * c.transpose(), DMatrix::identity(3, 3), epsilon = 1e-12);
        let p0 =
            SMatrix::<f64, 4, 4>::from_fn(|i, j| if i == j { 0.3 + 0.1 * i as f64 } else { 0.02 * (i + j) as f64 });
        let x0 = SVector::from([1.0, 2.0, 0.3, -0.5]);
        let rows: Vec<SVector<f64, 2>> =
            vec![SVector::from([0.6, -0.8]), SVector::from([0.1, 0.9]), SVector::from([-1.0, 0.2])];
        let map = SMatrix::<f64, 2, 4>::from_row_slice(&[1.0, 0.2, -0.3, 0.5, 0.1, 0.9, 0.4, -0.6]);
        let innovation = [0.4, -0.2, 0.1];
        let (mut x, mut p) = (x0, p0);
        joseph_update(&mut x, &mut p, &rows, &map, &innovation, c).expect("positive innovation variances");
        let hp = DMatrix::from_fn(3, 2, |i, j| rows[i][j]);
        let h = hp * DMatrix::from_fn(2, 4, |i, j| map[(i, j)]);
        let pd = DMatrix::from_fn(4, 4, |i, j| p0[(i, j)]);
        let s = &h * &pd * h.transpose() + &r;
        let gain = &pd * h.transpose() * s.try_inverse().expect("S is regular");
        let expected_x = DVector::from_column_slice(x0.as_slice()) + &gain * DVector::from_column_slice(&innovation);
        let expected_p = (DMatrix::identity(4, 4) - &gain * &h) * &pd;
        for i in 0..4 {
            assert_relative_eq!(x[i], expected_x[i], epsilon = 1e-12);
            for j in 0..4 {
                assert_relative_eq!(p[(i, j)], expected_p[(i, j)], epsilon = 1e-12);
            }
        }
    }

    #[test]
    fn state_error_wraps_angles_only() {
        let e = state_error(&Unicycle, &SVector::from([1.0, 2.0, 3.1]), &SVector::from([0.5, 2.5, -3.1]));
        assert_relative_eq!(e, SVector::from([0.5, -0.5, 6.2 - 2.0 * std::f64::consts::PI]), epsilon = 1e-12);
        let q = PlanarQuadrotor::default();
        let e = state_error(
            &q,
            &SVector::from([7.0, 0.0, 0.0, 0.0, 3.0, 0.0]),
            &SVector::from([0.0, 0.0, 0.0, 0.0, -3.0, 7.0]),
        );
        assert_relative_eq!(
            e,
            SVector::from([7.0, 0.0, 0.0, 0.0, 6.0 - 2.0 * std::f64::consts::PI, -7.0]),
            epsilon = 1e-12
        );
    }

    #[test]
    fn failures_are_errors_naming_the_step() {
        let (problem, _) = unicycle_example();
        let sensor = &problem.info.sensor;
        let u = SVector::from([1.0, 0.1]);
        // an estimate on a marker
        let mut ekf = Ekf::new(SVector::from([0.0, 5.0, 0.0]), SMatrix::identity());
        assert_eq!(
            ekf.update(sensor, &DVector::from_vec(vec![5.0, 0.0])),
            Err(EstimateError::ThroughMarker { filter: EstimatorKind::Ekf, step: 0 })
        );
        // a NaN in the covariance
        let mut ekf = Ekf::new(SVector::from([5.0, 5.0, 0.0]), SMatrix::identity() * f64::NAN);
        assert_eq!(
            ekf.predict(&Unicycle, &u, &u, &u, 0.1),
            Err(EstimateError::NonFinite { filter: EstimatorKind::Ekf, quantity: "covariance", step: 1 })
        );
        // a covariance that is not positive definite cannot be inverted
        let ekf = Ekf::new(SVector::from([5.0, 5.0, 0.0]), -SMatrix::<f64, 3, 3>::identity());
        assert!(matches!(ekf.information(), Err(EstimateError::NotPositiveDefinite { step: 0, .. })));
        // an innovation covariance that is not positive definite
        let mut ekf = Ekf::new(SVector::from([5.0, 5.0, 0.0]), -SMatrix::<f64, 3, 3>::identity());
        assert_eq!(
            ekf.update(sensor, &DVector::from_vec(vec![7.0, 5.0])),
            Err(EstimateError::SingularInnovation { filter: EstimatorKind::Ekf, step: 0 })
        );
        // a measurement of the wrong size
        assert!(matches!(ekf.update(sensor, &DVector::zeros(3)), Err(EstimateError::Dimension { found: 3, .. })));
    }

    #[test]
    fn estimator_names_round_trip() {
        for kind in EstimatorKind::ALL {
            assert_eq!(kind.name().parse::<EstimatorKind>(), Ok(kind));
            assert_eq!(kind.to_string(), kind.name());
        }
        assert_eq!("EKF".parse::<EstimatorKind>(), Err(UnknownEstimator("EKF".into())));
    }
}
