//! [`Filter`]: any of the estimators behind one predict/update interface, and [`AppliedStep`],
//! the inputs the true robot received over one step (the plan's, or a tracking law's), which is
//! what every filter predicts with.

use super::ekf::Ekf;
use super::flat_ekf::{FlatEkf, FlatStep};
use super::run::FilterSetup;
use super::ukf::Ukf;
use super::{EstimateError, Estimator, EstimatorKind};
use crate::model::FlatSystem;
use crate::sensor::Sensor;
use crate::trajectory::Trajectory;
use nalgebra::{DVector, SMatrix, SVector};

/// The inputs applied over step `i` (from `t_i` to `t_i + dT`), at its start, middle and end
/// (left limit), and what a flat filter driven by a known flat input adds to its mean.
#[derive(Debug, Clone, PartialEq)]
pub struct AppliedStep<const K: usize, const NE: usize> {
    /// the physical inputs `u` (the filters on `q` and the truth read them)
    pub inputs: [SVector<f64, K>; 3],
    /// the extended inputs `u_e` (the flat filters read them)
    pub extended_inputs: [SVector<f64, K>; 3],
    /// `flat_ekf`'s mean correction for the known part of the flat input that is not the plan's
    /// (zero open-loop; see [`FlatStep::tracking_offset`])
    pub tracking_offset: SVector<f64, NE>,
}

impl<const K: usize, const NE: usize> AppliedStep<K, NE> {
    /// The plan's own inputs over step `i`, open-loop.
    pub fn planned<const N: usize>(traj: &Trajectory<f64, N, K, NE>, i: usize) -> Self {
        let (u, ue) = (&traj.input, &traj.extended_input);
        Self {
            inputs: [u[2 * i], u[2 * i + 1], *traj.input_left(2 * i + 2)],
            extended_inputs: [ue[2 * i], ue[2 * i + 1], *traj.extended_input_left(2 * i + 2)],
            tracking_offset: SVector::zeros(),
        }
    }
}

/// One estimator, whichever it is.
#[derive(Debug, Clone, PartialEq)]
pub enum Filter<const N: usize, const K: usize, const NE: usize> {
    /// `ekf`
    Ekf(Ekf<N>),
    /// `ukf`
    Ukf(Ukf<N>),
    /// `flat_ekf`, `flat_ekf_linearized` or `flat_ekf_applied`
    Flat(FlatEkf<N, K, NE>),
}

impl<const N: usize, const K: usize, const NE: usize> Filter<N, K, NE> {
    /// The estimator `kind` at `t0` from `q_hat0` with covariance `setup.covariance`; a flat
    /// filter completes `q_hat0` by the plan's extended states at `t0` and starts with
    /// `setup.extended_covariance`.
    pub fn start<M, S>(
        kind: EstimatorKind,
        setup: &FilterSetup<'_, M, N, NE, S>,
        traj: &Trajectory<f64, N, K, NE>,
        q_hat0: &SVector<f64, N>,
    ) -> Result<Self, EstimateError>
    where
        M: FlatSystem<N, K, NE>,
    {
        if let Some(propagation) = kind.flat_propagation() {
            let Some(mut qe0) = traj.extended_state.first().copied() else {
                return Err(EstimateError::Dimension { what: "trajectory samples", expected: 1, found: 0 });
            };
            qe0.fixed_rows_mut::<N>(0).copy_from(q_hat0);
            return Ok(Self::Flat(FlatEkf::new(setup.model, propagation, &qe0, &setup.extended_covariance)?));
        }
        Ok(match kind {
            EstimatorKind::Ukf => Self::Ukf(Ukf::new(*q_hat0, setup.covariance)),
            _ => Self::Ekf(Ekf::new(*q_hat0, setup.covariance)),
        })
    }

    /// Prediction over step `i` of `traj` with the inputs `applied`.
    pub fn predict<M>(
        &mut self,
        model: &M,
        traj: &Trajectory<f64, N, K, NE>,
        i: usize,
        applied: &AppliedStep<K, NE>,
    ) -> Result<(), EstimateError>
    where
        M: FlatSystem<N, K, NE>,
    {
        let dt = traj.horizon.step;
        let [u0, u_mid, u1] = &applied.inputs;
        match self {
            Self::Ekf(f) => f.predict(model, u0, u_mid, u1, dt),
            Self::Ukf(f) => f.predict(model, u0, u_mid, u1, dt),
            Self::Flat(f) => {
                let [ue0, ue_mid, ue1] = &applied.extended_inputs;
                let step = FlatStep {
                    extended_inputs: [ue0, ue_mid, ue1],
                    planned_eta: [traj.eta(2 * i), traj.eta(2 * i + 2)],
                    tracking_offset: applied.tracking_offset,
                    dt,
                };
                f.predict(model, &step)
            }
        }
    }

    /// Update with the measurements `z` taken now.
    pub fn update<M, S>(&mut self, model: &M, sensor: &S, z: &DVector<f64>) -> Result<(), EstimateError>
    where
        M: FlatSystem<N, K, NE>,
        S: Sensor,
    {
        match self {
            Self::Ekf(f) => f.update(model, sensor, z),
            Self::Ukf(f) => f.update(model, sensor, z),
            Self::Flat(f) => f.update(model, sensor, z),
        }
    }

    /// The flat filter inside, if this is one.
    pub fn as_flat(&self) -> Option<&FlatEkf<N, K, NE>> {
        match self {
            Self::Flat(f) => Some(f),
            _ => None,
        }
    }

    fn inner(&self) -> &dyn Estimator<N> {
        match self {
            Self::Ekf(f) => f,
            Self::Ukf(f) => f,
            Self::Flat(f) => f,
        }
    }
}

impl<const N: usize, const K: usize, const NE: usize> Estimator<N> for Filter<N, K, NE> {
    fn kind(&self) -> EstimatorKind {
        self.inner().kind()
    }
    fn step(&self) -> usize {
        self.inner().step()
    }
    fn q_hat(&self) -> SVector<f64, N> {
        self.inner().q_hat()
    }
    fn covariance(&self) -> SMatrix<f64, N, N> {
        self.inner().covariance()
    }
    fn information(&self) -> Result<SMatrix<f64, N, N>, EstimateError> {
        self.inner().information()
    }
}
