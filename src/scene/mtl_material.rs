//! MTL materials as scene materials: the mapping of `docs/scene-format.md` ("Materials from
//! MTL files"), key by key, with the textures they name.
//!
//! - `Kd`/`map_Kd` → the diffuse albedo (`Kd` × the map; `Kd` is 1 beside a map, 0.5 grey
//!   without either).
//! - `Ks`/`map_Ks` with `Ns` → a glossy lobe of that reflectance ([`Scattering::Glossy`]),
//!   microfacet α = √(2 / (Ns + 2)) (the Phong–Beckmann correspondence of Walter et al. 2007,
//!   "Microfacet models for refraction through rough surfaces", §5.2; Ns = 0 is α = 1).
//! - `Pr`/`map_Pr`, `Pm`/`map_Pm` (the PBR extension) → the same lobe in the metallic–roughness
//!   model: α = `Pr`², metalness `Pm`, dielectric reflectance `Ks` or else 0.04.
//! - `illum` 6 or 7 (refraction) → glass of index `Ni` (1.5 when missing or ≤ 1); `illum` 4
//!   or 9, or a `Tf` that is neither white nor black → a thin glass sheet of index `Ni`.
//!   White `Tf` is what many exporters write on every opaque material and is read as unset.
//! - `d` < 1 (or `Tr` > 0), `map_d` → alpha: a cut-out where the map is 0, a hit kept with
//!   probability `d` × map between. A map with an alpha channel is read by its alpha, else by
//!   its luminance (`-imfchan` chooses otherwise). `d 0` without a `map_d` is read as opaque,
//!   with a warning: exporters write it for "unset", and a material nobody can see is never
//!   meant. Glass ignores `d`.
//! - `Ke`/`map_Ke` → emission (`Ke` × the map); the material is then a light.
//! - `map_bump`/`bump` (with `-bm`) → a bump map; `norm` → a tangent-space normal map.
//! - `-clamp on` → the clamp wrap mode; `-s`/`-o` → scale and offset of (u, v).
//!
//! Colour maps are decoded as sRGB, data maps (alpha, bump, normal, roughness, metalness) as
//! linear. A map that cannot be found or read is one located warning and a magenta
//! checkerboard where it would show.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::{Vec2, Vec3};
use metarender_meshio::{Material as MtlMaterial, TextureMap};
use metarender_texture::{Encoding, Texture, TextureCache, Wrap};

use super::textured::{self, Textures, Wanted};
use crate::render::bump::NormalMap;
use crate::render::material::{Material, Scattering};
use crate::render::texture::{Channel, ColorTexture, ImageMap, ScalarTexture, UvMap};

/// The MTL statements that name a texture, with how each is decoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Slot {
    Diffuse,
    Specular,
    Emission,
    Alpha,
    Bump,
    Normal,
    Roughness,
    Metallic,
}

impl Slot {
    const ALL: [Slot; 8] = [
        Slot::Diffuse,
        Slot::Specular,
        Slot::Emission,
        Slot::Alpha,
        Slot::Bump,
        Slot::Normal,
        Slot::Roughness,
        Slot::Metallic,
    ];

    fn keyword(self) -> &'static str {
        match self {
            Slot::Diffuse => "map_Kd",
            Slot::Specular => "map_Ks",
            Slot::Emission => "map_Ke",
            Slot::Alpha => "map_d",
            Slot::Bump => "map_bump",
            Slot::Normal => "norm",
            Slot::Roughness => "map_Pr",
            Slot::Metallic => "map_Pm",
        }
    }

    fn encoding(self) -> Encoding {
        match self {
            Slot::Diffuse | Slot::Specular | Slot::Emission => Encoding::Srgb,
            _ => Encoding::Linear,
        }
    }

    fn map(self, m: &MtlMaterial) -> Option<&TextureMap> {
        match self {
            Slot::Diffuse => m.diffuse_texture.as_ref(),
            Slot::Specular => m.specular_texture.as_ref(),
            Slot::Emission => m.emission_texture.as_ref(),
            Slot::Alpha => m.alpha_texture.as_ref(),
            Slot::Bump => m.bump_texture.as_ref(),
            Slot::Normal => m.normal_texture.as_ref(),
            Slot::Roughness => m.roughness_texture.as_ref(),
            Slot::Metallic => m.metallic_texture.as_ref(),
        }
    }
}

