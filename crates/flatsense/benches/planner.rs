//! Planner bench: for each case and method, plans from the 20 seeded random
//! feasible starts `InitialGuess::Random { seed: 1, index: 0..20 }` once each and prints a table
//! of the median and max solve time, the median and total numbers of objective evaluations, the median
//! objective and `lambda_min_as`, the share of starts whose plan has a larger `lambda_min_as` than
//! its random start, and the status counts; then, per case, the ratio of the median solve time of
//! `as` to that of each AS-FL variant (the letter claims AS-FL is faster). Everything but the
//! times is deterministic.
//!
//! `cargo bench -p flatsense --bench planner [-- CASE|METHOD ...]` (the arguments, if any, keep
//! only the named cases and methods).

use flatsense::AnyProblem;
use flatsense::gramian::Method;
use flatsense::plan::InitialGuess;
use flatsense::scenario::Scenario;
use std::collections::BTreeMap;
use std::error::Error;

/// Every shipped scenario: the letter's Case A and Case B, the car, the bearing and position sensors.
const CASES: [&str; 5] = ["unicycle", "quadrotor", "car", "unicycle-bearing", "quadrotor-position"];

/// Master seed of the random starts.
const SEED: u64 = 1;

/// Random starts per case and method.
const STARTS: u64 = 20;

/// The statistics of one (case, method) row.
struct Row {
    method: Method,
    median_seconds: f64,
    max_seconds: f64,
    median_evaluations: f64,
    total_evaluations: usize,
    median_objective: f64,
    median_lambda_min_as: f64,
    improved: usize,
    statuses: BTreeMap<&'static str, usize>,
}

/// Median of the finite values (NaN when there are none).
fn median(values: &[f64]) -> f64 {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    v.sort_by(f64::total_cmp);
    match v.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => v[n / 2],
        n => 0.5 * (v[n / 2 - 1] + v[n / 2]),
    }
}

fn run(problem: &AnyProblem, method: Method, starts: u64) -> Result<Row, Box<dyn Error>> {
    let (mut seconds, mut evaluations) = (Vec::new(), Vec::new());
    let (mut objective, mut lambda_min_as) = (Vec::new(), Vec::new());
    let mut improved = 0;
    let mut statuses = BTreeMap::new();
    for index in 0..starts {
        let outcome = problem.plan(method, InitialGuess::Random { seed: SEED, index })?;
        let start = problem.evaluate(&outcome.initial_guess)?.methods[&Method::As].lambda_min;
        if outcome.lambda_min_as > start {
            improved += 1;
        }
        *statuses.entry(outcome.status.name()).or_insert(0) += 1;
        seconds.push(outcome.solve_seconds);
        evaluations.push(outcome.evaluations as f64);
        objective.push(outcome.objective);
        lambda_min_as.push(outcome.lambda_min_as);
    }
    Ok(Row {
        method,
        median_seconds: median(&seconds),
        max_seconds: seconds.iter().copied().fold(f64::NAN, f64::max),
        median_evaluations: median(&evaluations),
        total_evaluations: evaluations.iter().sum::<f64>() as usize,
        median_objective: median(&objective),
        median_lambda_min_as: median(&lambda_min_as),
        improved,
        statuses,
    })
}

fn main() -> Result<(), Box<dyn Error>> {
    // `cargo bench` passes `--bench`; without it (`cargo test --benches`) one start checks that the
    // bench runs. Any other argument names a case or a method to keep.
    let args: Vec<String> = std::env::args().skip(1).collect();
    let starts = if args.iter().any(|a| a == "--bench") { STARTS } else { 1 };
    let filters: Vec<&str> = args.iter().map(String::as_str).filter(|a| !a.starts_with('-')).collect();
    let keep = |name: &str, all: &[&str]| {
        let named: Vec<&str> = filters.iter().copied().filter(|f| all.contains(f)).collect();
        named.is_empty() || named.contains(&name)
    };
    let method_names: Vec<&str> = Method::ALL.iter().map(|m| m.name()).collect();
    println!("{starts} seeded random starts (seed {SEED}) per case and method; times are wall-clock, one thread");
    for name in CASES.into_iter().filter(|n| keep(n, &CASES)) {
        let problem = AnyProblem::from_scenario(&Scenario::load(name)?)?;
        println!();
        println!(
            "{name:<10} {:>16} {:>10} {:>10} {:>12} {:>11} {:>12} {:>14} {:>9}  statuses",
            "method", "median ms", "max ms", "median evals", "total evals", "median obj", "median lmin_as", "improved"
        );
        let mut rows = Vec::new();
        for method in Method::ALL.into_iter().filter(|m| keep(m.name(), &method_names)) {
            let row = run(&problem, method, starts)?;
            let statuses: Vec<String> = row.statuses.iter().map(|(s, c)| format!("{s} {c}")).collect();
            println!(
                "{:<10} {:>16} {:>10.1} {:>10.1} {:>12.1} {:>11} {:>12.4} {:>14.4} {:>5}/{starts:<3}  {}",
                "",
                row.method.name(),
                row.median_seconds * 1e3,
                row.max_seconds * 1e3,
                row.median_evaluations,
                row.total_evaluations,
                row.median_objective,
                row.median_lambda_min_as,
                row.improved,
                statuses.join(", ")
            );
            rows.push(row);
        }
        if let Some(exact) = rows.iter().find(|r| r.method == Method::As) {
            for row in rows.iter().filter(|r| r.method != Method::As) {
                println!(
                    "{name:<10} median solve time as / {}: {:.2}",
                    row.method.name(),
                    exact.median_seconds / row.median_seconds
                );
            }
        }
    }
    Ok(())
}
