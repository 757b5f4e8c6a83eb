//! Printing to stdout without panicking when the reader goes away (`flatsense ... | head`).

use std::fmt::Arguments;
use std::io::{ErrorKind, Write};

/// Writes one line to stdout; a closed pipe ends the process quietly (exit code 0), as Unix
/// tools do; any other write error ends it with code 2.
pub fn line(args: Arguments<'_>) {
    let mut out = std::io::stdout().lock();
    if let Err(e) = writeln!(out, "{args}") {
        if e.kind() == ErrorKind::BrokenPipe {
            std::process::exit(0);
        }
        eprintln!("error: cannot write to stdout: {e}");
        std::process::exit(2);
    }
}

/// `println!` that never panics (see [`line`]).
#[macro_export]
macro_rules! outln {
    () => { $crate::output::line(format_args!("")) };
    ($($arg:tt)*) => { $crate::output::line(format_args!($($arg)*)) };
}
