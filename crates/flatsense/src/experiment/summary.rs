//! Statistics of an experiment (letter Fig. 1): mean and standard deviation per method and metric,
//! improvements in percent and Wilcoxon rank-sum p-values per pair of methods.

use super::correlation::{GramianCorrelation, gramian_correlations};
use super::metrics::ReplanTally;
use super::monte_carlo::{MethodResult, PathResult};
use super::path_method::PathMethod;
use super::stats::{MeanStd, improvement_percent, mean_std, median, percentile, rank_sum_p_value};
use crate::estimate::EstimatorKind;
use crate::gramian::Method;
use std::collections::BTreeMap;

/// Which estimator a metric is read from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Reading {
    /// every method with this estimator (comparing paths, not filters)
    With(EstimatorKind),
    /// the letter's pairing: random and AS with `ekf`, AS-FL (and variants) with `flat_ekf`
    Letter,
    /// the metric does not depend on an estimator
    Path,
}

impl Reading {
    /// `ekf`, `flat_ekf`, `letter` or `none`.
    pub fn name(self) -> &'static str {
        match self {
            Reading::With(k) => k.name(),
            Reading::Letter => "letter",
            Reading::Path => "none",
        }
    }
}

/// A metric of the experiment.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Metric {
    /// `RMS(e_f)`, first run
    RmsFinal,
    /// median `RMS(e_f)` over the runs
    RmsFinalMedian,
    /// RMS of the final position error, first run, m
    RmsPositionFinal,
    /// `lambda_min(P^-1(t_f))` of the estimator
    LambdaMinInfo,
    /// mean NEES at `t_f` over the runs (consistency: `n` expected)
    NeesFinal,
    /// fraction of runs whose NEES at `t_f` exceeds the 95 % quantile of `chi^2_n` (0.05
    /// expected)
    NeesAbove95,
    /// mean over the runs of the final tracking error `|p(t_f) - p_plan(t_f)|`, m
    TrackingErrorFinal,
    /// flat filters: `lambda_min` of the `q` block of the information with the extension
    /// states known
    LambdaMinInfoKnownExtension,
    /// `lambda_min` of the exact Gramian of the path
    LambdaMinGramian,
    /// `lambda_min` of the path's `as-fl` Gramian
    LambdaMinGramianAsFl,
    /// optimisation wall time, s
    SolveSeconds,
    /// objective evaluations (JSON key `iterations`, kept from when the count was misnamed;
    /// the JSON outputs carry it as `evaluations` too)
    Evaluations,
}

impl Metric {
    /// Every metric, in report order.
    pub const ALL: [Metric; 12] = [
        Metric::RmsFinal,
        Metric::RmsFinalMedian,
        Metric::RmsPositionFinal,
        Metric::LambdaMinInfo,
        Metric::NeesFinal,
        Metric::NeesAbove95,
        Metric::TrackingErrorFinal,
        Metric::LambdaMinInfoKnownExtension,
        Metric::LambdaMinGramian,
        Metric::LambdaMinGramianAsFl,
        Metric::SolveSeconds,
        Metric::Evaluations,
    ];

