//! The bounds of Problem 1 between the samples: the rows at points of the curve have exact
//! gradients, the located maxima are those of a finer grid, and the planner returns plans that
//! hold every bound between their samples, or says that it could not.

use crate::common::{QUADROTOR_PATH, UNICYCLE_PATH, points, quadrotor_problem, random_start, rows, unicycle_problem};
use flatsense::gramian::Method;
use flatsense::model::FlatSystem;
use flatsense::plan::{InitialGuess, Status, plan};
use flatsense::problem::{BetweenRow, ConstraintKind, FEASIBILITY_TOLERANCE, Problem};
use flatsense::real::{Grad, unit};
use flatsense::trajectory::Trajectory;
use nalgebra::SVector;

/// The rows of `kinds` at the curve parameters `parameters` through dual control points against
/// central differences of the `f64` rows.
fn check_row_gradients<M, const N: usize, const K: usize, const NE: usize, const W: usize>(
    problem: &Problem<M, N, K, NE>,
    path: &[SVector<f64, K>],
    parameters: &[f64],
) where
    M: FlatSystem<N, K, NE>,
{
    let rows: Vec<BetweenRow> = problem
        .instant_kinds()
        .into_iter()
        .flat_map(|kind| parameters.iter().map(move |&parameter| BetweenRow { kind, parameter, time: f64::NAN }))
        .collect();
    let mut sampler = problem.sampler();
    let mut reference = Trajectory::<f64, N, K, NE>::new();
    let mut values = |p: &[SVector<f64, K>]| -> Vec<f64> {
        sampler.sample(&problem.model, p, &mut reference).expect("regular");
        let mut out = Vec::new();
        problem.between_rows(&sampler, p, &reference, &rows, |g| out.push(g)).expect("regular");
        out
    };
    let seeded: Vec<SVector<Grad<W>, K>> =
        path.iter().enumerate().map(|(i, p)| SVector::from_fn(|d, _| unit::<W>(p[d], K * i + d))).collect();
    let base = values(path);
    let mut dual = Vec::new();
    let sampler = problem.sampler();
    let mut plain = Trajectory::<f64, N, K, NE>::new();
    sampler.clone().sample(&problem.model, path, &mut plain).expect("regular");
    problem.between_rows(&sampler, &seeded, &plain, &rows, |g| dual.push(g)).expect("regular");
    for (i, (row, g)) in rows.iter().zip(&dual).enumerate() {
        assert_eq!(g.re.to_bits(), base[i].to_bits(), "{:?}: the dual value is the f64 one", row.kind);
    }
    let h = 1e-6;
    for w in 0..W {
        let mut plus = path.to_vec();
        plus[w / K][w % K] += h;
        let mut minus = path.to_vec();
        minus[w / K][w % K] -= h;
        let (a, b) = (values(&plus), values(&minus));
        for (i, row) in rows.iter().enumerate() {
            let fd = (a[i] - b[i]) / (2.0 * h);
            let exact = flatsense::real::derivative_of(&dual[i])[w];
            let scale = 1.0 + fd.abs().max(exact.abs());
            assert!(
                (fd - exact).abs() <= 1e-5 * scale,
                "{:?} at s = {}: d/dx_{w} exact {exact:e}, differences {fd:e}",
                row.kind,
                row.parameter
            );
        }
    }
}

#[test]
fn rows_between_the_samples_have_exact_gradients() {
    // points of the curve off the samples, one on an interior knot of each spline
    let unicycle = unicycle_problem();
    check_row_gradients::<_, 3, 2, 4, 12>(&unicycle, &points(&UNICYCLE_PATH), &[0.013, 0.25, 0.4321, 0.977]);
    let quadrotor = quadrotor_problem();
    check_row_gradients::<_, 6, 2, 8, 16>(&quadrotor, &points(&QUADROTOR_PATH), &[0.0071, 0.2, 0.5555, 0.991]);
}

/// An AS optimum of the unicycle experiment (seed 1, path 40) of a solver that constrained the
/// half-step samples only: its curve nearly stops on its last piece and turns back within its
/// last step, where `omega` reaches hundreds of rad/s.
const TURNING: [[f64; 2]; 6] = [
    [14.0, 1.0],
    [12.859979126503795, 0.9999999999999999],
    [9.762994253212838, 2.204694071180362],
    [7.396985452230262, 4.435667051573197],
    [5.857362357450272, 6.504440999663604],
    [6.168925230641866, 6.083065936453352],
];

/// An AS optimum of the quadrotor experiment (seed 1, path 0) of a solver that constrained the
/// half-step samples only: the thrust's lower bound, active along an arc, is exceeded by 3e-3 N
/// between the samples.
const OVERSHOOTING: [[f64; 2]; 8] = [
    [10.0, 1.0],
    [10.0, 1.0],
    [9.999999999999998, 5.3645833333320825],
    [9.999999999999973, 11.372855074287422],
    [18.246475674099333, 5.384588867724734],
    [-0.7046249976397336, -2.7186676260211593],
    [2.413170432308648, 6.2420606825654295],
    [8.626321526207143, -2.760600096469317e-12],
];

