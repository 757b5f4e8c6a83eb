//! Fuzzed plans: mutated plan JSON pushed through the plan format, the initial-guess conversion and
//! the evaluation of a valid scenario (4000 cases). Every case must end in an error or a valid
//! result, never a panic, and an `Ok` evaluation must hold only finite numbers.

use crate::common::{QUADROTOR_PATH, UNICYCLE_PATH};
use crate::fuzz_inputs::{Depth, check_evaluation, record, with_watchdog};
use flatsense::AnyProblem;
use flatsense::plan::{InitialGuess, initial_decision};
use flatsense::scenario::Scenario;
use flatsense::with_problem;
use proptest::prelude::*;
use proptest::test_runner::{Config, TestCaseError, TestRunner};
use std::sync::atomic::AtomicUsize;

/// One edit of a plan's control points, before it is written as JSON text.
#[derive(Debug, Clone)]
enum PlanEdit {
    /// Replace coordinate `d` of point `i` (both modulo) by a JSON literal.
    Coordinate(usize, usize, String),
    /// Remove a point.
    RemovePoint(usize),
    /// Repeat a point.
    DuplicatePoint(usize),
    /// Append a coordinate to a point.
    ExtraCoordinate(usize, String),
    /// Remove a coordinate of a point.
    DropCoordinate(usize),
    /// Move point `i` by `(dx, dy)`.
    Shift(usize, f64, f64),
}

/// JSON literals for a coordinate: numbers of every kind, and a few that are not numbers.
fn json_literal() -> impl Strategy<Value = String> {
    let finite = |v: f64| if v.is_finite() { format!("{v:?}") } else { "1e400".to_string() };
    prop_oneof![
        4 => prop::sample::select(vec![
            0.0, -0.0, -1.0, 1e-300, 5e-324, 1e300, -1e300, f64::MAX, 1e9, 0.0, 5.0, 14.0, 1.0, 10.0,
        ])
        .prop_map(finite),
        4 => (-30.0..30.0f64).prop_map(finite),
        2 => any::<f64>().prop_map(finite),
        1 => prop::sample::select(vec!["1e400", "-1e400", "\"NaN\"", "null", "true", "[]", "\"1\"", "1e-400"])
            .prop_map(str::to_string),
    ]
}

fn plan_edit() -> impl Strategy<Value = PlanEdit> {
    prop_oneof![
        6 => (any::<usize>(), any::<usize>(), json_literal()).prop_map(|(i, d, v)| PlanEdit::Coordinate(i, d, v)),
        1 => any::<usize>().prop_map(PlanEdit::RemovePoint),
        1 => any::<usize>().prop_map(PlanEdit::DuplicatePoint),
        1 => (any::<usize>(), json_literal()).prop_map(|(i, v)| PlanEdit::ExtraCoordinate(i, v)),
        1 => any::<usize>().prop_map(PlanEdit::DropCoordinate),
        4 => (any::<usize>(), -3.0..3.0f64, -3.0..3.0f64).prop_map(|(i, dx, dy)| PlanEdit::Shift(i, dx, dy)),
    ]
}

/// The plan file text of `path` after `edits` (coordinates as JSON literals).
fn plan_text(path: &[[f64; 2]], edits: &[PlanEdit]) -> String {
    let mut points: Vec<Vec<String>> = path.iter().map(|p| p.iter().map(|v| format!("{v:?}")).collect()).collect();
    for edit in edits {
        let len = points.len().max(1);
        match edit {
            PlanEdit::Coordinate(i, d, v) if !points.is_empty() => {
                let p = &mut points[i % len];
                if !p.is_empty() {
                    let at = d % p.len();
                    p[at] = v.clone();
                }
            }
            PlanEdit::RemovePoint(i) if !points.is_empty() => {
                points.remove(i % len);
            }
            PlanEdit::DuplicatePoint(i) if !points.is_empty() => {
                let p = points[i % len].clone();
                points.insert(i % len, p);
            }
            PlanEdit::ExtraCoordinate(i, v) if !points.is_empty() => points[i % len].push(v.clone()),
            PlanEdit::DropCoordinate(i) if !points.is_empty() => {
                points[i % len].pop();
            }
            PlanEdit::Shift(i, dx, dy) if !points.is_empty() => {
                let p = &mut points[i % len];
                for (c, delta) in p.iter_mut().zip([dx, dy]) {
                    if let Ok(v) = c.parse::<f64>() {
                        *c = format!("{:?}", v + delta);
                    }
                }
            }
            _ => {}
        }
    }
    let rows: Vec<String> = points.iter().map(|p| format!("[{}]", p.join(", "))).collect();
    format!("{{\"description\": \"fuzzed\", \"control_points\": [{}]}}", rows.join(", "))
}

