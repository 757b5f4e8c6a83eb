//! The `flatsense` binary end to end: the JSON of `evaluate` and `plan`, plan files
//! read back as initial guesses, `scenario show|check`, a smoke `experiment` of both scenarios
//! with every output file, results independent of `--threads`, the refusal to overwrite another
//! run, and bad inputs that exit with code 2, without a panic and without leaving a file behind.
//! One file: every subcommand's contract, read side by side.

use crate::common::{failure, flatsense, one_object, path_str, stdout, success, temp_dir, without_timing};
use flatsense::scenario::Scenario;
use serde_json::Value;
use std::path::Path;
use std::process::Command;

/// A shipped file of the repository.
fn repository_file(relative: &str) -> String {
    format!("{}/../../{relative}", env!("CARGO_MANIFEST_DIR"))
}

fn number(v: &Value, what: &str) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("{what} = {v} is not a number"))
}

/// A `rows x cols` matrix of numbers.
fn matrix(v: &Value, rows: usize, cols: usize, what: &str) -> Vec<Vec<f64>> {
    let m: Vec<Vec<f64>> = serde_json::from_value(v.clone()).unwrap_or_else(|e| panic!("{what}: {e}"));
    assert_eq!(m.len(), rows, "{what}: rows");
    assert!(m.iter().all(|r| r.len() == cols), "{what}: columns");
    assert!(m.iter().flatten().all(|x| x.is_finite()));
    m
}

/// The shipped quadrotor path (from rest at the start, hover thrust) as a plan file.
const QUADROTOR_PLAN: &str = r#"{"control_points": [[10.0, 1.0], [10.0, 1.0], [10.0, 1.0], [10.0, 1.0],
    [9.0, 2.0], [7.5, 3.5], [6.0, 5.0], [5.0, 6.5]]}"#;

fn check_evaluation(text: &str, n: usize) {
    let e = one_object(text);
    let keys = ["methods", "feasible", "max_violation", "path_length", "initial_state", "final_state"];
    for key in keys {
        assert!(e.contains_key(key), "evaluate --json lacks {key}: {text}");
    }
    let methods = e["methods"].as_object().expect("methods is an object");
    let names: Vec<&str> = methods.keys().map(String::as_str).collect();
    assert_eq!(names.len(), 4, "{names:?}");
    for name in ["as", "as-fl", "as-fl-brunovsky", "as-fl-corrected"] {
        let m = methods.get(name).unwrap_or_else(|| panic!("no method {name}"));
        matrix(&m["gramian"], n, n, name);
        let (lambda, mu) = (number(&m["lambda_min"], "lambda_min"), number(&m["mu_norm"], "mu_norm"));
        assert!(lambda > 0.0 && mu > 0.0 && mu <= lambda * (1.0 + 1e-12), "{name}: lambda_min {lambda}, mu {mu}");
    }
    assert_eq!(e["feasible"], Value::Bool(true));
    let violation = number(&e["max_violation"], "max_violation");
    assert!((0.0..=1e-6).contains(&violation), "max_violation {violation}");
    assert!(number(&e["path_length"], "path_length") > 0.0);
    matrix(&Value::Array(vec![e["initial_state"].clone(), e["final_state"].clone()]), 2, n, "states");
}

#[test]
fn evaluate_json_prints_one_object_with_every_method() {
    let plan = repository_file("scenarios/unicycle-example-plan.json");
    let text = success(&["evaluate", "unicycle", "--plan", &plan, "--json"]);
    check_evaluation(&text, 3);
    let e = one_object(&text);
    // the example plan starts at q0 = (14, 1, -pi) and is 10 m long (speed 1 m/s for 10 s)
    let q: Vec<f64> = serde_json::from_value(e["initial_state"].clone()).expect("numbers");
    assert!((q[0] - 14.0).abs() < 1e-9 && (q[1] - 1.0).abs() < 1e-9);
    assert!((q[2].abs() - std::f64::consts::PI).abs() < 1e-9, "theta(t0) = {}", q[2]);
    assert!((number(&e["path_length"], "path_length") - 10.0).abs() < 1e-9);

    let dir = temp_dir("evaluate");
    let plan = dir.join("quadrotor.json");
    std::fs::write(&plan, QUADROTOR_PLAN).expect("write");
    check_evaluation(&success(&["evaluate", "quadrotor", "--plan", path_str(&plan), "--json"]), 6);
    // without --json: a table naming every method
    let table = success(&["evaluate", "quadrotor", "--plan", path_str(&plan)]);
    for name in ["as", "as-fl", "as-fl-brunovsky", "as-fl-corrected", "feasible", "max_violation"] {
        assert!(table.contains(name), "{name} is not in\n{table}");
    }
    let _ = std::fs::remove_dir_all(dir);
}

