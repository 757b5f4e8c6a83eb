//! Experiments of the letter's Sec. IV (Fig. 1): the Monte-Carlo study and its statistics.

pub mod correlation;
pub mod monte_carlo;
mod rank_sum;
pub mod stats;
pub mod summary;

pub use correlation::{GramianCorrelation, Information, gramian_correlations, spearman};
pub use monte_carlo::{EstimatorMetrics, ExperimentSettings, MethodResult, PathMethod, PathResult, run_path, run_rng};
pub use summary::{Comparison, Metric, Reading, Summary, summarize, summary_key};
