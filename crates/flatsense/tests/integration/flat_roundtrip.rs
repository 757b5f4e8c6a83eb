//! Flatness round trips (docs/design.md section 8): the flatness maps are each other's inverse on
//! random points, flat jets map back to the states and inputs they came from, and the planned
//! inputs integrated through `q' = f(q, u)` reproduce the planned states as `dT -> 0`.

use crate::common::{
    QUADROTOR_PATH, UNICYCLE_PATH, car_eta, car_extended, car_problem, points, quadrotor_eta, quadrotor_extended,
    quadrotor_problem, random_start, rk4_step, rng, rows, sci, unicycle_eta, unicycle_extended, unicycle_problem,
    uniform,
};
use approx::assert_relative_eq;
use flatsense::horizon::Horizon;
use flatsense::linalg::wrap_angle;
use flatsense::model::{Car, FlatSystem, PlanarQuadrotor, Unicycle};
use flatsense::spline::BSpline;
use flatsense::timing::TimingLaw;
use flatsense::trajectory::{Sampler, Trajectory};
use nalgebra::SVector;
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;

/// Both round trips of the change of coordinates, and `(q_e, u_e) -> (eta, v) -> (q_e, u_e)`
/// through the decoupling matrix and `extended_input`.
fn check_round_trips<M, const N: usize, const K: usize, const NE: usize>(
    model: &M,
    r: &mut ChaCha8Rng,
    eta_of: fn(&mut ChaCha8Rng) -> SVector<f64, NE>,
    extended_of: fn(&mut ChaCha8Rng) -> SVector<f64, NE>,
) where
    M: FlatSystem<N, K, NE>,
{
    for _ in 0..200 {
        let eta = eta_of(r);
        assert_relative_eq!(model.extended_to_eta(&model.eta_to_extended(&eta)), eta, max_relative = 1e-12);
        let qe = extended_of(r);
        let back = model.eta_to_extended(&model.extended_to_eta(&qe));
        assert_relative_eq!(back, qe, epsilon = 1e-12, max_relative = 1e-12);
        // the flat input of (q_e, u_e) is realised by u_e again
        let ue = SVector::<f64, K>::from_fn(|_, _| uniform(r, -2.0, 2.0));
        let (e, gamma) = model.decoupling(&qe);
        let v = gamma + e * ue;
        let again = model.extended_input(&model.eta_to_extended(&model.extended_to_eta(&qe)), &v).expect("regular");
        assert_relative_eq!(again, ue, epsilon = 1e-11, max_relative = 1e-11);
        assert_relative_eq!(model.physical_input(&back, &again), model.physical_input(&qe, &ue), max_relative = 1e-11);
        // the position is the flat output where the model says so: the same bits, and the first
        // two state components
        if model.flat_output_is_position() {
            let p = model.position_of_eta(&eta);
            assert_eq!((p[0].to_bits(), p[1].to_bits()), (eta[0].to_bits(), eta[1].to_bits()));
            let q = model.eta_to_extended(&eta);
            assert_eq!((q[0].to_bits(), q[1].to_bits()), (eta[0].to_bits(), eta[1].to_bits()));
        }
    }
}

#[test]
fn the_built_in_robots_sense_their_flat_output() {
    assert!(Unicycle.flat_output_is_position() && PlanarQuadrotor::default().flat_output_is_position());
    assert!(Car::default().flat_output_is_position());
}

#[test]
fn car_flatness_maps_are_inverse() {
    check_round_trips(&Car::default(), &mut rng(13), car_eta, car_extended);
}

#[test]
fn unicycle_flatness_maps_are_inverse() {
    check_round_trips(&Unicycle, &mut rng(11), unicycle_eta, unicycle_extended);
}

#[test]
fn quadrotor_flatness_maps_are_inverse() {
    check_round_trips(&PlanarQuadrotor::default(), &mut rng(12), quadrotor_eta, quadrotor_extended);
}

