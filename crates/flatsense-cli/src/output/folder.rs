//! An output folder written whole: checked and locked before the computation, filled as a
//! unique temporary sibling folder, then renamed into place.
//!
//! - Checked first: the parent exists (or is created, for the tool's default `results/`), the
//!   target is absent or a folder (not a file, not a symbolic link), and both can be written,
//!   so that a bad `--out` fails at once instead of after the computation.
//! - Locked: an advisory lock (`File::try_lock`, `flock(2)`) on `.<name>.lock` beside the
//!   folder. A second run on the same folder fails at once. The lock file stays after the run:
//!   removing it would let a third run lock a new file while the second still holds the old one.
//!   Advisory locks only bind processes that take them: other tools are not stopped.
//! - Filled aside: the files go into `.<name>.flatsense-<pid>-<n>-<nanos>.tmp`, created with
//!   `mkdir` (which fails on any existing name, a planted link included). A failed write (a full
//!   disk) removes it and leaves the target as it was.
//! - Renamed in: an absent target is one rename. An existing one is renamed aside to
//!   `...old`, the new folder renamed in, then the old one deleted, so the target is always one
//!   run's folder, never a mix of two; between the two renames it is briefly absent (std has no
//!   atomic exchange of two folders).
//! - Leftovers: a run killed while writing leaves its hidden `.tmp` or `.old` sibling, named by a
//!   hash of the folder's whole name, so that they are told apart from those of any other folder
//!   however long the names it shares a start with. Under the lock nobody else can be writing one,
//!   so the next run on the folder settles them before it looks at the folder: where the folder
//!   is absent and a set-aside `.old` is there (a run killed between its two renames), the newest
//!   `.old` is the previous run, complete, and is renamed back into place; every other leftover is
//!   removed.

use std::ffi::OsString;
use std::fs::{self, OpenOptions, TryLockError};
use std::io::ErrorKind;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};

use super::atomic::{TEMP_MARKER, kind_of, parent_of, sync_folder, temp_prefix, temp_sibling};

/// An output folder checked and locked for one run; the lock is released when it is dropped.
#[derive(Debug)]
pub struct OutputFolder {
    flag: String,
    path: PathBuf,
    name: OsString,
    _lock: fs::File,
}

impl OutputFolder {
    /// Checks the folder `path` given by `flag` and locks it (see the module docs). With
    /// `create_parent`, a missing parent folder is created (the tool's default `results/`);
    /// otherwise it must exist.
    pub fn claim(flag: &str, path: &Path, create_parent: bool) -> Result<OutputFolder> {
        let shown = path.display();
        let name = path
            .file_name()
            .with_context(|| format!("{flag} {shown} names no folder: give a path ending in the folder's name"))?
            .to_os_string();
        let parent = parent_of(path);
        if create_parent {
            fs::create_dir_all(parent)
                .with_context(|| format!("{flag} {shown}: cannot create {}", parent.display()))?;
        }
        match fs::metadata(parent) {
            Ok(m) if m.is_dir() => {}
            Ok(_) => bail!("{flag} {shown}: its parent {} is not a folder", parent.display()),
            Err(e) => bail!("{flag} {shown}: its parent folder {} cannot be used: {e}", parent.display()),
        }
        target_kind(flag, path)?;
        let mut lock_name = OsString::from(".");
        lock_name.push(&name);
        lock_name.push(".lock");
        let lock = lock(flag, path, &parent.join(lock_name))?;
        let folder = OutputFolder { flag: flag.to_owned(), path: path.to_path_buf(), name, _lock: lock };
        folder.settle_leftovers();
        if target_kind(flag, path)? {
            check_writable(flag, path)?;
        }
        Ok(folder)
    }

