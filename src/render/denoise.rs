//! A denoised preview of the final image: Intel Open Image Denoise's `RT` filter (a U-Net
//! trained on path-traced images; Áfra, "Intel Open Image Denoise", 2019–2025), guided by the
//! film's albedo and normal AOVs, which separate texture and geometry edges from noise.
//!
//! The result is biased (a learned filter has no variance/bias guarantee), so it is only ever
//! written as an extra layer beside the unbiased image, never in its place. It is least to be
//! trusted where the guides do not explain the image: caustics seen through a lens or a
//! metamaterial (the albedo and normal are those of the first non-specular surface, which the
//! caustic's light does not share) and the edges of a cloak (docs/design.md).
//!
//! The library is optional: without the cargo feature `denoise` (which needs the library that
//! scripts/setup.sh puts in `.deps/oidn`), [`denoise`] refuses with [`DenoiseError::Unavailable`].

use glam::Vec3;

use crate::render::film::Film;

/// Whether this build can denoise (the cargo feature `denoise`).
pub const AVAILABLE: bool = cfg!(feature = "denoise");

/// Why an image could not be denoised.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DenoiseError {
    /// The build lacks Open Image Denoise.
    #[error(
        "--denoise needs Intel Open Image Denoise, which this build lacks: run scripts/setup.sh, \
         then build with `--features denoise`"
    )]
    Unavailable,
    /// The film lacks a guide.
    #[error("the film has no {0} AOV, which the denoiser needs as a guide")]
    MissingGuide(&'static str),
    /// The library failed (no CPU device, out of memory, …), or gave non-finite pixels.
    #[error("Open Image Denoise: {0}")]
    Library(String),
}

/// Denoises `film`'s radiance with its albedo and normal AOVs as guides: one linear-radiance
/// RGB value per pixel, in the film's order.
///
/// # Errors
/// [`DenoiseError::MissingGuide`] when the film lacks the albedo or normal AOV,
/// [`DenoiseError::Unavailable`] in a build without the feature `denoise`, and
/// [`DenoiseError::Library`] when the library fails or returns a non-finite value.
pub fn denoise(film: &Film) -> Result<Vec<Vec3>, DenoiseError> {
    let albedo = film
        .albedo
        .as_deref()
        .ok_or(DenoiseError::MissingGuide("albedo"))?;
    let normal = film
        .normal
        .as_deref()
        .ok_or(DenoiseError::MissingGuide("normal"))?;
    // OIDN's HDR mode takes non-negative linear values; albedo in [0, 1].
    let flat = |v: &[Vec3], f: fn(Vec3) -> Vec3| -> Vec<f32> {
        v.iter().flat_map(|&p| f(p).to_array()).collect()
    };
    let color = flat(&film.pixels, |p| p.max(Vec3::ZERO));
    let albedo = flat(albedo, |a| a.clamp(Vec3::ZERO, Vec3::ONE));
    let normal = flat(normal, |n| n);
    let out = filter(
        (film.width as usize, film.height as usize),
        &color,
        &albedo,
        &normal,
    )?;
    if out.iter().any(|x| !x.is_finite()) {
        return Err(DenoiseError::Library(
            "the denoised image has non-finite values".into(),
        ));
    }
    Ok(out.chunks_exact(3).map(Vec3::from_slice).collect())
}

/// Runs the `RT` filter on the CPU device (HDR colour, noisy guides: `cleanAux` off).
#[cfg(feature = "denoise")]
fn filter(
    (width, height): (usize, usize),
    color: &[f32],
    albedo: &[f32],
    normal: &[f32],
) -> Result<Vec<f32>, DenoiseError> {
    let err = |e: oidn::Error| DenoiseError::Library(e.to_string());
    let device = oidn::Device::cpu().map_err(err)?;
    let albedo = device.create_buffer(albedo).map_err(err)?;
    let normal = device.create_buffer(normal).map_err(err)?;
    let mut out = vec![0.0; color.len()];
    oidn::RayTracing::try_new(&device)
        .map_err(err)?
        .hdr(true)
        .clean_aux(false)
        .image_dimensions(width, height)
        .albedo_normal_buffer(albedo, normal)
        .map_err(err)?
        .filter(color, &mut out)
        .map_err(err)?;
    Ok(out)
}

/// Without the library: refused.
#[cfg(not(feature = "denoise"))]
fn filter(
    _dims: (usize, usize),
    _color: &[f32],
    _albedo: &[f32],
    _normal: &[f32],
) -> Result<Vec<f32>, DenoiseError> {
    Err(DenoiseError::Unavailable)
}
