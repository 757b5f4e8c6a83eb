//! Scenario errors: breaking one field at a time gives an error that names the field and the
//! offending value; no text makes the parser panic. One file: a catalogue of one case per field,
//! all built by the same editing helpers.

use flatsense::scenario::{Covariance, METHOD_NAMES, Scenario, ScenarioError};
use proptest::prelude::*;
use toml::{Table, Value};

/// The shipped unicycle scenario (letter Case A).
pub(crate) fn unicycle() -> &'static str {
    Scenario::builtin("unicycle").expect("the unicycle is built in")
}

/// The shipped quadrotor scenario (letter Case B).
pub(crate) fn quadrotor() -> &'static str {
    Scenario::builtin("quadrotor").expect("the quadrotor is built in")
}

/// `base` after `change` has edited the table that holds the last key of the dotted `path`.
pub(crate) fn edit(base: &str, path: &str, change: impl FnOnce(&mut Table, &str)) -> String {
    let mut table: Table = base.parse().expect("the base text is TOML");
    let (parents, key) = path.rsplit_once('.').unwrap_or(("", path));
    let mut node = &mut table;
    for part in parents.split('.').filter(|part| !part.is_empty()) {
        let child = node.entry(part).or_insert_with(|| Value::Table(Table::new()));
        node = child.as_table_mut().expect("the path runs through tables");
    }
    change(node, key);
    toml::to_string(&table).expect("a table serialises")
}

/// `base` with the value at the dotted `path` replaced (or added).
pub(crate) fn with(base: &str, path: &str, value: impl Into<Value>) -> String {
    edit(base, path, |table, key| drop(table.insert(key.to_owned(), value.into())))
}

/// `base` without the key at the dotted `path`.
pub(crate) fn without(base: &str, path: &str) -> String {
    edit(base, path, |table, key| assert!(table.remove(key).is_some(), "{path} is in the base text"))
}

/// A TOML array of floats.
fn floats(values: &[f64]) -> Value {
    Value::Array(values.iter().map(|&value| Value::Float(value)).collect())
}

/// A TOML matrix of floats, row by row.
fn matrix(rows: &[&[f64]]) -> Value {
    Value::Array(rows.iter().map(|row| floats(row)).collect())
}

/// A covariance table `{ diagonal = [..] }`.
fn diagonal(values: &[f64]) -> Value {
    let mut table = Table::new();
    table.insert("diagonal".to_owned(), floats(values));
    Value::Table(table)
}

/// The error of a text that must be rejected.
pub(crate) fn rejection(text: &str) -> ScenarioError {
    match Scenario::from_toml_str(text) {
        Ok(scenario) => panic!("accepted a broken scenario: {scenario:?}"),
        Err(error) => error,
    }
}

/// Asserts that `text` is rejected with a message containing every one of `needles`.
pub(crate) fn assert_rejected(text: &str, needles: &[&str]) {
    let message = rejection(text).to_string();
    for needle in needles {
        assert!(message.contains(needle), "{needle:?} is not in the message:\n{message}");
    }
}

#[test]
fn a_string_where_a_number_is_expected_names_the_key_and_the_value() {
    let text = with(unicycle(), "horizon.duration", "ten");
    let error = rejection(&text);
    assert!(matches!(error, ScenarioError::Parse { .. }), "{error:?}");
    let message = error.to_string();
    for needle in ["duration", "\"ten\"", "line"] {
        assert!(message.contains(needle), "{needle:?} is not in:\n{message}");
    }
}

#[test]
fn a_zero_variance_is_rejected() {
    let text = with(unicycle(), "sensor.noise_covariance", diagonal(&[0.0, 0.1]));
    assert_rejected(&text, &["sensor.noise_covariance.diagonal[0] = 0 must be positive"]);

    let full = matrix(&[&[0.1, 0.0, 0.0], &[0.0, 0.0, 0.0], &[0.0, 0.0, 0.05]]);
    let text = with(unicycle(), "estimation.initial_covariance", full);
    assert_rejected(&text, &["estimation.initial_covariance[1][1] = 0 must be positive"]);
}

