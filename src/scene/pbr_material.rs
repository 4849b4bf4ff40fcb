//! `type = "pbr"` materials: glTF 2.0's metallic–roughness material (with the extensions
//! `KHR_materials_emissive_strength`, `KHR_materials_transmission`, `KHR_materials_ior` and
//! `KHR_texture_transform`) in the TOML format, mapped onto the textured model MTL materials
//! use ([`super::textured`]); `docs/scene-format.md` ("`pbr` materials") has the table.
//!
//! - base colour × its texture (sRGB) → the diffuse base; the texture's alpha × `alpha` →
//!   alpha, by `alpha_mode`: `opaque` ignores it, `mask` cuts out where it is below
//!   `alpha_cutoff`, `blend` keeps a hit with that probability (stochastic transparency);
//! - `metallic`, `roughness` × the metallic-roughness texture (linear; roughness from its
//!   green channel, metalness from its blue one, as glTF reads it) → the metallic–roughness
//!   lobe, α = roughness²;
//! - the normal texture with `normal_scale` → a tangent-space normal map;
//! - `emission` × `emission_strength` × its texture (sRGB) → emission;
//! - `transmission` ≥ ½ → a thin glass sheet of index `ior` (glTF's transmission without
//!   `KHR_materials_volume` is thin-walled); below, opaque.
//!
//! Texture coordinates are glTF's (origin at the image's top-left corner); mesh files keep
//! OBJ's (origin at the bottom-left), so each texture's transform is conjugated by the flip
//! v ↦ 1 − v ([`gltf_uv_map`]).

use std::sync::Arc;

use glam::{Mat2, Vec2, Vec3};
use metarender_texture::{Encoding, Texture, Wrap};
use serde::Deserialize;
use toml::Spanned;

use super::check::{self, Rgb};
use super::error::SceneError;
use super::textured::{self, Textures, Wanted};
use super::{Loader, locator::Locator};
use crate::render::bump::NormalMap;
use crate::render::material::{Material, Scattering};
use crate::render::texture::{Channel, ColorTexture, ImageMap, ScalarTexture, UvMap};

/// `type = "pbr"`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PbrSection {
    #[serde(rename = "type")]
    _kind: String,
    /// The name objects refer to.
    pub name: Spanned<String>,
    /// Base colour factor, each channel in [0, 1] [default: 1].
    pub base_color: Option<Spanned<Rgb>>,
    /// The base colour factor's alpha, in [0, 1] [default: 1].
    pub alpha: Option<Spanned<f32>>,
    /// Base colour image (sRGB), its alpha channel the alpha.
    pub base_color_texture: Option<Spanned<TextureRef>>,
    /// Metalness factor in [0, 1] [default: 1].
    pub metallic: Option<Spanned<f32>>,
    /// Roughness factor in [0, 1] [default: 1].
    pub roughness: Option<Spanned<f32>>,
    /// Roughness (green) and metalness (blue) image, linear.
    pub metallic_roughness_texture: Option<Spanned<TextureRef>>,
    /// Tangent-space normal map, linear.
    pub normal_texture: Option<Spanned<TextureRef>>,
    /// The normal map's tangent-plane factor [default: 1].
    pub normal_scale: Option<Spanned<f32>>,
    /// Emission factor, ≥ 0 [default: 0].
    pub emission: Option<Spanned<Rgb>>,
    /// Emission image (sRGB).
    pub emission_texture: Option<Spanned<TextureRef>>,
    /// Emission multiplier ≥ 0 (`KHR_materials_emissive_strength`) [default: 1].
    pub emission_strength: Option<Spanned<f32>>,
    /// `opaque`, `mask` or `blend` [default: `opaque`].
    pub alpha_mode: Option<Spanned<String>>,
    /// `mask`'s threshold in [0, 1] [default: 0.5].
    pub alpha_cutoff: Option<Spanned<f32>>,
    /// Transmission factor in [0, 1] [default: 0].
    pub transmission: Option<Spanned<f32>>,
    /// Index of refraction ≥ 1 [default: 1.5].
    pub ior: Option<Spanned<f32>>,
}

