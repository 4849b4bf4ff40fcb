//! Back-end-neutral geometry: rays and hits ([`ray`]), triangle meshes ([`mesh`]), and the
//! shapes a scene is made of with the surface interaction of a hit ([`shape`]), and a grid over
//! balls for questions about many media ([`ball_grid`]).
//!
//! Nothing here knows about a ray-tracing back-end: both accelerators build from these types
//! and report hits in their terms.

pub mod ball_grid;
pub mod mesh;
pub mod ray;
pub mod shape;

use std::sync::Arc;

use glam::Affine3A;

use crate::accel::BvhFlavor;
pub use mesh::{BufferBytes, Mesh, MeshError, MeshMaterials, TriangleMesh};
pub use ray::{Aabb, Hit, Ray, Target};
pub use shape::{Shape, Surface, SurfaceInteraction};

/// Everything a back-end builds from: the unique meshes, and the surfaces that place them
/// (and the analytic shapes). A hit's [`Target::Surface`] indexes `surfaces`.
#[derive(Debug, Clone, Default)]
pub struct SceneGeometry {
    /// Each mesh once, however many surfaces place it.
    pub meshes: Vec<Arc<Mesh>>,
    /// The surfaces, in scene-file order.
    pub surfaces: Vec<Surface>,
}

impl SceneGeometry {
    /// The interaction of `ray` with surface `surface` at `hit`.
    pub fn interaction(&self, surface: u32, ray: &Ray, hit: &Hit) -> SurfaceInteraction {
        self.surfaces[surface as usize].interaction(&self.meshes, ray, hit)
    }

    /// Per surface, whether it is a mesh placed once, as it is (the identity transform), whose
    /// own BVH flavour is `flavor`: a back-end may put its triangles straight into its top
    /// level, with no instance to enter.
    pub fn placed_as_is(&self, flavor: BvhFlavor) -> Vec<bool> {
        let mut placements = vec![0usize; self.meshes.len()];
        for s in &self.surfaces {
            if let Shape::Mesh { mesh, .. } = s.shape {
                placements[mesh] += 1;
            }
        }
        self.surfaces
            .iter()
            .map(|s| match &s.shape {
                Shape::Mesh {
                    mesh,
                    world_from_object,
                    ..
                } => {
                    placements[*mesh] == 1
                        && *world_from_object == Affine3A::IDENTITY
                        && self.meshes[*mesh].bvh.is_none_or(|b| b == flavor)
                }
                Shape::Sphere { .. } | Shape::Quad { .. } => false,
            })
            .collect()
    }

    /// Triangles drawn, counting each placement of a mesh.
    pub fn triangles(&self) -> usize {
        self.surfaces
            .iter()
            .map(|s| match &s.shape {
                Shape::Mesh { mesh, .. } => self.meshes[*mesh].triangles.triangle_count(),
                Shape::Quad { .. } => 2,
                Shape::Sphere { .. } => 0,
            })
            .sum()
    }

    /// The bytes of the meshes' buffers, each mesh once.
    pub fn buffer_bytes(&self) -> BufferBytes {
        self.meshes
            .iter()
            .map(|m| m.buffer_bytes())
            .fold(BufferBytes::default(), |a, b| a + b)
    }

    /// Triangles stored: each mesh once, and each quad.
    pub fn unique_triangles(&self) -> usize {
        let quads = self
            .surfaces
            .iter()
            .filter(|s| matches!(s.shape, Shape::Quad { .. }))
            .count();
        self.meshes
            .iter()
            .map(|m| m.triangles.triangle_count())
            .sum::<usize>()
            + 2 * quads
    }
}
