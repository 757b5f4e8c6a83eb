//! Helpers of the unit tests that write files: a fresh folder per test, and its listing.

use std::fs;
use std::path::{Path, PathBuf};

/// A fresh, empty folder under the system's temporary folder, unique to `name` and this process.
pub fn unique_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("flatsense-unit-{name}-{}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    dir
}

/// The names in `dir`, sorted.
pub fn names(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> =
        fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    names.sort();
    names
}
