//! The raw engines: a back-end's engine alone over one triangle mesh, the baseline `bench`
//! holds the back-ends' query paths against.

use std::sync::Arc;

use super::{AccelKind, BuildError, embree, obvhs};
use crate::geometry::{BvhFlavor, Ray, TriangleMesh};

/// A back-end's engine alone over one triangle mesh, with nothing of ours in between (no
/// instances, no hit conversion, no custom primitives): the baseline `bench` holds the
/// back-ends' query paths against.
pub enum RawEngine {
    /// One Embree triangle geometry, queried with raw `rtcIntersect1`.
    Embree(embree::Scene),
    /// One obvhs CWBVH, queried with obvhs's own traversal and triangle test.
    Obvhs(obvhs::Blas),
}

impl RawEngine {
    /// Builds the `kind` engine over `mesh` as a BVH of `flavor`.
    ///
    /// # Errors
    /// [`BuildError`] when the engine cannot start, or the mesh has no triangles.
    pub fn build(
        kind: AccelKind,
        mesh: Arc<TriangleMesh>,
        flavor: BvhFlavor,
    ) -> Result<RawEngine, BuildError> {
        match kind {
            AccelKind::Embree => {
                embree::EmbreeAccel::raw_scene(mesh, flavor).map(RawEngine::Embree)
            }
            AccelKind::Obvhs => obvhs::Blas::build(&mesh, flavor.obvhs())
                .map(RawEngine::Obvhs)
                .ok_or_else(|| BuildError {
                    backend: kind.as_str(),
                    message: "no triangles".into(),
                }),
        }
    }

    /// How many of `rays` hit the mesh (closest-hit queries).
    pub fn intersect_count(&self, rays: &[Ray]) -> usize {
        match self {
            RawEngine::Embree(s) => s.raw_intersect_count(rays),
            RawEngine::Obvhs(b) => b.raw_intersect_count(rays),
        }
    }

    /// [`RawEngine::intersect_count`] with the rays taken 16 at a time in the engine's packets
    /// (Embree's `rtcIntersect16`); obvhs has none, and traces them one by one.
    pub fn intersect_packet_count(&self, rays: &[Ray]) -> usize {
        match self {
            RawEngine::Embree(s) => s.raw_intersect16_count(rays),
            RawEngine::Obvhs(b) => b.raw_intersect_count(rays),
        }
    }
}
