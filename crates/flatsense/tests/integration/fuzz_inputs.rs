//! Fuzzed scenarios: mutated scenario text of both shipped robots, pushed through parse, validate,
//! Problem 1 and one evaluation (6000 cases; the plans are in `fuzz_plans.rs`). Every case must end
//! in an error or a valid result — never a panic — and an `Ok` evaluation must hold only finite
//! numbers, or, for a path that cannot be sampled, every method's error and no number.
//!
//! `scenario_errors.rs` already mutates the unicycle's text character by character (2048 cases);
//! this file mutates the *values*: it replaces the numbers of both scenarios with zeros,
//! negatives, huge, tiny, subnormal, non-finite and integral values, and goes on past validation
//! into the library. Run with `--nocapture` to see how deep the cases reach.

use crate::common::{QUADROTOR_PATH, UNICYCLE_PATH};
use flatsense::AnyProblem;
use flatsense::plan::{InitialGuess, initial_decision};
use flatsense::problem::Evaluation;
use flatsense::scenario::Scenario;
use flatsense::with_problem;
use proptest::prelude::*;
use proptest::test_runner::{Config, TestCaseError, TestRunner};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, mpsc};
use std::time::Duration;

/// Most sampling steps and control points a mutated scenario may have to be evaluated: larger
/// ones are valid but cost up to seconds each (validation allows `1e7` steps).
const MAX_EVALUATED_STEPS: usize = 2000;
const MAX_EVALUATED_POINTS: usize = 40;

/// Largest spline a mutated scenario may have to be built: validation sets no upper limit on
/// `spline.control_points` or `spline.degree`, and `BSpline::new` allocates the knot vector, so
/// `control_points = 1000000000` (which validates) aborts the process for want of 8 GB; see
/// [`a_spline_too_large_to_allocate_is_rejected_by_validation`].
const MAX_BUILT_POINTS: usize = 10_000;

/// One edit of a text.
#[derive(Debug, Clone)]
enum Edit {
    /// Replace the `n`-th number (modulo their count) by this literal.
    Number(usize, String),
    /// Delete the character at a position (modulo the length).
    Delete(usize),
    /// Repeat the character at a position.
    Duplicate(usize),
    /// Replace the character at a position.
    Replace(usize, char),
    /// Delete a line.
    DeleteLine(usize),
    /// Repeat a line.
    DuplicateLine(usize),
}

/// A float as TOML or JSON writes it (`nan` and `inf` only in TOML).
fn float_literal(v: f64) -> String {
    if v.is_nan() {
        "nan".into()
    } else if v.is_infinite() {
        if v > 0.0 { "inf".into() } else { "-inf".into() }
    } else {
        format!("{v:?}")
    }
}

/// Numbers that reach the edges: zeros, signs, huge, tiny, subnormal, non-finite, integers of every
/// size, and ordinary values near the shipped ones.
fn number_literal() -> impl Strategy<Value = String> {
    prop_oneof![
        3 => prop::sample::select(vec![
            0.0, -0.0, -1.0, 1.0, 1e-300, -1e-300, 5e-324, 1e300, -1e300, f64::MAX, f64::MIN_POSITIVE,
            1e-9, 1e9, 0.5, 2.0, 14.0, 15.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY,
        ])
        .prop_map(float_literal),
        3 => (-20.0..20.0f64).prop_map(float_literal),
        2 => any::<f64>().prop_map(float_literal),
        2 => (0i64..12).prop_map(|i| i.to_string()),
        1 => any::<i64>().prop_map(|i| i.to_string()),
        1 => Just("18446744073709551616".to_string()),
        1 => Just("1e400".to_string()),
    ]
}

fn edit() -> impl Strategy<Value = Edit> {
    let characters = prop_oneof![
        any::<char>(),
        prop::sample::select(vec!['"', '[', ']', '{', '}', '=', ',', '.', '-', '\n', '0', '1', '9', 'e']),
    ];
    prop_oneof![
        6 => (any::<usize>(), number_literal()).prop_map(|(n, v)| Edit::Number(n, v)),
        1 => any::<usize>().prop_map(Edit::Delete),
        1 => any::<usize>().prop_map(Edit::Duplicate),
        1 => (any::<usize>(), characters).prop_map(|(at, c)| Edit::Replace(at, c)),
        1 => any::<usize>().prop_map(Edit::DeleteLine),
        1 => any::<usize>().prop_map(Edit::DuplicateLine),
    ]
}

