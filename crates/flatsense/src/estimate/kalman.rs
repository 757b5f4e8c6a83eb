//! The measurement update both filters share: range innovations at the estimated position, and
//! the whitened, sequential Joseph-form Kalman update (the batch update in exact arithmetic, with
//! fixed-size arithmetic only).

use super::{EstimateError, EstimatorKind};
use crate::sensor::{MARKER_CLEARANCE, RangeSensor};
use nalgebra::{DMatrix, DVector, SMatrix, SVector};

/// Work memory of a range update (the range gradients and the innovations), reused from update
/// to update so that an update allocates nothing; not part of a filter's state (any two compare
/// equal).
#[derive(Debug, Clone, Default)]
pub(crate) struct RangeScratch {
    /// gradients `h_p` of the ranges over the planar position (rows of `H_p`)
    pub(crate) rows: Vec<SVector<f64, 2>>,
    /// innovations `z - h(p)`, m
    pub(crate) innovation: Vec<f64>,
}

impl PartialEq for RangeScratch {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

/// The range gradients and innovations `z - h(p)` at the estimated position `p`, written to
/// `scratch`; errors on a wrong number of ranges or a position on a marker.
pub(crate) fn range_innovation(
    sensor: &RangeSensor,
    z: &DVector<f64>,
    p: &SVector<f64, 2>,
    filter: EstimatorKind,
    step: usize,
    scratch: &mut RangeScratch,
) -> Result<(), EstimateError> {
    if z.len() != sensor.len() {
        return Err(EstimateError::Dimension {
            what: "ranges per measurement",
            expected: sensor.len(),
            found: z.len(),
        });
    }
    let clearance = sensor.clearance(p);
    if clearance.is_nan() || clearance < MARKER_CLEARANCE {
        return Err(EstimateError::ThroughMarker { filter, step });
    }
    scratch.rows.clear();
    scratch.rows.extend((0..sensor.len()).map(|i| sensor.range_gradient(i, p)));
    scratch.innovation.clear();
    scratch.innovation.extend((0..sensor.len()).map(|i| z[i] - sensor.range(i, p)));
    Ok(())
}

/// Kalman update of `(x, P)` with the range Jacobian `H = H_p M`: the range gradients `h_p` (rows
/// of `H_p`, p x 2) and the map `M` (2 x D) from the state to the planar position's differential
/// (`[I 0]` for `q`, the position rows of `J_eta` for `eta`); innovation `z - h(x)` and measurement
/// covariance `R = (C^T C)^-1` given by its whitening `C` ([`RangeSensor::whitening`]). The whitened
/// measurements `C z` have unit covariance, so they are taken one at a time, each by the Joseph
/// form `P = (I - k h) P (I - k h)^T + k k^T`, `k = P h^T / (h P h^T + 1)`, against the same
/// linearisation (the innovation of row `i` is corrected by `h_i` times the update so far): in
/// exact arithmetic this is the batch update `K = P H^T S^-1`, `S = H P H^T + R`, with fixed-size
/// arithmetic only. `None` if an innovation variance is not positive and finite.
pub(crate) fn joseph_update<const D: usize>(
    x: &mut SVector<f64, D>,
    p: &mut SMatrix<f64, D, D>,
    h_position: &[SVector<f64, 2>],
    position_map: &SMatrix<f64, 2, D>,
    innovation: &[f64],
    whitening: &DMatrix<f64>,
) -> Option<()> {
    let prior = *x;
    for i in 0..h_position.len() {
        // row i of C H_p and of C (z - h(x)); C is upper triangular
        let mut row_position = SVector::<f64, 2>::zeros();
        let mut nu = 0.0;
        for j in i..h_position.len() {
            let c = whitening[(i, j)];
            if c != 0.0 {
                row_position += h_position[j] * c;
                nu += c * innovation[j];
            }
        }
        let row = position_map.transpose() * row_position;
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
    use approx::assert_relative_eq;

    #[test]
    fn sequential_whitened_updates_equal_the_batch_kalman_update() {
        // three markers with correlated noise: the whitening C is a full upper triangle
        let markers = vec![[0.0, 0.0], [0.0, 5.0], [4.0, 1.0]];
        let r = DMatrix::from_row_slice(3, 3, &[0.1, 0.03, -0.02, 0.03, 0.2, 0.05, -0.02, 0.05, 0.15]);
        let sensor = RangeSensor::new(markers, r.clone(), 0.1).expect("R is SPD");
        let c = sensor.whitening();
        assert_relative_eq!(c * &r * c.transpose(), DMatrix::identity(3, 3), epsilon = 1e-12);
        let p0 =
            SMatrix::<f64, 4, 4>::from_fn(|i, j| if i == j { 0.3 + 0.1 * i as f64 } else { 0.02 * (i + j) as f64 });
        let x0 = SVector::from([1.0, 2.0, 0.3, -0.5]);
        let rows: Vec<SVector<f64, 2>> =
            vec![SVector::from([0.6, -0.8]), SVector::from([0.1, 0.9]), SVector::from([-1.0, 0.2])];
        let map = SMatrix::<f64, 2, 4>::from_row_slice(&[1.0, 0.2, -0.3, 0.5, 0.1, 0.9, 0.4, -0.6]);
        let innovation = [0.4, -0.2, 0.1];
        let (mut x, mut p) = (x0, p0);
        joseph_update(&mut x, &mut p, &rows, &map, &innovation, c).expect("positive innovation variances");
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
