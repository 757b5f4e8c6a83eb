//! The `ukf` estimator: an unscented Kalman filter on the original state `q` (the letter's future
//! work, "the link of CG with nonlinear observers (UKF)"), with the applied inputs and no process
//! noise, as the `ekf`.
//!
//! The unscented transform uses the `2n + 1` sigma points `q_hat`, `q_hat +- sqrt(n + lambda)
//! L e_i` (`P = L L^T`), scaled with `alpha = 1`, `beta = 2`, `kappa = 0` (so `lambda = 0`): mean
//! weights `0` and `1 / 2n`, covariance weights `2` and `1 / 2n`, all non-negative, so the
//! covariances stay positive semi-definite. Angle components (of the state and of bearing
//! measurements) are averaged and differenced wrapped about the central point. Prediction pushes
//! every sigma point through the RK4 step of the dynamics ([`rk4_step`]); the update is
//! `K = C S^-1`, `S = sum w (Z_i - z)(Z_i - z)^T + R`, `C = sum w (X_i - q)(Z_i - z)^T`,
//! `P <- P - K S K^T`. On a linear system it is the Kalman filter (and the `ekf`) to rounding.

use super::{EstimateError, Estimator, EstimatorKind, check_finite};
use crate::linalg::wrap_angle;
use crate::model::{FlatSystem, rk4_step};
use crate::sensor::Sensor;
use nalgebra::{DMatrix, DVector, SMatrix, SVector};

/// Weight of the central sigma point in the covariance: `lambda / (n + lambda) + 1 - alpha^2 +
/// beta` with `alpha = 1`, `beta = 2`, `lambda = 0`.
const CENTRAL_COVARIANCE_WEIGHT: f64 = 2.0;

/// The `ukf`: estimate `q_hat` and covariance `P` of the original state.
#[derive(Debug, Clone, PartialEq)]
pub struct Ukf<const N: usize> {
    q_hat: SVector<f64, N>,
    covariance: SMatrix<f64, N, N>,
    step: usize,
}

/// The sigma points of `(mean, P)`: the mean, then `mean + sqrt(n) L e_i` and `mean - sqrt(n) L
/// e_i`; `None` if `P` is not positive definite.
fn sigma_points<const N: usize>(mean: &SVector<f64, N>, p: &SMatrix<f64, N, N>) -> Option<Vec<SVector<f64, N>>> {
    let l = p.cholesky()?.l() * (N as f64).sqrt();
    let mut points = Vec::with_capacity(2 * N + 1);
    points.push(*mean);
    points.extend((0..N).map(|i| mean + l.column(i)));
    points.extend((0..N).map(|i| mean - l.column(i)));
    Some(points)
}

/// The mean weight of sigma point `i` (`0` for the central one).
fn mean_weight(i: usize, n: usize) -> f64 {
    if i == 0 { 0.0 } else { 0.5 / n as f64 }
}

/// The covariance weight of sigma point `i`.
fn covariance_weight(i: usize, n: usize) -> f64 {
    if i == 0 { CENTRAL_COVARIANCE_WEIGHT } else { 0.5 / n as f64 }
}

/// `a - b` (state) with the components `angle` says wrapped to `(-pi, pi]`.
fn state_difference<const N: usize>(
    a: &SVector<f64, N>,
    b: &SVector<f64, N>,
    angle: impl Fn(usize) -> bool,
) -> SVector<f64, N> {
    SVector::from_fn(|i, _| if angle(i) { wrap_angle(a[i] - b[i]) } else { a[i] - b[i] })
}

/// `a_i - b_i` (measurements) with the components `angle` says wrapped, written to `out`.
fn measurement_difference(a: &DVector<f64>, b: &DVector<f64>, angle: impl Fn(usize) -> bool, out: &mut DVector<f64>) {
    for i in 0..a.len() {
        out[i] = if angle(i) { wrap_angle(a[i] - b[i]) } else { a[i] - b[i] };
    }
}

impl<const N: usize> Ukf<N> {
    /// A filter at `t0` with estimate `q_hat0` and covariance `P0` (squared state units).
    pub fn new(q_hat0: SVector<f64, N>, p0: SMatrix<f64, N, N>) -> Self {
        Self { q_hat: q_hat0, covariance: p0, step: 0 }
    }

