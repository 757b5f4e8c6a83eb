//! Atomic file writes: the bytes go to a unique temporary file in the target's folder, are
//! flushed to disk, and the temporary file is renamed over the target. Readers see the old file
//! or the new one, never half of one; concurrent writers of one target each rename a complete
//! file, so the last one wins whole.
//!
//! The temporary file is created with `O_CREAT | O_EXCL` (`create_new`), which fails on any
//! existing name, a symbolic link included: a link planted at a temporary name is never followed.
//! A target that exists and is not a regular file is refused (see the module docs of `output`).

use std::ffi::{OsStr, OsString};
use std::fs::{self, OpenOptions};
use std::io::{ErrorKind, Write};
use std::os::unix::ffi::OsStrExt;
use std::os::unix::fs::{FileTypeExt, MetadataExt};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{SystemTime, UNIX_EPOCH};

use anyhow::{Context, Result, bail};

/// Distinguishes the temporary names of one process.
static COUNTER: AtomicU64 = AtomicU64::new(0);

/// Attempts at a fresh temporary name before giving up (a name is taken only by a leftover or a
/// planted file, so one retry is already rare).
const NAME_ATTEMPTS: usize = 16;

/// Bytes of the target's name kept readable in a temporary name, so that it stays under the
/// 255-byte limit of a file name (the hash of the whole name tells apart names cut alike).
const NAME_KEPT: usize = 96;

/// The marker in every temporary name:
/// `.<name>.flatsense-<hash of the whole name>-<pid>-<counter>-<nanos>.<suffix>`.
pub(crate) const TEMP_MARKER: &str = "flatsense-";

/// The start of every temporary name this tool derives from the file name `name`: its first
/// [`NAME_KEPT`] bytes (for the reader) and a hash of all of it, so that two names that share
/// their first bytes never share a prefix.
pub(crate) fn temp_prefix(name: &OsStr) -> String {
    let readable = name.to_string_lossy();
    let mut end = readable.len().min(NAME_KEPT);
    while !readable.is_char_boundary(end) {
        end -= 1;
    }
    format!(".{}.{TEMP_MARKER}{:016x}-", &readable[..end], name_hash(name.as_bytes()))
}

/// FNV-1a of `bytes`: stable across builds and platforms, so that a later run recognises the
/// leftovers of an earlier one.
fn name_hash(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3))
}

/// A fresh name beside `target`, dot-prefixed so that listings and globs skip it, unique to this
/// process (pid), this call (counter) and this moment (nanoseconds).
pub(crate) fn temp_sibling(target: &Path, suffix: &str) -> Result<PathBuf> {
    let name = file_name(target)?;
    let nanos = SystemTime::now().duration_since(UNIX_EPOCH).map_or(0, |d| d.subsec_nanos());
    let count = COUNTER.fetch_add(1, Ordering::Relaxed);
    let temp = format!("{}{}-{count}-{nanos:08x}.{suffix}", temp_prefix(name), std::process::id());
    Ok(target.with_file_name(temp))
}

/// The last component of `path`; `/`, `.` and `..` name no file.
fn file_name(path: &Path) -> Result<&std::ffi::OsStr> {
    path.file_name().with_context(|| format!("{} names no file", path.display()))
}

/// The folder holding `path` (`.` for a bare file name).
pub(crate) fn parent_of(path: &Path) -> &Path {
    match path.parent() {
        Some(parent) if !parent.as_os_str().is_empty() => parent,
        _ => Path::new("."),
    }
}

/// What a non-regular file is, for error messages.
pub(crate) fn kind_of(file_type: fs::FileType) -> &'static str {
    if file_type.is_symlink() {
        "a symbolic link"
    } else if file_type.is_dir() {
        "a folder"
    } else if file_type.is_fifo() {
        "a FIFO"
    } else if file_type.is_char_device() {
        "a character device"
    } else if file_type.is_block_device() {
        "a block device"
    } else if file_type.is_socket() {
        "a socket"
    } else {
        "not a regular file"
    }
}

