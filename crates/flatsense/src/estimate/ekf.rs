//! The `ekf` estimator (docs/design.md section 7): a discrete-time extended Kalman filter on the
//! nonlinear model `q' = f(q, u)`, with the RK4 step as prediction, the exact Jacobian of that
//! step for the covariance, no process noise, and a Joseph-form range update.

use super::kalman::{UpdateScratch, innovation, joseph_update};
use super::{EstimateError, Estimator, EstimatorKind, check_finite};
use crate::model::{FlatSystem, rk4_step};
use crate::sensor::{Sensed, Sensor};
use nalgebra::{DVector, SMatrix, SVector};
use num_dual::{DualSVec64, jacobian};

/// The `ekf`: estimate `q_hat` and covariance `P` of the original state.
#[derive(Debug, Clone, PartialEq)]
pub struct Ekf<const N: usize> {
    q_hat: SVector<f64, N>,
    covariance: SMatrix<f64, N, N>,
    step: usize,
    scratch: UpdateScratch,
}

impl<const N: usize> Ekf<N> {
    /// A filter at `t0` with estimate `q_hat0` and covariance `P0` (squared state units).
    pub fn new(q_hat0: SVector<f64, N>, p0: SMatrix<f64, N, N>) -> Self {
        Self { q_hat: q_hat0, covariance: p0, step: 0, scratch: UpdateScratch::default() }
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

    /// Update with the measurements `z` taken now: `H = dh/dq` at `q_hat` (the sensor's gradients
    /// over the pose, placed at the state components the model declares), Joseph form with the
    /// sensor's per-sample covariance `R`.
    pub fn update<M, S, const K: usize, const NE: usize>(
        &mut self,
        model: &M,
        sensor: &S,
        z: &DVector<f64>,
    ) -> Result<(), EstimateError>
    where
        M: FlatSystem<N, K, NE>,
        S: Sensor,
    {
        let (filter, step) = (EstimatorKind::Ekf, self.step);
        innovation(sensor, z, &model.pose_of_state(&self.q_hat), filter, step, &mut self.scratch)?;
        let UpdateScratch { rows, innovation } = &self.scratch;
        // H = H_pose M, M the rows of the identity at the sensed components
        let (x, p, noise) = (&mut self.q_hat, &mut self.covariance, sensor.noise());
        match Sensed::of(model, sensor) {
            Sensed::Position(c) => joseph_update(x, p, rows, &Sensed::selection::<2, N>(&c), innovation, noise),
            Sensed::Pose(c) => joseph_update(x, p, rows, &Sensed::selection::<3, N>(&c), innovation, noise),
        }
        .ok_or(EstimateError::SingularInnovation { filter, step })?;
        self.check()
    }

    fn check(&self) -> Result<(), EstimateError> {
        check_finite(EstimatorKind::Ekf, self.step, &self.q_hat, &self.covariance)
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
    use crate::estimate::state_error;
    use crate::estimate::test_paths::unicycle_example;
    use crate::estimate::{FilterSetup, execute, measurements, run_filter};
    use crate::model::{PlanarQuadrotor, Unicycle};
    use crate::sensor::{NoiseCovariance, RangeSensor};
    use approx::assert_relative_eq;
    use nalgebra::DMatrix;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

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
            truth.iter().skip(1).map(|q| problem.info.sensor.measure(&problem.model.pose_of_state(q))).collect();
        let info = &problem.info;
        let setup = FilterSetup::from_information(&problem.model, &info.sensor, &info.prior, &info.extended_prior)
            .expect("SPD priors");
        let ekf = run_filter(EstimatorKind::Ekf, &setup, &traj, &z, &truth[0]).expect("the filter runs");
        let r_inv = problem.info.sensor.noise().covariance().to_matrix().try_inverse().expect("R is regular");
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
        let r = NoiseCovariance::Diagonal(vec![1e-14; 2]);
        problem.info.sensor = RangeSensor::new(markers, r, traj.horizon.step).expect("valid sensor").into();
        let truth = execute(&problem.model, &traj);
        let z = measurements(&problem.model, &problem.info.sensor, &truth, &mut ChaCha8Rng::seed_from_u64(7));
        let mut ekf = Ekf::new(truth[0], problem.info.prior.try_inverse().unwrap());
        for (i, z) in z.iter().enumerate() {
            let u = &traj.input;
            ekf.predict(&problem.model, &u[2 * i], &u[2 * i + 1], &u[2 * i + 2], traj.horizon.step).unwrap();
            ekf.update(&problem.model, &problem.info.sensor, z).unwrap();
            let e = state_error(&problem.model, &truth[i + 1], &ekf.q_hat());
            assert!(e.norm() < 1e-5, "error {e} at step {}", i + 1);
        }
        // the ranges pin the position: its variance is of the order of R
        assert!(ekf.covariance()[(0, 0)] < 1e-12 && ekf.covariance()[(1, 1)] < 1e-12);
    }

    #[test]
    fn failures_are_errors_naming_the_step() {
        let (problem, _) = unicycle_example();
        let sensor = &problem.info.sensor;
        let u = SVector::from([1.0, 0.1]);
        // an estimate on a marker
        let mut ekf = Ekf::new(SVector::from([0.0, 5.0, 0.0]), SMatrix::identity());
        assert_eq!(
            ekf.update(&Unicycle, sensor, &DVector::from_vec(vec![5.0, 0.0])),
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
            ekf.update(&Unicycle, sensor, &DVector::from_vec(vec![7.0, 5.0])),
            Err(EstimateError::SingularInnovation { filter: EstimatorKind::Ekf, step: 0 })
        );
        // a measurement of the wrong size
        assert!(matches!(
            ekf.update(&Unicycle, sensor, &DVector::zeros(3)),
            Err(EstimateError::Dimension { found: 3, .. })
        ));
    }
}
