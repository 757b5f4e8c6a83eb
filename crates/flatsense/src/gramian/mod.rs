//! Constructibility Gramians `G_c(-inf, t_f)` of the original state (letter eq. 3, 6, 21).
//!
//! - [`sensitivity`]: method `as`, the information ODE of the original system integrated by RK4
//!   (exact up to the integrator; \[11\]'s method);
//! - [`brunovsky`]: methods `as-fl` (letter eq. 21 literally), `as-fl-brunovsky` and
//!   `as-fl-corrected` (docs/design.md section 5);
//! - [`mod@reference`]: the exact Gramians of the extended state that validate the coordinate change.

pub mod brunovsky;
mod integrate;
pub(crate) mod measurement;
pub mod reference;
pub mod sensitivity;

pub use brunovsky::as_fl_gramian;
pub(crate) use integrate::information_adjoint;
pub use integrate::{CoefficientSensitivities, OdeGrid, dense_pattern, integrate_information};
pub use sensitivity::{as_gramian, dynamics_pattern};

use crate::sensor::{BuiltinSensor, Sensor};
use nalgebra::{DMatrix, SMatrix};
use std::fmt;
use std::str::FromStr;
use thiserror::Error;

/// How the Gramian is computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Method {
    /// `as`: information ODE of the original system (exact).
    As,
    /// `as-fl`: letter eq. (21) with `Phi_eta = exp(A_b delta) + Y Z`.
    AsFl,
    /// `as-fl-brunovsky`: eq. (21) with `Y Z = 0` (exact when the flat input is exogenous).
    AsFlBrunovsky,
    /// `as-fl-corrected`: eq. (21) with `Phi_eta = exp(A_b delta) - Y E Z`.
    AsFlCorrected,
}

impl Method {
    /// All methods, in report order.
    pub const ALL: [Method; 4] = [Method::As, Method::AsFl, Method::AsFlBrunovsky, Method::AsFlCorrected];

    /// The method's name on the command line and in JSON.
    pub const fn name(self) -> &'static str {
        match self {
            Method::As => "as",
            Method::AsFl => "as-fl",
            Method::AsFlBrunovsky => "as-fl-brunovsky",
            Method::AsFlCorrected => "as-fl-corrected",
        }
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// An unknown method name.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("unknown method `{0}` (expected one of {valid})", valid = Method::ALL.map(Method::name).join(", "))]
pub struct UnknownMethod(pub String);

impl FromStr for Method {
    type Err = UnknownMethod;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Method::ALL.into_iter().find(|m| m.name() == s).ok_or_else(|| UnknownMethod(s.to_string()))
    }
}

/// Why a Gramian could not be computed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum GramianError {
    /// The path passes through a marker, where the range Jacobian is undefined.
    #[error("the path passes within 1e-9 m of a marker at sample {sample} (t = {time:.3} s)")]
    ThroughMarker {
        /// half-step sample index
        sample: usize,
        /// time, s
        time: f64,
    },
    /// A non-finite number appeared.
    #[error("non-finite value in the {method} Gramian")]
    NonFinite {
        /// the method
        method: Method,
    },
    /// A partial trajectory lacks the states of a sample the Gramian needs.
    #[error("the partial trajectory holds no state at sample {sample}")]
    Unsampled {
        /// half-step sample index
        sample: usize,
    },
}

/// What every Gramian needs besides the trajectory: the sensor and the priors.
#[derive(Debug, Clone, PartialEq)]
pub struct Information<const N: usize, const NE: usize, S = BuiltinSensor> {
    /// the sensor with its weight `W = (R dT)^-1`
    pub sensor: S,
    /// `P0^-1`, prior information of the state `q`
    pub prior: SMatrix<f64, N, N>,
    /// `blkdiag(P0, extra)^-1`, prior information of the extended state `q_e`
    pub extended_prior: SMatrix<f64, NE, NE>,
}

impl<const N: usize, const NE: usize, S: Sensor> Information<N, NE, S> {
    /// Builds the priors from `P0` (n x n, SPD, checked by the scenario) and the variances of the
    /// extended states absent from `q`. Returns `None` if `P0` is not positive definite or a
    /// variance is not positive.
    pub fn new(sensor: S, p0: &DMatrix<f64>, extra_variances: &[f64]) -> Option<Self> {
        if p0.nrows() != N || p0.ncols() != N || extra_variances.len() != NE - N {
            return None;
        }
        if extra_variances.iter().any(|v| !(*v > 0.0 && v.is_finite())) {
            return None;
        }
        let inv = p0.clone().cholesky()?.inverse();
        let prior = SMatrix::<f64, N, N>::from_fn(|i, j| inv[(i, j)]);
        let mut extended_prior = SMatrix::<f64, NE, NE>::zeros();
        extended_prior.fixed_view_mut::<N, N>(0, 0).copy_from(&prior);
        for (i, v) in extra_variances.iter().enumerate() {
            extended_prior[(N + i, N + i)] = 1.0 / v;
        }
        Some(Self { sensor, prior, extended_prior })
    }
}
