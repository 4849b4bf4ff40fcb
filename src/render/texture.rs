//! Textures as a material reads them (docs/design.md §3.8): a constant or an image (a [`Texture`] MIP pyramid of the
//! `metarender-texture` crate) under a texture-coordinate map, evaluated at a hit's
//! [`TexCoord`] (pbrt-v4 §10.3–10.4).
//!
//! The filter width comes from the ray cone of the ray that found the hit (pbrt-v4 §10.1.1,
//! [Akenine-Möller 2019] "Texture level of detail strategies for real-time ray tracing"): a
//! cone of width `w` at the hit meets the surface over `w / |cos θ|`, which is `footprint` texture
//! units where the surface stretches `|∂p/∂u × ∂p/∂v|^½` world units per texture unit.

use std::sync::Arc;

use glam::{Mat2, Vec2, Vec3, Vec4};
pub use metarender_texture::Texture;

/// Where a texture is read: the hit's texture coordinates and the filter width in texture units
/// (0: the finest level).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TexCoord {
    /// Texture coordinates (v = 0 at the image's bottom row).
    pub uv: Vec2,
    /// The filter width, in texture units.
    pub footprint: f32,
}

impl TexCoord {
    /// The texture coordinates at `uv` seen by a ray cone of width `width` arriving at cosine
    /// `cos` to a surface with tangents `dpdu`, `dpdv`. Grazing angles are clamped at cos 0.05
    /// (a footprint of 20 widths) so an edge-on surface is not blurred to one texel.
    pub fn of_cone(uv: Vec2, width: f32, cos: f32, dpdu: Vec3, dpdv: Vec3) -> TexCoord {
        let stretch = dpdu.cross(dpdv).length().sqrt();
        let footprint = if stretch > 0.0 && width.is_finite() {
            width / (cos.abs().max(0.05) * stretch)
        } else {
            0.0
        };
        TexCoord { uv, footprint }
    }
}

/// An affine map of texture coordinates applied before the lookup: MTL's `-s` and `-o`
/// (scale, then offset), glTF's `KHR_texture_transform` (scale, rotation, offset).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UvMap {
    /// The linear part (columns: the images of the u and v axes).
    pub matrix: Mat2,
    /// Offset, added after `matrix`.
    pub offset: Vec2,
}

impl Default for UvMap {
    fn default() -> UvMap {
        UvMap {
            matrix: Mat2::IDENTITY,
            offset: Vec2::ZERO,
        }
    }
}

impl UvMap {
    /// Coordinates scaled per axis, then offset.
    pub fn scale_offset(scale: Vec2, offset: Vec2) -> UvMap {
        UvMap {
            matrix: Mat2::from_diagonal(scale),
            offset,
        }
    }

    /// How far one unit along u and along v moves the looked-up coordinates.
    pub fn stretch(&self) -> Vec2 {
        Vec2::new(self.matrix.x_axis.length(), self.matrix.y_axis.length())
    }

    fn apply(&self, tc: &TexCoord) -> TexCoord {
        TexCoord {
            uv: self.matrix * tc.uv + self.offset,
            footprint: tc.footprint * self.stretch().max_element(),
        }
    }
}

/// An image read through a texture-coordinate map.
#[derive(Debug, Clone)]
pub struct ImageMap {
    /// The MIP pyramid.
    pub texture: Arc<Texture>,
    /// Its coordinate map.
    pub uv: UvMap,
}

impl PartialEq for ImageMap {
    fn eq(&self, o: &ImageMap) -> bool {
        Arc::ptr_eq(&self.texture, &o.texture) && self.uv == o.uv
    }
}

impl ImageMap {
    /// An image with the identity coordinate map.
    pub fn new(texture: Arc<Texture>) -> ImageMap {
        ImageMap {
            texture,
            uv: UvMap::default(),
        }
    }

    /// The filtered (linear) value at `tc`.
    pub fn lookup(&self, tc: &TexCoord) -> Vec4 {
        let tc = self.uv.apply(tc);
        self.texture.lookup(tc.uv, tc.footprint)
    }
}

/// A colour: a constant, or a constant times an image's RGB.
#[derive(Debug, Clone, PartialEq)]
pub enum ColorTexture {
    /// The same colour everywhere.
    Constant(Vec3),
    /// `scale` × the image's colour.
    Image {
        /// The image.
        map: ImageMap,
        /// Its factor (MTL's `Kd` beside `map_Kd`).
        scale: Vec3,
    },
}

impl ColorTexture {
    /// The colour at `tc`.
    pub fn eval(&self, tc: &TexCoord) -> Vec3 {
        match self {
            ColorTexture::Constant(c) => *c,
            ColorTexture::Image { map, scale } => *scale * map.lookup(tc).truncate(),
        }
    }

