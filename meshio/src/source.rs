//! Mesh and material files as byte slices: regular files only, memory-mapped, never read past
//! the size the file had when it was opened.
//!
//! [`Source::open`] refuses devices, FIFOs, sockets and directories *before* opening them (so a
//! FIFO cannot block the loader), checks the opened handle again, and maps exactly the file's
//! length. The map is the only `unsafe` code of this crate.

use std::fs::{File, Metadata};
use std::path::{Path, PathBuf};

use memmap2::Mmap;

use crate::error::MeshError;

/// The bytes of one regular file, mapped read-only.
#[derive(Debug)]
pub struct Source {
    path: PathBuf,
    /// `None` for an empty file, which cannot be mapped.
    map: Option<Mmap>,
}

impl Source {
    /// Maps the regular file at `path`.
    ///
    /// # Errors
    /// [`MeshError::NotRegularFile`] for anything but a regular file (after following symbolic
    /// links), [`MeshError::Io`] when it cannot be inspected, opened or mapped.
    pub fn open(path: &Path) -> Result<Source, MeshError> {
        let io = |source| MeshError::Io {
            path: path.to_owned(),
            source,
        };
        // Inspect before opening: opening a FIFO for reading blocks until a writer appears.
        regular(path, &std::fs::metadata(path).map_err(io)?)?;
        let file = File::open(path).map_err(io)?;
        // Inspect the handle too: the path may have been replaced in between.
        let meta = file.metadata().map_err(io)?;
        regular(path, &meta)?;
        let map = if meta.len() == 0 {
            None
        } else {
            Some(map_file(&file).map_err(io)?)
        };
        Ok(Source {
            path: path.to_owned(),
            map,
        })
    }

    /// The file's bytes (exactly its length when opened).
    pub fn bytes(&self) -> &[u8] {
        self.map.as_deref().unwrap_or_default()
    }

    /// The path it was opened from, for error messages.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

/// What a file that is not a regular file is, for messages ("a directory", "a FIFO", …).
pub fn file_kind(t: std::fs::FileType) -> &'static str {
    use std::os::unix::fs::FileTypeExt;
    if t.is_dir() {
        "a directory"
    } else if t.is_char_device() {
        "a character device"
    } else if t.is_block_device() {
        "a block device"
    } else if t.is_fifo() {
        "a FIFO"
    } else if t.is_socket() {
        "a socket"
    } else {
        "not a regular file"
    }
}

/// Refuses whatever is not a regular file, naming what it is.
fn regular(path: &Path, meta: &Metadata) -> Result<(), MeshError> {
    if meta.file_type().is_file() {
        return Ok(());
    }
    Err(MeshError::NotRegularFile {
        path: path.to_owned(),
        kind: file_kind(meta.file_type()),
    })
}

/// Maps a regular, non-empty file read-only, for exactly its current length.
#[allow(unsafe_code)]
fn map_file(file: &File) -> std::io::Result<Mmap> {
    // SAFETY: memmap2 requires that the mapped file is not modified or truncated while the map
    // lives (truncation would turn reads of the lost pages into SIGBUS). We assume that mesh and
    // material files are not rewritten in place while a scene loads; the map lives only for the
    // duration of one parse, and `file` is a regular file (checked by the caller), so the map
    // covers exactly the bytes it had when opened.
    unsafe { Mmap::map(file) }
}
