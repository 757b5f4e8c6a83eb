//! One whole online run (the offline plan tracked for the horizon with a replan every 5 steps,
//! and the same run without replanning) per robot and method, from the plan of the first seeded
//! random start, with a replan budget large enough that no replan stops at it. The per-replan
//! latencies are in `flatsense online`'s `online.json` (`timing`).
//!
//! `cargo bench -p flatsense --bench online [-- FILTER]`

use criterion::{Criterion, criterion_group, criterion_main};
use flatsense::estimate::{EstimatorKind, TrackingLaw, TruthProtocol};
use flatsense::online::{OnlineSettings, run_online};
use flatsense::plan::plan;
use flatsense::scenario::Scenario;
use flatsense::{AnyProblem, FlatSystem, InitialGuess, Method, with_problem};
use std::hint::black_box;

fn online(c: &mut Criterion) {
    for name in ["unicycle", "quadrotor"] {
        let scenario = Scenario::load(name).unwrap_or_else(|e| panic!("scenario {name}: {e}"));
        let any = AnyProblem::from_scenario(&scenario).unwrap_or_else(|e| panic!("scenario {name}: {e}"));
        with_problem!(&any, |p| {
            let mut group = c.benchmark_group(format!("online/{name}"));
            group.sample_size(10);
            for method in [Method::As, Method::AsFl] {
                let offline = plan(p, method, InitialGuess::Random { seed: 1, index: 0 }).expect("a start");
                let points = p.control_points(&offline.control_points).expect("the plan's points");
                let poles = TrackingLaw::default_poles(p.model.relative_degree());
                let settings = OnlineSettings {
                    method,
                    replan_every: 5,
                    max_replan_seconds: 10.0,
                    replan_ftol_rel: flatsense::online::DEFAULT_REPLAN_FTOL_REL,
                    replan_constraint_tolerance: flatsense::online::DEFAULT_REPLAN_CONSTRAINT_TOLERANCE,
                    max_replan_evaluations: flatsense::online::DEFAULT_MAX_REPLAN_EVALUATIONS,
                    estimator: EstimatorKind::Ekf,
                    law: TrackingLaw::from_poles(&poles).expect("stable poles"),
                    truth: TruthProtocol::OnPlan,
                    seed: 1,
                    compare_cold: false,
                };
                group.bench_function(method.name(), |b| {
                    b.iter(|| run_online(p, &settings, black_box(&points)).expect("an online run"))
                });
            }
            group.finish();
        });
    }
}

criterion_group!(benches, online);
criterion_main!(benches);