#[test]
fn a_negative_variance_is_rejected() {
    let text = with(unicycle(), "estimation.initial_covariance", diagonal(&[0.1, -0.1, 0.05]));
    assert_rejected(&text, &["estimation.initial_covariance.diagonal[1] = -0.1 must be positive"]);

    let text = with(quadrotor(), "estimation.extended_prior_variance", floats(&[0.01, -2.0]));
    assert_rejected(&text, &["estimation.extended_prior_variance[1] = -2 must be positive"]);
}

#[test]
fn a_non_symmetric_matrix_names_the_entry() {
    let full = matrix(&[&[0.1, 0.0, 0.0], &[0.2, 0.1, 0.0], &[0.0, 0.0, 0.05]]);
    let text = with(unicycle(), "estimation.initial_covariance", full);
    assert_rejected(&text, &["estimation.initial_covariance[1][0] = 0.2", "estimation.initial_covariance[0][1] = 0"]);
}

#[test]
fn a_symmetric_matrix_that_is_not_positive_definite_is_rejected() {
    let text = with(unicycle(), "sensor.noise_covariance", matrix(&[&[0.1, 0.2], &[0.2, 0.1]]));
    let error = rejection(&text);
    match &error {
        ScenarioError::NotPositiveDefinite { field, smallest_eigenvalue } => {
            assert_eq!(field, "sensor.noise_covariance");
            approx::assert_relative_eq!(*smallest_eigenvalue, -0.1, epsilon = 1e-12);
        }
        other => panic!("expected NotPositiveDefinite, got {other:?}"),
    }
    assert!(error.to_string().contains("not positive definite"), "{error}");

    let positive = with(unicycle(), "sensor.noise_covariance", matrix(&[&[0.1, 0.05], &[0.05, 0.1]]));
    let accepted = Scenario::from_toml_str(&positive).expect("a full SPD matrix is valid");
    assert_eq!(accepted.noise_covariance().to_matrix()[(0, 1)], 0.05);
}

#[test]
fn a_degree_not_below_the_control_points_is_rejected() {
    let error = rejection(&with(unicycle(), "spline.degree", 7));
    assert_eq!(error.to_string(), "spline.degree = 7 must be smaller than spline.control_points = 6");
    assert_eq!(error.field(), Some("spline.degree"));
    assert_rejected(&with(unicycle(), "spline.degree", 6), &["spline.degree = 6 must be smaller"]);
}

#[test]
fn a_step_that_does_not_divide_the_duration_is_rejected() {
    let error = rejection(&with(unicycle(), "horizon.step", 0.3));
    assert_eq!(error.to_string(), "horizon.step = 0.3 does not divide horizon.duration = 10");
    let fine = with(unicycle(), "horizon.step", 0.25);
    assert_eq!(Scenario::from_toml_str(&fine).map(|scenario| scenario.steps()), Ok(40));
}

#[test]
fn an_initial_state_outside_the_bounds_names_component_and_bound() {
    let text = with(unicycle(), "estimation.initial_state", floats(&[16.0, 1.0, 0.0]));
    assert_rejected(&text, &["estimation.initial_state[0] = 16 (x)", "bounds.state.x = [0, 15]"]);
    let text = with(quadrotor(), "estimation.initial_state", floats(&[10.0, -1.0, 0.0, 0.0, 0.0, 0.0]));
    assert_rejected(&text, &["estimation.initial_state[1] = -1 (y)", "bounds.state.y"]);
}

#[test]
fn a_start_on_a_marker_is_rejected() {
    let text = with(unicycle(), "estimation.initial_state", floats(&[0.0, 5.0, 0.0]));
    assert_rejected(&text, &["estimation.initial_state", "(0, 5)", "sensor.markers[1]"]);
    let near = with(unicycle(), "estimation.initial_state", floats(&[0.0, 5.0 + 1e-5, 0.0]));
    assert!(Scenario::from_toml_str(&near).is_ok(), "10 micrometres away is off the marker");
}

