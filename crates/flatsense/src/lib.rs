//! # flatsense — active sensing for differentially flat systems
//!
//! flatsense plans the motion of a differentially flat robot so that its on-board estimator
//! learns its state as well as possible. It implements the letter "Active Sensing Control for
//! Differentially Flat Systems" (*the letter*) and its baseline, Salaris et al., T-RO 2019.
//!
//! The flat outputs (for both shipped robots: the planar position) follow a clamped B-spline
//! whose control points are the decision variables ([`spline`]). A timing law ([`timing`]) turns
//! the curve into flat jets at the sample times; the flatness maps of a [`model::FlatSystem`] turn
//! the jets into states and inputs ([`trajectory`]). The information of the path is the
//! Constructibility Gramian `G_c(-inf, t_f)` (letter eq. 3 and 6), computed either exactly by
//! integrating the information ODE of the original system (method `as`, [`gramian::sensitivity`])
//! or through the Brunovsky form of the flat system (letter Prop. 3, eq. 21, method `as-fl`, and
//! two variants, [`gramian::brunovsky`]). The objective is the mu-norm of the Gramian, a smooth
//! lower bound of its smallest eigenvalue ([`objective`]).
//!
//! Every model map is written once, generic over the scalar type ([`Real`]), so that `f64` and
//! dual numbers (num-dual) run the same code and every Jacobian and gradient is exact.
//!
//! # Quick start
//!
//! ```
//! use flatsense::{AnyProblem, InitialGuess, Method, Scenario, Status};
//!
//! # fn main() -> Result<(), flatsense::Error> {
//! // the letter's Case A: a unicycle ranging two markers (scenarios/unicycle.toml)
//! let scenario = Scenario::load("unicycle")?;
//! let problem = AnyProblem::from_scenario(&scenario)?;
//! // maximise the mu-norm of the AS-FL Gramian (letter eq. 21) from a seeded random path
//! let plan = problem.plan(Method::AsFl, InitialGuess::Random { seed: 1, index: 0 })?;
//! println!("{} after {} evaluations: lambda_min {:.1}, exact {:.1}",
//!     plan.status, plan.evaluations, plan.lambda_min, plan.lambda_min_as);
//! // the plan evaluated with every Gramian method, and checked against every constraint
//! let evaluation = problem.evaluate(&plan.control_points)?;
//! assert!(evaluation.feasible && plan.status != Status::Infeasible);
//! # Ok(())
//! # }
//! ```
//!
//! The crate root re-exports what that takes; the modules hold the pipeline's stages, each
//! usable on its own (docs/design.md section 2): [`scenario`] -> [`model`] and [`sensor`] ->
//! [`spline`] -> [`timing`] -> [`trajectory`] -> [`gramian`] and [`objective`] -> [`problem`]
//! -> [`plan`] -> [`estimate`] -> [`experiment`].
#![warn(missing_docs)]

mod any_problem;
pub mod error;
pub mod estimate;
pub mod experiment;
pub mod gramian;
pub mod horizon;
pub mod linalg;
pub mod model;
pub mod objective;
pub mod online;
pub mod plan;
pub mod problem;
pub mod real;
pub mod scenario;
pub mod sensor;
pub mod spline;
mod tangent;
mod taylor;
pub mod timing;
pub mod trajectory;

pub use any_problem::AnyProblem;
pub use error::Error;
pub use gramian::Method;
pub use model::{Car, FlatSystem, PlanarQuadrotor, Unicycle};
pub use plan::{InitialGuess, PlanOutcome, Status};
pub use problem::{Problem, ProblemSpec};
pub use real::Real;
pub use scenario::Scenario;
pub use sensor::{BearingSensor, BuiltinSensor, Noise, NoiseCovariance, PositionSensor, RangeSensor, Sensor};
