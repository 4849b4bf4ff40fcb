//! Primitives whose intersection is Rust code (the metamaterial volumes, analytic spheres):
//! what a back-end needs to put them in its BVH and to call them during traversal.

use glam::Vec3;

use super::{Aabb, Ray};

/// What a custom primitive reports for a hit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CustomHit {
    /// Ray parameter.
    pub t: f32,
    /// Geometric normal (need not be unit length).
    pub ng: Vec3,
}

/// A set of primitives intersected by Rust code: bounds for the BVH, and the intersection
/// the traversal calls for each primitive whose box the ray meets.
pub trait CustomPrimitives: Send + Sync {
    /// How many primitives there are.
    fn count(&self) -> u32;

    /// The bounding box of primitive `prim`.
    fn bounds(&self, prim: u32) -> Aabb;

    /// The closest intersection of primitive `prim` with the ray, strictly inside
    /// `(ray.t_min, ray.t_max)`.
    fn intersect(&self, prim: u32, ray: &Ray) -> Option<CustomHit>;

    /// Whether primitive `prim` meets the ray segment. Defaults to
    /// [`CustomPrimitives::intersect`].
    fn occluded(&self, prim: u32, ray: &Ray) -> bool {
        self.intersect(prim, ray).is_some()
    }
}
