//! Experiments of the letter's Sec. IV (Fig. 1): the Monte-Carlo study and its statistics.

pub mod correlation;
mod metrics;
pub mod monte_carlo;
pub(crate) mod nan_as_null;
mod online_variant;
mod path_method;
mod rank_sum;
pub mod stats;
pub mod summary;

pub use correlation::{GramianCorrelation, Information, gramian_correlations, spearman};
pub use metrics::{EstimatorMetrics, ReplanTally};
pub use monte_carlo::{ExperimentSettings, MethodResult, PathResult, run_path, run_rng};
pub use online_variant::OnlineVariants;
pub use path_method::PathMethod;
pub use summary::{Comparison, Metric, Reading, ReplanLatency, Summary, summarize, summary_key};
