//! Checked writes to stdout and stderr: nothing here panics.
//!
//! Data (`trace`'s JSON) goes through [`print`], which reports a closed pipe as
//! [`StdoutError::BrokenPipe`] (the binary treats it as success, as ripgrep does) and any
//! other failure, such as a full disk, as an error. Diagnostics go through [`note`], which is
//! best effort: a stderr that cannot be written never changes the outcome of a command.

use std::io::Write;

/// Standard output could not be written.
#[derive(Debug, thiserror::Error)]
pub enum StdoutError {
    /// The reader went away (`metarender trace … | head -c 10`): not a failure.
    #[error("standard output was closed")]
    BrokenPipe,
    /// Any other write error (a full disk).
    #[error("cannot write to standard output: {0}")]
    Io(std::io::Error),
}

/// Writes `line` and a newline to stdout, and flushes.
///
/// # Errors
/// [`StdoutError`] when stdout is closed or cannot be written.
pub fn print(line: &str) -> Result<(), StdoutError> {
    let mut out = std::io::stdout().lock();
    writeln!(out, "{line}")
        .and_then(|()| out.flush())
        .map_err(|e| match e.kind() {
            std::io::ErrorKind::BrokenPipe => StdoutError::BrokenPipe,
            _ => StdoutError::Io(e),
        })
}

/// Writes `line` and a newline to stderr, ignoring failure (diagnostics are best effort).
pub fn note(line: &str) {
    let _ = writeln!(std::io::stderr().lock(), "{line}");
}
