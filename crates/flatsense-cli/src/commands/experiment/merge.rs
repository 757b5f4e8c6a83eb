//! `flatsense merge OUT DIR...`: the shards of one experiment combined into the folder that one
//! run would have written (the same `results.json`, timings aside).

use super::identity::check_folder;
use super::run::print_summary;
use super::study::Study;
use crate::output::OutputFolder;
use anyhow::Result;
use std::path::{Path, PathBuf};

/// Runs the subcommand: every shard is read and checked ([`Study::merge`]) before anything is
/// written.
pub fn merge(out: &Path, dirs: &[PathBuf], force: bool) -> Result<()> {
    let study = Study::merge(dirs)?;
    let folder = OutputFolder::claim("OUT", out, false)?;
    check_folder("OUT", out, &study.identity, force)?;
    folder.replace_with(|temp| study.write(temp))?;
    print_summary(&study.view(), folder.path());
    Ok(())
}
