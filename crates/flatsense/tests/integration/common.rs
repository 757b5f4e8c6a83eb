//! Helpers shared by the integration tests: seeded draws, central finite differences, the shipped
//! scenarios' problems and hand-made feasible paths, an RK4 step of the dynamics.

use flatsense::AnyProblem;
use flatsense::Real;
use flatsense::model::{Car, FlatSystem, PlanarQuadrotor, Unicycle};
use flatsense::problem::Problem;
use flatsense::scenario::Scenario;
use nalgebra::{SMatrix, SVector};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;

/// A seeded generator (same seed, same draws).
pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// A uniform draw in `[lo, hi)`.
pub fn uniform(rng: &mut ChaCha8Rng, lo: f64, hi: f64) -> f64 {
    rng.random_range(lo..hi)
}

/// A unicycle flat state `eta = (x, y, x', y')` with speed in `[0.2, 4]` m/s.
pub fn unicycle_eta(r: &mut ChaCha8Rng) -> SVector<f64, 4> {
    let (speed, heading) = (uniform(r, 0.2, 4.0), uniform(r, -PI, PI));
    SVector::from([uniform(r, 0.0, 15.0), uniform(r, 0.0, 15.0), speed * heading.cos(), speed * heading.sin()])
}

/// A unicycle extended state `(x, y, theta, v)` with `theta` inside `(-pi, pi)` and `v > 0`.
pub fn unicycle_extended(r: &mut ChaCha8Rng) -> SVector<f64, 4> {
    SVector::from([uniform(r, 0.0, 15.0), uniform(r, 0.0, 15.0), uniform(r, -3.1, 3.1), uniform(r, 0.2, 4.0)])
}

/// A quadrotor flat state (position, velocity, acceleration, jerk) with `y'' + g > 0`.
pub fn quadrotor_eta(r: &mut ChaCha8Rng) -> SVector<f64, 8> {
    SVector::from([
        uniform(r, 0.0, 15.0),
        uniform(r, 0.0, 15.0),
        uniform(r, -3.0, 3.0),
        uniform(r, -3.0, 3.0),
        uniform(r, -4.0, 4.0),
        uniform(r, -4.0, 4.0),
        uniform(r, -3.0, 3.0),
        uniform(r, -3.0, 3.0),
    ])
}

/// A quadrotor extended state `(x, y, x', y', theta, omega, f, f')` with `f > 0`.
pub fn quadrotor_extended(r: &mut ChaCha8Rng) -> SVector<f64, 8> {
    SVector::from([
        uniform(r, 0.0, 15.0),
        uniform(r, 0.0, 15.0),
        uniform(r, -3.0, 3.0),
        uniform(r, -3.0, 3.0),
        uniform(r, -3.1, 3.1),
        uniform(r, -2.0, 2.0),
        uniform(r, 2.0, 8.0),
        uniform(r, -3.0, 3.0),
    ])
}

/// A car flat state `(x, y, x', y', x'', y'')` with speed in `[0.3, 2]` m/s and a curvature
/// within the steering range (`|phi| < 1.2 rad`).
pub fn car_eta(r: &mut ChaCha8Rng) -> SVector<f64, 6> {
    let (speed, heading) = (uniform(r, 0.3, 2.0), uniform(r, -PI, PI));
    let (s, c) = heading.sin_cos();
    let (along, curvature) = (uniform(r, -1.0, 1.0), uniform(r, -1.5, 1.5));
    // xi'' = a (c, s) + v^2 k (-s, c)
    let turn = speed * speed * curvature;
    SVector::from([
        uniform(r, 0.0, 15.0),
        uniform(r, 0.0, 15.0),
        speed * c,
        speed * s,
        along * c - turn * s,
        along * s + turn * c,
    ])
}

