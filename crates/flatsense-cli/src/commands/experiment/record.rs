//! A finished experiment and its `results.json`: every path's methods and metrics, the summary,
//! the comparisons, and the run's identity with the scenario it ran.

use crate::commands::plan::between_samples_json;
use flatsense::AnyProblem;
use flatsense::estimate::{Control, EstimatorKind};
use flatsense::experiment::stats::{median, percentile};
use flatsense::experiment::{ExperimentSettings, MethodResult, Metric, PathResult, Summary};
use flatsense::scenario::Scenario;
use serde_json::{Value, json};

/// Everything an experiment computed, and what identifies it.
pub struct Run<'a> {
    /// The scenario as loaded.
    pub scenario: &'a Scenario,
    /// Its Problem 1.
    pub problem: &'a AnyProblem,
    /// Paths, runs, seed and methods.
    pub settings: &'a ExperimentSettings,
    /// The fully resolved scenario TOML ([`super::identity::scenario_toml`]).
    pub scenario_toml: &'a str,
    /// Its SHA-256 (hex).
    pub scenario_hash: &'a str,
    /// `results.json`'s `run` ([`super::identity::run_identity`]).
    pub identity: &'a Value,
    /// One result per path, in index order.
    pub results: &'a [PathResult],
    /// Means, standard deviations and comparisons.
    pub summary: &'a Summary,
    /// Wall time of the computation, s.
    pub wall: f64,
    /// Worker threads used.
    pub threads: usize,
    /// A shard's share and the identity of its whole run (`None`: every path)
    pub shard: Option<(super::shard::Shard, &'a Value)>,
}

fn metrics_json(m: &Option<flatsense::experiment::EstimatorMetrics>) -> Value {
    match m {
        Some(m) => {
            let mut v = json!({
            "rms_final": m.rms_final,
            "rms_final_median": m.rms_final_median,
            "rms_position_final": m.rms_position_final,
            "lambda_min_info": m.lambda_min_info,
            "nees_final": m.nees_final,
            "nees_above_95": m.nees_above_95,
            "tracking_error_final": m.tracking_error_final,
            "lambda_min_info_known_extension": m.lambda_min_info_known_extension,
            "failed_runs": m.failed_runs,
            });
            if let Some(t) = &m.online {
                v["replans"] = json!(t.replans);
                v["replans_applied"] = json!(t.applied);
                v["replan_ms_median"] = json!(percentile(&t.wall_ms, 0.5));
                v["replan_ms_max"] = json!(percentile(&t.wall_ms, 1.0));
                let evaluations: Vec<f64> = t.evaluations.iter().map(|&e| e as f64).collect();
                v["replan_evaluations_median"] = json!(median(&evaluations));
            }
            v
        }
        None => Value::Null,
    }
}

/// The online variants' replanning over the whole experiment (`null` without them).
fn online_json(run: &Run<'_>) -> Value {
    if run.summary.replans.is_empty() {
        return Value::Null;
    }
    let latency: Vec<Value> = run
        .summary
        .replans
        .iter()
        .map(|((m, k), l)| {
            json!({
                "method": m.name(), "estimator": k.name(), "replans": l.replans, "applied": l.applied,
                "wall_ms_median": l.wall_ms_median, "wall_ms_p99": l.wall_ms_p99, "wall_ms_max": l.wall_ms_max,
                "evaluations_median": l.evaluations_median,
            })
        })
        .collect();
    json!({
        "replan_every": run.settings.online.replan_every,
        "replan_ftol_rel": run.settings.online.replan_ftol_rel,
        "replan_constraint_tolerance": run.settings.online.replan_constraint_tolerance,
        "max_replan_evaluations": run.settings.online.max_replan_evaluations,
        "latency": latency,
    })
}