/// One MTL material with the file that defined it.
#[derive(Debug, Clone, Copy)]
pub(super) struct Defined<'a> {
    /// The definition.
    pub material: &'a MtlMaterial,
    /// The MTL file (texture paths are relative to its folder).
    pub file: &'a Path,
}

impl Defined<'_> {
    /// `file:line: material "name": ` for messages.
    fn at(&self) -> String {
        format!(
            "{}:{}: material {:?}",
            self.file.display(),
            self.material.line,
            self.material.name
        )
    }
}

/// The textures of some MTL materials, loaded together (in parallel, through the loader's
/// cache).
pub(super) struct MtlTextures(Textures);

impl MtlTextures {
    /// Loads every texture `materials` name into `cache`.
    pub(super) fn load(cache: &mut TextureCache, materials: &[Defined<'_>]) -> MtlTextures {
        let wanted = materials.iter().flat_map(|d| {
            Slot::ALL
                .into_iter()
                .filter_map(|slot| slot.map(d.material).map(|map| wanted(d, slot, map)))
        });
        MtlTextures(Textures::load(cache, wanted))
    }

    /// The image files, found or (when missing) as written: inputs of the scene.
    pub(super) fn files(&self) -> &[PathBuf] {
        &self.0.files
    }

    /// The texture of `slot`'s map, or the placeholder (and a warning) when it failed.
    fn get(
        &self,
        d: &Defined<'_>,
        slot: Slot,
        map: &TextureMap,
        warnings: &mut Vec<String>,
    ) -> Arc<Texture> {
        self.0.get(&wanted(d, slot, map)).unwrap_or_else(|e| {
            warnings.push(format!(
                "{}: {} {:?}: {e}; shown as a magenta checkerboard",
                d.at(),
                slot.keyword(),
                map.path
            ));
            metarender_texture::placeholder()
        })
    }
}

/// The image `map` names, read for `slot`, in the folder of `d`'s file.
fn wanted(d: &Defined<'_>, slot: Slot, map: &TextureMap) -> Wanted {
    Wanted {
        dir: textured::dir_of(d.file),
        written: map.path.clone(),
        encoding: slot.encoding(),
        wrap: if map.clamp { Wrap::Clamp } else { Wrap::Repeat },
    }
}

/// The image of `map` with its `-s`/`-o` coordinate map.
fn image(texture: Arc<Texture>, map: &TextureMap) -> ImageMap {
    ImageMap {
        texture,
        uv: UvMap::scale_offset(
            Vec2::new(map.scale[0], map.scale[1]),
            Vec2::new(map.offset[0], map.offset[1]),
        ),
    }
}

/// The channel `-imfchan` names, else alpha for an image with one, else `default`.
fn channel(map: &TextureMap, texture: &Texture, default: Channel) -> Channel {
    match map.channel {
        Some(b'r') => Channel::R,
        Some(b'g') => Channel::G,
        Some(b'b') => Channel::B,
        Some(b'm') | Some(b'l') | Some(b'z') => Channel::Luminance,
        _ if texture.has_alpha() => Channel::A,
        _ => default,
    }
}

/// The scene material of MTL material `d` (see the module documentation), appending a located
/// warning for each value it had to read otherwise than written.
pub(super) fn material(
    d: &Defined<'_>,
    textures: &MtlTextures,
    warnings: &mut Vec<String>,
) -> Material {
    let m = d.material;
    let color = |slot: Slot, factor: Option<[f32; 3]>, warnings: &mut Vec<String>| {
        let factor = factor.map(Vec3::from);
        match slot.map(m) {
            Some(map) => Some(ColorTexture::Image {
                map: image(textures.get(d, slot, map, warnings), map),
                scale: factor.unwrap_or(Vec3::ONE),
            }),
            None => factor.map(ColorTexture::Constant),
        }
    };
    let scalar = |slot: Slot, factor: Option<f32>, warnings: &mut Vec<String>| match slot.map(m) {
        Some(map) => {
            let texture = textures.get(d, slot, map, warnings);
            let channel = channel(map, &texture, Channel::R);
            Some(ScalarTexture::Image {
                map: image(texture, map),
                channel,
                scale: factor.unwrap_or(1.0),
            })
        }
        None => factor.map(ScalarTexture::Constant),
    };
    let diffuse = color(Slot::Diffuse, m.diffuse, warnings)
        .unwrap_or(ColorTexture::Constant(Vec3::splat(0.5)));
    let specular = color(Slot::Specular, m.specular, warnings)
        .filter(|s| !matches!(s, ColorTexture::Constant(c) if *c == Vec3::ZERO));
    let pbr = m.roughness.is_some()
        || m.metallic.is_some()
        || m.roughness_texture.is_some()
        || m.metallic_texture.is_some();
    let eta = match m.index_of_refraction {
        Some(n) if n > 1.0 => n,
        _ => 1.5,
    };
    let tf = m.transmission.map(Vec3::from);
    let tinted = tf.is_some_and(|t| t != Vec3::ONE && t != Vec3::ZERO);
    let scattering = match m.illumination {
        Some(6 | 7) => Scattering::Dielectric { eta, fresnel: true },
        Some(4 | 9) => Scattering::ThinDielectric { eta },
        _ if tinted => Scattering::ThinDielectric { eta },
        _ if pbr => textured::metallic_roughness(
            diffuse,
            specular,
            scalar(Slot::Roughness, m.roughness, warnings).unwrap_or(ScalarTexture::Constant(1.0)),
            scalar(Slot::Metallic, m.metallic, warnings),
        ),
        _ => match specular {
            Some(specular) => Scattering::Glossy {
                diffuse,
                specular,
                // r = α^½ with α = √(2 / (Ns + 2)).
                roughness: ScalarTexture::Constant(
                    (2.0 / (m.shininess.unwrap_or(0.0).max(0.0) + 2.0)).powf(0.25),
                ),
                metallic: None,
            },
            None => Scattering::Diffuse {
                reflectance: diffuse,
            },
        },
    };
    let glass = matches!(
        scattering,
        Scattering::Dielectric { .. } | Scattering::ThinDielectric { .. }
    );
    let emission = color(Slot::Emission, m.emission, warnings).and_then(textured::emission);
    let alpha = if glass {
        None
    } else {
        alpha(d, textures, m.dissolve, warnings)
    };
    let normal_map = match (&m.normal_texture, &m.bump_texture) {
        (Some(map), _) => Some(NormalMap::Normal {
            map: image(textures.get(d, Slot::Normal, map, warnings), map),
            scale: 1.0,
        }),
        (None, Some(map)) => {
            let texture = textures.get(d, Slot::Bump, map, warnings);
            let channel = channel(map, &texture, Channel::Luminance);
            Some(NormalMap::Bump {
                height: ScalarTexture::Image {
                    map: image(texture, map),
                    channel: if channel == Channel::A {
                        Channel::Luminance
                    } else {
                        channel
                    },
                    scale: 1.0,
                },
                scale: map.bump_multiplier,
                per_texel: true,
            })
        }
        (None, None) => None,
    };
    Material {
        scattering,
        emission,
        alpha,
        normal_map,
        mix: None,
    }
}

/// The alpha of `d`: `d` × `map_d`, none when fully opaque; `d 0` without a map is opaque.
fn alpha(
    d: &Defined<'_>,
    textures: &MtlTextures,
    dissolve: Option<f32>,
    warnings: &mut Vec<String>,
) -> Option<ScalarTexture> {
    let m = d.material;
    let factor = match (dissolve, &m.alpha_texture) {
        (Some(x), None) if x <= 0.0 => {
            warnings.push(format!(
                "{}: `d 0` (fully transparent) without a `map_d` is read as opaque, as exporters mean it",
                d.at()
            ));
            1.0
        }
        (Some(x), _) => x.clamp(0.0, 1.0),
        (None, _) => 1.0,
    };
    match &m.alpha_texture {
        Some(map) => {
            let texture = textures.get(d, Slot::Alpha, map, warnings);
            let channel = channel(map, &texture, Channel::Luminance);
            Some(ScalarTexture::Image {
                map: image(texture, map),
                channel,
                scale: factor,
            })
        }
        None => (factor < 1.0).then_some(ScalarTexture::Constant(factor)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::bsdf::Bsdf;
    use crate::render::texture::TexCoord;

    /// Maps `m` (defined in `dir/m.mtl`) with its textures loaded from `dir`.
    fn map(m: &MtlMaterial, dir: &Path) -> (Material, Vec<String>) {
        let file = dir.join("m.mtl");
        let d = Defined {
            material: m,
            file: &file,
        };
        let textures = MtlTextures::load(&mut TextureCache::default(), &[d]);
        let mut warnings = Vec::new();
        (material(&d, &textures, &mut warnings), warnings)
    }

    fn plain(m: MtlMaterial) -> Material {
        let (material, warnings) = map(&m, Path::new("."));
        assert!(warnings.is_empty(), "{warnings:?}");
        material
    }

    fn named() -> MtlMaterial {
        MtlMaterial {
            name: "m".into(),
            line: 3,
            ..MtlMaterial::default()
        }
    }

    /// A 2×1 sRGB PNG (texels `a`, `b`, RGBA 8-bit) in a fresh directory.
    fn png(name: &str, a: [u8; 4], b: [u8; 4]) -> tempfile::TempDir {
        let dir = tempfile::tempdir().unwrap();
        let file = std::fs::File::create(dir.path().join(name)).unwrap();
        let mut enc = png::Encoder::new(std::io::BufWriter::new(file), 2, 1);
        enc.set_color(png::ColorType::Rgba);
        enc.set_depth(png::BitDepth::Eight);
        let mut w = enc.write_header().unwrap();
        w.write_image_data(&[a, b].concat()).unwrap();
        dir
    }

    fn srgb(c: u8) -> f32 {
        let c = f32::from(c) / 255.0;
        if c <= 0.04045 {
            c / 12.92
        } else {
            ((c + 0.055) / 1.055).powf(2.4)
        }
    }

    const LEFT: TexCoord = TexCoord {
        uv: Vec2::new(0.25, 0.5),
        footprint: 0.0,
    };

    #[test]
    fn kd_is_the_diffuse_albedo_and_its_default_is_grey() {
        let m = plain(MtlMaterial {
            diffuse: Some([0.8, 0.1, 0.2]),
            ..named()
        });
        assert_eq!(
            m.scattering,
            Scattering::Diffuse {
                reflectance: ColorTexture::Constant(Vec3::new(0.8, 0.1, 0.2))
            }
        );
        let grey = plain(named());
        assert_eq!(grey.bsdf(&LEFT).unwrap().albedo(), Vec3::splat(0.5));
    }

    #[test]
    fn map_kd_times_kd_decoded_as_srgb() {
        let dir = png("a b.png", [200, 100, 50, 255], [0, 0, 0, 255]);
        let (m, warnings) = map(
            &MtlMaterial {
                diffuse: Some([0.5, 1.0, 1.0]),
                diffuse_texture: Some(TextureMap::new("a b.png")),
                ..named()
            },
            dir.path(),
        );
        assert!(warnings.is_empty(), "{warnings:?}");
        let albedo = m.bsdf(&LEFT).unwrap().albedo();
        let want = Vec3::new(0.5 * srgb(200), srgb(100), srgb(50));
        assert!(
            (albedo - want).abs().max_element() < 1e-5,
            "{albedo} vs {want}"
        );
        // Without `Kd` the factor is 1.
        let (m, _) = map(
            &MtlMaterial {
                diffuse_texture: Some(TextureMap::new("a b.png")),
                ..named()
            },
            dir.path(),
        );
        let albedo = m.bsdf(&LEFT).unwrap().albedo();
        assert!((albedo.x - srgb(200)).abs() < 1e-5, "{albedo}");
    }

    #[test]
    fn windows_paths_and_wrong_case_are_found() {
        let dir = png("Brick.PNG", [255, 0, 0, 255], [255, 0, 0, 255]);
        std::fs::create_dir(dir.path().join("tex")).unwrap();
        std::fs::rename(
            dir.path().join("Brick.PNG"),
            dir.path().join("tex/Brick.PNG"),
        )
        .unwrap();
        let (m, warnings) = map(
            &MtlMaterial {
                diffuse_texture: Some(TextureMap::new(".\\TEX\\brick.png")),
                ..named()
            },
            dir.path(),
        );
        assert!(warnings.is_empty(), "{warnings:?}");
        assert!((m.bsdf(&LEFT).unwrap().albedo() - Vec3::X).length() < 1e-6);
    }

    #[test]
    fn a_missing_map_is_one_located_warning_and_a_placeholder() {
        let dir = tempfile::tempdir().unwrap();
        let (m, warnings) = map(
            &MtlMaterial {
                diffuse_texture: Some(TextureMap::new("gone.png")),
                ..named()
            },
            dir.path(),
        );
        assert_eq!(warnings.len(), 1, "{warnings:?}");
        assert!(
            warnings[0].contains("m.mtl:3: material \"m\": map_Kd \"gone.png\""),
            "{}",
            warnings[0]
        );
        assert!(warnings[0].contains("magenta"), "{}", warnings[0]);
        // The checkerboard: magenta and black texels, never a uniform grey.
        let Scattering::Diffuse { reflectance } = &m.scattering else {
            panic!("{:?}", m.scattering)
        };
        let texels: Vec<Vec3> = (0..8)
            .map(|i| {
                reflectance.eval(&TexCoord {
                    uv: Vec2::new((i as f32 + 0.5) / 8.0, 0.5 / 8.0),
                    footprint: 0.0,
                })
            })
            .collect();
        assert!(
            texels.iter().any(|t| t.x > 0.9 && t.y < 0.1 && t.z > 0.9),
            "{texels:?}"
        );
        assert!(texels.iter().any(|t| t.max_element() < 0.1), "{texels:?}");
    }

    #[test]
    fn ks_and_ns_make_a_glossy_lobe_with_the_phong_roughness() {
        let m = plain(MtlMaterial {
            diffuse: Some([0.5; 3]),
            specular: Some([0.25; 3]),
            shininess: Some(98.0),
            ..named()
        });
        let Some(Bsdf::Glossy { kd, ks, distrib }) = m.bsdf(&LEFT) else {
            panic!("{:?}", m.scattering)
        };
        assert_eq!((kd, ks), (Vec3::splat(0.5), Vec3::splat(0.25)));
        // α = √(2 / (98 + 2)) = √0.02.
        assert!(
            (distrib.alpha - 0.02f32.sqrt()).abs() < 1e-6,
            "{}",
            distrib.alpha
        );
        // Ks 0 is no lobe.
        let m = plain(MtlMaterial {
            specular: Some([0.0; 3]),
            shininess: Some(10.0),
            ..named()
        });
        assert!(matches!(m.scattering, Scattering::Diffuse { .. }));
    }

    #[test]
    fn kd_plus_ks_above_one_is_scaled_to_one() {
        let m = plain(MtlMaterial {
            diffuse: Some([1.0; 3]),
            specular: Some([0.5; 3]),
            ..named()
        });
        let Some(Bsdf::Glossy { kd, ks, .. }) = m.bsdf(&LEFT) else {
            panic!()
        };
        assert!((kd.x - 2.0 / 3.0).abs() < 1e-6 && (ks.x - 1.0 / 3.0).abs() < 1e-6);
    }

    #[test]
    fn pr_and_pm_are_the_metallic_roughness_model() {
        let m = plain(MtlMaterial {
            diffuse: Some([0.8, 0.4, 0.2]),
            roughness: Some(0.5),
            metallic: Some(0.25),
            ..named()
        });
        let Some(Bsdf::Glossy { kd, ks, distrib }) = m.bsdf(&LEFT) else {
            panic!()
        };
        let base = Vec3::new(0.8, 0.4, 0.2);
        assert!((kd - base * 0.75).abs().max_element() < 1e-6, "{kd}");
        assert!(
            (ks - (Vec3::splat(0.04 * 0.75) + base * 0.25))
                .abs()
                .max_element()
                < 1e-6
        );
        assert!((distrib.alpha - 0.25).abs() < 1e-6);
    }

    #[test]
    fn refracting_illum_is_glass_of_index_ni() {
        let m = plain(MtlMaterial {
            illumination: Some(7),
            index_of_refraction: Some(1.33),
            ..named()
        });
        assert_eq!(
            m.scattering,
            Scattering::Dielectric {
                eta: 1.33,
                fresnel: true
            }
        );
        // `Ni 0` (dropped by the reader) or 1 is the default 1.5.
        let m = plain(MtlMaterial {
            illumination: Some(6),
            index_of_refraction: Some(1.0),
            ..named()
        });
        assert_eq!(
            m.scattering,
            Scattering::Dielectric {
                eta: 1.5,
                fresnel: true
            }
        );
    }

    #[test]
    fn glass_illum_or_a_tinted_tf_is_a_thin_sheet_and_white_tf_is_unset() {
        for m in [
            MtlMaterial {
                illumination: Some(4),
                ..named()
            },
            MtlMaterial {
                transmission: Some([0.9, 0.9, 0.5]),
                ..named()
            },
        ] {
            assert_eq!(plain(m).scattering, Scattering::ThinDielectric { eta: 1.5 });
        }
        let m = plain(MtlMaterial {
            transmission: Some([1.0; 3]),
            illumination: Some(2),
            ..named()
        });
        assert!(matches!(m.scattering, Scattering::Diffuse { .. }));
    }

    #[test]
    fn dissolve_is_alpha_and_d_zero_alone_is_opaque_with_a_warning() {
        let m = plain(MtlMaterial {
            dissolve: Some(0.3),
            ..named()
        });
        assert_eq!(m.alpha, Some(ScalarTexture::Constant(0.3)));
        assert_eq!(
            plain(MtlMaterial {
                dissolve: Some(1.0),
                ..named()
            })
            .alpha,
            None
        );
        let (m, warnings) = map(
            &MtlMaterial {
                dissolve: Some(0.0),
                ..named()
            },
            Path::new("."),
        );
        assert_eq!(m.alpha, None);
        assert_eq!(warnings.len(), 1);
        assert!(
            warnings[0].starts_with("./m.mtl:3: material \"m\": `d 0`"),
            "{}",
            warnings[0]
        );
        // Glass ignores `d`.
        let m = plain(MtlMaterial {
            dissolve: Some(0.5),
            illumination: Some(7),
            ..named()
        });
        assert_eq!(m.alpha, None);
    }

    #[test]
    fn map_d_reads_the_alpha_channel_of_an_image_with_one() {
        let dir = png("leaf.png", [10, 200, 10, 0], [10, 200, 10, 255]);
        let (m, warnings) = map(
            &MtlMaterial {
                diffuse_texture: Some(TextureMap::new("leaf.png")),
                alpha_texture: Some(TextureMap::new("leaf.png")),
                ..named()
            },
            dir.path(),
        );
        assert!(warnings.is_empty(), "{warnings:?}");
        let alpha = m.alpha.unwrap();
        assert!(alpha.eval(&LEFT) < 1e-6);
        let right = TexCoord {
            uv: Vec2::new(0.75, 0.5),
            footprint: 0.0,
        };
        assert!((alpha.eval(&right) - 1.0).abs() < 1e-6);
    }

    #[test]
    fn ke_is_emission_and_map_ke_multiplies_it() {
        let m = plain(MtlMaterial {
            emission: Some([4.0, 2.0, 1.0]),
            ..named()
        });
        let e = m.emission().unwrap();
        assert_eq!(e.l(Vec3::Z, Vec3::Z, &LEFT), Vec3::new(4.0, 2.0, 1.0));
        assert_eq!(e.l(Vec3::Z, -Vec3::Z, &LEFT), Vec3::ZERO);
        assert!(
            plain(MtlMaterial {
                emission: Some([0.0; 3]),
                ..named()
            })
            .emission()
            .is_none()
        );
        let dir = png("lava.png", [255, 128, 0, 255], [255, 128, 0, 255]);
        let (m, _) = map(
            &MtlMaterial {
                emission: Some([2.0; 3]),
                emission_texture: Some(TextureMap::new("lava.png")),
                ..named()
            },
            dir.path(),
        );
        let l = m.emission().unwrap().l(Vec3::Z, Vec3::Z, &LEFT);
        assert!(
            (l - 2.0 * Vec3::new(1.0, srgb(128), 0.0))
                .abs()
                .max_element()
                < 1e-5,
            "{l}"
        );
    }

    #[test]
    fn bump_and_norm_tilt_the_shading_normal() {
        // A height ramp along u: the bumped normal leans towards −u.
        let dir = png("h.png", [0, 0, 0, 255], [255, 255, 255, 255]);
        let mut bump = TextureMap::new("h.png");
        bump.bump_multiplier = 2.0;
        let (m, _) = map(
            &MtlMaterial {
                bump_texture: Some(bump),
                ..named()
            },
            dir.path(),
        );
        let Some(NormalMap::Bump { scale, .. }) = &m.normal_map else {
            panic!("{:?}", m.normal_map)
        };
        assert_eq!(*scale, 2.0);
        let frame = crate::render::bump::Tangents {
            ns: Vec3::Z,
            dpdu: Vec3::X,
            dpdv: Vec3::Y,
        };
        let n = m.normal_map.as_ref().unwrap().shading_normal(&frame, &LEFT);
        assert!(
            n.x < -0.1 && n.z > 0.0 && (n.length() - 1.0).abs() < 1e-5,
            "{n}"
        );
        // A flat normal map (128, 128, 255) leaves the normal as it is.
        let dir = png("n.png", [128, 128, 255, 255], [128, 128, 255, 255]);
        let (m, _) = map(
            &MtlMaterial {
                normal_texture: Some(TextureMap::new("n.png")),
                ..named()
            },
            dir.path(),
        );
        let n = m.normal_map.as_ref().unwrap().shading_normal(&frame, &LEFT);
        assert!((n - Vec3::Z).length() < 0.01, "{n}");
    }

    #[test]
    fn clamp_scale_and_offset_options_reach_the_lookup() {
        let dir = png("c.png", [255, 0, 0, 255], [0, 0, 255, 255]);
        let mut opts = TextureMap::new("c.png");
        opts.clamp = true;
        opts.scale = [2.0, 1.0, 1.0];
        let (m, _) = map(
            &MtlMaterial {
                diffuse_texture: Some(opts),
                ..named()
            },
            dir.path(),
        );
        // u = 0.4 → 0.8 (the blue texel); u = 0.9 → 1.8, clamped to the blue edge, where
        // repeat would read red.
        let at = |u: f32| {
            m.bsdf(&TexCoord {
                uv: Vec2::new(u, 0.5),
                footprint: 0.0,
            })
            .unwrap()
            .albedo()
        };
        assert!(
            at(0.4).z > 0.99 && at(0.9).z > 0.99,
            "{} {}",
            at(0.4),
            at(0.9)
        );
    }
}
