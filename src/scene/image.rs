//! Environment images: OpenEXR, Radiance HDR, PNG, JPEG and the other formats of the texture
//! decoder (`metarender-texture`), as equirectangular radiance in linear RGB.

use std::path::Path;

use glam::Vec3;
use metarender_texture::{Encoding, Wrap};

use crate::render::light::EnvImage;

/// Reads an image file as an equirectangular environment image (8-bit formats are sRGB,
/// HDR and EXR linear).
///
/// # Errors
/// A message naming the file for an unreadable file, a file that is not an image of a known
/// format, or one with non-finite or negative pixels.
pub fn read_env(path: &Path) -> Result<EnvImage, String> {
    crate::util::input::check_regular(path)
        .map_err(|e| format!("{}: {}", path.display(), e.message))?;
    let texture = metarender_texture::decode(path, Encoding::Srgb, Wrap::Repeat)
        .map_err(|e| e.to_string())?;
    let (width, height) = (texture.width() as usize, texture.height() as usize);
    let pixels: Vec<Vec3> = (0..width * height)
        .map(|i| {
            texture
                .texel(0, (i % width) as i64, (i / width) as i64)
                .truncate()
        })
        .collect();
    if let Some(i) = pixels
        .iter()
        .position(|p| !p.is_finite() || p.min_element() < 0.0)
    {
        return Err(format!(
            "{}: pixel ({}, {}) is negative or not finite",
            path.display(),
            i % width,
            i / width
        ));
    }
    Ok(EnvImage {
        width,
        height,
        pixels,
    })
}
