//! Reading an input file (a scenario, a plan) with a bound on its size and on the time a
//! non-regular file may take, so that `/dev/zero`, a FIFO nobody writes to or a multi-gigabyte
//! file end with an error instead of exhausting memory or hanging.

use std::fs::File;
use std::io::Read;
use std::path::Path;
use std::sync::mpsc;
use std::time::Duration;

use super::ScenarioError;

/// Largest input file accepted, in bytes (64 MiB): a shipped scenario is a few KiB and a plan
/// of the largest spline allowed (1000 control points) well under 1 MiB, so the limit only
/// stops inputs that are not what they claim to be.
pub const MAX_INPUT_BYTES: u64 = 64 * 1024 * 1024;

/// How long a FIFO, a character device or a socket may take to deliver its whole content.
pub const NON_REGULAR_TIMEOUT: Duration = Duration::from_secs(5);

/// Reads the UTF-8 text of the file at `path`; `what` names the file in errors (`"scenario
/// file"`, `"plan file"`).
///
/// A regular file larger than [`MAX_INPUT_BYTES`] is refused from its size alone; any other
/// file is read up to the limit plus one byte, so an endless source (`/dev/zero`) costs at most
/// the limit in memory. A non-regular file (FIFO, character device) is opened and read on a
/// helper thread and abandoned after [`NON_REGULAR_TIMEOUT`]: opening a FIFO blocks until a
/// writer appears, and std offers no timeout on `open` or `read`. The abandoned thread stays
/// blocked until the writer appears or the process ends; a command-line tool ends right after
/// the error.
///
/// Every error is a [`ScenarioError::Io`] that names the path, and the limit where one applies.
pub fn read_input_file(path: &Path, what: &str) -> Result<String, ScenarioError> {
    read_input_file_within(path, what, MAX_INPUT_BYTES)
}

/// [`read_input_file`] with `limit` bytes for a regular file instead of [`MAX_INPUT_BYTES`]
/// (a shard's results grow with its paths); a non-regular file is still read up to
/// [`MAX_INPUT_BYTES`], since no file that large arrives through a FIFO or a device.
pub fn read_input_file_within(path: &Path, what: &str, limit: u64) -> Result<String, ScenarioError> {
    let io = |message: String| ScenarioError::Io { path: path.display().to_string(), message };
    let metadata = std::fs::metadata(path).map_err(|error| io(error.to_string()))?;
    if metadata.is_dir() {
        return Err(io(format!("is a folder, not a {what}")));
    }
    let limit = if metadata.is_file() { limit } else { limit.min(MAX_INPUT_BYTES) };
    let bytes = if metadata.is_file() {
        if metadata.len() > limit {
            return Err(io(too_large(what, Some(metadata.len()), limit)));
        }
        let file = File::open(path).map_err(|error| io(error.to_string()))?;
        read_bounded(file, limit).map_err(io)?
    } else {
        read_non_regular(path, what, limit).map_err(io)?
    };
    let bytes = bytes.ok_or_else(|| io(too_large(what, None, limit)))?;
    String::from_utf8(bytes).map_err(|error| {
        io(format!("is not UTF-8 text (invalid byte at offset {}): a {what} is text", error.utf8_error().valid_up_to()))
    })
}

/// The message of a file over `limit`; `size` in bytes when known (a regular file).
fn too_large(what: &str, size: Option<u64>, limit: u64) -> String {
    let mib = limit as f64 / (1024.0 * 1024.0);
    let limit = format!("the {limit}-byte ({mib:.0} MiB) limit of a {what}");
    match size {
        Some(size) => format!("is {size} bytes, more than {limit}"),
        None => format!("holds more than {limit}"),
    }
}

/// Up to `limit` bytes of `file`; `None` when it has more.
fn read_bounded(file: File, limit: u64) -> Result<Option<Vec<u8>>, String> {
    let mut bytes = Vec::new();
    file.take(limit.saturating_add(1)).read_to_end(&mut bytes).map_err(|error| error.to_string())?;
    Ok((bytes.len() as u64 <= limit).then_some(bytes))
}

/// [`read_bounded`] of the file at `path`, opened and read on a helper thread that is given
/// [`NON_REGULAR_TIMEOUT`]; `what` names the file in the timeout message.
fn read_non_regular(path: &Path, what: &str, limit: u64) -> Result<Option<Vec<u8>>, String> {
    let (sender, receiver) = mpsc::channel();
    let owned = path.to_path_buf();
    std::thread::Builder::new()
        .name("flatsense-input".into())
        .spawn(move || {
            let read = File::open(&owned).map_err(|error| error.to_string()).and_then(|file| read_bounded(file, limit));
            // The receiver is gone after a timeout: nobody waits for this result any more.
            let _ = sender.send(read);
        })
        .map_err(|error| format!("cannot start a thread to read it: {error}"))?;
    match receiver.recv_timeout(NON_REGULAR_TIMEOUT) {
        Ok(read) => read,
        Err(_) => Err(format!(
            "is not a regular file and delivered no end of file within {} s (a FIFO or device?): \
             give a regular {what}",
            NON_REGULAR_TIMEOUT.as_secs()
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    fn temp_file(name: &str, bytes: &[u8]) -> PathBuf {
        let path = std::env::temp_dir().join(format!("flatsense-input-{}-{name}", std::process::id()));
        std::fs::write(&path, bytes).unwrap();
        path
    }

    #[test]
    fn reads_a_small_text_file() {
        let path = temp_file("small.toml", b"name = \"x\"\n");
        assert_eq!(read_input_file(&path, "scenario file").unwrap(), "name = \"x\"\n");
        std::fs::remove_file(path).unwrap();
    }

    #[test]
    fn refuses_binary_and_missing_files_naming_the_path() {
        let path = temp_file("binary.toml", &[b'a', 0xff, 0xfe]);
        let message = read_input_file(&path, "scenario file").unwrap_err().to_string();
        assert!(message.contains("binary.toml") && message.contains("offset 1"), "{message}");
        std::fs::remove_file(&path).unwrap();
        let message = read_input_file(&path, "scenario file").unwrap_err().to_string();
        assert!(message.contains("binary.toml"), "{message}");
        let folder = read_input_file(&std::env::temp_dir(), "plan file").unwrap_err().to_string();
        assert!(folder.contains("is a folder, not a plan file"), "{folder}");
    }

    #[test]
    fn an_endless_device_stops_at_the_limit() {
        let error = read_input_file(Path::new("/dev/zero"), "plan file").unwrap_err();
        let ScenarioError::Io { path, message } = error else { panic!("not an I/O error: {error}") };
        assert_eq!(path, "/dev/zero");
        assert_eq!(message, "holds more than the 67108864-byte (64 MiB) limit of a plan file");
    }

    #[test]
    fn a_sparse_file_over_the_limit_is_refused_by_its_size() {
        let path = temp_file("large.toml", b"");
        let file = std::fs::OpenOptions::new().write(true).open(&path).unwrap();
        file.set_len(MAX_INPUT_BYTES + 1).unwrap();
        let message = read_input_file(&path, "scenario file").unwrap_err().to_string();
        assert!(message.contains("67108865 bytes, more than the 67108864-byte (64 MiB) limit"), "{message}");
        std::fs::remove_file(path).unwrap();
    }
}
