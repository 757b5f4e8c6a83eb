//! The seams for users' robots and sensors: the built-in car and the bearing and position
//! sensors through the scenario, their bad inputs named, user models whose declaration
//! disagrees with their maps rejected when the problem is built, and each sensor's measurement
//! model in the filters (the identities are in `gramian_identities.rs`, `gradients.rs`,
//! `adjoint_gradients.rs`, `jacobians.rs` and `flat_roundtrip.rs`, over every shipped scenario).

use crate::common::{car_problem, quadrotor_position_problem, unicycle_bearing_problem};
use crate::scenario_errors::{assert_rejected, rejection, unicycle, with};
use flatsense::estimate::{Estimator, EstimatorKind, execute, measurements, run_estimator};
use flatsense::model::{Car, FlatSystem, ModelError, Unicycle};
use flatsense::plan::plan;
use flatsense::problem::Problem;
use flatsense::scenario::Scenario;
use flatsense::sensor::{BearingSensor, NoiseCovariance, Sensor};
use flatsense::trajectory::Trajectory;
use flatsense::{AnyProblem, Error, InitialGuess, Method, Real, Status};
use nalgebra::{SMatrix, SVector};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use toml::Value;

fn floats(values: &[f64]) -> Value {
    Value::Array(values.iter().map(|&value| Value::Float(value)).collect())
}

#[test]
fn an_unknown_sensor_kind_names_the_kinds() {
    let text = with(unicycle(), "sensor.kind", "sonar");
    assert_rejected(&text, &["sonar", "kind", "range", "bearing", "position"]);
}

#[test]
fn a_bearing_sensor_refuses_a_start_on_a_marker() {
    let text = with(unicycle(), "sensor.kind", "bearing");
    let text = with(&text, "estimation.initial_state", floats(&[0.0, 5.0, 0.0]));
    assert_rejected(&text, &["estimation.initial_state", "sensor.markers[1]", "bearing Jacobian is undefined"]);
}

#[test]
fn a_position_sensor_takes_no_markers_and_a_two_by_two_covariance() {
    let position = with(unicycle(), "sensor.kind", "position");
    assert_rejected(&position, &["sensor.markers has 2 markers: a position sensor measures none"]);
    let mut table: toml::Table = position.parse().unwrap();
    table["sensor"].as_table_mut().unwrap().remove("markers");
    let text = toml::to_string(&table).unwrap();
    assert!(Scenario::from_toml_str(&text).is_ok(), "a position sensor with R 2 x 2 is valid");
    let three = with(&text, "sensor.noise_covariance", {
        let mut t = toml::Table::new();
        t.insert("diagonal".into(), floats(&[0.1, 0.1, 0.1]));
        Value::Table(t)
    });
    assert_rejected(&three, &["sensor.noise_covariance.diagonal", "3", "2"]);
}

#[test]
fn car_parameters_and_steering_bounds_are_checked() {
    let car = Scenario::builtin("car").expect("the car is built in");
    assert_rejected(&with(car, "robot.wheelbase", 0.0), &["robot.wheelbase = 0"]);
    assert_rejected(&with(car, "robot.wheelbase", -0.5), &["robot.wheelbase = -0.5"]);
    let wide = with(car, "bounds.state.phi", floats(&[-1.6, 0.5]));
    assert_rejected(&wide, &["bounds.state.phi = [-1.6, 0.5]", "pi/2"]);
    let exactly = with(car, "bounds.state.phi", floats(&[-0.5, std::f64::consts::FRAC_PI_2]));
    assert_rejected(&exactly, &["bounds.state.phi"]);
    assert_rejected(
        &with(unicycle(), "robot.wheelbase", 0.5),
        &["robot.wheelbase is not a parameter of kind = \"unicycle\""],
    );
    let uniform_only = with(car, "timing", {
        let mut t = toml::Table::new();
        t.insert("law".into(), "constant_speed".into());
        t.insert("speed".into(), Value::Float(1.0));
        Value::Table(t)
    });
    assert_rejected(&uniform_only, &["timing.law", "relative degree 2", "car has 3"]);
}

/// The unicycle with a slip of a user's: a sign error in `E` (its extended dynamics then disagree
/// with `f`), two state names for three states, no heading declared, or a position map that
/// gives NaN.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct UnicycleVariant {
    pub(crate) sign_error: bool,
    pub(crate) short_names: bool,
    pub(crate) headless: bool,
    pub(crate) nan_position: bool,
}

