//! The scenario as the inputs of [`Problem::new`](crate::problem::Problem::new): the sensor and
//! the [`ProblemSpec`] (the model is chosen by [`crate::AnyProblem::from_scenario`]).

use super::{Scenario, SensorKind};
use crate::error::Error;
use crate::problem::ProblemSpec;
use crate::sensor::{BearingSensor, BuiltinSensor, PositionSensor, RangeSensor};

impl Scenario {
    /// The sensor of `[sensor]` (its `kind`), sampled every `horizon.step`.
    pub fn sensor(&self) -> Result<BuiltinSensor, Error> {
        let (markers, noise, dt) = (self.sensor.markers.clone(), self.noise_covariance(), self.horizon.step);
        Ok(match self.sensor.kind {
            SensorKind::Range => RangeSensor::new(markers, noise, dt)?.into(),
            SensorKind::Bearing => BearingSensor::new(markers, noise, dt)?.into(),
            SensorKind::Position => PositionSensor::new(noise, dt)?.into(),
        })
    }

    /// Everything else Problem 1 needs: the priors, bounds, spline, timing, horizon and settings.
    pub fn problem_spec(&self) -> ProblemSpec {
        ProblemSpec {
            initial_state: self.estimation.initial_state.clone(),
            initial_covariance: self.initial_covariance(),
            extended_prior_variances: self.extended_prior_variances(),
            state_bounds: self.bounds.state.clone(),
            input_bounds: self.bounds.input.clone(),
            singularity_margin: self.bounds.singularity_margin,
            spline_degree: self.spline.degree,
            control_points: self.spline.control_points,
            timing: self.timing,
            duration: self.horizon.duration,
            step: self.horizon.step,
            mu: self.information.mu,
            solver: self.solver.clone(),
            random: self.random.clone(),
        }
    }
}
