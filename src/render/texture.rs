//! Textures as a material reads them (docs/design.md §3.8): a constant or an image (a [`Texture`] MIP pyramid of the
//! `metarender-texture` crate) under a texture-coordinate map, evaluated at a hit's
//! [`TexCoord`] (pbrt-v4 §10.3–10.4).
//!
//! The filter width comes from the ray cone of the ray that found the hit (pbrt-v4 §10.1.1,
//! [Akenine-Möller 2019] "Texture level of detail strategies for real-time ray tracing"): a
//! cone of width `w` at the hit meets the surface over `w / |cos θ|`, which is `footprint` texture
//! units where the surface stretches `|∂p/∂u × ∂p/∂v|^½` world units per texture unit.

use std::sync::Arc;

use glam::{Vec2, Vec3, Vec4};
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

/// MTL's `-s` and `-o`: texture coordinates scaled, then offset, before the lookup.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UvMap {
    /// Scale per coordinate.
    pub scale: Vec2,
    /// Offset per coordinate.
    pub offset: Vec2,
}

impl Default for UvMap {
    fn default() -> UvMap {
        UvMap {
            scale: Vec2::ONE,
            offset: Vec2::ZERO,
        }
    }
}

impl UvMap {
    fn apply(&self, tc: &TexCoord) -> TexCoord {
        TexCoord {
            uv: tc.uv * self.scale + self.offset,
            footprint: tc.footprint * self.scale.abs().max_element(),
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
        }
    }

    /// Whether it reads texture coordinates.
    pub fn is_textured(&self) -> bool {
        matches!(self, ScalarTexture::Image { .. })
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
        }
    }
}
