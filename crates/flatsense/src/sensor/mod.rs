//! Sensors: what the robot measures of its pose, `z = h(pose) + noise` (letter eq. 1, Sec. IV).
//!
//! - [`Sensor`]: the trait a sensor implements (its measurement written once over [`Real`], the
//!   Jacobian derived by automatic differentiation, its [`Noise`]);
//! - [`RangeSensor`] (ranges to markers, the letter's), [`BearingSensor`] (marker angles in the
//!   robot's frame), [`PositionSensor`] (the planar position);
//! - [`BuiltinSensor`]: the one a scenario's `[sensor] kind` selects;
//! - `information`: `H^T W H` in pose coordinates and its gradient, shared by the Gramians and the
//!   filters.

mod bearing;
mod builtin;
mod information;
mod noise;
mod position;
mod range;
mod sensed;

pub use bearing::BearingSensor;
pub use builtin::BuiltinSensor;
pub(crate) use information::pose_information_gradient;
pub use information::{information_from_gradients, pose_information};
pub use noise::{Noise, NoiseCovariance};
pub use position::PositionSensor;
pub use range::RangeSensor;
pub(crate) use sensed::Sensed;

use crate::Real;
use crate::real::jacobian;
use nalgebra::{SMatrix, SVector};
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
        /// number of measurements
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

/// Minimum distance to a marker below which a range or bearing Jacobian is treated as undefined, m.
pub const MARKER_CLEARANCE: f64 = 1e-9;

/// The distance from `pose`'s position to the nearest of `markers`, m (infinite without markers;
/// NaN coordinates are skipped, as `f64::min` does).
pub(crate) fn nearest_marker(markers: &[[f64; 2]], pose: &SVector<f64, 3>) -> f64 {
    markers
        .iter()
        .map(|m| {
            let (dx, dy) = (pose[0] - m[0], pose[1] - m[1]);
            (dx * dx + dy * dy).sqrt()
        })
        .fold(f64::INFINITY, f64::min)
}

/// A sensor: `p` measurements of the robot's pose `(x, y, heading)`, `z = h(pose) + w`,
/// `w ~ N(0, R)` per sample.
///
/// The pose is read from the state by the model's declaration
/// ([`crate::FlatSystem::position_components`], [`crate::FlatSystem::heading_component`]); a
/// sensor that does not read the heading ([`Sensor::reads_heading`] false) receives `0` there and
/// must not depend on it. Implement [`Sensor::measurement`] generically over [`Real`] so that dual
/// numbers flow through it: the Jacobian [`Sensor::gradient`] is derived by automatic
/// differentiation (override it with a closed form where one is cheaper).
///
/// The Gramians weight each sample by `H^T W H`, `W = (R dT)^-1`, with `H = dh/dpose` chained
/// with the model's pose map; the filters update with the innovations `z - h(pose_hat)`, angles
/// wrapped ([`Sensor::is_angle`]).
pub trait Sensor: Clone + Send + Sync + std::fmt::Debug {
    /// A short name (`range`).
    fn name(&self) -> &'static str;

    /// Whether the measurements depend on the heading (then the robot must declare one).
    fn reads_heading(&self) -> bool {
        false
    }

    /// Measurement `i` (of `0 .. p`) at `pose = (x, y, heading)`.
    fn measurement<T: Real>(&self, i: usize, pose: &SVector<T, 3>) -> T;

    /// Whether measurement `i` is an angle: its residuals are wrapped to `(-pi, pi]`.
    fn is_angle(&self, _i: usize) -> bool {
        false
    }

    /// The per-sample noise (`R`, and the factors derived from it); its length is `p`.
    fn noise(&self) -> &Noise;

    /// The distance from `pose`'s position to the nearest point where a measurement is undefined
    /// or not differentiable (a marker, for ranges and bearings), m; infinite where there is none.
    fn clearance(&self, _pose: &SVector<f64, 3>) -> f64 {
        f64::INFINITY
    }

    /// Whether every measurement is defined and differentiable at `pose`: not within
    /// [`MARKER_CLEARANCE`] of where it is not ([`Sensor::clearance`]).
    fn defined_at(&self, pose: &SVector<f64, 3>) -> bool {
        let clearance = self.clearance(pose);
        clearance.is_nan() || clearance >= MARKER_CLEARANCE
    }

    /// `H^T W H` (D x D) at the pose whose first `D` components are `pose` (`D = 2`: the
    /// position, heading 0; `D = 3`: the pose), `H = dh/dpose` and `W = (R dT)^-1`; `None` where
    /// the sensor is undefined ([`Sensor::defined_at`]). By default from the gradients
    /// ([`information_from_gradients`]); the Gramians evaluate it at every sample, so override
    /// it with a closed form where one is cheaper.
    fn information<T: Real, const D: usize>(&self, pose: &SVector<T, D>) -> Option<SMatrix<T, D, D>> {
        information_from_gradients(self, pose)
    }

    /// The gradient of measurement `i` over the pose, by automatic differentiation.
    fn gradient<T: Real>(&self, i: usize, pose: &SVector<T, 3>) -> SVector<T, 3> {
        jacobian(|s| SVector::<_, 1>::new(self.measurement(i, s)), pose).transpose()
    }

    /// The number of measurements `p`.
    fn len(&self) -> usize {
        self.noise().len()
    }

    /// Whether the sensor has no measurements (never, for a valid one).
    fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// All measurements `h(pose)`.
    fn measure(&self, pose: &SVector<f64, 3>) -> nalgebra::DVector<f64> {
        nalgebra::DVector::from_iterator(self.len(), (0..self.len()).map(|i| self.measurement(i, pose)))
    }
}
