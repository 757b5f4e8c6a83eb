//! Plans a few unicycle and quadrotor paths from seeded random starts with every method.
//!
//! `cargo run --release -p flatsense --example plan_paths [paths]`

use flatsense::AnyProblem;
use flatsense::gramian::Method;
use flatsense::plan::random::{path_rng, random_feasible};
use flatsense::plan::{Decision, NloptSolver, solve};
use flatsense::scenario::Scenario;
use flatsense::with_problem;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let paths: u64 = std::env::args().nth(1).and_then(|a| a.parse().ok()).unwrap_or(3);
    for name in ["unicycle", "quadrotor"] {
        let scenario = Scenario::load(name)?;
        let problem = AnyProblem::from_scenario(&scenario)?;
        let solver = NloptSolver { settings: scenario.solver.clone() };
        with_problem!(&problem, |p| {
            let decision = Decision::new(p);
            for i in 0..paths {
                let mut rng = path_rng(scenario.experiment.seed, i);
                let x0 = random_feasible(p, &decision, &scenario.random, &mut rng)?;
                let e0 = problem.evaluate(&solve(p, Method::As, &solver, &x0).initial_guess)?;
                println!("{name} path {i}: random lambda_min_as = {:.3}", e0.methods[&Method::As].lambda_min);
                let warm = solve(p, Method::AsFlBrunovsky, &solver, &x0);
                let w = solve(p, Method::As, &solver, &warm.x);
                println!("  as warm-started from as-fl-brunovsky: {} objective {:.4}", w.status.name(), w.objective);
                for method in Method::ALL {
                    let o = solve(p, method, &solver, &x0);
                    println!(
                        "  {:>16} {:>18} evals {:4} {:8.1} ms  objective {:10.4}  lambda_min {:10.4}  lambda_min_as {:10.4}  viol {:.1e} {}",
                        method.name(),
                        o.status.name(),
                        o.evaluations,
                        o.solve_seconds * 1e3,
                        o.objective,
                        o.lambda_min,
                        o.lambda_min_as,
                        o.max_violation,
                        o.message.unwrap_or_default()
                    );
                }
            }
        });
    }
    Ok(())
}
