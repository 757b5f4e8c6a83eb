//! The tables and the Fig. 1 panels of an experiment, from its summary: the letter's pairing,
//! every path with the same estimator, the estimators' consistency and tracking, which Gramian
//! predicts their information, and the pairwise comparisons.

use crate::figures::{Bar, Panel};
use flatsense::estimate::EstimatorKind;
use flatsense::experiment::correlation::CORRELATED_GRAMIANS;
use flatsense::experiment::stats::{display_p_value, nees_band};
use flatsense::experiment::{GramianCorrelation, Information, Metric, PathMethod, Reading, Summary, summary_key};

/// A table: header cells and rows of cells.
pub type Cells = (Vec<String>, Vec<Vec<String>>);

/// `mean ± std` of a summary entry, `n/a` when absent.
fn fmt_ms(summary: &Summary, m: PathMethod, key: &str) -> String {
    summary
        .methods
        .get(&m)
        .and_then(|t| t.get(key))
        .map_or("n/a".into(), |ms| format!("{:.4} ± {:.4}", ms.mean, ms.std))
}

/// The improvement and p-value cells of the comparison of `a` with `b` (empty when absent).
fn comparison(summary: &Summary, a: PathMethod, b: PathMethod, metric: Metric, reading: Reading) -> (String, String) {
    summary.comparisons.iter().find(|c| c.a == a && c.b == b && c.metric == metric && c.reading == reading).map_or(
        ("".into(), "".into()),
        |c| {
            (
                c.improvement_percent.map_or("n/a".into(), |x| format!("{x:+.1} %")),
                c.p_value.map_or("n/a".into(), display_p_value),
            )
        },
    )
}

/// The Fig. 1 table for one reading of the estimator metrics.
pub fn fig1_table(summary: &Summary, methods: &[PathMethod], reading: Reading) -> Cells {
    let header: Vec<String> = [
        "method",
        "estimator",
        "RMS(e_f)",
        "vs random",
        "p",
        "median RMS(e_f)",
        "λmin(P⁻¹(t_f))",
        "vs random",
        "p",
        "λmin(G_c) exact",
        "solve time (s)",
        "vs AS",
        "p",
    ]
    .map(String::from)
    .to_vec();
    let random = PathMethod::Random;
    let exact = PathMethod::Plan(flatsense::gramian::Method::As);
    let rows = methods
        .iter()
        .map(|&m| {
            let estimator = match reading {
                Reading::With(k) => k.name().to_string(),
                _ => m.letter_estimator().name().to_string(),
            };
            let (ri, rp) = if m == random {
                Default::default()
            } else {
                comparison(summary, m, random, Metric::RmsFinal, reading)
            };
            let (li, lp) = if m == random {
                Default::default()
            } else {
                comparison(summary, m, random, Metric::LambdaMinInfo, reading)
            };
            let (ti, tp) = if m == random || m == exact {
                Default::default()
            } else {
                comparison(summary, m, exact, Metric::SolveSeconds, Reading::Path)
            };
            vec![
                m.name().to_string(),
                estimator,
                fmt_ms(summary, m, &summary_key(Metric::RmsFinal, reading)),
                ri,
                rp,
                fmt_ms(summary, m, &summary_key(Metric::RmsFinalMedian, reading)),
                fmt_ms(summary, m, &summary_key(Metric::LambdaMinInfo, reading)),
                li,
                lp,
                fmt_ms(summary, m, Metric::LambdaMinGramian.name()),
                fmt_ms(summary, m, Metric::SolveSeconds.name()),
                ti,
                tp,
            ]
        })
        .collect();
    (header, rows)
}

