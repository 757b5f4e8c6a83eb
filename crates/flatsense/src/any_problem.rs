//! [`AnyProblem`]: letter Problem 1 for the robot a scenario names, chosen at run time. Each
//! method dispatches to the generic pipeline, monomorphised per robot (no `dyn` on the hot path).

use crate::error::Error;
use crate::experiment::{ExperimentSettings, PathResult, run_path};
use crate::gramian::Method;
use crate::model::{Car, PlanarQuadrotor, Unicycle};
use crate::online::{OnlineRun, OnlineSettings};
use crate::plan::{InitialGuess, PlanOutcome};
use crate::problem::{Evaluation, Problem};
use crate::scenario::{RobotConfig, Scenario};

/// A [`Problem`] for the robot chosen at run time (the scenario's `[robot]` table).
// Built once per run: boxing the larger variant would buy nothing.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
pub enum AnyProblem {
    /// letter Case A
    Unicycle(Problem<Unicycle, 3, 2, 4>),
    /// letter Case B
    PlanarQuadrotor(Problem<PlanarQuadrotor, 6, 2, 8>),
    /// the kinematic car
    Car(Problem<Car, 4, 2, 6>),
}

/// Runs `$body` with `$p` bound to the concrete [`Problem`] of an [`AnyProblem`], so that generic
/// code is monomorphised per robot.
#[macro_export]
macro_rules! with_problem {
    ($any:expr, |$p:ident| $body:expr) => {
        match $any {
            $crate::AnyProblem::Unicycle($p) => $body,
            $crate::AnyProblem::PlanarQuadrotor($p) => $body,
            $crate::AnyProblem::Car($p) => $body,
        }
    };
}

impl AnyProblem {
    /// Builds Problem 1 from a validated scenario (the robot its `[robot]` table names, through
    /// [`Problem::new`]).
    pub fn from_scenario(scenario: &Scenario) -> Result<Self, Error> {
        let (sensor, spec) = (scenario.sensor()?, scenario.problem_spec());
        Ok(match scenario.robot {
            RobotConfig::Unicycle => AnyProblem::Unicycle(Problem::new(Unicycle, sensor, spec)?),
            RobotConfig::PlanarQuadrotor { mass, inertia, gravity } => {
                AnyProblem::PlanarQuadrotor(Problem::new(PlanarQuadrotor { mass, inertia, gravity }, sensor, spec)?)
            }
            RobotConfig::Car { wheelbase } => AnyProblem::Car(Problem::new(Car { wheelbase }, sensor, spec)?),
        })
    }

    /// Evaluates a path given by all `L` control points (see [`Problem::evaluate`]).
    pub fn evaluate(&self, points: &[Vec<f64>]) -> Result<Evaluation, Error> {
        with_problem!(self, |p| p.evaluate(points))
    }

    /// Evaluates a path, checked on a grid `check_grid` times finer than the half-step samples
    /// (see [`Problem::evaluate_on_grid`]).
    pub fn evaluate_on_grid(&self, points: &[Vec<f64>], check_grid: usize) -> Result<Evaluation, Error> {
        with_problem!(self, |p| p.evaluate_on_grid(points, check_grid))
    }

    /// Plans with the scenario's NLopt settings from `guess` (see [`crate::plan::plan`]).
    pub fn plan(&self, method: Method, guess: InitialGuess<'_>) -> Result<PlanOutcome, Error> {
        with_problem!(self, |p| crate::plan::plan(p, method, guess))
    }

    /// Runs path `index` of the Monte-Carlo experiment (see [`crate::experiment::run_path`]).
    pub fn experiment_path(&self, settings: &ExperimentSettings, index: usize) -> PathResult {
        with_problem!(self, |p| run_path(p, settings, index))
    }

    /// Runs the plan with control points `offline` online and offline (see
    /// [`crate::online::run_online`]).
    pub fn online(&self, settings: &OnlineSettings, offline: &[Vec<f64>]) -> Result<OnlineRun, Error> {
        with_problem!(self, |p| crate::online::run_online(p, settings, &p.control_points(offline)?))
    }

    /// The number of control points of the spline.
    pub fn control_point_count(&self) -> usize {
        with_problem!(self, |p| p.spline.count())
    }

    /// The number of steps `N` of the horizon.
    pub fn steps(&self) -> usize {
        with_problem!(self, |p| p.horizon.steps)
    }
}
