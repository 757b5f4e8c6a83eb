//! The planar position itself, `z = (x, y) + noise` (GNSS, motion capture): a measurement linear
//! in the flat output of a robot whose flat output is its position.

use super::{Noise, NoiseCovariance, Sensor, SensorError};
use crate::Real;
use nalgebra::SVector;

/// Measures `(x, y)`, m.
#[derive(Debug, Clone, PartialEq)]
pub struct PositionSensor {
    noise: Noise,
}

impl PositionSensor {
    /// A sensor with per-sample covariance `R` (2 x 2, m^2) sampled every `dt` seconds.
    pub fn new(covariance: NoiseCovariance, dt: f64) -> Result<Self, SensorError> {
        Ok(Self { noise: Noise::new(covariance, dt, 2)? })
    }
}

impl Sensor for PositionSensor {
    fn name(&self) -> &'static str {
        "position"
    }

    fn measurement<T: Real>(&self, i: usize, pose: &SVector<T, 3>) -> T {
        pose[i]
    }

    fn noise(&self) -> &Noise {
        &self.noise
    }

    fn gradient<T: Real>(&self, i: usize, _pose: &SVector<T, 3>) -> SVector<T, 3> {
        SVector::from_fn(|j, _| T::cst(if i == j { 1.0 } else { 0.0 }))
    }
}