/// Checks that the file `path`, given by `flag`, can be written: its folder exists and it is
/// absent or a regular file. Returns whether it exists.
fn check_target(flag: &str, path: &Path) -> Result<bool> {
    file_name(path).with_context(|| format!("{flag} {}", path.display()))?;
    let parent = parent_of(path);
    match fs::metadata(parent) {
        Ok(m) if m.is_dir() => {}
        Ok(_) => bail!("{flag} {}: {} is not a folder", path.display(), parent.display()),
        Err(e) => bail!("{flag} {}: its folder {} cannot be used: {e}", path.display(), parent.display()),
    }
    match fs::symlink_metadata(path) {
        Ok(m) if m.is_file() => Ok(true),
        Ok(m) => bail!(
            "{flag} {} is {}; flatsense replaces only regular files and does not write through \
             anything else: remove it or choose another path",
            path.display(),
            kind_of(m.file_type())
        ),
        Err(e) if e.kind() == ErrorKind::NotFound => Ok(false),
        Err(e) => bail!("{flag} {}: {e}", path.display()),
    }
}

/// Fails unless a file can be created beside `path`, given by `flag`: tried (a hidden probe
/// created and removed), since the mode bits do not bind root and do not show a read-only mount.
fn check_folder_writable(flag: &str, path: &Path) -> Result<()> {
    let probe = temp_sibling(path, "probe")?;
    match OpenOptions::new().write(true).create_new(true).open(&probe) {
        Ok(_) => {
            // Best effort: the probe is empty and hidden.
            let _ = fs::remove_file(&probe);
            Ok(())
        }
        Err(e) => bail!("{flag} {}: its folder {} cannot be written: {e}", path.display(), parent_of(path).display()),
    }
}

/// Removes the temporary files that writers of `path` killed before their rename left: those of
/// this name whose process (the pid in the name) no longer runs. A live writer's file is kept.
fn remove_orphans(path: &Path) {
    // which processes run is read from /proc: without it nothing is known to be orphaned
    let (Some(name), Ok(entries)) = (path.file_name(), fs::read_dir(parent_of(path))) else {
        return;
    };
    if !Path::new("/proc/self").exists() {
        return;
    }
    let prefix = temp_prefix(name);
    for entry in entries.flatten() {
        let entry_name = entry.file_name();
        let Some(rest) = entry_name.to_str().and_then(|n| n.strip_prefix(&prefix)) else {
            continue;
        };
        let pid = rest.split('-').next().and_then(|pid| pid.parse::<u32>().ok());
        let orphan = pid.is_some_and(|pid| pid != std::process::id() && !Path::new(&format!("/proc/{pid}")).exists());
        if orphan && rest.ends_with(".tmp") && entry.file_type().is_ok_and(|t| t.is_file()) {
            // Best effort: a leftover that cannot be removed does no harm.
            let _ = fs::remove_file(entry.path());
        }
    }
}

/// Where a target lands: its folder resolved, and its file name.
type Location = (PathBuf, OsString);

/// A file's device and inode numbers.
type Inode = (u64, u64);

/// The [`Location`] of `path`.
fn location(path: &Path) -> Result<Location> {
    let parent = fs::canonicalize(parent_of(path)).with_context(|| format!("{}", path.display()))?;
    Ok((parent, file_name(path)?.to_os_string()))
}

/// Checks every `(flag, path)` before any work: each target can be written ([`check_target`])
/// and no two flags name the same file (by its resolved folder and name, or by device and inode
/// when both exist: hard links).
pub fn check_targets(targets: &[(&str, &Path)]) -> Result<()> {
    let mut seen: Vec<(&str, &Path, Location, Option<Inode>)> = Vec::new();
    for &(flag, path) in targets {
        check_target(flag, path)?;
        check_folder_writable(flag, path)?;
        remove_orphans(path);
        let place = location(path)?;
        let inode = fs::metadata(path).ok().map(|m| (m.dev(), m.ino()));
        if let Some((other, other_path, ..)) =
            seen.iter().find(|(_, _, p, i)| *p == place || (inode.is_some() && *i == inode))
        {
            bail!(
                "{flag} {} and {other} {} name the same file: give each output its own path",
                path.display(),
                other_path.display()
            );
        }
        seen.push((flag, path, place, inode));
    }
    Ok(())
}

