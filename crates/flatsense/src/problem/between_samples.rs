//! Problem 1's constraints between its samples: a plan checked on a grid some times finer
//! ([`FINE_REFINEMENT`] by default) than the half-step samples the solver constrains.

use super::{FEASIBILITY_TOLERANCE, Problem};
use crate::error::Error;
use crate::model::FlatSystem;
use crate::sensor::Sensor;
use crate::trajectory::Trajectory;

/// How many times finer than the constraint samples (the half steps `dT / 2`) the grid of a
/// plan's check is by default, and the grid on which the solver locates the maxima between the
/// samples.
pub const FINE_REFINEMENT: usize = 10;

/// The most samples a check grid may have (`--check-grid` beyond it is refused).
pub const MAX_CHECK_SAMPLES: usize = 1_000_000;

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
    /// `Err` naming `check_grid` unless a grid `grid` times finer than the half-step samples has
    /// between 2 and [`MAX_CHECK_SAMPLES`] samples.
    pub fn check_grid_size(&self, grid: usize) -> Result<(), Error> {
        let steps = self.horizon.samples() - 1;
        let samples = steps.checked_mul(grid).map(|s| s + 1);
        if grid == 0 || samples.is_none_or(|s| s > MAX_CHECK_SAMPLES) {
            let most = MAX_CHECK_SAMPLES.saturating_sub(1) / steps.max(1);
            let message = format!(
                "= {grid}: must be between 1 and {most} (a grid that many times finer than the {steps} half steps has at most {MAX_CHECK_SAMPLES} samples)"
            );
            return Err(Error::Invalid { field: "check_grid".into(), message });
        }
        Ok(())
    }

    /// The constraints of the plan with control points `points` on a grid `grid` times finer
    /// than the constraint samples (half-step samples `dT / (2 grid)` apart): what anyone can
    /// check a plan on, independently of how the solver enforced it between its samples.
    /// `Err` when `grid` is 0 or the grid would have more than [`MAX_CHECK_SAMPLES`] samples,
    /// or when the grid cannot be sampled (a flatness singularity between the samples).
    pub fn check_between_samples(&self, points: &[Vec<f64>], grid: usize) -> Result<BetweenSamples, Error> {
        self.check_grid_size(grid)?;
        let fine = self.refined(grid);
        let points = fine.control_points(points)?;
        let mut traj = Trajectory::<f64, N, K, NE>::new();
        fine.sampler().direct().sample(&fine.model, &points, &mut traj)?;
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