#[test]
fn a_sensor_without_markers_is_rejected() {
    let text = with(unicycle(), "sensor.markers", Value::Array(Vec::new()));
    let text = with(&text, "sensor.noise_covariance", diagonal(&[]));
    assert_rejected(&text, &["sensor.markers is empty"]);
}

#[test]
fn arrays_of_the_wrong_length_name_the_field_too_long_as_well_as_too_short() {
    let markers = matrix(&[&[0.0, 0.0, 1.0], &[0.0, 5.0]]);
    assert_rejected(&with(unicycle(), "sensor.markers", markers), &["sensor.markers[0] has 3 entries, expected 2"]);
    let markers = matrix(&[&[0.0, 0.0], &[5.0]]);
    assert_rejected(&with(unicycle(), "sensor.markers", markers), &["sensor.markers[1] has 1 entry, expected 2"]);
    let long = with(unicycle(), "bounds.state.x", floats(&[0.0, 15.0, -99.0]));
    assert_rejected(&long, &["bounds.state.x has 3 entries, expected 2: [lower, upper]"]);
    let short = with(quadrotor(), "bounds.input.torque", floats(&[-1.0]));
    assert_rejected(&short, &["bounds.input.torque has 1 entry, expected 2: [lower, upper]"]);
}

#[test]
fn a_noise_covariance_whose_information_overflows_is_rejected() {
    let text = with(unicycle(), "sensor.noise_covariance", diagonal(&[1e-308, 0.1]));
    let scenario = Scenario::from_toml_str(&text).expect("positive definite");
    let error = flatsense::AnyProblem::from_scenario(&scenario).expect_err("(R dT)^-1 overflows");
    assert!(error.to_string().contains("sensor.noise_covariance is too small"), "{error}");
}

#[test]
fn duplicate_markers_name_both_indices() {
    let markers = matrix(&[&[0.0, 0.0], &[0.0, 5.0], &[0.0, 0.0]]);
    let text = with(unicycle(), "sensor.markers", markers);
    let text = with(&text, "sensor.noise_covariance", diagonal(&[0.1, 0.1, 0.1]));
    assert_rejected(&text, &["sensor.markers[2] = (0, 0)", "sensor.markers[0]"]);
}

#[test]
fn nan_is_rejected_wherever_it_is() {
    let text = unicycle().replace("[0.0, 5.0]", "[0.0, nan]");
    assert_rejected(&text, &["sensor.markers[1][1] = NaN must be finite"]);
    let text = with(quadrotor(), "robot.mass", f64::NAN);
    assert_rejected(&text, &["robot.mass = NaN"]);
    let text = with(unicycle(), "solver.ftol_rel", f64::NAN);
    assert_rejected(&text, &["solver.ftol_rel = NaN"]);
    let full = matrix(&[&[0.1, f64::NAN], &[f64::NAN, 0.1]]);
    assert_rejected(&with(unicycle(), "sensor.noise_covariance", full), &["sensor.noise_covariance[0][1] = NaN"]);
}

#[test]
fn infinity_is_rejected_wherever_it_is() {
    let text = unicycle().replace("duration = 10.0", "duration = inf");
    assert_rejected(&text, &["horizon.duration = inf must be finite"]);
    let text = unicycle().replace("x = [0.0, 15.0]", "x = [0.0, +inf]");
    assert_rejected(&text, &["bounds.state.x[1] = inf"]);
    let text = unicycle().replace("speed = 1.0", "speed = -inf");
    assert_rejected(&text, &["timing.speed = -inf"]);
}

#[test]
fn unknown_keys_are_rejected_at_every_level() {
    let cases = [
        ("colour", "colour"),
        ("spline.knots", "knots"),
        ("solver.tolerance", "tolerance"),
        ("timing.acceleration", "acceleration"),
        ("robot.track_width", "track_width"),
    ];
    for (path, needle) in cases {
        let message = rejection(&with(unicycle(), path, 1.0)).to_string();
        assert!(message.contains(needle) && message.contains("unknown field"), "{path}:\n{message}");
    }
    let mut covariance = Table::new();
    covariance.insert("diagonal".to_owned(), floats(&[0.1, 0.1]));
    covariance.insert("scale".to_owned(), Value::Float(2.0));
    let text = with(unicycle(), "sensor.noise_covariance", Value::Table(covariance));
    assert_rejected(&text, &["noise_covariance", "a covariance"]);
}

