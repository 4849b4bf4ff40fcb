//! A triangle structure: one mesh's triangles in a CWBVH, in object space (a bottom level), or
//! the world-space triangles of the surfaces a scene places as they are (see [`super::top`]).
//!
//! The triangles are stored in the BVH's primitive order (as obvhs's `cornell_box_cwbvh`
//! example does), so that traversal reads them without an indirection; `original` maps a
//! stored triangle back to its index in the triangles built from, which is what a hit reports.
//!
//! A structure over a cut-out mesh tests the mesh's [`AlphaMask`] inside the traversal's
//! intersection closure, for each candidate hit: a transparent one counts as a miss, so the
//! traversal goes on and finds the closest opaque hit (any opaque hit, for occlusion).

use std::sync::Arc;
use std::time::Duration;

use glam::{Vec3, Vec3A};
use obvhs::BvhBuildParams;
use obvhs::cwbvh::CwBvh;
use obvhs::cwbvh::builder::build_cwbvh_from_tris;
use obvhs::ray::{Ray as ObRay, RayHit};
use obvhs::rt_triangle::RtTriangle;
use obvhs::triangle::Triangle;

use super::guard::guarded;
use super::ob_ray;
use crate::geometry::{AlphaMask, Ray, TriangleMesh};

/// Appends the triangles of `mesh`, in its order, to `tris`.
pub(super) fn push_triangles(tris: &mut Vec<Triangle>, mesh: &TriangleMesh) {
    tris.extend((0..mesh.triangle_count() as u32).map(|t| {
        let [v0, v1, v2] = mesh.triangle(t).map(Vec3A::from);
        Triangle { v0, v1, v2 }
    }));
}

/// A triangle hit in object space.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TriangleHit {
    /// Ray parameter.
    pub t: f32,
    /// `(b − a) × (c − a)` of the triangle hit, in object space.
    pub ng: Vec3,
    /// Barycentric coordinates: p = (1 − u − v) a + u b + v c.
    pub u: f32,
    /// See `u`.
    pub v: f32,
    /// The triangle's index in what the structure was built from (its mesh).
    pub prim: u32,
}

/// One mesh's triangles and their CWBVH.
pub struct Blas {
    bvh: CwBvh,
    /// The triangles in BVH primitive order.
    tris: Vec<RtTriangle>,
    /// `original[i]`: the index of `tris[i]` in what the structure was built from.
    original: Vec<u32>,
    /// The alpha mask of the triangles (numbered as built from), if they are cut out.
    cutout: Option<Arc<dyn AlphaMask>>,
}

impl Blas {
    /// Builds the CWBVH of `mesh` with obvhs's PLOC builder and `params`; `None` for a mesh
    /// without triangles (obvhs needs at least one primitive).
    pub fn build(mesh: &TriangleMesh, params: BvhBuildParams) -> Option<Blas> {
        let mut tris = Vec::with_capacity(mesh.triangle_count());
        push_triangles(&mut tris, mesh);
        Blas::from_triangles(&tris, params)
    }

    /// Builds the CWBVH of `tris` (whose indices are what hits report as `prim`); `None` when
    /// there are none.
    pub(super) fn from_triangles(tris: &[Triangle], params: BvhBuildParams) -> Option<Blas> {
        if tris.is_empty() {
            return None;
        }
        let bvh = build_cwbvh_from_tris(tris, params, &mut Duration::default());
        let original = bvh.primitive_indices.clone();
        let tris = original
            .iter()
            .map(|&i| RtTriangle::from(&tris[i as usize]))
            .collect();
        Some(Blas {
            bvh,
            tris,
            original,
            cutout: None,
        })
    }

    /// The same structure, cut out by `cutout` (`None`: opaque).
    pub(super) fn cut_out_by(self, cutout: Option<Arc<dyn AlphaMask>>) -> Blas {
        Blas { cutout, ..self }
    }

    /// The parameter of the hit of `r` on stored triangle `i`, or ∞ for a miss or a hit that
    /// `mask` calls transparent. A panic in the mask is kept in `panic`, and the hit kept.
    #[inline]
    fn opaque_hit(
        &self,
        mask: &dyn AlphaMask,
        r: &ObRay,
        i: usize,
        panic: &mut Option<String>,
    ) -> f32 {
        let tri = &self.tris[i];
        let t = tri.intersect(r);
        if t == f32::INFINITY {
            return t;
        }
        let uv = tri.compute_barycentric(r);
        let ray = Ray {
            origin: r.origin.into(),
            dir: r.direction.into(),
            t_min: r.tmin,
            t_max: t,
        };
        match guarded(panic, || mask.opaque(self.original[i], uv.x, uv.y, &ray)) {
            Some(false) => f32::INFINITY,
            Some(true) | None => t,
        }
    }

    /// The closest (opaque) triangle hit on `ray` (in object space); a panic in the alpha
    /// mask is kept in `panic`.
    #[inline]
    pub fn intersect(&self, ray: &ObRay, panic: &mut Option<String>) -> Option<TriangleHit> {
        let mut hit = RayHit::none();
        let found = match &self.cutout {
            None => self
                .bvh
                .ray_traverse(*ray, &mut hit, |r, i| self.tris[i].intersect(r)),
            Some(mask) => self
                .bvh
                .ray_traverse(*ray, &mut hit, |r, i| self.opaque_hit(&**mask, r, i, panic)),
        };
        if !found {
            return None;
        }
        let i = hit.primitive_id as usize;
        let tri = &self.tris[i];
        let uv = tri.compute_barycentric(ray);
        Some(TriangleHit {
            t: hit.t,
            // RtTriangle keeps (a − b) × (c − a), the opposite of the winding normal.
            ng: -Vec3::from(tri.ng),
            u: uv.x,
            v: uv.y,
            prim: self.original[i],
        })
    }

    /// Whether any (opaque) triangle lies on `ray` (in object space); a panic in the alpha
    /// mask is kept in `panic`.
    #[inline]
    pub fn occluded(&self, ray: &ObRay, panic: &mut Option<String>) -> bool {
        !match &self.cutout {
            None => self
                .bvh
                .ray_traverse_miss(*ray, |r, i| self.tris[i].intersect(r)),
            Some(mask) => self
                .bvh
                .ray_traverse_miss(*ray, |r, i| self.opaque_hit(&**mask, r, i, panic)),
        }
    }

    /// Closest hits of `rays` through obvhs's own traversal and triangle test, with nothing of
    /// this back-end in between (no instances, no barycentrics, no hit conversion): the
    /// baseline `bench` compares the back-end against. Returns how many hit.
    pub fn raw_intersect_count(&self, rays: &[crate::geometry::Ray]) -> usize {
        rays.iter()
            .filter(|r| {
                let ray = ob_ray(r.origin.into(), r.dir.into(), r.t_min, r.t_max);
                let mut hit = RayHit::none();
                self.bvh
                    .ray_traverse(ray, &mut hit, |r, i| self.tris[i].intersect(r))
            })
            .count()
    }
}
