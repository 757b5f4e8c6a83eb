//! Seeded reproducibility of the Monte-Carlo experiment: the same seed gives the
//! same paths, plans and estimator metrics (timing aside) run after run and whatever the number
//! of threads; another seed gives other random paths. And the statistics of `summarize` on small
//! hand-computed cases: means, sample standard deviations, the sign of an improvement, rank-sum
//! p-values, and a missing value left out and counted.

use crate::common::unicycle_problem;
use flatsense::estimate::{Control, EstimatorKind, TrackingLaw, TruthProtocol};
use flatsense::experiment::run_path;
use flatsense::experiment::{
    EstimatorMetrics, ExperimentSettings, MethodResult, Metric, PathMethod, PathResult, Reading, Summary, summarize,
};
use flatsense::gramian::Method;
use flatsense::plan::Status;
use flatsense::problem::BetweenSamples;
use rayon::prelude::*;
use std::collections::BTreeMap;

/// The letter's estimators.
const LETTER: [EstimatorKind; 2] = EstimatorKind::DEFAULT;

const RANDOM: PathMethod = PathMethod::Random;
const AS: PathMethod = PathMethod::Plan(Method::As);
const AS_FL: PathMethod = PathMethod::Plan(Method::AsFl);

fn settings(seed: u64) -> ExperimentSettings {
    ExperimentSettings {
        paths: 3,
        runs: 3,
        seed,
        methods: vec![RANDOM, AS, AS_FL],
        estimators: LETTER.to_vec(),
        truth: TruthProtocol::OnPlan,
        control: Control::OpenLoop,
        online: Default::default(),
    }
}

/// [`settings`] with a perturbed truth tracked in closed loop by every estimator.
fn closed_loop_settings(seed: u64) -> ExperimentSettings {
    ExperimentSettings {
        estimators: EstimatorKind::ALL.to_vec(),
        truth: TruthProtocol::Perturbed,
        control: Control::Tracking(TrackingLaw::from_poles(&[-1.0, -2.0]).expect("stable poles")),
        ..settings(seed)
    }
}

/// The results with every timing field zeroed, written out in full (`Debug` prints every float
/// so that it reads back to the same bits, and prints NaN as NaN, which `==` would not match).
fn canonical(results: &[PathResult]) -> String {
    let mut results = results.to_vec();
    for p in &mut results {
        for r in p.methods.values_mut() {
            r.solve_seconds = 0.0;
        }
    }
    format!("{results:#?}")
}

fn run_sequential(s: &ExperimentSettings) -> Vec<PathResult> {
    let problem = unicycle_problem();
    (0..s.paths).map(|i| run_path(&problem, s, i)).collect()
}

fn run_in_pool(s: &ExperimentSettings, threads: usize) -> Vec<PathResult> {
    let problem = unicycle_problem();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("a thread pool");
    pool.install(|| (0..s.paths).into_par_iter().map(|i| run_path(&problem, s, i)).collect())
}

#[test]
fn the_same_seed_gives_the_same_results_whatever_the_threads() {
    let s = settings(5);
    let first = run_sequential(&s);
    // the results are complete: every requested method, solved, estimated
    assert_eq!(first.len(), 3);
    for p in &first {
        assert!(p.error.is_none(), "path {}: {:?}", p.index, p.error);
        assert_eq!(p.methods.keys().copied().collect::<Vec<_>>(), [RANDOM, AS, AS_FL]);
        assert_eq!(p.methods[&RANDOM].status, Status::Initial);
        assert_eq!(p.methods[&RANDOM].solve_seconds, 0.0);
        assert!(p.methods[&AS].solve_seconds > 0.0, "a plan takes time: its timing must be masked below");
        for r in p.methods.values() {
            assert!(r.lambda_min_gramian.is_finite() && r.objective.is_finite());
            assert!(r.estimators.values().all(Option::is_some), "path {}: an estimator failed", p.index);
        }
    }
    let reference = canonical(&first);
    assert_eq!(canonical(&run_sequential(&s)), reference, "a second sequential run differs");
    assert_eq!(canonical(&run_in_pool(&s, 1)), reference, "one thread differs from the sequential run");
    assert_eq!(canonical(&run_in_pool(&s, 2)), reference, "two threads differ from one");
}

