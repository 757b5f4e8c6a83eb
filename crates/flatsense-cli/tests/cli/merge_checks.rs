//! `flatsense merge` as strict as the command: shards whose counts, settings, paths or plans the
//! command would refuse are refused before anything is allocated or written, the odd shard named
//! by majority with the key it differs in; `shard.json` is read through the bounded reader; a
//! merge of shards in which every path failed exits 3 as the unsharded run does.

use crate::common::*;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// The bound on a merge that must be refused: it reads and checks, it never computes.
const QUICK: Duration = Duration::from_secs(30);

fn experiment(out: &Path, extra: &[&str]) {
    let mut args = vec!["experiment", "unicycle", "--paths", "4", "--runs", "1", "--out", path_str(out)];
    args.extend_from_slice(extra);
    success(&args);
}

/// The two shards `a1`, `a2` of one 4-path run in `dir`.
fn two_shards(dir: &Path) -> (PathBuf, PathBuf) {
    let (a1, a2) = (dir.join("a1"), dir.join("a2"));
    experiment(&a1, &["--shard", "1/2"]);
    experiment(&a2, &["--shard", "2/2"]);
    (a1, a2)
}

fn shard_json(dir: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("shard.json")).expect("shard.json")).expect("JSON")
}

/// A copy of the shard folder `from` at `to` whose `shard.json` is `edit`ed.
fn edited(from: &Path, to: &Path, edit: impl FnOnce(&mut Value)) -> PathBuf {
    std::fs::create_dir_all(to).expect("mkdir");
    let mut value = shard_json(from);
    edit(&mut value);
    std::fs::write(to.join("shard.json"), serde_json::to_string(&value).expect("JSON")).expect("write");
    to.to_path_buf()
}

/// `flatsense merge` of `dirs` into `out`: refused at once (exit 2, every needle), nothing written.
fn refused(out: &Path, dirs: &[&Path], needles: &[&str]) {
    let mut args = vec!["merge", path_str(out)];
    args.extend(dirs.iter().map(|d| path_str(d)));
    let o = flatsense_within(&args, None, QUICK).unwrap_or_else(|| panic!("{args:?} did not answer"));
    assert_exit(&o, 2, &args.join(" "), needles);
    assert!(!out.exists(), "a refused merge wrote {}", out.display());
}