#[test]
fn wrong_dimensions_state_expected_and_found() {
    let text = with(unicycle(), "sensor.noise_covariance", diagonal(&[0.1, 0.1, 0.1]));
    assert_rejected(&text, &["sensor.noise_covariance.diagonal has length 3, expected 2"]);
    let text = with(unicycle(), "estimation.initial_state", floats(&[14.0, 1.0, 0.0, 0.0]));
    assert_rejected(&text, &["estimation.initial_state has length 4, expected 3"]);
    let rows = matrix(&[&[0.1, 0.0, 0.0], &[0.0, 0.1], &[0.0, 0.0, 0.05]]);
    let text = with(unicycle(), "estimation.initial_covariance", rows);
    assert_rejected(&text, &["estimation.initial_covariance[1] has length 2, expected 3"]);
    let text = with(unicycle(), "estimation.initial_covariance", matrix(&[&[0.1, 0.0], &[0.0, 0.1]]));
    assert_rejected(&text, &["estimation.initial_covariance has length 2, expected 3"]);
    let text = with(quadrotor(), "estimation.extended_prior_variance", floats(&[0.01]));
    assert_rejected(&text, &["estimation.extended_prior_variance has length 1, expected 2", "thrust_rate"]);
}

#[test]
fn an_unknown_bound_component_lists_the_valid_ones() {
    let text = with(unicycle(), "bounds.state.z", floats(&[0.0, 1.0]));
    assert_rejected(&text, &["bounds.state.z", "x, y, theta"]);
    let text = with(quadrotor(), "bounds.input.v", floats(&[0.0, 1.0]));
    assert_rejected(&text, &["bounds.input.v", "thrust, torque"]);
}

#[test]
fn constant_speed_on_the_quadrotor_is_rejected() {
    let text = quadrotor().replace("law = \"uniform\"", "law = \"constant_speed\"\nspeed = 1.0");
    let error = rejection(&text);
    let expected = "timing.law = constant_speed requires a robot of relative degree 2; planar_quadrotor has 4";
    assert_eq!(error.to_string(), expected);
}

/// One broken field: the dotted path, the new value, and what the message must contain.
struct Case {
    /// The scenario broken.
    base: fn() -> &'static str,
    /// The dotted path of the field.
    path: &'static str,
    /// Its new value.
    value: Value,
    /// Text the error message must contain.
    needle: &'static str,
}

/// A case on the unicycle.
fn on_unicycle(path: &'static str, value: impl Into<Value>, needle: &'static str) -> Case {
    Case { base: unicycle, path, value: value.into(), needle }
}

/// A case on the quadrotor.
fn on_quadrotor(path: &'static str, value: impl Into<Value>, needle: &'static str) -> Case {
    Case { base: quadrotor, path, value: value.into(), needle }
}

