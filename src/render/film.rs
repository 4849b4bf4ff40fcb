//! The film: an RGB float image, written as EXR (with an sRGB PNG preview), atomically.

use std::io::Write;
use std::path::{Path, PathBuf};

use glam::Vec3;

/// Why an image could not be written.
#[derive(Debug, thiserror::Error)]
#[error("{}: {message}", path.display())]
pub struct WriteError {
    /// The file that was to be written.
    pub path: PathBuf,
    /// What went wrong.
    pub message: String,
}

/// A width × height RGB image in linear radiance.
#[derive(Debug, Clone, PartialEq)]
pub struct Film {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Row-major pixels, top row first.
    pub pixels: Vec<Vec3>,
}

impl Film {
    /// A black image.
    pub fn new(width: u32, height: u32) -> Film {
        Film {
            width,
            height,
            pixels: vec![Vec3::ZERO; width as usize * height as usize],
        }
    }

    /// Pixel (x, y).
    pub fn get(&self, x: u32, y: u32) -> Vec3 {
        self.pixels[(y * self.width + x) as usize]
    }

    /// Writes a 32-bit float RGB EXR to `path` (through a temporary file in the same directory,
    /// renamed into place, so a failure never leaves a partial file).
    ///
    /// # Errors
    /// [`WriteError`] when the directory is not writable or encoding fails.
    pub fn write_exr(&self, path: &Path) -> Result<(), WriteError> {
        use exr::prelude::*;
        let (w, h) = (self.width as usize, self.height as usize);
        let image = Image::from_channels(
            (w, h),
            SpecificChannels::rgb(|Vec2(x, y): Vec2<usize>| {
                let p = self.pixels[y * w + x];
                (p.x, p.y, p.z)
            }),
        );
        write_atomically(path, |file| {
            image
                .write()
                .non_parallel()
                .to_buffered(file)
                .map_err(|e| e.to_string())
        })
    }

    /// Writes an 8-bit sRGB PNG preview (values clamped to [0, 1], then the sRGB curve).
    ///
    /// # Errors
    /// [`WriteError`] when the directory is not writable or encoding fails.
    pub fn write_png(&self, path: &Path) -> Result<(), WriteError> {
        let bytes: Vec<u8> = self
            .pixels
            .iter()
            .flat_map(|p| p.to_array())
            .map(|c| (255.0 * srgb_encode(c.clamp(0.0, 1.0)) + 0.5) as u8)
            .collect();
        write_atomically(path, |file| {
            let mut enc = png::Encoder::new(file, self.width, self.height);
            enc.set_color(png::ColorType::Rgb);
            enc.set_depth(png::BitDepth::Eight);
            let mut w = enc.write_header().map_err(|e| e.to_string())?;
            w.write_image_data(&bytes).map_err(|e| e.to_string())?;
            w.finish().map_err(|e| e.to_string())
        })
    }
}

/// The sRGB transfer curve.
pub fn srgb_encode(c: f32) -> f32 {
    if c <= 0.003_130_8 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

/// Runs `write` on a temporary file beside `path` and renames it onto `path` on success.
fn write_atomically(
    path: &Path,
    write: impl FnOnce(&mut std::io::BufWriter<&std::fs::File>) -> Result<(), String>,
) -> Result<(), WriteError> {
    let err = |message: String| WriteError {
        path: path.to_owned(),
        message,
    };
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let tmp = tempfile::Builder::new()
        .prefix(".metarender-")
        .suffix(".tmp")
        .permissions(std::os::unix::fs::PermissionsExt::from_mode(0o644))
        .tempfile_in(dir)
        .map_err(|e| err(format!("cannot write here: {e}")))?;
    {
        let mut buf = std::io::BufWriter::new(tmp.as_file());
        write(&mut buf).map_err(err)?;
        buf.flush().map_err(|e| err(e.to_string()))?;
    }
    tmp.persist(path).map_err(|e| err(e.error.to_string()))?;
    Ok(())
}
