//! `flatsense online` and `flatsense experiment --online` end to end: the outputs and their keys,
//! and the bad inputs that exit with code 2 without writing anything.

use crate::common::{binary, failure, path_str, success, temp_dir, without_timing};
use serde_json::Value;

fn number(v: &Value, what: &str) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("{what} = {v} is not a number"))
}

#[test]
fn an_online_run_writes_its_json_and_figures() {
    let dir = temp_dir("online");
    let out = dir.join("run");
    let args = ["online", "unicycle", "--method", "as", "--out", path_str(&out), "--json"];
    let stdout = success(&args);
    let printed: Value = serde_json::from_str(stdout.trim()).expect("--json prints one object");
    let text = std::fs::read_to_string(out.join("online.json")).expect("online.json");
    let written: Value = serde_json::from_str(&text).expect("online.json is JSON");
    assert_eq!(printed["steps"], written["steps"], "stdout and online.json hold the same run");
    assert_eq!(written["method"], "as");
    assert_eq!(written["replan_every"], 5);
    assert_eq!(written["replan_constraint_tolerance"], 1e-6, "the default online.constraint_tolerance");
    let replans = written["replans"].as_array().expect("replans");
    assert!(!replans.is_empty());
    for r in replans {
        for key in ["time", "wall_ms", "evaluations", "status", "objective_before", "objective_after", "applied"] {
            assert!(r.get(key).is_some(), "a replan lacks {key}: {r}");
        }
    }
    let steps = written["steps"].as_array().expect("steps");
    assert_eq!(steps.len(), 100);
    for key in ["time", "state", "estimate", "covariance_eigenvalues"] {
        assert!(steps[0].get(key).is_some(), "a step lacks {key}");
    }
    for key in ["rms_final", "lambda_min_info", "tracking_error"] {
        assert!(number(&written["final"][key], key).is_finite(), "final.{key}");
    }
    for key in ["rms_final", "lambda_min_info"] {
        assert!(number(&written["offline"][key], key) > 0.0, "offline.{key}");
    }
    for file in ["online.svg", "online.png", "information.svg", "information.png"] {
        assert!(std::fs::metadata(out.join(file)).map(|m| m.len()).unwrap_or(0) > 0, "{file} is missing");
    }
    assert!(!text.contains("NaN"));
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn an_online_experiment_compares_each_variant_with_its_plan() {
    let dir = temp_dir("online-experiment");
    let out = dir.join("run");
    let args = [
        "experiment",
        "unicycle",
        "--paths",
        "2",
        "--runs",
        "1",
        "--methods",
        "random,as",
        "--estimators",
        "ekf",
        "--online",
        "--replan-every",
        "20",
        "--control",
        "tracking",
        "--out",
        path_str(&out),
    ];
    success(&args);
    let text = std::fs::read_to_string(out.join("results.json")).expect("results.json");
    assert!(!text.contains("NaN"));
    let results: Value = serde_json::from_str(&text).expect("results.json is JSON");
    assert_eq!(results["run"]["methods"], serde_json::json!(["random", "as", "as-online"]));
    assert_eq!(results["run"]["replan_every"], 20);
    assert_eq!(results["online"]["replan_constraint_tolerance"], 1e-6);
    let ekf = &results["paths"][0]["methods"]["as-online"]["ekf"];
    for key in ["rms_final", "lambda_min_info", "tracking_error_final", "replan_ms_median"] {
        assert!(number(&ekf[key], key).is_finite(), "as-online ekf.{key}");
    }
    assert!(ekf["replans"].as_u64().expect("replans") > 0 && ekf["replans_applied"].is_u64());
    let latency = &results["online"]["latency"][0];
    assert_eq!((&latency["method"], &latency["estimator"]), (&Value::from("as-online"), &Value::from("ekf")));
    assert!(number(&latency["wall_ms_p99"], "p99") >= number(&latency["wall_ms_median"], "median"));
    let compared = results["comparisons"].as_array().expect("comparisons");
    assert!(compared.iter().any(|c| c["a"] == "as-online" && c["b"] == "as" && c["metric"] == "rms_final"));
    let summary = std::fs::read_to_string(out.join("summary.md")).expect("summary.md");
    assert!(summary.contains("## Online (replanned every 20 steps") && summary.contains("| as-online "), "{summary}");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn bad_online_inputs_exit_2_without_output() {
    // online: no period, a period beyond the horizon, an unknown method
    let dir = temp_dir("online-bad");
    let online_out = dir.join("online");
    let online_s = path_str(&online_out).to_owned();
    failure(&["online", "unicycle", "--replan-every", "0", "--out", &online_s], &["--replan-every", "= 0"]);
    let args = ["online", "unicycle", "--replan-every", "100000", "--out", &online_s];
    failure(&args, &["--replan-every", "100000", "longer than the horizon"]);
    failure(&["online", "unicycle", "--method", "bogus", "--out", &online_s], &["--method", "bogus"]);
    assert!(!online_out.exists(), "a refused online run wrote its folder");
    // experiment --online: open-loop control, a bad period, a period without --online
    let out = dir.join("experiment");
    let out_s = path_str(&out).to_owned();
    let args = ["experiment", "unicycle", "--paths", "1", "--online", "--out", &out_s];
    failure(&args, &["--online", "execution.control", "open_loop", "--control tracking"]);
    let args = ["experiment", "unicycle", "--paths", "1", "--online", "--control", "tracking", "--replan-every", "0"];
    failure(&[&args[..], &["--out", &out_s]].concat(), &["--replan-every", "= 0"]);
    let args = ["experiment", "unicycle", "--paths", "1", "--replan-every", "5", "--out", &out_s];
    failure(&args, &["--replan-every", "needs --online"]);
    let args = ["experiment", "unicycle", "--methods", "random", "--online", "--control", "tracking", "--out", &out_s];
    failure(&args, &["--online", "no plan"]);
    // an online variant is added by --online, never named in --methods (as in experiment.methods)
    for extra in [&[][..], &["--online", "--control", "tracking"][..]] {
        let args =
            [&["experiment", "unicycle", "--paths", "1", "--methods", "as,as-online", "--out", &out_s][..], extra]
                .concat();
        failure(&args, &["--methods", "`as-online` is an online variant", "--online"]);
    }
    assert!(!out.exists(), "a refused online experiment wrote its folder");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn online_results_do_not_depend_on_what_the_heap_held() {
    // glibc fills fresh allocations with the complement of MALLOC_PERTURB_ (elsewhere the
    // variable is ignored): a result that read memory never written would change with it. These
    // paths hold quadrotor replans whose warm start cannot be evaluated.
    let dir = temp_dir("heap");
    let run = |perturb: &str| {
        let out = dir.join(format!("perturb-{perturb}"));
        let args = [
            "experiment",
            "quadrotor",
            "--paths",
            "10",
            "--runs",
            "3",
            "--methods",
            "as-fl",
            "--online",
            "--control",
            "tracking",
            "--threads",
            "1",
            "--out",
            path_str(&out),
        ];
        let output = binary().args(args).env("MALLOC_PERTURB_", perturb).output().expect("the binary runs");
        assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
        let text = std::fs::read_to_string(out.join("results.json")).expect("results.json");
        let value: Value = serde_json::from_str(&text).expect("JSON");
        serde_json::to_string_pretty(&without_timing(&value)).expect("serialises")
    };
    let (a, b) = (run("0"), run("165"));
    assert!(a.contains("\"as-fl-online\""), "the online variant ran");
    assert_eq!(a, b, "the results changed with the heap's contents");
    let _ = std::fs::remove_dir_all(dir);
}
