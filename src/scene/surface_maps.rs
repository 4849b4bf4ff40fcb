//! The keys every scattering material table may have besides its own (`diffuse`,
//! `coated-diffuse`, `conductor`, `mirror`, `dielectric`; `docs/scene-format.md`, "Alpha and
//! displacement"): `alpha` × `alpha_texture`, a cut-out, `displacement` ×
//! `displacement_texture`, a bump map in world units, and `normal_texture`, a tangent-space
//! normal map (which wins over a displacement, as in pbrt-v4). They are what pbrt-v4's shape
//! `alpha` and material `displacement` and `normalmap` are, and the float images are read as
//! its `FloatImageTexture` reads one ([`pbrt_channel`]).

use metarender_texture::{Encoding, Texture};
use serde::Deserialize;
use toml::Spanned;
use toml::de::DeValue;

use super::Loader;
use super::error::SceneError;
use super::pbr_material::{TextureRef, unit};
use crate::render::bump::NormalMap;
use crate::render::material::Material;
use crate::render::texture::{Channel, ScalarTexture};

/// The keys [`split`] takes out of a material table.
const KEYS: [&str; 5] = [
    "alpha",
    "alpha_texture",
    "displacement",
    "displacement_texture",
    "normal_texture",
];

/// The surface keys of a material table.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SurfaceMaps {
    /// Opacity in [0, 1] (× the texture, where there is one) [default: 1].
    pub alpha: Option<Spanned<f32>>,
    /// Opacity image (linear unless its table says otherwise).
    pub alpha_texture: Option<Spanned<TextureRef>>,
    /// World units per unit of the displacement image [default: 1].
    pub displacement: Option<Spanned<f32>>,
    /// Displacement image along the normal (linear unless its table says otherwise).
    pub displacement_texture: Option<Spanned<TextureRef>>,
    /// Tangent-space normal map (linear unless its table says otherwise), as `pbr`'s
    /// `normal_texture` at scale 1; it wins over a displacement.
    pub normal_texture: Option<Spanned<TextureRef>>,
}

/// The material table `value` without the surface keys, and a table of those.
pub fn split<'a>(value: &Spanned<DeValue<'a>>) -> (Spanned<DeValue<'a>>, Spanned<DeValue<'a>>) {
    let mut rest = value.clone();
    let mut keys = toml::de::DeTable::new();
    if let DeValue::Table(t) = rest.get_mut() {
        for key in KEYS {
            if let Some((k, v)) = t.remove_entry(key) {
                keys.insert(k, v);
            }
        }
    }
    let keys = Spanned::new(value.span(), DeValue::Table(keys));
    (rest, keys)
}

/// The channel pbrt-v4's float image texture reads (`MIPMap::Bilerp<Float>` after
/// `MIPMap::CreateFromFile`): the alpha of an RGBA image whose alpha is not 1 everywhere,
/// else the mean of R, G and B (a grey image's value; a grey image's alpha is dropped).
pub fn pbrt_channel(texture: &Texture) -> Channel {
    let (w, h) = (i64::from(texture.width()), i64::from(texture.height()));
    // An average alpha (the coarsest MIP level's one texel) clearly below 1 settles it; else
    // the full-resolution texels are looked at.
    let average = texture.texel(texture.levels().saturating_sub(1), 0, 0).w;
    let translucent = texture.channels() == 4
        && (average < 0.999 || (0..h).any(|y| (0..w).any(|x| texture.texel(0, x, y).w < 1.0)));
    if translucent {
        Channel::A
    } else {
        Channel::Mean
    }
}

impl Loader<'_> {
    /// `m` with the alpha, displacement and normal map of `s`, their images loaded (and made inputs);
    /// errors at the key at fault.
    pub(super) fn surface_maps(
        &mut self,
        mut m: Material,
        s: &SurfaceMaps,
    ) -> Result<Material, SceneError> {
        let alpha = unit(self.loc, s.alpha.as_ref(), "alpha", 1.0)?;
        m.alpha = match &s.alpha_texture {
            Some(t) => Some(self.float_texture(t, alpha)?),
            None => (alpha < 1.0).then_some(ScalarTexture::Constant(alpha)),
        };
        let scale = s.displacement.as_ref().map_or(1.0, |d| *d.get_ref());
        if let Some(t) = &s.displacement_texture {
            m.normal_map = Some(NormalMap::Bump {
                height: self.float_texture(t, 1.0)?,
                scale,
                per_texel: false,
            });
        }
        if let Some(t) = &s.normal_texture {
            m.normal_map = Some(NormalMap::Normal {
                map: self.image(t, Encoding::Linear)?.map(),
                scale: 1.0,
            });
        }
        Ok(m)
    }

    /// `scale` × the image `t` read by [`pbrt_channel`].
    fn float_texture(
        &mut self,
        t: &Spanned<TextureRef>,
        scale: f32,
    ) -> Result<ScalarTexture, SceneError> {
        let tex = self.image(t, Encoding::Linear)?;
        Ok(ScalarTexture::Image {
            channel: pbrt_channel(&tex.texture),
            map: tex.map(),
            scale,
        })
    }
}

#[cfg(test)]
mod tests {
    use metarender_texture::Wrap;

    use super::*;

    #[test]
    fn pbrts_channel_is_the_alpha_of_an_rgba_image_with_any_alpha_below_one_else_the_mean() {
        let rgba = |alpha: &dyn Fn(usize) -> f32| {
            let texels = (0..256).map(|i| [1.0, 0.0, 0.0, alpha(i)]).collect();
            Texture::from_rgba(16, 16, texels, Wrap::Repeat)
        };
        // Half clear: the average says so.
        assert_eq!(pbrt_channel(&rgba(&|i| (i % 2) as f32)), Channel::A);
        // One texel of 256 at 0.9: the average (0.9996) does not, the texels do.
        assert_eq!(
            pbrt_channel(&rgba(&|i| if i == 77 { 0.9 } else { 1.0 })),
            Channel::A
        );
        // Opaque: the colour's mean (here 1/3 of red).
        let opaque = rgba(&|_| 1.0);
        assert_eq!(pbrt_channel(&opaque), Channel::Mean);
        let texel = opaque.texel(0, 3, 3);
        assert!((Channel::Mean.of(texel) - 1.0 / 3.0).abs() < 1e-6);
    }
}
