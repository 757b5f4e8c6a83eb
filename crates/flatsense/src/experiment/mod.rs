//! Experiments of the letter's Sec. IV (Fig. 1): summary statistics of the Monte Carlo runs.

pub mod stats;
