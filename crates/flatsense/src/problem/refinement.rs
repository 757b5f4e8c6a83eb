//! Problem 1's bounds between its samples, as the solver enforces them: the local maxima of
//! every constrained quantity between the half-step samples, located on a grid
//! [`FINE_REFINEMENT`] times finer and then by golden-section search, and the constraint rows at
//! instants ([`BetweenRow`]) that a refinement round adds where they exceed their bounds.

use super::between_samples::FINE_REFINEMENT;
use super::{ConstraintKind, FEASIBILITY_TOLERANCE, Problem};
use crate::Real;
use crate::error::Error;
use crate::model::FlatSystem;
use crate::sensor::Sensor;
use crate::trajectory::{InstantState, Sampler, Trajectory, TrajectoryError};
use nalgebra::SVector;

/// A bound of Problem 1 at a point of the curve between the half-step samples: the constraint
/// `g <= 0` of `kind` at curve parameter `parameter` (a fixed time under the uniform law, a fixed
/// point of the curve under the constant-speed law, where every state and input depends on the
/// point alone).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BetweenRow {
    /// which bound
    pub kind: ConstraintKind,
    /// the curve parameter `s`
    pub parameter: f64,
    /// when the plan it was located on reached it, s (for messages)
    pub time: f64,
}

/// The local maxima of the constrained quantities between the samples of one plan.
#[derive(Debug, Clone, PartialEq)]
pub struct LocatedMaxima {
    /// every located local maximum that exceeds [`FEASIBILITY_TOLERANCE`], with its `g`, the
    /// largest first
    pub violated: Vec<(BetweenRow, f64)>,
    /// the points of the finer grid next to each violated maximum (a refinement constrains them
    /// too)
    pub neighbours: Vec<BetweenRow>,
    /// the largest `g` between the samples, clamped at 0 (infinite where a maximum could not be
    /// evaluated)
    pub max_violation: f64,
    /// the bound and instant of `max_violation` (empty when none is violated)
    pub worst_constraint: String,
}

/// The fine points on either side of a violated maximum that get rows with it.
const NEIGHBOURS: usize = 2;

/// The most interpolation steps per local maximum.
const MAXIMUM_STEPS: usize = 40;

/// A maximum is located once its bracket has shrunk to this share of its width.
const BRACKET_SHARE: f64 = 1e-4;

/// The work memory of [`Problem::locate_between_samples`]: the sampler of the finer grid, its
/// trajectory and the values of one bound on it (build with [`Problem::fine_grid`]).
#[derive(Debug, Clone)]
pub struct FineGrid<const N: usize, const K: usize, const NE: usize> {
    sampler: Sampler,
    trajectory: Trajectory<f64, N, K, NE>,
    values: Vec<f64>,
    states: Vec<InstantState<f64, N, K>>,
}

impl<M: FlatSystem<N, K, NE>, S: Sensor, const N: usize, const K: usize, const NE: usize> Problem<M, N, K, NE, S> {
    /// The bounds a plan must hold at every instant, one per quantity and side: the kinds of
    /// the rows at one sample (the curve length is not a function of time).
    pub fn instant_kinds(&self) -> Vec<ConstraintKind> {
        self.constraint_kinds().into_iter().take_while(|k| k.1 == 0).map(|k| k.0).collect()
    }

    /// `g` of each row of `rows` for the curve with control points `points`, handed to `sink` in
    /// order: the bound of [`Problem::constraint_at`] at the row's instant, with the same
    /// derivatives. `reference` is `sampler`'s trajectory of the same points (any scalar).
    pub fn between_rows<T: Real, R: Real>(
        &self,
        sampler: &Sampler,
        points: &[SVector<T, K>],
        reference: &Trajectory<R, N, K, NE>,
        rows: &[BetweenRow],
        mut sink: impl FnMut(T),
    ) -> Result<(), TrajectoryError> {
        if rows.is_empty() {
            return Ok(());
        }
        let parameters: Vec<f64> = rows.iter().map(|r| r.parameter).collect();
        let mut states = Vec::with_capacity(rows.len());
        sampler.states_at(&self.model, points, reference, &parameters, &mut states)?;
        for (row, at) in rows.iter().zip(&states) {
            sink(self.bound(row.kind, quantity(row.kind, at)));
        }
        Ok(())
    }

    /// A readable name of a row between the samples (`"bounds.input.omega upper at t = 9.937 s
    /// (between samples)"`).
    pub fn between_label(&self, row: &BetweenRow) -> String {
        format!("{} at t = {:.3} s (between samples)", self.constraint_name(row.kind), row.time)
    }

    /// The work memory of [`Self::locate_between_samples`] for this problem: a sampler of the
    /// grid [`FINE_REFINEMENT`] times finer than the half-step samples and its trajectory
    /// (allocate once, locate many times).
    pub fn fine_grid(&self) -> FineGrid<N, K, NE> {
        let horizon = self.refined(FINE_REFINEMENT).horizon;
        FineGrid {
            sampler: Sampler::new(self.spline.clone(), self.law, horizon, NE / K).direct(),
            trajectory: Trajectory::new(),
            values: Vec::new(),
            states: Vec::new(),
        }
    }

