//! Environment images read from OpenEXR files.

use std::path::Path;

use glam::Vec3;

use crate::render::light::EnvImage;

/// Reads the first RGB layer of an EXR as an equirectangular environment image.
///
/// # Errors
/// A message for an unreadable file, a file that is not an EXR, one without R, G and B
/// channels, or one with non-finite or negative pixels.
pub fn read_env_exr(path: &Path) -> Result<EnvImage, String> {
    use exr::prelude::*;
    // exr opens the file itself: refuse devices, FIFOs and directories first.
    crate::util::input::check_regular(path).map_err(|e| e.message)?;
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .rgb_channels(
            |size, _| (size.width(), vec![Vec3::ZERO; size.area()]),
            |(w, px): &mut (usize, Vec<Vec3>), pos, (r, g, b): (f32, f32, f32)| {
                px[pos.y() * *w + pos.x()] = Vec3::new(r, g, b);
            },
        )
        .first_valid_layer()
        .all_attributes()
        .from_file(path)
        .map_err(|e| format!("not a readable RGB OpenEXR image: {e}"))?;
    let layer = &image.layer_data;
    let (width, height) = (layer.size.width(), layer.size.height());
    let pixels = layer.channel_data.pixels.1.clone();
    if width == 0 || height == 0 {
        return Err("image is empty".into());
    }
    if let Some(i) = pixels
        .iter()
        .position(|p| !p.is_finite() || p.min_element() < 0.0)
    {
        return Err(format!(
            "pixel ({}, {}) is negative or not finite",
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
