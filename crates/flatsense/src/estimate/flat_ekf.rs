//! The `flat_ekf` estimator (DESIGN.md section 7; the letter's observer for AS-FL paths): an EKF
//! on the Brunovsky state `eta = F_eta(q_e)` of system (8), `eta' = A_b eta + B_b v`, measured
//! through `z = h(F_eta^-1(eta))`.
//!
//! - Prediction: the *linear* Brunovsky model driven by `v_hat = E(q_hat_e) u_e + Gamma(q_hat_e)`,
//!   the applied (planned) extended input seen through the current estimate
//!   `q_hat_e = F_eta^-1(eta_hat)`. The mean is integrated by RK4 (`v_hat` at each stage's
//!   state, so the mean follows the extended dynamics exactly up to the integrator); the
//!   covariance by the transition matrix of (8), `Phi = exp(A_b dT)` in closed form, i.e. as if
//!   `v` were exogenous: the dependence of `v_hat` on `eta` is not linearised.
//! - Update: `H_eta = H_pose J_pose` (the sensed components' rows of `J_eta = d q_e / d eta`),
//!   Joseph form.
//! - Output: `q_hat` = leading `n` components of `F_eta^-1(eta_hat)`, and its covariance by the
//!   letter's eq. (11), `P_qe ~= J_eta P_eta J_eta^T` (leading `n x n` block), exact only for a
//!   linear `F_eta`.

use super::kalman::{UpdateScratch, innovation, joseph_update};
use super::{EstimateError, Estimator, EstimatorKind};
use crate::linalg::brunovsky_exp;
use crate::model::FlatSystem;
use crate::sensor::{Sensed, Sensor};
use nalgebra::{DVector, SMatrix, SVector};

/// Singularity margins at or below this value count as singular (as when sampling a trajectory).
const SINGULAR_MARGIN: f64 = 1e-12;

/// The `flat_ekf`: estimate `eta_hat` and covariance `P_eta` of the Brunovsky state, with the
/// extended state `q_hat_e = F_eta^-1(eta_hat)` and `J_eta` there kept up to date.
#[derive(Debug, Clone, PartialEq)]
pub struct FlatEkf<const N: usize, const K: usize, const NE: usize> {
    eta_hat: SVector<f64, NE>,
    p_eta: SMatrix<f64, NE, NE>,
    qe_hat: SVector<f64, NE>,
    j_eta: SMatrix<f64, NE, NE>,
    step: usize,
    scratch: UpdateScratch,
}

impl<const N: usize, const K: usize, const NE: usize> FlatEkf<N, K, NE> {
    /// A filter at `t0` from an estimate `qe_hat0` of the extended state (`q_hat0` followed by the
    /// extended states absent from `q`) with covariance `P_qe0` (e.g. `blkdiag(P0, extra
    /// variances)`): `eta_hat0 = F_eta(qe_hat0)`, `P_eta0 = J_eta^-1 P_qe0 J_eta^-T` with
    /// `J_eta^-1 = d F_eta / d q_e` at `qe_hat0`.
    pub fn new<M>(model: &M, qe_hat0: &SVector<f64, NE>, p_qe0: &SMatrix<f64, NE, NE>) -> Result<Self, EstimateError>
    where
        M: FlatSystem<N, K, NE>,
    {
        let eta_hat = model.extended_to_eta(qe_hat0);
        let j_inv = model.eta_jacobian_inverse(qe_hat0);
        let p = j_inv * p_qe0 * j_inv.transpose();
        let mut filter = Self {
            eta_hat,
            p_eta: (p + p.transpose()) * 0.5,
            qe_hat: SVector::zeros(),
            j_eta: SMatrix::zeros(),
            step: 0,
            scratch: UpdateScratch::default(),
        };
        filter.refresh(model)?;
        Ok(filter)
    }

    /// The estimate `eta_hat` of the Brunovsky state.
    pub fn eta_hat(&self) -> &SVector<f64, NE> {
        &self.eta_hat
    }

    /// The covariance `P_eta` of `eta_hat` (letter eq. 10: `P_eta^-1 = G^eta_c(-inf, t)`).
    pub fn eta_covariance(&self) -> &SMatrix<f64, NE, NE> {
        &self.p_eta
    }

    /// The extended state estimate `q_hat_e = F_eta^-1(eta_hat)`.
    pub fn extended_estimate(&self) -> &SVector<f64, NE> {
        &self.qe_hat
    }

