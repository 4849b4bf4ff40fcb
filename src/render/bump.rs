//! Bump and normal maps: a texture that tilts the shading normal (pbrt-v4 §10.5.3).
//!
//! - **Bump** (MTL `bump`/`map_bump`, with `-bm`): the surface displaced along the normal by
//!   d = scale · h(u, v) · ℓ, where h is the map's value and ℓ the world length of one texel
//!   (so `-bm 1` makes a full-range step between neighbouring texels a 45° slope, whatever the
//!   texture's scale on the surface). The shading normal is that of the displaced surface,
//!   ∂p'/∂u × ∂p'/∂v with ∂p'/∂u = ∂p/∂u + (∂d/∂u) n; the derivative is a forward difference
//!   over half the filter width (at least half a texel).
//! - **Displacement** (pbrt-v4's `displacement` of a material, `BumpMap` in its
//!   `materials.h`): the same with d = scale · h(u, v) in world units, no texel length
//!   (pbrt's own term d · ∂n/∂u, which curved smooth meshes have, is left out).
//! - **Normal** (MTL `norm`, glTF's `normalTexture`): a tangent-space normal map,
//!   n = (2 rgb − 1) · (s, s, 1) with glTF's `scale` s (1 for MTL), in the frame of
//!   ∂p/∂u (made orthogonal to the shading normal), the shading normal, and their cross
//!   product turned towards ∂p/∂v.

use glam::{Vec2, Vec3};

use super::texture::{ImageMap, ScalarTexture, TexCoord};

/// A map that tilts the shading normal.
#[derive(Debug, Clone, PartialEq)]
pub enum NormalMap {
    /// A height field.
    Bump {
        /// Heights (data, decoded linear).
        height: ScalarTexture,
        /// MTL's `-bm` multiplier, or pbrt's factor of world units.
        scale: f32,
        /// How the height is measured: in texels' world lengths (MTL), else in world units
        /// (pbrt-v4).
        per_texel: bool,
    },
    /// A tangent-space normal map (data, decoded linear).
    Normal {
        /// The map.
        map: ImageMap,
        /// glTF's `normalTexture.scale`: the factor of the tangent-plane components.
        scale: f32,
    },
}

/// The surface frame a map tilts: the shading normal and the texture-coordinate tangents.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tangents {
    /// Unit shading normal.
    pub ns: Vec3,
    /// ∂p/∂u (world).
    pub dpdu: Vec3,
    /// ∂p/∂v (world).
    pub dpdv: Vec3,
}

impl NormalMap {
    /// The tilted shading normal (unit, on `frame.ns`'s side), or `frame.ns` where the map
    /// gives no usable normal.
    pub fn shading_normal(&self, frame: &Tangents, tc: &TexCoord) -> Vec3 {
        let n = frame.ns;
        let tilted = match self {
            NormalMap::Bump {
                height,
                scale,
                per_texel,
            } => bumped(height, *scale, *per_texel, frame, tc),
            NormalMap::Normal { map, scale } => {
                let c =
                    (map.lookup(tc).truncate() * 2.0 - Vec3::ONE) * Vec3::new(*scale, *scale, 1.0);
                let t = (frame.dpdu - n * n.dot(frame.dpdu)).normalize_or_zero();
                let mut b = n.cross(t);
                if b.dot(frame.dpdv) < 0.0 {
                    b = -b;
                }
                t * c.x + b * c.y + n * c.z
            }
        };
        match tilted.try_normalize() {
            Some(m) if m.dot(n) > 0.0 => m,
            _ => n,
        }
    }
}

/// The normal of the surface displaced by `height` × `scale` (× a texel's world length where
/// `per_texel`).
fn bumped(
    height: &ScalarTexture,
    scale: f32,
    per_texel: bool,
    frame: &Tangents,
    tc: &TexCoord,
) -> Vec3 {
    let ScalarTexture::Image { map, .. } = height else {
        // A constant height moves the surface but does not tilt it.
        return frame.ns;
    };
    let (w, h) = (
        map.texture.width().max(1) as f32,
        map.texture.height().max(1) as f32,
    );
    let texel = Vec2::new(1.0 / w, 1.0 / h) / map.uv.stretch().max(Vec2::splat(1e-6));
    let du = (0.5 * tc.footprint).max(0.5 * texel.x);
    let dv = (0.5 * tc.footprint).max(0.5 * texel.y);
    let at = |uv: Vec2| height.eval(&TexCoord { uv, ..*tc });
    let h0 = at(tc.uv);
    let dhdu = (at(tc.uv + Vec2::new(du, 0.0)) - h0) / du;
    let dhdv = (at(tc.uv + Vec2::new(0.0, dv)) - h0) / dv;
    let n = frame.ns;
    // World length of one texel along u and v (MTL), or world units as they are (pbrt).
    let (lu, lv) = if per_texel {
        (frame.dpdu.length() * texel.x, frame.dpdv.length() * texel.y)
    } else {
        (1.0, 1.0)
    };
    let su = frame.dpdu + n * (scale * dhdu * lu);
    let sv = frame.dpdv + n * (scale * dhdv * lv);
    let m = su.cross(sv);
    if m.dot(n) < 0.0 { -m } else { m }
}
