//! Fuzz target: scenario text (TOML), optionally followed by `\n#PLAN\n` and a plan (JSON), goes
//! through parse, validate, Problem 1 and `evaluate`. Anything may be rejected with an error; a
//! panic, a hang or a non-finite number in an accepted evaluation is a finding.
#![no_main]

use flatsense::AnyProblem;
use flatsense::scenario::Scenario;
use libfuzzer_sys::fuzz_target;

fn default_points(count: usize) -> Vec<Vec<f64>> {
    // a gentle curve from the unicycle's start; other scenarios mostly reject it (start mismatch)
    (0..count).map(|i| vec![14.0 - 1.5 * i as f64, 1.0 + 0.2 * (i * i) as f64]).collect()
}

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let (scenario_text, plan_text) = text.split_once("\n#PLAN\n").unwrap_or((text, ""));
    let Ok(scenario) = Scenario::from_toml_str(scenario_text) else { return };
    // keep each execution short: long horizons are valid but slow, not interesting here
    if scenario.steps() > 2000 {
        return;
    }
    let Ok(problem) = AnyProblem::from_scenario(&scenario) else { return };
    let points: Vec<Vec<f64>> = serde_json::from_str::<serde_json::Value>(plan_text)
        .ok()
        .and_then(|v| v.get("control_points").cloned())
        .and_then(|v| serde_json::from_value(v).ok())
        .unwrap_or_else(|| default_points(scenario.spline.control_points));
    if let Ok(e) = problem.evaluate(&points) {
        assert!(e.max_violation.is_finite() && e.max_violation >= 0.0, "max_violation {}", e.max_violation);
        assert!(e.path_length.is_finite(), "path_length {}", e.path_length);
        for m in e.methods.values().filter(|m| m.error.is_none()) {
            assert!(m.lambda_min.is_finite() && m.mu_norm.is_finite(), "spectrum {} {}", m.lambda_min, m.mu_norm);
            assert!(m.gramian.iter().flatten().all(|x| x.is_finite()), "non-finite Gramian entry");
        }
    }
});
