//! Range measurements to fixed markers (letter Sec. IV): `z_i = ||p - p_Mi|| + noise`.

use crate::Real;
use crate::real::{Grad, derivative_of, unit};
use nalgebra::{DMatrix, DVector, SMatrix, SVector};
use thiserror::Error;

/// Errors of the sensor layer.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SensorError {
    /// A sensor needs at least one marker.
    #[error("sensor.markers is empty: at least one marker is needed")]
    NoMarkers,
    /// The weight (inverse covariance) has the wrong shape.
    #[error("sensor.noise_covariance must be {expected}x{expected}, found {rows}x{cols}")]
    Dimension {
        /// number of markers
        expected: usize,
        /// rows found
        rows: usize,
        /// columns found
        cols: usize,
    },
    /// The covariance is not symmetric positive definite.
    #[error("sensor.noise_covariance is not symmetric positive definite")]
    NotPositiveDefinite,
    /// The covariance is so small that the information of one sample overflows.
    #[error("sensor.noise_covariance is too small: the information (R dT)^-1 of one sample is not finite")]
    Overflow,
}

/// Minimum distance to a marker below which the range Jacobian is treated as undefined, m.
pub const MARKER_CLEARANCE: f64 = 1e-9;

/// Ranges from the planar position (the first two state components) to each marker.
#[derive(Debug, Clone, PartialEq)]
pub struct RangeSensor {
    markers: Vec<[f64; 2]>,
    covariance: DMatrix<f64>,
    /// lower-triangular `L` with `L L^T = W`, the information weight of one sample
    weight_factor: DMatrix<f64>,
    weight: DMatrix<f64>,
    /// upper-triangular `C = sqrt(dT) L^T` with `C^T C = R^-1` and `C R C^T = I`
    whitening: DMatrix<f64>,
}

impl RangeSensor {
    /// A sensor with measurement covariance `R` (p x p, m^2) sampled every `dt` seconds; the
    /// continuous-time Gramian weight is `W = (R dT)^-1` (letter Remark 1).
    pub fn new(markers: Vec<[f64; 2]>, covariance: DMatrix<f64>, dt: f64) -> Result<Self, SensorError> {
        let p = markers.len();
        if p == 0 {
            return Err(SensorError::NoMarkers);
        }
        if covariance.nrows() != p || covariance.ncols() != p {
            return Err(SensorError::Dimension { expected: p, rows: covariance.nrows(), cols: covariance.ncols() });
        }
        if (&covariance - covariance.transpose()).amax() > 1e-12 * covariance.amax() {
            return Err(SensorError::NotPositiveDefinite);
        }
        let inv = covariance.clone().cholesky().ok_or(SensorError::NotPositiveDefinite)?.inverse();
        let weight = inv / dt;
        if weight.iter().any(|w| !w.is_finite()) {
            return Err(SensorError::Overflow);
        }
        let weight_factor = weight.clone().cholesky().ok_or(SensorError::NotPositiveDefinite)?.l();
        let whitening = weight_factor.transpose() * dt.sqrt();
        if weight_factor.iter().chain(whitening.iter()).any(|w| !w.is_finite()) {
            return Err(SensorError::Overflow);
        }
        Ok(Self { markers, covariance, weight_factor, weight, whitening })
    }

    /// The markers, m.
    pub fn markers(&self) -> &[[f64; 2]] {
        &self.markers
    }

    /// Number of measurements `p`.
    pub fn len(&self) -> usize {
        self.markers.len()
    }

    /// Always false: a sensor has at least one marker.
    pub fn is_empty(&self) -> bool {
        self.markers.is_empty()
    }

    /// The per-sample measurement covariance `R`, m^2.
    pub fn covariance(&self) -> &DMatrix<f64> {
        &self.covariance
    }

    /// The whitening `C` (upper triangular, `C^T C = R^-1`): the measurements `C z` have unit
    /// covariance, so a filter can take them one at a time.
    pub fn whitening(&self) -> &DMatrix<f64> {
        &self.whitening
    }

    /// The continuous-time weight `W = (R dT)^-1`.
    pub fn weight(&self) -> &DMatrix<f64> {
        &self.weight
    }

    /// Range to marker `i`.
    pub fn range<T: Real>(&self, i: usize, p: &SVector<T, 2>) -> T {
        let m = self.markers[i];
        let dx = p[0] - T::cst(m[0]);
        let dy = p[1] - T::cst(m[1]);
        (dx * dx + dy * dy).sqrt()
    }

    /// All ranges `h(p)`.
    pub fn measure(&self, p: &SVector<f64, 2>) -> DVector<f64> {
        DVector::from_iterator(self.len(), (0..self.len()).map(|i| self.range(i, p)))
    }

