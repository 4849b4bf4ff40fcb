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
    read_opened(path, file, len)
}

/// The first `len` bytes of `file`, opened from `path` by [`open_regular`].
fn read_opened(path: &Path, file: File, len: u64) -> Result<Vec<u8>, InputError> {
    let mut bytes = Vec::with_capacity(usize::try_from(len).unwrap_or(0));
    file.take(len)
        .read_to_end(&mut bytes)
        .map_err(|e| InputError::io(path, &e))?;
    Ok(bytes)
}

/// The largest text file (a scene or a manifest) read: 20,000 media take about 2 MB.
pub const MAX_TEXT_BYTES: u64 = 64 << 20;

/// The 1-based line and column of byte `at` of `text`, which is valid UTF-8 up to there.
fn line_col(text: &[u8], at: usize) -> (usize, usize) {
    let before = String::from_utf8_lossy(&text[..at]);
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

/// Reads a regular text file whole (a scene or a manifest). Refused before reading: a file
/// larger than [`MAX_TEXT_BYTES`], and a mesh given by mistake (a PLY header, or an OBJ
/// statement on the first line that is not blank or a comment). Refused at its line: text
/// that is not UTF-8, and a NUL byte.
///
/// # Errors
/// As [`read_bytes`], and [`InputError`] for each refusal above.
pub fn read_text(path: &Path) -> Result<String, InputError> {
    let (file, len) = open_regular(path)?;
    if len > MAX_TEXT_BYTES {
        return Err(InputError::new(
            path,
            format!(
                "is {}, more than the {} a scene or manifest may have \
                 (a mesh is named by an object's `file`)",
                crate::util::sys::bytes(len),
                crate::util::sys::bytes(MAX_TEXT_BYTES)
            ),
        ));
    }
    let bytes = read_opened(path, file, len)?;
    if let Some(kind) = mesh_kind(&bytes) {
        return Err(InputError::new(
            path,
            format!(
                "is {kind} mesh, not a scene or manifest: name it in an object, \
                 [[objects]] type = \"mesh\", file = \"{}\"",
                path.file_name()
                    .map_or(String::new(), |n| n.to_string_lossy().into_owned())
            ),
        ));
    }
    if let Some(at) = bytes.iter().position(|&b| b == 0) {
        return Err(InputError {
            path: path.to_owned(),
            position: Some(line_col(&bytes, at)),
            message: "a NUL byte: not a text file".into(),
            missing: false,
        });
    }
    String::from_utf8(bytes).map_err(|e| {
        let bytes = e.as_bytes();
        // `valid_up_to` ends on a character boundary, so the prefix decodes.
        let valid = e.utf8_error().valid_up_to();
        InputError {
            path: path.to_owned(),
            position: Some(line_col(bytes, valid)),
            message: format!("not valid UTF-8 (byte 0x{:02x})", bytes[valid]),
            missing: false,
        }
    })
}

/// "a PLY" or "an OBJ" when `bytes` start like one: a PLY's magic line, or an OBJ statement
/// (`v`, `vt`, `vn`, `f`, `o`, `g`, `mtllib`, `usemtl` and a blank) on the first line that is
/// neither blank nor a comment. No scene or manifest line looks like that: TOML needs `=` or `[`.
fn mesh_kind(bytes: &[u8]) -> Option<&'static str> {
    let bytes = bytes.strip_prefix(b"\xef\xbb\xbf").unwrap_or(bytes);
    if bytes.starts_with(b"ply\n") || bytes.starts_with(b"ply\r\n") {
        return Some("a PLY");
    }
    let first = bytes
        .split(|&b| b == b'\n')
        .take(1000)
        .map(<[u8]>::trim_ascii)
        .find(|l| !l.is_empty() && !l.starts_with(b"#"))?;
    let keyword = first.split(|b| b.is_ascii_whitespace()).next()?;
    let obj = [
        &b"v"[..],
        b"vt",
        b"vn",
        b"f",
        b"o",
        b"g",
        b"mtllib",
        b"usemtl",
    ];
    (obj.contains(&keyword) && first.len() > keyword.len() && !first.contains(&b'='))
        .then_some("an OBJ")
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
        // A mesh, a NUL and an oversized file given as the scene (issue 21, class 18).
        let dir = tempfile::tempdir().unwrap();
        let cases: [(&str, &[u8], &str); 4] = [
            (
                "m.obj",
                b"# exported\n\nv 0 0 0\nv 1 0 0\n",
                "m.obj: is an OBJ mesh, not a scene or manifest: name it in an object, [[objects]] type = \"mesh\", file = \"m.obj\"",
            ),
            (
                "m.ply",
                b"ply\nformat ascii 1.0\n",
                "m.ply: is a PLY mesh, not a scene or manifest",
            ),
            (
                "z.toml",
                b"[render]\nspp = 1\n\0\0\0",
                "z.toml:3:1: a NUL byte: not a text file",
            ),
            ("ok.toml", b"# v 1 2 3\nv = 1\n[render]\n", ""),
        ];
        for (name, bytes, want) in cases {
            let p = dir.path().join(name);
            std::fs::write(&p, bytes).unwrap();
            match read_text(&p) {
                Err(e) => assert!(
                    !want.is_empty() && e.to_string().contains(want),
                    "{name}: {e}"
                ),
                Ok(_) => assert!(want.is_empty(), "{name} was read"),
            }
        }
        // Refused from its size, before a byte is read (the file is sparse).
        let big = dir.path().join("big.toml");
        std::fs::File::create(&big)
            .unwrap()
            .set_len(100 << 20)
            .unwrap();
        let e = read_text(&big).unwrap_err().to_string();
        assert!(e.ends_with("big.toml: is 104.9 MB, more than the 67.1 MB a scene or manifest may have (a mesh is named by an object's `file`)"), "{e}");
        assert!(!read_text(Path::new("/dev/null")).unwrap_err().missing);
    }
}
