//! The shipped example paths as sampled trajectories, for the unit tests of the estimators.

use crate::AnyProblem;
use crate::model::{PlanarQuadrotor, Unicycle};
use crate::problem::Problem;
use crate::scenario::Scenario;
use crate::trajectory::Trajectory;
use nalgebra::SVector;

/// The built-in scenario `name`'s problem and the example path of `plan_json` sampled on it.
fn example<const N: usize, const NE: usize, M>(
    problem: Problem<M, N, 2, NE>,
    plan_json: &str,
) -> (Problem<M, N, 2, NE>, Trajectory<f64, N, 2, NE>)
where
    M: crate::model::FlatSystem<N, 2, NE>,
{
    let plan: serde_json::Value = serde_json::from_str(plan_json).expect("the example plan is JSON");
    let path: Vec<[f64; 2]> = serde_json::from_value(plan["control_points"].clone()).expect("control points");
    let points: Vec<_> = path.iter().map(|p| SVector::from(*p)).collect();
    let mut traj = Trajectory::new();
    problem.sampler().sample(&problem.model, &points, &mut traj).expect("feasible path");
    (problem, traj)
}

/// The unicycle scenario and its feasible example path (`scenarios/unicycle-example-plan.json`).
pub(crate) fn unicycle_example() -> (Problem<Unicycle, 3, 2, 4>, Trajectory<f64, 3, 2, 4>) {
    let scenario = Scenario::load("unicycle").expect("built-in scenario");
    let Ok(AnyProblem::Unicycle(problem)) = AnyProblem::from_scenario(&scenario) else {
        panic!("the unicycle scenario builds a unicycle problem")
    };
    example(problem, include_str!("../../../../scenarios/unicycle-example-plan.json"))
}

/// The quadrotor scenario and its feasible example path (`scenarios/quadrotor-example-plan.json`).
pub(crate) fn quadrotor_example() -> (Problem<PlanarQuadrotor, 6, 2, 8>, Trajectory<f64, 6, 2, 8>) {
    let scenario = Scenario::load("quadrotor").expect("built-in scenario");
    let Ok(AnyProblem::PlanarQuadrotor(problem)) = AnyProblem::from_scenario(&scenario) else {
        panic!("the quadrotor scenario builds a quadrotor problem")
    };
    example(problem, include_str!("../../../../scenarios/quadrotor-example-plan.json"))
}