    /// Whether it reads texture coordinates.
    pub fn is_textured(&self) -> bool {
        matches!(self, ColorTexture::Image { .. })
    }

    /// The colour averaged over the whole image (its coarsest MIP level).
    pub fn average(&self) -> Vec3 {
        self.eval(&TexCoord {
            uv: Vec2::splat(0.5),
            footprint: f32::INFINITY,
        })
    }
}

/// Which channel of an image a scalar texture reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Channel {
    /// Red (also grey images' value).
    R,
    /// Green.
    G,
    /// Blue.
    B,
    /// Alpha.
    A,
    /// Rec. 709 luminance of RGB.
    Luminance,
    /// The mean of R, G and B (pbrt-v4's float image texture of an RGB image).
    Mean,
}

/// A number: a constant, or a constant times one channel of an image.
#[derive(Debug, Clone, PartialEq)]
pub enum ScalarTexture {
    /// The same value everywhere.
    Constant(f32),
    /// `scale` × a channel of the image.
    Image {
        /// The image.
        map: ImageMap,
        /// The channel read.
        channel: Channel,
        /// Its factor.
        scale: f32,
    },
    /// 1 where `texture` reaches `cutoff`, else 0: glTF's alpha mode `MASK`.
    Cutoff {
        /// The value compared.
        texture: Box<ScalarTexture>,
        /// The threshold.
        cutoff: f32,
    },
}

impl ScalarTexture {
    /// The value at `tc`.
    pub fn eval(&self, tc: &TexCoord) -> f32 {
        match self {
            ScalarTexture::Constant(c) => *c,
            ScalarTexture::Image {
                map,
                channel,
                scale,
            } => *scale * channel.of(map.lookup(tc)),
            ScalarTexture::Cutoff { texture, cutoff } => {
                if texture.eval(tc) >= *cutoff {
                    1.0
                } else {
                    0.0
                }
            }
        }
    }

    /// Whether it reads texture coordinates.
    pub fn is_textured(&self) -> bool {
        match self {
            ScalarTexture::Constant(_) => false,
            ScalarTexture::Image { .. } => true,
            ScalarTexture::Cutoff { texture, .. } => texture.is_textured(),
        }
    }
}

impl Channel {
    /// This channel of a texel.
    pub fn of(self, texel: Vec4) -> f32 {
        match self {
            Channel::R => texel.x,
            Channel::G => texel.y,
            Channel::B => texel.z,
            Channel::A => texel.w,
            Channel::Luminance => texel.truncate().dot(Vec3::new(0.2126, 0.7152, 0.0722)),
            Channel::Mean => texel.truncate().dot(Vec3::splat(1.0 / 3.0)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_ray_cone_picks_the_mip_level_of_its_footprint() {
        // A camera cone of spread 1/512 rad hits, 4 units away, a quad whose texture spans
        // 2 × 2 world units (∂p/∂u = 2x, ∂p/∂v = 2y): width 4/512, so 1/256 texture units head
        // on: level 0 of a 256² map. At 60° the footprint doubles (level 1); eight times as far
        // it is 1/32 (level 3).
        let map = Texture::from_rgba(
            256,
            256,
            vec![[0.5, 0.5, 0.5, 1.0]; 256 * 256],
            Default::default(),
        );
        let (dpdu, dpdv) = (Vec3::X * 2.0, Vec3::Y * 2.0);
        let cone = super::super::ray_cone::RayCone::camera(1.0 / 512.0);
        let level = |distance: f32, cos: f32| {
            let tc = TexCoord::of_cone(Vec2::splat(0.5), cone.width_at(distance), cos, dpdu, dpdv);
            map.level_for(tc.footprint)
        };
        assert!(level(4.0, 1.0).abs() < 1e-5, "{}", level(4.0, 1.0));
        assert!((level(4.0, 0.5) - 1.0).abs() < 1e-5, "{}", level(4.0, 0.5));
        assert!(
            (level(32.0, 1.0) - 3.0).abs() < 1e-5,
            "{}",
            level(32.0, 1.0)
        );
        // Grazing is clamped at cos 0.05: 20 widths, not infinitely many.
        let graze = TexCoord::of_cone(Vec2::ZERO, 1.0, 0.0, dpdu, dpdv);
        assert!((graze.footprint - 10.0).abs() < 1e-4, "{}", graze.footprint);
        // A specular bounce keeps the spread; a diffuse one widens it.
        assert_eq!(cone.bounce(4.0, true).spread, 1.0 / 512.0);
        assert_eq!(
            cone.bounce(4.0, false).spread,
            super::super::ray_cone::RayCone::SCATTERED_SPREAD
        );
        assert!((cone.bounce(4.0, true).width - 4.0 / 512.0).abs() < 1e-7);
    }
}
