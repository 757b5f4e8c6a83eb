//! What a sensor sees of a model: the state components of its position and, for a sensor that
//! reads it, its heading (as the model declares them).

use super::Sensor;
use crate::model::FlatSystem;
use nalgebra::SMatrix;

/// The state components a sensor sees on a model.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Sensed {
    /// `(x, y)`
    Position([usize; 2]),
    /// `(x, y, heading)`
    Pose([usize; 3]),
}

impl Sensed {
    /// What `sensor` sees of `model` (a heading-reading sensor on a model without a heading is
    /// refused when a problem is built; here it sees the position only).
    pub(crate) fn of<M, S, const N: usize, const K: usize, const NE: usize>(model: &M, sensor: &S) -> Self
    where
        M: FlatSystem<N, K, NE>,
        S: Sensor,
    {
        let [x, y] = model.position_components();
        match model.heading_component() {
            Some(h) if sensor.reads_heading() => Self::Pose([x, y, h]),
            _ => Self::Position([x, y]),
        }
    }

    /// The selection `M` (`D x N`, rows of the identity) from the state to the sensed components.
    pub(crate) fn selection<const D: usize, const N: usize>(c: &[usize; D]) -> SMatrix<f64, D, N> {
        SMatrix::<f64, D, N>::from_fn(|i, j| if c[i] == j { 1.0 } else { 0.0 })
    }
}