    /// The covariance of the extended state by the letter's eq. (11), `J_eta P_eta J_eta^T`.
    pub fn extended_covariance(&self) -> SMatrix<f64, NE, NE> {
        let p = self.j_eta * self.p_eta * self.j_eta.transpose();
        (p + p.transpose()) * 0.5
    }

    /// Prediction over one step of `dt` seconds with the extended inputs `ue0`, `ue_mid`, `ue1`
    /// at the step's start, middle and end: RK4 of `eta' = A_b eta + B_b v_hat(eta)` for the
    /// mean, `P_eta <- Phi P_eta Phi^T` with `Phi = exp(A_b dT)`. No process noise.
    pub fn predict<M>(
        &mut self,
        model: &M,
        ue0: &SVector<f64, K>,
        ue_mid: &SVector<f64, K>,
        ue1: &SVector<f64, K>,
        dt: f64,
    ) -> Result<(), EstimateError>
    where
        M: FlatSystem<N, K, NE>,
    {
        let step = self.step;
        let eta = self.eta_hat;
        let k1 = brunovsky_rate(model, &eta, ue0, step)?;
        let k2 = brunovsky_rate(model, &(eta + k1 * (0.5 * dt)), ue_mid, step)?;
        let k3 = brunovsky_rate(model, &(eta + k2 * (0.5 * dt)), ue_mid, step)?;
        let k4 = brunovsky_rate(model, &(eta + k3 * dt), ue1, step)?;
        self.eta_hat = eta + (k1 + (k2 + k3) * 2.0 + k4) * (dt / 6.0);
        let phi = brunovsky_exp::<NE>(K, dt);
        let p = phi * self.p_eta * phi.transpose();
        self.p_eta = (p + p.transpose()) * 0.5;
        self.step += 1;
        self.refresh(model)
    }

    /// Update with the measurements `z` taken now: `z = h(pose(F_eta^-1(eta)))`,
    /// `H_eta = H_pose J_pose` with `J_pose` the sensed components' rows of `J_eta` at `eta_hat`,
    /// Joseph form with the sensor's per-sample covariance `R`.
    pub fn update<M, S>(&mut self, model: &M, sensor: &S, z: &DVector<f64>) -> Result<(), EstimateError>
    where
        M: FlatSystem<N, K, NE>,
        S: Sensor,
    {
        let (filter, step) = (EstimatorKind::FlatEkf, self.step);
        let q_hat = SVector::<f64, N>::from_fn(|i, _| self.qe_hat[i]);
        innovation(sensor, z, &model.pose_of_state(&q_hat), filter, step, &mut self.scratch)?;
        let UpdateScratch { rows, innovation } = &self.scratch;
        let (x, p, noise, j_eta) = (&mut self.eta_hat, &mut self.p_eta, sensor.noise(), &self.j_eta);
        match Sensed::of(model, sensor) {
            Sensed::Position(c) => {
                let map = SMatrix::<f64, 2, NE>::from_fn(|i, j| j_eta[(c[i], j)]);
                joseph_update(x, p, rows, &map, innovation, noise)
            }
            Sensed::Pose(c) => {
                let map = SMatrix::<f64, 3, NE>::from_fn(|i, j| j_eta[(c[i], j)]);
                joseph_update(x, p, rows, &map, innovation, noise)
            }
        }
        .ok_or(EstimateError::SingularInnovation { filter, step })?;
        self.refresh(model)
    }

    /// Recomputes `q_hat_e` and `J_eta` at `eta_hat` and checks that everything is finite and
    /// away from the flatness singularity.
    fn refresh<M>(&mut self, model: &M) -> Result<(), EstimateError>
    where
        M: FlatSystem<N, K, NE>,
    {
        let non_finite =
            |quantity| EstimateError::NonFinite { filter: EstimatorKind::FlatEkf, quantity, step: self.step };
        if self.eta_hat.iter().any(|x| !x.is_finite()) {
            return Err(non_finite("estimate eta"));
        }
        if self.p_eta.iter().any(|x| !x.is_finite()) {
            return Err(non_finite("covariance P_eta"));
        }
        let qe = model.eta_to_extended(&self.eta_hat);
        let margin = model.singularity_margin(&qe);
        if margin.is_nan() || margin <= SINGULAR_MARGIN {
            return Err(EstimateError::SingularDecoupling { step: self.step, margin });
        }
        let j = model.eta_jacobian(&self.eta_hat);
        if qe.iter().chain(j.iter()).any(|x| !x.is_finite()) {
            return Err(non_finite("inverse flatness map or its Jacobian J_eta"));
        }
        self.qe_hat = qe;
        self.j_eta = j;
        Ok(())
    }
}

