//! One objective value (`Evaluator::evaluate`) and one objective + exact gradient with respect to
//! the decision vector, with the full constraint Jacobian (`Evaluator::evaluate_with_gradient`),
//! per method and case on a fixed seeded random feasible start (targets on one
//! core: Case A <= 200 us, Case B <= 600 us for value + gradient).
//!
//! `cargo bench -p flatsense --bench objective [-- FILTER]`

use criterion::{Criterion, criterion_group, criterion_main};
use flatsense::AnyProblem;
use flatsense::gramian::Method;
use flatsense::plan::{Evaluator, InitialGuess, initial_decision};
use flatsense::scenario::Scenario;
use flatsense::with_problem;
use std::hint::black_box;

/// Every shipped scenario: the letter's Case A and Case B, the car, the bearing and position sensors.
const CASES: [&str; 5] = ["unicycle", "quadrotor", "car", "unicycle-bearing", "quadrotor-position"];

/// The path every bench runs on: the first seeded random feasible start.
const START: InitialGuess<'static> = InitialGuess::Random { seed: 1, index: 0 };

fn problem(name: &str) -> AnyProblem {
    let scenario = Scenario::load(name).unwrap_or_else(|e| panic!("scenario {name}: {e}"));
    AnyProblem::from_scenario(&scenario).unwrap_or_else(|e| panic!("scenario {name}: {e}"))
}

fn objective(c: &mut Criterion) {
    for name in CASES {
        let any = problem(name);
        with_problem!(&any, |p| {
            let x0 = initial_decision(p, START).expect("a random feasible start");
            let m = Evaluator::new(p, Method::As).constraint_count();
            eprintln!("objective/{name}: {} decision variables, {m} constraints", x0.len());
            let mut group = c.benchmark_group(format!("objective/{name}"));
            for method in Method::ALL {
                let mut evaluator = Evaluator::new(p, method);
                let n = x0.len();
                let mut gradient = vec![0.0; n];
                let mut jacobian = vec![0.0; n * evaluator.constraint_count()];
                group.bench_function(format!("value/{method}"), |b| {
                    b.iter(|| evaluator.evaluate(black_box(&x0)).expect("objective"))
                });
                group.bench_function(format!("value+gradient/{method}"), |b| {
                    b.iter(|| {
                        evaluator
                            .evaluate_with_gradient(black_box(&x0), &mut gradient, &mut jacobian)
                            .expect("objective and gradient")
                    })
                });
            }
            group.finish();
        });
    }
}

criterion_group!(benches, objective);
criterion_main!(benches);