/// A complete temporary file waiting to be renamed over its target by [`commit`]; dropped
/// uncommitted, it removes its temporary file.
#[derive(Debug)]
pub struct Staged {
    flag: String,
    temp: PathBuf,
    target: PathBuf,
    committed: bool,
}

impl Drop for Staged {
    fn drop(&mut self) {
        if !self.committed {
            // Best effort: an error path is already being reported.
            let _ = fs::remove_file(&self.temp);
        }
    }
}

/// Writes `bytes` to a new temporary file beside `target` (given by `flag`) and flushes it to
/// disk; the target is untouched until [`commit`].
pub fn stage(flag: &str, target: &Path, bytes: &[u8]) -> Result<Staged> {
    check_target(flag, target)?;
    let (temp, mut file) = create_temp(target).with_context(|| format!("cannot write {flag} {}", target.display()))?;
    let staged = Staged { flag: flag.to_owned(), temp, target: target.to_path_buf(), committed: false };
    file.write_all(bytes)
        .and_then(|()| file.sync_all())
        .with_context(|| format!("cannot write {flag} {} (to {})", target.display(), staged.temp.display()))?;
    Ok(staged)
}

/// A new file at a fresh temporary name beside `target`.
fn create_temp(target: &Path) -> Result<(PathBuf, fs::File)> {
    for _ in 0..NAME_ATTEMPTS {
        let temp = temp_sibling(target, "tmp")?;
        match OpenOptions::new().write(true).create_new(true).open(&temp) {
            Ok(file) => return Ok((temp, file)),
            Err(e) if e.kind() == ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(e).with_context(|| format!("cannot create {}", temp.display())),
        }
    }
    bail!("no free temporary name beside {} after {NAME_ATTEMPTS} attempts", target.display())
}

/// Renames every staged file over its target, each target checked again just before (it may
/// have changed during the computation). If one rename fails, the targets this call created are
/// removed again, so that no partial set of new outputs is left; a target that an earlier rename
/// already replaced keeps its new content (the old one is gone).
pub fn commit(staged: Vec<Staged>) -> Result<()> {
    let mut created: Vec<PathBuf> = Vec::new();
    for mut file in staged {
        let renamed = check_target(&file.flag, &file.target).and_then(|existed| {
            fs::rename(&file.temp, &file.target)
                .with_context(|| format!("cannot write {} {}", file.flag, file.target.display()))?;
            Ok(existed)
        });
        match renamed {
            Ok(existed) => {
                file.committed = true;
                sync_folder(parent_of(&file.target));
                if !existed {
                    created.push(file.target.clone());
                }
            }
            Err(error) => {
                for path in &created {
                    // Best effort: the error below is what the user needs to see.
                    let _ = fs::remove_file(path);
                }
                return Err(error);
            }
        }
    }
    Ok(())
}

/// [`stage`] then [`commit`] of one file.
pub fn write_file(flag: &str, target: &Path, bytes: &[u8]) -> Result<()> {
    commit(vec![stage(flag, target, bytes)?])
}

