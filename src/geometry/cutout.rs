//! Alpha cut-outs: a mesh's mask that says, per hit, whether its surface is there (leaves,
//! chains, fences cut out of a texture).
//!
//! A back-end asks [`AlphaMask::opaque`] for every candidate triangle hit of a masked mesh, in
//! closest-hit and occlusion queries alike, and goes on to the next surface where the mask
//! says "transparent" (Embree through filter functions, obvhs inside its traversal). A
//! fractional alpha is stochastic but deterministic per hit: [`hit_uniform`] gives each hit of
//! each ray a fixed uniform number to compare the alpha with, so the same query always gives
//! the same answer and a shadow ray agrees with the camera ray along the same line.

use std::fmt;

use super::Ray;
use crate::util::hash::mix;

/// Decides, per hit, whether a mesh's surface is there (alpha cut-outs).
///
/// Two masks are equal when they are the same object (`Arc::ptr_eq`), which is what lets the
/// build list compare its entries.
pub trait AlphaMask: Send + Sync + fmt::Debug {
    /// Whether triangle `prim` is opaque at barycentrics (u, v) (p = (1−u−v)a + u b + v c) for
    /// the ray `ray`: the ray in the mesh's own space (object space for an instanced mesh,
    /// world space for one baked into it), with `t_max` the candidate hit's parameter.
    /// Fractional alpha is stochastic but deterministic per hit: implementations compare alpha
    /// with [`hit_uniform`]`(ray, prim, u, v)`.
    fn opaque(&self, prim: u32, u: f32, v: f32, ray: &Ray) -> bool;
}

impl PartialEq for dyn AlphaMask {
    fn eq(&self, other: &Self) -> bool {
        std::ptr::addr_eq(self, other)
    }
}

/// The bits of `x` with −0 read as +0 (the same ray written either way gets the same number).
#[inline]
fn bits(x: f32) -> u64 {
    u64::from((x + 0.0).to_bits())
}

/// A uniform number in [0, 1) fixed by the ray (origin, direction bits) and the hit (prim, u,
/// v): the same hit of the same ray always gets the same number, so cut-outs are deterministic
/// and a shadow ray and the camera ray agree.
///
/// The words are folded one at a time through the SplitMix finalizer
/// ([`crate::util::hash::mix`]); the top 24 bits of the result give the number.
#[inline]
pub fn hit_uniform(ray: &Ray, prim: u32, u: f32, v: f32) -> f32 {
    let words = [
        bits(ray.origin.x) | (bits(ray.origin.y) << 32),
        bits(ray.origin.z) | (bits(ray.dir.x) << 32),
        bits(ray.dir.y) | (bits(ray.dir.z) << 32),
        u64::from(prim),
        bits(u) | (bits(v) << 32),
    ];
    let h = words.iter().fold(0x9e37_79b9_7f4a_7c15, |h: u64, &w| {
        mix(h ^ w).wrapping_add(w)
    });
    (mix(h) >> 40) as f32 / (1u32 << 24) as f32
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use glam::Vec3;

    use super::*;
    use crate::util::hash::seeded_uniform;

    #[test]
    fn hit_uniform_is_a_fixed_uniform_number_per_hit() {
        let mut r = seeded_uniform(7);
        let n = 100_000;
        let mut sum = 0.0f64;
        let mut seen = std::collections::HashSet::new();
        for i in 0..n {
            let ray = Ray::new(
                Vec3::new(r(), r(), r()) * 10.0,
                Vec3::new(r() - 0.5, r() - 0.5, -1.0),
            );
            let (u, v) = (r() * 0.5, r() * 0.5);
            let x = hit_uniform(&ray, i % 7, u, v);
            assert!((0.0..1.0).contains(&x), "{x}");
            assert_eq!(x, hit_uniform(&ray, i % 7, u, v), "deterministic");
            seen.insert(x.to_bits());
            sum += f64::from(x);
        }
        let mean = sum / f64::from(n);
        assert!((mean - 0.5).abs() < 0.01, "mean {mean}");
        assert!(seen.len() > 99_000, "{} distinct of {n}", seen.len());
    }

    #[test]
    fn hit_uniform_changes_with_each_input_and_not_with_the_sign_of_zero() {
        let ray = Ray::new(Vec3::new(0.0, 1.0, 2.0), Vec3::new(0.0, 0.0, -1.0));
        let x = hit_uniform(&ray, 3, 0.25, 0.5);
        let mut neg = ray;
        neg.origin.x = -0.0;
        neg.dir.y = -0.0;
        assert_eq!(x, hit_uniform(&neg, 3, 0.25, 0.5));
        let mut moved = ray;
        moved.origin.y = 1.0 + f32::EPSILON;
        let mut turned = ray;
        turned.dir.x = 1e-7;
        for y in [
            hit_uniform(&moved, 3, 0.25, 0.5),
            hit_uniform(&turned, 3, 0.25, 0.5),
            hit_uniform(&ray, 4, 0.25, 0.5),
            hit_uniform(&ray, 3, 0.25, 0.5 + f32::EPSILON),
            hit_uniform(&ray, 3, 0.25 + f32::EPSILON, 0.5),
        ] {
            assert_ne!(x, y);
        }
        // The segment's ends do not enter: a shadow ray and a camera ray agree.
        assert_eq!(x, hit_uniform(&ray.segment(0.5, 2.0), 3, 0.25, 0.5));
    }

    #[derive(Debug)]
    struct Clear;

    impl AlphaMask for Clear {
        fn opaque(&self, _: u32, _: f32, _: f32, _: &Ray) -> bool {
            false
        }
    }

    #[test]
    fn masks_are_equal_when_they_are_the_same_object() {
        let (a, b): (Arc<dyn AlphaMask>, Arc<dyn AlphaMask>) = (Arc::new(Clear), Arc::new(Clear));
        assert!(a == a.clone());
        assert!(a != b);
    }
}
