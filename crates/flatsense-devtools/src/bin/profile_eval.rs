//! Repeats one objective + gradient evaluation (for profilers):
//! `./target/release/profile_eval unicycle as [repetitions] [gradient]`.
use flatsense::AnyProblem;
use flatsense::gramian::Method;
use flatsense::plan::random::{path_rng, random_feasible};
use flatsense::plan::{Decision, Evaluator};
use flatsense::scenario::Scenario;
use flatsense::with_problem;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let name = std::env::args().nth(1).unwrap_or_else(|| "unicycle".into());
    let method: Method = std::env::args().nth(2).unwrap_or_else(|| "as".into()).parse()?;
    let reps: usize = std::env::args().nth(3).and_then(|a| a.parse().ok()).unwrap_or(200);
    // optional fourth argument `gradient`: time only value + gradient (for instruction counters)
    let value_reps = if std::env::args().nth(4).as_deref() == Some("gradient") { 0 } else { reps };
    let scenario = Scenario::load(&name)?;
    let problem = AnyProblem::from_scenario(&scenario)?;
    with_problem!(&problem, |p| {
        let decision = Decision::new(p);
        let x0 = random_feasible(p, &decision, &scenario.random, &mut path_rng(1, 0))?;
        let mut ev = Evaluator::new(p, method);
        let n = x0.len();
        let mut g = vec![0.0; n];
        let mut j = vec![0.0; n * ev.constraint_count()];
        let t = std::time::Instant::now();
        for _ in 0..reps {
            ev.evaluate_with_gradient(&x0, &mut g, &mut j)?;
        }
        let grad = t.elapsed().as_secs_f64() / reps as f64;
        let t = std::time::Instant::now();
        for _ in 0..value_reps {
            ev.evaluate(&x0)?;
        }
        let value = t.elapsed().as_secs_f64() / value_reps.max(1) as f64;
        println!("{name} {method}: value {:.1} us, value+gradient {:.1} us", value * 1e6, grad * 1e6);
    });
    Ok(())
}
