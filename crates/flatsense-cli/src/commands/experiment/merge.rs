//! `flatsense merge OUT DIR...`: the shards of one experiment combined into the folder that one
//! run would have written (the same `results.json`, timings aside).

use super::outcome::all_paths_failed;
use super::run::print_summary;
use super::study::Study;
use anyhow::Result;
use std::path::{Path, PathBuf};

/// Runs the subcommand: every shard is read and checked ([`Study::merge`]) before anything is
/// written; a run in which every path failed ends as the unsharded run does (exit code 3, after
/// the folder is written).
pub fn merge(out: &Path, dirs: &[PathBuf], force: bool) -> Result<()> {
    let study = Study::merge(dirs)?;
    let dir = study.write_folder("OUT", out, false, force)?;
    print_summary(&study.view(), &dir);
    match all_paths_failed(&study.results) {
        Some(failed) => Err(failed.into()),
        None => Ok(()),
    }
}