#[test]
fn extended_input_refuses_the_singularity() {
    // v = 0 for the unicycle, f = 0 for the quadrotor: E is singular
    let v = SVector::from([0.3, -0.2]);
    assert!(Unicycle.extended_input(&SVector::from([1.0, 2.0, 0.4, 0.0]), &v).is_none());
    let qe = SVector::from([1.0, 2.0, 0.1, 0.2, 0.3, 0.1, 0.0, 0.5]);
    assert!(PlanarQuadrotor::default().extended_input(&qe, &v).is_none());
}

/// Largest error over `t_1..t_N` between the planned states and RK4 of `q' = f(q, u)` from the
/// planned `q(t0)`, the planned inputs taken at the step's start, midpoint and end (angles
/// wrapped).
fn execution_error<M, const N: usize, const K: usize, const NE: usize>(
    model: &M,
    spline: &BSpline,
    law: TimingLaw,
    step: f64,
    path: &[SVector<f64, K>],
) -> f64
where
    M: FlatSystem<N, K, NE>,
{
    let horizon = Horizon::new(10.0, step);
    let mut sampler = Sampler::new(spline.clone(), law, horizon, NE / K);
    let mut traj = Trajectory::new();
    sampler.sample(model, path, &mut traj).expect("the path is regular");
    let mut q = traj.state[0];
    let mut worst: f64 = 0.0;
    for i in 0..horizon.steps {
        // a step ending on a knot uses the left limit of the input there
        let inputs = [&traj.input[2 * i], &traj.input[2 * i + 1], traj.input_left(2 * i + 2)];
        q = rk4_step(model, &q, inputs, step);
        let planned = traj.state[2 * i + 2];
        for c in 0..N {
            let d = q[c] - planned[c];
            let d = if model.angle_components().contains(&c) { wrap_angle(d) } else { d };
            worst = worst.max(d.abs());
        }
    }
    worst
}

const STEPS: [f64; 3] = [0.1, 0.05, 0.025];

fn errors<M, const N: usize, const K: usize, const NE: usize>(
    model: &M,
    spline: &BSpline,
    law: TimingLaw,
    path: &[SVector<f64, K>],
) -> [f64; 3]
where
    M: FlatSystem<N, K, NE>,
{
    STEPS.map(|dt| execution_error(model, spline, law, dt, path))
}

/// On a knot-free curve (a Bezier curve: the planned inputs are analytic in time) the executed
/// states converge to the planned ones at fourth order.
#[test]
fn planned_inputs_reproduce_planned_states_at_fourth_order_on_smooth_curves() {
    let unicycle = unicycle_problem();
    let quadrotor = quadrotor_problem();
    // the hand-made control points, as one polynomial piece of degree L - 1
    let car = car_problem();
    let cases = [
        ("unicycle", errors(&unicycle.model, &BSpline::new(5, 6).unwrap(), unicycle.law, &points(&UNICYCLE_PATH))),
        ("quadrotor", errors(&quadrotor.model, &BSpline::new(7, 8).unwrap(), quadrotor.law, &points(&QUADROTOR_PATH))),
        ("car", errors(&car.model, &BSpline::new(6, 7).unwrap(), car.law, &random_start(&car, 0))),
    ];
    for (name, e) in cases {
        println!("{name} (Bezier): max |q_rk4(t_i) - q_plan(t_i)| at dT = {STEPS:?}: {}", sci(&e));
        assert!(e[0] < 1e-4, "{name}: error {:.3e} at dT = 0.1", e[0]);
        for w in e.windows(2) {
            assert!(w[0] / w[1] > 8.0, "{name}: errors {} do not shrink at fourth order", sci(&e));
        }
    }
}

