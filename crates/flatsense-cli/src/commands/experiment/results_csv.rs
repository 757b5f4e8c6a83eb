//! `results.csv`: one row per path and method with the per-path metrics of `results.json`, a
//! header line, no index column; empty cells where `results.json` has `null`. Numbers are
//! written in Rust's shortest round-trip form, so that a reader gets the same `f64` back.

use super::record::Run;
use flatsense::estimate::EstimatorKind;
use flatsense::experiment::stats::{median, percentile};
use flatsense::experiment::{EstimatorMetrics, MethodResult, PathMethod, PathResult};

/// One cell: a number, a count, a flag or a text.
#[derive(Debug, Clone, PartialEq)]
pub enum Cell {
    /// a float (`None`: missing or not finite)
    Number(Option<f64>),
    /// a count
    Count(usize),
    /// a yes/no
    Flag(bool),
    /// a text (`None`: missing)
    Text(Option<String>),
}

impl Cell {
    fn number(v: f64) -> Cell {
        Cell::Number(v.is_finite().then_some(v))
    }

    /// The CSV text of the cell (quoted when it holds a comma, a quote or a line break).
    fn csv(&self) -> String {
        match self {
            Cell::Number(Some(v)) => format!("{v}"),
            Cell::Number(None) | Cell::Text(None) => String::new(),
            Cell::Count(n) => n.to_string(),
            Cell::Flag(b) => b.to_string(),
            Cell::Text(Some(t)) if t.contains([',', '"', '\n', '\r']) => format!("\"{}\"", t.replace('"', "\"\"")),
            Cell::Text(Some(t)) => t.clone(),
        }
    }
}

/// The estimator columns, `<estimator>.<metric>`, and the online ones when `online`.
fn estimator_cells(m: Option<&EstimatorMetrics>, online: bool) -> Vec<(&'static str, Cell)> {
    let n = |f: fn(&EstimatorMetrics) -> f64| Cell::Number(m.map(f).filter(|v| v.is_finite()));
    let mut cells = vec![
        ("rms_final", n(|m| m.rms_final)),
        ("rms_final_median", n(|m| m.rms_final_median)),
        ("rms_position_final", n(|m| m.rms_position_final)),
        ("lambda_min_info", n(|m| m.lambda_min_info)),
        ("nees_final", n(|m| m.nees_final)),
        ("nees_above_95", n(|m| m.nees_above_95)),
        ("tracking_error_final", n(|m| m.tracking_error_final)),
        ("lambda_min_info_known_extension", n(|m| m.lambda_min_info_known_extension.unwrap_or(f64::NAN))),
        ("failed_runs", m.map_or(Cell::Text(None), |m| Cell::Count(m.failed_runs))),
    ];
    if online {
        let tally = m.and_then(|m| m.online.as_ref());
        let evaluations = |t: &flatsense::experiment::ReplanTally| {
            median(&t.evaluations.iter().map(|&e| e as f64).collect::<Vec<_>>())
        };
        cells.extend([
            ("replans", tally.map_or(Cell::Text(None), |t| Cell::Count(t.replans))),
            ("replans_applied", tally.map_or(Cell::Text(None), |t| Cell::Count(t.applied))),
            ("replan_ms_median", Cell::Number(tally.and_then(|t| percentile(&t.wall_ms, 0.5)))),
            ("replan_ms_max", Cell::Number(tally.and_then(|t| percentile(&t.wall_ms, 1.0)))),
            ("replan_evaluations_median", Cell::Number(tally.and_then(evaluations))),
        ]);
    }
    cells
}

/// The row of one method on one path (`method` absent: a path without a random feasible path).
pub fn row(
    path: &PathResult,
    method: Option<(PathMethod, &MethodResult)>,
    estimators: &[EstimatorKind],
    online: bool,
) -> Vec<(String, Cell)> {
    let r = method.map(|(_, r)| r);
    let between = r.and_then(|r| r.between_samples.as_ref().ok());
    let mut cells: Vec<(String, Cell)> = vec![
        ("path".into(), Cell::Count(path.index)),
        ("method".into(), Cell::Text(method.map(|(m, _)| m.name().to_string()))),
        ("status".into(), Cell::Text(r.map(|r| r.status.name().to_string()))),
        ("evaluations".into(), r.map_or(Cell::Text(None), |r| Cell::Count(r.evaluations))),
        ("solve_seconds".into(), Cell::Number(r.map(|r| r.solve_seconds))),
        ("objective".into(), r.map_or(Cell::Number(None), |r| Cell::number(r.objective))),
        ("lambda_min_gramian".into(), r.map_or(Cell::Number(None), |r| Cell::number(r.lambda_min_gramian))),
        ("lambda_min_gramian_as_fl".into(), r.map_or(Cell::Number(None), |r| Cell::number(r.lambda_min_gramian_as_fl))),
        ("max_violation_fine".into(), between.map_or(Cell::Number(None), |b| Cell::number(b.max_violation))),
        ("feasible_between_samples".into(), Cell::Flag(between.is_some_and(|b| b.feasible()))),
    ];
    for &kind in estimators {
        let m = r.and_then(|r| r.estimators.get(&kind)).and_then(|m| m.as_ref());
        for (name, cell) in estimator_cells(m, online) {
            cells.push((format!("{kind}.{name}"), cell));
        }
    }
    let message = path.error.clone().or_else(|| r.and_then(|r| r.message.clone()));
    cells.push(("message".into(), Cell::Text(message)));
    cells
}

/// Every row of a run, in path then method order.
pub fn rows(run: &Run<'_>) -> Vec<Vec<(String, Cell)>> {
    let estimators = &run.settings.estimators;
    let online = run.settings.methods.iter().any(|m| matches!(m, PathMethod::Online(_)));
    let mut rows = Vec::new();
    for p in run.results {
        if p.methods.is_empty() {
            rows.push(row(p, None, estimators, online));
        }
        for &m in &run.settings.methods {
            if let Some(r) = p.methods.get(&m) {
                rows.push(row(p, Some((m, r)), estimators, online));
            }
        }
    }
    rows
}

/// The text of `results.csv`.
pub fn results_csv(run: &Run<'_>) -> String {
    let rows = rows(run);
    let header = rows.first().map(|r| r.iter().map(|(k, _)| k.clone()).collect::<Vec<_>>()).unwrap_or_default();
    let mut text = header.join(",");
    text.push('\n');
    for r in &rows {
        text.push_str(&r.iter().map(|(_, c)| c.csv()).collect::<Vec<_>>().join(","));
        text.push('\n');
    }
    text
}
