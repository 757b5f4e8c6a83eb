//! The rows of an [`Evaluator`] at instants between the half-step samples: refinement adds them
//! where a plan exceeds a bound between its samples ([`Problem::locate_between_samples`]).

use super::Evaluator;
use crate::error::Error;
use crate::model::FlatSystem;
use crate::plan::nlp::Refinement;
use crate::problem::{BetweenRow, Problem};
use crate::real::Grad;
use crate::sensor::Sensor;
use crate::trajectory::{Sampler, Trajectory};
use nalgebra::SVector;

/// The most rows one refinement adds (the most violated first).
const ROWS_PER_REFINEMENT: usize = 32;

impl<M: FlatSystem<N, K, NE>, S: Sensor, const N: usize, const K: usize, const NE: usize>
    Evaluator<'_, M, N, K, NE, S>
{
    /// Checks the plan of decision vector `x` between its samples
    /// ([`Problem::locate_between_samples`]) and adds a row at every located maximum that
    /// exceeds its bound and at the points of the finer grid next to it (at most
    /// [`ROWS_PER_REFINEMENT`], the most violated maxima first; a row already held is not added
    /// twice). What is found is the largest violation between the samples, which
    /// bound where, and how many rows were added; a plan whose finer grid cannot be sampled has
    /// an infinite violation and no row.
    pub fn refine(&mut self, x: &[f64]) -> Refinement {
        // the rows change: the values kept from the last evaluation no longer fit
        self.valued = None;
        let problem = self.problem;
        self.decision.control_points(problem, x, &mut self.points);
        let grid = self.fine.get_or_insert_with(|| problem.fine_grid());
        let located = match problem.locate_between_samples(grid, &self.points) {
            Ok(located) => located,
            Err(e) => return Refinement { violation: f64::INFINITY, added: 0, worst: e.to_string() },
        };
        let before = self.between.len();
        let maxima = located.violated.iter().map(|v| &v.0).take(ROWS_PER_REFINEMENT);
        for row in maxima.chain(&located.neighbours).take(ROWS_PER_REFINEMENT) {
            if !self.between.contains(row) {
                self.between.push(*row);
            }
        }
        Refinement {
            violation: located.max_violation,
            added: self.between.len() - before,
            worst: located.worst_constraint,
        }
    }

    /// The rows between the samples that refinements added.
    pub fn between_rows(&self) -> &[BetweenRow] {
        &self.between
    }
}

/// The dual values of the rows of `selected` (constraint indices) that are rows between the
/// samples (index `first` onwards), as `(index, g)`.
pub(super) fn selected<M, S, const W: usize, const N: usize, const K: usize, const NE: usize>(
    problem: &Problem<M, N, K, NE, S>,
    sampler: &Sampler,
    points: &[SVector<Grad<W>, K>],
    reference: &Trajectory<f64, N, K, NE>,
    between: &[BetweenRow],
    selected: &[usize],
    first: usize,
) -> Result<Vec<(usize, Grad<W>)>, Error>
where
    M: FlatSystem<N, K, NE>,
    S: Sensor,
{
    let indices: Vec<usize> = selected.iter().copied().filter(|&i| i >= first).collect();
    let rows: Vec<BetweenRow> = indices.iter().map(|&i| between[i - first]).collect();
    let mut values = Vec::with_capacity(rows.len());
    problem.between_rows(sampler, points, reference, &rows, |g| values.push(g))?;
    Ok(indices.into_iter().zip(values).collect())
}
