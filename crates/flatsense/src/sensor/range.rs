//! Range measurements to fixed markers (letter Sec. IV): `z_i = ||p - p_Mi|| + noise`.

use super::{MARKER_CLEARANCE, Noise, NoiseCovariance, Sensor, SensorError, information_from_gradients};
use crate::Real;
use nalgebra::{SMatrix, SVector};

/// Ranges from the planar position to each marker.
#[derive(Debug, Clone, PartialEq)]
pub struct RangeSensor {
    markers: Vec<[f64; 2]>,
    noise: Noise,
}

impl RangeSensor {
    /// A sensor with per-sample measurement covariance `R` (p x p, m^2) sampled every `dt`
    /// seconds; the continuous-time Gramian weight is `W = (R dT)^-1` (letter Remark 1).
    pub fn new(markers: Vec<[f64; 2]>, covariance: NoiseCovariance, dt: f64) -> Result<Self, SensorError> {
        if markers.is_empty() {
            return Err(SensorError::NoMarkers);
        }
        let noise = Noise::new(covariance, dt, markers.len())?;
        Ok(Self { markers, noise })
    }

    /// The markers, m.
    pub fn markers(&self) -> &[[f64; 2]] {
        &self.markers
    }

    /// Range to marker `i`.
    pub fn range<T: Real>(&self, i: usize, p: &SVector<T, 3>) -> T {
        let m = self.markers[i];
        let dx = p[0] - T::cst(m[0]);
        let dy = p[1] - T::cst(m[1]);
        (dx * dx + dy * dy).sqrt()
    }
}

impl Sensor for RangeSensor {
    fn name(&self) -> &'static str {
        "range"
    }

    fn measurement<T: Real>(&self, i: usize, pose: &SVector<T, 3>) -> T {
        self.range(i, pose)
    }

    fn noise(&self) -> &Noise {
        &self.noise
    }

    /// The distance to the nearest marker.
    fn clearance(&self, pose: &SVector<f64, 3>) -> f64 {
        super::nearest_marker(&self.markers, pose)
    }

    /// With a diagonal `W`, `sum_i W_ii u_i u_i^T`, `u_i` the unit vector from marker `i`
    /// ([`Sensor::gradient`]), each distance computed once for the gradient and the clearance
    /// (the clearance's own square roots and the stalls on them were ~10 % of a quadrotor
    /// replan): the operations of [`information_from_gradients`], bit for bit; that function
    /// itself otherwise. Undefined within [`MARKER_CLEARANCE`] of a marker, as
    /// [`Sensor::defined_at`] says.
    fn information<T: Real, const D: usize>(&self, pose: &SVector<T, D>) -> Option<SMatrix<T, D, D>> {
        let mut out = SMatrix::<T, D, D>::zeros();
        // the distance to the nearest marker (NaN distances skipped, as `nearest_marker` does)
        let mut nearest = f64::INFINITY;
        for (i, m) in self.markers.iter().enumerate() {
            let &[(row, l)] = self.noise.weight_column(i) else {
                return information_from_gradients(self, pose);
            };
            if row != i {
                return information_from_gradients(self, pose);
            }
            let dx = pose[0] - m[0];
            let dy = pose[1] - m[1];
            let r = (dx * dx + dy * dy).sqrt();
            nearest = nearest.min(r.value());
            let w = [dx / r * l, dy / r * l];
            for a in 0..2 {
                for b in 0..2 {
                    out[(a, b)] += w[a] * w[b];
                }
            }
        }
        (nearest.is_nan() || nearest >= MARKER_CLEARANCE).then_some(out)
    }

    /// `(p - p_Mi) / ||p - p_Mi||`, the unit vector from the marker (written out rather than
    /// differentiated: the Gramians evaluate it in dual numbers at every sample, where a nested
    /// dual `sqrt` cost ~7 % of a quadrotor AS-FL solve; tested against automatic
    /// differentiation).
    fn gradient<T: Real>(&self, i: usize, p: &SVector<T, 3>) -> SVector<T, 3> {
        let m = self.markers[i];
        let dx = p[0] - m[0];
        let dy = p[1] - m[1];
        let r = (dx * dx + dy * dy).sqrt();
        SVector::<T, 3>::new(dx / r, dy / r, T::cst(0.0))
    }
}

#[cfg(test)]
mod tests {
    use super::super::pose_information;
    use super::*;
    use crate::real::jacobian;
    use approx::assert_relative_eq;
    use nalgebra::DMatrix;