/// The consistency of every estimator on every method's paths: the mean NEES at `t_f` over the
/// paths (each path's mean over its runs) against the 95 % band of the mean of `paths x runs`
/// NEES values of a consistent filter of dimension `n`, and the mean fraction of runs above the
/// 95 % quantile of `chi^2_n`.
pub fn consistency_table(
    summary: &Summary,
    methods: &[PathMethod],
    estimators: &[EstimatorKind],
    n: usize,
    runs: usize,
) -> Cells {
    let header: Vec<String> =
        ["method", "estimator", "NEES(t_f)", "95 % band", "inside", "runs above χ²(0.95)", "|p(t_f) - p_plan(t_f)|, m"]
            .map(String::from)
            .to_vec();
    let mut rows = Vec::new();
    for &m in methods {
        for &k in estimators {
            let reading = Reading::With(k);
            let entry = |metric| summary.methods.get(&m).and_then(|t| t.get(&summary_key(metric, reading)));
            let (Some(nees), above) = (entry(Metric::NeesFinal), entry(Metric::NeesAbove95)) else {
                let mut row = vec![m.name().into(), k.name().into(), "n/a".into()];
                row.resize(header.len(), String::new());
                rows.push(row);
                continue;
            };
            let tracking = entry(Metric::TrackingErrorFinal);
            let (lo, hi) = nees_band(n, nees.count * runs);
            let inside = if nees.mean >= lo && nees.mean <= hi { "yes" } else { "no" };
            rows.push(vec![
                m.name().into(),
                k.name().into(),
                format!("{:.3} ± {:.3}", nees.mean, nees.std),
                format!("[{lo:.3}, {hi:.3}]"),
                inside.into(),
                above.map_or("n/a".into(), |a| format!("{:.1} %", 100.0 * a.mean)),
                tracking.map_or("n/a".into(), |t| format!("{:.4} ± {:.4}", t.mean, t.std)),
            ]);
        }
    }
    (header, rows)
}

/// Which Gramian predicts the information the filters achieve: Spearman's rho (and the number of
/// paths) between the `lambda_min` of each planned Gramian and each filter's
/// `lambda_min(P^-1(t_f))`, per set of paths and pooled; for the flat filters also with their
/// information with the extension states known.
pub fn correlation_table(summary: &Summary, methods: &[PathMethod], estimators: &[EstimatorKind]) -> Cells {
    let mut columns: Vec<(EstimatorKind, Information)> = Vec::new();
    for &k in estimators {
        columns.push((k, Information::Filter));
        if k.flat_propagation().is_some() {
            columns.push((k, Information::KnownExtension));
        }
    }
    let mut header: Vec<String> = vec!["paths".into(), "Gramian".into()];
    header.extend(columns.iter().map(|(k, i)| match i {
        Information::Filter => format!("`{k}`"),
        Information::KnownExtension => format!("`{k}`, extension known"),
    }));
    let sets = methods.iter().map(|&m| Some(m)).chain([None]);
    let mut rows = Vec::new();
    for paths in sets {
        for gramian in CORRELATED_GRAMIANS {
            let mut row = vec![paths.map_or("all", |m| m.name()).to_string(), gramian.name().to_string()];
            for &(k, information) in &columns {
                let found = summary.correlations.iter().find(|c| {
                    c.paths == paths && c.gramian == gramian && c.estimator == k && c.information == information
                });
                row.push(match found {
                    Some(GramianCorrelation { rho: Some(rho), count, .. }) => format!("{rho:+.3} ({count})"),
                    Some(c) => format!("n/a ({})", c.count),
                    None => "n/a".into(),
                });
            }
            rows.push(row);
        }
    }
    (header, rows)
}

/// The pairwise comparisons of `reading` and of the path metrics (solve time, Gramian).
pub fn pairwise_table(summary: &Summary, reading: Reading) -> Cells {
    let header: Vec<String> =
        ["a", "b", "metric", "estimator", "improvement of a over b", "p (rank-sum)"].map(String::from).to_vec();
    let rows = summary
        .comparisons
        .iter()
        .filter(|c| c.reading == reading || c.reading == Reading::Path)
        .map(|c| {
            vec![
                c.a.name().to_string(),
                c.b.name().to_string(),
                c.metric.name().to_string(),
                c.reading.name().to_string(),
                c.improvement_percent.map_or("n/a".into(), |x| format!("{x:+.2} %")),
                c.p_value.map_or("n/a".into(), display_p_value),
            ]
        })
        .collect();
    (header, rows)
}

