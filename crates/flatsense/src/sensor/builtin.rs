//! The built-in sensors as one type, the one a scenario's `[sensor] kind` selects: the problem of
//! a scenario is compiled once per robot, not once per robot and sensor.

use super::{BearingSensor, Noise, PositionSensor, RangeSensor, Sensor, SensorError};
use crate::Real;
use nalgebra::{SMatrix, SVector};

/// One of the built-in sensors.
#[derive(Debug, Clone, PartialEq)]
pub enum BuiltinSensor {
    /// ranges to markers (`kind = "range"`)
    Range(RangeSensor),
    /// bearings to markers (`kind = "bearing"`)
    Bearing(BearingSensor),
    /// the planar position (`kind = "position"`)
    Position(PositionSensor),
}

/// Calls `$body` with `$s` bound to the sensor inside.
macro_rules! each {
    ($self:expr, $s:ident => $body:expr) => {
        match $self {
            BuiltinSensor::Range($s) => $body,
            BuiltinSensor::Bearing($s) => $body,
            BuiltinSensor::Position($s) => $body,
        }
    };
}

impl BuiltinSensor {
    /// The markers of a range or bearing sensor (none for a position sensor), m.
    pub fn markers(&self) -> &[[f64; 2]] {
        match self {
            Self::Range(s) => s.markers(),
            Self::Bearing(s) => s.markers(),
            Self::Position(_) => &[],
        }
    }
}

impl BuiltinSensor {
    /// The same sensor sampled every `dt` seconds (its per-sample `R` kept, so the Gramian
    /// weight `W = (R dT)^-1` changes with the step).
    pub fn with_step(&self, dt: f64) -> Result<Self, SensorError> {
        let covariance = self.noise().covariance().clone();
        Ok(match self {
            Self::Range(s) => RangeSensor::new(s.markers().to_vec(), covariance, dt)?.into(),
            Self::Bearing(s) => BearingSensor::new(s.markers().to_vec(), covariance, dt)?.into(),
            Self::Position(_) => PositionSensor::new(covariance, dt)?.into(),
        })
    }
}

impl From<RangeSensor> for BuiltinSensor {
    fn from(s: RangeSensor) -> Self {
        Self::Range(s)
    }
}

impl From<BearingSensor> for BuiltinSensor {
    fn from(s: BearingSensor) -> Self {
        Self::Bearing(s)
    }
}

impl From<PositionSensor> for BuiltinSensor {
    fn from(s: PositionSensor) -> Self {
        Self::Position(s)
    }
}

impl Sensor for BuiltinSensor {
    fn name(&self) -> &'static str {
        each!(self, s => s.name())
    }

    fn reads_heading(&self) -> bool {
        each!(self, s => s.reads_heading())
    }

    fn measurement<T: Real>(&self, i: usize, pose: &SVector<T, 3>) -> T {
        each!(self, s => s.measurement(i, pose))
    }

    fn is_angle(&self, i: usize) -> bool {
        each!(self, s => s.is_angle(i))
    }

    fn noise(&self) -> &Noise {
        each!(self, s => s.noise())
    }

    fn clearance(&self, pose: &SVector<f64, 3>) -> f64 {
        each!(self, s => s.clearance(pose))
    }

    fn information<T: Real, const D: usize>(&self, pose: &SVector<T, D>) -> Option<SMatrix<T, D, D>> {
        each!(self, s => s.information(pose))
    }

    fn gradient<T: Real>(&self, i: usize, pose: &SVector<T, 3>) -> SVector<T, 3> {
        each!(self, s => s.gradient(i, pose))
    }
}