/// The plan format of `flatsense evaluate` (other keys ignored).
#[derive(serde::Deserialize)]
struct PlanFile {
    control_points: Vec<Vec<f64>>,
}

#[test]
fn mutated_plans_give_an_error_or_a_finite_evaluation() {
    let report = with_watchdog("plan", |last| {
        let problems = [
            AnyProblem::from_scenario(&Scenario::load("unicycle").expect("shipped")).expect("valid"),
            AnyProblem::from_scenario(&Scenario::load("quadrotor").expect("shipped")).expect("valid"),
        ];
        let depth = Depth::default();
        let mut runner = TestRunner::new(Config { cases: 4000, failure_persistence: None, ..Config::default() });
        let strategy = (prop::bool::ANY, prop::collection::vec(plan_edit(), 1..4));
        let result = runner.run(&strategy, |(unicycle, edits)| {
            depth.count(&depth.cases);
            let (problem, path) =
                if unicycle { (&problems[0], &UNICYCLE_PATH[..]) } else { (&problems[1], &QUADROTOR_PATH[..]) };
            let text = plan_text(path, &edits);
            record(last, &format!("{} {text}", if unicycle { "unicycle" } else { "quadrotor" }));
            plan_case(problem, &text, &depth)
        });
        let n = |c: &AtomicUsize| Depth::get(c);
        let counts = format!(
            "plan cases: {} run, {} parsed, {} evaluated Ok, {} accepted as initial guesses",
            n(&depth.cases),
            n(&depth.parsed),
            n(&depth.evaluated),
            n(&depth.validated)
        );
        println!("{counts}");
        result.map_err(|e| format!("{e}\n{counts}"))?;
        if n(&depth.evaluated) * 5 < n(&depth.cases) || n(&depth.validated) * 20 < n(&depth.cases) {
            return Err(format!("too few plans reach the evaluation: {counts}"));
        }
        Ok(())
    });
    if let Err(e) = report {
        panic!("{e}");
    }
}

/// Parse a plan's text as `flatsense evaluate` does, evaluate it, and convert it to an initial
/// guess (whose pinned points must then agree with the start).
fn plan_case(problem: &AnyProblem, text: &str, depth: &Depth) -> Result<(), TestCaseError> {
    let Ok(plan) = serde_json::from_str::<PlanFile>(text) else { return Ok(()) };
    depth.count(&depth.parsed);
    prop_assert!(plan.control_points.iter().flatten().all(|v| v.is_finite()), "serde read a non-finite number");
    if let Ok(e) = problem.evaluate(&plan.control_points) {
        depth.count(&depth.evaluated);
        check_evaluation(&e)?;
    }
    let guess = with_problem!(problem, |p| initial_decision(p, InitialGuess::Points(&plan.control_points)));
    if let Ok(x) = guess {
        depth.count(&depth.validated);
        prop_assert!(x.iter().all(|v| v.is_finite()), "non-finite decision vector");
        // an accepted guess starts at q0 (its first control point is the start position)
        let q0 = with_problem!(problem, |p| [p.initial_state[0], p.initial_state[1]]);
        let p1 = &plan.control_points[0];
        let gap = (p1[0] - q0[0]).hypot(p1[1] - q0[1]);
        prop_assert!(gap <= 1e-6 * (1.0 + q0[0].hypot(q0[1])), "accepted a guess starting at {p1:?}, not at q0");
    }
    Ok(())
}
