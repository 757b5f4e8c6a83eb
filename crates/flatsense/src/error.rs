//! The crate's error type, joining the error enum of every layer.

use thiserror::Error;

/// Any error of flatsense.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum Error {
    /// Reading or validating a scenario.
    #[error(transparent)]
    Scenario(#[from] crate::scenario::ScenarioError),
    /// The spline basis.
    #[error(transparent)]
    Spline(#[from] crate::spline::SplineError),
    /// A model whose declaration disagrees with its maps.
    #[error(transparent)]
    Model(#[from] crate::model::ModelError),
    /// The sensor.
    #[error(transparent)]
    Sensor(#[from] crate::sensor::SensorError),
    /// Sampling the trajectory.
    #[error(transparent)]
    Trajectory(#[from] crate::trajectory::TrajectoryError),
    /// Computing a Gramian.
    #[error(transparent)]
    Gramian(#[from] crate::gramian::GramianError),
    /// Evaluating the objective.
    #[error(transparent)]
    Objective(#[from] crate::objective::ObjectiveError),
    /// A plan or input that does not fit the scenario.
    #[error("{field}: {message}")]
    Invalid {
        /// the offending field, in dotted form
        field: String,
        /// what is wrong, with the value
        message: String,
    },
}