#[test]
fn closed_loop_runs_are_the_same_whatever_the_threads() {
    let s = closed_loop_settings(5);
    let first = run_sequential(&s);
    for p in &first {
        for r in p.methods.values() {
            let tracked = r.estimators.values().flatten().filter(|m| m.tracking_error_final.is_finite()).count();
            assert!(tracked >= 4, "path {}: {tracked} estimators tracked the plan: {:?}", p.index, r.message);
        }
    }
    let reference = canonical(&first);
    assert_eq!(canonical(&run_in_pool(&s, 2)), reference, "two threads differ from one");
}

#[test]
fn another_seed_changes_the_random_paths() {
    let problem = unicycle_problem();
    let random_only = |seed| ExperimentSettings {
        paths: 3,
        runs: 1,
        seed,
        methods: vec![RANDOM],
        estimators: LETTER.to_vec(),
        truth: TruthProtocol::OnPlan,
        control: Control::OpenLoop,
        online: Default::default(),
    };
    let path = |seed, i| run_path(&problem, &random_only(seed), i).methods[&RANDOM].control_points.clone();
    for i in 0..3 {
        let (a, b) = (path(5, i), path(6, i));
        // P1 is the start; P2 lies on the heading ray at a distance set by the shape's length
        assert_eq!(a[0], b[0], "path {i}: the start does not depend on the seed");
        assert_ne!(a[2..], b[2..], "path {i}: seeds 5 and 6 drew the same free control points");
        assert_eq!(a, path(5, i), "path {i}: the same seed drew different paths");
    }
    assert_ne!(path(5, 0), path(5, 1), "two path indices drew the same path");
}

/// Metrics of one estimator whose every value is `rms` but `lambda_min_info`.
fn metrics(rms: f64, lambda_min_info: f64) -> Option<EstimatorMetrics> {
    Some(EstimatorMetrics {
        rms_final: rms,
        rms_final_median: rms,
        rms_position_final: rms,
        lambda_min_info,
        nees_final: 3.0,
        nees_above_95: 0.05,
        tracking_error_final: 0.0,
        lambda_min_info_known_extension: None,
        failed_runs: 0,
        online: None,
    })
}

fn result(
    status: Status,
    solve_seconds: f64,
    lambda_min_gramian: f64,
    ekf: Option<EstimatorMetrics>,
    flat_ekf: Option<EstimatorMetrics>,
) -> MethodResult {
    MethodResult {
        control_points: vec![vec![0.0, 0.0]; 6],
        status,
        evaluations: 10,
        refinements: 0,
        solve_seconds,
        objective: 1.0,
        lambda_min_gramian,
        lambda_min_gramian_as_fl: lambda_min_gramian,
        between_samples: Ok(BetweenSamples { max_violation: 0.0, worst_constraint: String::new() }),
        estimators: BTreeMap::from([(EstimatorKind::Ekf, ekf), (EstimatorKind::FlatEkf, flat_ekf)]),
        message: None,
    }
}

/// Three paths with round numbers:
///
/// | path | random rms / lambda_G | as rms / lambda_G / s | as-fl ekf rms, flat_ekf rms / lambda_G / s |
/// |------|------------------------|-----------------------|--------------------------------------------|
/// | 0    | 1 / 10                 | 0.4 / 30 / 0.2        | 3, 0.8 / 25 / 0.1                          |
/// | 1    | 2 / 20                 | 0.5 / 40 / 0.4        | 4, 1.2 / 35 / 0.1                          |
/// | 2    | 3 / 30                 | 0.6 / 50 / 0.6        | 5, missing / NaN / 0.1 (numerical failure) |
fn hand_made() -> Vec<PathResult> {
    let random = [(1.0, 10.0), (2.0, 20.0), (3.0, 30.0)];
    let exact = [(0.4, 30.0, 0.2), (0.5, 40.0, 0.4), (0.6, 50.0, 0.6)];
    let flat = [(3.0, Some(0.8), 25.0), (4.0, Some(1.2), 35.0), (5.0, None, f64::NAN)];
    (0..3)
        .map(|i| {
            let (rr, rl) = random[i];
            let (ar, al, at) = exact[i];
            let (fe, ff, fl) = flat[i];
            let status = if fl.is_nan() { Status::NumericalFailure } else { Status::Converged };
            let methods = BTreeMap::from([
                (RANDOM, result(Status::Initial, 0.0, rl, metrics(rr, 100.0 * rr), metrics(rr, 100.0 * rr))),
                (AS, result(Status::Converged, at, al, metrics(ar, 100.0 * ar), metrics(ar, 100.0 * ar))),
                (AS_FL, result(status, 0.1, fl, metrics(fe, 1.0), ff.and_then(|f| metrics(f, 1.0)))),
            ]);
            PathResult { index: i, methods, error: None }
        })
        .collect()
}

