//! [`TextureError`]: why a texture could not be had, naming its file.

use std::io;
use std::path::{Path, PathBuf};

/// Why a texture could not be decoded.
///
/// Its `Display` is one line, `PATH: cause`, e.g. `tex/brick.png: no such file`. Errors are
/// [`Clone`] so the [`TextureCache`](crate::TextureCache) can return one failure for every
/// equal key that asked for it.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum TextureError {
    /// The file does not exist.
    #[error("{}: no such file", .path.display())]
    NotFound {
        /// The file asked for.
        path: PathBuf,
    },
    /// The file exists but could not be read (permissions, a directory, an I/O fault).
    #[error("{}: cannot read ({reason})", .path.display())]
    Unreadable {
        /// The file asked for.
        path: PathBuf,
        /// The operating system's reason.
        reason: String,
    },
    /// The file is not in a format this crate decodes (PNG, JPEG, TGA, BMP, Radiance HDR,
    /// OpenEXR), or uses a feature of one that the decoder does not support.
    #[error("{}: not a supported image ({reason})", .path.display())]
    Unsupported {
        /// The file asked for.
        path: PathBuf,
        /// What was found instead.
        reason: String,
    },
    /// The file claims a supported format but its data is damaged or truncated.
    #[error("{}: corrupt image ({reason})", .path.display())]
    Corrupt {
        /// The file asked for.
        path: PathBuf,
        /// The decoder's reason.
        reason: String,
    },
    /// The image has no texels (a width or height of zero), or the texel list does not match
    /// the stated size.
    #[error("{}: {reason}", .path.display())]
    BadSize {
        /// The file asked for (`<memory>` for [`Texture::try_from_rgba`](crate::Texture::try_from_rgba)).
        path: PathBuf,
        /// What is wrong with the size.
        reason: String,
    },
    /// The image is wider or taller than [`MAX_SIDE`](crate::MAX_SIDE) texels.
    #[error("{}: image too large ({width}x{height}; at most {} texels per side)", .path.display(), crate::MAX_SIDE)]
    TooLarge {
        /// The file asked for.
        path: PathBuf,
        /// The image's width in texels.
        width: u64,
        /// The image's height in texels.
        height: u64,
    },
}

impl TextureError {
    /// The file the error is about.
    pub fn path(&self) -> &Path {
        match self {
            Self::NotFound { path }
            | Self::Unreadable { path, .. }
            | Self::Unsupported { path, .. }
            | Self::Corrupt { path, .. }
            | Self::BadSize { path, .. }
            | Self::TooLarge { path, .. } => path,
        }
    }

    /// The error for a failed read of `path`.
    pub(crate) fn io(path: &Path, error: &io::Error) -> Self {
        match error.kind() {
            io::ErrorKind::NotFound => Self::NotFound {
                path: path.to_owned(),
            },
            _ => Self::Unreadable {
                path: path.to_owned(),
                reason: one_line(&error.to_string()),
            },
        }
    }

    /// A [`TextureError::Corrupt`] for `path`.
    pub(crate) fn corrupt(path: &Path, reason: impl std::fmt::Display) -> Self {
        Self::Corrupt {
            path: path.to_owned(),
            reason: one_line(&reason.to_string()),
        }
    }

    /// A [`TextureError::Unsupported`] for `path`.
    pub(crate) fn unsupported(path: &Path, reason: impl std::fmt::Display) -> Self {
        Self::Unsupported {
            path: path.to_owned(),
            reason: one_line(&reason.to_string()),
        }
    }

    /// The size check every image passes before its texels are allocated: both sides at least
    /// 1 and at most [`MAX_SIDE`](crate::MAX_SIDE).
    pub(crate) fn check_size(path: &Path, width: u64, height: u64) -> Result<(), Self> {
        if width == 0 || height == 0 {
            return Err(Self::BadSize {
                path: path.to_owned(),
                reason: format!("image has no texels ({width}x{height})"),
            });
        }
        if width > u64::from(crate::MAX_SIDE) || height > u64::from(crate::MAX_SIDE) {
            return Err(Self::TooLarge {
                path: path.to_owned(),
                width,
                height,
            });
        }
        Ok(())
    }
}

/// `text` with its line breaks turned into spaces, so that every message stays one line.
fn one_line(text: &str) -> String {
    text.split_whitespace().collect::<Vec<_>>().join(" ")
}