/// On the shipped splines (degree 2 and 4 with interior knots) an input component jumps at every
/// knot (unicycle `omega ~ xi''`, quadrotor `tau ~ xi''''`). The quadrotor's knots (uniform law,
/// t = 2.5, 5, 7.5 s) are sample times: with the left limit at the end of the step that reaches a
/// knot, RK4 stays fourth order. The unicycle's knots (constant-speed law) fall inside steps: a
/// step holding a jump has an O(dT) error, so the error vanishes at first order only.
#[test]
fn planned_inputs_reproduce_planned_states_on_the_shipped_splines() {
    let unicycle = unicycle_problem();
    let quadrotor = quadrotor_problem();
    let steps = [0.1, 0.05, 0.025, 0.0125, 0.00625];
    let e_uni =
        steps.map(|dt| execution_error(&unicycle.model, &unicycle.spline, unicycle.law, dt, &points(&UNICYCLE_PATH)));
    let e_quad = steps
        .map(|dt| execution_error(&quadrotor.model, &quadrotor.spline, quadrotor.law, dt, &points(&QUADROTOR_PATH)));
    println!("shipped splines: max |q_rk4(t_i) - q_plan(t_i)| at dT = {steps:?}");
    println!("  unicycle  (degree 2, constant speed): {}", sci(&e_uni));
    println!("  quadrotor (degree 4, uniform):        {}", sci(&e_quad));
    // the unicycle's knots fall anywhere in a step, so its errors are not monotone; they vanish
    assert!(e_uni.iter().all(|e| *e < 1e-2), "{}", sci(&e_uni));
    assert!(e_uni[4] < 0.5 * e_uni[0], "{}", sci(&e_uni));
    // the quadrotor: fourth order
    assert!(e_quad[0] < 1e-6, "{}", sci(&e_quad));
    for w in e_quad.windows(2).take(2) {
        assert!(w[0] / w[1] > 8.0, "{}", sci(&e_quad));
    }
    // the car (degree 3, uniform): its knots are sample times too, fourth order
    let car = car_problem();
    let path = random_start(&car, 0);
    let e_car = steps.map(|dt| execution_error(&car.model, &car.spline, car.law, dt, &path));
    println!("  car       (degree 3, uniform):        {}", sci(&e_car));
    assert!(e_car[0] < 1e-3, "{}", sci(&e_car));
    for w in e_car.windows(2).take(2) {
        assert!(w[0] / w[1] > 8.0, "{}", sci(&e_car));
    }
}

#[test]
fn planned_initial_state_is_the_nominal_one() {
    let unicycle = unicycle_problem();
    let quadrotor = quadrotor_problem();
    // the hand-made paths used throughout the tests are feasible
    for e in [unicycle.evaluate(&rows(&points(&UNICYCLE_PATH))), quadrotor.evaluate(&rows(&points(&QUADROTOR_PATH)))] {
        let e = e.expect("regular");
        assert!(e.feasible, "infeasible: {} by {:.3e}", e.worst_constraint, e.max_violation);
    }
    let mut traj = Trajectory::new();
    unicycle.sampler().sample(&unicycle.model, &points(&UNICYCLE_PATH), &mut traj).expect("regular");
    assert!(unicycle.initial_mismatch(&traj) < 1e-9, "mismatch {:.3e}", unicycle.initial_mismatch(&traj));
    // the heading is the direction of P2 - P1 = (-1.5, 0): pi (the same angle as q0's -pi)
    assert_relative_eq!(traj.state[0][2].abs(), PI, epsilon = 1e-12);
    assert_relative_eq!(traj.input[0][0], 1.0, epsilon = 1e-12);

    let mut traj = Trajectory::new();
    quadrotor.sampler().sample(&quadrotor.model, &points(&QUADROTOR_PATH), &mut traj).expect("regular");
    assert!(quadrotor.initial_mismatch(&traj) < 1e-9, "mismatch {:.3e}", quadrotor.initial_mismatch(&traj));
    // at rest: hover thrust, no thrust rate
    let m = &quadrotor.model;
    assert_relative_eq!(traj.input[0][0], m.mass * m.gravity, epsilon = 1e-12);
    assert_relative_eq!(traj.extended_state[0][7], 0.0, epsilon = 1e-12);

    // a path whose second control point leaves the heading ray does not start at q0
    let mut bent = points(&UNICYCLE_PATH);
    bent[1][1] += 0.1;
    let mut traj = Trajectory::new();
    unicycle.sampler().sample(&unicycle.model, &bent, &mut traj).expect("regular");
    assert!(unicycle.initial_mismatch(&traj) > 1e-2);
}