    #[test]
    fn information_matches_h_transpose_w_h() {
        let r = DMatrix::from_row_slice(2, 2, &[0.1, 0.02, 0.02, 0.2]);
        let s = RangeSensor::new(vec![[0.0, 0.0], [0.0, 5.0]], NoiseCovariance::Full(r.clone()), 0.1).unwrap();
        let p = SVector::from([3.0, 1.0, 0.0]);
        let mut h = DMatrix::zeros(2, 2);
        for i in 0..2 {
            let g = s.gradient(i, &p);
            // the closed form against automatic differentiation and finite differences
            let ad = jacobian(|q| SVector::<_, 1>::new(s.range(i, q)), &p);
            for j in 0..2 {
                let mut pp = p;
                pp[j] += 1e-6;
                let mut pm = p;
                pm[j] -= 1e-6;
                let fd = (s.range(i, &pp) - s.range(i, &pm)) / 2e-6;
                assert_relative_eq!(g[j], fd, epsilon = 1e-8);
                assert_relative_eq!(g[j], ad[(0, j)], epsilon = 1e-15);
                h[(i, j)] = g[j];
            }
        }
        let expected = h.transpose() * (r * 0.1).try_inverse().unwrap() * &h;
        let got = pose_information(&s, &SVector::from([3.0, 1.0])).unwrap();
        for i in 0..2 {
            for j in 0..2 {
                assert_relative_eq!(got[(i, j)], expected[(i, j)], epsilon = 1e-9);
            }
        }
        assert!(pose_information(&s, &SVector::from([0.0, 5.0])).is_none());
    }

    #[test]
    fn the_range_information_is_the_gradients_one_bit_for_bit() {
        use crate::real::{Grad, derivative_of, unit};
        let diagonal = NoiseCovariance::Diagonal(vec![0.1, 0.37, 2.9]);
        let s = RangeSensor::new(vec![[0.0, 0.0], [0.0, 5.0], [3.0, 1.0]], diagonal, 0.1).unwrap();
        for p in [[3.0, 1.5], [-2.0, 7.0], [0.4, -0.3], [1e-3, 5.0]] {
            // the same bits, in f64 and in dual numbers
            let position = SVector::from(p);
            let (got, want) = (s.information(&position).unwrap(), information_from_gradients(&s, &position).unwrap());
            assert_eq!(got, want, "at {p:?}");
            let pose = SVector::from([p[0], p[1], 0.7]);
            let (got, want) = (s.information(&pose).unwrap(), information_from_gradients(&s, &pose).unwrap());
            assert_eq!(got, want, "at {p:?}");
            assert_eq!(got.row(2).norm() + got.column(2).norm(), 0.0, "the heading carries no information");
            let dual = SVector::<Grad<2>, 2>::from_fn(|d, _| unit(p[d], d));
            let (got, want) = (s.information(&dual).unwrap(), information_from_gradients(&s, &dual).unwrap());
            for (a, b) in got.iter().zip(want.iter()) {
                assert_eq!((a.re, derivative_of(a)), (b.re, derivative_of(b)), "at {p:?}");
            }
        }
        // undefined on a marker and within the clearance of one, as `defined_at` says
        for p in [[0.0, 5.0], [3.0 + 0.5 * MARKER_CLEARANCE, 1.0]] {
            assert!(!s.defined_at(&SVector::from([p[0], p[1], 0.0])));
            assert!(s.information(&SVector::from(p)).is_none());
        }
        assert!(s.information(&SVector::from([3.0 + 2.0 * MARKER_CLEARANCE, 1.0])).is_some());
    }

    #[test]
    fn rejects_bad_covariances() {
        let none = RangeSensor::new(vec![], NoiseCovariance::Diagonal(vec![]), 0.1);
        assert_eq!(none, Err(SensorError::NoMarkers));
        let bad = DMatrix::from_row_slice(2, 2, &[0.1, 0.0, 0.0, -0.1]);
        let markers = vec![[0.0, 0.0], [1.0, 0.0]];
        assert_eq!(
            RangeSensor::new(markers.clone(), NoiseCovariance::Full(bad), 0.1),
            Err(SensorError::NotPositiveDefinite)
        );
        let negative = NoiseCovariance::Diagonal(vec![0.1, -0.1]);
        assert_eq!(RangeSensor::new(markers.clone(), negative, 0.1), Err(SensorError::NotPositiveDefinite));
        let tiny = NoiseCovariance::Diagonal(vec![1e-308, 0.1]);
        assert_eq!(RangeSensor::new(markers, tiny, 0.1), Err(SensorError::Overflow));
    }

    #[test]
    fn a_diagonal_covariance_gives_the_dense_factors_bit_for_bit() {
        let markers = vec![[0.0, 0.0], [0.0, 5.0], [3.0, 1.0]];
        let variances = vec![0.1, 0.37, 2.9];
        let diagonal = RangeSensor::new(markers.clone(), NoiseCovariance::Diagonal(variances.clone()), 0.1).unwrap();
        let dense_r = NoiseCovariance::Diagonal(variances).to_matrix();
        let dense = RangeSensor::new(markers, NoiseCovariance::Full(dense_r), 0.1).unwrap();
        for i in 0..3 {
            assert_eq!(diagonal.noise().weight_column(i), dense.noise().weight_column(i));
            assert_eq!(diagonal.noise().whitening_row(i), dense.noise().whitening_row(i));
        }
        let standard = nalgebra::DVector::from_column_slice(&[0.3, -1.2, 2.0]);
        assert_eq!(diagonal.noise().correlate(&standard), dense.noise().correlate(&standard));
    }
}