/// Byte ranges of the numbers in `text` outside comments: maximal runs of `[0-9.eE+-_]` that
/// start with a digit, or with `-`/`+` followed by a digit.
fn number_spans(text: &str) -> Vec<(usize, usize)> {
    let bytes = text.as_bytes();
    let mut spans = Vec::new();
    let (mut i, mut in_comment, mut in_string) = (0, false, false);
    while i < bytes.len() {
        let b = bytes[i];
        match b {
            b'\n' => in_comment = false,
            b'#' if !in_string => in_comment = true,
            b'"' if !in_comment => in_string = !in_string,
            _ => {}
        }
        let signed = (b == b'-' || b == b'+') && bytes.get(i + 1).is_some_and(u8::is_ascii_digit);
        let previous_is_word = i > 0 && (bytes[i - 1].is_ascii_alphanumeric() || bytes[i - 1] == b'_');
        if !in_comment && !in_string && !previous_is_word && (b.is_ascii_digit() || signed) {
            let start = i;
            i += 1;
            while i < bytes.len() && matches!(bytes[i], b'0'..=b'9' | b'.' | b'e' | b'E' | b'+' | b'-' | b'_') {
                i += 1;
            }
            spans.push((start, i));
            continue;
        }
        i += 1;
    }
    spans
}

/// `text` after one edit (positions modulo the text's size; character edits on char boundaries).
fn apply(text: &str, edit: &Edit) -> String {
    let chars: Vec<char> = text.chars().collect();
    let lines: Vec<&str> = text.lines().collect();
    let at = |n: usize, len: usize| if len == 0 { 0 } else { n % len };
    match edit {
        Edit::Number(n, literal) => {
            let spans = number_spans(text);
            if spans.is_empty() {
                return text.to_owned();
            }
            let (start, end) = spans[n % spans.len()];
            format!("{}{literal}{}", &text[..start], &text[end..])
        }
        Edit::Delete(n) => {
            let mut c = chars;
            if !c.is_empty() {
                c.remove(at(*n, c.len()));
            }
            c.into_iter().collect()
        }
        Edit::Duplicate(n) => {
            let mut c = chars;
            if !c.is_empty() {
                let i = at(*n, c.len());
                c.insert(i, c[i]);
            }
            c.into_iter().collect()
        }
        Edit::Replace(n, ch) => {
            let mut c = chars;
            if !c.is_empty() {
                let i = at(*n, c.len());
                c[i] = *ch;
            }
            c.into_iter().collect()
        }
        Edit::DeleteLine(n) => {
            let mut l = lines;
            if !l.is_empty() {
                l.remove(at(*n, l.len()));
            }
            l.join("\n")
        }
        Edit::DuplicateLine(n) => {
            let mut l = lines;
            if !l.is_empty() {
                let i = at(*n, l.len());
                l.insert(i, l[i]);
            }
            l.join("\n")
        }
    }
}

/// Fails the case unless every number of an `Ok` evaluation is finite and consistent.
pub(crate) fn check_evaluation(e: &Evaluation) -> Result<(), TestCaseError> {
    for (method, m) in &e.methods {
        if let Some(error) = &m.error {
            // a Gramian that cannot be computed is named, never a number
            prop_assert!(m.gramian.is_empty() && !error.is_empty(), "{method}: {error} beside a Gramian");
            continue;
        }
        prop_assert!(m.gramian.iter().flatten().all(|x| x.is_finite()), "{method}: non-finite Gramian");
        prop_assert!(m.lambda_min.is_finite() && m.lambda_min > 0.0, "{method}: lambda_min {}", m.lambda_min);
        prop_assert!(m.mu_norm.is_finite() && m.mu_norm >= 0.0, "{method}: mu_norm {}", m.mu_norm);
    }
    prop_assert_eq!(e.methods.len(), 4);
    if e.initial_state.is_empty() {
        // a path that cannot be sampled: every method names why, the path is infeasible by an
        // infinite violation that names the reason, and no state is a number
        prop_assert!(e.methods.values().all(|m| m.error.is_some()), "an unsampled path with a Gramian");
        prop_assert!(e.max_violation == f64::INFINITY && !e.feasible && !e.worst_constraint.is_empty());
        prop_assert!(e.final_state.is_empty() && e.positions.is_empty());
        return Ok(());
    }
    prop_assert!(e.max_violation.is_finite() && e.max_violation >= 0.0, "max_violation {}", e.max_violation);
    prop_assert_eq!(e.feasible, e.max_violation <= flatsense::problem::FEASIBILITY_TOLERANCE);
    prop_assert!(e.path_length.is_finite() && e.path_length >= 0.0, "path_length {}", e.path_length);
    let states = e.initial_state.iter().chain(&e.final_state);
    prop_assert!(states.copied().all(f64::is_finite), "non-finite state");
    prop_assert!(e.positions.iter().flatten().all(|x| x.is_finite()), "non-finite position");
    Ok(())
}

