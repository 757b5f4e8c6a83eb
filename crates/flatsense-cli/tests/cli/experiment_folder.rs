//! The folder of `flatsense experiment`: checked before the computation, locked against a second
//! run, identified by the scenario's content, named by a safe slug, replaced whole; and the exit
//! code 3 of an experiment in which every path failed.

use crate::common::*;
use serde_json::Value;
use sha2::{Digest, Sha256};
use std::os::unix::fs::MetadataExt;
use std::path::Path;
use std::process::Stdio;
use std::time::{Duration, Instant};

/// Long enough to compute for hours: a command that answers within [`QUICK`] did not compute.
const LONG: &[&str] = &["--paths", "100000", "--runs", "20"];
/// The bound on a command that must fail before computing.
const QUICK: Duration = Duration::from_secs(30);

fn results(dir: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("results.json")).expect("results.json")).expect("JSON")
}

/// `flatsense experiment <scenario> <extra> --out <out>` must fail at once with every needle.
fn fails_before_computing(scenario: &str, out: &Path, extra: &[&str], needles: &[&str]) {
    let args = [&["experiment", scenario][..], extra, &["--out", path_str(out)]].concat();
    let o = flatsense_within(&args, None, QUICK).unwrap_or_else(|| panic!("{args:?} computed instead of failing"));
    assert_exit(&o, 2, &args.join(" "), needles);
}