/// A car extended state `(x, y, theta, phi, v, a)` with `|phi| < 1.2 rad` and `v > 0`.
pub fn car_extended(r: &mut ChaCha8Rng) -> SVector<f64, 6> {
    SVector::from([
        uniform(r, 0.0, 15.0),
        uniform(r, 0.0, 15.0),
        uniform(r, -3.1, 3.1),
        uniform(r, -1.2, 1.2),
        uniform(r, 0.3, 2.0),
        uniform(r, -1.0, 1.0),
    ])
}

/// Central differences of `f` at `x`: column `j` is `(f(x + h_j e_j) - f(x - h_j e_j)) / (2 h_j)`
/// with `h_j = h max(1, |x_j|)`.
pub fn central_jacobian<const A: usize, const B: usize>(
    f: impl Fn(&SVector<f64, A>) -> SVector<f64, B>,
    x: &SVector<f64, A>,
    h: f64,
) -> SMatrix<f64, B, A> {
    let mut out = SMatrix::<f64, B, A>::zeros();
    for j in 0..A {
        let step = h * x[j].abs().max(1.0);
        let (mut plus, mut minus) = (*x, *x);
        plus[j] += step;
        minus[j] -= step;
        out.set_column(j, &((f(&plus) - f(&minus)) / (2.0 * step)));
    }
    out
}

/// `||a - b||_F / ||b||_F`.
pub fn relative_difference<const R: usize, const C: usize>(a: &SMatrix<f64, R, C>, b: &SMatrix<f64, R, C>) -> f64 {
    (a - b).norm() / b.norm()
}

/// The shipped unicycle scenario's problem (letter Case A).
pub fn unicycle_problem() -> Problem<Unicycle, 3, 2, 4> {
    match AnyProblem::from_scenario(&Scenario::load("unicycle").expect("shipped scenario")).expect("valid") {
        AnyProblem::Unicycle(p) => p,
        _ => panic!("the unicycle scenario builds a unicycle"),
    }
}

/// The shipped quadrotor scenario's problem (letter Case B).
pub fn quadrotor_problem() -> Problem<PlanarQuadrotor, 6, 2, 8> {
    match AnyProblem::from_scenario(&Scenario::load("quadrotor").expect("shipped scenario")).expect("valid") {
        AnyProblem::PlanarQuadrotor(p) => p,
        _ => panic!("the quadrotor scenario builds a quadrotor"),
    }
}

/// The shipped car scenario's problem.
pub fn car_problem() -> Problem<Car, 4, 2, 6> {
    match AnyProblem::from_scenario(&Scenario::load("car").expect("shipped scenario")).expect("valid") {
        AnyProblem::Car(p) => p,
        _ => panic!("the car scenario builds a car"),
    }
}

/// The shipped bearing scenario's problem (the unicycle seeing two markers).
pub fn unicycle_bearing_problem() -> Problem<Unicycle, 3, 2, 4> {
    match AnyProblem::from_scenario(&Scenario::load("unicycle-bearing").expect("shipped scenario")).expect("valid") {
        AnyProblem::Unicycle(p) => p,
        _ => panic!("the bearing scenario builds a unicycle"),
    }
}

/// The shipped position-sensor scenario's problem (the quadrotor).
pub fn quadrotor_position_problem() -> Problem<PlanarQuadrotor, 6, 2, 8> {
    match AnyProblem::from_scenario(&Scenario::load("quadrotor-position").expect("shipped scenario")).expect("valid") {
        AnyProblem::PlanarQuadrotor(p) => p,
        _ => panic!("the position scenario builds a quadrotor"),
    }
}

/// The control points of the seeded random feasible start `index` of `problem` (the planner's
/// initial guess), for robots without a hand-made test path.
pub fn random_start<M, const N: usize, const K: usize, const NE: usize>(
    problem: &Problem<M, N, K, NE>,
    index: u64,
) -> Vec<SVector<f64, K>>
where
    M: FlatSystem<N, K, NE>,
{
    let x = flatsense::plan::initial_decision(problem, flatsense::InitialGuess::Random { seed: 1, index })
        .expect("a random feasible start");
    flatsense::plan::Evaluator::new(problem, flatsense::Method::As).control_points(&x)
}