/// A path of `count` control points for a mutated scenario: the shipped one when the count
/// matches, else a straight line from the start position.
pub(crate) fn path_for(scenario: &Scenario, shipped: &[[f64; 2]]) -> Vec<Vec<f64>> {
    let count = scenario.spline.control_points;
    if count == shipped.len() {
        return shipped.iter().map(|p| p.to_vec()).collect();
    }
    let q0 = &scenario.estimation.initial_state;
    let (x, y) = (q0.first().copied().unwrap_or(0.0), q0.get(1).copied().unwrap_or(0.0));
    (0..count)
        .map(|i| {
            let t = i as f64 / (count.max(2) - 1) as f64;
            vec![x - 8.0 * t, y + 6.0 * t * t]
        })
        .collect()
}

/// How far the cases got.
#[derive(Default)]
pub(crate) struct Depth {
    pub(crate) cases: AtomicUsize,
    pub(crate) parsed: AtomicUsize,
    pub(crate) validated: AtomicUsize,
    pub(crate) built: AtomicUsize,
    pub(crate) evaluated: AtomicUsize,
    pub(crate) random_path: AtomicUsize,
}

impl Depth {
    pub(crate) fn count(&self, counter: &AtomicUsize) {
        counter.fetch_add(1, Ordering::Relaxed);
    }
    pub(crate) fn get(counter: &AtomicUsize) -> usize {
        counter.load(Ordering::Relaxed)
    }
}

/// Parse, validate, build Problem 1, evaluate a path and draw a (short) random start.
fn scenario_case(robot: &str, edits: &[Edit], depth: &Depth) -> Result<(), TestCaseError> {
    depth.count(&depth.cases);
    let shipped = Scenario::builtin(robot).expect("shipped scenario");
    let text = edits.iter().fold(shipped.to_owned(), |t, e| apply(&t, e));
    if toml::from_str::<Scenario>(&text).is_ok() {
        depth.count(&depth.parsed);
    }
    let Ok(mut scenario) = Scenario::from_toml_str(&text) else { return Ok(()) };
    depth.count(&depth.validated);
    prop_assert_eq!(scenario.validate(), Ok(()));
    if scenario.spline.control_points > MAX_BUILT_POINTS {
        return Ok(());
    }
    let Ok(problem) = AnyProblem::from_scenario(&scenario) else { return Ok(()) };
    depth.count(&depth.built);
    if scenario.steps() > MAX_EVALUATED_STEPS || scenario.spline.control_points > MAX_EVALUATED_POINTS {
        return Ok(());
    }
    let path = path_for(&scenario, if robot == "unicycle" { &UNICYCLE_PATH } else { &QUADROTOR_PATH });
    if let Ok(e) = problem.evaluate(&path) {
        depth.count(&depth.evaluated);
        check_evaluation(&e)?;
    }
    // a few random draws (the default 20000 attempts may take seconds on an infeasible scenario)
    scenario.random.max_attempts = scenario.random.max_attempts.min(5);
    let problem = AnyProblem::from_scenario(&scenario).map_err(|e| TestCaseError::fail(e.to_string()))?;
    let drawn = with_problem!(&problem, |p| initial_decision(p, InitialGuess::Random { seed: 1, index: 0 }));
    if let Ok(x) = drawn {
        depth.count(&depth.random_path);
        prop_assert!(x.iter().all(|v| v.is_finite()), "non-finite random decision vector");
    }
    Ok(())
}

#[test]
fn mutated_scenarios_give_an_error_or_a_finite_evaluation() {
    let report = with_watchdog("scenario", |last| {
        let depth = Depth::default();
        let mut runner = TestRunner::new(Config { cases: 6000, failure_persistence: None, ..Config::default() });
        let strategy = (prop::bool::ANY, prop::collection::vec(edit(), 1..4));
        let result = runner.run(&strategy, |(unicycle, edits)| {
            let robot = if unicycle { "unicycle" } else { "quadrotor" };
            record(last, &format!("{robot} {edits:?}"));
            scenario_case(robot, &edits, &depth)
        });
        let n = |c: &AtomicUsize| Depth::get(c);
        let counts = format!(
            "scenario cases: {} run, {} parsed, {} validated, {} built, {} evaluated Ok, {} with a random start",
            n(&depth.cases),
            n(&depth.parsed),
            n(&depth.validated),
            n(&depth.built),
            n(&depth.evaluated),
            n(&depth.random_path)
        );
        println!("{counts}");
        result.map_err(|e| format!("{e}\n{counts}"))?;
        // the mutations must reach past validation into the library, or the test proves little
        if n(&depth.validated) * 10 < n(&depth.cases) || n(&depth.evaluated) * 20 < n(&depth.cases) {
            return Err(format!("too few cases reach the library: {counts}"));
        }
        Ok(())
    });
    if let Err(e) = report {
        panic!("{e}");
    }
}

