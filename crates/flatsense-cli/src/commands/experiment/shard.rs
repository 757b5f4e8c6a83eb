//! Sharded experiments: `--shard i/n` computes the `i`-th of `n` contiguous blocks of the path
//! indices (per-path random streams make a share exactly what one run computes for those
//! paths), and its folder holds `shard.json` (the share's results, losslessly) beside the usual
//! files of its share; `flatsense merge` combines the shards of one run into the folder that run
//! would have written.

use anyhow::{Context, Result, bail};
use flatsense::experiment::{ExperimentSettings, PathResult};
use flatsense::scenario::{memory_budget, read_input_file_within};
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::ops::Range;
use std::path::Path;

/// The name of a shard's lossless results in its folder.
pub const SHARD_FILE: &str = "shard.json";

/// The `index`-th (from 1) of `count` shares of the paths.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// from 1 to `count`
    pub index: usize,
    /// how many shards the run is split into
    pub count: usize,
}

impl Shard {
    /// Parses `i/n` (`--shard`), with `1 <= i <= n <= paths`.
    pub fn parse(text: &str, paths: usize) -> Result<Self> {
        let parsed = text.split_once('/').and_then(|(i, n)| Some((i.trim().parse().ok()?, n.trim().parse().ok()?)));
        let Some((index, count)) = parsed else {
            bail!("--shard = {text:?}: expected i/n, the i-th of n shards (1 <= i <= n), e.g. 2/8");
        };
        if count == 0 || index == 0 || index > count {
            bail!("--shard = {text}: the shard index must be from 1 to the shard count ({index} of {count})");
        }
        if count > paths {
            bail!("--shard = {text}: {count} shards of {paths} paths would leave a shard without a path");
        }
        Ok(Shard { index, count })
    }

    /// The path indices of this shard: the `index`-th of `count` near-equal contiguous blocks.
    pub fn paths(self, paths: usize) -> Range<usize> {
        let bound = |k: usize| k * paths / self.count;
        bound(self.index - 1)..bound(self.index)
    }

    /// `i/n`.
    pub fn label(self) -> String {
        format!("{}/{}", self.index, self.count)
    }
}

/// A shard's lossless record: what `merge` needs to write the run's folder.
#[derive(Debug, Serialize, Deserialize)]
pub struct ShardFile {
    /// the identity of the whole run (`results.json`'s `run` of the unsharded run)
    pub run: Value,
    /// which share
    pub shard: Shard,
    /// the fully resolved scenario TOML
    pub scenario_toml: String,
    /// the run's settings (all the paths, not only the share's)
    pub settings: ExperimentSettings,
    /// wall time of the share, s
    pub wall_seconds: f64,
    /// worker threads of the share
    pub threads: usize,
    /// the share's paths, in index order
    pub paths: Vec<PathResult>,
}

impl ShardFile {
    /// Reads `dir/shard.json` through the bounded reader of every input file: a regular file of
    /// at most a quarter of the memory available (its parsed paths take about as much again), a
    /// FIFO or a device up to 64 MiB and 5 s.
    pub fn read(dir: &Path) -> Result<Self> {
        let path = dir.join(SHARD_FILE);
        if !std::fs::symlink_metadata(dir).is_ok_and(|m| m.is_dir()) {
            bail!("{}: not a shard folder (not a folder)", dir.display());
        }
        if std::fs::symlink_metadata(&path).is_err() {
            bail!("{}: not a shard folder (no {SHARD_FILE})", dir.display());
        }
        let text = read_input_file_within(&path, "shard file", memory_budget() / 4)?;
        serde_json::from_str(&text).with_context(|| format!("{}: not a flatsense shard file", path.display()))
    }
}