const PLAN_KEYS: [&str; 10] = [
    "method",
    "status",
    "iterations",
    "solve_seconds",
    "objective",
    "lambda_min",
    "lambda_min_as",
    "max_violation",
    "control_points",
    "initial_guess",
];

fn check_plan(p: &serde_json::Map<String, Value>, method: &str, points: usize) {
    for key in PLAN_KEYS {
        assert!(p.contains_key(key), "the plan lacks {key}: {p:?}");
    }
    assert_eq!(p["method"], method);
    assert!(["converged", "iteration_limit", "time_limit"].contains(&p["status"].as_str().unwrap_or("")), "{p:?}");
    assert!(p["iterations"].as_u64().is_some_and(|n| n >= 1));
    for key in ["solve_seconds", "objective", "lambda_min", "lambda_min_as", "max_violation"] {
        assert!(number(&p[key], key) >= 0.0, "{key} = {}", p[key]);
    }
    assert!(number(&p["max_violation"], "max_violation") <= 1e-6);
    assert!(number(&p["objective"], "objective") > 0.0);
    matrix(&p["control_points"], points, 2, "control_points");
    matrix(&p["initial_guess"], points, 2, "initial_guess");
}

#[test]
fn plan_json_out_svg_and_initial_guess() {
    let dir = temp_dir("plan");
    let (out, svg) = (dir.join("plan.json"), dir.join("plan.svg"));
    let args = ["plan", "unicycle", "--method", "as-fl", "--seed", "3", "--json", "--out", path_str(&out)];
    let printed = one_object(&success(&[&args[..], &["--svg", path_str(&svg)]].concat()));
    check_plan(&printed, "as-fl", 6);
    let written = one_object(&std::fs::read_to_string(&out).expect("--out writes the plan"));
    assert_eq!(written, printed, "--out and --json differ");
    let figure = std::fs::read_to_string(&svg).expect("--svg writes a figure");
    assert!(figure.contains("<svg") && figure.trim_end().ends_with("</svg>"), "not an SVG");
    // the legend names both paths; the dashed initial guess is many short segments
    assert!(figure.contains("planned") && figure.contains("initial guess"), "no legend");
    assert!(figure.matches("<polyline").count() > 10, "the initial guess is not dashed");
    // no temporary file is left next to the outputs
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .expect("list")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into())
        .collect();
    names.sort();
    assert_eq!(names, ["plan.json", "plan.svg"]);

    // the written plan is a valid initial guess, and comes back as the new plan's initial guess
    let again =
        one_object(&success(&["plan", "unicycle", "--method", "as", "--initial-guess", path_str(&out), "--json"]));
    check_plan(&again, "as", 6);
    let before = matrix(&printed["control_points"], 6, 2, "plan");
    let guess = matrix(&again["initial_guess"], 6, 2, "initial guess");
    for (a, b) in before.iter().flatten().zip(guess.iter().flatten()) {
        assert!((a - b).abs() <= 1e-9 * (1.0 + a.abs()), "initial guess {guess:?} is not the plan {before:?}");
    }
    // and evaluates as feasible
    check_evaluation(&success(&["evaluate", "unicycle", "--plan", path_str(&out), "--json"]), 3);

    // the same for the quadrotor, whose first four control points are pinned
    let out = dir.join("quadrotor.json");
    let printed = one_object(&success(&["plan", "quadrotor", "--method", "as", "--json", "--out", path_str(&out)]));
    check_plan(&printed, "as", 8);
    let again = one_object(&success(&["plan", "quadrotor", "--initial-guess", path_str(&out), "--json"]));
    check_plan(&again, "as-fl", 8);
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn an_initial_guess_off_the_start_names_the_control_point() {
    let dir = temp_dir("guess");
    let moved = dir.join("moved.json");
    std::fs::write(&moved, r#"{"control_points": [[13, 1], [12.5, 1], [10, 2], [7, 5], [5, 8], [3, 10]]}"#)
        .expect("write");
    let out = dir.join("plan.json");
    failure(
        &["plan", "unicycle", "--initial-guess", path_str(&moved), "--out", path_str(&out)],
        &["control_points[0]"],
    );
    let off_ray = dir.join("off-ray.json");
    std::fs::write(&off_ray, r#"{"control_points": [[14, 1], [12.5, 2], [10, 2], [7, 5], [5, 8], [3, 10]]}"#)
        .expect("write");
    failure(
        &["plan", "unicycle", "--initial-guess", path_str(&off_ray), "--out", path_str(&out)],
        &["control_points[1]"],
    );
    assert!(!out.exists(), "a refused plan left {}", out.display());
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn scenario_show_parses_back_and_check_names_the_broken_field() {
    for name in ["unicycle", "quadrotor"] {
        let shown = success(&["scenario", "show", name]);
        let parsed = Scenario::from_toml_str(&shown).unwrap_or_else(|e| panic!("{name}: {e}\n{shown}"));
        assert_eq!(parsed, Scenario::load(name).expect("shipped").resolved(), "{name}");
        assert!(success(&["scenario", "check", name]).contains("valid"));
    }
    let dir = temp_dir("check");
    let broken = dir.join("broken.toml");
    let text = Scenario::builtin("unicycle").expect("shipped").replace("degree = 2", "degree = 7");
    std::fs::write(&broken, text).expect("write");
    failure(&["scenario", "check", path_str(&broken)], &["spline.degree = 7", "spline.control_points = 6"]);
    failure(&["scenario", "check", path_str(&dir.join("missing.toml"))], &["missing.toml"]);
    let _ = std::fs::remove_dir_all(dir);
}

const EXPERIMENT_FILES: [&str; 8] =
    ["results.json", "results.csv", "summary.md", "fig1.svg", "fig1.png", "paths.svg", "paths.png", "report.html"];

fn experiment(scenario: &str, dir: &Path, extra: &[&str]) -> Value {
    let args = [&["experiment", scenario, "--paths", "2", "--runs", "2", "--out", path_str(dir)][..], extra].concat();
    success(&args);
    let text = std::fs::read_to_string(dir.join("results.json")).expect("results.json");
    serde_json::from_str(&text).expect("results.json is JSON")
}

fn check_results(r: &Value, scenario: &str, seed: u64) {
    assert_eq!(r["scenario"], scenario);
    assert_eq!(r["seed"], seed);
    let paths = r["paths"].as_array().expect("paths");
    assert_eq!(paths.len(), 2);
    for (i, p) in paths.iter().enumerate() {
        assert_eq!(p["index"], i);
        let methods = p["methods"].as_object().expect("methods");
        let mut names: Vec<&str> = methods.keys().map(String::as_str).collect();
        names.sort_unstable();
        assert_eq!(names, ["as", "as-fl", "random"]);
        for (name, m) in methods {
            for key in ["control_points", "status", "iterations", "solve_seconds", "objective", "lambda_min_gramian"] {
                assert!(m.get(key).is_some(), "paths[{i}].methods.{name} lacks {key}");
            }
            assert!(m["control_points"].as_array().is_some_and(|c| !c.is_empty()));
            assert!(number(&m["objective"], "objective") > 0.0 && number(&m["lambda_min_gramian"], "lambda") > 0.0);
            for estimator in ["ekf", "flat_ekf"] {
                let e = &m[estimator];
                for key in ["rms_final", "rms_final_median", "rms_position_final", "lambda_min_info"] {
                    assert!(number(&e[key], key).is_finite(), "paths[{i}].methods.{name}.{estimator}.{key}");
                }
            }
        }
        assert_eq!(methods["random"]["status"], "initial");
        assert_eq!(number(&methods["random"]["solve_seconds"], "random solve_seconds"), 0.0);
        assert!(number(&methods["as"]["solve_seconds"], "as solve_seconds") > 0.0);
    }
    let summary = r["summary"].as_object().expect("summary");
    for method in ["random", "as", "as-fl"] {
        let table = summary[method].as_object().expect("a method's summary");
        for metric in ["rms_final", "rms_final_median", "rms_position_final", "lambda_min_info", "lambda_min_gramian"] {
            let ms = &table[metric];
            number(&ms["mean"], "mean");
            assert!(number(&ms["std"], "std") >= 0.0);
        }
    }
    let comparisons = r["comparisons"].as_array().expect("comparisons");
    assert!(!comparisons.is_empty());
    for c in comparisons {
        for key in ["a", "b", "metric", "estimator", "improvement_percent", "p_value"] {
            assert!(c.get(key).is_some(), "a comparison lacks {key}: {c}");
        }
    }
    for (a, b) in [("as", "random"), ("as-fl", "random"), ("as-fl", "as")] {
        assert!(comparisons.iter().any(|c| c["a"] == a && c["b"] == b), "no comparison {a} vs {b}");
    }
}

fn check_files(dir: &Path) {
    for file in EXPERIMENT_FILES {
        let path = dir.join(file);
        let size = std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0);
        assert!(size > 0, "{} is missing or empty", path.display());
    }
    for file in ["results.json", "summary.md", "report.html"] {
        let text = std::fs::read_to_string(dir.join(file)).expect("text");
        assert!(!text.contains("NaN"), "{file} prints NaN");
    }
    let png = std::fs::read(dir.join("fig1.png")).expect("png");
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "fig1.png is not a PNG");
    let html = std::fs::read_to_string(dir.join("report.html")).expect("html");
    assert!(html.contains("<svg"), "the report embeds the figures");
    let leftovers: Vec<String> = std::fs::read_dir(dir)
        .expect("list")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .filter(|n| !EXPERIMENT_FILES.contains(&n.as_str()))
        .collect();
    assert!(leftovers.is_empty(), "unexpected files {leftovers:?}");
}

#[test]
fn experiment_smoke_runs_write_every_file_and_refuse_to_overwrite_another_run() {
    for scenario in ["unicycle", "quadrotor"] {
        let dir = temp_dir(&format!("smoke-{scenario}"));
        let r = experiment(scenario, &dir, &["--seed", "4"]);
        check_results(&r, scenario, 4);
        check_files(&dir);
        let summary = std::fs::read_to_string(dir.join("summary.md")).expect("summary.md");
        assert!(summary.contains("random") && summary.contains("as-fl"), "{summary}");

        // the same run again is allowed; a different seed into the same folder is refused
        let before = std::fs::read(dir.join("results.json")).expect("results.json");
        let args = ["experiment", scenario, "--paths", "2", "--runs", "2", "--seed", "5", "--out", path_str(&dir)];
        failure(&args, &["--force"]);
        assert_eq!(std::fs::read(dir.join("results.json")).expect("kept"), before, "a refused run changed results");
        let forced = experiment(scenario, &dir, &["--seed", "5", "--force"]);
        check_results(&forced, scenario, 5);
        assert_ne!(forced["paths"], r["paths"], "seed 5 gave the paths of seed 4");
        let _ = std::fs::remove_dir_all(dir);
    }
}

#[test]
fn a_tracking_experiment_reports_its_law_tracking_errors_and_correlations() {
    let dir = temp_dir("tracking");
    let extra = ["--control", "tracking", "--truth", "perturbed", "--estimators", "ekf,flat_ekf_linearized"];
    let r = experiment("unicycle", &dir, &extra);
    assert_eq!(r["control"], "tracking");
    assert_eq!(r["poles"], serde_json::json!([-1.0, -2.0]));
    assert_eq!(r["run"]["control"], "tracking");
    for p in r["paths"].as_array().expect("paths") {
        for (name, m) in p["methods"].as_object().expect("methods") {
            assert!(number(&m["lambda_min_gramian_as_fl"], "as-fl lambda") > 0.0, "{name}");
            let tracking = number(&m["ekf"]["tracking_error_final"], "tracking error");
            assert!((0.0..1.0).contains(&tracking), "{name}: tracking error {tracking}");
            assert!(m["ekf"]["lambda_min_info_known_extension"].is_null(), "the ekf has no extension");
            let known = number(&m["flat_ekf_linearized"]["lambda_min_info_known_extension"], "known extension");
            assert!(known >= number(&m["flat_ekf_linearized"]["lambda_min_info"], "lambda") * (1.0 - 1e-9));
        }
    }
    let correlations = r["correlations"].as_array().expect("correlations");
    // (3 methods + all) x 2 Gramians x (ekf + 2 informations of the flat filter)
    assert_eq!(correlations.len(), 4 * 2 * 3);
    let pooled = correlations.iter().find(|c| c["paths"] == "all" && c["gramian"] == "as" && c["estimator"] == "ekf");
    let pooled = pooled.expect("the pooled correlation of the as Gramian with the ekf");
    assert_eq!(pooled["count"], 6);
    assert!(number(&pooled["spearman_rho"], "rho").abs() <= 1.0);
    let summary = std::fs::read_to_string(dir.join("summary.md")).expect("summary.md");
    assert!(summary.contains("control tracking (poles -1, -2)") && summary.contains("Spearman"), "{summary}");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn results_do_not_depend_on_the_number_of_threads() {
    let dir = temp_dir("threads");
    let (one, two) = (dir.join("one"), dir.join("two"));
    let run = |out: &Path, threads: &str| {
        let args =
            ["experiment", "unicycle", "--paths", "3", "--runs", "2", "--threads", threads, "--out", path_str(out)];
        success(&args);
        let text = std::fs::read_to_string(out.join("results.json")).expect("results.json");
        let value: Value = serde_json::from_str(&text).expect("JSON");
        assert_eq!(value["threads"], threads.parse::<u64>().expect("a count"));
        serde_json::to_string_pretty(&without_timing(&value)).expect("serialises")
    };
    let (a, b) = (run(&one, "1"), run(&two, "2"));
    assert!(a.contains("\"rms_final\"") && a.contains("\"lambda_min_gramian\"") && !a.contains("solve_seconds"));
    assert_eq!(a, b, "--threads 1 and --threads 2 differ beyond timing");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn bad_inputs_exit_2_without_panic_or_output() {
    let dir = temp_dir("bad");
    let out = dir.join("out");
    let out_s = path_str(&out).to_owned();
    let plan_out = dir.join("plan.json");
    let plan_out_s = path_str(&plan_out).to_owned();
    let example = repository_file("scenarios/unicycle-example-plan.json");

    // unknown method
    failure(&["experiment", "unicycle", "--methods", "random,bogus", "--paths", "1", "--out", &out_s], &["bogus"]);
    failure(&["plan", "unicycle", "--method", "bogus", "--out", &plan_out_s], &["bogus"]);
    // unknown or repeated estimator
    let args = ["experiment", "unicycle", "--estimators", "ekf,kalman", "--paths", "1", "--out", &out_s];
    failure(&args, &["--estimators", "kalman", "flat_ekf_linearized"]);
    let args = ["experiment", "unicycle", "--estimators", "ekf,ekf", "--paths", "1", "--out", &out_s];
    failure(&args, &["--estimators", "twice"]);
    // unknown truth protocol
    let args = ["experiment", "unicycle", "--truth", "sideways", "--paths", "1", "--out", &out_s];
    failure(&args, &["--truth", "sideways", "on_plan", "perturbed"]);
    // unknown control protocol
    let args = ["experiment", "unicycle", "--control", "closed", "--paths", "1", "--out", &out_s];
    failure(&args, &["--control", "closed", "open_loop", "tracking"]);
    // no paths
    failure(&["experiment", "unicycle", "--paths", "0", "--out", &out_s], &["--paths"]);
    // a scenario with an unknown key
    let unknown = dir.join("unknown.toml");
    let text = Scenario::builtin("unicycle").expect("shipped").replace("[spline]\n", "[spline]\nbogus_key = 1\n");
    std::fs::write(&unknown, text).expect("write");
    let unknown_s = path_str(&unknown).to_owned();
    failure(&["experiment", &unknown_s, "--paths", "1", "--out", &out_s], &["bogus_key"]);
    failure(&["evaluate", &unknown_s, "--plan", &example], &["bogus_key"]);
    failure(&["plan", &unknown_s, "--out", &plan_out_s], &["bogus_key"]);
    failure(&["scenario", "check", &unknown_s], &["bogus_key"]);

    // plans: 5 control points, NaN as a string, a number too large for a double, missing file
    let plans = [
        ("five.json", r#"{"control_points": [[14, 1], [12.5, 1], [10, 2], [7, 5], [5, 8]]}"#, "control_points"),
        ("nan.json", r#"{"control_points": [[14, 1], [12.5, 1], [10, "NaN"], [7, 5], [5, 8], [3, 10]]}"#, "plan file"),
        ("huge.json", r#"{"control_points": [[14, 1], [12.5, 1], [10, 1e400], [7, 5], [5, 8], [3, 10]]}"#, "plan file"),
        (
            "short.json",
            r#"{"control_points": [[14, 1], [12.5], [10, 2], [7, 5], [5, 8], [3, 10]]}"#,
            "control_points[1]",
        ),
    ];
    for (name, text, needle) in plans {
        let path = dir.join(name);
        std::fs::write(&path, text).expect("write");
        let o = flatsense(&["evaluate", "unicycle", "--plan", path_str(&path), "--json"]);
        assert!(o.stdout.is_empty(), "{name}: evaluate printed {}", stdout(&o));
        failure(&["evaluate", "unicycle", "--plan", path_str(&path), "--json"], &[needle]);
        failure(&["plan", "unicycle", "--initial-guess", path_str(&path), "--out", &plan_out_s], &[needle]);
    }
    let missing = dir.join("missing.json");
    failure(&["evaluate", "unicycle", "--plan", path_str(&missing)], &["cannot read plan file", "missing.json"]);
    failure(&["plan", "unicycle", "--initial-guess", path_str(&missing), "--out", &plan_out_s], &["missing.json"]);

    assert!(!out.exists(), "a refused experiment left {}", out.display());
    assert!(!plan_out.exists(), "a refused plan left {}", plan_out.display());
    let _ = std::fs::remove_dir_all(dir);
}

/// A plan whose first point has a coordinate of 1e300 (finite, so it is read) must give an error
/// or a result, not hang: the unicycle's constant-speed law loops forever on it (see
/// `crates/flatsense/tests/fuzz_inputs.rs`). The child is killed after the deadline.
#[test]
fn a_plan_point_at_1e300_gets_an_answer_in_time() {
    let dir = temp_dir("far");
    let plan = dir.join("far.json");
    std::fs::write(&plan, r#"{"control_points": [[1e300, 1], [12.5, 1], [10, 2], [7, 5], [5, 8], [3, 10]]}"#)
        .expect("write");
    let mut child = Command::new(env!("CARGO_BIN_EXE_flatsense"))
        .args(["evaluate", "unicycle", "--plan", path_str(&plan), "--json"])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("the binary starts");
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(20);
    let status = loop {
        if let Some(status) = child.try_wait().expect("wait") {
            break Some(status);
        }
        if std::time::Instant::now() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    };
    let _ = std::fs::remove_dir_all(dir);
    let status = status.expect("flatsense evaluate did not finish within 20 s on a point at 1e300");
    assert!(matches!(status.code(), Some(0) | Some(2)), "exit status {status}");
}

#[test]
fn a_file_named_like_a_built_in_scenario_is_not_silently_shadowed() {
    let dir = temp_dir("shadowed");
    let edited = Scenario::builtin("unicycle").expect("shipped").replacen("seed = 1", "seed = 7", 1);
    std::fs::write(dir.join("unicycle"), edited).expect("write");
    let limit = std::time::Duration::from_secs(30);
    let o = crate::common::flatsense_within(&["scenario", "show", "unicycle"], Some(&dir), limit).expect("answers");
    crate::common::assert_exit(
        &o,
        2,
        "scenario show unicycle",
        &["unicycle", "both a built-in scenario and a file", "./unicycle"],
    );
    let o = crate::common::flatsense_within(&["scenario", "show", "./unicycle"], Some(&dir), limit).expect("answers");
    assert_eq!(o.status.code(), Some(0), "{}", crate::common::stderr(&o));
    assert!(stdout(&o).contains("seed = 7"));
    let _ = std::fs::remove_dir_all(dir);
}