    /// The folder's path as given.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Replaces the folder by the one `fill` writes: `fill` gets a fresh, empty temporary folder
    /// beside the target; if it fails, that folder is removed and the target is left as it was.
    pub fn replace_with(&self, fill: impl FnOnce(&Path) -> Result<()>) -> Result<()> {
        let temp = self.create_temp()?;
        let written = fill(&temp).and_then(|()| {
            sync_folder(&temp);
            self.rename_into_place(&temp)
        });
        if written.is_err() {
            // Best effort: the write error is what the user needs to see.
            let _ = fs::remove_dir_all(&temp);
        }
        written.with_context(|| format!("cannot write {} {}", self.flag, self.path.display()))
    }

    /// A new, empty folder at a fresh temporary name beside the target.
    fn create_temp(&self) -> Result<PathBuf> {
        for _ in 0..16 {
            let temp = temp_sibling(&self.path, "tmp")?;
            match fs::create_dir(&temp) {
                Ok(()) => return Ok(temp),
                Err(e) if e.kind() == ErrorKind::AlreadyExists => continue,
                Err(e) => {
                    return Err(e).with_context(|| {
                        format!("cannot write {} {}: cannot create {}", self.flag, self.path.display(), temp.display())
                    });
                }
            }
        }
        bail!("cannot write {} {}: no free temporary name beside it", self.flag, self.path.display())
    }

    /// Renames `temp` to the target, moving an existing target aside first and deleting it last.
    fn rename_into_place(&self, temp: &Path) -> Result<()> {
        let target = &self.path;
        let old = match fs::symlink_metadata(target) {
            Err(e) if e.kind() == ErrorKind::NotFound => None,
            Ok(m) if m.is_dir() => {
                let old = temp_sibling(target, "old")?;
                fs::rename(target, &old)
                    .with_context(|| format!("cannot move the previous run aside to {}", old.display()))?;
                Some(old)
            }
            Ok(m) => bail!("{} became {} during the run", target.display(), kind_of(m.file_type())),
            Err(e) => return Err(e.into()),
        };
        if let Err(e) = fs::rename(temp, target) {
            if let Some(old) = &old {
                // Put the previous run back; if even that fails, the error names where it is.
                if let Err(back) = fs::rename(old, target) {
                    bail!("{e}; the previous run could not be moved back ({back}) and is in {}", old.display());
                }
            }
            return Err(e.into());
        }
        sync_folder(parent_of(target));
        if let Some(old) = old
            && let Err(e) = fs::remove_dir_all(&old)
        {
            eprintln!("warning: the previous run, moved to {}, could not be removed: {e}", old.display());
        }
        Ok(())
    }

    /// Settles the temporary and set-aside folders of runs on this folder that were killed before
    /// they ended (see the module docs): restores the newest set-aside run where the folder is
    /// absent, removes the others.
    fn settle_leftovers(&self) {
        let prefix = temp_prefix(&self.name);
        let Ok(entries) = fs::read_dir(parent_of(&self.path)) else {
            return;
        };
        let (mut temporary, mut set_aside) = (Vec::new(), Vec::new());
        for entry in entries.flatten() {
            let name = entry.file_name();
            let Some(name) = name.to_str().filter(|n| n.starts_with(&prefix)) else {
                continue;
            };
            if !entry.file_type().is_ok_and(|t| t.is_dir()) {
                continue;
            }
            if name.ends_with(".tmp") {
                temporary.push(entry.path());
            } else if name.ends_with(".old") {
                let modified = entry.metadata().and_then(|m| m.modified()).ok();
                set_aside.push((modified, entry.path()));
            }
        }
        // newest last; a name breaks a tie so that the order does not depend on the listing
        set_aside.sort();
        if fs::symlink_metadata(&self.path).is_err_and(|e| e.kind() == ErrorKind::NotFound)
            && let Some((_, newest)) = set_aside.pop()
        {
            match fs::rename(&newest, &self.path) {
                Ok(()) => eprintln!(
                    "note: {} {} was restored from {}, where a run stopped between its renames had set it aside",
                    self.flag,
                    self.path.display(),
                    newest.display()
                ),
                Err(e) => {
                    // Keep every set-aside run: one of them is the previous run.
                    eprintln!(
                        "warning: {} {} is absent and its previous run, set aside in {}, could not be restored: {e}",
                        self.flag,
                        self.path.display(),
                        newest.display()
                    );
                    set_aside.clear();
                }
            }
        }
        for path in temporary.into_iter().chain(set_aside.into_iter().map(|(_, p)| p)) {
            // Best effort: a leftover that cannot be removed does no harm.
            let _ = fs::remove_dir_all(path);
        }
    }
}

