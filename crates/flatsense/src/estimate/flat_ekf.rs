//! The flat filters (docs/design.md section 7; the letter's observer for AS-FL paths): EKFs on the
//! Brunovsky state `eta = F_eta(q_e)` of system (8), `eta' = A_b eta + B_b v`, measured through
//! `z = h(F_eta^-1(eta))`, which differ in their prediction ([`FlatPropagation`]):
//!
//! - `flat_ekf` ([`FlatPropagation::Planned`], the letter's, literally): the linear Brunovsky
//!   model driven by the *planned* flat input `v_plan = xi^(r)(t)`, mean and covariance by
//!   `Phi = exp(A_b dT)`: `eta_hat <- eta_plan(t+dT) + Phi (eta_hat - eta_plan(t)) + o`,
//!   `P_eta <- Phi P_eta Phi^T`, where `o` is the effect of a known flat input added to the
//!   plan's (zero open-loop; a tracking law's correction, [`crate::estimate::TrackingLaw`]).
//!   Exact when the truth follows the plan: it relies on that.
//! - `flat_ekf_linearized` ([`FlatPropagation::Linearized`]): the mean by RK4 of
//!   `eta' = A_b eta + B_b V(eta, u_e)` with `V(eta, u_e) = E(q_e) u_e + Gamma(q_e)` at
//!   `q_e = F_eta^-1(eta)` and the applied extended input `u_e`, the covariance by the exact
//!   Jacobian of that RK4 step (dual numbers): the consistent EKF in Brunovsky coordinates.
//! - `flat_ekf_applied` ([`FlatPropagation::Applied`]): the same mean, the covariance by
//!   `exp(A_b dT)` as if `v` were exogenous; the term `B_b dV/d eta` of the true error dynamics
//!   is dropped.
//!
//! All three update with `H_eta = H_pose J_pose` (the sensed components' rows of
//! `J_eta = d q_e / d eta`), Joseph form, and return `q_hat` = leading `n` components of
//! `F_eta^-1(eta_hat)` with its covariance by the letter's eq. (11), `P_qe ~= J_eta P_eta J_eta^T`
//! (leading `n x n` block), exact only for a linear `F_eta`.

use super::kalman::{UpdateScratch, innovation, joseph_update};
use super::{EstimateError, Estimator, EstimatorKind};
use crate::Real;
use crate::linalg::brunovsky_exp;
use crate::model::FlatSystem;
use crate::sensor::{Sensed, Sensor};
use nalgebra::{DVector, SMatrix, SVector};
use num_dual::{DualSVec64, jacobian};

/// Singularity margins at or below this value count as singular (as when sampling a trajectory).
const SINGULAR_MARGIN: f64 = 1e-12;

/// How a flat filter predicts (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FlatPropagation {
    /// `flat_ekf`: the Brunovsky model driven by the planned flat input (the letter's)
    Planned,
    /// `flat_ekf_linearized`: the applied input through the estimate, its exact Jacobian
    Linearized,
    /// `flat_ekf_applied`: the applied input through the estimate, the covariance by `exp(A_b dT)`
    Applied,
}

impl FlatPropagation {
    /// The estimator of this propagation.
    pub fn kind(self) -> EstimatorKind {
        match self {
            Self::Planned => EstimatorKind::FlatEkf,
            Self::Linearized => EstimatorKind::FlatEkfLinearized,
            Self::Applied => EstimatorKind::FlatEkfApplied,
        }
    }
}

/// What one prediction step of a flat filter may read: the applied extended inputs at the step's
/// start, middle and end (left limit), and the planned Brunovsky states at its start and end.
#[derive(Debug, Clone, Copy)]
pub struct FlatStep<'a, const K: usize, const NE: usize> {
    /// `u_e(t)`, `u_e(t + dT/2)`, `u_e(t + dT-)`
    pub extended_inputs: [&'a SVector<f64, K>; 3],
    /// `eta_plan(t)`, `eta_plan(t + dT)`
    pub planned_eta: [SVector<f64, NE>; 2],
    /// `o = int_0^dT exp(A_b (dT - s)) B_b w(s) ds` for the known flat input `w` applied on top
    /// of the plan's (zero open-loop), added to `flat_ekf`'s mean
    pub tracking_offset: SVector<f64, NE>,
    /// `dT`, s
    pub dt: f64,
}

