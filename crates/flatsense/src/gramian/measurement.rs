//! The measurement term of every Gramian, `H^T W H`, for any sensor on any model: the sensor's
//! information in pose coordinates ([`crate::sensor::Sensor`]) placed at the state components
//! the model declares as its position and heading, or chained through the flatness map to the
//! Brunovsky state. A sensor that reads the position only works in `2 x 2` pose blocks (the
//! heading never formed), one that reads the heading in `3 x 3`.

use super::{GramianError, Information};
use crate::Real;
use crate::linalg::congruence;
use crate::model::FlatSystem;
use crate::real::jacobian;
use crate::sensor::{Sensed, Sensor, pose_information, pose_information_gradient};
use crate::trajectory::Trajectory;
use nalgebra::{SMatrix, SVector};

/// `H^T W H` of the state `q` (N x N; non-zero in the sensed rows and columns only); the error
/// names the sample where the sensor is undefined.
pub(crate) fn state_information<M, S, T, const N: usize, const K: usize, const NE: usize>(
    model: &M,
    info: &Information<N, NE, S>,
    q: &SVector<T, N>,
    sample: usize,
    time: f64,
) -> Result<SMatrix<T, N, N>, GramianError>
where
    M: FlatSystem<N, K, NE>,
    S: Sensor,
    T: Real,
{
    let undefined = GramianError::ThroughMarker { sample, time };
    match Sensed::of(model, &info.sensor) {
        Sensed::Position(c) => {
            let block = pose_information(&info.sensor, &SVector::<T, 2>::from_fn(|i, _| q[c[i]])).ok_or(undefined)?;
            Ok(embed(&block, &c))
        }
        Sensed::Pose(c) => {
            let block = pose_information(&info.sensor, &SVector::<T, 3>::from_fn(|i, _| q[c[i]])).ok_or(undefined)?;
            Ok(embed(&block, &c))
        }
    }
}

/// The `D x D` block at rows and columns `c` of an `N x N` zero matrix.
fn embed<T: Real, const D: usize, const N: usize>(block: &SMatrix<T, D, D>, c: &[usize; D]) -> SMatrix<T, N, N> {
    let mut out = SMatrix::<T, N, N>::zeros();
    for a in 0..D {
        for b in 0..D {
            out[(c[a], c[b])] = block[(a, b)];
        }
    }
    out
}

/// The gradient over `q` of `<Q_bar, H^T W H>(q)` (non-zero in the sensed components only);
/// `None` where the sensor is undefined.
pub(crate) fn state_information_gradient<M, S, const N: usize, const K: usize, const NE: usize>(
    model: &M,
    info: &Information<N, NE, S>,
    q: &SVector<f64, N>,
    q_bar: &SMatrix<f64, N, N>,
) -> Option<SVector<f64, N>>
where
    M: FlatSystem<N, K, NE>,
    S: Sensor,
{
    fn spread<const D: usize, const N: usize>(g: &SVector<f64, D>, c: &[usize; D]) -> SVector<f64, N> {
        let mut out = SVector::<f64, N>::zeros();
        for (d, &i) in c.iter().enumerate() {
            out[i] += g[d];
        }
        out
    }
    match Sensed::of(model, &info.sensor) {
        Sensed::Position(c) => {
            let m = SMatrix::<f64, 2, 2>::from_fn(|a, b| q_bar[(c[a], c[b])]);
            let g = pose_information_gradient(&info.sensor, &SVector::<f64, 2>::from_fn(|i, _| q[c[i]]), &m)?;
            Some(spread(&g, &c))
        }
        Sensed::Pose(c) => {
            let m = SMatrix::<f64, 3, 3>::from_fn(|a, b| q_bar[(c[a], c[b])]);
            let g = pose_information_gradient(&info.sensor, &SVector::<f64, 3>::from_fn(|i, _| q[c[i]]), &m)?;
            Some(spread(&g, &c))
        }
    }
}

/// `H_p` of the position over `eta` (`2 x NE`): how the Brunovsky state moves the sensed
/// position.
pub(crate) fn position_jacobian<M, T, const N: usize, const K: usize, const NE: usize>(
    model: &M,
    eta: &SVector<T, NE>,
) -> SMatrix<T, 2, NE>
where
    M: FlatSystem<N, K, NE>,
    T: Real,
{
    jacobian(|e| model.position_of_eta(e), eta)
}

/// `L^T W L` at half-step sample `j`, `L = H_eta exp(A_b s)` with `H_eta` the sensed pose's
/// Jacobian over `eta` (`s = 0`: `H_eta^T W H_eta`, the measurement term in Brunovsky
/// coordinates).
pub(crate) fn eta_information<M, S, T, const N: usize, const K: usize, const NE: usize>(
    model: &M,
    info: &Information<N, NE, S>,
    traj: &Trajectory<T, N, K, NE>,
    j: usize,
    s: f64,
) -> Result<SMatrix<T, NE, NE>, GramianError>
where
    M: FlatSystem<N, K, NE>,
    S: Sensor,
    T: Real,
{
    let undefined = GramianError::ThroughMarker { sample: j, time: traj.horizon.time(j) };
    let q = &traj.state[j];
    let eta = traj.eta(j);
    match Sensed::of(model, &info.sensor) {
        Sensed::Position(c) => {
            let w = pose_information(&info.sensor, &SVector::<T, 2>::from_fn(|i, _| q[c[i]])).ok_or(undefined)?;
            Ok(congruence(&measurement_factor::<T, 2, K, NE>(&position_jacobian(model, &eta), s), &w))
        }
        Sensed::Pose(c) => {
            let w = pose_information(&info.sensor, &SVector::<T, 3>::from_fn(|i, _| q[c[i]])).ok_or(undefined)?;
            let jp = jacobian(|e| model.pose_of_eta(e), &eta);
            Ok(congruence(&measurement_factor::<T, 3, K, NE>(&jp, s), &w))
        }
    }
}

/// `L = H_eta exp(A_b s)` for the pose Jacobian `jp = H_eta` (`D x NE`): `exp(A_b s)` is block
/// upper-triangular with blocks `s^(b-a) / (b-a)! I_K`, so column block `b` of `L` is
/// `sum_(a <= b) s^(b-a) / (b-a)! jp_a` (no `NE x NE` product).
pub(crate) fn measurement_factor<T: Real, const D: usize, const K: usize, const NE: usize>(
    jp: &SMatrix<T, D, NE>,
    s: f64,
) -> SMatrix<T, D, NE> {
    let r = NE / K;
    let coefficients = super::brunovsky::powers::<NE>(s, K);
    let mut out = SMatrix::<T, D, NE>::zeros();
    for b in 0..r {
        for a in 0..=b {
            let c = coefficients[b - a];
            for d in 0..K {
                for row in 0..D {
                    out[(row, b * K + d)] += jp[(row, a * K + d)] * c;
                }
            }
        }
    }
    out
}
