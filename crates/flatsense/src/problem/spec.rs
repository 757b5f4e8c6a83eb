//! What fixes letter Problem 1 besides the model and the sensor: the priors, the bounds by
//! component name, the spline, the timing law, the horizon, the objective's exponent, and the
//! settings of the solver and of the random paths (the scenario file's tables).

use crate::timing::TimingLaw;
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The specification of Problem 1 for a given model and sensor ([`super::Problem::new`]).
#[derive(Debug, Clone, PartialEq)]
pub struct ProblemSpec {
    /// nominal initial state `q0`, one entry per state component (state units)
    pub initial_state: Vec<f64>,
    /// prior covariance `P0` of the initial estimate, `n x n` (squared state units)
    pub initial_covariance: DMatrix<f64>,
    /// prior variances of the extended states absent from `q`, one each
    pub extended_prior_variances: Vec<f64>,
    /// `[lower, upper]` per state component name (component units); absent: unbounded
    pub state_bounds: BTreeMap<String, [f64; 2]>,
    /// `[lower, upper]` per input component name (component units); absent: unbounded
    pub input_bounds: BTreeMap<String, [f64; 2]>,
    /// minimum of the model's singularity margin along the path (its unit)
    pub singularity_margin: f64,
    /// B-spline degree `alpha`
    pub spline_degree: usize,
    /// number of control points `L`
    pub control_points: usize,
    /// the timing law
    pub timing: TimingLaw,
    /// horizon duration `T`, s
    pub duration: f64,
    /// sampling step `dT`, s (it divides `T`)
    pub step: f64,
    /// exponent `mu` of the mu-norm
    pub mu: f64,
    /// the solver settings
    pub solver: SolverConfig,
    /// the random-path settings (the baseline and the initial guesses)
    pub random: RandomConfig,
}

/// Settings of the constrained NLP solver (docs/design.md sec. 6 and 10).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SolverConfig {
    /// NLopt algorithm, default `slsqp`.
    pub algorithm: Algorithm,
    /// Relative tolerance on the objective (no unit), default 1e-6.
    pub ftol_rel: f64,
    /// Relative tolerance on the control points (no unit), default 1e-4.
    pub xtol_rel: f64,
    /// Most objective evaluations of one solve, every screening round and fallback run together
    /// (count), default 1000; read it with
    /// [`SolverConfig::evaluation_limit`].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_evaluations: Option<usize>,
    /// The former name of `max_evaluations` (the count was always of objective evaluations),
    /// accepted as an alias; giving both is an error.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_iterations: Option<usize>,
    /// Wall-time limit of one solve, every round and run together (s), default 10.
    pub max_seconds: f64,
    /// Tolerance on each constraint (unit of the constrained quantity), default 1e-7: NLopt counts
    /// a point feasible within it (and tests convergence only at feasible points).
    pub constraint_tolerance: f64,
    /// How the constraint rows (one per constraint and sample) reach the solver, default
    /// `screened`.
    pub constraint_rows: ConstraintRows,
    /// Consecutive samples per block of `constraint_rows = "blocks"` (count), default 5.
    pub block_samples: usize,
    /// Consecutive samples per block of a state-box quantity (count), default `block_samples`:
    /// a slowly varying position can take longer blocks, fewer rows for SLSQP's least squares.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub state_block_samples: Option<usize>,
    /// Whether a run that ends within 0.1 % of its start gets the fallback runs (on: solves from
    /// a random start, where such a run has stalled; off: replans warm-started next to an
    /// optimum, where it has converged). Not a scenario key.
    #[serde(skip)]
    pub rescue_stalls: bool,
}

/// Default of `solver.max_evaluations` (count).
pub const DEFAULT_MAX_EVALUATIONS: usize = 1000;

impl SolverConfig {
    /// The limit on objective evaluations: `max_evaluations`, else its alias `max_iterations`,
    /// else [`DEFAULT_MAX_EVALUATIONS`].
    pub fn evaluation_limit(&self) -> usize {
        self.max_evaluations.or(self.max_iterations).unwrap_or(DEFAULT_MAX_EVALUATIONS)
    }

    /// The same settings with the evaluation limit under its one name, `max_evaluations`.
    pub fn resolved(&self) -> Self {
        Self { max_evaluations: Some(self.evaluation_limit()), max_iterations: None, ..self.clone() }
    }
}

impl Default for SolverConfig {
    fn default() -> Self {
        Self {
            algorithm: Algorithm::default(),
            ftol_rel: 1e-6,
            xtol_rel: 1e-4,
            max_evaluations: None,
            max_iterations: None,
            max_seconds: 10.0,
            constraint_tolerance: 1e-7,
            constraint_rows: ConstraintRows::default(),
            block_samples: 5,
            state_block_samples: None,
            rescue_stalls: true,
        }
    }
}

/// How Problem 1's constraint rows (one per constraint and half-step sample, ~1800) reach the
/// solver (docs/decisions.md, "Constraint rows").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ConstraintRows {
    /// Only the rows near activity, grown in rounds until the left-out ones hold (default).
    #[default]
    Screened,
    /// Every row.
    All,
    /// One row per constraint and block of `block_samples` consecutive samples: the block's
    /// largest value (the same feasible set, piecewise smooth).
    Blocks,
}

/// NLopt's gradient-based constrained algorithms (docs/design.md sec. 10).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Algorithm {
    /// Sequential least squares programming (default).
    #[default]
    Slsqp,
    /// Method of moving asymptotes.
    Mma,
    /// Conservative convex separable quadratic approximations.
    Ccsaq,
    /// Augmented Lagrangian.
    Auglag,
}

/// The random-path generator: the baseline and the initial guess (docs/design.md sec. 6).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RandomConfig {
    /// Standard deviation of the random-walk step of the free control points (m), default 3.
    pub step: f64,
    /// Draws tried before giving up on a feasible path (count), default 20000.
    pub max_attempts: usize,
}

impl Default for RandomConfig {
    fn default() -> Self {
        Self { step: 3.0, max_attempts: 20_000 }
    }
}
