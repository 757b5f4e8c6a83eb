//! Prints every evaluation of one solve (objective, largest constraint value), with the
//! scenario's `constraint_rows = "blocks"` if set (other settings: every row).
//!
//! `cargo run --release -p flatsense --example trace_solve -- unicycle as 6 [index]` (the planner
//! bench's starts are seed 1, index 0..20)

use flatsense::AnyProblem;
use flatsense::gramian::Method;
use flatsense::plan::{Evaluator, InitialGuess, NloptSolver, Nlp, NlpSolver, initial_decision};
use flatsense::scenario::Scenario;
use flatsense::with_problem;

struct Logged<'a, 'p, M, const N: usize, const K: usize, const NE: usize>(&'a mut Evaluator<'p, M, N, K, NE>);

impl<M: flatsense::model::FlatSystem<N, K, NE>, const N: usize, const K: usize, const NE: usize> Nlp
    for Logged<'_, '_, M, N, K, NE>
{
    fn dimension(&self) -> usize {
        self.0.decision().len()
    }
    fn constraint_count(&self) -> usize {
        self.0.constraint_count()
    }
    fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
        (self.0.decision().lower.clone(), self.0.decision().upper.clone())
    }
    fn evaluate(&mut self, x: &[f64], c: &mut [f64], d: Option<(&mut [f64], &mut [f64])>) -> Result<f64, String> {
        let r = match d {
            Some((g, j)) => {
                let r = self.0.evaluate_with_gradient(x, g, j);
                if let Ok(s) = &r {
                    println!(
                        "  grad norm {:.3e} at f = {:.4} x {:.3?} g {:.3?}",
                        g.iter().map(|v| v * v).sum::<f64>().sqrt(),
                        s.mu_norm,
                        x,
                        g
                    );
                }
                r
            }
            None => self.0.evaluate(x),
        };
        match r {
            Ok(s) => {
                c.copy_from_slice(self.0.constraints());
                let (i, v) = c.iter().enumerate().fold((0, f64::MIN), |a, (i, &v)| if v > a.1 { (i, v) } else { a });
                println!("f = {:.6} max g = {v:.3e} (constraint {i})", s.mu_norm);
                Ok(s.mu_norm)
            }
            Err(e) => {
                println!("error: {e}");
                Err(e.to_string())
            }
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
        let mut ev = Evaluator::new(p, method);
        let solver = NloptSolver { settings: scenario.solver.clone() };
        let mut logged = Logged(&mut ev);
        // the rows the planner hands NLopt: all of them, or the block maxima (screening is not
        // traced: this adaptor has no constraint scales)
        let o = if p.solver.constraint_rows == flatsense::scenario::ConstraintRows::Blocks {
            let blocks = p.solver_blocks();
            solver.solve(&mut flatsense::plan::blocks::BlockMaxima::new(&mut logged, blocks), &x0)
        } else {
            solver.solve(&mut logged, &x0)
        };
        println!("{:?} {} evals, f = {}", o.status, o.evaluations, o.objective);
    });
    Ok(())
}