#[test]
fn every_other_invalid_value_names_its_field_and_value() {
    let cases = [
        on_quadrotor("robot.mass", 0.0, "robot.mass = 0 must be positive"),
        on_quadrotor("robot.inertia", -0.01, "robot.inertia = -0.01 must be positive"),
        on_quadrotor("robot.gravity", 0.0, "robot.gravity = 0 must be positive"),
        on_unicycle("robot.kind", "bicycle", "unknown variant `bicycle`"),
        on_unicycle("bounds.state.x", floats(&[15.0, 0.0]), "bounds.state.x = [15, 0] has its lower bound above"),
        on_unicycle("bounds.input.omega", floats(&[1.0, -1.0]), "bounds.input.omega = [1, -1]"),
        on_unicycle("bounds.singularity_margin", 0.0, "bounds.singularity_margin = 0 must be positive"),
        on_quadrotor("bounds.singularity_margin", -1.0, "bounds.singularity_margin = -1 must be positive"),
        on_unicycle("spline.degree", 0, "spline.degree = 0 must be at least 1"),
        on_quadrotor("spline.degree", 3, "spline.degree = 3 must be at least the relative degree 4"),
        on_unicycle("spline.degree", 1, "spline.degree = 1 must be at least the relative degree 2"),
        on_quadrotor("spline.control_points", 5, "spline.control_points = 5 must be at least 6"),
        on_unicycle("spline.control_points", 3, "spline.control_points = 3 must be at least 4"),
        on_unicycle("horizon.duration", 0.0, "horizon.duration = 0 must be positive"),
        on_unicycle("horizon.duration", -10.0, "horizon.duration = -10 must be positive"),
        on_unicycle("horizon.step", 0.0, "horizon.step = 0 must be positive"),
        on_unicycle("horizon.step", 20.0, "horizon.step = 20 exceeds horizon.duration = 10"),
        on_unicycle("horizon.step", 1e-9, "horizon.step = 0.000000001 gives 1e10 steps"),
        on_unicycle("timing.speed", 0.0, "timing.speed = 0 must be positive"),
        on_unicycle("timing.speed", 5.0, "timing.speed = 5 is outside [0.1, 4]"),
        on_unicycle("timing.speed", 0.05, "timing.speed = 0.05 is outside [0.1, 4]"),
        on_unicycle("timing.law", "uniform", "timing.speed is not a parameter of law = \"uniform\""),
        on_unicycle("information.mu", 0.0, "information.mu = 0 must be positive"),
        on_unicycle("solver.ftol_rel", -1e-8, "solver.ftol_rel = -0.00000001 must be positive"),
        on_unicycle("solver.xtol_rel", 0.0, "solver.xtol_rel = 0 must be positive"),
        on_unicycle("solver.constraint_tolerance", 0.0, "solver.constraint_tolerance = 0 must be"),
        on_unicycle("solver.max_seconds", 0.0, "solver.max_seconds = 0 must be positive"),
        on_unicycle("solver.max_iterations", 0, "solver.max_iterations = 0 must be at least 1"),
        on_unicycle("solver.algorithm", "newton", "unknown variant `newton`"),
        on_unicycle("solver.constraint_rows", "some", "unknown variant `some`"),
        on_unicycle("solver.block_samples", 0, "solver.block_samples = 0 must be at least 1"),
        on_quadrotor("solver.state_block_samples", 0, "solver.state_block_samples = 0 must be at least 1"),
        on_unicycle("solver.state_block_samples", -3, "-3"),
        on_unicycle("random.step", 0.0, "random.step = 0 must be positive"),
        on_unicycle("random.max_attempts", 0, "random.max_attempts = 0 must be at least 1"),
        on_unicycle("experiment.runs", 0, "experiment.runs = 0 must be at least 1"),
        on_unicycle("experiment.paths", 0, "experiment.paths = 0 must be at least 1"),
        on_unicycle("experiment.seed", -1, "-1"),
        on_unicycle("experiment.methods", Value::Array(Vec::new()), "experiment.methods is empty"),
        on_unicycle(
            "experiment.methods",
            vec!["as", "gradient"],
            "experiment.methods[1] = \"gradient\" is not a method",
        ),
        on_unicycle(
            "experiment.methods",
            vec!["as", "random", "as"],
            "experiment.methods[2] = \"as\" repeats experiment.methods[0]",
        ),
        on_unicycle("execution.truth", "sideways", "unknown variant `sideways`, expected `on_plan` or `perturbed`"),
        on_unicycle("execution.control", "closed", "unknown variant `closed`, expected `open_loop` or `tracking`"),
        on_unicycle("execution.poles", floats(&[-1.0, 0.0]), "execution.poles[1] = 0 is not strictly negative"),
        on_unicycle("execution.poles", floats(&[-1.0, 2.5]), "execution.poles[1] = 2.5 is not strictly negative"),
        on_unicycle(
            "execution.poles",
            floats(&[-1.0, -1.0, -2.0, -2.0]),
            "execution.poles has 4 poles; the unicycle has relative degree 2, so it needs 2",
        ),
        on_quadrotor("execution.poles", floats(&[-1.0, -2.0]), "the planar_quadrotor has relative degree 4"),
        on_unicycle("execution.poles", Value::Array(Vec::new()), "execution.poles has 0 poles"),
        on_unicycle("execution.speed", 1.0, "unknown field `speed`"),
        on_unicycle("online.replan_every", 0, "online.replan_every = 0 must be at least 1"),
        on_unicycle("online.replan_every", 100_000, "online.replan_every = 100000 is longer than the horizon"),
        on_unicycle("online.max_replan_ms", 0.0, "online.max_replan_ms = 0 must be positive"),
        on_unicycle("online.max_replan_ms", -5.0, "online.max_replan_ms = -5 must be positive"),
        on_unicycle("online.estimator", "kalman", "online.estimator = \"kalman\" is not an estimator (valid: ekf"),
        on_unicycle("online.horizon", 3, "unknown field `horizon`"),
        on_unicycle("online.ftol_rel", 0.0, "online.ftol_rel = 0 must be positive"),
        on_unicycle("online.constraint_tolerance", -1e-6, "online.constraint_tolerance = -0.000001 must be positive"),
        on_unicycle("online.constraint_tolerance", f64::NAN, "online.constraint_tolerance = NaN"),
        on_unicycle("online.max_replan_evaluations", 0, "online.max_replan_evaluations = 0 must be at least 1"),
        on_unicycle("online.max_replan_evaluations", -3, "invalid value: integer `-3`"),
        on_unicycle("experiment.estimators", Value::Array(Vec::new()), "experiment.estimators is empty"),
        on_unicycle(
            "experiment.estimators",
            vec!["ekf", "ukf2"],
            "experiment.estimators[1] = \"ukf2\" is not an estimator (valid: ekf, flat_ekf",
        ),
        on_unicycle(
            "experiment.estimators",
            vec!["flat_ekf", "flat_ekf"],
            "experiment.estimators[1] = \"flat_ekf\" repeats experiment.estimators[0]",
        ),
        on_quadrotor(
            "estimation.initial_state",
            floats(&[10.0, 1.0]),
            "estimation.initial_state has length 2, expected 6",
        ),
        on_unicycle(
            "estimation.extended_prior_variance",
            floats(&[0.0]),
            "estimation.extended_prior_variance[0] = 0 must be positive",
        ),
    ];
    let failures: Vec<String> = cases
        .iter()
        .filter_map(|case| {
            let text = with((case.base)(), case.path, case.value.clone());
            let outcome = Scenario::from_toml_str(&text).map_err(|error| error.to_string());
            match &outcome {
                Err(message) if message.contains(case.needle) => None,
                _ => Some(format!("{} = {}: {outcome:?}", case.path, case.value)),
            }
        })
        .collect();
    assert!(failures.is_empty(), "{} of {} cases failed:\n{}", failures.len(), cases.len(), failures.join("\n"));
}

