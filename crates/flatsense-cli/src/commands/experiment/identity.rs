//! What makes two runs the same: the fully resolved scenario (by its SHA-256), the seed, the
//! counts and the methods. Stored in `results.json` as `run`, it decides whether an existing
//! folder may be overwritten without `--force`; and the default folder name.

use anyhow::{Result, anyhow, bail};
use flatsense::experiment::{ExperimentSettings, PathMethod};
use flatsense::scenario::{Scenario, ScenarioError, read_input_file};
use serde_json::{Value, json};
use sha2::{Digest, Sha256};
use std::fs;
use std::io::ErrorKind;
use std::path::{Path, PathBuf};

/// Longest slug of a scenario name in a default folder name (bytes, all ASCII).
const MAX_SLUG: usize = 64;

/// The scenario as the run used it: every default written out (`scenario show`'s text).
pub fn scenario_toml(s: &Scenario) -> String {
    s.to_toml_string()
}

/// The SHA-256 of `text`, as 64 lowercase hex digits.
pub fn sha256_hex(text: &str) -> String {
    Sha256::digest(text.as_bytes()).iter().map(|byte| format!("{byte:02x}")).collect()
}

/// The identity of a run (`results.json`'s `run`).
pub fn run_identity(s: &Scenario, settings: &ExperimentSettings, scenario_hash: &str) -> Value {
    let mut identity = json!({
        "scenario": s.name,
        "scenario_hash": scenario_hash,
        "seed": settings.seed,
        "paths": settings.paths,
        "runs": settings.runs,
        "methods": settings.methods.iter().map(|m| m.name()).collect::<Vec<_>>(),
        "estimators": settings.estimators.iter().map(|k| k.name()).collect::<Vec<_>>(),
        "truth": settings.truth.name(),
        "control": settings.control.protocol().name(),
        "poles": super::record::poles(&settings.control),
    });
    if settings.methods.iter().any(|m| matches!(m, PathMethod::Online(_))) {
        identity["replan_every"] = json!(settings.online.replan_every);
        identity["replan_ftol_rel"] = json!(settings.online.replan_ftol_rel);
        identity["replan_constraint_tolerance"] = json!(settings.online.replan_constraint_tolerance);
        identity["max_replan_evaluations"] = json!(settings.online.max_replan_evaluations);
    }
    identity
}

/// `name` as a folder name: ASCII letters, digits, `-` and `_` kept, every other run of
/// characters (`/`, `.`, spaces, newlines, non-ASCII) one `-`, no `-` at either end, at most
/// [`MAX_SLUG`] bytes; `scenario` when nothing is left. So `../../escaped` stays inside
/// `results/` as `escaped`.
pub fn slug(name: &str) -> String {
    let mut slug = String::new();
    for c in name.chars() {
        let keep = c.is_ascii_alphanumeric() || c == '_';
        if keep {
            slug.push(c);
        } else if !slug.is_empty() && !slug.ends_with('-') {
            slug.push('-');
        }
    }
    slug.truncate(MAX_SLUG);
    let slug = slug.trim_end_matches('-');
    if slug.is_empty() { "scenario".to_owned() } else { slug.to_owned() }
}

/// The default output folder: `results/<slug of the scenario name>-<seed>`.
pub fn default_folder(s: &Scenario, seed: u64) -> PathBuf {
    Path::new("results").join(format!("{}-{seed}", slug(&s.name)))
}

/// Refuses, unless `force`, to overwrite the folder `dir`: a run of another identity, or a
/// non-empty folder without `results.json` (not a run folder). An absent or empty folder, or one
/// holding the same run, is fine.
pub fn check_folder(flag: &str, dir: &Path, identity: &Value, force: bool) -> Result<()> {
    if force {
        return Ok(());
    }
    let mut entries = match fs::read_dir(dir) {
        Ok(entries) => entries,
        Err(e) if e.kind() == ErrorKind::NotFound => return Ok(()),
        Err(e) => bail!("{flag} {}: {e}", dir.display()),
    };
    let results = dir.join("results.json");
    if fs::symlink_metadata(&results).is_err() {
        if entries.next().is_none() {
            return Ok(());
        }
        bail!(
            "{flag} {} is not empty and holds no results.json, so it is not a flatsense run folder; \
             choose another folder or pass --force to replace it",
            dir.display()
        );
    }
    let text = read_input_file(&results, "results file").map_err(|error| match error {
        ScenarioError::Io { path, message } => anyhow!("cannot read {path}: {message}"),
        other => anyhow!(other),
    })?;
    let existing = serde_json::from_str::<Value>(&text).ok().and_then(|v| v.get("run").cloned());
    if existing.as_ref() == Some(identity) {
        return Ok(());
    }
    let why = match &existing {
        Some(old) => differences(old, identity),
        None => "it has no run identity".to_owned(),
    };
    bail!(
        "{flag} {} holds the results of a different run ({why}, in {}); choose another folder or pass \
         --force to replace it",
        dir.display(),
        results.display()
    )
}

/// The keys of `new` whose values differ in `old`: `seed 4 there, 5 here`.
pub fn differences(old: &Value, new: &Value) -> String {
    let Some(keys) = new.as_object() else {
        return "another identity".to_owned();
    };
    let differing: Vec<String> = keys
        .iter()
        .filter(|(key, value)| old.get(key.as_str()) != Some(value))
        .map(|(key, value)| match old.get(key.as_str()) {
            Some(was) => format!("{key} {} there, {} here", short(was), short(value)),
            None => format!("no {key} there"),
        })
        .collect();
    if differing.is_empty() { "another identity".to_owned() } else { differing.join("; ") }
}

/// A value for a message: a hash cut to 12 digits.
fn short(value: &Value) -> String {
    match value.as_str() {
        Some(text) if text.len() == 64 && text.bytes().all(|b| b.is_ascii_hexdigit()) => format!("{}…", &text[..12]),
        _ => value.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slugs_stay_inside_the_results_folder() {
        assert_eq!(slug("quadrotor"), "quadrotor");
        assert_eq!(slug("../../escaped"), "escaped");
        assert_eq!(slug("a b\nc"), "a-b-c");
        assert_eq!(slug("x--y"), "x-y");
        assert_eq!(slug(".hidden"), "hidden");
        assert_eq!(slug("Fall_2025 ünïcode!"), "Fall_2025-n-code");
        assert_eq!(slug(""), "scenario");
        assert_eq!(slug("\n/."), "scenario");
        assert_eq!(slug(&"ab".repeat(100)).len(), MAX_SLUG);
        assert_eq!(slug(&format!("{}-tail", "a".repeat(63))), "a".repeat(63));
    }

    #[test]
    fn sha256_matches_the_standard_vector() {
        assert_eq!(sha256_hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
    }

    #[test]
    fn differences_name_the_changed_keys() {
        let old = json!({"seed": 4, "scenario_hash": "a".repeat(64), "paths": 2});
        let new = json!({"seed": 5, "scenario_hash": "b".repeat(64), "paths": 2});
        assert_eq!(
            differences(&old, &new),
            "scenario_hash aaaaaaaaaaaa… there, bbbbbbbbbbbb… here; seed 4 there, 5 here"
        );
        assert_eq!(differences(&json!({}), &json!({"seed": 1})), "no seed there");
    }
}