/// [`hand_made`] with path 1's AS plan violating a bound between its samples and path 2's AS-FL
/// plan unsampleable on the fine grid.
fn hand_made_between_samples() -> Vec<PathResult> {
    let mut results = hand_made();
    let violated = BetweenSamples { max_violation: 0.3, worst_constraint: "bounds.input.omega upper".into() };
    results[1].methods.get_mut(&AS).expect("as").between_samples = Ok(violated);
    results[2].methods.get_mut(&AS_FL).expect("as-fl").between_samples = Err("zero parametric speed".into());
    results
}

fn mean_std(summary: &Summary, method: PathMethod, key: &str) -> (f64, f64, usize) {
    let ms = summary.methods[&method].get(key).unwrap_or_else(|| panic!("{} has no {key}", method.name()));
    (ms.mean, ms.std, ms.count)
}

fn comparison(summary: &Summary, a: PathMethod, b: PathMethod, metric: Metric, reading: Reading) -> (f64, f64) {
    let c = summary
        .comparisons
        .iter()
        .find(|c| c.a == a && c.b == b && c.metric == metric && c.reading == reading)
        .unwrap_or_else(|| panic!("no comparison {} vs {} on {}", a.name(), b.name(), metric.name()));
    (c.improvement_percent.expect("an improvement"), c.p_value.expect("a p-value"))
}

fn assert_close(found: (f64, f64, usize), expected: (f64, f64, usize), what: &str) {
    let ok = (found.0 - expected.0).abs() <= 1e-12 * expected.0.abs().max(1.0)
        && (found.1 - expected.1).abs() <= 1e-12 * expected.1.abs().max(1.0)
        && found.2 == expected.2;
    assert!(ok, "{what}: (mean, std, count) = {found:?}, expected {expected:?}");
}

