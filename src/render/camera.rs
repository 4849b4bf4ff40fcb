//! The perspective camera, a pinhole or a thin lens ([PBR4] pbrt-v4 §5.2.3).

use glam::{DVec3, Vec2, Vec3};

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

/// The unit view direction, right and up vectors of a camera at `eye` looking at `look_at`
/// with `up` as the image's up, computed in f64; `None` unless they span a frame (the two points
/// distinct, `up` not parallel to the view).
pub fn frame_f64(eye: Vec3, look_at: Vec3, up: Vec3) -> Option<(DVec3, DVec3, DVec3)> {
    let forward = (look_at.as_dvec3() - eye.as_dvec3()).try_normalize()?;
    let right = forward.cross(up.as_dvec3().try_normalize()?);
    // A right vector this short means `up` is parallel to the view (to f32 precision).
    let right = (right.length() > 1e-6).then(|| right.normalize())?;
    Some((forward, right, right.cross(forward)))
}

/// [`frame_f64`] in f32, for a camera whose inputs were checked to span one (else the frame
/// of the default camera, looking down −z with y up).
fn frame(eye: Vec3, look_at: Vec3, up: Vec3) -> (Vec3, Vec3, Vec3) {
    let (f, r, u) = frame_f64(eye, look_at, up).unwrap_or((DVec3::NEG_Z, DVec3::X, DVec3::Y));
    (f.as_vec3(), r.as_vec3(), u.as_vec3())
}

impl Camera {
    /// A camera at `eye` looking at `look_at` with `up` as the image's up direction, a vertical
    /// field of view of `fov_deg` degrees and image aspect `width / height`.
    ///
    /// The frame is computed in f64: in f32 the squared lengths of `look_at - eye` or of `up`
    /// overflow from about 1.8e19 on, and the frame would be zero or NaN.
    pub fn new(eye: Vec3, look_at: Vec3, up: Vec3, fov_deg: f32, aspect: f32) -> Camera {
        let (forward, right, up) = frame(eye, look_at, up);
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

    /// Far targets and long up vectors give the frame of their directions: their squared
    /// lengths overflow f32 (issue 21, class 1), not f64.
    #[test]
    fn huge_finite_inputs_give_the_frame_of_their_directions() {
        let eye = Vec3::new(0.0, 1.0, 0.0);
        let near = Camera::new(eye, Vec3::new(0.0, 1.0, -1.0), Vec3::Y, 40.0, 1.5);
        for (look_at, up) in [
            (Vec3::new(0.0, 1.0, -1e20), Vec3::Y),
            (Vec3::new(0.0, 1.0, -1.0), Vec3::new(0.0, 1e20, 0.0)),
            (
                Vec3::new(0.0, 1.0, -f32::MAX),
                Vec3::new(0.0, f32::MAX, 0.0),
            ),
        ] {
            let far = Camera::new(eye, look_at, up, 40.0, 1.5);
            for uv in [Vec2::splat(0.5), Vec2::ZERO, Vec2::new(1.0, 0.3)] {
                let (a, b) = (near.ray(uv).dir, far.ray(uv).dir);
                assert!((a - b).length() < 1e-6, "{look_at} {up}: {a} against {b}");
            }
        }
        // Parallel, zero and coincident inputs span no frame.
        let p = Vec3::new(1.0, 2.0, 3.0);
        assert!(frame_f64(p, p, Vec3::Y).is_none());
        assert!(frame_f64(Vec3::ZERO, Vec3::new(0.0, 1e30, 0.0), Vec3::Y).is_none());
        assert!(frame_f64(Vec3::ZERO, Vec3::NEG_Z, Vec3::ZERO).is_none());
        assert!(frame_f64(Vec3::ZERO, Vec3::NEG_Z, Vec3::new(0.0, 1e-30, 0.0)).is_some());
    }
}
