//! Compares the exact objective gradient with central finite differences at a random start:
//! `cargo run --release -p flatsense-devtools --bin check_gradient`.
use flatsense::AnyProblem;
use flatsense::gramian::Method;
use flatsense::plan::random::{path_rng, random_feasible};
use flatsense::plan::{Decision, Evaluator};
use flatsense::scenario::Scenario;
use flatsense::with_problem;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    for name in ["unicycle", "quadrotor"] {
        let scenario = Scenario::load(name)?;
        let problem = AnyProblem::from_scenario(&scenario)?;
        with_problem!(&problem, |p| {
            let decision = Decision::new(p);
            let mut rng = path_rng(1, 0);
            let x0 = random_feasible(p, &decision, &scenario.random, &mut rng)?;
            for method in Method::ALL {
                let mut ev = Evaluator::new(p, method);
                let n = x0.len();
                let m = ev.constraint_count();
                let mut g = vec![0.0; n];
                let mut j = vec![0.0; n * m];
                ev.evaluate_with_gradient(&x0, &mut g, &mut j)?;
                let mut worst: f64 = 0.0;
                let mut worst_c: f64 = 0.0;
                for k in 0..n {
                    let h = 1e-6 * (1.0 + x0[k].abs());
                    let mut xp = x0.clone();
                    xp[k] += h;
                    let mut xm = x0.clone();
                    xm[k] -= h;
                    let fp = ev.evaluate(&xp)?.mu_norm;
                    let cp = ev.constraints().to_vec();
                    let fm = ev.evaluate(&xm)?.mu_norm;
                    let cm = ev.constraints().to_vec();
                    let fd = (fp - fm) / (2.0 * h);
                    worst = worst.max((fd - g[k]).abs() / (1.0 + fd.abs()));
                    for i in 0..m {
                        let fdc = (cp[i] - cm[i]) / (2.0 * h);
                        worst_c = worst_c.max((fdc - j[i * n + k]).abs() / (1.0 + fdc.abs()));
                    }
                    if method == Method::As && name == "quadrotor" {
                        let mut fds = Vec::new();
                        for hh in [1e-3, 1e-4, 1e-5, 1e-7] {
                            let mut xp = x0.clone();
                            xp[k] += hh;
                            let mut xm = x0.clone();
                            xm[k] -= hh;
                            fds.push((ev.evaluate(&xp)?.mu_norm - ev.evaluate(&xm)?.mu_norm) / (2.0 * hh));
                        }
                        println!("  {name} x[{k}] exact {:.6e} fd {fd:.6e} {fds:?}", g[k]);
                    }
                }
                println!("{name} {method}: worst rel gradient error {worst:.2e}, constraints {worst_c:.2e}");
            }
        });
    }
    Ok(())
}
