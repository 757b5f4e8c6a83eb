//! Method `as` ([11]): `G(t0) = P0^-1`, `G' = -A^T G - G A + H^T W H` along the planned trajectory
//! by RK4 with step `dT` (stages at the half-step samples); `G(t_f) = G_c(-inf, t_f)`.

use super::{GramianError, Information, Method, integrate_information};
use crate::Real;
use crate::model::FlatSystem;
use crate::trajectory::Trajectory;
use nalgebra::{SMatrix, SVector};

/// The entries of `A = df/dq` that are not structurally zero: those non-zero at a generic point
/// (irrational coordinates), so the information ODE skips the rest.
pub fn dynamics_pattern<M: FlatSystem<N, K, NE>, const N: usize, const K: usize, const NE: usize>(
    model: &M,
) -> Vec<(usize, usize)> {
    let q = SVector::<f64, N>::from_fn(|i, _| 0.6113 + 0.2791 * i as f64);
    let u = SVector::<f64, K>::from_fn(|i, _| 4.6692 + 0.5281 * i as f64);
    let a = model.dynamics_jacobian(&q, &u);
    let mut out = Vec::new();
    for k in 0..N {
        for i in 0..N {
            if a[(k, i)] != 0.0 || !a[(k, i)].is_finite() {
                out.push((k, i));
            }
        }
    }
    out
}

/// `H^T W H` of the state `q` (only the position block is non-zero for range sensors).
pub(crate) fn state_measurement_information<T: Real, const N: usize, const NE: usize>(
    info: &Information<N, NE>,
    q: &SVector<T, N>,
    sample: usize,
    time: f64,
) -> Result<SMatrix<T, N, N>, GramianError> {
    let p = SVector::<T, 2>::new(q[0], q[1]);
    let block = info.sensor.position_information(&p).ok_or(GramianError::ThroughMarker { sample, time })?;
    let mut out = SMatrix::<T, N, N>::zeros();
    out.fixed_view_mut::<2, 2>(0, 0).copy_from(&block);
    Ok(out)
}

/// The exact Gramian `G_c(-inf, t_f)` of `q` (method `as`).
pub fn as_gramian<M, T, const N: usize, const K: usize, const NE: usize>(
    model: &M,
    info: &Information<N, NE>,
    pattern: &[(usize, usize)],
    traj: &Trajectory<T, N, K, NE>,
) -> Result<SMatrix<T, N, N>, GramianError>
where
    M: FlatSystem<N, K, NE>,
    T: Real,
{
    let mut failure = None;
    let h = traj.horizon.step;
    let jumps: Vec<usize> = traj.left_limits.iter().map(|l| l.0).collect();
    let g = integrate_information(info.prior.map(T::cst), traj.horizon.steps, h, pattern, &jumps, |j, left| {
        let q = &traj.state[j];
        let u = if left { traj.input_left(j) } else { &traj.input[j] };
        let a = model.dynamics_jacobian(q, u);
        let w = match state_measurement_information(info, q, j, traj.horizon.time(j)) {
            Ok(w) => w,
            Err(e) => {
                failure.get_or_insert(e);
                SMatrix::zeros()
            }
        };
        (a, w)
    });
    if let Some(e) = failure {
        return Err(e);
    }
    if g.iter().any(|x| !x.value().is_finite()) {
        return Err(GramianError::NonFinite { method: Method::As });
    }
    Ok(g)
}
