//! One estimator run (each of `ekf`, `flat_ekf`, `flat_ekf_linearized`, `flat_ekf_applied`,
//! `ukf`: every prediction and update over the horizon) per case on the executed first seeded
//! random feasible start, with fixed noise draws (the filters are 20 runs x the chosen estimators
//! x 3 methods of every Monte-Carlo path).
//!
//! `cargo bench -p flatsense --bench estimator [-- FILTER]`

use criterion::{Criterion, criterion_group, criterion_main};
use flatsense::AnyProblem;
use flatsense::estimate::{EstimatorKind, FilterSetup, execute, measurements, run_estimator};
use flatsense::gramian::Method;
use flatsense::plan::{Evaluator, InitialGuess, initial_decision};
use flatsense::scenario::Scenario;
use flatsense::trajectory::Trajectory;
use flatsense::with_problem;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;

/// Every shipped scenario: the letter's Case A and Case B, the car, the bearing and position sensors.
const CASES: [&str; 5] = ["unicycle", "quadrotor", "car", "unicycle-bearing", "quadrotor-position"];

fn estimator(c: &mut Criterion) {
    for name in CASES {
        let scenario = Scenario::load(name).unwrap_or_else(|e| panic!("scenario {name}: {e}"));
        let any = AnyProblem::from_scenario(&scenario).unwrap_or_else(|e| panic!("scenario {name}: {e}"));
        with_problem!(&any, |p| {
            let x0 = initial_decision(p, InitialGuess::Random { seed: 1, index: 0 }).expect("a random feasible start");
            let points = Evaluator::new(p, Method::As).control_points(&x0);
            let mut traj = Trajectory::new();
            p.sampler().sample(&p.model, &points, &mut traj).expect("sampling");
            let truth = execute(&p.model, &traj);
            let z = measurements(&p.model, &p.info.sensor, &truth, &mut ChaCha8Rng::seed_from_u64(7));
            // the filters start on the truth: the bench times the filter, not its divergence
            let q_hat0 = truth[0];
            let info = &p.info;
            let setup = FilterSetup::from_information(&p.model, &info.sensor, &info.prior, &info.extended_prior)
                .expect("SPD priors");
            let mut group = c.benchmark_group(format!("estimator/{name}"));
            for kind in EstimatorKind::ALL {
                group.bench_function(kind.name(), |b| {
                    b.iter(|| {
                        run_estimator(kind, &setup, black_box(&traj), &truth, &z, &q_hat0).expect("the filter runs")
                    })
                });
            }
            group.finish();
        });
    }
}

criterion_group!(benches, estimator);
criterion_main!(benches);