    /// Prediction over one step of `dt` seconds with the physical inputs `u0`, `u_mid`, `u1` at
    /// the step's start, middle and end: every sigma point through the RK4 step. No process
    /// noise.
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
        let angles = model.angle_components();
        self.transform_state(|q| rk4_step(model, q, u0, u_mid, u1, dt), |c| angles.contains(&c))?;
        self.step += 1;
        self.check()
    }

    /// The state moved by `f`: its mean and covariance by the unscented transform.
    fn transform_state(
        &mut self,
        f: impl Fn(&SVector<f64, N>) -> SVector<f64, N>,
        angle: impl Fn(usize) -> bool + Copy,
    ) -> Result<(), EstimateError> {
        let points = sigma_points(&self.q_hat, &self.covariance).ok_or(self.not_positive_definite())?;
        let moved: Vec<SVector<f64, N>> = points.iter().map(f).collect();
        let center = moved[0];
        let mut mean = center;
        for (i, x) in moved.iter().enumerate() {
            mean += state_difference(x, &center, angle) * mean_weight(i, N);
        }
        let mut p = SMatrix::<f64, N, N>::zeros();
        for (i, x) in moved.iter().enumerate() {
            let d = state_difference(x, &mean, angle);
            p += d * d.transpose() * covariance_weight(i, N);
        }
        self.q_hat = mean;
        self.covariance = (p + p.transpose()) * 0.5;
        Ok(())
    }

    /// Update with the measurements `z` taken now, `z = h(pose(q)) + w`, `w ~ N(0, R)`.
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
        if z.len() != sensor.len() {
            return Err(EstimateError::Dimension {
                what: "measurements per sample",
                expected: sensor.len(),
                found: z.len(),
            });
        }
        if !sensor.defined_at(&model.pose_of_state(&self.q_hat)) {
            return Err(EstimateError::ThroughMarker { filter: EstimatorKind::Ukf, step: self.step });
        }
        let angles = model.angle_components();
        let r = sensor.noise().covariance().to_matrix();
        let h = |q: &SVector<f64, N>| sensor.measure(&model.pose_of_state(q));
        self.observe(z, h, &r, |c| angles.contains(&c), |i| sensor.is_angle(i))
    }

    /// The unscented update with the measurement function `h` and its noise covariance `r`.
    fn observe(
        &mut self,
        z: &DVector<f64>,
        h: impl Fn(&SVector<f64, N>) -> DVector<f64>,
        r: &DMatrix<f64>,
        state_angle: impl Fn(usize) -> bool + Copy,
        measurement_angle: impl Fn(usize) -> bool + Copy,
    ) -> Result<(), EstimateError> {
        let points = sigma_points(&self.q_hat, &self.covariance).ok_or(self.not_positive_definite())?;
        let predicted: Vec<DVector<f64>> = points.iter().map(&h).collect();
        let p = z.len();
        let mut dz = DVector::<f64>::zeros(p);
        let mut z_mean = predicted[0].clone();
        for (i, zi) in predicted.iter().enumerate() {
            measurement_difference(zi, &predicted[0], measurement_angle, &mut dz);
            z_mean.axpy(mean_weight(i, N), &dz, 1.0);
        }
        let mut s = r.clone();
        let mut c = DMatrix::<f64>::zeros(N, p);
        for (i, (x, zi)) in points.iter().zip(&predicted).enumerate() {
            let w = covariance_weight(i, N);
            measurement_difference(zi, &z_mean, measurement_angle, &mut dz);
            let dx = state_difference(x, &self.q_hat, state_angle);
            s.ger(w, &dz, &dz, 1.0);
            c.ger(w, &dx, &dz, 1.0);
        }
        let singular = EstimateError::SingularInnovation { filter: EstimatorKind::Ukf, step: self.step };
        let s_chol = s.clone().cholesky().ok_or(singular)?;
        // K = C S^-1: solve S K^T = C^T
        let gain = s_chol.solve(&c.transpose()).transpose();
        measurement_difference(z, &z_mean, measurement_angle, &mut dz);
        let correction = &gain * &dz;
        // K S K^T = C K^T
        let update = &c * gain.transpose();
        self.q_hat += SVector::<f64, N>::from_column_slice(correction.as_slice());
        let p = self.covariance - SMatrix::<f64, N, N>::from_column_slice(update.as_slice());
        self.covariance = (p + p.transpose()) * 0.5;
        self.check()
    }

    fn not_positive_definite(&self) -> EstimateError {
        EstimateError::NotPositiveDefinite { name: "the ukf covariance", step: self.step }
    }

    fn check(&self) -> Result<(), EstimateError> {
        check_finite(EstimatorKind::Ukf, self.step, &self.q_hat, &self.covariance)
    }
}