/// An image of a `pbr` material: a file name, or a table with its coordinate transform.
#[derive(Debug, Clone, Deserialize)]
#[serde(
    untagged,
    expecting = "a file name, or a table `{ file = \"…\", offset = [u, v], scale = [u, v], rotation = radians, wrap = \"repeat\", encoding = \"srgb\" }`"
)]
pub enum TextureRef {
    /// The file alone.
    File(String),
    /// The file with its transform.
    Table(TextureTable),
}

/// `{ file, offset, scale, rotation, wrap, encoding }`: `KHR_texture_transform`, the sampler's
/// wrap, and the image's encoding.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TextureTable {
    /// The image, relative to the scene file.
    pub file: String,
    /// Added to the coordinates last [default: 0, 0].
    #[serde(default)]
    pub offset: [f32; 2],
    /// Rotation in radians, counter-clockwise in glTF's coordinates [default: 0].
    #[serde(default)]
    pub rotation: f32,
    /// Factors of u and v, applied first [default: 1, 1].
    #[serde(default = "unit_scale")]
    pub scale: [f32; 2],
    /// `repeat`, `clamp` or `mirror` [default: `repeat`].
    pub wrap: Option<String>,
    /// `srgb` or `linear` [default: the slot's: sRGB for colours, linear for data].
    pub encoding: Option<String>,
}

fn unit_scale() -> [f32; 2] {
    [1.0, 1.0]
}

impl TextureRef {
    /// The table this is (a file alone has the identity transform and the slot's defaults).
    fn table(&self) -> TextureTable {
        match self {
            TextureRef::File(f) => TextureTable {
                file: f.clone(),
                offset: [0.0; 2],
                rotation: 0.0,
                scale: unit_scale(),
                wrap: None,
                encoding: None,
            },
            TextureRef::Table(t) => t.clone(),
        }
    }
}

/// How the alpha is read.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum AlphaMode {
    /// Ignored: the surface is opaque.
    Opaque,
    /// A cut-out where the alpha is below the cutoff.
    Mask(f32),
    /// A hit kept with probability alpha.
    Blend,
}

/// An image and its coordinate map.
#[derive(Debug, Clone)]
pub struct Tex {
    /// The image.
    pub texture: Arc<Texture>,
    /// Its coordinate map, in OBJ's convention.
    pub uv: UvMap,
}

impl Tex {
    pub(super) fn map(&self) -> ImageMap {
        ImageMap {
            texture: self.texture.clone(),
            uv: self.uv,
        }
    }
}

/// A `pbr` material's values, checked, with its images loaded.
#[derive(Debug, Clone)]
pub struct Pbr {
    /// Base colour factor.
    pub base_color: Vec3,
    /// Base colour factor's alpha.
    pub alpha: f32,
    /// Base colour image.
    pub base_color_texture: Option<Tex>,
    /// Metalness factor.
    pub metallic: f32,
    /// Roughness factor.
    pub roughness: f32,
    /// Roughness (G) and metalness (B) image.
    pub metallic_roughness_texture: Option<Tex>,
    /// Normal map.
    pub normal_texture: Option<Tex>,
    /// Its tangent-plane factor.
    pub normal_scale: f32,
    /// Emission factor × strength.
    pub emission: Vec3,
    /// Emission image.
    pub emission_texture: Option<Tex>,
    /// How alpha is read.
    pub alpha_mode: AlphaMode,
    /// Transmission factor.
    pub transmission: f32,
    /// Index of refraction.
    pub ior: f32,
}

impl Default for Pbr {
    /// glTF's defaults: white, fully metallic and rough, opaque, no emission.
    fn default() -> Pbr {
        Pbr {
            base_color: Vec3::ONE,
            alpha: 1.0,
            base_color_texture: None,
            metallic: 1.0,
            roughness: 1.0,
            metallic_roughness_texture: None,
            normal_texture: None,
            normal_scale: 1.0,
            emission: Vec3::ZERO,
            emission_texture: None,
            alpha_mode: AlphaMode::Opaque,
            transmission: 0.0,
            ior: 1.5,
        }
    }
}

