//! Problem 1's constraints between its samples: a plan checked on a grid
//! [`FINE_REFINEMENT`] times finer than the half-step samples the solver constrains.

use super::{FEASIBILITY_TOLERANCE, Problem};
use crate::error::Error;
use crate::horizon::Horizon;
use crate::model::FlatSystem;
use crate::sensor::Sensor;
use crate::trajectory::Trajectory;

/// How many times finer than the constraint samples (the half steps `dT / 2`) the grid of
/// [`Problem::check_between_samples`] is.
pub const FINE_REFINEMENT: usize = 10;

/// The largest constraint violation of a plan on the fine grid.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BetweenSamples {
    /// the largest `g` on the fine grid, clamped at 0 (in the unit of the constrained quantity)
    #[serde(with = "crate::experiment::nan_as_null")]
    pub max_violation: f64,
    /// which constraint, at which time (`"bounds.input.omega upper at t = 9.93 s"`), empty when
    /// none is violated
    pub worst_constraint: String,
}

impl BetweenSamples {
    /// Whether the plan holds its constraints between the samples too (within
    /// [`FEASIBILITY_TOLERANCE`]).
    pub fn feasible(&self) -> bool {
        self.max_violation <= FEASIBILITY_TOLERANCE
    }
}

impl<M: FlatSystem<N, K, NE>, S: Sensor, const N: usize, const K: usize, const NE: usize> Problem<M, N, K, NE, S> {
    /// The constraints of the plan with control points `points` on a grid [`FINE_REFINEMENT`]
    /// times finer than the constraint samples: the optimiser sees the samples only, and can
    /// place a violation between them (a curve that turns back within a step, where the
    /// constant-speed law's `omega` is unbounded). `Err` when the fine grid cannot be sampled
    /// (a flatness singularity between the samples).
    pub fn check_between_samples(&self, points: &[Vec<f64>]) -> Result<BetweenSamples, Error> {
        let mut fine = self.clone();
        fine.horizon = Horizon::new(self.horizon.duration, self.horizon.step / FINE_REFINEMENT as f64);
        let points = fine.control_points(points)?;
        let mut traj = Trajectory::<f64, N, K, NE>::new();
        fine.sampler().sample(&fine.model, &points, &mut traj)?;
        let mut g = Vec::new();
        fine.constraints(&traj, &mut g);
        let (mut max_violation, mut worst_constraint) = (0.0, String::new());
        for (value, (kind, sample)) in g.iter().zip(fine.constraint_kinds()) {
            if *value > max_violation || value.is_nan() {
                max_violation = if value.is_nan() { f64::INFINITY } else { *value };
                worst_constraint = fine.constraint_label(kind, sample);
            }
        }
        Ok(BetweenSamples { max_violation, worst_constraint })
    }
}