#[test]
fn the_example_paths_hold_their_bounds_between_the_samples() {
    let unicycle = unicycle_problem();
    let quadrotor = quadrotor_problem();
    for grid in [1, 10, 100] {
        let fine = unicycle.check_between_samples(&rows(&points(&UNICYCLE_PATH)), grid).expect("samples");
        assert!(fine.feasible(), "unicycle at {grid}x: {fine:?}");
    }
    let located = unicycle.locate_between_samples(&mut unicycle.fine_grid(), &points(&UNICYCLE_PATH));
    assert!(located.expect("samples").violated.is_empty());
    let located = quadrotor.locate_between_samples(&mut quadrotor.fine_grid(), &points(&QUADROTOR_PATH));
    assert!(located.expect("samples").max_violation <= FEASIBILITY_TOLERANCE);
}

#[test]
fn a_plan_that_turns_back_between_its_samples_is_flagged_at_its_samples_and_between_them() {
    let problem = unicycle_problem();
    let e = problem.evaluate_on_grid(&rows(&points(&TURNING)), 100).expect("the plan evaluates");
    // the timing guard sees the nearly stopping curve at the samples already
    assert!(!e.feasible && e.worst_constraint.starts_with("timing guard"), "{}", e.worst_constraint);
    let fine = e.between_samples.expect("the finer grid samples");
    assert!(fine.max_violation > 100.0, "{fine:?}");
    assert!(fine.worst_constraint.starts_with("bounds.input.omega upper at t = 9.84"), "{fine:?}");
    let located = problem.locate_between_samples(&mut problem.fine_grid(), &points(&TURNING)).expect("samples");
    let (row, value) = located.violated[0];
    assert_eq!(row.kind, ConstraintKind::InputUpper(1), "{located:?}");
    assert!((9.8..9.9).contains(&row.time), "{located:?}");
    // the located maximum bounds what any finer grid sees
    assert!(value >= fine.max_violation, "located {value:e}, the grid 100x finer {:e}", fine.max_violation);
}

#[test]
fn located_maxima_bound_every_finer_grid() {
    let problem = quadrotor_problem();
    let path = points(&OVERSHOOTING);
    let located = problem.locate_between_samples(&mut problem.fine_grid(), &path).expect("samples");
    assert!((2.9e-3..3.1e-3).contains(&located.max_violation), "{located:?}");
    assert!(located.worst_constraint.starts_with("bounds.input.thrust lower"), "{located:?}");
    for grid in [10, 100, 1000] {
        let fine = problem.check_between_samples(&rows(&path), grid).expect("samples");
        assert!(fine.max_violation <= located.max_violation + 1e-12, "{grid}x: {fine:?} above {located:?}");
    }
    let finest = problem.check_between_samples(&rows(&path), 1000).expect("samples").max_violation;
    assert!(located.max_violation - finest <= 1e-7 * located.max_violation.max(1.0), "{finest:e} {located:?}");
}

/// Plans `problem` with AS from the seeded random start `index` and asserts a converged plan that
/// holds every bound at its samples and on grids 10 and 100 times finer.
fn assert_clean_plan<M, const N: usize, const K: usize, const NE: usize>(
    label: &str,
    problem: &Problem<M, N, K, NE>,
    index: u64,
) where
    M: FlatSystem<N, K, NE>,
{
    let o = plan(problem, Method::As, InitialGuess::Random { seed: 1, index }).expect("a random start");
    assert_eq!(o.status, Status::Converged, "{label}: {:?}", o.message);
    assert!(o.max_violation <= FEASIBILITY_TOLERANCE, "{label}");
    for grid in [10, 100] {
        let fine = problem.check_between_samples(&o.control_points, grid).expect("samples");
        assert!(fine.feasible(), "{label}: {fine:?} at {grid}x");
    }
}

#[test]
fn the_planner_returns_plans_that_hold_between_their_samples() {
    // the random starts of TURNING and OVERSHOOTING (the same draws): the planner now ends both
    // clean between their samples
    assert_clean_plan("unicycle as, seed 1, path 40", &unicycle_problem(), 40);
    assert_clean_plan("quadrotor as, seed 1, path 0", &quadrotor_problem(), 0);
}

#[test]
fn random_paths_hold_their_bounds_between_the_samples() {
    let unicycle = unicycle_problem();
    let quadrotor = quadrotor_problem();
    for index in 0..5 {
        let path = rows(&random_start(&unicycle, index));
        assert!(unicycle.check_between_samples(&path, 100).expect("samples").feasible(), "unicycle {index}");
        let path = rows(&random_start(&quadrotor, index));
        assert!(quadrotor.check_between_samples(&path, 100).expect("samples").feasible(), "quadrotor {index}");
    }
}