/// The texture-coordinate map of glTF's `KHR_texture_transform` (`offset`, `rotation`,
/// `scale`: uv' = offset + R(rotation)·S(scale)·uv, R turning u towards −v as glTF's viewers
/// agree, KhronosGroup/glTF#1563) for coordinates in OBJ's convention: F∘T∘F with
/// F(u, v) = (u, 1 − v).
pub fn gltf_uv_map(offset: [f32; 2], rotation: f32, scale: [f32; 2]) -> UvMap {
    let (s, c) = rotation.sin_cos();
    let a = Mat2::from_cols(Vec2::new(c, -s), Vec2::new(s, c)) * Mat2::from_diagonal(scale.into());
    let flip = Mat2::from_diagonal(Vec2::new(1.0, -1.0));
    let e = Vec2::Y;
    UvMap {
        matrix: flip * a * flip,
        offset: flip * (a * e) + flip * Vec2::from(offset) + e,
    }
}

/// The material of `p`: see the module documentation.
pub fn material(p: &Pbr) -> Material {
    let base = match &p.base_color_texture {
        Some(t) => ColorTexture::Image {
            map: t.map(),
            scale: p.base_color,
        },
        None => ColorTexture::Constant(p.base_color),
    };
    let channel = |channel: Channel, factor: f32| match &p.metallic_roughness_texture {
        Some(t) => ScalarTexture::Image {
            map: t.map(),
            channel,
            scale: factor,
        },
        None => ScalarTexture::Constant(factor),
    };
    let glass = p.transmission >= 0.5;
    let scattering = if glass {
        Scattering::ThinDielectric { eta: p.ior }
    } else {
        textured::metallic_roughness(
            base,
            None,
            channel(Channel::G, p.roughness),
            Some(channel(Channel::B, p.metallic)),
        )
    };
    let emission = textured::emission(match &p.emission_texture {
        Some(t) => ColorTexture::Image {
            map: t.map(),
            scale: p.emission,
        },
        None => ColorTexture::Constant(p.emission),
    });
    let coverage = match &p.base_color_texture {
        Some(t) if t.texture.has_alpha() => ScalarTexture::Image {
            map: t.map(),
            channel: Channel::A,
            scale: p.alpha,
        },
        _ => ScalarTexture::Constant(p.alpha),
    };
    let alpha = match (p.alpha_mode, coverage) {
        _ if glass => None,
        (AlphaMode::Opaque, _) => None,
        (AlphaMode::Mask(cutoff), ScalarTexture::Constant(a)) => {
            (a < cutoff).then_some(ScalarTexture::Constant(0.0))
        }
        (AlphaMode::Mask(cutoff), t) => Some(ScalarTexture::Cutoff {
            texture: Box::new(t),
            cutoff,
        }),
        (AlphaMode::Blend, ScalarTexture::Constant(a)) if a >= 1.0 => None,
        (AlphaMode::Blend, t) => Some(t),
    };
    Material {
        scattering,
        emission,
        alpha,
        normal_map: p.normal_texture.as_ref().map(|t| NormalMap::Normal {
            map: t.map(),
            scale: p.normal_scale,
        }),
        mix: None,
    }
}

/// A number in [0, 1], or `default` when not given.
pub(super) fn unit(
    loc: &Locator<'_>,
    v: Option<&Spanned<f32>>,
    what: &str,
    default: f32,
) -> Result<f32, SceneError> {
    match v {
        None => Ok(default),
        Some(v) if (0.0..=1.0).contains(v.get_ref()) => Ok(*v.get_ref()),
        Some(v) => Err(loc.error(
            v.span(),
            format!("{what} must be in [0, 1], not {}", v.get_ref()),
        )),
    }
}

