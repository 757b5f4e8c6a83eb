//! `flatsense experiment <scenario> [--paths N] [--seed S] [--runs M] [--methods random,as,as-fl,...]
//! [--threads K] [--out DIR] [--force]`: the letter's Monte-Carlo study (Fig. 1).

mod args;
pub mod identity;
mod merge;
mod outcome;
mod record;
pub mod results_csv;
mod run;
pub mod shard;
mod shard_check;
mod study;
mod tables;

pub use args::{Args, settings, threads};
pub use merge::merge;
pub use outcome::AllPathsFailed;
pub use run::run;
pub use study::Study;
