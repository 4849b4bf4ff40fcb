//! Reading the files a scene names: only regular files, never more bytes than the file has.
//!
//! Every input (the scene, OBJ and MTL files, images) goes through here, so `/dev/zero`, a FIFO
//! or a directory is refused at once instead of being read until memory runs out, and text that
//! is not UTF-8 is reported at the line and column of its first bad byte.
//!
//! ```no_run
//! let text = metarender::util::input::read_text(std::path::Path::new("scene.toml"))?;
//! # Ok::<(), metarender::util::input::InputError>(())
//! ```

use metarender_meshio::source::file_kind;
use std::fs::File;
use std::io::Read;
use std::path::{Path, PathBuf};

/// An input file that cannot be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}{}: {message}", path.display(), position.map(|(l, c)| format!(":{l}:{c}")).unwrap_or_default())]
pub struct InputError {
    /// The file.
    pub path: PathBuf,
    /// 1-based line and column, for text that is not UTF-8.
    pub position: Option<(usize, usize)>,
    /// What is wrong.
    pub message: String,
    /// The file does not exist (callers may treat a missing optional file as absent).
    pub missing: bool,
}

impl InputError {
    fn new(path: &Path, message: impl Into<String>) -> InputError {
        InputError {
            path: path.to_owned(),
            position: None,
            message: message.into(),
            missing: false,
        }
    }

    fn io(path: &Path, e: &std::io::Error) -> InputError {
        InputError {
            missing: e.kind() == std::io::ErrorKind::NotFound,
            ..InputError::new(path, e.to_string())
        }
    }
}

/// Opens `path` for reading if it is a regular file (after following symlinks), with its size.
///
/// The type is checked on the opened file, so a file swapped after a check is still caught.
/// Opening a FIFO for reading would block until a writer appears, so the path is checked first.
///
/// # Errors
/// [`InputError`] for a missing or unreadable file, or one that is not a regular file.
pub fn open_regular(path: &Path) -> Result<(File, u64), InputError> {
    let io = |e: std::io::Error| InputError::io(path, &e);
    let meta = std::fs::metadata(path).map_err(io)?;
    if !meta.file_type().is_file() {
        return Err(InputError::new(
            path,
            format!("is {}, not a regular file", file_kind(meta.file_type())),
        ));
    }
    let file = File::open(path).map_err(io)?;
    let meta = file.metadata().map_err(io)?;
    if !meta.file_type().is_file() {
        return Err(InputError::new(
            path,
            format!("is {}, not a regular file", file_kind(meta.file_type())),
        ));
    }
    Ok((file, meta.len()))
}

/// Checks that `path` is a regular file, for inputs that another library opens itself.
///
/// # Errors
/// As [`open_regular`].
pub fn check_regular(path: &Path) -> Result<(), InputError> {
    open_regular(path).map(drop)
}

/// Reads a regular file whole, never more than the size it had when opened.
///
/// # Errors
/// As [`open_regular`], and any read error.
pub fn read_bytes(path: &Path) -> Result<Vec<u8>, InputError> {
    let (file, len) = open_regular(path)?;
    let mut bytes = Vec::with_capacity(usize::try_from(len).unwrap_or(0));
    file.take(len)
        .read_to_end(&mut bytes)
        .map_err(|e| InputError::io(path, &e))?;
    Ok(bytes)
}

/// Reads a regular text file whole; text that is not UTF-8 is an error at its first bad byte.
///
/// # Errors
/// As [`read_bytes`], and [`InputError`] with the line and column of the first byte that is
/// not UTF-8.
pub fn read_text(path: &Path) -> Result<String, InputError> {
    String::from_utf8(read_bytes(path)?).map_err(|e| {
        let bytes = e.as_bytes();
        let valid = e.utf8_error().valid_up_to();
        // `valid_up_to` ends on a character boundary, so the prefix decodes.
        let before = String::from_utf8_lossy(&bytes[..valid]);
        let line = before.matches('\n').count() + 1;
        let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
        InputError {
            path: path.to_owned(),
            position: Some((line, col)),
            message: format!("not valid UTF-8 (byte 0x{:02x})", bytes[valid]),
            missing: false,
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn device_directory_and_fifo_are_refused() {
        let e = read_text(Path::new("/dev/zero")).unwrap_err();
        assert_eq!(
            e.to_string(),
            "/dev/zero: is a character device, not a regular file"
        );
        let dir = tempfile::tempdir().unwrap();
        let e = read_bytes(dir.path()).unwrap_err();
        assert!(e.message.contains("is a directory"), "{e}");
        let fifo = dir.path().join("f");
        assert!(
            std::process::Command::new("mkfifo")
                .arg(&fifo)
                .status()
                .unwrap()
                .success()
        );
        let e = read_text(&fifo).unwrap_err();
        assert!(e.message.contains("is a FIFO"), "{e}");
    }

    #[test]
    fn first_bad_byte_is_located() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("s.toml");
        std::fs::write(&p, b"a = 1\n# caf\xe9 \xff\n").unwrap();
        let e = read_text(&p).unwrap_err();
        assert_eq!(e.position, Some((2, 6)));
        assert!(
            e.to_string().ends_with(":2:6: not valid UTF-8 (byte 0xe9)"),
            "{e}"
        );
    }

    #[test]
    fn missing_file_is_told_apart() {
        assert!(read_text(Path::new("/nonexistent/x")).unwrap_err().missing);
        assert!(!read_text(Path::new("/dev/null")).unwrap_err().missing);
    }
}
