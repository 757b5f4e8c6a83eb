//! Everything the tool writes: lines on stdout, and files and folders replaced atomically.
//!
//! Every file goes through [`atomic`] (a unique temporary file beside the target, flushed to
//! disk, renamed over it) and every experiment folder through [`folder`] (a unique temporary
//! folder beside it, renamed into place under an advisory lock). A target that exists and is
//! not what the tool would write (a device, a FIFO, a symbolic link, a folder where a file is
//! expected) is refused, never written through: replacing `/dev/null` or following a link out of
//! the output folder is worse than an error.

pub mod atomic;
pub mod folder;
mod stdout;

pub use atomic::{Staged, check_targets, commit, stage, write_file};
pub use folder::OutputFolder;
pub use stdout::line;