/// `A_b eta + B_b v_hat` with `v_hat = E(q_e) u_e + Gamma(q_e)` at `q_e = F_eta^-1(eta)`.
fn brunovsky_rate<M, const N: usize, const K: usize, const NE: usize>(
    model: &M,
    eta: &SVector<f64, NE>,
    ue: &SVector<f64, K>,
    step: usize,
) -> Result<SVector<f64, NE>, EstimateError>
where
    M: FlatSystem<N, K, NE>,
{
    let qe = model.eta_to_extended(eta);
    let margin = model.singularity_margin(&qe);
    if margin.is_nan() || margin <= SINGULAR_MARGIN {
        return Err(EstimateError::SingularDecoupling { step, margin });
    }
    let (e, gamma) = model.decoupling(&qe);
    let v = e * ue + gamma;
    let mut rate = SVector::<f64, NE>::zeros();
    rate.fixed_rows_mut::<K>(NE - K).copy_from(&v);
    for i in 0..NE - K {
        rate[i] = eta[i + K];
    }
    if rate.iter().any(|x| !x.is_finite()) {
        return Err(EstimateError::NonFinite { filter: EstimatorKind::FlatEkf, quantity: "flat input v_hat", step });
    }
    Ok(rate)
}

impl<const N: usize, const K: usize, const NE: usize> Estimator<N> for FlatEkf<N, K, NE> {
    fn kind(&self) -> EstimatorKind {
        EstimatorKind::FlatEkf
    }
    fn step(&self) -> usize {
        self.step
    }
    fn q_hat(&self) -> SVector<f64, N> {
        self.qe_hat.fixed_rows::<N>(0).into_owned()
    }
    /// Letter eq. (11): leading `n x n` block of `J_eta P_eta J_eta^T`.
    fn covariance(&self) -> SMatrix<f64, N, N> {
        self.extended_covariance().fixed_view::<N, N>(0, 0).into_owned()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{PlanarQuadrotor, Unicycle};
    use crate::sensor::{NoiseCovariance, RangeSensor};
    use approx::assert_relative_eq;
    use nalgebra::DMatrix;

    fn quadrotor_start() -> (PlanarQuadrotor, SVector<f64, 8>, SMatrix<f64, 8, 8>) {
        let qe = SVector::from([9.8, 1.3, 0.2, -0.1, 0.15, -0.2, 5.2, 0.3]);
        let variances = [0.1, 0.1, 0.01, 0.01, 0.01, 0.01, 0.01, 0.02];
        (PlanarQuadrotor::default(), qe, SMatrix::from_diagonal(&SVector::from(variances)))
    }

    #[test]
    fn at_the_start_eq_11_returns_the_prior() {
        let (model, qe, p) = quadrotor_start();
        let filter = FlatEkf::<6, 2, 8>::new(&model, &qe, &p).expect("regular start");
        assert_relative_eq!(*filter.extended_estimate(), qe, epsilon = 1e-12);
        assert_relative_eq!(filter.extended_covariance(), p, epsilon = 1e-12);
        assert_relative_eq!(filter.q_hat(), qe.fixed_rows::<6>(0).into_owned(), epsilon = 1e-12);
        assert_relative_eq!(filter.covariance(), p.fixed_view::<6, 6>(0, 0).into_owned(), epsilon = 1e-12);
        assert_relative_eq!(filter.information().unwrap() * filter.covariance(), SMatrix::identity(), epsilon = 1e-10);
    }

    #[test]
    fn prediction_follows_the_extended_dynamics_and_the_brunovsky_transition() {
        let (model, qe, p) = quadrotor_start();
        let mut filter = FlatEkf::<6, 2, 8>::new(&model, &qe, &p).unwrap();
        let p_eta = *filter.eta_covariance();
        let ue = SVector::from([0.4, 0.05]);
        let dt = 0.01;
        filter.predict(&model, &ue, &ue, &ue, dt).unwrap();
        // reference: the extended dynamics q_e' = J_eta (A_b eta + B_b v) by 200 RK4 substeps
        let mut reference = qe;
        let h = dt / 200.0;
        for _ in 0..200 {
            let k1 = model.extended_dynamics(&reference, &ue);
            let k2 = model.extended_dynamics(&(reference + k1 * (h / 2.0)), &ue);
            let k3 = model.extended_dynamics(&(reference + k2 * (h / 2.0)), &ue);
            let k4 = model.extended_dynamics(&(reference + k3 * h), &ue);
            reference += (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0);
        }
        // RK4 local error O(dT^5): ~1e-10 here (3e-7 at dT = 0.05)
        assert_relative_eq!(*filter.extended_estimate(), reference, epsilon = 1e-9);
        // P_eta <- exp(A_b dT) P_eta exp(A_b dT)^T, against nalgebra's matrix exponential
        let mut ab = SMatrix::<f64, 8, 8>::zeros();
        for i in 0..6 {
            ab[(i, i + 2)] = 1.0;
        }
        let phi = (ab * dt).exp();
        assert_relative_eq!(*filter.eta_covariance(), phi * p_eta * phi.transpose(), epsilon = 1e-12);
        assert_eq!(filter.step(), 1);
    }

    #[test]
    fn update_is_the_kalman_update_with_h_eta_by_finite_differences() {
        let (model, qe, p) = quadrotor_start();
        let sensor =
            RangeSensor::new(vec![[0.0, 0.0], [0.0, 5.0]], NoiseCovariance::Diagonal(vec![0.1; 2]), 0.1).unwrap();
        let mut filter = FlatEkf::<6, 2, 8>::new(&model, &qe, &p).unwrap();
        let (eta, p_eta) = (*filter.eta_hat(), *filter.eta_covariance());
        let z = DVector::from_vec(vec![10.1, 9.3]);
        filter.update(&model, &sensor, &z).unwrap();
        let measure = |eta: &SVector<f64, 8>| {
            let qe = model.eta_to_extended(eta);
            sensor.measure(&SVector::from([qe[0], qe[1], qe[4]]))
        };
        let mut h = DMatrix::<f64>::zeros(2, 8);
        for j in 0..8 {
            let mut d = SVector::<f64, 8>::zeros();
            d[j] = 1e-6;
            h.set_column(j, &((measure(&(eta + d)) - measure(&(eta - d))) / 2e-6));
        }
        let pd = DMatrix::from_fn(8, 8, |i, j| p_eta[(i, j)]);
        let s = &h * &pd * h.transpose() + sensor.noise().covariance().to_matrix();
        let gain = &pd * h.transpose() * s.try_inverse().unwrap();
        let expected_eta = DVector::from_column_slice(eta.as_slice()) + &gain * (z - measure(&eta));
        let expected_p = (DMatrix::identity(8, 8) - &gain * &h) * pd;
        for i in 0..8 {
            assert_relative_eq!(filter.eta_hat()[i], expected_eta[i], epsilon = 1e-8);
            for j in 0..8 {
                assert_relative_eq!(filter.eta_covariance()[(i, j)], expected_p[(i, j)], epsilon = 1e-8);
            }
        }
    }

    #[test]
    fn the_flatness_singularity_is_an_error() {
        let p = SMatrix::<f64, 4, 4>::identity() * 0.01;
        let at_rest = SVector::from([5.0, 5.0, 0.3, 0.0]);
        assert!(matches!(
            FlatEkf::<3, 2, 4>::new(&Unicycle, &at_rest, &p),
            Err(EstimateError::SingularDecoupling { step: 0, .. })
        ));
        let (model, mut qe, p8) = quadrotor_start();
        qe[6] = 0.0;
        assert!(matches!(
            FlatEkf::<6, 2, 8>::new(&model, &qe, &p8),
            Err(EstimateError::SingularDecoupling { step: 0, .. })
        ));
        // a non-finite input is reported, not propagated
        let mut filter = FlatEkf::<3, 2, 4>::new(&Unicycle, &SVector::from([5.0, 5.0, 0.3, 1.0]), &p).unwrap();
        let nan = SVector::from([f64::NAN, 0.0]);
        assert_eq!(
            filter.predict(&Unicycle, &nan, &nan, &nan, 0.1),
            Err(EstimateError::NonFinite { filter: EstimatorKind::FlatEkf, quantity: "flat input v_hat", step: 0 })
        );
    }
}
