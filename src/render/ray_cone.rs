//! Ray cones (docs/design.md §3.8): the footprint a path's rays carry for texture filtering (pbrt-v4 §10.1 in the
//! form of [Akenine-Möller 2019], "Texture level of detail strategies for real-time ray
//! tracing", Ray Tracing Gems ch. 20).
//!
//! A camera ray starts as a cone of width 0 and spread angle one pixel. Its width grows by
//! spread × distance to each hit. A specular bounce keeps the spread (a mirror or glass shows
//! what lies behind at the same blur); a diffuse or glossy one widens it to at least
//! [`RayCone::SCATTERED_SPREAD`], since the texture seen by such a path is averaged over the
//! lobe anyway. Photons carry no cone (they read the finest level).

use glam::Vec3;

/// The cone of a path's current ray.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RayCone {
    /// Width at the ray's origin (world units).
    pub width: f32,
    /// Spread angle (radians).
    pub spread: f32,
}

impl RayCone {
    /// The spread after a non-specular bounce, at least (about 6°).
    pub const SCATTERED_SPREAD: f32 = 0.1;

    /// A camera ray's cone: width 0, spread `pixel_angle`.
    pub fn camera(pixel_angle: f32) -> RayCone {
        RayCone {
            width: 0.0,
            spread: pixel_angle.max(0.0),
        }
    }

    /// The width at a hit `distance` along the ray.
    pub fn width_at(&self, distance: f32) -> f32 {
        self.width + self.spread * distance.max(0.0)
    }

    /// The cone leaving a hit `distance` along the ray by a bounce that was `specular`.
    pub fn bounce(&self, distance: f32, specular: bool) -> RayCone {
        RayCone {
            width: self.width_at(distance),
            spread: if specular {
                self.spread
            } else {
                self.spread.max(Self::SCATTERED_SPREAD)
            },
        }
    }

    /// The distance from `from` to `to` (where a ray that media bent went further, this is
    /// the straight distance: the cone is an estimate).
    pub fn distance(from: Vec3, to: Vec3) -> f32 {
        (to - from).length()
    }
}