/// A feasible unicycle path from `q0 = (14, 1, -pi)`: `P1` is the start, `P2` lies on the heading
/// ray, the rest is a gentle left turn towards the markers (`scenarios/unicycle-example-plan.json`).
pub const UNICYCLE_PATH: [[f64; 2]; 6] = [[14.0, 1.0], [12.5, 1.0], [10.0, 2.0], [7.0, 5.0], [5.0, 8.0], [3.0, 10.0]];

/// A feasible quadrotor path from rest at `(10, 1)`: the first four control points equal the start
/// (velocity, acceleration and jerk vanish at `t0`, thrust = hover), then a gentle climb to the left
/// (`scenarios/quadrotor-example-plan.json`).
pub const QUADROTOR_PATH: [[f64; 2]; 8] =
    [[10.0, 1.0], [10.0, 1.0], [10.0, 1.0], [10.0, 1.0], [9.0, 2.0], [7.5, 3.5], [6.0, 5.0], [5.0, 6.5]];

/// A gentler quadrotor path from rest at `(10, 1)`, on which the filters' NEES table of
/// `ekf_consistency.rs` is measured (the flat EKF's linearisation is poor on steeper climbs).
pub const QUADROTOR_GENTLE_PATH: [[f64; 2]; 8] =
    [[10.0, 1.0], [10.0, 1.0], [10.0, 1.0], [10.0, 1.0], [9.5, 1.5], [8.5, 2.5], [7.5, 3.5], [7.0, 4.0]];

/// Control points as vectors.
pub fn points<const L: usize>(path: &[[f64; 2]; L]) -> Vec<SVector<f64, 2>> {
    path.iter().map(|p| SVector::from(*p)).collect()
}

/// Control points as rows (the form [`Problem::evaluate`] takes).
pub fn rows<const K: usize>(points: &[SVector<f64, K>]) -> Vec<Vec<f64>> {
    points.iter().map(|p| p.iter().copied().collect()).collect()
}

/// The eigenvalues of a symmetric matrix, ascending.
pub fn eigenvalues<const D: usize>(m: &SMatrix<f64, D, D>) -> Vec<f64> {
    let dense = nalgebra::DMatrix::from_fn(D, D, |i, j| m[(i, j)]);
    let mut values: Vec<f64> = nalgebra::SymmetricEigen::new(dense).eigenvalues.iter().copied().collect();
    values.sort_by(f64::total_cmp);
    values
}

/// One RK4 step of `q' = f(q, u)` with the inputs at the step's start, midpoint and end (the
/// library's step, as the robot executes it).
pub fn rk4_step<M, T, const N: usize, const K: usize, const NE: usize>(
    model: &M,
    q: &SVector<T, N>,
    inputs: [&SVector<T, K>; 3],
    h: f64,
) -> SVector<T, N>
where
    M: FlatSystem<N, K, NE>,
    T: Real,
{
    flatsense::model::rk4_step(model, q, inputs[0], inputs[1], inputs[2], h)
}

/// The filters' setup of a problem (its model, sensor and initial covariances).
pub fn filter_setup<M, const N: usize, const K: usize, const NE: usize>(
    problem: &Problem<M, N, K, NE>,
) -> flatsense::estimate::FilterSetup<'_, M, N, NE>
where
    M: FlatSystem<N, K, NE>,
{
    let info = &problem.info;
    flatsense::estimate::FilterSetup::from_information(&problem.model, &info.sensor, &info.prior, &info.extended_prior)
        .expect("the priors are symmetric positive definite")
}

/// `[1.234e-5, ...]`: a list of numbers in scientific notation.
pub fn sci(values: &[f64]) -> String {
    let items: Vec<String> = values.iter().map(|v| format!("{v:.3e}")).collect();
    format!("[{}]", items.join(", "))
}
