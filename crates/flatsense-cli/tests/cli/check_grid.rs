//! `flatsense evaluate --check-grid N`: a plan's bounds checked on a grid `N` times finer than
//! the half-step samples, and the grids that are refused (exit 2, naming the flag); a path that
//! cannot be sampled at all, reported method by method.

use crate::common::{failure, one_object, path_str, success, temp_dir};

/// A unicycle plan whose curve turns back within its last step: feasible at the samples but for
/// the timing guard, `omega` far above its bound between them.
const TURNING: &str = r#"{"control_points": [[14.0, 1.0], [12.859979126503795, 1.0],
    [9.762994253212838, 2.204694071180362], [7.396985452230262, 4.435667051573197],
    [5.857362357450272, 6.504440999663604], [6.168925230641866, 6.083065936453352]]}"#;

#[test]
fn evaluate_checks_the_plan_on_the_grid_asked_for() {
    let dir = temp_dir("check-grid");
    let plan = dir.join("turning.json");
    std::fs::write(&plan, TURNING).expect("write");
    let at = |grid: &str| {
        one_object(&success(&["evaluate", "unicycle", "--plan", path_str(&plan), "--json", "--check-grid", grid]))
    };
    let (ten, hundred) = (at("10"), at("100"));
    let default = one_object(&success(&["evaluate", "unicycle", "--plan", path_str(&plan), "--json"]));
    assert_eq!(default["check_grid"], 10);
    assert_eq!(default["max_violation_fine"], ten["max_violation_fine"]);
    assert_eq!(hundred["check_grid"], 100);
    assert_eq!(hundred["feasible_between_samples"], false);
    let fine = hundred["max_violation_fine"].as_f64().expect("a number");
    assert!(fine > 100.0 && fine > ten["max_violation_fine"].as_f64().expect("a number"), "{hundred:?}");
    let worst = hundred["worst_constraint_fine"].as_str().expect("a string");
    assert!(worst.starts_with("bounds.input.omega upper at t = 9.84"), "{worst}");
    let table = success(&["evaluate", "unicycle", "--plan", path_str(&plan), "--check-grid", "100"]);
    assert!(table.contains("max_violation_fine") && table.contains("100x finer"), "{table}");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_grid_that_is_not_a_positive_integer_or_too_fine_is_refused_naming_the_flag() {
    let dir = temp_dir("check-grid-refused");
    let plan = dir.join("turning.json");
    std::fs::write(&plan, TURNING).expect("write");
    for bad in ["0", "-3", "1.5", "ten", "18446744073709551616"] {
        let flag = format!("--check-grid={bad}");
        failure(&["evaluate", "unicycle", "--plan", path_str(&plan), &flag], &["--check-grid", bad]);
    }
    // 200 half steps: at most 4999 times finer within a million samples
    failure(
        &["evaluate", "unicycle", "--plan", path_str(&plan), "--check-grid", "5000"],
        &["--check-grid", "5000", "4999"],
    );
    success(&["evaluate", "unicycle", "--plan", path_str(&plan), "--check-grid", "4999"]);
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_path_that_cannot_be_sampled_is_reported_method_by_method() {
    let dir = temp_dir("unsampleable");
    let plan = dir.join("still.json");
    std::fs::write(&plan, serde_json::json!({ "control_points": vec![[1.0, 1.0]; 6] }).to_string()).expect("write");
    let out = success(&["evaluate", "unicycle", "--plan", path_str(&plan), "--json"]);
    let e: serde_json::Value = serde_json::from_str(&out).expect("JSON");
    assert_eq!(e["feasible"], false);
    assert!(e["worst_constraint"].as_str().is_some_and(|w| w.contains("zero parametric speed")), "{e}");
    for (method, result) in e["methods"].as_object().expect("methods") {
        assert!(result["error"].as_str().is_some_and(|w| w.contains("zero parametric speed")), "{method}: {result}");
    }
    let _ = std::fs::remove_dir_all(dir);
}
