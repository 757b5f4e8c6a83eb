//! The experiment's online variants: common random numbers with the offline plans, and replans
//! that are counted and reproducible.

use flatsense::estimate::{Control, EstimatorKind, TrackingLaw, TruthProtocol};
use flatsense::experiment::{
    ExperimentSettings, OnlineVariants, PathMethod, PathResult, ReplanLatency, Summary, summarize,
};
use flatsense::scenario::Scenario;
use flatsense::{AnyProblem, Method};

const AS: PathMethod = PathMethod::Plan(Method::As);
const AS_FL: PathMethod = PathMethod::Plan(Method::AsFl);
const AS_ONLINE: PathMethod = PathMethod::Online(Method::As);
const AS_FL_ONLINE: PathMethod = PathMethod::Online(Method::AsFl);

fn settings(replan_every: usize) -> ExperimentSettings {
    ExperimentSettings {
        paths: 2,
        runs: 2,
        seed: 3,
        methods: vec![PathMethod::Random, AS, AS_FL, AS_ONLINE, AS_FL_ONLINE],
        estimators: vec![EstimatorKind::Ekf, EstimatorKind::FlatEkf],
        truth: TruthProtocol::Perturbed,
        control: Control::Tracking(TrackingLaw::from_poles(&[-1.0, -2.0]).expect("stable poles")),
        online: OnlineVariants { replan_every, ..Default::default() },
    }
}

fn run(problem: &AnyProblem, settings: &ExperimentSettings) -> Vec<PathResult> {
    (0..settings.paths).map(|i| problem.experiment_path(settings, i)).collect()
}

fn unicycle() -> AnyProblem {
    AnyProblem::from_scenario(&Scenario::load("unicycle").unwrap()).unwrap()
}

#[test]
fn without_replans_an_online_variant_is_its_tracked_plan() {
    // a period as long as the horizon: the loop never replans, so with common random numbers
    // the online variant is the offline plan tracked on the same start and noise, bit for bit
    let problem = unicycle();
    let s = settings(problem.steps());
    for path in run(&problem, &s) {
        for (online, offline) in [(AS_ONLINE, AS), (AS_FL_ONLINE, AS_FL)] {
            let (a, b) = (&path.methods[&online], &path.methods[&offline]);
            assert_eq!(a.control_points, b.control_points, "the online variant starts from the plan");
            for kind in &s.estimators {
                let mut online_metrics = a.estimators[kind].clone().expect("online metrics");
                let tally = online_metrics.online.take().expect("a replan tally");
                assert_eq!((tally.replans, tally.applied), (0, 0));
                assert_eq!(Some(online_metrics), b.estimators[kind].clone(), "path {} {online} {kind}", path.index);
            }
            assert!(a.lambda_min_gramian.is_nan(), "an online run has no one path's Gramian");
        }
    }
}

#[test]
fn online_variants_replan_reproducibly_and_compare_with_their_plans() {
    let problem = unicycle();
    let s = settings(10);
    let first = run(&problem, &s);
    let steps = problem.steps();
    let count = problem.control_point_count();
    let per_run = (1..steps).filter(|i| i % 10 == 0 && steps - i >= count).count();
    for path in &first {
        for online in [AS_ONLINE, AS_FL_ONLINE] {
            let r = &path.methods[&online];
            for kind in &s.estimators {
                let m = r.estimators[kind].as_ref().expect("online metrics");
                let tally = m.online.as_ref().expect("a replan tally");
                assert_eq!(tally.replans, per_run * s.runs, "{online} {kind}: every run replans every 10 steps");
                assert!(tally.applied <= tally.replans && tally.wall_ms.len() == tally.replans);
                assert!(m.rms_final.is_finite() && m.lambda_min_info > 0.0 && m.tracking_error_final.is_finite());
            }
            assert!(r.evaluations > 0 && r.solve_seconds > 0.0, "the replans' cost per run");
        }
    }
    // the same seed gives the same results (timings aside)
    let canonical = |results: &[PathResult]| {
        let mut results = results.to_vec();
        for p in &mut results {
            for r in p.methods.values_mut() {
                r.solve_seconds = 0.0;
                for m in r.estimators.values_mut().flatten() {
                    if let Some(t) = &mut m.online {
                        t.wall_ms.iter_mut().for_each(|w| *w = 0.0);
                    }
                }
            }
        }
        format!("{results:?}")
    };
    assert_eq!(canonical(&run(&problem, &s)), canonical(&first));
    let summary: Summary = summarize(&first, &s.methods, &s.estimators);
    for online in [AS_ONLINE, AS_FL_ONLINE] {
        assert!(
            summary.comparisons.iter().any(|c| c.a == online && c.b == online.offline()),
            "{online} is compared with its offline plan"
        );
        assert!(!summary.comparisons.iter().any(|c| c.a == online && c.b == PathMethod::Random));
        let latency: &ReplanLatency = &summary.replans[&(online, EstimatorKind::Ekf)];
        assert_eq!(latency.replans, per_run * s.runs * s.paths);
        assert!(latency.wall_ms_median <= latency.wall_ms_p99 && latency.wall_ms_p99 <= latency.wall_ms_max);
    }
    assert!(summary.correlations.iter().all(|c| c.paths.is_none_or(|m| !matches!(m, PathMethod::Online(_)))));
}

#[test]
fn online_method_names_round_trip() {
    for m in Method::ALL {
        let online = PathMethod::Online(m);
        assert_eq!(PathMethod::parse(online.name()), Some(online));
        assert_eq!(online.offline(), PathMethod::Plan(m));
        assert_eq!(online.letter_estimator(), PathMethod::Plan(m).letter_estimator());
    }
    assert_eq!(PathMethod::parse("random-online"), None);
    assert_eq!(PathMethod::parse("as-online-online"), None);
}
