//! The reverse-mode objective gradients (adjoint of the information ODE for `as`, reverse
//! quadrature for `as-fl*`, `Problem::objective_gradient`) equal forward-mode automatic
//! differentiation through the whole Gramian computation, for every shipped scenario (each robot,
//! each sensor) and every method, on
//! seeded random feasible paths. The quadrotor's uniform law puts its knots (t = 2.5, 5, 7.5 s) on
//! samples, so the left limits of the inputs are exercised too.

use flatsense::AnyProblem;
use flatsense::gramian::{CoefficientSensitivities, Method};
use flatsense::model::FlatSystem;
use flatsense::objective::spectrum_with_gradient;
use flatsense::plan::Decision;
use flatsense::plan::random::{path_rng, random_feasible};
use flatsense::problem::Problem;
use flatsense::real::{Grad, unit};
use flatsense::scenario::Scenario;
use flatsense::trajectory::Trajectory;
use flatsense::with_problem;

/// Width of the dual numbers (at least the decision vector's length: 8 unicycle, 10 quadrotor and
/// car).
const W: usize = 10;

fn compare<M, const N: usize, const K: usize, const NE: usize>(
    name: &str,
    problem: &Problem<M, N, K, NE>,
    scenario: &Scenario,
) where
    M: FlatSystem<N, K, NE>,
{
    let decision = Decision::new(problem);
    assert!(decision.len() <= W, "{name}: {} decision variables exceed the dual width", decision.len());
    let mut sampler = problem.sampler();
    let mut work = CoefficientSensitivities::default();
    let mut worst: f64 = 0.0;
    for index in 0..4 {
        let x = random_feasible(problem, &decision, &scenario.random, &mut path_rng(7, index)).unwrap();
        let xd: Vec<Grad<W>> = x.iter().enumerate().map(|(i, &v)| unit::<W>(v, i)).collect();
        let mut points = Vec::new();
        decision.control_points(problem, &xd, &mut points);
        let mut traj = Trajectory::new();
        sampler.sample(&problem.model, &points, &mut traj).unwrap();
        for method in Method::ALL {
            let forward = problem.gramian(method, &traj).unwrap();
            let (s_forward, g_forward) = spectrum_with_gradient(&forward, problem.mu).unwrap();
            let (s_reverse, g_reverse) = problem.objective_gradient(method, &traj, &mut work).unwrap();
            let scale = g_forward.norm();
            assert!(scale > 0.0 && scale.is_finite(), "{name} {method}: degenerate gradient {g_forward}");
            // the two computations round differently (the adjoint integrates in f64, the forward
            // pass in dual numbers): the mu-norm, dominated by the small eigenvalues, and its
            // gradient carry about eps * cond(G) of relative rounding (cond ~1e7-1e8 on the
            // quadrotor's random paths)
            let eigenvalues = nalgebra::DMatrix::from_fn(N, N, |i, k| forward[(i, k)].re).symmetric_eigenvalues();
            let condition = (eigenvalues.max() / eigenvalues.min()).max(1.0);
            let error = (g_reverse - g_forward).norm() / scale;
            assert!(
                error < 1e-9_f64.max(10.0 * f64::EPSILON * condition),
                "{name} {method} path {index}: reverse gradient {g_reverse} differs from forward {g_forward} \
                 (relative {error:.2e})"
            );
            let value_error = (s_reverse.mu_norm - s_forward.mu_norm).abs() / s_forward.mu_norm;
            assert!(
                value_error < 1e-12_f64.max(10.0 * f64::EPSILON * condition),
                "{name} {method}: mu-norm {} vs {} (cond(G) = {condition:.2e})",
                s_reverse.mu_norm,
                s_forward.mu_norm
            );
            worst = worst.max(error);
        }
    }
    println!("{name}: worst relative difference reverse vs forward gradient {worst:.2e}");
}

#[test]
fn reverse_gradients_equal_forward_mode() {
    for name in flatsense::scenario::BUILTIN_NAMES {
        let scenario = Scenario::load(name).unwrap();
        let problem = AnyProblem::from_scenario(&scenario).unwrap();
        with_problem!(&problem, |p| compare(name, p, &scenario));
    }
}