    /// The JSON key.
    pub fn name(self) -> &'static str {
        match self {
            Metric::RmsFinal => "rms_final",
            Metric::RmsFinalMedian => "rms_final_median",
            Metric::RmsPositionFinal => "rms_position_final",
            Metric::LambdaMinInfo => "lambda_min_info",
            Metric::NeesFinal => "nees_final",
            Metric::NeesAbove95 => "nees_above_95",
            Metric::TrackingErrorFinal => "tracking_error_final",
            Metric::LambdaMinInfoKnownExtension => "lambda_min_info_known_extension",
            Metric::LambdaMinGramian => "lambda_min_gramian",
            Metric::LambdaMinGramianAsFl => "lambda_min_gramian_as_fl",
            Metric::SolveSeconds => "solve_seconds",
            Metric::Evaluations => "iterations",
        }
    }

    /// Whether a larger value is better (information) or worse (errors, time).
    pub fn higher_is_better(self) -> bool {
        matches!(
            self,
            Metric::LambdaMinInfo
                | Metric::LambdaMinInfoKnownExtension
                | Metric::LambdaMinGramian
                | Metric::LambdaMinGramianAsFl
        )
    }

    /// Whether the metric is read from an estimator.
    pub fn needs_estimator(self) -> bool {
        !matches!(
            self,
            Metric::LambdaMinGramian | Metric::LambdaMinGramianAsFl | Metric::SolveSeconds | Metric::Evaluations
        )
    }

    /// Whether methods are compared on it (improvement and p-value): not on the consistency
    /// metrics, where neither higher nor lower is better, nor on the descriptive ones added
    /// beside the letter's (tracking error, the other informations and Gramian).
    pub fn compared(self) -> bool {
        !matches!(
            self,
            Metric::NeesFinal
                | Metric::NeesAbove95
                | Metric::TrackingErrorFinal
                | Metric::LambdaMinInfoKnownExtension
                | Metric::LambdaMinGramianAsFl
        )
    }

    /// The metric's value for one method on one path (`None` when missing or not finite).
    pub fn value(self, method: PathMethod, r: &MethodResult, reading: Reading) -> Option<f64> {
        let kind = match reading {
            Reading::With(k) => k,
            Reading::Letter | Reading::Path => method.letter_estimator(),
        };
        let e = || r.estimators.get(&kind).and_then(|m| m.as_ref());
        let v = match self {
            Metric::RmsFinal => e()?.rms_final,
            Metric::RmsFinalMedian => e()?.rms_final_median,
            Metric::RmsPositionFinal => e()?.rms_position_final,
            Metric::LambdaMinInfo => e()?.lambda_min_info,
            Metric::NeesFinal => e()?.nees_final,
            Metric::NeesAbove95 => e()?.nees_above_95,
            Metric::TrackingErrorFinal => e()?.tracking_error_final,
            Metric::LambdaMinInfoKnownExtension => e()?.lambda_min_info_known_extension?,
            Metric::LambdaMinGramian => r.lambda_min_gramian,
            Metric::LambdaMinGramianAsFl => r.lambda_min_gramian_as_fl,
            Metric::SolveSeconds => r.solve_seconds,
            Metric::Evaluations => r.evaluations as f64,
        };
        v.is_finite().then_some(v)
    }
}

/// One pairwise comparison.
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    /// the method compared
    pub a: PathMethod,
    /// the baseline
    pub b: PathMethod,
    /// the metric
    pub metric: Metric,
    /// where the metric is read
    pub reading: Reading,
    /// improvement of `a` over `b` in percent of `b`'s mean (positive = better)
    pub improvement_percent: Option<f64>,
    /// two-sided Wilcoxon rank-sum p-value
    pub p_value: Option<f64>,
}

/// The statistics of an experiment.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Summary {
    /// `method -> key -> mean/std`; keys are metric names read with `ekf` (or path metrics), and
    /// `flat_ekf.<metric>`, `letter.<metric>` for the other readings
    pub methods: BTreeMap<PathMethod, BTreeMap<String, MeanStd>>,
    /// pairwise comparisons
    pub comparisons: Vec<Comparison>,
    /// paths left out of a method's statistics (drawing or solving or estimation failed)
    pub excluded: BTreeMap<PathMethod, usize>,
    /// path indices without a random feasible path
    pub failed_paths: Vec<usize>,
    /// per method, the paths that violate a constraint between the solver's samples
    /// ([`crate::problem::Problem::check_between_samples`])
    pub infeasible_between_samples: BTreeMap<PathMethod, usize>,
    /// which Gramian predicts the information the filters achieve
    pub correlations: Vec<GramianCorrelation>,
    /// per online variant and estimator, the replans over every path and run
    pub replans: BTreeMap<(PathMethod, EstimatorKind), ReplanLatency>,
}

/// The replans of one online variant with one estimator over the whole experiment.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplanLatency {
    /// replans attempted
    pub replans: usize,
    /// replans applied
    pub applied: usize,
    /// median wall time of a replan, ms
    pub wall_ms_median: Option<f64>,
    /// 99th percentile of the wall time of a replan, ms
    pub wall_ms_p99: Option<f64>,
    /// longest replan, ms
    pub wall_ms_max: Option<f64>,
    /// median objective evaluations of a replan's solve
    pub evaluations_median: Option<f64>,
}

impl ReplanLatency {
    /// The latency of every replan of `method` with `estimator` over `results`.
    pub fn of(results: &[PathResult], method: PathMethod, estimator: EstimatorKind) -> Option<Self> {
        let tallies: Vec<&ReplanTally> = results
            .iter()
            .filter_map(|p| p.methods.get(&method)?.estimators.get(&estimator)?.as_ref()?.online.as_ref())
            .collect();
        if tallies.is_empty() {
            return None;
        }
        let wall: Vec<f64> = tallies.iter().flat_map(|t| t.wall_ms.iter().copied()).collect();
        let evaluations: Vec<f64> = tallies.iter().flat_map(|t| t.evaluations.iter().map(|&e| e as f64)).collect();
        Some(ReplanLatency {
            replans: tallies.iter().map(|t| t.replans).sum(),
            applied: tallies.iter().map(|t| t.applied).sum(),
            wall_ms_median: percentile(&wall, 0.5),
            wall_ms_p99: percentile(&wall, 0.99),
            wall_ms_max: percentile(&wall, 1.0),
            evaluations_median: median(&evaluations),
        })
    }
}

