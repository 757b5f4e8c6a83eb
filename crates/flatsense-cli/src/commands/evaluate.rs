//! `flatsense evaluate <scenario> --plan <plan.json> [--json] [--check-grid N]`.

use super::plan::between_samples_json;
use super::{load, num};
use crate::plan_file::read_control_points;
use anyhow::{Result, anyhow};
use flatsense::problem::Evaluation;
use serde_json::{Value, json};
use std::path::Path;

/// The `--json` object of `evaluate`.
pub fn evaluation_json(e: &Evaluation) -> Value {
    let methods: serde_json::Map<String, Value> = e
        .methods
        .iter()
        .map(|(m, v)| {
            let value =
                json!({"gramian": v.gramian, "lambda_min": v.lambda_min, "mu_norm": v.mu_norm, "error": v.error});
            (m.name().to_string(), value)
        })
        .collect();
    let mut v = json!({
        "methods": methods,
        "feasible": e.feasible,
        "max_violation": e.max_violation,
        "worst_constraint": e.worst_constraint,
        "path_length": e.path_length,
        "initial_state": e.initial_state,
        "final_state": e.final_state,
    });
    v["check_grid"] = json!(e.check_grid);
    between_samples_json(&mut v, &e.between_samples);
    v
}

/// Runs the subcommand.
pub fn run(scenario: &str, plan: &Path, json: bool, check_grid: u64) -> Result<()> {
    let (_, problem) = load(scenario)?;
    let points = read_control_points(plan)?;
    // the flag as the user wrote it, where the grid is too fine for the scenario's horizon
    let grid = usize::try_from(check_grid).unwrap_or(usize::MAX);
    let e = problem.evaluate_on_grid(&points, grid).map_err(|e| match e {
        flatsense::Error::Invalid { field, message } if field == "check_grid" => anyhow!("--check-grid {message}"),
        other => other.into(),
    })?;
    if json {
        crate::outln!("{}", serde_json::to_string(&evaluation_json(&e))?);
        return Ok(());
    }
    crate::outln!("{:<18} {:>14} {:>14}", "method", "lambda_min", "mu_norm");
    for (m, v) in &e.methods {
        let note = v.error.as_ref().map_or(String::new(), |e| format!("  ({e})"));
        crate::outln!("{:<18} {:>14} {:>14}{note}", m.name(), num(v.lambda_min), num(v.mu_norm));
    }
    crate::outln!();
    crate::outln!("feasible        {}", e.feasible);
    crate::outln!(
        "max_violation   {}{}",
        num(e.max_violation),
        if e.worst_constraint.is_empty() { String::new() } else { format!(" ({})", e.worst_constraint) }
    );
    match &e.between_samples {
        Ok(b) => crate::outln!(
            "max_violation_fine {}{} (a grid {}x finer)",
            num(b.max_violation),
            if b.worst_constraint.is_empty() { String::new() } else { format!(" ({})", b.worst_constraint) },
            e.check_grid
        ),
        Err(reason) => crate::outln!("max_violation_fine inf ({reason}; a grid {}x finer)", e.check_grid),
    }
    crate::outln!("path_length     {} m", num(e.path_length));
    crate::outln!("initial_state   [{}]", e.initial_state.iter().map(|x| num(*x)).collect::<Vec<_>>().join(", "));
    crate::outln!("final_state     [{}]", e.final_state.iter().map(|x| num(*x)).collect::<Vec<_>>().join(", "));
    for (m, v) in &e.methods {
        crate::outln!("\n{} Gramian G_c(-inf, t_f):", m.name());
        for row in &v.gramian {
            crate::outln!("  {}", row.iter().map(|x| format!("{:>12}", num(*x))).collect::<Vec<_>>().join(" "));
        }
    }
    Ok(())
}
