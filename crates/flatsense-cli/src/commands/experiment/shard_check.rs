//! The shards given to `flatsense merge`, checked as the command checks its arguments before
//! anything is combined or allocated: one run (the identity, scenario and settings of the
//! majority; the odd shard named with the key it differs in), counts within the command's limits,
//! each share once, every path in its own share, every path's methods those of the run, every
//! plan of the scenario's size.

use super::args::MAX_THREADS;
use super::identity::differences;
use super::shard::{Shard, ShardFile};
use anyhow::{Result, bail};
use flatsense::experiment::{ExperimentSettings, PathResult};
use flatsense::problem::MAX_COORDINATE;
use flatsense::scenario::{Scenario, check_experiment_size};
use serde_json::Value;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// The longest wall time a shard may report, s (about 30 years): the merged run's is their sum.
const MAX_WALL_SECONDS: f64 = 1e9;

/// The shards of one run in share order, each with its folder, and the run's scenario; every
/// check of the module docs passed, so their paths are the run's, each once, in index order.
pub fn checked_shards(dirs: &[PathBuf], shards: Vec<ShardFile>) -> Result<(Vec<(PathBuf, ShardFile)>, Scenario)> {
    let mut shards: Vec<(PathBuf, ShardFile)> = dirs.iter().cloned().zip(shards).collect();
    let majority = majority(&shards);
    for (dir, s) in &shards {
        let (_, reference) = &shards[majority];
        same_run(dir, s, &shards[majority].0, reference)?;
    }
    let (_, first) = &shards[majority];
    check_settings(&first.settings, &shards[majority].0)?;
    let scenario = Scenario::from_toml_str(&first.scenario_toml)
        .map_err(|e| anyhow::anyhow!("{}: the shards' scenario: {e}", shards[majority].0.display()))?;
    let count = first.shard.count;
    if count == 0 || count > first.settings.paths {
        bail!(
            "{}: shard.count = {count}: must be from 1 to the run's {} paths",
            shards[majority].0.display(),
            first.settings.paths
        );
    }
    for (dir, s) in &shards {
        let Shard { index, count: own } = s.shard;
        if own != count {
            bail!("{}: shard {index}/{own}, but the other shards are shares of {count}", dir.display());
        }
        if index == 0 || index > count {
            bail!("{}: shard.index = {index}: must be from 1 to shard.count = {count}", dir.display());
        }
    }
    shards.sort_by_key(|(_, s)| s.shard.index);
    for pair in shards.windows(2) {
        if pair[0].1.shard.index == pair[1].1.shard.index {
            let index = pair[0].1.shard.index;
            bail!("shard {index}/{count} is given twice: {} and {}", pair[0].0.display(), pair[1].0.display());
        }
    }
    if shards.len() < count {
        let given: BTreeSet<usize> = shards.iter().map(|(_, s)| s.shard.index).collect();
        let missing = (1..=count).find(|i| !given.contains(i)).unwrap_or(count);
        bail!("shard {missing}/{count} is missing ({} of {count} shards given)", shards.len());
    }
    let points = scenario.spline.control_points;
    for (dir, s) in &shards {
        if !(0.0..=MAX_WALL_SECONDS).contains(&s.wall_seconds) {
            bail!("{}: wall_seconds = {:e}: not the wall time of a run", dir.display(), s.wall_seconds);
        }
        if !(1..=MAX_THREADS).contains(&s.threads) {
            bail!("{}: threads = {}: must be from 1 to {MAX_THREADS}", dir.display(), s.threads);
        }
        check_paths(dir, s, points)?;
    }
    Ok((shards, scenario))
}

/// The index of a shard whose identity, scenario and settings most shards share (the first such
/// on a tie), so that one odd shard is the one named.
fn majority(shards: &[(PathBuf, ShardFile)]) -> usize {
    let key = |s: &ShardFile| (s.run.clone(), s.scenario_toml.clone(), settings_value(&s.settings));
    let keys: Vec<_> = shards.iter().map(|(_, s)| key(s)).collect();
    let votes = |k: &(Value, String, Value)| keys.iter().filter(|other| *other == k).count();
    (0..keys.len()).max_by_key(|&i| (votes(&keys[i]), std::cmp::Reverse(i))).unwrap_or(0)
}

