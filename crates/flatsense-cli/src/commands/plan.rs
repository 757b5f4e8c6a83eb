//! `flatsense plan <scenario> --method <m> [--seed S | --initial-guess plan.json] [--out plan.json]
//! [--json] [--svg path.svg]`.

use super::{load, num};
use crate::figures::plan_figure;
use crate::output;
use crate::plan_file::read_control_points;
use anyhow::{Context, Result};
use flatsense::AnyProblem;
use flatsense::gramian::Method;
use flatsense::plan::{InitialGuess, PlanOutcome, Status};
use flatsense::problem::BetweenSamples;
use serde_json::{Value, json};
use std::path::Path;

/// The plan object (written file and `--json` stdout).
pub fn plan_json(o: &PlanOutcome) -> Value {
    let mut v = json!({
        "method": o.method.name(),
        "status": o.status.name(),
        "iterations": o.evaluations,
        "evaluations": o.evaluations,
        "refinements": o.refinements,
        "solve_seconds": o.solve_seconds,
        "objective": o.objective,
        "lambda_min": o.lambda_min,
        "lambda_min_as": o.lambda_min_as,
        "max_violation": o.max_violation,
        "control_points": o.control_points,
        "initial_guess": o.initial_guess,
    });
    between_samples_json(&mut v, &o.between_samples);
    v
}

/// `max_violation_fine`, `worst_constraint_fine` and `feasible_between_samples` of a plan
/// checked between its samples (`max_violation_fine` null when the fine grid cannot be sampled).
pub fn between_samples_json(v: &mut Value, check: &Result<BetweenSamples, String>) {
    match check {
        Ok(b) => {
            v["max_violation_fine"] = json!(b.max_violation);
            v["worst_constraint_fine"] = json!(b.worst_constraint);
            v["feasible_between_samples"] = json!(b.feasible());
        }
        Err(reason) => {
            v["max_violation_fine"] = Value::Null;
            v["worst_constraint_fine"] = json!(reason);
            v["feasible_between_samples"] = json!(false);
        }
    }
}

/// Sampled positions of a path given by its control points.
pub fn positions(problem: &AnyProblem, points: &[Vec<f64>]) -> Vec<[f64; 2]> {
    problem.evaluate(points).map(|e| e.positions).unwrap_or_default()
}

/// Runs the subcommand. Every requested output (`--out`, `--svg`) is checked before the solve
/// (its folder exists, it is absent or a regular file, no two name the same file), staged to a
/// temporary file, and renamed into place only once all are written: on any error none is left.
pub fn run(
    scenario: &str,
    method: &str,
    seed: Option<u64>,
    initial_guess: Option<&Path>,
    out: Option<&Path>,
    json: bool,
    svg: Option<&Path>,
) -> Result<()> {
    let (s, problem) = load(scenario)?;
    let method: Method = method.parse().context("--method")?;
    let targets: Vec<(&str, &Path)> =
        [("--out", out), ("--svg", svg)].into_iter().filter_map(|(flag, path)| path.map(|p| (flag, p))).collect();
    output::check_targets(&targets)?;
    let guess_points;
    let guess = match initial_guess {
        Some(path) => {
            guess_points = read_control_points(path)?;
            InitialGuess::Points(&guess_points)
        }
        None => InitialGuess::Random { seed: seed.unwrap_or(s.experiment.seed), index: 0 },
    };
    let outcome = problem.plan(method, guess).context("initial guess")?;
    let value = plan_json(&outcome);
    let mut staged = Vec::new();
    if let Some(path) = out {
        staged.push(output::stage("--out", path, format!("{}\n", serde_json::to_string_pretty(&value)?).as_bytes())?);
    }
    if let Some(path) = svg {
        let bounds = box_of(&s);
        let figure = plan_figure(
            &positions(&problem, &outcome.control_points),
            &positions(&problem, &outcome.initial_guess),
            &s.sensor.markers,
            bounds,
        )?;
        staged.push(figure.stage_svg("--svg", path)?);
    }
    output::commit(staged)?;
    if outcome.status == Status::TimeLimit {
        eprintln!(
            "warning: the solve stopped at solver.max_seconds (status time_limit): the plan depends on \
             the machine's speed and load, and another run may differ"
        );
    }
    if json {
        crate::outln!("{}", serde_json::to_string(&value)?);
    } else {
        crate::outln!("method          {}", outcome.method);
        crate::outln!("status          {}", outcome.status);
        crate::outln!("evaluations     {}", outcome.evaluations);
        crate::outln!("solve_seconds   {}", num(outcome.solve_seconds));
        crate::outln!("objective       {}  (mu-norm of the {} Gramian)", num(outcome.objective), outcome.method);
        crate::outln!("lambda_min      {}", num(outcome.lambda_min));
        crate::outln!("lambda_min_as   {}  (exact Gramian)", num(outcome.lambda_min_as));
        crate::outln!("max_violation   {}", num(outcome.max_violation));
        match &outcome.between_samples {
            Ok(b) if b.feasible() => crate::outln!("between samples feasible (max violation {})", num(b.max_violation)),
            Ok(b) => crate::outln!("between samples {} violated by {}", b.worst_constraint, num(b.max_violation)),
            Err(reason) => crate::outln!("between samples cannot be sampled: {reason}"),
        }
        if let Some(m) = &outcome.message {
            crate::outln!("note            {m}");
        }
    }
    Ok(())
}

/// The state box of `(x, y)` for figures (`[0, 15]` where unbounded).
pub fn box_of(s: &flatsense::scenario::Scenario) -> ([f64; 2], [f64; 2]) {
    let get = |name: &str| s.bounds.state.get(name).copied().unwrap_or([0.0, 15.0]);
    (get("x"), get("y"))
}
