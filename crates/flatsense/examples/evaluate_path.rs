//! Evaluates one unicycle path with every Gramian method and prints the spectra.
//!
//! `cargo run --release -p flatsense --example evaluate_path`

use flatsense::AnyProblem;
use flatsense::scenario::Scenario;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let scenario = Scenario::load("unicycle")?;
    let problem = AnyProblem::from_scenario(&scenario)?;
    let points =
        vec![vec![14.0, 1.0], vec![12.5, 1.0], vec![10.0, 2.0], vec![7.0, 5.0], vec![5.0, 8.0], vec![3.0, 10.0]];
    let e = problem.evaluate(&points)?;
    for (method, m) in &e.methods {
        println!("{method:>16}: lambda_min = {:.6e}, mu_norm = {:.6e}", m.lambda_min, m.mu_norm);
    }
    println!("feasible = {}, max_violation = {:.3e} ({})", e.feasible, e.max_violation, e.worst_constraint);
    println!("path length = {:.3} m, final state = {:?}", e.path_length, e.final_state);
    Ok(())
}