    /// Locates the local maxima between the samples of every constrained quantity of the curve
    /// with control points `points`: sampled on a grid [`FINE_REFINEMENT`] times finer than the
    /// half-step samples (`grid`, from [`Self::fine_grid`]), each local maximum of the grid whose
    /// parabola through it and its neighbours, widened by their second difference, reaches the
    /// bound is located by safeguarded parabolic interpolation between its two neighbours.
    /// `Err` when the finer grid cannot be sampled (a flatness singularity between the samples).
    pub fn locate_between_samples(
        &self,
        grid: &mut FineGrid<N, K, NE>,
        points: &[SVector<f64, K>],
    ) -> Result<LocatedMaxima, Error> {
        let FineGrid { sampler, trajectory: traj, values: g, states } = grid;
        sampler.sample(&self.model, points, traj)?;
        let n = traj.len();
        let mut found = LocatedMaxima {
            violated: Vec::new(),
            neighbours: Vec::new(),
            max_violation: 0.0,
            worst_constraint: String::new(),
        };
        for kind in self.instant_kinds() {
            g.clear();
            g.extend((0..n).map(|i| self.constraint_at(traj, kind, i)));
            for i in 1..n.saturating_sub(1) {
                let (before, at, after) = (g[i - 1], g[i], g[i + 1]);
                if !(at >= before && at >= after) {
                    continue;
                }
                let curvature = before - 2.0 * at + after;
                let vertex = if curvature < 0.0 { at - (after - before).powi(2) / (8.0 * curvature) } else { at };
                if vertex + curvature.abs() <= 0.0 && !at.is_nan() {
                    continue;
                }
                let s = |j: usize| traj.jets.s[j];
                let mut value_at = |parameter: f64| -> f64 {
                    match sampler.states_at(&self.model, points, &*traj, &[parameter], states) {
                        Ok(()) => self.bound(kind, quantity(kind, &states[0])),
                        Err(_) => f64::INFINITY,
                    }
                };
                let (parameter, value) = maximum(&mut value_at, (s(i - 1), before), (s(i), at), (s(i + 1), after));
                let row = BetweenRow { kind, parameter, time: sampler.time_at(points, parameter) };
                if value > found.max_violation || value.is_nan() {
                    found.max_violation = if value.is_nan() { f64::INFINITY } else { value };
                    found.worst_constraint = self.between_label(&row);
                }
                if value > FEASIBILITY_TOLERANCE && value.is_finite() {
                    found.violated.push((row, value));
                    // where a bound is active along an arc, a row at the maximum alone moves it
                    // to either side: the fine points next to it get rows too
                    for j in i.saturating_sub(NEIGHBOURS)..(i + NEIGHBOURS + 1).min(n) {
                        if j != i && j % FINE_REFINEMENT != 0 {
                            let row = BetweenRow { kind, parameter: s(j), time: sampler.horizon().time(j) };
                            found.neighbours.push(row);
                        }
                    }
                }
            }
        }
        found.violated.sort_by(|a, b| b.1.total_cmp(&a.1));
        Ok(found)
    }

    /// The same problem sampled `grid` times finer (half-step samples `dT / (2 grid)` apart).
    pub(super) fn refined(&self, grid: usize) -> Self {
        let mut fine = self.clone();
        fine.horizon = crate::horizon::Horizon::new(self.horizon.duration, self.horizon.step / grid as f64);
        fine
    }
}

/// The value a row of `kind` bounds at an instant.
fn quantity<T: Real, const N: usize, const K: usize>(kind: ConstraintKind, at: &InstantState<T, N, K>) -> T {
    match kind {
        ConstraintKind::StateLower(c) | ConstraintKind::StateUpper(c) => at.state[c],
        ConstraintKind::InputLower(c) | ConstraintKind::InputUpper(c) => at.input[c],
        ConstraintKind::Singularity => at.margin,
        ConstraintKind::CurveLength | ConstraintKind::ParametricSpeed(_) => T::cst(f64::NAN),
    }
}

/// The largest value of `f` in the bracket `a < c < b` with `f(c) >= f(a), f(b)`, with its
/// argument: successive parabolic interpolation, a golden-section step into the larger part
/// whenever the parabola's vertex falls outside the bracket or next to `c`, until the bracket
/// has shrunk to [`BRACKET_SHARE`] of its width (the value is then that of the maximum to far
/// below any tolerance: the quantity is flat there).
fn maximum(f: &mut impl FnMut(f64) -> f64, a: (f64, f64), c: (f64, f64), b: (f64, f64)) -> (f64, f64) {
    let golden = 0.5 * (3.0 - 5f64.sqrt());
    let (mut a, mut c, mut b) = (a, c, b);
    let width = b.0 - a.0;
    for _ in 0..MAXIMUM_STEPS {
        if b.0 - a.0 <= BRACKET_SHARE * width || c.1.is_nan() {
            break;
        }
        let (left, right) = (c.0 - a.0, b.0 - c.0);
        // the vertex of the parabola through the three points
        let p = left * left * (c.1 - b.1) - right * right * (c.1 - a.1);
        let q = left * (c.1 - b.1) + right * (c.1 - a.1);
        let step = if q != 0.0 { 0.5 * p / q } else { f64::NAN };
        let near = 0.01 * (b.0 - a.0);
        let u = if step.is_finite() && c.0 - step > a.0 + near && c.0 - step < b.0 - near && step.abs() > near {
            c.0 - step
        } else if right > left {
            c.0 + golden * right
        } else {
            c.0 - golden * left
        };
        let fu = (u, f(u));
        if fu.1 >= c.1 || fu.1.is_nan() {
            if u < c.0 {
                b = c;
            } else {
                a = c;
            }
            c = fu;
        } else if u < c.0 {
            a = fu;
        } else {
            b = fu;
        }
    }
    c
}
