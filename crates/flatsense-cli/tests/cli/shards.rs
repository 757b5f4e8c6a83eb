//! `results.csv`, `experiment --shard i/n` and `flatsense merge`: three shards merged are the
//! folder one run writes (timings aside); shards of different runs, a missing or repeated shard
//! and bad `--shard` values are refused without writing anything.

use crate::common::{failure, path_str, success, temp_dir, without_timing};
use serde_json::Value;
use std::path::Path;

fn results(dir: &Path) -> Value {
    let text = std::fs::read_to_string(dir.join("results.json")).expect("results.json");
    serde_json::from_str(&text).expect("JSON")
}

fn experiment(out: &Path, extra: &[&str]) {
    let mut args = vec!["experiment", "unicycle", "--paths", "5", "--runs", "2", "--out", path_str(out)];
    args.extend_from_slice(extra);
    success(&args);
}

#[test]
fn three_shards_merged_are_one_run() {
    let dir = temp_dir("shards");
    let one = dir.join("one");
    experiment(&one, &[]);
    let shards: Vec<_> = (1..=3).map(|i| dir.join(format!("s{i}"))).collect();
    for (i, s) in shards.iter().enumerate() {
        experiment(s, &["--shard", &format!("{}/3", i + 1)]);
        assert!(s.join("shard.json").exists());
    }
    let counts: Vec<usize> = shards.iter().map(|s| results(s)["paths"].as_array().expect("paths").len()).collect();
    assert_eq!(counts, [1, 2, 2], "contiguous near-equal shares of 5 paths");
    let summary = std::fs::read_to_string(shards[1].join("summary.md")).expect("summary.md");
    assert!(summary.contains("2 paths (shard 2/3 of the run's 5) x 2 estimator runs"), "{summary}");
    let merged = dir.join("merged");
    // any order of the shard folders
    success(&["merge", path_str(&merged), path_str(&shards[2]), path_str(&shards[0]), path_str(&shards[1])]);
    assert_eq!(without_timing(&results(&merged)), without_timing(&results(&one)));
    assert!(!merged.join("shard.json").exists(), "the merged folder is a whole run's");
    // results.csv: a header, one row per path and method, the values of results.json
    let text = std::fs::read_to_string(merged.join("results.csv")).expect("results.csv");
    let lines: Vec<&str> = text.lines().collect();
    let header: Vec<&str> = lines[0].split(',').collect();
    assert_eq!(&header[..3], ["path", "method", "status"]);
    assert!(header.contains(&"ekf.rms_final") && header.contains(&"flat_ekf.lambda_min_info"));
    assert_eq!(lines.len(), 1 + 5 * 3, "random, as, as-fl on 5 paths");
    let column = |name: &str| header.iter().position(|h| *h == name).expect("a column");
    let json = results(&merged);
    for line in &lines[1..] {
        let cells: Vec<&str> = line.split(',').collect();
        assert_eq!(cells.len(), header.len(), "{line}");
        let index: usize = cells[column("path")].parse().expect("an index");
        let method = &json["paths"][index]["methods"][cells[column("method")]];
        let rms: f64 = cells[column("ekf.rms_final")].parse().expect("a number");
        assert_eq!(rms, method["ekf"]["rms_final"].as_f64().expect("rms"), "the same f64 in both files");
    }
    assert_eq!(without_timing(&results(&one))["paths"].as_array().map(Vec::len), Some(5));
    let csv_one = std::fs::read_to_string(one.join("results.csv")).expect("results.csv");
    assert_eq!(csv_one.lines().count(), lines.len());
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn bad_shards_are_refused_without_output() {
    let dir = temp_dir("bad-shards");
    let out = dir.join("out");
    let out_s = path_str(&out).to_owned();
    for (shard, needle) in [("0/3", "from 1"), ("4/3", "from 1"), ("two", "expected i/n"), ("3/7", "without a path")] {
        let args = ["experiment", "unicycle", "--paths", "6", "--shard", shard, "--out", &out_s];
        failure(&args, &["--shard", needle]);
    }
    let (a1, a2, b2) = (dir.join("a1"), dir.join("a2"), dir.join("b2"));
    experiment(&a1, &["--shard", "1/2"]);
    experiment(&a2, &["--shard", "2/2"]);
    experiment(&b2, &["--shard", "2/2", "--seed", "9"]);
    let merged = dir.join("merged");
    let m = path_str(&merged).to_owned();
    failure(&["merge", &m, path_str(&a1), path_str(&b2)], &["different run", "seed"]);
    failure(&["merge", &m, path_str(&a1)], &["shard 2/2 is missing"]);
    failure(&["merge", &m, path_str(&a1), path_str(&a1), path_str(&a2)], &["given twice"]);
    failure(&["merge", &m, path_str(&a1), &out_s], &["not a shard folder"]);
    assert!(!merged.exists(), "a refused merge wrote its folder");
    assert!(!out.exists(), "a refused shard wrote its folder");
    let _ = std::fs::remove_dir_all(dir);
}
