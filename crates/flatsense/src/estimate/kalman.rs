//! The measurement update every filter shares: the sensor's innovations at the estimated pose,
//! and the whitened, sequential Joseph-form Kalman update (the batch update in exact arithmetic,
//! with fixed-size arithmetic only).

use super::{EstimateError, EstimatorKind};
use crate::linalg::wrap_angle;
use crate::sensor::{Noise, Sensor};
use nalgebra::{DVector, SMatrix, SVector};

/// Work memory of an update (the measurement gradients and the innovations), reused from update
/// to update so that an update allocates nothing; not part of a filter's state (any two compare
/// equal).
#[derive(Debug, Clone, Default)]
pub(crate) struct UpdateScratch {
    /// gradients of the measurements over the pose `(x, y, heading)` (rows of `H_pose`)
    pub(crate) rows: Vec<SVector<f64, 3>>,
    /// innovations `z - h(pose)`, angles wrapped
    pub(crate) innovation: Vec<f64>,
}

impl PartialEq for UpdateScratch {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

/// The measurement gradients and innovations `z - h(pose)` (angle measurements wrapped to
/// `(-pi, pi]`) at the estimated `pose`, written to `scratch`; errors on a wrong number of
/// measurements or a pose where the sensor is undefined.
pub(crate) fn innovation<S: Sensor>(
    sensor: &S,
    z: &DVector<f64>,
    pose: &SVector<f64, 3>,
    filter: EstimatorKind,
    step: usize,
    scratch: &mut UpdateScratch,
) -> Result<(), EstimateError> {
    if z.len() != sensor.len() {
        return Err(EstimateError::Dimension {
            what: "measurements per sample",
            expected: sensor.len(),
            found: z.len(),
        });
    }
    if !sensor.defined_at(pose) {
        return Err(EstimateError::ThroughMarker { filter, step });
    }
    scratch.rows.clear();
    scratch.rows.extend((0..sensor.len()).map(|i| sensor.gradient(i, pose)));
    scratch.innovation.clear();
    scratch.innovation.extend((0..sensor.len()).map(|i| {
        let nu = z[i] - sensor.measurement(i, pose);
        if sensor.is_angle(i) { wrap_angle(nu) } else { nu }
    }));
    Ok(())
}

/// Kalman update of `(x, P)` with the measurement Jacobian `H = H_pose M`: the measurement
/// gradients over the pose (rows of `H_pose`, of which the first `S` components are read: `2` for
/// a sensor of the position, `3` with the heading) and the map `M` (S x D) from the state to the
/// sensed pose's differential (a selection of rows of the identity for `q`, those rows of `J_eta`
/// for `eta`); innovation `z - h(x)` and measurement covariance `R = (C^T C)^-1` given by its
/// whitening `C` ([`Noise::whitening_row`]). The whitened measurements `C z` have unit
/// covariance, so they are taken one at a time, each by the Joseph form
/// `P = (I - k h) P (I - k h)^T + k k^T`, `k = P h^T / (h P h^T + 1)`, against the same
/// linearisation (the innovation of row `i` is corrected by `h_i` times the update so far): in
/// exact arithmetic this is the batch update `K = P H^T S^-1`, `S = H P H^T + R`, with fixed-size
/// arithmetic only. `None` if an innovation variance is not positive and finite.
pub(crate) fn joseph_update<const D: usize, const S: usize>(
    x: &mut SVector<f64, D>,
    p: &mut SMatrix<f64, D, D>,
    rows: &[SVector<f64, 3>],
    pose_map: &SMatrix<f64, S, D>,
    innovation: &[f64],
    noise: &Noise,
) -> Option<()> {
    let prior = *x;
    for i in 0..rows.len() {
        // row i of C H_pose and of C (z - h(x)); C is upper triangular
        let mut row_pose = SVector::<f64, S>::zeros();
        let mut nu = 0.0;
        for &(j, c) in noise.whitening_row(i) {
            row_pose += rows[j].fixed_rows::<S>(0) * c;
            nu += c * innovation[j];
        }
        let row = pose_map.transpose() * row_pose;
        nu -= row.dot(&(*x - prior));
        let ph = *p * row;
        let s = row.dot(&ph) + 1.0;
        if !(s.is_finite() && s > 0.0) {
            return None;
        }
        let gain = ph / s;
        *x += gain * nu;
        let a = SMatrix::<f64, D, D>::identity() - gain * row.transpose();
        let updated = a * *p * a.transpose() + gain * gain.transpose();
        *p = (updated + updated.transpose()) * 0.5;
    }
    Some(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sensor::{NoiseCovariance, RangeSensor};
    use approx::assert_relative_eq;
    use nalgebra::DMatrix;

    #[test]
    fn sequential_whitened_updates_equal_the_batch_kalman_update() {
        // three markers with correlated noise: the whitening C is a full upper triangle
        let markers = vec![[0.0, 0.0], [0.0, 5.0], [4.0, 1.0]];
        let r = DMatrix::from_row_slice(3, 3, &[0.1, 0.03, -0.02, 0.03, 0.2, 0.05, -0.02, 0.05, 0.15]);
        let sensor = RangeSensor::new(markers, NoiseCovariance::Full(r.clone()), 0.1).expect("R is SPD");
        let noise = sensor.noise();
        let c = DMatrix::from_fn(3, 3, |i, j| {
            noise.whitening_row(i).iter().find(|(k, _)| *k == j).map_or(0.0, |(_, x)| *x)
        });
        assert_relative_eq!(&c * &r * c.transpose(), DMatrix::identity(3, 3), epsilon = 1e-12);
        let p0 =
            SMatrix::<f64, 4, 4>::from_fn(|i, j| if i == j { 0.3 + 0.1 * i as f64 } else { 0.02 * (i + j) as f64 });
        let x0 = SVector::from([1.0, 2.0, 0.3, -0.5]);
        let rows: Vec<SVector<f64, 3>> =
            vec![SVector::from([0.6, -0.8, 0.0]), SVector::from([0.1, 0.9, 0.0]), SVector::from([-1.0, 0.2, 0.0])];
        let map = SMatrix::<f64, 2, 4>::from_row_slice(&[1.0, 0.2, -0.3, 0.5, 0.1, 0.9, 0.4, -0.6]);
        let innovation = [0.4, -0.2, 0.1];
        let (mut x, mut p) = (x0, p0);
        joseph_update(&mut x, &mut p, &rows, &map, &innovation, noise).expect("positive innovation variances");
        let hp = DMatrix::from_fn(3, 2, |i, j| rows[i][j]);
        let h = hp * DMatrix::from_fn(2, 4, |i, j| map[(i, j)]);
        let pd = DMatrix::from_fn(4, 4, |i, j| p0[(i, j)]);
        let s = &h * &pd * h.transpose() + &r;
        let gain = &pd * h.transpose() * s.try_inverse().expect("S is regular");
        let expected_x = DVector::from_column_slice(x0.as_slice()) + &gain * DVector::from_column_slice(&innovation);
        let expected_p = (DMatrix::identity(4, 4) - &gain * &h) * &pd;
        for i in 0..4 {
            assert_relative_eq!(x[i], expected_x[i], epsilon = 1e-12);
            for j in 0..4 {
                assert_relative_eq!(p[(i, j)], expected_p[(i, j)], epsilon = 1e-12);
            }
        }
    }
}