/// The settings as JSON, for comparing and naming a differing key.
fn settings_value(settings: &ExperimentSettings) -> Value {
    serde_json::to_value(settings).unwrap_or(Value::Null)
}

/// Fails unless `s` (in `dir`) is a shard of the run of `reference` (in `reference_dir`), naming
/// the key it differs in.
fn same_run(dir: &Path, s: &ShardFile, reference_dir: &Path, reference: &ShardFile) -> Result<()> {
    let what = if s.run != reference.run {
        differences(&reference.run, &s.run)
    } else if s.scenario_toml != reference.scenario_toml {
        "scenario_toml differs".to_owned()
    } else if s.settings != reference.settings {
        format!("settings: {}", differences(&settings_value(&reference.settings), &settings_value(&s.settings)))
    } else {
        return Ok(());
    };
    bail!("{}: a shard of a different run than {} ({what})", dir.display(), reference_dir.display())
}

/// The run's settings within the command's limits.
fn check_settings(settings: &ExperimentSettings, dir: &Path) -> Result<()> {
    let at = dir.display();
    if settings.paths == 0 {
        bail!("{at}: settings.paths = 0: an experiment has at least one path");
    }
    if settings.runs == 0 {
        bail!("{at}: settings.runs = 0: an experiment has at least one estimator run per path");
    }
    check_experiment_size(settings.paths, settings.runs, "settings.paths", "settings.runs")
        .map_err(|e| anyhow::anyhow!("{at}: {e}"))?;
    let distinct = |names: Vec<&str>| names.iter().collect::<BTreeSet<_>>().len() == names.len();
    if settings.methods.is_empty() || !distinct(settings.methods.iter().map(|m| m.name()).collect()) {
        bail!("{at}: settings.methods: must name each method once, at least one");
    }
    if settings.estimators.is_empty() || !distinct(settings.estimators.iter().map(|e| e.name()).collect()) {
        bail!("{at}: settings.estimators: must name each estimator once, at least one");
    }
    Ok(())
}

/// Fails unless the paths of `s` are exactly its share, in order, each with the run's methods and
/// plans of `points` control points of two coordinates within [`MAX_COORDINATE`].
fn check_paths(dir: &Path, s: &ShardFile, points: usize) -> Result<()> {
    let at = dir.display();
    let share = s.shard.paths(s.settings.paths);
    if s.paths.len() != share.len() || s.paths.iter().zip(share.clone()).any(|(p, i)| p.index != i) {
        let indices = |p: &[PathResult]| match (p.first(), p.last()) {
            (Some(a), Some(b)) => format!("{} paths, {}..={}", p.len(), a.index, b.index),
            _ => "no path".to_owned(),
        };
        bail!(
            "{at}: shard {} holds {}, not its share's {} paths {}..{}",
            s.shard.label(),
            indices(&s.paths),
            share.len(),
            share.start,
            share.end
        );
    }
    for p in &s.paths {
        if let Some(unknown) = p.methods.keys().find(|m| !s.settings.methods.contains(m)) {
            bail!("{at}: path {} has method {}, which is not one of the run's methods", p.index, unknown.name());
        }
        if p.error.is_none()
            && let Some(absent) = s.settings.methods.iter().find(|m| !p.methods.contains_key(m))
        {
            bail!("{at}: path {} has no result for the run's method {}", p.index, absent.name());
        }
        for (method, result) in &p.methods {
            let ok = result.control_points.len() == points
                && result.control_points.iter().all(|c| c.len() == 2 && c.iter().all(|v| v.abs() <= MAX_COORDINATE));
            if !ok {
                bail!(
                    "{at}: path {} method {}: control_points must be {points} points of 2 coordinates of at most \
                     {MAX_COORDINATE:e} m (the scenario's spline.control_points)",
                    p.index,
                    method.name()
                );
            }
        }
    }
    Ok(())
}
