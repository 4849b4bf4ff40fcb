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

/// Which extra channels (arbitrary output variables) the EXR gets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Aovs {
    /// `albedo.R/G/B`: the first non-specular surface's albedo (denoisers' guide).
    pub albedo: bool,
    /// `normal.X/Y/Z`: its world-space shading normal.
    pub normal: bool,
    /// `Z`: depth along the camera's view axis (0 where nothing was hit).
    pub depth: bool,
}

/// How the PNG preview maps linear radiance to [0, 1] before the sRGB curve.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ToneMap {
    /// Clip at 1 (what pbrt's `imgtool convert` does).
    #[default]
    Clamp,
    /// x / (1 + x) on each channel.
    Reinhard,
    /// Narkowicz's fit of the ACES filmic curve.
    Aces,
}

impl ToneMap {
    /// Maps one linear value.
    pub fn map(self, x: f32) -> f32 {
        let x = x.max(0.0);
        match self {
            ToneMap::Clamp => x.min(1.0),
            ToneMap::Reinhard => x / (1.0 + x),
            ToneMap::Aces => {
                let (a, b, c, d, e) = (2.51, 0.03, 2.43, 0.59, 0.14);
                ((x * (a * x + b)) / (x * (c * x + d) + e)).clamp(0.0, 1.0)
            }
        }
    }
}

/// A width × height RGB image in linear radiance, with optional extra channels.
#[derive(Debug, Clone, PartialEq)]
pub struct Film {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Row-major pixels, top row first.
    pub pixels: Vec<Vec3>,
    /// Albedo per pixel (when enabled).
    pub albedo: Option<Vec<Vec3>>,
    /// Normal per pixel (when enabled).
    pub normal: Option<Vec<Vec3>>,
    /// Depth per pixel (when enabled).
    pub depth: Option<Vec<f32>>,
}

impl Film {
    /// A black image with the extra channels `aovs`.
    pub fn new(width: u32, height: u32) -> Film {
        Film::with_aovs(width, height, Aovs::default())
    }

    /// A black image with the extra channels `aovs`.
    pub fn with_aovs(width: u32, height: u32, aovs: Aovs) -> Film {
        let n = width as usize * height as usize;
        Film {
            width,
            height,
            pixels: vec![Vec3::ZERO; n],
            albedo: aovs.albedo.then(|| vec![Vec3::ZERO; n]),
            normal: aovs.normal.then(|| vec![Vec3::ZERO; n]),
            depth: aovs.depth.then(|| vec![0.0; n]),
        }
    }

    /// Pixel (x, y).
    pub fn get(&self, x: u32, y: u32) -> Vec3 {
        self.pixels[(y * self.width + x) as usize]
    }

    /// Writes a 32-bit float EXR (`R`, `G`, `B` and any extra channels) to `path`, through a
    /// temporary file in the same directory renamed into place, so a failure never leaves a
    /// partial file.
    ///
    /// # Errors
    /// [`WriteError`] when the directory is not writable or encoding fails.
    pub fn write_exr(&self, path: &Path) -> Result<(), WriteError> {
        use exr::prelude::*;
        let (w, h) = (self.width as usize, self.height as usize);
        let mut channels: Vec<AnyChannel<FlatSamples>> = Vec::new();
        let mut rgb = |prefix: &str, names: [&str; 3], data: &[Vec3]| {
            for (c, n) in names.iter().enumerate() {
                channels.push(AnyChannel::new(
                    format!("{prefix}{n}").as_str(),
                    FlatSamples::F32(data.iter().map(|p| p[c]).collect()),
                ));
            }
        };
        rgb("", ["R", "G", "B"], &self.pixels);
        if let Some(a) = &self.albedo {
            rgb("albedo.", ["R", "G", "B"], a);
        }
        if let Some(n) = &self.normal {
            rgb("normal.", ["X", "Y", "Z"], n);
        }
        if let Some(z) = &self.depth {
            channels.push(AnyChannel::new("Z", FlatSamples::F32(z.clone())));
        }
        let layer = Layer::new(
            (w, h),
            LayerAttributes::named("metarender"),
            Encoding::FAST_LOSSLESS,
            AnyChannels::sort(channels.into()),
        );
        let image = Image::from_layer(layer);
        write_atomically(path, |file| {
            image
                .write()
                .non_parallel()
                .to_buffered(file)
                .map_err(|e| e.to_string())
        })
    }

    /// Writes an 8-bit sRGB PNG preview: scaled by 2^`exposure`, tone mapped, then the sRGB
    /// curve.
    ///
    /// # Errors
    /// [`WriteError`] when the directory is not writable or encoding fails.
    pub fn write_png(
        &self,
        path: &Path,
        tonemap: ToneMap,
        exposure: f32,
    ) -> Result<(), WriteError> {
        let scale = exposure.exp2();
        let bytes: Vec<u8> = self
            .pixels
            .iter()
            .flat_map(|p| p.to_array())
            .map(|c| (255.0 * srgb_encode(tonemap.map(c * scale)) + 0.5) as u8)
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
