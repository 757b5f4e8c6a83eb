//! An experiment held in memory: its scenario, settings and results, from which its folder
//! (`results.json`, `results.csv`, the tables and figures) is written. The command and the Python
//! package compute and merge studies through it.

use super::identity::{check_folder, run_identity, scenario_toml, sha256_hex};
use super::record::{Run, results_json};
use super::results_csv::{Cell, rows};
use super::run::write_files;
use super::shard::{Shard, ShardFile};
use super::shard_check::checked_shards;
use crate::output::OutputFolder;
use anyhow::{Context, Result, bail};
use flatsense::AnyProblem;
use flatsense::experiment::{ExperimentSettings, PathResult, Summary, summarize};
use flatsense::scenario::Scenario;
use rayon::prelude::*;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// A computed experiment (or one shard of it).
pub struct Study {
    /// the scenario as loaded
    pub scenario: Scenario,
    /// its Problem 1
    pub problem: AnyProblem,
    /// paths, runs, seed, methods, estimators, protocols
    pub settings: ExperimentSettings,
    /// the share computed (`None`: every path)
    pub shard: Option<Shard>,
    /// worker threads used
    pub threads: usize,
    /// the fully resolved scenario TOML
    pub scenario_toml: String,
    /// its SHA-256 (hex)
    pub scenario_hash: String,
    /// the identity of the whole run (`results.json`'s `run` without a shard)
    pub whole_run: Value,
    /// the identity of this folder: the whole run's, with `shard` for a shard
    pub identity: Value,
    /// one result per path computed, in index order
    pub results: Vec<PathResult>,
    /// means, standard deviations, comparisons, correlations, replan latencies
    pub summary: Summary,
    /// wall time of the computation, s
    pub wall: f64,
}

impl Study {
    /// The identities of a run of `settings` on `scenario` (the whole run's, this folder's), and
    /// the resolved TOML and its hash.
    pub fn identities(
        scenario: &Scenario,
        settings: &ExperimentSettings,
        shard: Option<Shard>,
    ) -> (Value, Value, String, String) {
        let toml = scenario_toml(scenario);
        let hash = sha256_hex(&toml);
        let whole_run = run_identity(scenario, settings, &hash);
        let mut identity = whole_run.clone();
        if let Some(sh) = shard {
            identity["shard"] = serde_json::json!(sh.label());
        }
        (whole_run, identity, toml, hash)
    }

    /// Computes the paths of `shard` (every path when `None`) on `threads` worker threads;
    /// `on_path` is called after each path (a progress bar).
    pub fn compute(
        scenario: Scenario,
        problem: AnyProblem,
        settings: ExperimentSettings,
        shard: Option<Shard>,
        threads: usize,
        on_path: &(dyn Fn() + Sync),
    ) -> Result<Study> {
        let share = shard.map_or(0..settings.paths, |sh| sh.paths(settings.paths));
        let pool =
            rayon::ThreadPoolBuilder::new().num_threads(threads).build().context("cannot start the worker threads")?;
        let start = Instant::now();
        let results: Vec<PathResult> = pool.install(|| {
            share
                .into_par_iter()
                .map(|i| {
                    let r = problem.experiment_path(&settings, i);
                    on_path();
                    r
                })
                .collect()
        });
        let wall = start.elapsed().as_secs_f64();
        let summary = summarize(&results, &settings.methods, &settings.estimators);
        let (whole_run, identity, scenario_toml, scenario_hash) = Study::identities(&scenario, &settings, shard);
        Ok(Study {
            scenario,
            problem,
            settings,
            shard,
            threads,
            scenario_toml,
            scenario_hash,
            whole_run,
            identity,
            results,
            summary,
            wall,
        })
    }

    /// The shards in `dirs` (their `shard.json`) combined into the run they are shares of:
    /// every shard of one run (the same identity, scenario and settings), each share once, every
    /// path present.
    pub fn merge(dirs: &[PathBuf]) -> Result<Study> {
        if dirs.is_empty() {
            bail!("DIR: no shard folder given");
        }
        let shards: Vec<ShardFile> = dirs.iter().map(|d| ShardFile::read(d)).collect::<Result<_>>()?;
        let (shards, scenario) = checked_shards(dirs, shards)?;
        let shards: Vec<ShardFile> = shards.into_iter().map(|(_, s)| s).collect();
        let first = &shards[0];
        let scenario_hash = sha256_hex(&first.scenario_toml);
        if first.run.get("scenario_hash").and_then(|h| h.as_str()) != Some(scenario_hash.as_str()) {
            bail!("{}: its scenario does not match its run's scenario_hash", dirs[0].display());
        }
        let problem = AnyProblem::from_scenario(&scenario).context("the shards' scenario")?;
        // checked: the shares in order hold the run's paths 0..paths, each once
        let results: Vec<PathResult> = shards.iter().flat_map(|s| s.paths.iter().cloned()).collect();
        let settings = first.settings.clone();
        let summary = summarize(&results, &settings.methods, &settings.estimators);
        Ok(Study {
            scenario,
            problem,
            scenario_toml: first.scenario_toml.clone(),
            scenario_hash,
            whole_run: first.run.clone(),
            identity: first.run.clone(),
            summary,
            wall: shards.iter().map(|s| s.wall_seconds).sum(),
            threads: shards.iter().map(|s| s.threads).max().unwrap_or(1),
            shard: None,
            settings,
            results,
        })
    }

    /// The borrowed view the writers take.
    pub fn view(&self) -> Run<'_> {
        Run {
            scenario: &self.scenario,
            problem: &self.problem,
            settings: &self.settings,
            scenario_toml: &self.scenario_toml,
            scenario_hash: &self.scenario_hash,
            identity: &self.identity,
            results: &self.results,
            summary: &self.summary,
            wall: self.wall,
            threads: self.threads,
            shard: self.shard.map(|sh| (sh, &self.whole_run)),
        }
    }

    /// The content of `results.json`.
    pub fn results_json(&self) -> Value {
        results_json(&self.view())
    }

    /// The rows of `results.csv`: `(column, cell)` in column order.
    pub fn records(&self) -> Vec<Vec<(String, Cell)>> {
        rows(&self.view())
    }

    /// Writes the run's files (and a shard's `shard.json`) into the folder `dir`.
    pub fn write(&self, dir: &Path) -> Result<()> {
        write_files(dir, &self.view())
    }

    /// Writes the run's folder at `dir` (given as `flag`) whole, as the command does: checked and
    /// locked, refused when it holds another run unless `force`, filled aside and renamed into
    /// place; its parent is created when `create_parent`.
    pub fn write_folder(&self, flag: &str, dir: &Path, create_parent: bool, force: bool) -> Result<PathBuf> {
        let folder = OutputFolder::claim(flag, dir, create_parent)?;
        check_folder(flag, dir, &self.identity, force)?;
        folder.replace_with(|temp| self.write(temp))?;
        Ok(folder.path().to_path_buf())
    }
}
