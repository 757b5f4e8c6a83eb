//! Helpers of the end-to-end tests: running the binary, reading its answer, temporary folders.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// The binary under test.
pub fn binary() -> Command {
    Command::new(env!("CARGO_BIN_EXE_flatsense"))
}

/// Runs the binary with `args`.
pub fn flatsense(args: &[&str]) -> Output {
    binary().args(args).output().expect("the binary runs")
}

/// Runs the binary with `args` in `dir`, killed after `limit`; `None` when it had to be killed.
pub fn flatsense_within(args: &[&str], dir: Option<&Path>, limit: Duration) -> Option<Output> {
    let mut command = binary();
    command.args(args).stdin(Stdio::null()).stdout(Stdio::piped()).stderr(Stdio::piped());
    if let Some(dir) = dir {
        command.current_dir(dir);
    }
    let mut child = command.spawn().expect("the binary starts");
    let deadline = Instant::now() + limit;
    loop {
        if child.try_wait().expect("wait").is_some() {
            return Some(child.wait_with_output().expect("output"));
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            return None;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// The standard output as text.
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// The standard error as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Asserts exit code 0 and returns stdout.
pub fn success(args: &[&str]) -> String {
    let o = flatsense(args);
    assert_eq!(o.status.code(), Some(0), "flatsense {}:\n{}", args.join(" "), stderr(&o));
    stdout(&o)
}

/// Asserts that `o` exited with `code`, without a panic, with every needle in its stderr;
/// returns stderr.
pub fn assert_exit(o: &Output, code: i32, what: &str, needles: &[&str]) -> String {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(code), "{what} should exit with {code}:\n{err}");
    assert!(!err.contains("panicked"), "{what} panicked:\n{err}");
    assert!(err.starts_with("error: "), "{what}: {err}");
    for needle in needles {
        assert!(err.contains(needle), "{what}: {needle:?} is not in\n{err}");
    }
    err
}

/// Asserts exit code 2, no panic, and every needle in stderr; returns stderr.
pub fn failure(args: &[&str], needles: &[&str]) -> String {
    assert_exit(&flatsense(args), 2, &format!("flatsense {}", args.join(" ")), needles)
}

/// A fresh, empty folder under the system's temporary folder, unique to this test and process.
pub fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("flatsense-outputs-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("a temporary folder");
    dir
}

/// A path as text (the temporary folder is UTF-8).
pub fn path_str(p: &Path) -> &str {
    p.to_str().expect("a UTF-8 temporary path")
}

/// Exactly one JSON value in `text` (and nothing else but whitespace); it must be an object.
pub fn one_object(text: &str) -> serde_json::Map<String, Value> {
    let values: Vec<Value> = serde_json::Deserializer::from_str(text)
        .into_iter::<Value>()
        .collect::<Result<_, _>>()
        .unwrap_or_else(|e| panic!("not JSON ({e}):\n{text}"));
    assert_eq!(values.len(), 1, "expected one JSON value:\n{text}");
    match values.into_iter().next() {
        Some(Value::Object(map)) => map,
        other => panic!("expected a JSON object, found {other:?}"),
    }
}

/// The names in `dir`, sorted.
pub fn names(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .expect("list")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// Makes a FIFO at `path` with the `mkfifo` program (std has no mkfifo).
pub fn mkfifo(path: &Path) {
    let status = Command::new("mkfifo").arg(path).status().expect("mkfifo runs");
    assert!(status.success(), "mkfifo {}", path.display());
}

/// The unicycle scenario with `edits` applied (each `(old, new)` must be found).
pub fn unicycle_with(edits: &[(&str, &str)]) -> String {
    let mut text = flatsense::scenario::Scenario::builtin("unicycle").expect("shipped").to_owned();
    for (old, new) in edits {
        assert!(text.contains(old), "{old:?} is not in the unicycle scenario");
        text = text.replacen(old, new, 1);
    }
    text
}

/// A unicycle scenario on which no random feasible path can be drawn (a turn rate of 1e-9 rad/s
/// and one attempt): every path of its experiments fails.
pub fn hopeless_unicycle() -> String {
    unicycle_with(&[("omega = [-1.0, 1.0]", "omega = [-1e-9, 1e-9]"), ("max_attempts = 20000", "max_attempts = 1")])
}

/// `path` with the write permission removed; `true` when that stops this process from writing
/// there (not so for root, which the permission bits do not bind).
pub fn make_read_only(path: &Path) -> bool {
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(path, std::fs::Permissions::from_mode(0o555)).expect("chmod");
    let probe = path.join("probe");
    let writable = std::fs::write(&probe, "x").is_ok();
    let _ = std::fs::remove_file(probe);
    !writable
}

/// `value` without its timing fields: the keys `solve_seconds`, `wall_seconds`, `threads` and
/// `command` and the replans' wall times (keys with `_ms` in their names) at any depth, and the
/// comparisons of `solve_seconds`.
pub fn without_timing(value: &Value) -> Value {
    match value {
        Value::Object(map) => Value::Object(
            map.iter()
                .filter(|(k, _)| !["solve_seconds", "wall_seconds", "threads", "command"].contains(&k.as_str()))
                .filter(|(k, _)| !k.contains("_ms"))
                .map(|(k, v)| (k.clone(), without_timing(v)))
                .collect(),
        ),
        Value::Array(items) => Value::Array(
            items
                .iter()
                .filter(|v| v.get("metric") != Some(&Value::from("solve_seconds")))
                .map(without_timing)
                .collect(),
        ),
        other => other.clone(),
    }
}