fn method_json(r: &MethodResult, estimators: &[EstimatorKind]) -> Value {
    let mut v = json!({
        "control_points": r.control_points,
        "status": r.status.name(),
        "iterations": r.evaluations,
        "evaluations": r.evaluations,
        "refinements": r.refinements,
        "solve_seconds": r.solve_seconds,
        "objective": r.objective,
        "lambda_min_gramian": r.lambda_min_gramian,
        "lambda_min_gramian_as_fl": r.lambda_min_gramian_as_fl,
        "message": r.message,
    });
    between_samples_json(&mut v, &r.between_samples);
    for kind in estimators {
        v[kind.name()] = metrics_json(r.estimators.get(kind).unwrap_or(&None));
    }
    v
}

fn summary_json(summary: &Summary) -> (Value, Value) {
    let mut methods = serde_json::Map::new();
    for (m, table) in &summary.methods {
        let mut t: serde_json::Map<String, Value> = table
            .iter()
            .map(|(k, ms)| (k.clone(), json!({"mean": ms.mean, "std": ms.std, "count": ms.count})))
            .collect();
        // the count is of objective evaluations; `iterations` is its former name, kept
        if let Some(v) = t.get(Metric::Evaluations.name()).cloned() {
            t.insert("evaluations".into(), v);
        }
        methods.insert(m.name().to_string(), Value::Object(t));
    }
    let comparisons = summary
        .comparisons
        .iter()
        .map(|c| {
            json!({
                "a": c.a.name(), "b": c.b.name(), "metric": c.metric.name(), "estimator": c.reading.name(),
                "improvement_percent": c.improvement_percent, "p_value": c.p_value,
            })
        })
        .collect();
    (Value::Object(methods), Value::Array(comparisons))
}

fn correlations_json(summary: &Summary) -> Value {
    summary
        .correlations
        .iter()
        .map(|c| {
            json!({
                "paths": c.paths.map_or("all", |m| m.name()), "gramian": c.gramian.name(),
                "estimator": c.estimator.name(), "information": c.information.name(),
                "spearman_rho": c.rho, "count": c.count,
            })
        })
        .collect()
}

/// The command line as typed.
pub fn command_line() -> String {
    std::env::args().collect::<Vec<_>>().join(" ")
}

/// The cores of this machine.
pub fn cores() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// The content of `results.json`. Its keys are a contract: add, never rename.
pub fn results_json(run: &Run<'_>) -> Value {
    let (summary_value, comparisons) = summary_json(run.summary);
    let paths: Vec<Value> = run
        .results
        .iter()
        .map(|p| {
            let methods: serde_json::Map<String, Value> = p
                .methods
                .iter()
                .map(|(m, r)| (m.name().to_string(), method_json(r, &run.settings.estimators)))
                .collect();
            json!({"index": p.index, "methods": methods, "error": p.error})
        })
        .collect();
    let summary = run.summary;
    json!({
        "scenario": run.scenario.name,
        "scenario_hash": run.scenario_hash,
        "scenario_toml": run.scenario_toml,
        "seed": run.settings.seed,
        "truth": run.settings.truth.name(),
        "control": run.settings.control.protocol().name(),
        "poles": poles(&run.settings.control),
        "run": run.identity,
        "command": command_line(),
        "threads": run.threads,
        "cores": cores(),
        "wall_seconds": run.wall,
        "failed_paths": summary.failed_paths,
        "excluded": summary.excluded.iter().map(|(m, n)| (m.name().to_string(), json!(n))).collect::<serde_json::Map<_, _>>(),
        "infeasible_between_samples": summary
            .infeasible_between_samples
            .iter()
            .map(|(m, n)| (m.name().to_string(), json!(n)))
            .collect::<serde_json::Map<_, _>>(),
        "paths": paths,
        "summary": summary_value,
        "comparisons": comparisons,
        "correlations": correlations_json(summary),
        "online": online_json(run),
        "shard": run.shard.map(|(sh, _)| sh.label()),
    })
}

/// The tracking law's poles, `null` open-loop.
pub fn poles(control: &Control) -> Value {
    match control {
        Control::OpenLoop => Value::Null,
        Control::Tracking(law) => json!(law.poles()),
    }
}