/// Whether the folder `path` given by `flag` exists; an error if something else is there.
fn target_kind(flag: &str, path: &Path) -> Result<bool> {
    let shown = path.display();
    match fs::symlink_metadata(path) {
        Ok(m) if m.is_dir() => Ok(true),
        Ok(m) => bail!(
            "{flag} {shown} exists and is {}, not a folder: remove it or choose another path",
            if m.is_file() { "a file" } else { kind_of(m.file_type()) }
        ),
        Err(e) if e.kind() == ErrorKind::NotFound => Ok(false),
        Err(e) => bail!("{flag} {shown}: {e}"),
    }
}

/// Takes the advisory lock of the folder `path`: `lock_path`, created if missing.
fn lock(flag: &str, path: &Path, lock_path: &Path) -> Result<fs::File> {
    let shown = path.display();
    if fs::symlink_metadata(lock_path).is_ok_and(|m| !m.is_file()) {
        bail!("{flag} {shown}: its lock {} exists and is not a regular file", lock_path.display());
    }
    let file = OpenOptions::new()
        .read(true)
        .write(true)
        .create(true)
        .truncate(false)
        .open(lock_path)
        .with_context(|| format!("{flag} {shown}: cannot create the lock file {}", lock_path.display()))?;
    match file.try_lock() {
        Ok(()) => Ok(file),
        Err(TryLockError::WouldBlock) => bail!(
            "{flag} {shown} is in use by another flatsense experiment (it holds the lock {}): wait for \
             it to end or choose another folder",
            lock_path.display()
        ),
        Err(TryLockError::Error(e)) => {
            Err(e).with_context(|| format!("{flag} {shown}: cannot lock {}", lock_path.display()))
        }
    }
}