impl<const N: usize> Estimator<N> for Ukf<N> {
    fn kind(&self) -> EstimatorKind {
        EstimatorKind::Ukf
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

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn start() -> (SVector<f64, 3>, SMatrix<f64, 3, 3>) {
        let p = SMatrix::<f64, 3, 3>::from_row_slice(&[0.3, 0.05, 0.01, 0.05, 0.2, -0.02, 0.01, -0.02, 0.1]);
        (SVector::from([1.0, -2.0, 0.5]), p)
    }

    #[test]
    fn on_a_linear_system_the_ukf_is_the_kalman_filter() {
        let (q0, p0) = start();
        let a = SMatrix::<f64, 3, 3>::from_row_slice(&[1.0, 0.1, 0.0, 0.0, 1.0, 0.2, -0.1, 0.0, 0.9]);
        let b = SVector::from([0.3, -0.1, 0.05]);
        let h = nalgebra::DMatrix::from_row_slice(2, 3, &[1.0, 0.0, 0.5, 0.0, 2.0, -1.0]);
        let r = DMatrix::from_row_slice(2, 2, &[0.1, 0.02, 0.02, 0.05]);
        let z = DVector::from_vec(vec![1.7, -5.2]);
        let mut ukf = Ukf::new(q0, p0);
        ukf.transform_state(|q| a * q + b, |_| false).unwrap();
        let (q1, p1) = (a * q0 + b, a * p0 * a.transpose());
        assert_relative_eq!(ukf.q_hat, q1, epsilon = 1e-12);
        assert_relative_eq!(ukf.covariance, p1, epsilon = 1e-12);
        let measure = |q: &SVector<f64, 3>| &h * DVector::from_column_slice(q.as_slice());
        ukf.observe(&z, measure, &r, |_| false, |_| false).unwrap();
        // the Kalman update
        let pd = DMatrix::from_column_slice(3, 3, p1.as_slice());
        let s = &h * &pd * h.transpose() + &r;
        let gain = &pd * h.transpose() * s.try_inverse().unwrap();
        let q2 =
            DVector::from_column_slice(q1.as_slice()) + &gain * (&z - &h * DVector::from_column_slice(q1.as_slice()));
        let p2 = (DMatrix::identity(3, 3) - &gain * &h) * &pd;
        for i in 0..3 {
            assert_relative_eq!(ukf.q_hat[i], q2[i], epsilon = 1e-12);
            for j in 0..3 {
                assert_relative_eq!(ukf.covariance[(i, j)], p2[(i, j)], epsilon = 1e-12);
            }
        }
    }

    #[test]
    fn angles_are_averaged_and_differenced_across_the_cut() {
        // a heading near pi whose sigma points straddle the cut: the mean stays near pi, the
        // spread stays the prior's (an unwrapped average would land near 0 with a huge spread)
        let q0 = SVector::from([0.0, 0.0, std::f64::consts::PI - 0.01]);
        let p0 = SMatrix::<f64, 3, 3>::from_diagonal(&SVector::from([0.1, 0.1, 0.01]));
        let mut ukf = Ukf::new(q0, p0);
        let wrap = |q: &SVector<f64, 3>| SVector::from([q[0], q[1], wrap_angle(q[2])]);
        ukf.transform_state(wrap, |c| c == 2).unwrap();
        assert!((wrap_angle(ukf.q_hat[2]) - q0[2]).abs() < 1e-12, "{}", ukf.q_hat[2]);
        assert_relative_eq!(ukf.covariance, p0, epsilon = 1e-12);
    }

    #[test]
    fn a_covariance_that_is_not_positive_definite_is_an_error() {
        let (q0, mut p0) = start();
        p0[(2, 2)] = -1.0;
        let mut ukf = Ukf::new(q0, p0);
        let error = ukf.transform_state(|q| *q, |_| false).expect_err("indefinite");
        assert_eq!(error, EstimateError::NotPositiveDefinite { name: "the ukf covariance", step: 0 });
    }
}
