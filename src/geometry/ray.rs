//! Rays and hits as every back-end reports them.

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

/// What a ray hit: a surface of the scene description, or one of the custom primitives (the
/// metamaterial volumes) the back-end was built with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Target {
    /// Surface `i` of the scene description (`SceneDesc::surfaces[i]`).
    Surface(u32),
    /// A custom primitive; [`Hit::prim`] is its index.
    Custom,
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
    /// Primitive index within its surface (a triangle of a mesh), or the custom primitive.
    pub prim: u32,
    /// What was hit.
    pub target: Target,
}

/// An axis-aligned box.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aabb {
    /// The corner with the smallest coordinates.
    pub min: Vec3,
    /// The corner with the largest coordinates.
    pub max: Vec3,
}

impl Aabb {
    /// The empty box (the identity of [`Aabb::union`]).
    pub const EMPTY: Aabb = Aabb {
        min: Vec3::INFINITY,
        max: Vec3::NEG_INFINITY,
    };

    /// The smallest box holding both.
    pub fn union(self, o: Aabb) -> Aabb {
        Aabb {
            min: self.min.min(o.min),
            max: self.max.max(o.max),
        }
    }

    /// The box of the ball of `center` and `radius`.
    pub fn of_ball(center: Vec3, radius: f32) -> Aabb {
        Aabb {
            min: center - Vec3::splat(radius),
            max: center + Vec3::splat(radius),
        }
    }

    /// The box holding `self` and the point `p`.
    pub fn include(self, p: Vec3) -> Aabb {
        Aabb {
            min: self.min.min(p),
            max: self.max.max(p),
        }
    }
}