impl FlatSystem<3, 2, 4> for UnicycleVariant {
    fn name(&self) -> &'static str {
        if self.headless { "headless" } else { "miswired" }
    }
    fn state_names(&self) -> &'static [&'static str] {
        if self.short_names { &["x", "y"] } else { Unicycle.state_names() }
    }
    fn input_names(&self) -> &'static [&'static str] {
        Unicycle.input_names()
    }
    fn extended_names(&self) -> &'static [&'static str] {
        Unicycle.extended_names()
    }
    fn state_units(&self) -> &'static [&'static str] {
        Unicycle.state_units()
    }
    fn input_units(&self) -> &'static [&'static str] {
        Unicycle.input_units()
    }
    fn extended_units(&self) -> &'static [&'static str] {
        Unicycle.extended_units()
    }
    fn position_components(&self) -> [usize; 2] {
        [0, 1]
    }
    fn heading_component(&self) -> Option<usize> {
        if self.headless { None } else { Unicycle.heading_component() }
    }
    fn dynamics<T: Real>(&self, q: &SVector<T, 3>, u: &SVector<T, 2>) -> SVector<T, 3> {
        Unicycle.dynamics(q, u)
    }
    fn eta_to_extended<T: Real>(&self, eta: &SVector<T, 4>) -> SVector<T, 4> {
        Unicycle.eta_to_extended(eta)
    }
    fn extended_to_eta<T: Real>(&self, qe: &SVector<T, 4>) -> SVector<T, 4> {
        Unicycle.extended_to_eta(qe)
    }
    fn decoupling<T: Real>(&self, qe: &SVector<T, 4>) -> (SMatrix<T, 2, 2>, SVector<T, 2>) {
        let (mut e, gamma) = Unicycle.decoupling(qe);
        if self.sign_error {
            e[(0, 1)] = -e[(0, 1)];
        }
        (e, gamma)
    }
    fn physical_input<T: Real>(&self, qe: &SVector<T, 4>, ue: &SVector<T, 2>) -> SVector<T, 2> {
        Unicycle.physical_input(qe, ue)
    }
    fn singularity_margin<T: Real>(&self, qe: &SVector<T, 4>) -> T {
        Unicycle.singularity_margin(qe)
    }
    fn position_of_eta<T: Real>(&self, eta: &SVector<T, 4>) -> SVector<T, 2> {
        if self.nan_position { SVector::from_element(T::cst(f64::NAN)) } else { Unicycle.position_of_eta(eta) }
    }
}

fn unicycle_parts() -> (flatsense::BuiltinSensor, flatsense::ProblemSpec) {
    let scenario = Scenario::load("unicycle").unwrap();
    (scenario.sensor().unwrap(), scenario.problem_spec())
}

#[test]
fn a_user_model_that_disagrees_with_its_maps_is_rejected_when_built() {
    let (sensor, spec) = unicycle_parts();
    let error = Problem::new(UnicycleVariant { sign_error: true, ..Default::default() }, sensor.clone(), spec.clone())
        .expect_err("a sign error");
    match &error {
        Error::Model(ModelError::Maps { what, difference, .. }) => {
            assert!(what.contains("extended dynamics") && *difference > 1e-3, "{error}");
        }
        other => panic!("expected a map disagreement, got {other:?}"),
    }
    assert!(error.to_string().contains("model `miswired`"), "{error}");
    let error =
        Problem::new(UnicycleVariant { nan_position: true, ..Default::default() }, sensor.clone(), spec.clone())
            .expect_err("a position map that gives NaN");
    match &error {
        Error::Model(ModelError::Maps { what, difference, .. }) => {
            assert!(what.contains("position_of_eta") && difference.is_nan(), "{error}");
        }
        other => panic!("expected a map disagreement, got {other:?}"),
    }
    let error = Problem::new(UnicycleVariant { short_names: true, ..Default::default() }, sensor, spec)
        .expect_err("two names for three states");
    assert_eq!(error.to_string(), "model `miswired`: state_names has 2 entries, expected 3");
}

#[test]
fn a_bearing_sensor_on_a_robot_without_heading_is_rejected() {
    let (_, spec) = unicycle_parts();
    let bearing =
        BearingSensor::new(vec![[0.0, 0.0], [0.0, 5.0]], NoiseCovariance::Diagonal(vec![0.01; 2]), 0.1).unwrap();
    let error = Problem::new(UnicycleVariant { headless: true, ..Default::default() }, bearing.clone(), spec.clone())
        .expect_err("no heading");
    assert_eq!(error.to_string(), "sensor.kind: = \"bearing\" needs a heading, and the headless robot declares none");
    assert!(Problem::new(Unicycle, bearing, spec).is_ok(), "the unicycle has a heading");
}

/// A change to a problem specification.
type Edit = fn(&mut flatsense::ProblemSpec);