#[test]
fn a_bad_out_fails_before_computing() {
    let dir = temp_dir("bad-out");
    fails_before_computing("unicycle", &dir.join("missing").join("out"), LONG, &["--out", "missing", "parent"]);
    let file = dir.join("file");
    std::fs::write(&file, "mine").expect("write");
    fails_before_computing("unicycle", &file, LONG, &["--out", path_str(&file), "is a file, not a folder"]);
    assert_eq!(std::fs::read_to_string(&file).expect("kept"), "mine");

    let read_only = dir.join("read-only");
    std::fs::create_dir(&read_only).expect("mkdir");
    // Root is not bound by the permission bits: the refusal is only observable for other users.
    if make_read_only(&read_only) {
        fails_before_computing("unicycle", &read_only.join("out"), LONG, &["--out", "lock file"]);
        fails_before_computing("unicycle", &read_only, LONG, &["--out", "cannot be written"]);
    }
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn another_scenario_of_the_same_name_is_a_different_run() {
    let dir = temp_dir("identity");
    let out = dir.join("out");
    let small = ["--paths", "1", "--runs", "1", "--out", path_str(&out)];
    success(&[&["experiment", "unicycle"][..], &small].concat());
    let first = results(&out);
    let toml = first["scenario_toml"].as_str().expect("scenario_toml");
    let hash: String = Sha256::digest(toml.as_bytes()).iter().map(|b| format!("{b:02x}")).collect();
    assert_eq!(first["scenario_hash"], hash.as_str());
    assert_eq!(first["run"]["scenario_hash"], hash.as_str());
    let shipped = flatsense::scenario::Scenario::load("unicycle").expect("shipped");
    assert_eq!(flatsense::scenario::Scenario::from_toml_str(toml).expect("parses"), shipped.resolved());

    let edited = dir.join("unicycle.toml");
    std::fs::write(&edited, unicycle_with(&[("step = 3.0", "step = 2.0")])).expect("write");
    let before = std::fs::read(out.join("results.json")).expect("results.json");
    failure(&[&["experiment", path_str(&edited)][..], &small].concat(), &["different run", "scenario_hash", "--force"]);
    assert_eq!(std::fs::read(out.join("results.json")).expect("kept"), before);
    // The same scenario again is the same run.
    success(&[&["experiment", "unicycle"][..], &small].concat());

    // A folder of other files is not a run folder: refused, kept, replaced only with --force.
    let other = dir.join("other");
    std::fs::create_dir(&other).expect("mkdir");
    std::fs::write(other.join("notes.txt"), "mine").expect("write");
    let other_args = ["experiment", "unicycle", "--paths", "1", "--runs", "1", "--out", path_str(&other)];
    failure(&other_args, &["not a flatsense run folder", "--force"]);
    assert_eq!(names(&other), ["notes.txt"]);
    success(&[&other_args[..], &["--force"]].concat());
    assert!(!other.join("notes.txt").exists() && other.join("results.json").exists());
    assert_eq!(names(&dir), [".other.lock", ".out.lock", "other", "out", "unicycle.toml"], "leftovers");
    let _ = std::fs::remove_dir_all(dir);
}

const EXPERIMENT_FILES: [&str; 8] =
    ["fig1.png", "fig1.svg", "paths.png", "paths.svg", "report.html", "results.csv", "results.json", "summary.md"];

#[test]
fn a_rerun_replaces_the_folder_whole_and_follows_no_link() {
    let dir = temp_dir("rerun");
    let (out, outside) = (dir.join("out"), dir.join("outside.md"));
    std::fs::write(&outside, "precious").expect("write");
    let args = ["experiment", "quadrotor", "--paths", "2", "--runs", "1", "--out", path_str(&out)];
    let args = |seed: &'static str| [&args[..], &["--seed", seed]].concat();
    success(&args("4"));
    for planted in ["summary.md.tmp", ".summary.md.tmp", "fig1.tmp.png", ".results.json.flatsense-1-0-0.tmp"] {
        std::os::unix::fs::symlink(&outside, out.join(planted)).expect("symlink");
    }
    std::fs::write(out.join("stale.txt"), "from an older run").expect("write");
    success(&args("4"));
    assert_eq!(std::fs::read_to_string(&outside).expect("outside"), "precious");
    assert_eq!(names(&out), EXPERIMENT_FILES, "the new folder holds exactly the run's files");
    // --force with another seed: every file is the new run's, none of the old one is left.
    std::fs::write(out.join("stale.txt"), "seed 4").expect("write");
    success(&[&args("5")[..], &["--force"]].concat());
    assert_eq!(results(&out)["seed"], 5);
    assert_eq!(names(&out), EXPERIMENT_FILES);
    assert!(std::fs::read_to_string(out.join("summary.md")).expect("summary").contains("seed 5"));
    assert_eq!(names(&dir), [".out.lock", "out", "outside.md"], "a temporary or old folder was left");
    let _ = std::fs::remove_dir_all(dir);
}

/// Whether some process holds an flock on the file `lock` (Linux's `/proc/locks`).
fn locked(lock: &Path) -> bool {
    let Ok(inode) = std::fs::metadata(lock).map(|m| m.ino()) else {
        return false;
    };
    let locks = std::fs::read_to_string("/proc/locks").unwrap_or_default();
    locks.lines().any(|line| line.contains("FLOCK") && line.contains(&format!(":{inode} ")))
}

#[test]
fn a_second_run_on_a_busy_folder_fails_at_once() {
    let dir = temp_dir("lock");
    let out = dir.join("out");
    let mut first = binary()
        .args([&["experiment", "unicycle", "--seed", "1"][..], LONG, &["--out", path_str(&out)]].concat())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("the binary starts");
    let lock = dir.join(".out.lock");
    let deadline = Instant::now() + QUICK;
    while !locked(&lock) {
        assert!(Instant::now() < deadline, "the first run never took its lock");
        assert!(first.try_wait().expect("wait").is_none(), "the first run ended early");
        std::thread::sleep(Duration::from_millis(20));
    }
    fails_before_computing("unicycle", &out, &["--seed", "2", "--paths", "1"], &["--out", "in use by another"]);
    // Killed while computing, the first run leaves nothing behind but its lock file.
    let _ = first.kill();
    let _ = first.wait();
    assert_eq!(names(&dir), [".out.lock"]);
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn the_default_folder_is_a_safe_slug_of_the_name() {
    let dir = temp_dir("slug");
    let work = dir.join("work");
    std::fs::create_dir(&work).expect("mkdir");
    for (name, folder) in [("../../escaped", "escaped-7"), ("", "scenario-7"), ("two lines", "two-lines-7")] {
        let file = dir.join("named.toml");
        std::fs::write(&file, unicycle_with(&[("name = \"unicycle\"", &format!("name = \"{name}\""))])).expect("write");
        let args = ["experiment", path_str(&file), "--paths", "1", "--runs", "1", "--seed", "7"];
        let o = flatsense_within(&args, Some(&work), Duration::from_secs(120)).expect("an answer");
        assert_eq!(o.status.code(), Some(0), "{name:?}: {}", stderr(&o));
        assert!(work.join("results").join(folder).join("results.json").exists(), "{name:?}: no {folder}");
    }
    let mut folders = names(&work.join("results"));
    folders.retain(|n| !n.starts_with('.'));
    assert_eq!(folders, ["escaped-7", "scenario-7", "two-lines-7"]);
    assert_eq!(names(&work), ["results"], "a folder escaped results/");
    assert_eq!(names(&dir), ["named.toml", "work"], "a folder escaped the working folder");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn an_experiment_in_which_every_path_fails_exits_3() {
    let dir = temp_dir("all-fail");
    let scenario = dir.join("hopeless.toml");
    std::fs::write(&scenario, hopeless_unicycle()).expect("write");
    let out = dir.join("out");
    let args = ["experiment", path_str(&scenario), "--paths", "3", "--runs", "1", "--out", path_str(&out)];
    let o = flatsense_within(&args, None, Duration::from_secs(120)).expect("an answer");
    assert_exit(&o, 3, "an experiment without a feasible path", &["every one of the 3 paths failed", "path 0: "]);
    // The folder is written: its results.json holds every path's error.
    let r = results(&out);
    let paths = r["paths"].as_array().expect("paths");
    assert!(paths.iter().all(|p| p["error"].is_string()), "{paths:?}");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_binding_time_limit_is_reported() {
    let dir = temp_dir("time-limit");
    let scenario = dir.join("rushed.toml");
    std::fs::write(&scenario, unicycle_with(&[("max_seconds = 10.0", "max_seconds = 1e-9")])).expect("write");
    let out = dir.join("out");
    let args = ["experiment", path_str(&scenario), "--paths", "2", "--runs", "1", "--out", path_str(&out)];
    let o = flatsense(&args);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let r = results(&out);
    let limited =
        r["paths"].as_array().expect("paths").iter().flat_map(|p| p["methods"].as_object().expect("methods").values());
    let count = limited.filter(|m| m["status"] == "time_limit").count();
    assert!(count > 0, "no solve hit the time limit");
    assert!(stderr(&o).contains(&format!("warning: {count} solves stopped at solver.max_seconds")), "{}", stderr(&o));
    // A run within its limits says nothing of the kind.
    let calm =
        flatsense(&["experiment", "unicycle", "--paths", "1", "--runs", "1", "--out", path_str(&dir.join("calm"))]);
    assert_eq!(calm.status.code(), Some(0), "{}", stderr(&calm));
    assert!(!stderr(&calm).contains("warning"), "{}", stderr(&calm));
    let plan = flatsense(&["plan", path_str(&scenario), "--method", "as"]);
    assert_eq!(plan.status.code(), Some(0), "{}", stderr(&plan));
    assert!(stderr(&plan).contains("warning: the solve stopped at solver.max_seconds"), "{}", stderr(&plan));
    let _ = std::fs::remove_dir_all(dir);
}

/// The hidden name under which a run sets aside the folder `name` it replaces (the tool's scheme:
/// the first bytes of the name and an FNV-1a hash of all of it).
fn set_aside_name(name: &str) -> String {
    let hash = name.bytes().fold(0xcbf2_9ce4_8422_2325_u64, |h, b| (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3));
    format!(".{name}.flatsense-{hash:016x}-999-0-00000000.old")
}

#[test]
fn a_run_killed_between_its_renames_is_restored_before_the_next_run_looks() {
    let dir = temp_dir("crash-window");
    let out = dir.join("out");
    let args = |seed: &'static str| {
        ["experiment", "quadrotor", "--paths", "1", "--runs", "1", "--seed", seed, "--out", path_str(&out)]
    };
    success(&args("4"));
    let previous = std::fs::read(out.join("results.json")).expect("results.json");
    // the window between the two renames: the previous run aside, the target absent
    std::fs::rename(&out, dir.join(set_aside_name("out"))).expect("rename");
    let o = flatsense(&args("5"));
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.starts_with("note: ") && err.contains("was restored from"), "{err}");
    assert!(err.contains("error: ") && err.contains("different run") && err.contains("--force"), "{err}");
    assert_eq!(std::fs::read(out.join("results.json")).expect("restored"), previous);
    assert_eq!(names(&dir), [".out.lock", "out"]);
    success(&args("4"));
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn runs_on_folders_whose_names_start_alike_do_not_touch_each_other() {
    let dir = temp_dir("shared-prefix");
    let shared = "a-study-sharded-over-many-folders-".repeat(4);
    let (a, b) = (dir.join(format!("{shared}0")), dir.join(format!("{shared}1")));
    let run = |out: &Path| {
        let out = path_str(out).to_owned();
        move || flatsense(&["experiment", "quadrotor", "--paths", "2", "--runs", "1", "--force", "--out", &out])
    };
    let done = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let looping = {
        let (done, run_a) = (done.clone(), run(&a));
        std::thread::spawn(move || {
            let mut outputs = Vec::new();
            while !done.load(std::sync::atomic::Ordering::Relaxed) {
                outputs.push(run_a());
            }
            outputs
        })
    };
    let run_b = run(&b);
    let b_outputs: Vec<_> = (0..4).map(|_| run_b()).collect();
    done.store(true, std::sync::atomic::Ordering::Relaxed);
    let a_outputs = looping.join().expect("the loop ends");
    for o in b_outputs.iter().chain(&a_outputs) {
        assert_eq!(o.status.code(), Some(0), "{}", stderr(o));
    }
    assert_eq!(names(&a), EXPERIMENT_FILES);
    assert_eq!(names(&b), EXPERIMENT_FILES);
    let _ = std::fs::remove_dir_all(dir);
}