/// The key of a metric in [`Summary::methods`]: `rms_final` (read with `ekf`, or a path metric),
/// `flat_ekf.rms_final`, `letter.rms_final`; the consistency metrics always name their estimator
/// (`ekf.nees_final`).
pub fn summary_key(metric: Metric, reading: Reading) -> String {
    match reading {
        Reading::Path => metric.name().to_string(),
        Reading::With(EstimatorKind::Ekf) if metric.compared() => metric.name().to_string(),
        r => format!("{}.{}", r.name(), metric.name()),
    }
}

/// The readings of a metric in an experiment that ran `estimators`: each of them, and the
/// letter's pairing.
pub fn readings(metric: Metric, estimators: &[EstimatorKind]) -> Vec<Reading> {
    if metric.needs_estimator() {
        estimators.iter().map(|&k| Reading::With(k)).chain([Reading::Letter]).collect()
    } else {
        vec![Reading::Path]
    }
}

/// The pairs compared: (AS, random), (AS-FL, random), (AS-FL, AS), every other requested plan
/// against random and AS, and each online variant against its offline plan.
pub fn pairs(methods: &[PathMethod]) -> Vec<(PathMethod, PathMethod)> {
    let random = PathMethod::Random;
    let exact = PathMethod::Plan(Method::As);
    let mut out = Vec::new();
    for &m in methods {
        match m {
            PathMethod::Random => {}
            PathMethod::Online(_) => {
                if methods.contains(&m.offline()) {
                    out.push((m, m.offline()));
                }
            }
            PathMethod::Plan(_) => {
                if methods.contains(&random) {
                    out.push((m, random));
                }
                if m != exact && methods.contains(&exact) {
                    out.push((m, exact));
                }
            }
        }
    }
    out
}

/// Values of `metric` for `method` over the paths (missing ones skipped).
pub fn values(results: &[PathResult], method: PathMethod, metric: Metric, reading: Reading) -> Vec<f64> {
    results.iter().filter_map(|p| p.methods.get(&method)).filter_map(|r| metric.value(method, r, reading)).collect()
}

/// Computes the summary of an experiment's paths, which ran `estimators`.
pub fn summarize(results: &[PathResult], methods: &[PathMethod], estimators: &[EstimatorKind]) -> Summary {
    let mut summary = Summary {
        failed_paths: results.iter().filter(|p| p.error.is_some()).map(|p| p.index).collect(),
        ..Default::default()
    };
    for &m in methods {
        let mut table = BTreeMap::new();
        for metric in Metric::ALL {
            for reading in readings(metric, estimators) {
                if let Some(ms) = mean_std(&values(results, m, metric, reading)) {
                    table.insert(summary_key(metric, reading), ms);
                }
            }
        }
        summary.methods.insert(m, table);
        let complete = values(results, m, Metric::RmsFinal, Reading::Letter).len();
        summary.excluded.insert(m, results.len() - complete);
        let flagged = results
            .iter()
            .filter_map(|p| p.methods.get(&m))
            .filter(|r| !r.between_samples.as_ref().is_ok_and(|b| b.feasible()))
            .count();
        summary.infeasible_between_samples.insert(m, flagged);
    }
    for (a, b) in pairs(methods) {
        for metric in Metric::ALL {
            let timing = matches!(metric, Metric::SolveSeconds | Metric::Evaluations);
            if timing && b == PathMethod::Random || !metric.compared() {
                continue;
            }
            for reading in readings(metric, estimators) {
                let va = values(results, a, metric, reading);
                let vb = values(results, b, metric, reading);
                let (ma, mb) = (mean_std(&va), mean_std(&vb));
                let improvement = match (ma, mb) {
                    (Some(x), Some(y)) => improvement_percent(y.mean, x.mean, metric.higher_is_better()),
                    _ => None,
                };
                summary.comparisons.push(Comparison {
                    a,
                    b,
                    metric,
                    reading,
                    improvement_percent: improvement,
                    p_value: rank_sum_p_value(&va, &vb),
                });
            }
        }
    }
    // an online run follows many plans: no one path's Gramian to correlate
    let offline: Vec<PathMethod> = methods.iter().copied().filter(|m| !matches!(m, PathMethod::Online(_))).collect();
    summary.correlations = gramian_correlations(results, &offline, estimators);
    for &m in methods.iter().filter(|m| matches!(m, PathMethod::Online(_))) {
        for &k in estimators {
            if let Some(latency) = ReplanLatency::of(results, m, k) {
                summary.replans.insert((m, k), latency);
            }
        }
    }
    summary
}