#[test]
fn a_problem_spec_built_in_code_is_checked_as_the_file_is() {
    // each mistake, made in the car's specification and in its scenario file, gets one error
    let text = Scenario::builtin("car").expect("the car is built in");
    let scenario = Scenario::from_toml_str(text).expect("the car scenario is valid");
    let (sensor, base) = (scenario.sensor().expect("a sensor"), scenario.problem_spec());
    let mistakes: [(&str, Value, Edit); 8] = [
        ("spline.degree", Value::Integer(2), |s| s.spline_degree = 2),
        ("spline.control_points", Value::Integer(4), |s| s.control_points = 4),
        ("horizon.step", Value::Float(0.3), |s| s.step = 0.3),
        ("estimation.initial_state", floats(&[20.0, 1.0, 0.0, 0.0]), |s| s.initial_state[0] = 20.0),
        ("estimation.extended_prior_variance", floats(&[0.01]), |s| s.extended_prior_variances = vec![0.01]),
        ("bounds.state.phi", floats(&[0.5, -0.5]), |s| {
            s.state_bounds.insert("phi".into(), [0.5, -0.5]);
        }),
        ("bounds.input.omega", floats(&[0.0, 1.0]), |s| {
            s.input_bounds.insert("omega".into(), [0.0, 1.0]);
        }),
        ("information.mu", Value::Float(-1.0), |s| s.mu = -1.0),
    ];
    for (field, value, edit) in mistakes {
        let mut spec = base.clone();
        edit(&mut spec);
        let error = Problem::new(Car::default(), sensor.clone(), spec).expect_err(field).to_string();
        let in_file = rejection(&with(text, field, value)).to_string();
        assert_eq!(error, in_file, "{field}");
        assert!(error.contains(field.rsplit_once('.').map_or(field, |(_, key)| key)), "{field}: {error}");
    }
    // a prior that is not positive definite, which a file cannot write in the matrix form
    let mut spec = base.clone();
    spec.initial_covariance[(0, 1)] = 1.0;
    spec.initial_covariance[(1, 0)] = 1.0;
    let error = Problem::new(Car::default(), sensor, spec).expect_err("an indefinite prior").to_string();
    assert!(error.contains("estimation.initial_covariance") && error.contains("positive definite"), "{error}");
}

/// Plans `method` from the first seeded random start, executes the plan and runs both filters
/// over seeded measurements: the plan improves its method's Gramian over the start and the filters
/// end near the truth.
fn plan_and_estimate<M, const N: usize, const K: usize, const NE: usize>(name: &str, problem: &Problem<M, N, K, NE>)
where
    M: FlatSystem<N, K, NE>,
{
    let setup = crate::common::filter_setup(problem);
    for method in [Method::As, Method::AsFl] {
        let outcome = plan(problem, method, InitialGuess::Random { seed: 1, index: 0 }).expect("a plan");
        assert!(outcome.status != Status::Infeasible && outcome.status != Status::NumericalFailure, "{name} {method}");
        let start = problem.evaluate(&outcome.initial_guess).expect("the start evaluates");
        // the method's own Gramian improves (AS-FL's may lose exact information where eq. (21)
        // is a poor approximation)
        let start_lambda = start.methods[&method].lambda_min;
        assert!(start_lambda.is_finite(), "{name}: the start's Gramian is regular");
        assert!(
            outcome.lambda_min > start_lambda,
            "{name} {method}: {} not above the start's {start_lambda}",
            outcome.lambda_min
        );
        let mut traj = Trajectory::new();
        let points = problem.control_points(&outcome.control_points).unwrap();
        problem.sampler().sample(&problem.model, &points, &mut traj).unwrap();
        let truth = execute(&problem.model, &traj);
        let z = measurements(&problem.model, &problem.info.sensor, &truth, &mut ChaCha8Rng::seed_from_u64(3));
        for kind in EstimatorKind::ALL {
            let run = run_estimator(kind, &setup, &traj, &truth, &z, &problem.initial_state).expect("the filter runs");
            assert!(run.rms_final.is_finite() && run.rms_final < 1.0, "{name} {method} {kind}: RMS {}", run.rms_final);
            assert!(run.lambda_min_info > 0.0);
        }
    }
}

#[test]
fn every_new_robot_and_sensor_plans_and_estimates() {
    plan_and_estimate("car", &car_problem());
    plan_and_estimate("unicycle-bearing", &unicycle_bearing_problem());
    plan_and_estimate("quadrotor-position", &quadrotor_position_problem());
}

#[test]
fn bearing_innovations_are_wrapped() {
    // a marker straight behind the robot: its bearing is pi, and a measurement of -pi + 0.01
    // (the same direction, wrapped) is a small innovation, not a turn of 2 pi
    let problem = unicycle_bearing_problem();
    let sensor = &problem.info.sensor;
    let pose = SVector::<f64, 3>::from([3.0, 5.0, 0.0]);
    let h: f64 = sensor.measurement(1, &pose);
    assert!((h.abs() - std::f64::consts::PI).abs() < 1e-12, "bearing {h}");
    let mut ekf = flatsense::estimate::Ekf::new(SVector::from([3.0, 5.0, 0.0]), SMatrix::identity() * 0.01);
    let z = nalgebra::DVector::from_vec(vec![sensor.measurement(0, &pose), -std::f64::consts::PI + 0.01]);
    ekf.update(&Unicycle, sensor, &z).unwrap();
    assert!((ekf.q_hat() - SVector::from([3.0, 5.0, 0.0])).amax() < 0.05, "{}", ekf.q_hat());
}

#[test]
fn the_scenario_sensor_is_the_kind_it_names() {
    for (name, kind) in [("unicycle", "range"), ("unicycle-bearing", "bearing"), ("quadrotor-position", "position")] {
        let any = AnyProblem::from_scenario(&Scenario::load(name).unwrap()).unwrap();
        flatsense::with_problem!(&any, |p| assert_eq!(p.info.sensor.name(), kind, "{name}"));
    }
}
