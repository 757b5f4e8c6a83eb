//! Letter Problem 1 for one model and sensor: the sensor and priors, the spline and timing law,
//! the horizon, the bounds — everything fixed while the control points vary.
//!
//! - [`Problem`] and its constructor [`Problem::new`] from a model, a sensor and a [`ProblemSpec`];
//! - [`constraints`]: the constraints `g <= 0` at the half-step samples, their labels and blocks;
//! - `gradient`: the objective's gradient along a dual trajectory, and the partial passes;
//! - `evaluation`: every method's Gramian and the constraints at a given path;
//! - `between_samples`: a plan's constraints on a grid finer than the samples;
//! - `refinement`: the maxima between the samples located, and the rows at instants the solver
//!   adds where they exceed their bounds.

mod between_samples;
pub mod constraints;
mod evaluation;
mod gradient;
mod refinement;
mod spec;

pub use between_samples::{BetweenSamples, FINE_REFINEMENT, MAX_CHECK_SAMPLES};
pub use constraints::ConstraintKind;
pub use evaluation::{Evaluation, MethodEvaluation};
pub use refinement::{BetweenRow, FineGrid, LocatedMaxima};
pub use spec::{Algorithm, ConstraintRows, DEFAULT_MAX_EVALUATIONS, ProblemSpec, RandomConfig, SolverConfig};

use crate::Real;
use crate::error::Error;
use crate::gramian::brunovsky::{as_fl_gramian, position_is_linear};
use crate::gramian::sensitivity::{as_gramian, dynamics_curvature_pattern, dynamics_pattern};
use crate::gramian::{GramianError, Information, Method};
use crate::horizon::Horizon;
use crate::linalg::wrap_angle;
use crate::model::FlatSystem;
use crate::model::{Declaration, check_model};
use crate::sensor::{BuiltinSensor, Sensed, Sensor};
use crate::spline::BSpline;
use crate::timing::TimingLaw;
use crate::trajectory::{Sampler, Trajectory};
use nalgebra::{SMatrix, SVector};
use std::collections::BTreeMap;

/// Largest control-point coordinate accepted in a plan, m (beyond it the curve's derivatives
/// would overflow long before any scenario makes sense).
pub const MAX_COORDINATE: f64 = 1e9;

/// A path is called feasible when every constraint holds to this tolerance (constraint units).
pub const FEASIBILITY_TOLERANCE: f64 = 1e-6;

/// Letter Problem 1 for robot `M` measured by sensor `S` (see the module doc).
#[derive(Debug, Clone)]
pub struct Problem<M, const N: usize, const K: usize, const NE: usize, S = BuiltinSensor> {
    /// the robot
    pub model: M,
    /// sensor and priors
    pub info: Information<N, NE, S>,
    /// the spline basis
    pub spline: BSpline,
    /// the timing law
    pub law: TimingLaw,
    /// `T`, `dT`, `N`
    pub horizon: Horizon,
    /// exponent of the mu-norm
    pub mu: f64,
    /// nominal initial state `q0`
    pub initial_state: SVector<f64, N>,
    /// the extended states absent from `q` at `t0` when they are known (a replan from a moving
    /// robot: the tracking compensator's state), pinned instead of free under the uniform law;
    /// `None` (free) for a problem built by [`Problem::new`]
    pub initial_extension: Option<Vec<f64>>,
    /// `(component, lower, upper)` state bounds
    pub state_bounds: Vec<(usize, f64, f64)>,
    /// `(component, lower, upper)` input bounds
    pub input_bounds: Vec<(usize, f64, f64)>,
    /// minimum singularity margin (`v_min` or `f_min`)
    pub singularity_margin: f64,
    /// possibly non-zero entries of `A = df/dq`
    pub(crate) pattern: Vec<(usize, usize)>,
    /// `(column of A, variable of (q, u))` pairs with possibly non-zero second derivatives of `f`
    pub(crate) curvature: Vec<(usize, usize)>,
    /// whether the sensor reads the position only and the position is linear in `eta` (then
    /// `as-fl*` gradients use the reverse quadrature)
    pub(crate) position_linear: bool,
    /// the scenario's `[solver]` settings
    pub solver: SolverConfig,
    /// the scenario's `[random]` settings
    pub random: RandomConfig,
}

fn invalid(field: &str, message: String) -> Error {
    Error::Invalid { field: field.to_string(), message }
}

fn bounds_of(map: &BTreeMap<String, [f64; 2]>, names: &[&str], table: &str) -> Result<Vec<(usize, f64, f64)>, Error> {
    map.iter()
        .map(|(name, [lo, hi])| {
            let c = names
                .iter()
                .position(|n| n == name)
                .ok_or_else(|| invalid(&format!("bounds.{table}.{name}"), "is not a component".into()))?;
            Ok((c, *lo, *hi))
        })
        .collect()
}

