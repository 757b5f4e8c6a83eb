//! The metrics of one estimator on one path, tallied over its runs.

use crate::estimate::{EstimatorKind, Filter, FilterRun, final_metrics};
use crate::experiment::stats::{chi_square_quantile, median};
use crate::model::FlatSystem;
use crate::online::Replan;
use nalgebra::SVector;
use serde::{Deserialize, Serialize};

/// Metrics of one estimator on one path.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EstimatorMetrics {
    /// `RMS(e_f)` of the first run (the first that succeeded)
    pub rms_final: f64,
    /// median of `RMS(e_f)` over the runs
    pub rms_final_median: f64,
    /// RMS of the final position error of the first run, m
    pub rms_position_final: f64,
    /// `lambda_min(P^-1(t_f))` of the first run
    pub lambda_min_info: f64,
    /// mean over the runs of the NEES at `t_f`, `e_f^T P^-1(t_f) e_f` (`n` for a consistent
    /// filter)
    pub nees_final: f64,
    /// fraction of the runs whose NEES at `t_f` exceeds the 95 % quantile of `chi^2_n`
    pub nees_above_95: f64,
    /// mean over the runs of the final tracking error `|p(t_f) - p_plan(t_f)|` (online: against
    /// the plan applied last), m
    pub tracking_error_final: f64,
    /// flat filters: `lambda_min` of the `q` block of the information `J_eta^-T P_eta^-1 J_eta^-1`
    /// of the first run (the information with the extension states known, what the AS-FL
    /// Gramian measures); `None` for the filters on `q`
    pub lambda_min_info_known_extension: Option<f64>,
    /// runs whose filter failed (left out of the medians)
    pub failed_runs: usize,
    /// online variants: the replans of every run
    pub online: Option<ReplanTally>,
}

/// The replans of an online variant's runs on one path.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ReplanTally {
    /// replans attempted
    pub replans: usize,
    /// replans applied (feasible and better than the plan they replaced)
    pub applied: usize,
    /// wall time of every replan, ms, in run order
    pub wall_ms: Vec<f64>,
    /// objective evaluations of every replan's solve, in run order
    pub evaluations: Vec<usize>,
}

impl ReplanTally {
    /// Adds one run's replans.
    pub fn add(&mut self, replans: &[Replan]) {
        self.replans += replans.len();
        self.applied += replans.iter().filter(|r| r.decision == crate::online::ReplanDecision::Applied).count();
        self.wall_ms.extend(replans.iter().map(|r| r.wall_ms));
        self.evaluations.extend(replans.iter().map(|r| r.evaluations));
    }
}

/// One finished run: the truth at `t_f`, the filter, and the tracking error at `t_f`.
pub(crate) struct FinishedRun<'a, const N: usize, const K: usize, const NE: usize> {
    pub truth_final: SVector<f64, N>,
    pub filter: &'a Filter<N, K, NE>,
    pub tracking_error: f64,
}

/// The runs of one estimator on one path, as they finish.
pub(crate) struct RunTally<const N: usize> {
    kind: EstimatorKind,
    /// `(RMS(e_f), NEES(t_f), tracking error)` of each run that succeeded
    runs: Vec<(f64, f64, f64)>,
    first: Option<(FilterRun<N>, Option<f64>)>,
    failed: usize,
}

impl<const N: usize> RunTally<N> {
    pub(crate) fn new(kind: EstimatorKind, runs: usize) -> Self {
        RunTally { kind, runs: Vec::with_capacity(runs), first: None, failed: 0 }
    }

    /// Records one run; the first error is kept in `message`.
    pub(crate) fn record<M, const K: usize, const NE: usize>(
        &mut self,
        model: &M,
        run: Result<FinishedRun<'_, N, K, NE>, String>,
        message: &mut Option<String>,
    ) where
        M: FlatSystem<N, K, NE>,
    {
        let outcome = run.and_then(|r| {
            let metrics = final_metrics(model, &r.truth_final, r.filter).map_err(|e| e.to_string())?;
            Ok((metrics, r.tracking_error, known_extension_information(r.filter)))
        });
        match outcome {
            Ok((m, tracking, known)) if m.rms_final.is_finite() && tracking.is_finite() => {
                self.runs.push((m.rms_final, m.nees_final, tracking));
                if self.first.is_none() {
                    self.first = Some((m, known));
                }
            }
            Ok(_) => self.failed += 1,
            Err(e) => {
                self.failed += 1;
                message.get_or_insert(format!("{}: {e}", self.kind));
            }
        }
    }

    /// The metrics over the runs recorded (`None` when none succeeded).
    pub(crate) fn finish(self, online: Option<ReplanTally>) -> Option<EstimatorMetrics> {
        let (first, lambda_min_info_known_extension) = self.first?;
        let quantile = chi_square_quantile(N as f64, 0.95);
        let count = self.runs.len() as f64;
        let rms: Vec<f64> = self.runs.iter().map(|r| r.0).collect();
        Some(EstimatorMetrics {
            rms_final: first.rms_final,
            rms_final_median: median(&rms)?,
            rms_position_final: first.rms_position_final,
            lambda_min_info: first.lambda_min_info,
            nees_final: self.runs.iter().map(|r| r.1).sum::<f64>() / count,
            nees_above_95: self.runs.iter().filter(|r| r.1 > quantile).count() as f64 / count,
            tracking_error_final: self.runs.iter().map(|r| r.2).sum::<f64>() / count,
            lambda_min_info_known_extension,
            failed_runs: self.failed,
            online,
        })
    }
}

/// For a flat filter, `lambda_min` of the `q` block of `(J_eta P_eta J_eta^T)^-1`.
fn known_extension_information<const N: usize, const K: usize, const NE: usize>(
    filter: &Filter<N, K, NE>,
) -> Option<f64> {
    let information = crate::linalg::spd_inverse(&filter.as_flat()?.extended_covariance())?;
    let block = nalgebra::DMatrix::from_fn(N, N, |i, j| information[(i, j)]);
    Some(nalgebra::SymmetricEigen::new(block).eigenvalues.min()).filter(|v| v.is_finite())
}
