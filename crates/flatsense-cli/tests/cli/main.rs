//! The `flatsense` binary end to end, one module per behaviour, built as one test binary (one
//! link instead of one per file).

mod common;

mod bounded_inputs;
mod check_grid;
mod commands;
mod experiment_folder;
mod merge_checks;
mod online;
mod outputs;
mod shards;