impl<M, S, const N: usize, const K: usize, const NE: usize> Problem<M, N, K, NE, S>
where
    M: FlatSystem<N, K, NE>,
    S: Sensor,
{
    /// Problem 1 for `model`, measured by `sensor` (sampled every `spec.step`), as `spec` says;
    /// every derived quantity (the sparsity of `A = df/dq`, the second derivatives the `as`
    /// gradient needs, whether the sensed position is linear in `eta`) is computed here. The
    /// model's declaration is checked against its maps ([`check_model`]), `spec` against the
    /// model's declaration (the checks of a scenario file, with the same errors), and the sensor
    /// against the model and the start.
    pub fn new(model: M, sensor: S, spec: ProblemSpec) -> Result<Self, Error> {
        check_model(&model)?;
        spec.check(&Declaration::of(&model))?;
        if sensor.reads_heading() && model.heading_component().is_none() {
            let message =
                format!("= \"{}\" needs a heading, and the {} robot declares none", sensor.name(), model.name());
            return Err(invalid("sensor.kind", message));
        }
        let horizon = Horizon::new(spec.duration, spec.step);
        let q0 = &spec.initial_state;
        let start = model.pose_of_state(&SVector::<f64, N>::from_iterator(q0.iter().copied()));
        let position_linear = matches!(Sensed::of(&model, &sensor), Sensed::Position(_)) && position_is_linear(&model);
        let info = Information::new(sensor, &spec.initial_covariance, &spec.extended_prior_variances)
            .ok_or_else(|| invalid("estimation.initial_covariance", "is not positive definite".into()))?;
        if !info.sensor.defined_at(&start) {
            let message =
                format!("= {q0:?} puts the robot where the {} sensor is undefined (on a marker)", info.sensor.name());
            return Err(invalid("estimation.initial_state", message));
        }
        let pattern = dynamics_pattern(&model);
        let curvature = dynamics_curvature_pattern(&model, &pattern);
        Ok(Self {
            info,
            spline: BSpline::new(spec.spline_degree, spec.control_points)?,
            law: spec.timing,
            horizon,
            mu: spec.mu,
            initial_state: SVector::from_iterator(q0.iter().copied()),
            initial_extension: None,
            state_bounds: bounds_of(&spec.state_bounds, model.state_names(), "state")?,
            input_bounds: bounds_of(&spec.input_bounds, model.input_names(), "input")?,
            singularity_margin: spec.singularity_margin,
            pattern,
            curvature,
            position_linear,
            solver: spec.solver,
            random: spec.random,
            model,
        })
    }

    /// A fresh sampler (work memory) for this problem.
    pub fn sampler(&self) -> Sampler {
        Sampler::new(self.spline.clone(), self.law, self.horizon, NE / K)
    }

    /// The Gramian of `q` by `method` along a sampled trajectory.
    pub fn gramian<T: Real>(
        &self,
        method: Method,
        traj: &Trajectory<T, N, K, NE>,
    ) -> Result<SMatrix<T, N, N>, GramianError> {
        match as_fl_gramian(&self.model, &self.info, traj, method) {
            Some(result) => result,
            None => as_gramian(&self.model, &self.info, &self.pattern, traj),
        }
    }

    /// Largest component of `|q(t0) - q0|` (angles wrapped to `(-pi, pi]`).
    pub fn initial_mismatch<T: Real>(&self, traj: &Trajectory<T, N, K, NE>) -> f64 {
        let q = traj.state[0].map(|x| x.value());
        (0..N)
            .map(|c| {
                let d = q[c] - self.initial_state[c];
                if self.model.angle_components().contains(&c) { wrap_angle(d).abs() } else { d.abs() }
            })
            .fold(0.0, f64::max)
    }

    /// Checks the shape of a plan's control points and converts them.
    pub fn control_points(&self, points: &[Vec<f64>]) -> Result<Vec<SVector<f64, K>>, Error> {
        if points.len() != self.spline.count() {
            return Err(invalid(
                "control_points",
                format!("has {} points, the scenario's spline needs {}", points.len(), self.spline.count()),
            ));
        }
        points
            .iter()
            .enumerate()
            .map(|(i, p)| {
                if p.len() != K {
                    return Err(invalid(
                        &format!("control_points[{i}]"),
                        format!("has {} coordinates, expected {K}", p.len()),
                    ));
                }
                if let Some(x) = p.iter().find(|x| !x.is_finite()) {
                    return Err(invalid(&format!("control_points[{i}]"), format!("= {x} is not finite")));
                }
                if let Some(x) = p.iter().find(|x| x.abs() > MAX_COORDINATE) {
                    return Err(invalid(
                        &format!("control_points[{i}]"),
                        format!("has the coordinate {x:e} m, beyond the {MAX_COORDINATE:e} m supported"),
                    ));
                }
                Ok(SVector::from_iterator(p.iter().copied()))
            })
            .collect()
    }
}
