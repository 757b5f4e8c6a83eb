//! `flatsense merge OUT DIR...`: the shards of one experiment combined into the folder that one
//! run would have written (the same `results.json`, timings aside).

use super::identity::{check_folder, sha256_hex};
use super::record::Run;
use super::run::{print_summary, write_files};
use super::shard::{Shard, ShardFile};
use crate::output::OutputFolder;
use anyhow::{Context, Result, bail};
use flatsense::AnyProblem;
use flatsense::experiment::{PathResult, summarize};
use flatsense::scenario::Scenario;
use std::path::{Path, PathBuf};

/// Runs the subcommand: every shard is read and checked against the first (the same run, the
/// same count, each share once, every path present) before anything is written.
pub fn merge(out: &Path, dirs: &[PathBuf], force: bool) -> Result<()> {
    if dirs.is_empty() {
        bail!("DIR: no shard folder given");
    }
    let shards: Vec<ShardFile> = dirs.iter().map(|d| ShardFile::read(d)).collect::<Result<_>>()?;
    let first = &shards[0];
    let mut seen: Vec<Option<&Path>> = vec![None; first.shard.count];
    for (dir, s) in dirs.iter().zip(&shards) {
        if s.run != first.run || s.scenario_toml != first.scenario_toml || s.settings != first.settings {
            bail!(
                "{}: a shard of a different run than {} ({})",
                dir.display(),
                dirs[0].display(),
                super::identity::differences(&first.run, &s.run)
            );
        }
        let Shard { index, count } = s.shard;
        if count != first.shard.count {
            bail!(
                "{}: shard {index}/{count}, but {} is one of {}",
                dir.display(),
                dirs[0].display(),
                first.shard.count
            );
        }
        if let Some(other) = seen[index - 1] {
            bail!("shard {index}/{count} is given twice: {} and {}", other.display(), dir.display());
        }
        seen[index - 1] = Some(dir);
    }
    if let Some(missing) = seen.iter().position(Option::is_none) {
        bail!("shard {}/{} is missing", missing + 1, first.shard.count);
    }
    let hash = sha256_hex(&first.scenario_toml);
    if first.run.get("scenario_hash").and_then(|h| h.as_str()) != Some(hash.as_str()) {
        bail!("{}: its scenario does not match its run's scenario_hash", dirs[0].display());
    }
    let scenario = Scenario::from_toml_str(&first.scenario_toml).context("the shards' scenario")?;
    let problem = AnyProblem::from_scenario(&scenario).context("the shards' scenario")?;
    let mut results: Vec<PathResult> = shards.iter().flat_map(|s| s.paths.iter().cloned()).collect();
    results.sort_by_key(|p| p.index);
    let settings = &first.settings;
    if results.len() != settings.paths || results.iter().enumerate().any(|(i, p)| p.index != i) {
        bail!("the shards hold {} paths, not the run's {} paths 0..{}", results.len(), settings.paths, settings.paths);
    }
    let folder = OutputFolder::claim("OUT", out, false)?;
    check_folder("OUT", out, &first.run, force)?;
    let summary = summarize(&results, &settings.methods, &settings.estimators);
    let run = Run {
        scenario: &scenario,
        problem: &problem,
        settings,
        scenario_toml: &first.scenario_toml,
        scenario_hash: &hash,
        identity: &first.run,
        results: &results,
        summary: &summary,
        wall: shards.iter().map(|s| s.wall_seconds).sum(),
        threads: shards.iter().map(|s| s.threads).max().unwrap_or(1),
        shard: None,
    };
    folder.replace_with(|temp| write_files(temp, &run))?;
    print_summary(&run, folder.path());
    Ok(())
}
