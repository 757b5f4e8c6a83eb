//! Execution of a plan on the true system and state estimation (docs/design.md section 7, the
//! letter's Sec. IV).
//!
//! - [`run`]: the open-loop truth, the noisy measurements, a filter run and its final metrics;
//! - [`ekf`]: the `ekf` on the original model;
//! - [`ukf`]: the `ukf`, an unscented Kalman filter on the original model;
//! - [`flat_ekf`]: the flat filters on the Brunovsky state (the letter's `flat_ekf`,
//!   `flat_ekf_linearized`, `flat_ekf_applied`), the covariance of `q` by letter eq. (11);
//! - `kalman`: the range innovation and the Joseph update the filters share;
//! - [`filter`]: any estimator behind one predict/update interface, and the applied inputs;
//! - [`tracking`]: the closed loop, a flat tracking law on the running estimate;
//! - [`TruthProtocol`], [`ControlProtocol`]: where the truth and the estimate start, and how the
//!   truth receives its inputs.
//!
//! This module holds what every filter shares: the [`Estimator`] trait, the filter names, the
//! error type and the wrapped state error.

pub mod ekf;
pub mod filter;
pub mod flat_ekf;
mod kalman;
mod protocol;
pub mod run;
#[cfg(test)]
pub(crate) mod test_paths;
pub mod tracking;
pub mod ukf;

pub use ekf::{Ekf, step_jacobian};
pub use filter::{AppliedStep, Filter};
pub use flat_ekf::{FlatEkf, FlatPropagation, FlatStep};
pub use protocol::{ControlProtocol, TruthProtocol, UnknownControl, UnknownProtocol};
pub use run::{
    FilterRun, FilterSetup, execute, execute_from, final_metrics, measure, measurements, run_estimator, run_filter,
};
pub use tracking::{Control, TrackingError, TrackingLaw, TrackingRun, run_tracking};
pub use ukf::Ukf;

use crate::linalg::{spd_inverse, wrap_angle};
use crate::model::FlatSystem;
use nalgebra::{SMatrix, SVector};
use std::fmt;
use std::str::FromStr;
use thiserror::Error;

/// Which estimator runs over the executed plan.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EstimatorKind {
    /// `ekf`: EKF on the original nonlinear model ([`Ekf`]).
    Ekf,
    /// `flat_ekf`: the letter's flat EKF, the Brunovsky model driven by the planned flat input
    /// ([`FlatPropagation::Planned`]).
    FlatEkf,
    /// `flat_ekf_linearized`: the flat EKF with the covariance by the Jacobian of the Brunovsky
    /// dynamics at the applied input ([`FlatPropagation::Linearized`]).
    FlatEkfLinearized,
    /// `flat_ekf_applied`: the applied input through the estimate, the covariance by
    /// `exp(A_b dT)` ([`FlatPropagation::Applied`]).
    FlatEkfApplied,
    /// `ukf`: unscented Kalman filter on the original nonlinear model ([`Ukf`]).
    Ukf,
}

impl EstimatorKind {
    /// Every estimator, in report order.
    pub const ALL: [EstimatorKind; 5] = [
        EstimatorKind::Ekf,
        EstimatorKind::FlatEkf,
        EstimatorKind::FlatEkfLinearized,
        EstimatorKind::FlatEkfApplied,
        EstimatorKind::Ukf,
    ];

    /// The estimators an experiment runs unless told otherwise: the letter's two.
    pub const DEFAULT: [EstimatorKind; 2] = [EstimatorKind::Ekf, EstimatorKind::FlatEkf];

    /// The estimator's name in scenarios, on the command line and in JSON.
    pub const fn name(self) -> &'static str {
        match self {
            EstimatorKind::Ekf => "ekf",
            EstimatorKind::FlatEkf => "flat_ekf",
            EstimatorKind::FlatEkfLinearized => "flat_ekf_linearized",
            EstimatorKind::FlatEkfApplied => "flat_ekf_applied",
            EstimatorKind::Ukf => "ukf",
        }
    }

    /// The names of [`Self::ALL`].
    pub const NAMES: [&'static str; 5] =
        [Self::ALL[0].name(), Self::ALL[1].name(), Self::ALL[2].name(), Self::ALL[3].name(), Self::ALL[4].name()];

    /// How a flat filter predicts; `None` for the filters on `q`.
    pub fn flat_propagation(self) -> Option<FlatPropagation> {
        match self {
            EstimatorKind::Ekf | EstimatorKind::Ukf => None,
            EstimatorKind::FlatEkf => Some(FlatPropagation::Planned),
            EstimatorKind::FlatEkfLinearized => Some(FlatPropagation::Linearized),
            EstimatorKind::FlatEkfApplied => Some(FlatPropagation::Applied),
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
#[error("unknown estimator `{0}` (expected one of ekf, flat_ekf, flat_ekf_linearized, flat_ekf_applied, ukf)")]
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
    /// A flat filter's estimate reached the flatness singularity, where `E(q_e)` is singular.
    #[error("{filter}: the decoupling matrix E is singular at step {step} (singularity margin {margin:.3e})")]
    SingularDecoupling {
        /// the estimator
        filter: EstimatorKind,
        /// predictions done
        step: usize,
        /// the model's singularity margin at the estimate
        margin: f64,
    },
    /// The tracking law's estimate reached the flatness singularity, where it has no input.
    #[error(
        "{filter}: the tracking law's estimate is on the flatness singularity at step {step} (margin {margin:.3e})"
    )]
    SingularControl {
        /// the estimator driving the law
        filter: EstimatorKind,
        /// predictions done
        step: usize,
        /// the model's singularity margin at the controller's estimate
        margin: f64,
    },
    /// A tracking law that does not fit the robot.
    #[error("tracking law: {0}")]
    Tracking(#[from] TrackingError),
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
            EstimatorKind::FlatEkfLinearized => "the flat_ekf_linearized covariance of q (letter eq. 11)",
            EstimatorKind::FlatEkfApplied => "the flat_ekf_applied covariance of q (letter eq. 11)",
            EstimatorKind::Ukf => "the ukf covariance",
        };
        spd_inverse(&self.covariance()).ok_or(EstimateError::NotPositiveDefinite { name, step: self.step() })
    }
}

/// `NonFinite` when the estimate `q_hat` or its covariance holds a NaN or an infinity (the
/// check of the filters on `q` after every step).
pub(crate) fn check_finite<const N: usize>(
    filter: EstimatorKind,
    step: usize,
    q_hat: &SVector<f64, N>,
    covariance: &SMatrix<f64, N, N>,
) -> Result<(), EstimateError> {
    let non_finite = |quantity| EstimateError::NonFinite { filter, quantity, step };
    if q_hat.iter().any(|x| !x.is_finite()) {
        return Err(non_finite("estimate"));
    }
    if covariance.iter().any(|x| !x.is_finite()) {
        return Err(non_finite("covariance"));
    }
    Ok(())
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{PlanarQuadrotor, Unicycle};
    use approx::assert_relative_eq;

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
    fn estimator_names_round_trip() {
        for kind in EstimatorKind::ALL {
            assert_eq!(kind.name().parse::<EstimatorKind>(), Ok(kind));
            assert_eq!(kind.to_string(), kind.name());
        }
        assert_eq!("EKF".parse::<EstimatorKind>(), Err(UnknownEstimator("EKF".into())));
    }
}