/// A flat filter: estimate `eta_hat` and covariance `P_eta` of the Brunovsky state, with the
/// extended state `q_hat_e = F_eta^-1(eta_hat)` and `J_eta` there kept up to date.
#[derive(Debug, Clone, PartialEq)]
pub struct FlatEkf<const N: usize, const K: usize, const NE: usize> {
    propagation: FlatPropagation,
    eta_hat: SVector<f64, NE>,
    p_eta: SMatrix<f64, NE, NE>,
    qe_hat: SVector<f64, NE>,
    j_eta: SMatrix<f64, NE, NE>,
    step: usize,
    scratch: UpdateScratch,
}

impl<const N: usize, const K: usize, const NE: usize> FlatEkf<N, K, NE> {
    /// A filter at `t0` predicting by `propagation`, from an estimate `qe_hat0` of the extended
    /// state (`q_hat0` followed by the extended states absent from `q`) with covariance `P_qe0`
    /// (e.g. `blkdiag(P0, extra variances)`): `eta_hat0 = F_eta(qe_hat0)`,
    /// `P_eta0 = J_eta^-1 P_qe0 J_eta^-T` with `J_eta^-1 = d F_eta / d q_e` at `qe_hat0`.
    pub fn new<M>(
        model: &M,
        propagation: FlatPropagation,
        qe_hat0: &SVector<f64, NE>,
        p_qe0: &SMatrix<f64, NE, NE>,
    ) -> Result<Self, EstimateError>
    where
        M: FlatSystem<N, K, NE>,
    {
        let eta_hat = model.extended_to_eta(qe_hat0);
        let j_inv = model.eta_jacobian_inverse(qe_hat0);
        let p = j_inv * p_qe0 * j_inv.transpose();
        let mut filter = Self {
            propagation,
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

    /// How this filter predicts.
    pub fn propagation(&self) -> FlatPropagation {
        self.propagation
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

    /// `J_eta = d q_e / d eta` at `eta_hat`.
    pub fn eta_jacobian(&self) -> &SMatrix<f64, NE, NE> {
        &self.j_eta
    }

    /// The covariance of the extended state by the letter's eq. (11), `J_eta P_eta J_eta^T`.
    pub fn extended_covariance(&self) -> SMatrix<f64, NE, NE> {
        let p = self.j_eta * self.p_eta * self.j_eta.transpose();
        (p + p.transpose()) * 0.5
    }

    /// Prediction over one step (see [`FlatPropagation`] for what each filter reads of `step`).
    /// No process noise.
    pub fn predict<M>(&mut self, model: &M, step: &FlatStep<'_, K, NE>) -> Result<(), EstimateError>
    where
        M: FlatSystem<N, K, NE>,
    {
        let phi = brunovsky_exp::<NE>(K, step.dt);
        let transition = match self.propagation {
            FlatPropagation::Planned => {
                let [start, end] = &step.planned_eta;
                self.eta_hat = end + phi * (self.eta_hat - start) + step.tracking_offset;
                phi
            }
            FlatPropagation::Applied => {
                self.eta_hat = self.applied_mean(model, step)?;
                phi
            }
            FlatPropagation::Linearized => {
                let mean = self.applied_mean(model, step)?;
                let lift = |u: &SVector<f64, K>| u.map(DualSVec64::<NE>::from_re);
                let [u0, u_mid, u1] = step.extended_inputs.map(lift);
                let (_, f) = jacobian(|eta| rk4_brunovsky(model, &eta, [&u0, &u_mid, &u1], step.dt), &self.eta_hat);
                self.eta_hat = mean;
                f
            }
        };
        let p = transition * self.p_eta * transition.transpose();
        self.p_eta = (p + p.transpose()) * 0.5;
        self.step += 1;
        self.refresh(model)
    }

    /// RK4 of `eta' = A_b eta + B_b V(eta, u_e)` from `eta_hat` with the applied extended inputs,
    /// checking the singularity and finiteness at every stage.
    fn applied_mean<M>(&self, model: &M, step: &FlatStep<'_, K, NE>) -> Result<SVector<f64, NE>, EstimateError>
    where
        M: FlatSystem<N, K, NE>,
    {
        let (kind, at) = (self.propagation.kind(), self.step);
        let rate = |eta: &SVector<f64, NE>, ue: &SVector<f64, K>| {
            let qe = model.eta_to_extended(eta);
            let margin = model.singularity_margin(&qe);
            if margin.is_nan() || margin <= SINGULAR_MARGIN {
                return Err(EstimateError::SingularDecoupling { filter: kind, step: at, margin });
            }
            let rate = brunovsky_rate(model, eta, ue);
            match rate.iter().all(|x| x.is_finite()) {
                true => Ok(rate),
                false => Err(EstimateError::NonFinite { filter: kind, quantity: "flat input v_hat", step: at }),
            }
        };
        let ([u0, u_mid, u1], dt, eta) = (step.extended_inputs, step.dt, self.eta_hat);
        let k1 = rate(&eta, u0)?;
        let k2 = rate(&(eta + k1 * (0.5 * dt)), u_mid)?;
        let k3 = rate(&(eta + k2 * (0.5 * dt)), u_mid)?;
        let k4 = rate(&(eta + k3 * dt), u1)?;
        Ok(eta + (k1 + (k2 + k3) * 2.0 + k4) * (dt / 6.0))
    }

    /// Update with the measurements `z` taken now: `z = h(pose(F_eta^-1(eta)))`,
    /// `H_eta = H_pose J_pose` with `J_pose` the sensed components' rows of `J_eta` at `eta_hat`,
    /// Joseph form with the sensor's per-sample covariance `R`.
    pub fn update<M, S>(&mut self, model: &M, sensor: &S, z: &DVector<f64>) -> Result<(), EstimateError>
    where
        M: FlatSystem<N, K, NE>,
        S: Sensor,
    {
        let (filter, step) = (self.propagation.kind(), self.step);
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
        let filter = self.propagation.kind();
        let non_finite = |quantity| EstimateError::NonFinite { filter, quantity, step: self.step };
        if self.eta_hat.iter().any(|x| !x.is_finite()) {
            return Err(non_finite("estimate eta"));
        }
        if self.p_eta.iter().any(|x| !x.is_finite()) {
            return Err(non_finite("covariance P_eta"));
        }
        let qe = model.eta_to_extended(&self.eta_hat);
        let margin = model.singularity_margin(&qe);
        if margin.is_nan() || margin <= SINGULAR_MARGIN {
            return Err(EstimateError::SingularDecoupling { filter, step: self.step, margin });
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

/// `A_b eta + B_b V(eta, u_e)` with `V = E(q_e) u_e + Gamma(q_e)` at `q_e = F_eta^-1(eta)`.
fn brunovsky_rate<M, T: Real, const N: usize, const K: usize, const NE: usize>(
    model: &M,
    eta: &SVector<T, NE>,
    ue: &SVector<T, K>,
) -> SVector<T, NE>
where
    M: FlatSystem<N, K, NE>,
{
    let qe = model.eta_to_extended(eta);
    let (e, gamma) = model.decoupling(&qe);
    let mut rate = SVector::<T, NE>::from_element(T::cst(0.0));
    for i in 0..K {
        let mut v = gamma[i];
        for j in 0..K {
            v += e[(i, j)] * ue[j];
        }
        rate[NE - K + i] = v;
    }
    for i in 0..NE - K {
        rate[i] = eta[i + K];
    }
    rate
}

/// One RK4 step of `eta' = A_b eta + B_b V(eta, u_e)` (inputs at the start, middle and end).
fn rk4_brunovsky<M, T: Real, const N: usize, const K: usize, const NE: usize>(
    model: &M,
    eta: &SVector<T, NE>,
    [u0, u_mid, u1]: [&SVector<T, K>; 3],
    dt: f64,
) -> SVector<T, NE>
where
    M: FlatSystem<N, K, NE>,
{
    let (half, whole, sixth) = (T::cst(0.5 * dt), T::cst(dt), T::cst(dt / 6.0));
    let k1 = brunovsky_rate(model, eta, u0);
    let k2 = brunovsky_rate(model, &(eta + k1.map(|x| x * half)), u_mid);
    let k3 = brunovsky_rate(model, &(eta + k2.map(|x| x * half)), u_mid);
    let k4 = brunovsky_rate(model, &(eta + k3.map(|x| x * whole)), u1);
    let two = T::cst(2.0);
    eta + SVector::<T, NE>::from_fn(|i, _| (k1[i] + (k2[i] + k3[i]) * two + k4[i]) * sixth)
}

impl<const N: usize, const K: usize, const NE: usize> Estimator<N> for FlatEkf<N, K, NE> {
    fn kind(&self) -> EstimatorKind {
        self.propagation.kind()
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
#[path = "flat_ekf_tests.rs"]
mod tests;