/// The three panels of Fig. 1: RMS of the final error and information (letter pairing, against
/// random), solve time (against AS).
pub fn panels(summary: &Summary, methods: &[PathMethod]) -> Vec<Panel> {
    let random = PathMethod::Random;
    let exact = PathMethod::Plan(flatsense::gramian::Method::As);
    let bars = |metric: Metric, reading: Reading, against: PathMethod| -> Vec<Bar> {
        methods
            .iter()
            .filter(|&&m| metric != Metric::SolveSeconds || m != random)
            .map(|&m| {
                let ms = summary.methods.get(&m).and_then(|t| t.get(&summary_key(metric, reading)));
                let annotation = if m == against || (against == exact && m == random) {
                    None
                } else {
                    summary
                        .comparisons
                        .iter()
                        .find(|c| c.a == m && c.b == against && c.metric == metric && c.reading == reading)
                        .and_then(|c| c.improvement_percent)
                        .map(|x| format!("{x:+.1} %"))
                };
                Bar {
                    label: m.name().to_string(),
                    mean: ms.map_or(f64::NAN, |v| v.mean),
                    std: ms.map_or(f64::NAN, |v| v.std),
                    annotation,
                }
            })
            .collect()
    };
    vec![
        Panel {
            title: "RMS(e_f), letter pairing".into(),
            y_label: "RMS of the final error".into(),
            bars: bars(Metric::RmsFinal, Reading::Letter, random),
        },
        Panel {
            title: "λmin(P⁻¹(t_f)), letter pairing".into(),
            y_label: "smallest eigenvalue of the information".into(),
            bars: bars(Metric::LambdaMinInfo, Reading::Letter, random),
        },
        Panel {
            title: "optimisation time".into(),
            y_label: "solve time (s)".into(),
            bars: bars(Metric::SolveSeconds, Reading::Path, exact),
        },
    ]
}

/// Each online variant against its offline plan, with every estimator: final error, information
/// and tracking error (offline → online, improvement, rank-sum p), and the replans' latency.
pub fn online_table(summary: &Summary, methods: &[PathMethod], estimators: &[EstimatorKind]) -> Cells {
    let header: Vec<String> = [
        "online",
        "estimator",
        "RMS(e_f) offline → online",
        "gain",
        "p",
        "λmin(P⁻¹(t_f)) offline → online",
        "gain",
        "p",
        "|p(t_f) - p_plan(t_f)|, m",
        "replans applied",
        "replan ms median / p99 / max",
        "evaluations median",
    ]
    .map(String::from)
    .to_vec();
    let mean = |m: PathMethod, key: &str| {
        summary.methods.get(&m).and_then(|t| t.get(key)).map_or("n/a".into(), |ms| format!("{:.4}", ms.mean))
    };
    let ms = |v: Option<f64>| v.map_or("n/a".into(), |v| format!("{v:.1}"));
    let mut rows = Vec::new();
    for &m in methods.iter().filter(|m| matches!(m, PathMethod::Online(_))) {
        let offline = m.offline();
        for &k in estimators {
            let reading = Reading::With(k);
            let pair = |metric: Metric| {
                let key = summary_key(metric, reading);
                let (gain, p) = comparison(summary, m, offline, metric, reading);
                (format!("{} → {}", mean(offline, &key), mean(m, &key)), gain, p)
            };
            let (rms, rms_gain, rms_p) = pair(Metric::RmsFinal);
            let (info, info_gain, info_p) = pair(Metric::LambdaMinInfo);
            let tracking = summary_key(Metric::TrackingErrorFinal, reading);
            let latency = summary.replans.get(&(m, k));
            rows.push(vec![
                m.name().into(),
                k.name().into(),
                rms,
                rms_gain,
                rms_p,
                info,
                info_gain,
                info_p,
                format!("{} → {}", mean(offline, &tracking), mean(m, &tracking)),
                latency.map_or("n/a".into(), |l| format!("{} / {}", l.applied, l.replans)),
                latency.map_or("n/a".into(), |l| {
                    format!("{} / {} / {}", ms(l.wall_ms_median), ms(l.wall_ms_p99), ms(l.wall_ms_max))
                }),
                latency.map_or("n/a".into(), |l| ms(l.evaluations_median)),
            ]);
        }
    }
    (header, rows)
}
