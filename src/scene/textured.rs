//! The textured material model that MTL materials ([`super::mtl_material`]) and the TOML
//! format's `pbr` materials ([`super::pbr_material`]) are both mapped onto: the images they
//! read, loaded together through the loader's texture cache, and the parts of a
//! [`Material`] built from colours and channels of those images.
//!
//! - [`Textures`]: every image of some materials, decoded once (in parallel) per file,
//!   decoding and wrap mode, with the error of each that failed;
//! - [`emission`]: a colour (constant or image) made emitted radiance;
//! - [`metallic_roughness`]: the diffuse-plus-microfacet lobe of the metallic–roughness model
//!   ([`Scattering::Glossy`] with a metalness).

use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::Vec3;
use metarender_texture::{Encoding, Texture, TextureCache, TextureKey, Wrap};

use crate::render::material::{Emission, Scattering};
use crate::render::texture::{ColorTexture, ScalarTexture};

/// One image a material reads: the file as written, the folder it is relative to, and how it
/// is decoded.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub(super) struct Wanted {
    /// The folder `written` is relative to.
    pub dir: PathBuf,
    /// The file as the material names it.
    pub written: String,
    /// sRGB for colours, linear for data.
    pub encoding: Encoding,
    /// What texel indices outside the image read.
    pub wrap: Wrap,
}

/// The images of some materials, loaded together.
pub(super) struct Textures {
    loaded: HashMap<Wanted, Result<Arc<Texture>, String>>,
    /// The image files, found or (when missing) as written: inputs of the scene.
    pub files: Vec<PathBuf>,
}

impl Textures {
    /// Loads every image of `wanted` (each once) into `cache`; a file is found as
    /// [`metarender_texture::resolve`] finds it (`\` separators, any case).
    pub(super) fn load(
        cache: &mut TextureCache,
        wanted: impl IntoIterator<Item = Wanted>,
    ) -> Textures {
        let mut list: Vec<(Wanted, Option<TextureKey>)> = Vec::new();
        let mut seen = HashSet::new();
        for w in wanted {
            if !seen.insert(w.clone()) {
                continue;
            }
            let key = metarender_texture::resolve(&w.dir, &w.written).map(|path| TextureKey {
                path,
                encoding: w.encoding,
                wrap: w.wrap,
            });
            list.push((w, key));
        }
        let keys: Vec<TextureKey> = list.iter().filter_map(|(_, k)| k.clone()).collect();
        let files = list
            .iter()
            .map(|(w, k)| {
                k.as_ref()
                    .map_or_else(|| w.dir.join(&w.written), |k| k.path.clone())
            })
            .collect();
        let mut results = cache.load(&keys).into_iter();
        let loaded = list
            .into_iter()
            .map(|(w, key)| {
                let result = match key {
                    Some(_) => results
                        .next()
                        .unwrap_or_else(|| unreachable!("one result per key"))
                        .map_err(|e| e.to_string()),
                    None => Err(format!(
                        "{}: no such file",
                        w.dir.join(&w.written).display()
                    )),
                };
                (w, result)
            })
            .collect();
        Textures { loaded, files }
    }

    /// The texture of `w`, or why it could not be read.
    pub(super) fn get(&self, w: &Wanted) -> Result<Arc<Texture>, String> {
        match self.loaded.get(w) {
            Some(r) => r.clone(),
            None => unreachable!("every image was requested by load"),
        }
    }
}

/// `c` as emitted radiance (on the front side), none where it is a constant black.
pub(super) fn emission(c: ColorTexture) -> Option<Emission> {
    match c {
        ColorTexture::Constant(c) if c == Vec3::ZERO => None,
        ColorTexture::Constant(c) => Some(Emission::uniform(c, false)),
        ColorTexture::Image { map, scale } => Some(Emission {
            radiance: scale,
            two_sided: false,
            texture: Some(map),
        }),
    }
}

/// The metallic–roughness model: base colour `base`, dielectric reflectance `specular`
/// (0.04, a dielectric of index 1.5, where the format gives none), roughness r (microfacet
/// α = r²) and metalness m — diffuse `base`·(1 − m), lobe `specular`·(1 − m) + `base`·m.
pub(super) fn metallic_roughness(
    base: ColorTexture,
    specular: Option<ColorTexture>,
    roughness: ScalarTexture,
    metallic: Option<ScalarTexture>,
) -> Scattering {
    Scattering::Glossy {
        diffuse: base,
        specular: specular.unwrap_or(ColorTexture::Constant(Vec3::splat(0.04))),
        roughness,
        metallic,
    }
}

/// The folder of `file`, against which the paths it writes are resolved.
pub(super) fn dir_of(file: &Path) -> PathBuf {
    file.parent().unwrap_or(Path::new(".")).to_path_buf()
}
