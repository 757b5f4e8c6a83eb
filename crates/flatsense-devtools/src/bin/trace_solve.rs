//! Prints every evaluation of one solve (objective, largest constraint value) as the planner
//! runs it (the scenario's constraint rows).
//!
//! `cargo run --release -p flatsense-devtools --bin trace_solve -- unicycle as 6 [index]` (the planner
//! bench's starts are seed 1, index 0..20)

use flatsense::AnyProblem;
use flatsense::gramian::Method;
use flatsense::plan::{EvaluationRecord, InitialGuess, NloptSolver, Observe, initial_decision, solve_observed};
use flatsense::scenario::Scenario;
use flatsense::with_problem;

/// Prints every evaluation: the objective, the largest constraint and, with derivatives, the
/// gradient.
struct Printer;

impl Observe for Printer {
    fn observe(&mut self, e: &EvaluationRecord<'_>) {
        match &e.result {
            Ok(s) => {
                if let Some(g) = e.gradient {
                    let norm = g.iter().map(|v| v * v).sum::<f64>().sqrt();
                    println!("  grad norm {norm:.3e} at f = {:.4} x {:.3?} g {:.3?}", s.mu_norm, e.x, g);
                }
                let (i, v) =
                    e.constraints.iter().enumerate().fold((0, f64::MIN), |a, (i, &v)| if v > a.1 { (i, v) } else { a });
                println!("f = {:.6} max g = {v:.3e} (constraint {i})", s.mu_norm);
            }
            Err(error) => println!("error: {error}"),
        }
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let scenario = Scenario::load(args.get(1).map_or("unicycle", |s| s))?;
    let method: Method = args.get(2).map_or("as", |s| s).parse()?;
    let seed: u64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(6);
    let index: u64 = args.get(4).and_then(|s| s.parse().ok()).unwrap_or(0);
    let problem = AnyProblem::from_scenario(&scenario)?;
    with_problem!(&problem, |p| {
        let x0 = initial_decision(p, InitialGuess::Random { seed, index })?;
        let solver = NloptSolver { settings: scenario.solver.clone() };
        let o = solve_observed(p, method, &solver, &x0, Some(&mut Printer));
        println!("{:?} {} evals, f = {}", o.status, o.evaluations, o.objective);
    });
    Ok(())
}