/// Flushes a folder's entries (a rename) to disk. Best effort: some file systems refuse to sync
/// a folder, and the rename itself has already happened.
pub(crate) fn sync_folder(folder: &Path) {
    if let Ok(handle) = fs::File::open(folder) {
        let _ = handle.sync_all();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{names, unique_dir};

    #[test]
    fn write_file_replaces_and_leaves_no_temporary() {
        let dir = unique_dir("atomic-replace");
        let path = dir.join("report.html");
        write_file("--out", &path, b"first").unwrap();
        write_file("--out", &path, b"second").unwrap();
        assert_eq!(fs::read(&path).unwrap(), b"second");
        assert_eq!(names(&dir), ["report.html"]);
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn missing_folders_and_non_files_are_refused_by_flag_and_path() {
        let dir = unique_dir("atomic-refuse");
        let error = format!("{:#}", write_file("--svg", &dir.join("no-such-folder").join("x.svg"), b"x").unwrap_err());
        assert!(error.starts_with("--svg ") && error.contains("x.svg") && error.contains("no-such-folder"), "{error}");
        let error = format!("{:#}", write_file("--out", &dir, b"x").unwrap_err());
        assert!(error.contains("is a folder"), "{error}");
        assert!(write_file("--out", Path::new("/"), b"x").is_err());
        std::os::unix::fs::symlink("/dev/null", dir.join("null")).unwrap();
        let error = format!("{:#}", write_file("--out", &dir.join("null"), b"x").unwrap_err());
        assert!(error.contains("is a symbolic link") && error.contains("--out"), "{error}");
        assert!(fs::symlink_metadata(dir.join("null")).unwrap().file_type().is_symlink());
        assert_eq!(names(&dir), ["null"]);
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_dropped_stage_removes_its_temporary_and_keeps_the_target() {
        let dir = unique_dir("atomic-drop");
        let path = dir.join("plan.json");
        fs::write(&path, b"old").unwrap();
        let staged = stage("--out", &path, b"new").unwrap();
        assert_eq!(names(&dir).len(), 2, "the temporary file exists while staged");
        assert!(names(&dir).iter().any(|n| n.starts_with(".plan.json.flatsense-")));
        drop(staged);
        assert_eq!(names(&dir), ["plan.json"]);
        assert_eq!(fs::read(&path).unwrap(), b"old");
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn the_same_file_under_two_flags_is_refused() {
        let dir = unique_dir("atomic-same");
        let path = dir.join("p.json");
        let dotted = dir.join(".").join("p.json");
        let error = check_targets(&[("--out", &path), ("--svg", &dotted)]).unwrap_err().to_string();
        assert!(error.contains("--svg") && error.contains("--out") && error.contains("the same file"), "{error}");
        fs::write(&path, b"x").unwrap();
        fs::hard_link(&path, dir.join("q.json")).unwrap();
        assert!(check_targets(&[("--out", &path), ("--svg", &dir.join("q.json"))]).is_err());
        assert!(check_targets(&[("--out", &path), ("--svg", &dir.join("p.svg"))]).is_ok());
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn temporary_names_are_short_hidden_and_distinct() {
        let long = "x".repeat(300);
        let a = temp_sibling(Path::new(&long), "tmp").unwrap();
        let b = temp_sibling(Path::new(&long), "tmp").unwrap();
        assert_ne!(a, b);
        let name = a.file_name().unwrap().to_string_lossy().into_owned();
        assert!(name.starts_with(&temp_prefix(long.as_ref())) && name.starts_with('.') && name.len() < 200, "{name}");
        assert_eq!(temp_prefix("é".repeat(60).as_ref()).chars().filter(|&c| c == 'é').count(), 48);
    }

    #[test]
    fn the_temporaries_of_writers_that_died_are_removed_and_the_living_kept() {
        let dir = unique_dir("atomic-orphans");
        let target = dir.join("plan.json");
        let prefix = temp_prefix(target.file_name().unwrap());
        // above any pid_max: no such process
        let dead = dir.join(format!("{prefix}4294967290-0-00000000.tmp"));
        let living = dir.join(format!("{prefix}{}-0-00000000.tmp", std::process::id()));
        fs::write(&dead, b"half").unwrap();
        fs::write(&living, b"half").unwrap();
        check_targets(&[("--out", &target)]).unwrap();
        assert!(!dead.exists() && living.exists());
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn names_cut_alike_get_different_prefixes() {
        let shared = "shard-".repeat(20);
        let (a, b) = (format!("{shared}a"), format!("{shared}b"));
        assert_ne!(temp_prefix(a.as_ref()), temp_prefix(b.as_ref()));
        assert!(!temp_prefix(a.as_ref()).starts_with(&temp_prefix(b.as_ref())));
        assert_eq!(temp_prefix(a.as_ref()), temp_prefix(a.as_ref()));
    }
}
