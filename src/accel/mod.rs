//! Ray queries against scene geometry, behind one interface for every back-end.
//!
//! The back-end is Embree 4 ([`embree`]). [`Accel`] asks the two questions every back-end
//! answers, the closest hit along a ray segment and whether anything lies on it, so that a
//! second one (the planned `obvhs` build) can be benchmarked against it on the same rays.

#[allow(unsafe_code)]
pub mod embree;

use glam::Vec3;

/// A ray segment `origin + t·dir` for `t` in `[t_min, t_max]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ray {
    /// Where the ray starts.
    pub origin: Vec3,
    /// Its direction; need not be unit length (then `t` is measured in units of `|dir|`).
    pub dir: Vec3,
    /// The start of the segment.
    pub t_min: f32,
    /// The end of the segment.
    pub t_max: f32,
}

impl Ray {
    /// A ray over `[0, ∞)`.
    pub fn new(origin: Vec3, dir: Vec3) -> Self {
        Ray {
            origin,
            dir,
            t_min: 0.0,
            t_max: f32::INFINITY,
        }
    }

    /// The same ray restricted to `[t_min, t_max]`.
    pub fn segment(self, t_min: f32, t_max: f32) -> Self {
        Ray {
            t_min,
            t_max,
            ..self
        }
    }

    /// The point at parameter `t`.
    pub fn at(&self, t: f32) -> Vec3 {
        self.origin + t * self.dir
    }
}

/// The closest intersection found along a ray.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    /// Ray parameter of the hit.
    pub t: f32,
    /// Unnormalized geometric normal, in world space.
    pub ng: Vec3,
    /// Barycentric (or user-defined) surface coordinates.
    pub u: f32,
    /// Barycentric (or user-defined) surface coordinates.
    pub v: f32,
    /// Primitive index within its geometry.
    pub prim: u32,
    /// Geometry index within the scene that holds it.
    pub geom: u32,
    /// Index of the instance the geometry was reached through, if any.
    pub inst: Option<u32>,
}

/// Why a ray query could not be answered.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum QueryError {
    /// A user-geometry callback panicked; the panic was caught before it reached Embree.
    #[error("a user geometry callback panicked: {0}")]
    CallbackPanicked(String),
}

/// Closest-hit and any-hit queries over a built scene.
pub trait Accel: Send + Sync {
    /// The closest hit on the segment, if any.
    ///
    /// # Errors
    /// [`QueryError::CallbackPanicked`] when a user-geometry callback panicked.
    fn intersect(&self, ray: &Ray) -> Result<Option<Hit>, QueryError>;

    /// Whether anything lies on the segment.
    ///
    /// # Errors
    /// [`QueryError::CallbackPanicked`] when a user-geometry callback panicked.
    fn occluded(&self, ray: &Ray) -> Result<bool, QueryError>;
}

/// An axis-aligned box.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aabb {
    /// The corner with the smallest coordinates.
    pub min: Vec3,
    /// The corner with the largest coordinates.
    pub max: Vec3,
}

/// Renders a caught panic payload as text.
pub(crate) fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_owned()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "(non-string panic payload)".to_owned()
    }
}
