//! The command line of flatsense as a library: each subcommand's implementation (`commands`),
//! its figures, tables and output files. The `flatsense` binary parses the arguments and calls
//! these; the Python package computes experiments and writes their folders through them, so that
//! both give the same results.

pub mod commands;
pub mod figures;
pub mod output;
pub mod plan_file;
pub mod report;
#[cfg(test)]
mod testing;