/// Fails unless a file can be created in the existing folder `path` (its old files must be
/// removable after the new run is renamed in). Tried rather than read from the mode bits, which
/// do not bind root and do not show a read-only mount.
fn check_writable(flag: &str, path: &Path) -> Result<()> {
    let probe = path.join(format!(".{TEMP_MARKER}probe-{}", std::process::id()));
    match OpenOptions::new().write(true).create_new(true).open(&probe) {
        Ok(_) => {
            // Best effort: the probe is empty and hidden.
            let _ = fs::remove_file(&probe);
            Ok(())
        }
        Err(e) => bail!("{flag} {} cannot be written: {e}", path.display()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{names, unique_dir};

    #[test]
    fn a_new_run_replaces_the_old_folder_whole() {
        let dir = unique_dir("folder-replace");
        let out = dir.join("run");
        fs::create_dir(&out).unwrap();
        fs::write(out.join("stale.txt"), b"seed 4").unwrap();
        let folder = OutputFolder::claim("--out", &out, false).unwrap();
        folder.replace_with(|temp| Ok(fs::write(temp.join("results.json"), b"{}")?)).unwrap();
        assert_eq!(names(&out), ["results.json"]);
        assert_eq!(names(&dir), [".run.lock", "run"]);
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_failed_fill_leaves_the_target_as_it_was() {
        let dir = unique_dir("folder-fail");
        let out = dir.join("run");
        fs::create_dir(&out).unwrap();
        fs::write(out.join("results.json"), b"old").unwrap();
        let folder = OutputFolder::claim("--out", &out, false).unwrap();
        let error = folder
            .replace_with(|temp| {
                fs::write(temp.join("fig1.svg"), b"<svg/>")?;
                bail!("No space left on device")
            })
            .unwrap_err();
        assert!(format!("{error:#}").contains("No space left"), "{error:#}");
        assert_eq!(names(&out), ["results.json"]);
        assert_eq!(fs::read(out.join("results.json")).unwrap(), b"old");
        assert_eq!(names(&dir), [".run.lock", "run"]);
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_second_claim_fails_while_the_first_holds_the_lock() {
        let dir = unique_dir("folder-lock");
        let out = dir.join("run");
        let first = OutputFolder::claim("--out", &out, false).unwrap();
        let error = OutputFolder::claim("--out", &out, false).unwrap_err().to_string();
        assert!(error.contains("in use by another flatsense experiment"), "{error}");
        drop(first);
        assert!(OutputFolder::claim("--out", &out, false).is_ok());
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn files_links_and_missing_parents_are_refused_and_leftovers_removed() {
        let dir = unique_dir("folder-refuse");
        fs::write(dir.join("file"), b"x").unwrap();
        let error = OutputFolder::claim("--out", &dir.join("file"), false).unwrap_err().to_string();
        assert!(error.contains("--out") && error.contains("is a file"), "{error}");
        std::os::unix::fs::symlink(&dir, dir.join("link")).unwrap();
        let error = OutputFolder::claim("--out", &dir.join("link"), false).unwrap_err().to_string();
        assert!(error.contains("a symbolic link"), "{error}");
        let error = OutputFolder::claim("--out", &dir.join("missing").join("run"), false).unwrap_err().to_string();
        assert!(error.contains("missing") && error.contains("parent"), "{error}");
        assert!(OutputFolder::claim("--out", &dir.join("made").join("run"), true).is_ok());
        fs::create_dir(dir.join("run")).unwrap();
        fs::create_dir(temp_sibling(&dir.join("run"), "tmp").unwrap()).unwrap();
        fs::create_dir(temp_sibling(&dir.join("run"), "old").unwrap()).unwrap();
        fs::create_dir(dir.join(".run.other.tmp")).unwrap();
        let _folder = OutputFolder::claim("--out", &dir.join("run"), false).unwrap();
        assert_eq!(names(&dir), [".run.lock", ".run.other.tmp", "file", "link", "made", "run"]);
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn the_leftovers_of_a_folder_whose_name_starts_alike_are_kept() {
        let dir = unique_dir("folder-prefix");
        let shared = "shard-of-a-long-study-".repeat(6);
        let (a, b) = (dir.join(format!("{shared}0")), dir.join(format!("{shared}1")));
        let running = temp_sibling(&b, "tmp").unwrap();
        fs::create_dir(&running).unwrap();
        let _a = OutputFolder::claim("--out", &a, false).unwrap();
        assert!(running.is_dir(), "claiming {} removed {}", a.display(), running.display());
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_run_set_aside_by_a_run_killed_between_its_renames_is_restored() {
        let dir = unique_dir("folder-restore");
        let out = dir.join("run");
        let (older, newer) = (temp_sibling(&out, "old").unwrap(), temp_sibling(&out, "old").unwrap());
        fs::create_dir(&older).unwrap();
        fs::write(older.join("results.json"), b"older").unwrap();
        std::thread::sleep(std::time::Duration::from_millis(20));
        fs::create_dir(&newer).unwrap();
        fs::write(newer.join("results.json"), b"previous").unwrap();
        fs::create_dir(temp_sibling(&out, "tmp").unwrap()).unwrap();
        let _folder = OutputFolder::claim("--out", &out, false).unwrap();
        assert_eq!(fs::read(out.join("results.json")).unwrap(), b"previous");
        assert_eq!(names(&dir), [".run.lock", "run"]);
        fs::remove_dir_all(&dir).unwrap();
    }
}