#[test]
fn shards_the_command_would_refuse_are_refused() {
    let dir = temp_dir("merge-checks");
    let (a1, a2) = two_shards(&dir);
    let out = dir.join("merged");
    let edit = |name: &str, f: &dyn Fn(&mut Value)| edited(&a2, &dir.join(name), f);

    // counts far beyond the paths: checked before any allocation, never a crash
    for count in ["1000000000000", "18446744073709551615"] {
        let huge = edit(&format!("count-{count}"), &|v| v["shard"]["count"] = serde_json::from_str(count).unwrap());
        refused(&out, &[&huge], &["shard.count", count, "4 paths"]);
        refused(&out, &[&a1, &huge], &["shares of 2"]);
    }
    let zero = edit("index-0", &|v| v["shard"]["index"] = 0.into());
    refused(&out, &[&a1, &zero], &["shard.index = 0"]);

    // settings the command refuses, in every shard alike
    let runs0 = |name: &str, from: &Path| {
        edited(from, &dir.join(name), |v| {
            v["settings"]["runs"] = 0.into();
            v["run"]["runs"] = 0.into();
        })
    };
    refused(&out, &[&runs0("r1", &a1), &runs0("r2", &a2)], &["settings.runs = 0"]);
    let twice = |name: &str, from: &Path| {
        edited(from, &dir.join(name), |v| {
            v["settings"]["methods"] = serde_json::json!(["random", "as", "as"]);
            v["run"]["methods"] = serde_json::json!(["random", "as", "as"]);
        })
    };
    refused(&out, &[&twice("t1", &a1), &twice("t2", &a2)], &["settings.methods", "each method once"]);

    // paths and plans the command never writes
    let ragged = edit("ragged", &|v| {
        v["paths"][0]["methods"]["as"]["control_points"].as_array_mut().unwrap().pop();
    });
    refused(&out, &[&a1, &ragged], &["path 2 method as", "6 points"]);
    let far = edit("far", &|v| v["paths"][1]["methods"]["as-fl"]["control_points"][3][0] = 1e300.into());
    refused(&out, &[&a1, &far], &["path 3 method as-fl", "at most 1e9 m"]);
    let wrong = edit("wrong-shard", &|v| v["paths"][0]["index"] = 0.into());
    refused(&out, &[&a1, &wrong], &["shard 2/2 holds", "its share's 2 paths 2..4"]);
    let absent = edit("absent", &|v| {
        v["paths"][1]["methods"].as_object_mut().unwrap().remove("as-fl");
    });
    refused(&out, &[&a1, &absent], &["path 3 has no result for the run's method as-fl"]);
    let unknown = edit("unknown", &|v| {
        let methods = v["paths"][1]["methods"].as_object_mut().unwrap();
        let plan = methods["as"].clone();
        methods.insert("as-fl-corrected".into(), plan);
    });
    refused(&out, &[&a1, &unknown], &["path 3 has method as-fl-corrected"]);
    let wall = edit("wall", &|v| v["wall_seconds"] = 1e308.into());
    refused(&out, &[&a1, &wall], &["wall_seconds = 1e308", "not the wall time"]);
    let settings = edit("settings", &|v| v["settings"]["online"]["replan_every"] = 7.into());
    refused(&out, &[&a1, &settings], &["different run", "settings: online"]);
    assert!(!out.exists());
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn the_odd_shard_is_named_by_majority() {
    let dir = temp_dir("merge-majority");
    let shards: Vec<PathBuf> = (1..=3).map(|i| dir.join(format!("s{i}"))).collect();
    for (i, s) in shards.iter().enumerate() {
        experiment(s, &["--shard", &format!("{}/3", i + 1)]);
    }
    let odd = dir.join("odd");
    experiment(&odd, &["--shard", "1/3", "--seed", "9"]);
    let out = dir.join("merged");
    let args = ["merge", path_str(&out), path_str(&odd), path_str(&shards[1]), path_str(&shards[2])];
    let err = failure(&args, &["different run", "seed"]);
    assert!(err.starts_with(&format!("error: {}: ", odd.display())), "{err}");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_shard_file_that_is_no_file_is_refused_at_once() {
    let dir = temp_dir("merge-inputs");
    let (a1, _) = two_shards(&dir);
    let out = dir.join("merged");
    let zero = dir.join("zero");
    std::fs::create_dir(&zero).unwrap();
    std::os::unix::fs::symlink("/dev/zero", zero.join("shard.json")).unwrap();
    refused(&out, &[&a1, &zero], &["zero/shard.json", "limit of a shard file"]);
    let fifo = dir.join("fifo");
    std::fs::create_dir(&fifo).unwrap();
    let made = std::process::Command::new("mkfifo").arg(fifo.join("shard.json")).status();
    if made.is_ok_and(|s| s.success()) {
        refused(&out, &[&a1, &fifo], &["no end of file within 5 s"]);
    }
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_merge_in_which_every_path_failed_exits_3() {
    let dir = temp_dir("merge-all-fail");
    let scenario = dir.join("hopeless.toml");
    std::fs::write(&scenario, hopeless_unicycle()).expect("write");
    let shards: Vec<PathBuf> = (1..=2).map(|i| dir.join(format!("s{i}"))).collect();
    for (i, s) in shards.iter().enumerate() {
        let label = format!("{}/2", i + 1);
        let args =
            ["experiment", path_str(&scenario), "--paths", "2", "--runs", "1", "--shard", &label, "--out", path_str(s)];
        assert_eq!(flatsense(&args).status.code(), Some(3));
    }
    let out = dir.join("merged");
    let o = flatsense(&["merge", path_str(&out), path_str(&shards[0]), path_str(&shards[1])]);
    assert_exit(&o, 3, "a merge of failed paths", &["every one of the 2 paths failed"]);
    assert!(out.join("results.json").exists(), "the merged folder is written");
    let _ = std::fs::remove_dir_all(dir);
}