/// A prefix sampler (the random paths' early screen) reproduces the first samples of the full
/// horizon bit for bit, for both robots and both timing laws.
#[test]
fn a_prefix_of_the_horizon_samples_the_same_trajectory() {
    fn check<M: FlatSystem<N, K, NE>, const N: usize, const K: usize, const NE: usize>(
        model: &M,
        full: &Sampler,
        path: &[SVector<f64, K>],
    ) {
        let (mut whole, mut part) = (Trajectory::new(), Trajectory::new());
        full.clone().sample(model, path, &mut whole).expect("regular");
        let steps = full.horizon().steps / 3;
        let mut prefix = full.prefix(steps);
        assert_eq!(prefix.horizon().steps, steps);
        assert_eq!(full.prefix(10 * steps).horizon().steps, full.horizon().steps, "at most the full horizon");
        prefix.sample(model, path, &mut part).expect("regular");
        assert_eq!(part.len(), 2 * steps + 1);
        for j in 0..part.len() {
            assert_eq!(part.state[j], whole.state[j], "state at sample {j}");
            assert_eq!(part.input[j], whole.input[j], "input at sample {j}");
            assert_eq!(part.margin[j], whole.margin[j], "margin at sample {j}");
        }
        assert_eq!(part.jets.curve_length, whole.jets.curve_length);
    }
    let unicycle = unicycle_problem();
    let quadrotor = quadrotor_problem();
    let (u, q) = (points(&UNICYCLE_PATH), points(&QUADROTOR_PATH));
    check(&unicycle.model, &unicycle.sampler(), &u);
    check(&quadrotor.model, &quadrotor.sampler(), &q);
    let s = unicycle.sampler();
    let uniform = Sampler::new(s.spline().clone(), TimingLaw::Uniform, *s.horizon(), 2);
    check(&unicycle.model, &uniform, &u);
}

/// The example plans shipped beside the scenarios are the paths these tests use, and feasible.
#[test]
fn the_shipped_example_plans_are_the_test_paths() {
    let read = |name: &str| -> Vec<[f64; 2]> {
        let path = format!("{}/../../scenarios/{name}-example-plan.json", env!("CARGO_MANIFEST_DIR"));
        let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
        let plan: serde_json::Value = serde_json::from_str(&text).expect("JSON");
        serde_json::from_value(plan["control_points"].clone()).expect("control points")
    };
    assert_eq!(read("unicycle"), crate::common::UNICYCLE_PATH);
    assert_eq!(read("quadrotor"), crate::common::QUADROTOR_PATH);
    for (name, path) in
        [("unicycle", &crate::common::UNICYCLE_PATH[..]), ("quadrotor", &crate::common::QUADROTOR_PATH[..])]
    {
        let problem = flatsense::AnyProblem::from_scenario(&flatsense::Scenario::load(name).unwrap()).unwrap();
        let evaluation = problem.evaluate(&path.iter().map(|p| p.to_vec()).collect::<Vec<_>>()).unwrap();
        assert!(evaluation.feasible, "{name}: {} ({:e})", evaluation.worst_constraint, evaluation.max_violation);
    }
}

/// A plan that does not start at `q0` (here: heading along +y instead of -x) is evaluated, not
/// refused: the mismatch is its largest violation, and a Gramian that cannot be computed along it
/// is named by its method.
#[test]
fn a_plan_off_the_start_reports_the_mismatch_as_its_violation() {
    let problem = flatsense::AnyProblem::from_scenario(&flatsense::Scenario::load("unicycle").unwrap()).unwrap();
    let mut path: Vec<Vec<f64>> = crate::common::UNICYCLE_PATH.iter().map(|p| p.to_vec()).collect();
    path[1] = vec![14.0, 2.5];
    let e = problem.evaluate(&path).expect("a path that samples is evaluated");
    assert!(!e.feasible && e.max_violation > 1.0, "heading off by pi/2: {}", e.max_violation);
    assert_eq!(e.worst_constraint, "initial state differs from estimation.initial_state");
    for (method, m) in &e.methods {
        match &m.error {
            Some(error) => assert!(m.gramian.is_empty() && m.lambda_min.is_nan() && !error.is_empty(), "{method}"),
            None => assert!(m.lambda_min.is_finite() && m.lambda_min > 0.0, "{method}: {}", m.lambda_min),
        }
    }
}
