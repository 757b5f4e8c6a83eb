//! Online active sensing: the receding-horizon loop on both robots from their offline plans.

use flatsense::estimate::{EstimatorKind, TrackingLaw, TruthProtocol};
use flatsense::model::FlatSystem;
use flatsense::online::{OnlineRun, OnlineSettings, ReplanDecision, run_online};
use flatsense::plan::plan;
use flatsense::problem::Problem;
use flatsense::scenario::Scenario;
use flatsense::{AnyProblem, InitialGuess, Method};

fn settings(method: Method, degree: usize) -> OnlineSettings {
    OnlineSettings {
        method,
        replan_every: 5,
        // no replan stops at its budget, so that the runs are deterministic
        max_replan_seconds: 10.0,
        replan_ftol_rel: flatsense::online::DEFAULT_REPLAN_FTOL_REL,
        replan_constraint_tolerance: flatsense::online::DEFAULT_REPLAN_CONSTRAINT_TOLERANCE,
        max_replan_evaluations: flatsense::online::DEFAULT_MAX_REPLAN_EVALUATIONS,
        estimator: EstimatorKind::Ekf,
        law: TrackingLaw::from_poles(&TrackingLaw::default_poles(degree)).unwrap(),
        truth: TruthProtocol::OnPlan,
        seed: 1,
        compare_cold: false,
    }
}

fn online<M: FlatSystem<N, 2, NE>, const N: usize, const NE: usize>(
    problem: &Problem<M, N, 2, NE>,
    settings: &OnlineSettings,
) -> OnlineRun {
    let offline = plan(problem, settings.method, InitialGuess::Random { seed: 1, index: 0 }).expect("a start");
    let points = problem.control_points(&offline.control_points).expect("the plan's points");
    run_online(problem, settings, &points).expect("an online run")
}

/// The run with its timings zeroed, for comparing two runs.
fn canonical(run: &OnlineRun) -> String {
    let mut run = run.clone();
    for r in &mut run.online.replans {
        r.wall_ms = 0.0;
    }
    format!("{run:#?}")
}

fn check<M: FlatSystem<N, 2, NE>, const N: usize, const NE: usize>(
    name: &str,
    problem: &Problem<M, N, 2, NE>,
    method: Method,
) {
    let s = settings(method, problem.model.relative_degree());
    let run = online(problem, &s);
    let steps = problem.horizon.steps;
    for (label, r) in [("online", &run.online), ("offline", &run.offline)] {
        assert!(r.stopped.is_none(), "{name} {label}: stopped: {:?}", r.stopped);
        assert_eq!(r.steps.len(), steps, "{name} {label}: every step is recorded");
        let m = r.final_metrics.expect("final metrics");
        assert!(m.rms_final.is_finite() && m.lambda_min_info > 0.0 && m.tracking_error.is_finite());
        assert!(r.steps.iter().all(|s| s.covariance_eigenvalues.iter().all(|v| *v > 0.0)));
    }
    // a replan every 5 steps while at least L steps remain
    let expected = (1..steps).filter(|i| i % s.replan_every == 0 && steps - i >= problem.spline.count()).count();
    let replans = &run.online.replans;
    assert_eq!(replans.len(), expected, "{name} {method}: one replan every 5 steps");
    let applied = replans.iter().filter(|r| r.decision == ReplanDecision::Applied).count();
    assert_eq!(run.online.plans.len(), 1 + applied);
    assert!(2 * applied >= replans.len(), "{name} {method}: {applied} of {} replans applied", replans.len());
    for r in replans {
        // a plan is applied only when it ends feasible and better than the current one
        if r.decision == ReplanDecision::Applied {
            assert!(r.objective_after.is_finite());
            let better = r.objective_before.is_nan() || r.objective_after > r.objective_before;
            assert!(better, "{name}: applied {} over {}", r.objective_after, r.objective_before);
        }
        // (a replan from an estimate outside the state box is refused before any evaluation)
        let refused = r.message.as_deref().is_some_and(|m| m.contains("bounds.state"));
        assert!(r.wall_ms > 0.0 && (r.evaluations > 0 || refused), "{name}: {r:?}");
        assert!(r.evaluations <= s.max_replan_evaluations, "{name}: {r:?}");
    }
    assert!(run.offline.replans.is_empty() && run.offline.plans.len() == 1);
    // the offline run is the offline plan tracked on the same noise: both start alike
    assert_eq!(run.online.steps[..s.replan_every], run.offline.steps[..s.replan_every]);
    assert_eq!(canonical(&online(problem, &s)), canonical(&run), "{name} {method}: a second run differs");
}
#[test]
fn online_runs_replan_and_finish_on_both_robots() {
    for name in ["unicycle", "quadrotor"] {
        let problem = AnyProblem::from_scenario(&Scenario::load(name).unwrap()).unwrap();
        for method in [Method::As, Method::AsFl] {
            match &problem {
                AnyProblem::Unicycle(p) => check(name, p, method),
                AnyProblem::PlanarQuadrotor(p) => check(name, p, method),
                AnyProblem::Car(p) => check(name, p, method),
            }
        }
    }
}

#[test]
fn a_cold_reference_is_measured_and_never_applied() {
    let problem = AnyProblem::from_scenario(&Scenario::load("unicycle").unwrap()).unwrap();
    let AnyProblem::Unicycle(p) = &problem else { unreachable!("the unicycle scenario") };
    let warm = settings(Method::As, 2);
    let with_cold = OnlineSettings { compare_cold: true, ..warm.clone() };
    let (a, b) = (online(p, &warm), online(p, &with_cold));
    assert_eq!(a.online.steps, b.online.steps, "the cold solves change nothing of the run");
    assert!(b.online.replans.iter().all(|r| r.cold.is_some()) && a.online.replans.iter().all(|r| r.cold.is_none()));
    let solved = b.online.replans.iter().filter_map(|r| r.cold.as_ref()).filter(|c| c.evaluations > 0).count();
    assert!(solved > 0, "some cold solves found a random start");
}

#[test]
fn a_replan_stops_at_its_evaluation_budget() {
    let problem = AnyProblem::from_scenario(&Scenario::load("quadrotor").unwrap()).unwrap();
    let AnyProblem::PlanarQuadrotor(p) = &problem else { unreachable!("the quadrotor scenario") };
    let free = settings(Method::AsFl, 4);
    let capped = OnlineSettings { max_replan_evaluations: 6, ..free.clone() };
    let (a, b) = (online(p, &free), online(p, &capped));
    let most = |run: &OnlineRun| run.online.replans.iter().map(|r| r.evaluations).max().unwrap_or(0);
    assert!(most(&a) > 6, "some replan of the default budget needs more than 6 evaluations");
    assert!(most(&b) <= 6, "a replan ran {} evaluations past its budget of 6", most(&b));
    // a replan stopped at its budget is still applied when it ends feasible and better
    assert!(b.online.replans.iter().any(|r| r.status == "iteration_limit"));
    for r in b.online.replans.iter().filter(|r| r.decision == ReplanDecision::Applied) {
        assert!(r.objective_before.is_nan() || r.objective_after > r.objective_before, "{r:?}");
    }
}
