//! Times the phases of one evaluation (sampling, Gramian, constraints) in f64 and in 10-wide
//! duals, and the reverse-mode objective gradient: `./target/release/phase_times
//! unicycle as [phase] [repetitions]`.
use flatsense::AnyProblem;
use flatsense::gramian::Method;
use flatsense::plan::Decision;
use flatsense::plan::random::{path_rng, random_feasible};
use flatsense::real::{Grad, unit};
use flatsense::scenario::Scenario;
use flatsense::trajectory::Trajectory;
use flatsense::with_problem;
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let name = std::env::args().nth(1).unwrap_or_else(|| "unicycle".into());
    let method: Method = std::env::args().nth(2).unwrap_or_else(|| "as".into()).parse()?;
    // optional: time only the phases whose label contains the third argument, the fourth times
    // (for profilers and instruction counters)
    let only = std::env::args().nth(3).unwrap_or_default();
    let reps =
        std::env::args().nth(4).and_then(|r| r.parse().ok()).unwrap_or(if only.is_empty() { 500 } else { 20_000 });
    let scenario = Scenario::load(&name)?;
    let problem = AnyProblem::from_scenario(&scenario)?;
    with_problem!(&problem, |p| {
        let decision = Decision::new(p);
        let x0 = random_feasible(p, &decision, &scenario.random, &mut path_rng(1, 0))?;
        let mut sampler = p.sampler();
        let mut pts = Vec::new();
        let mut traj = Trajectory::new();
        let mut cons = Vec::new();
        let time = |label: &str, f: &mut dyn FnMut()| {
            if !label.contains(only.as_str()) {
                f();
                return;
            }
            let t = Instant::now();
            for _ in 0..reps {
                f();
            }
            println!("{label:>24}: {:8.1} us", t.elapsed().as_secs_f64() / reps as f64 * 1e6);
        };
        time("f64 control points", &mut || decision.control_points(p, &x0, &mut pts));
        time("f64 sample", &mut || sampler.sample(&p.model, &pts, &mut traj).unwrap());
        time("f64 gramian", &mut || {
            p.gramian(method, &traj).unwrap();
        });
        time("f64 constraints", &mut || p.constraints(&traj, &mut cons));
        let xd: Vec<Grad<10>> = x0.iter().enumerate().map(|(i, &v)| unit::<10>(v, i)).collect();
        let mut ptsd = Vec::new();
        let mut trajd = Trajectory::new();
        let mut consd = Vec::new();
        time("dual control points", &mut || decision.control_points(p, &xd, &mut ptsd));
        time("dual sample", &mut || sampler.sample(&p.model, &ptsd, &mut trajd).unwrap());
        time("dual gramian", &mut || {
            p.gramian(method, &trajd).unwrap();
        });
        let mut work = flatsense::gramian::CoefficientSensitivities::default();
        time("reverse objective gradient", &mut || {
            p.objective_gradient(method, &trajd, &mut work).unwrap();
        });
        time("dual constraints", &mut || p.constraints(&trajd, &mut consd));
    });
    Ok(())
}