impl Loader<'_> {
    /// The material of a `type = "pbr"` table, its images loaded (and made inputs); errors
    /// at the key at fault.
    pub(super) fn pbr(&mut self, s: &PbrSection) -> Result<Material, SceneError> {
        let loc = self.loc;
        let base_color = match &s.base_color {
            Some(c) => check::rgb(loc, c, "base_color", Some(1.0))?,
            None => Vec3::ONE,
        };
        let emission = match &s.emission {
            Some(c) => check::rgb(loc, c, "emission", None)?,
            None => Vec3::ZERO,
        };
        let strength = match &s.emission_strength {
            Some(x) if *x.get_ref() >= 0.0 => *x.get_ref(),
            Some(x) => {
                return Err(loc.error(
                    x.span(),
                    format!("emission_strength must be ≥ 0, not {}", x.get_ref()),
                ));
            }
            None => 1.0,
        };
        let cutoff = unit(loc, s.alpha_cutoff.as_ref(), "alpha_cutoff", 0.5)?;
        let alpha_mode = match &s.alpha_mode {
            None => AlphaMode::Opaque,
            Some(m) => match m.get_ref().as_str() {
                "opaque" => AlphaMode::Opaque,
                "mask" => AlphaMode::Mask(cutoff),
                "blend" => AlphaMode::Blend,
                other => {
                    return Err(loc.error(
                        m.span(),
                        format!("unknown alpha_mode {other:?} (known: opaque, mask, blend)"),
                    ));
                }
            },
        };
        let ior = match &s.ior {
            Some(x) if *x.get_ref() >= 1.0 => *x.get_ref(),
            Some(x) => {
                return Err(loc.error(x.span(), format!("ior must be ≥ 1, not {}", x.get_ref())));
            }
            None => 1.5,
        };
        let normal_scale = s.normal_scale.as_ref().map_or(1.0, |x| *x.get_ref());
        // The images: each checked, then all loaded together.
        let slots = [
            (&s.base_color_texture, Encoding::Srgb),
            (&s.metallic_roughness_texture, Encoding::Linear),
            (&s.normal_texture, Encoding::Linear),
            (&s.emission_texture, Encoding::Srgb),
        ];
        let mut wanted = Vec::new();
        for (t, encoding) in slots {
            wanted.push(match t {
                Some(t) => Some((self.wanted(t, encoding)?, t)),
                None => None,
            });
        }
        let textures = Textures::load(
            &mut self.cache.textures,
            wanted.iter().flatten().map(|((w, _), _)| w.clone()),
        );
        self.inputs.extend(textures.files.iter().cloned());
        let mut loaded = Vec::new();
        for w in &wanted {
            loaded.push(match w {
                Some(((w, uv), t)) => {
                    let texture = textures.get(w).map_err(|e| loc.error(t.span(), e))?;
                    Some(Tex { texture, uv: *uv })
                }
                None => None,
            });
        }
        let [
            base_color_texture,
            metallic_roughness_texture,
            normal_texture,
            emission_texture,
        ] = <[Option<Tex>; 4]>::try_from(loaded).unwrap_or_else(|_| unreachable!("four slots"));
        Ok(material(&Pbr {
            base_color,
            alpha: unit(loc, s.alpha.as_ref(), "alpha", 1.0)?,
            base_color_texture,
            metallic: unit(loc, s.metallic.as_ref(), "metallic", 1.0)?,
            roughness: unit(loc, s.roughness.as_ref(), "roughness", 1.0)?,
            metallic_roughness_texture,
            normal_texture,
            normal_scale,
            emission: emission * strength,
            emission_texture,
            alpha_mode,
            transmission: unit(loc, s.transmission.as_ref(), "transmission", 0.0)?,
            ior,
        }))
    }

    /// The albedo `factor` × the image `t` (sRGB unless its table says otherwise) of a
    /// `diffuse` or `coated-diffuse` material, loaded (and made an input); errors at `t`.
    pub(super) fn albedo(
        &mut self,
        factor: Vec3,
        t: Option<&Spanned<TextureRef>>,
    ) -> Result<ColorTexture, SceneError> {
        let Some(t) = t else {
            return Ok(ColorTexture::Constant(factor));
        };
        Ok(ColorTexture::Image {
            map: self.image(t, Encoding::Srgb)?.map(),
            scale: factor,
        })
    }

    /// The image `t` names, decoded with its table's encoding or else `encoding`, loaded (and
    /// made an input); errors at `t`.
    pub(super) fn image(
        &mut self,
        t: &Spanned<TextureRef>,
        encoding: Encoding,
    ) -> Result<Tex, SceneError> {
        let (w, uv) = self.wanted(t, encoding)?;
        let textures = Textures::load(&mut self.cache.textures, [w.clone()]);
        self.inputs.extend(textures.files.iter().cloned());
        let texture = textures.get(&w).map_err(|e| self.loc.error(t.span(), e))?;
        Ok(Tex { texture, uv })
    }

    /// The image `t` names (relative to the scene file), decoded with its table's encoding or
    /// else `encoding`, and its coordinate map.
    fn wanted(
        &self,
        t: &Spanned<TextureRef>,
        encoding: Encoding,
    ) -> Result<(Wanted, UvMap), SceneError> {
        let table = t.get_ref().table();
        let encoding = match table.encoding.as_deref() {
            None => encoding,
            Some("srgb") => Encoding::Srgb,
            Some("linear") => Encoding::Linear,
            Some(other) => {
                return Err(self.loc.error(
                    t.span(),
                    format!("unknown encoding {other:?} (known: srgb, linear)"),
                ));
            }
        };
        let wrap = match table.wrap.as_deref() {
            None | Some("repeat") => Wrap::Repeat,
            Some("clamp") => Wrap::Clamp,
            Some("mirror") => Wrap::Mirror,
            Some(other) => {
                return Err(self.loc.error(
                    t.span(),
                    format!("unknown wrap {other:?} (known: repeat, clamp, mirror)"),
                ));
            }
        };
        let w = Wanted {
            dir: self.dir.clone(),
            written: table.file,
            encoding,
            wrap,
        };
        Ok((w, gltf_uv_map(table.offset, table.rotation, table.scale)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::bsdf::Bsdf;
    use crate::render::texture::TexCoord;

    /// A 2×2 texture (linear) of texels top-left, top-right, bottom-left, bottom-right as
    /// glTF's image has them, clamped.
    fn tex(texels: [[f32; 4]; 4]) -> Tex {
        Tex {
            texture: Arc::new(Texture::from_rgba(2, 2, texels.to_vec(), Wrap::Clamp)),
            uv: UvMap::default(),
        }
    }

    /// Texture coordinates in OBJ's convention (v up) at the centre of glTF's texel (`x`,
    /// `y`) of a 2×2 image (row `y` = 0 at the top).
    fn texel(x: usize, y: usize) -> TexCoord {
        TexCoord {
            uv: Vec2::new(0.25 + 0.5 * x as f32, 1.0 - (0.25 + 0.5 * y as f32)),
            footprint: 0.0,
        }
    }

    const RED: [f32; 4] = [1.0, 0.0, 0.0, 1.0];
    const GREEN: [f32; 4] = [0.0, 1.0, 0.0, 1.0];
    const BLUE: [f32; 4] = [0.0, 0.0, 1.0, 1.0];
    const CLEAR: [f32; 4] = [1.0, 1.0, 1.0, 0.2];

    fn lobes(m: &Material, tc: &TexCoord) -> (Vec3, Vec3, f32) {
        match m.bsdf(tc) {
            Some(Bsdf::Glossy { kd, ks, distrib }) => (kd, ks, distrib.alpha),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn base_color_factor_times_texture_is_the_base_read_at_gltf_coordinates() {
        // Dielectric (metallic 0): diffuse = base; the top-left texel is red in glTF's image.
        let m = material(&Pbr {
            base_color: Vec3::new(0.5, 0.9, 0.25),
            metallic: 0.0,
            base_color_texture: Some(tex([RED, GREEN, BLUE, GREEN])),
            ..Pbr::default()
        });
        let (kd, ks, _) = lobes(&m, &texel(0, 0));
        assert!((kd - Vec3::new(0.5, 0.0, 0.0)).length() < 1e-5, "{kd}");
        assert!((ks - Vec3::splat(0.04)).length() < 1e-6, "{ks}");
        let (kd, ..) = lobes(&m, &texel(0, 1));
        assert!((kd - Vec3::new(0.0, 0.0, 0.25)).length() < 1e-5, "{kd}");
        // Without a texture the factor alone; the default is white, scaled with the 0.04
        // lobe to reflect at most 1 (as MTL's Kd + Ks).
        let m = material(&Pbr {
            metallic: 0.0,
            ..Pbr::default()
        });
        let (kd, ks, _) = lobes(&m, &texel(0, 0));
        assert!((kd - Vec3::splat(1.0 / 1.04)).length() < 1e-5, "{kd}");
        assert!((kd + ks - Vec3::ONE).length() < 1e-5, "{ks}");
    }

    #[test]
    fn roughness_is_green_and_metalness_blue_of_the_metallic_roughness_texture() {
        // Top-left texel: G 0.5 (roughness), B 1 (metal); top-right: G 1, B 0.
        let mr = tex([[0.0, 0.5, 1.0, 1.0], [0.0, 1.0, 0.0, 1.0], GREEN, GREEN]);
        let base = Vec3::new(0.8, 0.4, 0.2);
        let m = material(&Pbr {
            base_color: base,
            metallic: 1.0,
            roughness: 0.8,
            metallic_roughness_texture: Some(mr),
            ..Pbr::default()
        });
        let (kd, ks, alpha) = lobes(&m, &texel(0, 0));
        // Metal: no diffuse, lobe = base; α = (0.8 · 0.5)².
        assert!(kd.length() < 1e-6, "{kd}");
        assert!((ks - base).length() < 1e-5, "{ks}");
        assert!((alpha - 0.16).abs() < 1e-5, "{alpha}");
        let (kd, ks, alpha) = lobes(&m, &texel(1, 0));
        assert!((kd - base).length() < 1e-5 && (ks - Vec3::splat(0.04)).length() < 1e-5);
        assert!((alpha - 0.64).abs() < 1e-5, "{alpha}");
        // Factors alone: metallic 0.25 mixes.
        let m = material(&Pbr {
            base_color: base,
            metallic: 0.25,
            roughness: 0.5,
            ..Pbr::default()
        });
        let (kd, ks, alpha) = lobes(&m, &texel(0, 0));
        assert!((kd - base * 0.75).length() < 1e-5);
        assert!((ks - (Vec3::splat(0.03) + base * 0.25)).length() < 1e-5);
        assert!((alpha - 0.25).abs() < 1e-6);
    }

    #[test]
    fn alpha_modes_read_the_base_colour_alpha() {
        let base = || Some(tex([CLEAR, RED, RED, RED]));
        let opaque = material(&Pbr {
            base_color_texture: base(),
            ..Pbr::default()
        });
        assert_eq!(opaque.alpha, None);
        let blend = material(&Pbr {
            base_color_texture: base(),
            alpha: 0.5,
            alpha_mode: AlphaMode::Blend,
            ..Pbr::default()
        });
        let a = blend.alpha.as_ref().unwrap();
        assert!((a.eval(&texel(0, 0)) - 0.1).abs() < 1e-5);
        assert!((a.eval(&texel(1, 0)) - 0.5).abs() < 1e-5);
        let mask = material(&Pbr {
            base_color_texture: base(),
            alpha_mode: AlphaMode::Mask(0.5),
            ..Pbr::default()
        });
        let a = mask.alpha.as_ref().unwrap();
        assert_eq!((a.eval(&texel(0, 0)), a.eval(&texel(1, 0))), (0.0, 1.0));
        // A constant alpha: blend keeps it, mask cuts everything or nothing.
        let m = |mode, alpha| {
            material(&Pbr {
                alpha,
                alpha_mode: mode,
                ..Pbr::default()
            })
            .alpha
        };
        assert_eq!(m(AlphaMode::Blend, 0.3), Some(ScalarTexture::Constant(0.3)));
        assert_eq!(m(AlphaMode::Blend, 1.0), None);
        assert_eq!(
            m(AlphaMode::Mask(0.5), 0.3),
            Some(ScalarTexture::Constant(0.0))
        );
        assert_eq!(m(AlphaMode::Mask(0.5), 0.7), None);
    }

    #[test]
    fn emission_is_factor_times_strength_times_texture() {
        let m = material(&Pbr {
            emission: Vec3::new(2.0, 1.0, 0.5) * 4.0,
            emission_texture: Some(tex([RED, GREEN, GREEN, GREEN])),
            ..Pbr::default()
        });
        let e = m.emission().unwrap();
        let l = e.l(Vec3::Z, Vec3::Z, &texel(0, 0));
        assert!((l - Vec3::new(8.0, 0.0, 0.0)).length() < 1e-5, "{l}");
        assert_eq!(e.l(Vec3::Z, -Vec3::Z, &texel(0, 0)), Vec3::ZERO);
        assert!(material(&Pbr::default()).emission().is_none());
    }

    #[test]
    fn the_normal_scale_tilts_the_tangent_plane_components() {
        // (0.75, 0.5, 1) encodes n = (0.5, 0, 1): with scale 2, (1, 0, 1)/√2.
        let n = |scale: f32| {
            let m = material(&Pbr {
                normal_texture: Some(tex([[0.75, 0.5, 1.0, 1.0]; 4])),
                normal_scale: scale,
                ..Pbr::default()
            });
            let frame = crate::render::bump::Tangents {
                ns: Vec3::Z,
                dpdu: Vec3::X,
                dpdv: Vec3::Y,
            };
            m.normal_map.unwrap().shading_normal(&frame, &texel(0, 0))
        };
        assert!((n(1.0) - Vec3::new(0.5, 0.0, 1.0).normalize()).length() < 1e-5);
        assert!((n(2.0) - Vec3::new(1.0, 0.0, 1.0).normalize()).length() < 1e-5);
    }

    #[test]
    fn transmission_from_one_half_is_a_thin_sheet_of_the_ior() {
        let m = |transmission| {
            material(&Pbr {
                transmission,
                ior: 1.33,
                alpha: 0.5,
                alpha_mode: AlphaMode::Blend,
                ..Pbr::default()
            })
        };
        assert_eq!(m(1.0).scattering, Scattering::ThinDielectric { eta: 1.33 });
        assert_eq!(m(1.0).alpha, None);
        assert!(matches!(m(0.4).scattering, Scattering::Glossy { .. }));
    }

    #[test]
    fn texture_transform_follows_khr_texture_transform_in_gltf_coordinates() {
        // glTF uv (x, y) (y down) maps to OBJ uv (x, 1 − y); the transform is applied in
        // glTF's coordinates: uv' = offset + R·S·uv.
        let gltf = |m: &UvMap, u: f32, v: f32| {
            let o = m.matrix * Vec2::new(u, 1.0 - v) + m.offset;
            Vec2::new(o.x, 1.0 - o.y)
        };
        let m = gltf_uv_map([0.5, 0.25], 0.0, [2.0, 3.0]);
        assert!((gltf(&m, 0.1, 0.2) - Vec2::new(0.7, 0.85)).length() < 1e-6);
        // A quarter turn takes glTF's u axis to −v: (1, 0) → (0, −1).
        let m = gltf_uv_map([0.0, 0.0], std::f32::consts::FRAC_PI_2, [1.0, 1.0]);
        assert!((gltf(&m, 1.0, 0.0) - Vec2::new(0.0, -1.0)).length() < 1e-6);
        assert!((gltf(&m, 0.0, 1.0) - Vec2::new(1.0, 0.0)).length() < 1e-6);
        // The identity is the identity.
        assert_eq!(gltf_uv_map([0.0; 2], 0.0, [1.0; 2]), UvMap::default());
    }
}
