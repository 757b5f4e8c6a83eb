//! One Gramian evaluation (`Problem::gramian` + `spectrum`) per method and case on a fixed seeded
//! random feasible start, the `f64` sampling of the trajectory it runs on, and the check of its
//! bounds between the samples (`Problem::fine_grid`, its work memory, and
//! `Problem::locate_between_samples`: the grid ten times finer and the maxima located on it).
//!
//! `cargo bench -p flatsense --bench gramian [-- FILTER]`

use criterion::{Criterion, criterion_group, criterion_main};
use flatsense::AnyProblem;
use flatsense::gramian::Method;
use flatsense::objective::spectrum;
use flatsense::plan::{Evaluator, InitialGuess, initial_decision};
use flatsense::scenario::Scenario;
use flatsense::trajectory::Trajectory;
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

fn gramian(c: &mut Criterion) {
    for name in CASES {
        let any = problem(name);
        with_problem!(&any, |p| {
            let x0 = initial_decision(p, START).expect("a random feasible start");
            let points = Evaluator::new(p, Method::As).control_points(&x0);
            let mut sampler = p.sampler();
            let mut traj = Trajectory::new();
            let mut group = c.benchmark_group(format!("gramian/{name}"));
            group.bench_function("sample", |b| {
                b.iter(|| sampler.sample(&p.model, black_box(&points), &mut traj).expect("sampling"))
            });
            group.bench_function("fine_grid", |b| b.iter(|| p.fine_grid()));
            let mut grid = p.fine_grid();
            group.bench_function("locate_between_samples", |b| {
                b.iter(|| p.locate_between_samples(&mut grid, black_box(&points)).expect("sampling"))
            });
            sampler.sample(&p.model, &points, &mut traj).expect("sampling");
            for method in Method::ALL {
                group.bench_function(method.name(), |b| {
                    b.iter(|| {
                        let g = p.gramian(method, black_box(&traj)).expect("Gramian");
                        spectrum(&g, p.mu).expect("spectrum")
                    })
                });
            }
            group.finish();
        });
    }
}

criterion_group!(benches, gramian);
criterion_main!(benches);
