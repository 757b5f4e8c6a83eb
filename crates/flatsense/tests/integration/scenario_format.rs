//! Scenario files: the shipped ones parse, validate and hold the letter's values, round-trip through
//! `to_toml_string`, omitted tables take their documented defaults, and a file is read from disk.

use crate::scenario_errors::{assert_rejected, quadrotor, unicycle, with, without};
use flatsense::scenario::{Algorithm, ConstraintRows, RobotConfig, Scenario, ScenarioError};
use flatsense::timing::TimingLaw;

#[test]
fn shipped_scenarios_parse_validate_and_hold_the_letters_values() {
    let unicycle = Scenario::load("unicycle").expect("the unicycle is valid");
    assert_eq!(unicycle.robot, RobotConfig::Unicycle);
    assert_eq!(unicycle.estimation.initial_state, [14.0, 1.0, -std::f64::consts::PI]);
    assert_eq!(unicycle.noise_covariance(), flatsense::sensor::NoiseCovariance::Diagonal(vec![0.1, 0.1]));
    assert_eq!(unicycle.initial_covariance().diagonal().as_slice(), [0.1, 0.1, 0.05]);
    assert_eq!(unicycle.extended_prior_variances(), [0.01]);
    assert_eq!(unicycle.timing, TimingLaw::ConstantSpeed { speed: 1.0 });
    assert_eq!((unicycle.steps(), unicycle.paths()), (100, 100));

    let quadrotor = Scenario::load("quadrotor").expect("the quadrotor is valid");
    let expected_robot = RobotConfig::PlanarQuadrotor { mass: 0.5, inertia: 0.01, gravity: 9.81 };
    assert_eq!(quadrotor.robot, expected_robot);
    assert_eq!(quadrotor.estimation.initial_state, [10.0, 1.0, 0.0, 0.0, 0.0, 0.0]);
    assert_eq!(quadrotor.initial_covariance().shape(), (6, 6));
    assert_eq!((quadrotor.spline.degree, quadrotor.spline.control_points), (4, 8));
    assert_eq!(quadrotor.timing, TimingLaw::Uniform);
    assert_eq!(quadrotor.bounds.input["thrust"], [4.0, 7.0]);
    assert_eq!((quadrotor.steps(), quadrotor.paths()), (100, 10));
}

#[test]
fn to_toml_string_round_trips_the_shipped_scenarios() {
    for name in ["unicycle", "quadrotor"] {
        let scenario = Scenario::load(name).expect("shipped scenarios are valid");
        let text = scenario.to_toml_string();
        assert_eq!(Scenario::from_toml_str(&text), Ok(scenario), "{name}:\n{text}");
    }
}

#[test]
fn omitted_tables_take_their_defaults_and_are_written_out_resolved() {
    let mut text = unicycle().to_owned();
    for path in ["information", "solver", "random", "experiment", "estimation.extended_prior_variance"] {
        text = without(&text, path);
    }
    let minimal = Scenario::from_toml_str(&text).expect("the defaulted tables are optional");
    assert_eq!(minimal.solver.algorithm, Algorithm::Slsqp);
    assert_eq!(minimal.solver.evaluation_limit(), 1000);
    assert_eq!(minimal.solver.constraint_rows, ConstraintRows::Screened);
    assert_eq!(minimal.solver.block_samples, 5);
    assert_eq!(minimal.solver.state_block_samples, None);
    assert!(minimal.solver.rescue_stalls, "a solve from a random start rescues a stalled run");
    let written = Scenario::load("unicycle").expect("valid");
    assert!(written.solver.rescue_stalls && !written.to_toml_string().contains("rescue"), "not a scenario key");
    assert_eq!(minimal.information.mu, 10.0);
    assert_eq!((minimal.random.step, minimal.random.max_attempts), (3.0, 20_000));
    assert_eq!(minimal.experiment.paths, None);
    assert_eq!((minimal.paths(), minimal.experiment.runs, minimal.experiment.seed), (100, 20, 1));
    assert_eq!(minimal.experiment.methods, ["random", "as", "as-fl"]);
    assert_eq!(minimal.extended_prior_variances(), [0.01]);

    let resolved = Scenario::from_toml_str(&minimal.to_toml_string()).expect("it reads back");
    assert_eq!(resolved, minimal.resolved());
    assert_eq!(resolved.experiment.paths, Some(100));
    assert_eq!(resolved.estimation.extended_prior_variance, Some(vec![0.01]));
    assert_eq!(resolved, Scenario::load("unicycle").expect("valid"));
}

#[test]
fn quadrotor_parameters_default_and_belong_to_the_quadrotor() {
    let mut text = quadrotor().to_owned();
    for path in ["robot.mass", "robot.inertia", "robot.gravity"] {
        text = without(&text, path);
    }
    let scenario = Scenario::from_toml_str(&text).expect("the parameters are optional");
    let expected = RobotConfig::PlanarQuadrotor { mass: 0.5, inertia: 0.01, gravity: 9.81 };
    assert_eq!(scenario.robot, expected);

    assert_rejected(&with(unicycle(), "robot.mass", 0.5), &["robot.mass", "unicycle"]);
}

#[test]
fn load_reads_a_file_and_reports_a_missing_one() {
    let path = std::env::temp_dir().join(format!("flatsense-scenario-{}.toml", std::process::id()));
    let text = with(unicycle(), "name", "from a file");
    std::fs::write(&path, &text).expect("the temporary directory is writable");
    let loaded = Scenario::load(&path.to_string_lossy());
    std::fs::remove_file(&path).expect("the file was just written");
    assert_eq!(loaded.map(|scenario| scenario.name), Ok("from a file".to_owned()));

    let missing = "/nonexistent/flatsense/scenario.toml";
    match Scenario::load(missing) {
        Err(ScenarioError::Io { path, .. }) => assert_eq!(path, missing),
        other => panic!("expected an I/O error, got {other:?}"),
    }
    assert_eq!(Scenario::builtin("bicycle"), None);
}
