//! Bearings to fixed markers: the angle of each marker in the robot's frame,
//! `z_i = atan2(y_Mi - y, x_Mi - x) - heading`, wrapped to `(-pi, pi]` (a camera that sees
//! landmarks).

use super::{Noise, NoiseCovariance, Sensor, SensorError};
use crate::Real;
use crate::linalg::wrap_angle;
use nalgebra::SVector;

/// The bearing of each marker from the robot's pose, rad.
#[derive(Debug, Clone, PartialEq)]
pub struct BearingSensor {
    markers: Vec<[f64; 2]>,
    noise: Noise,
}

impl BearingSensor {
    /// A sensor with per-sample covariance `R` (p x p, rad^2) sampled every `dt` seconds.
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
}

impl Sensor for BearingSensor {
    fn name(&self) -> &'static str {
        "bearing"
    }

    fn reads_heading(&self) -> bool {
        true
    }

    /// `atan2(y_M - y, x_M - x) - heading`, shifted by a multiple of `2 pi` into `(-pi, pi]`
    /// (the shift is constant, so the derivatives are those of the unwrapped angle).
    fn measurement<T: Real>(&self, i: usize, pose: &SVector<T, 3>) -> T {
        let m = self.markers[i];
        let angle = (-(pose[1] - m[1])).atan2(-(pose[0] - m[0])) - pose[2];
        let value = angle.value();
        angle - (value - wrap_angle(value))
    }

    fn is_angle(&self, _i: usize) -> bool {
        true
    }

    fn noise(&self) -> &Noise {
        &self.noise
    }

    /// The distance to the nearest marker (the bearing of a marker at the robot is undefined).
    fn clearance(&self, pose: &SVector<f64, 3>) -> f64 {
        super::nearest_marker(&self.markers, pose)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use std::f64::consts::PI;

    #[test]
    fn bearings_are_marker_angles_in_the_robot_frame() {
        let s =
            BearingSensor::new(vec![[1.0, 1.0], [-1.0, 0.0]], NoiseCovariance::Diagonal(vec![0.01; 2]), 0.1).unwrap();
        let pose = SVector::from([0.0, 0.0, PI / 2.0]);
        assert_relative_eq!(s.measurement(0, &pose), -PI / 4.0, epsilon = 1e-15);
        // the marker straight behind-left: pi - pi/2
        assert_relative_eq!(s.measurement(1, &pose), PI / 2.0, epsilon = 1e-15);
        // wrapped: heading -3 rad, marker at pi: pi + 3 - 2 pi
        let turned = SVector::from([0.0, 0.0, -3.0]);
        assert_relative_eq!(s.measurement(1, &turned), PI + 3.0 - 2.0 * PI, epsilon = 1e-14);
        // the gradient by automatic differentiation against finite differences
        let p = SVector::from([0.3, -0.4, 0.2]);
        for i in 0..2 {
            let g = s.gradient(i, &p);
            for j in 0..3 {
                let (mut a, mut b) = (p, p);
                a[j] += 1e-6;
                b[j] -= 1e-6;
                let fd = (s.measurement(i, &a) - s.measurement(i, &b)) / 2e-6;
                assert_relative_eq!(g[j], fd, epsilon = 1e-8);
            }
            assert_eq!(g[2], -1.0);
        }
        assert!(!s.defined_at(&SVector::from([1.0, 1.0, 0.0])));
    }
}
