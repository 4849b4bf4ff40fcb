//! The perspective camera, a pinhole or a thin lens ([PBR4] pbrt-v4 §5.2.3).

use glam::{Vec2, Vec3};

use super::sampling::concentric_disk;
use crate::geometry::Ray;

/// A camera looking from `eye` towards a point, with a vertical field of view and an optional
/// thin lens (radius and focus distance).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    eye: Vec3,
    lens_radius: f32,
    focus_distance: f32,
    /// World-space image-plane axes at unit distance: right and up scaled by the half extents.
    right: Vec3,
    up: Vec3,
    forward: Vec3,
}

impl Camera {
    /// A camera at `eye` looking at `look_at` with `up` as the image's up direction, a vertical
    /// field of view of `fov_deg` degrees and image aspect `width / height`.
    pub fn new(eye: Vec3, look_at: Vec3, up: Vec3, fov_deg: f32, aspect: f32) -> Camera {
        let forward = (look_at - eye).normalize();
        let right = forward.cross(up).normalize();
        let up = right.cross(forward);
        let half_h = (0.5 * fov_deg.to_radians()).tan();
        Camera {
            eye,
            lens_radius: 0.0,
            focus_distance: 1.0,
            right: right * half_h * aspect,
            up: up * half_h,
            forward,
        }
    }

    /// The same camera with a thin lens of `radius` focused at `focus_distance` along the
    /// view axis (radius 0 keeps a pinhole).
    pub fn with_lens(self, radius: f32, focus_distance: f32) -> Camera {
        Camera {
            lens_radius: radius,
            focus_distance,
            ..self
        }
    }

    /// Whether the camera is a pinhole: its rays ignore the lens sample.
    pub fn is_pinhole(&self) -> bool {
        self.lens_radius == 0.0
    }

    /// The eye point (the lens centre).
    pub fn eye(&self) -> Vec3 {
        self.eye
    }

    /// The unit view direction.
    pub fn forward(&self) -> Vec3 {
        self.forward
    }

    /// The angle (radians) one pixel of an image `height` pixels high subtends at the image
    /// centre: the pixel footprint that sets how exactly media must be crossed.
    pub fn pixel_angle(&self, height: u32) -> f32 {
        2.0 * self.up.length() / height.max(1) as f32
    }

    /// The ray through film position `p`, with (0, 0) the top-left corner and (1, 1) the
    /// bottom-right; its direction is unit length.
    pub fn ray(&self, p: Vec2) -> Ray {
        self.ray_lens(p, Vec2::splat(0.5))
    }

    /// The ray through film position `p` and lens sample `u_lens` ∈ [0, 1)².
    pub fn ray_lens(&self, p: Vec2, u_lens: Vec2) -> Ray {
        let ndc = Vec2::new(2.0 * p.x - 1.0, 1.0 - 2.0 * p.y);
        let dir = self.forward + ndc.x * self.right + ndc.y * self.up;
        if self.lens_radius == 0.0 {
            return Ray::new(self.eye, dir.normalize());
        }
        // The point in focus lies where the pinhole ray crosses the plane of focus.
        let focus = self.eye + dir * self.focus_distance;
        let lens = self.lens_radius * concentric_disk(u_lens);
        let origin = self.eye + lens.x * self.right.normalize() + lens.y * self.up.normalize();
        Ray::new(origin, (focus - origin).normalize())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn centre_ray_looks_at_target_and_corners_span_the_fov() {
        let cam = Camera::new(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, Vec3::Y, 90.0, 2.0);
        let c = cam.ray(Vec2::splat(0.5));
        assert!((c.dir - Vec3::NEG_Z).length() < 1e-6);
        // The top edge is 45° above the axis for a 90° vertical field of view.
        let top = cam.ray(Vec2::new(0.5, 0.0)).dir;
        assert!((top.y.atan2(-top.z).to_degrees() - 45.0).abs() < 1e-4);
        // The right edge is atan(aspect · tan 45°) to the side.
        let right = cam.ray(Vec2::new(1.0, 0.5)).dir;
        assert!((right.x.atan2(-right.z) - 2f32.atan()).abs() < 1e-5);
    }
}
