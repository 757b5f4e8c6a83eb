//! `H^T W H` of a sensor in pose coordinates, and its gradient over the pose: what every Gramian
//! adds per sample. `D = 2` for a sensor that reads the position only (the heading's row and
//! column vanish and are never formed), `D = 3` for one that reads the heading too.

use super::Sensor;
use crate::Real;
use crate::real::{Grad, derivative_of, unit};
use nalgebra::{SMatrix, SVector};

/// The sensor's pose `(x, y, heading)` from the first `D` of its components (heading 0 when
/// `D = 2`).
fn full_pose<T: Real, const D: usize>(pose: &SVector<T, D>) -> SVector<T, 3> {
    SVector::<T, 3>::from_fn(|i, _| if i < D { pose[i] } else { T::cst(0.0) })
}

/// `H^T W H` (D x D) at `pose`, `H = dh/dpose` and `W = (R dT)^-1`, by the sensor's
/// [`Sensor::information`]. `None` where the sensor is undefined.
pub fn pose_information<S: Sensor, T: Real, const D: usize>(
    sensor: &S,
    pose: &SVector<T, D>,
) -> Option<SMatrix<T, D, D>> {
    sensor.information(pose)
}

/// `H^T W H` (D x D) at `pose` from the sensor's gradients: `sum_c w_c w_c^T` with
/// `w_c = sum_a L_ac grad h_a` over the non-zero entries of the columns of `L` (`L L^T = W`; a
/// diagonal `W` has one entry per column). `None` where the sensor is undefined. The default of
/// [`Sensor::information`].
pub fn information_from_gradients<S: Sensor, T: Real, const D: usize>(
    sensor: &S,
    pose: &SVector<T, D>,
) -> Option<SMatrix<T, D, D>> {
    let full = full_pose(pose);
    if !sensor.defined_at(&full.map(|x| x.value())) {
        return None;
    }
    let noise = sensor.noise();
    let mut out = SMatrix::<T, D, D>::zeros();
    for c in 0..noise.len() {
        let mut w = SVector::<T, D>::zeros();
        for &(a, l) in noise.weight_column(c) {
            let g = sensor.gradient(a, &full);
            for d in 0..D {
                w[d] += g[d] * l;
            }
        }
        out += w * w.transpose();
    }
    Some(out)
}

/// The gradient over the pose of `<M, H^T W H>(pose) = sum_ab M_ab (H^T W H)_ab`, by one pass of
/// `D`-wide dual numbers; `None` where the sensor is undefined. (Reverse-mode gradients of the
/// Gramians contract their sensitivity with it.)
pub(crate) fn pose_information_gradient<S: Sensor, const D: usize>(
    sensor: &S,
    pose: &SVector<f64, D>,
    m: &SMatrix<f64, D, D>,
) -> Option<SVector<f64, D>> {
    let dual = SVector::<Grad<D>, D>::from_fn(|d, _| unit(pose[d], d));
    let w = pose_information(sensor, &dual)?.map(|x| derivative_of(&x));
    let mut out = SVector::<f64, D>::zeros();
    for (d, o) in out.iter_mut().enumerate() {
        *o = (0..D).flat_map(|a| (0..D).map(move |b| (a, b))).map(|(a, b)| m[(a, b)] * w[(a, b)][d]).sum();
    }
    Some(out)
}