/// Found by the fuzzing above: a scenario whose spline cannot be allocated passes validation, and
/// building its Problem 1 (as every CLI subcommand does, `scenario check` included) aborts the
/// process ("memory allocation of 8000000048 bytes failed") instead of reporting the field. Only
/// the validation is called here, so the test allocates nothing.
#[test]
fn a_spline_too_large_to_allocate_is_rejected_by_validation() {
    for robot in ["unicycle", "quadrotor"] {
        let text = Scenario::builtin(robot).expect("shipped");
        let shipped = if robot == "unicycle" { "control_points = 6" } else { "control_points = 8" };
        assert!(text.contains(shipped));
        let huge = text.replace(shipped, "control_points = 1000000000");
        match Scenario::from_toml_str(&huge) {
            Err(e) => assert_eq!(e.field(), Some("spline.control_points"), "{robot}: {e}"),
            Ok(_) => panic!("{robot}: spline.control_points = 1e9 (an 8 GB knot vector) passes validation"),
        }
    }
}

/// Found by the fuzzing below: a unicycle plan whose first control point has a coordinate of 1e154
/// or more (finite, so `Problem::control_points` accepts it) never returns from `evaluate`: the
/// parametric speed `||gamma'(s)||` overflows to infinity, the arc-length Newton step of the
/// constant-speed law becomes NaN, and `timing::arc_length` loops forever on a NaN upper limit.
/// `flatsense evaluate` hangs on such a plan file. The call runs on a thread with a deadline.
#[test]
fn a_control_point_at_1e300_is_an_error_or_a_result_not_a_hang() {
    for (robot, path) in [("unicycle", &UNICYCLE_PATH[..]), ("quadrotor", &QUADROTOR_PATH[..])] {
        for (index, value) in [(0, 1e154), (0, 1e300), (path.len() - 1, 1e300), (2, -1e300)] {
            let mut points: Vec<Vec<f64>> = path.iter().map(|p| p.to_vec()).collect();
            points[index][0] = value;
            let report = with_watchdog_for(Duration::from_secs(20), "evaluate", move |_| {
                let problem = AnyProblem::from_scenario(&Scenario::load(robot).expect("shipped")).expect("valid");
                match problem.evaluate(&points) {
                    Ok(e) => check_evaluation(&e).map_err(|e| e.to_string()),
                    Err(_) => Ok(()),
                }
            });
            if let Err(e) = report {
                panic!("{robot}, control_points[{index}][0] = {value:e}: {e}");
            }
        }
    }
}

/// Stores the current case, to be reported if the run hangs.
pub(crate) fn record(last: &Mutex<String>, case: &str) {
    if let Ok(mut l) = last.lock() {
        l.clear();
        l.push_str(case);
    }
}

/// Longest a fuzz run may take before it counts as hung (it takes a few seconds in release).
const WATCHDOG: Duration = Duration::from_secs(60);

/// Runs `run` on a thread and waits at most [`WATCHDOG`]: a case that never returns fails the test
/// with that case instead of hanging CI (the stuck thread ends with the test process).
pub(crate) fn with_watchdog(
    name: &str,
    run: impl FnOnce(&Mutex<String>) -> Result<(), String> + Send + 'static,
) -> Result<(), String> {
    with_watchdog_for(WATCHDOG, name, run)
}

/// [`with_watchdog`] with a given deadline.
fn with_watchdog_for(
    deadline: Duration,
    name: &str,
    run: impl FnOnce(&Mutex<String>) -> Result<(), String> + Send + 'static,
) -> Result<(), String> {
    let last = Arc::new(Mutex::new(String::new()));
    let (tx, rx) = mpsc::channel();
    let shared = Arc::clone(&last);
    std::thread::spawn(move || {
        let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| run(&shared)));
        let _ = tx.send(outcome.unwrap_or_else(|_| Err("the fuzz loop panicked outside a case".into())));
    });
    match rx.recv_timeout(deadline) {
        Ok(result) => result,
        Err(_) => {
            let case = last.lock().map(|l| l.clone()).unwrap_or_default();
            Err(format!("the {name} run did not finish in {deadline:?}; the case running: {case}"))
        }
    }
}
