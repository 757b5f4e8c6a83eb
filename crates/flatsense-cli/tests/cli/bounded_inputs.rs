//! Inputs with bounds: counts of paths, runs and threads far too large, and input files that
//! never end or never start (`/dev/zero`, a FIFO nobody writes to), all answered with an error
//! naming the flag, field or path, in time and without an allocation failure or a panic.

use crate::common::*;
use std::time::Duration;

/// Bound on every command here: a FIFO is given up after 5 s.
const LIMIT: Duration = Duration::from_secs(30);

/// Runs `args` within [`LIMIT`] and asserts exit code 2 with every needle in stderr.
fn refused(args: &[&str], needles: &[&str]) {
    let o = flatsense_within(args, None, LIMIT).unwrap_or_else(|| panic!("flatsense {} hung", args.join(" ")));
    assert_exit(&o, 2, &format!("flatsense {}", args.join(" ")), needles);
}

#[test]
fn counts_above_the_limits_name_their_flag() {
    let dir = temp_dir("counts");
    let out = dir.join("out");
    let out_s = path_str(&out);
    let experiment = |extra: &[&'static str]| [&["experiment", "unicycle", "--out", out_s][..], extra].concat();
    refused(&experiment(&["--paths", "18446744073709551615"]), &["--paths = 18446744073709551615", "10000000"]);
    refused(&experiment(&["--paths", "1000000000000"]), &["--paths = 1000000000000", "limit"]);
    refused(&experiment(&["--runs", "1000000000000"]), &["--runs = 1000000000000", "100000"]);
    refused(&experiment(&["--paths", "9000000"]), &["--paths = 9000000 paths need an estimated", "MiB"]);
    refused(&experiment(&["--threads", "5000"]), &["--threads = 5000", "1024"]);
    assert!(names(&dir).is_empty(), "a refused experiment left {:?}", names(&dir));
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn scenario_counts_above_the_limits_name_their_field() {
    let dir = temp_dir("scenario-counts");
    for (edit, needles) in [
        ("paths = 1000000000000", &["experiment.paths = 1000000000000", "limit"][..]),
        // A float is refused by the parser already, which quotes the line.
        ("paths = 1e12", &["paths = 1e12", "expected usize"][..]),
        ("runs = 1000000000000", &["experiment.runs = 1000000000000", "100000"][..]),
    ] {
        let file = dir.join("large.toml");
        let (old, _) = edit.split_once(" = ").expect("an assignment");
        let original = if old == "paths" { "paths = 100" } else { "runs = 20" };
        std::fs::write(&file, unicycle_with(&[(original, edit)])).expect("write");
        refused(&["scenario", "check", path_str(&file)], needles);
    }
    // A large study stays allowed.
    let file = dir.join("large.toml");
    std::fs::write(&file, unicycle_with(&[("paths = 100", "paths = 100000")])).expect("write");
    assert!(success(&["scenario", "check", path_str(&file)]).contains("valid"));
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn endless_inputs_are_cut_at_the_size_limit() {
    refused(&["scenario", "check", "/dev/zero"], &["/dev/zero", "64 MiB"]);
    refused(&["evaluate", "unicycle", "--plan", "/dev/zero"], &["cannot read plan file /dev/zero", "64 MiB"]);
    let dir = temp_dir("large-file");
    let large = dir.join("large.json");
    std::fs::File::create(&large).and_then(|f| f.set_len(65 * 1024 * 1024)).expect("a sparse file");
    refused(&["evaluate", "unicycle", "--plan", path_str(&large)], &["large.json", "68157440 bytes", "64 MiB"]);
    refused(&["plan", "unicycle", "--initial-guess", path_str(&large)], &["large.json", "64 MiB"]);
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_fifo_without_a_writer_is_given_up() {
    let dir = temp_dir("fifo-input");
    let fifo = dir.join("input");
    mkfifo(&fifo);
    let fifo_s = path_str(&fifo);
    refused(&["scenario", "check", fifo_s], &[fifo_s, "no end of file within 5 s"]);
    refused(&["evaluate", "unicycle", "--plan", fifo_s], &["cannot read plan file", fifo_s, "5 s"]);
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_fifo_with_a_writer_is_read() {
    let dir = temp_dir("fifo-writer");
    let fifo = dir.join("scenario.toml");
    mkfifo(&fifo);
    let text = unicycle_with(&[]);
    let path = fifo.clone();
    let writer = std::thread::spawn(move || std::fs::write(path, text));
    let o = flatsense_within(&["scenario", "check", path_str(&fifo)], None, LIMIT).expect("an answer");
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stdout(&o).contains("valid"));
    writer.join().expect("the writer").expect("written");
    let _ = std::fs::remove_dir_all(dir);
}