#[test]
fn missing_speed_of_the_constant_speed_law_is_reported() {
    assert_rejected(&without(unicycle(), "timing.speed"), &["timing.speed is required"]);
}

#[test]
fn every_method_name_is_accepted() {
    let methods: Vec<&str> = METHOD_NAMES.to_vec();
    let text = with(unicycle(), "experiment.methods", methods.clone());
    let scenario = Scenario::from_toml_str(&text).expect("all methods are valid");
    assert_eq!(scenario.experiment.methods, methods);
    assert!(matches!(scenario.sensor.noise_covariance, Covariance::Diagonal { .. }));
}

/// One edit of the text, with positions taken modulo its length.
#[derive(Debug, Clone)]
enum Mutation {
    /// Delete the character at a position.
    DeleteChar(usize),
    /// Repeat the character at a position.
    DuplicateChar(usize),
    /// Replace the character at a position.
    ReplaceChar(usize, char),
    /// Insert a TOML-flavoured token at a position.
    Insert(usize, &'static str),
    /// Delete a line.
    DeleteLine(usize),
    /// Repeat a line.
    DuplicateLine(usize),
    /// Overwrite one line with a copy of another.
    CopyLine(usize, usize),
}

/// Tokens likely to reach deep into the parser and the checks.
const TOKENS: [&str; 16] = [
    "nan",
    "inf",
    "-",
    "0",
    "-1",
    "1e400",
    "18446744073709551616",
    "\"",
    "[",
    "]",
    "{",
    "}",
    "= \"x\"",
    "\n[robot]\n",
    "{ diagonal = [] }",
    "[[0.0, 0.0]]",
];

/// A random mutation.
fn mutation() -> impl Strategy<Value = Mutation> {
    let characters = prop_oneof![
        any::<char>(),
        prop::sample::select(vec!['"', '\'', '[', ']', '{', '}', '=', ',', '.', '-', '#', '\n', '0', '9', 'e']),
    ];
    prop_oneof![
        any::<usize>().prop_map(Mutation::DeleteChar),
        any::<usize>().prop_map(Mutation::DuplicateChar),
        (any::<usize>(), characters).prop_map(|(at, c)| Mutation::ReplaceChar(at, c)),
        (any::<usize>(), prop::sample::select(TOKENS.to_vec())).prop_map(|(at, t)| Mutation::Insert(at, t)),
        any::<usize>().prop_map(Mutation::DeleteLine),
        any::<usize>().prop_map(Mutation::DuplicateLine),
        (any::<usize>(), any::<usize>()).prop_map(|(to, from)| Mutation::CopyLine(to, from)),
    ]
}

/// `text` after one mutation.
fn mutate(text: &str, mutation: &Mutation) -> String {
    let mut chars: Vec<char> = text.chars().collect();
    let mut lines: Vec<&str> = text.lines().collect();
    let (char_count, line_count) = (chars.len().max(1), lines.len().max(1));
    match *mutation {
        Mutation::DeleteChar(at) if !chars.is_empty() => {
            chars.remove(at % char_count);
        }
        Mutation::DuplicateChar(at) if !chars.is_empty() => chars.insert(at % char_count, chars[at % char_count]),
        Mutation::ReplaceChar(at, c) if !chars.is_empty() => chars[at % char_count] = c,
        Mutation::Insert(at, token) => {
            let at = at % (chars.len() + 1);
            chars.splice(at..at, token.chars());
        }
        Mutation::DeleteLine(at) if !lines.is_empty() => {
            return remove_line(&mut lines, at % line_count);
        }
        Mutation::DuplicateLine(at) if !lines.is_empty() => {
            lines.insert(at % line_count, lines[at % line_count]);
            return lines.join("\n");
        }
        Mutation::CopyLine(to, from) if !lines.is_empty() => {
            lines[to % line_count] = lines[from % line_count];
            return lines.join("\n");
        }
        _ => {}
    }
    chars.into_iter().collect()
}

/// The lines joined again without line `at`.
fn remove_line(lines: &mut Vec<&str>, at: usize) -> String {
    lines.remove(at);
    lines.join("\n")
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2048, ..ProptestConfig::default() })]

    /// Whatever the text, parsing returns; what it accepts is valid and round-trips.
    #[test]
    fn mutated_text_never_panics(mutations in prop::collection::vec(mutation(), 1..6)) {
        let text = mutations.iter().fold(unicycle().to_owned(), |text, m| mutate(&text, m));
        if let Ok(scenario) = Scenario::from_toml_str(&text) {
            prop_assert_eq!(scenario.validate(), Ok(()));
            let written = scenario.to_toml_string();
            prop_assert_eq!(Scenario::from_toml_str(&written), Ok(scenario.resolved()));
        }
    }
}

#[test]
fn a_name_with_a_control_character_is_rejected() {
    let text = with(unicycle(), "name", "red\u{1b}[31m");
    assert_rejected(&text, &["name", "U+001B", "printable"]);
    let text = with(unicycle(), "name", "two\nlines");
    assert_rejected(&text, &["name", "U+000A"]);
}

#[test]
fn a_mu_where_the_mu_norm_underflows_is_rejected() {
    let text = with(unicycle(), "information.mu", 1e-300);
    assert_rejected(&text, &["information.mu = 1e-300 is below 0.01", "underflows"]);
    let text = with(unicycle(), "information.mu", 0.01);
    assert!(Scenario::from_toml_str(&text).is_ok());
}