    /// The distance to the nearest marker, m.
    pub fn clearance(&self, p: &SVector<f64, 2>) -> f64 {
        (0..self.len()).map(|i| self.range(i, p)).fold(f64::INFINITY, f64::min)
    }

    /// Gradient of range `i` with respect to the position, `(p - p_Mi) / ||p - p_Mi||` (the unit
    /// vector from the marker; written out rather than differentiated: the Gramians evaluate it
    /// in dual numbers at every sample, where a nested dual `sqrt` cost ~7 % of a quadrotor
    /// AS-FL solve; tested against finite differences).
    pub fn range_gradient<T: Real>(&self, i: usize, p: &SVector<T, 2>) -> SVector<T, 2> {
        let m = self.markers[i];
        let dx = p[0] - m[0];
        let dy = p[1] - m[1];
        let r = (dx * dx + dy * dy).sqrt();
        SVector::<T, 2>::new(dx / r, dy / r)
    }

    /// `H_p^T W H_p` (2 x 2, position block of `H^T W H`) at position `p`; `None` closer than
    /// [`MARKER_CLEARANCE`] to a marker.
    pub fn position_information<T: Real>(&self, p: &SVector<T, 2>) -> Option<SMatrix<T, 2, 2>> {
        let n = self.len();
        let mut out = SMatrix::<T, 2, 2>::zeros();
        for c in 0..n {
            // w_c = sum_a L[a, c] grad h_a, so that H^T W H = sum_c w_c w_c^T (a diagonal `W`
            // has zeros below the diagonal of `L`: one term each)
            let mut w = SVector::<T, 2>::zeros();
            for a in c..n {
                let l = self.weight_factor[(a, c)];
                if l == 0.0 {
                    continue;
                }
                if self.range(a, &p.map(|x| x.value())) < MARKER_CLEARANCE {
                    return None;
                }
                let g = self.range_gradient(a, p);
                w[0] += g[0] * l;
                w[1] += g[1] * l;
            }
            out += w * w.transpose();
        }
        Some(out)
    }

    /// The gradient over the position of `<M, H_p^T W H_p>(p) = sum_ab M_ab (H_p^T W H_p)_ab`, by
    /// one pass of two-wide dual numbers; `None` closer than [`MARKER_CLEARANCE`] to a marker.
    /// (Reverse-mode gradients of the Gramians contract their sensitivity with it.)
    pub fn position_information_gradient(
        &self,
        p: &SVector<f64, 2>,
        m: &SMatrix<f64, 2, 2>,
    ) -> Option<SVector<f64, 2>> {
        let pd = SVector::<Grad<2>, 2>::from_fn(|d, _| unit(p[d], d));
        let w = self.position_information(&pd)?.map(|x| derivative_of(&x));
        let mut out = SVector::<f64, 2>::zeros();
        for (d, o) in out.iter_mut().enumerate() {
            *o = (0..2).flat_map(|a| (0..2).map(move |b| (a, b))).map(|(a, b)| m[(a, b)] * w[(a, b)][d]).sum();
        }
        Some(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn information_matches_h_transpose_w_h() {
        let r = DMatrix::from_row_slice(2, 2, &[0.1, 0.02, 0.02, 0.2]);
        let s = RangeSensor::new(vec![[0.0, 0.0], [0.0, 5.0]], r.clone(), 0.1).unwrap();
        let p = SVector::from([3.0, 1.0]);
        let mut h = DMatrix::zeros(2, 2);
        for i in 0..2 {
            let g = s.range_gradient(i, &p);
            // finite-difference check of the AD gradient
            for j in 0..2 {
                let mut pp = p;
                pp[j] += 1e-6;
                let mut pm = p;
                pm[j] -= 1e-6;
                let fd = (s.range(i, &pp) - s.range(i, &pm)) / 2e-6;
                assert_relative_eq!(g[j], fd, epsilon = 1e-8);
                h[(i, j)] = g[j];
            }
        }
        let expected = h.transpose() * (r * 0.1).try_inverse().unwrap() * &h;
        let got = s.position_information(&p).unwrap();
        for i in 0..2 {
            for j in 0..2 {
                assert_relative_eq!(got[(i, j)], expected[(i, j)], epsilon = 1e-9);
            }
        }
        assert!(s.position_information(&SVector::from([0.0, 5.0])).is_none());
    }

    #[test]
    fn rejects_bad_covariances() {
        assert_eq!(RangeSensor::new(vec![], DMatrix::zeros(0, 0), 0.1), Err(SensorError::NoMarkers));
        let bad = DMatrix::from_row_slice(2, 2, &[0.1, 0.0, 0.0, -0.1]);
        assert_eq!(RangeSensor::new(vec![[0.0, 0.0], [1.0, 0.0]], bad, 0.1), Err(SensorError::NotPositiveDefinite));
    }
}