#[test]
fn summary_statistics_of_a_hand_computed_case() {
    let results = hand_made();
    let summary = summarize(&results, &[RANDOM, AS, AS_FL], &LETTER);
    assert!(summary.failed_paths.is_empty());

    // mean and sample standard deviation (n - 1)
    assert_close(mean_std(&summary, RANDOM, "rms_final"), (2.0, 1.0, 3), "random rms_final");
    assert_close(mean_std(&summary, AS, "rms_final"), (0.5, 0.1, 3), "as rms_final");
    assert_close(mean_std(&summary, AS, "lambda_min_info"), (50.0, 10.0, 3), "as lambda_min_info");
    assert_close(mean_std(&summary, RANDOM, "lambda_min_gramian"), (20.0, 10.0, 3), "random lambda_min_gramian");
    assert_close(mean_std(&summary, AS, "solve_seconds"), (0.4, 0.2, 3), "as solve_seconds");
    assert_close(mean_std(&summary, AS, "iterations"), (10.0, 0.0, 3), "as iterations");
    // as-fl: the ekf read on every path; the flat_ekf one and the Gramian missing on path 2
    assert_close(mean_std(&summary, AS_FL, "rms_final"), (4.0, 1.0, 3), "as-fl rms_final (ekf)");
    assert_close(mean_std(&summary, AS_FL, "flat_ekf.rms_final"), (1.0, 0.08f64.sqrt(), 2), "as-fl flat_ekf");
    assert_close(mean_std(&summary, AS_FL, "letter.rms_final"), (1.0, 0.08f64.sqrt(), 2), "as-fl letter");
    assert_close(mean_std(&summary, AS, "letter.rms_final"), (0.5, 0.1, 3), "as letter (ekf)");
    assert_close(mean_std(&summary, AS_FL, "lambda_min_gramian"), (30.0, 50.0f64.sqrt(), 2), "as-fl lambda_G");
    // the missing estimate is counted per method
    assert_eq!(summary.excluded[&RANDOM], 0);
    assert_eq!(summary.excluded[&AS], 0);
    assert_eq!(summary.excluded[&AS_FL], 1);
    // every plan holds its constraints between the samples; a violation or an unsampleable fine
    // grid is counted
    assert!(summary.infeasible_between_samples.values().all(|&n| n == 0));
    let flagged = summarize(&hand_made_between_samples(), &[RANDOM, AS, AS_FL], &LETTER).infeasible_between_samples;
    assert_eq!((flagged[&RANDOM], flagged[&AS], flagged[&AS_FL]), (0, 1, 1));

    // improvements: positive when better, in percent of the baseline's mean
    let ekf = Reading::With(EstimatorKind::Ekf);
    let (gain, p) = comparison(&summary, AS, RANDOM, Metric::RmsFinal, ekf);
    assert!((gain - 75.0).abs() < 1e-9, "as vs random rms: (2 - 0.5) / 2 = 75 %, got {gain}");
    // complete separation of two samples of 3, no ties: exact p = 2 / C(6, 3) = 0.1
    assert!((p - 0.1).abs() < 1e-12, "exact rank-sum p = 0.1, got {p}");
    let (gain, _) = comparison(&summary, AS, RANDOM, Metric::LambdaMinGramian, Reading::Path);
    assert!((gain - 100.0).abs() < 1e-9, "as vs random lambda_G: (40 - 20) / 20 = 100 %, got {gain}");
    let (gain, _) = comparison(&summary, AS_FL, RANDOM, Metric::RmsFinal, ekf);
    assert!((gain + 100.0).abs() < 1e-9, "as-fl (ekf) is worse than random: (2 - 4) / 2 = -100 %, got {gain}");
    let (gain, _) = comparison(&summary, AS_FL, RANDOM, Metric::RmsFinal, Reading::Letter);
    assert!((gain - 50.0).abs() < 1e-9, "as-fl (flat_ekf, 2 paths) vs random: (2 - 1) / 2 = 50 %, got {gain}");
    // solve time of as-fl against as: (0.4 - 0.1) / 0.4 = 75 %; the tie among as-fl's three 0.1 s
    // takes the normal approximation: U = 9, Var = 9/12 (7 - 24/30), z = (9 - 4.5 - 0.5) / sd
    let (gain, p) = comparison(&summary, AS_FL, AS, Metric::SolveSeconds, Reading::Path);
    assert!((gain - 75.0).abs() < 1e-9, "as-fl vs as solve time: 75 %, got {gain}");
    assert!((p - 0.063_602_569_620_753_64).abs() < 1e-9, "tie-corrected rank-sum p = 0.0636026, got {p}");
    // no timing comparison against the random baseline (it is not solved)
    assert!(!summary.comparisons.iter().any(|c| c.b == RANDOM && c.metric == Metric::SolveSeconds));
    // every comparison that has two samples has finite numbers
    for c in &summary.comparisons {
        assert!(c.improvement_percent.is_none_or(f64::is_finite) && c.p_value.is_none_or(|p| (0.0..=1.0).contains(&p)));
    }
}

#[test]
fn a_path_without_a_random_start_is_counted_and_left_out() {
    let mut results = hand_made();
    results.push(PathResult { index: 3, methods: BTreeMap::new(), error: Some("random.max_attempts".into()) });
    let summary = summarize(&results, &[RANDOM, AS, AS_FL], &LETTER);
    assert_eq!(summary.failed_paths, [3]);
    assert_eq!(summary.excluded[&RANDOM], 1);
    assert_eq!(summary.excluded[&AS], 1);
    assert_eq!(summary.excluded[&AS_FL], 2);
    // the statistics are those of the three complete paths
    let complete = summarize(&hand_made(), &[RANDOM, AS, AS_FL], &LETTER);
    assert_eq!(summary.methods, complete.methods);
    assert_eq!(summary.comparisons, complete.comparisons);
}
