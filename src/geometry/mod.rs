//! Back-end-neutral geometry: rays and hits ([`ray`]), triangle meshes ([`mesh`]), the shapes
//! a scene is made of with the surface interaction of a hit ([`shape`]), primitives intersected
//! by Rust code ([`custom`]), alpha cut-outs ([`cutout`]), the flavour of BVH to build ([`bvh`]), smooth vertex normals ([`vertex_normals`]), the scene's geometry
//! lowered for the back-ends ([`build_list`]), and a grid over balls for questions about many
//! media ([`ball_grid`]).
//!
//! Nothing here knows about a ray-tracing back-end: both accelerators build from a
//! [`BuildList`] of a [`SceneGeometry`] and report hits in these types.

pub mod ball_grid;
pub mod build_list;
pub mod bvh;
pub mod custom;
pub mod cutout;
pub mod mesh;
pub mod oct_normal;
pub mod ray;
pub mod shape;
pub mod vertex_normals;

use std::collections::HashSet;
use std::sync::Arc;

use glam::{Affine3A, Mat3};

pub use build_list::BuildList;
pub use bvh::BvhFlavor;
pub use custom::{CustomHit, CustomPrimitives};
pub use cutout::{AlphaMask, hit_uniform};
pub use mesh::{BufferBytes, Mesh, MeshError, MeshMaterials, TriangleMesh};
pub use oct_normal::OctNormal;
pub use ray::{Aabb, Hit, Ray, Target};
pub use shape::{Shape, Surface, SurfaceInteraction};

/// Bytes per surface, for the memory estimate: an Embree instance and the surface's
/// description.
pub const SURFACE_BYTES: u64 = 512;
/// Bytes per copy of a mesh's `instances`: its surface, and its placement while the copies
/// are made.
pub const INSTANCE_BYTES: u64 = SURFACE_BYTES + std::mem::size_of::<Affine3A>() as u64;

/// A scene's geometry: the unique meshes, and the surfaces that place them (and the analytic
/// shapes). A hit's [`Target::Surface`] indexes `surfaces`. Back-ends build from its
/// [`BuildList`].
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
    /// own BVH flavour is `flavor`: the [`BuildList`] for a top level of `flavor` lowers it to
    /// its triangles ([`build_list::Entry::Triangles`]), which a back-end puts straight into
    /// its top level, with no instance to enter.
    pub fn placed_as_is(&self, flavor: BvhFlavor) -> Vec<bool> {
        let placements = self.placements();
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

    /// Per mesh, how many surfaces place it.
    fn placements(&self) -> Vec<usize> {
        let mut placements = vec![0usize; self.meshes.len()];
        for s in &self.surfaces {
            if let Shape::Mesh { mesh, .. } = s.shape {
                placements[mesh] += 1;
            }
        }
        placements
    }

    /// Moves each mesh that a single surface places, by a transform other than the identity,
    /// into world space and gives that surface the identity: the back-ends then trace its
    /// triangles in their top level ([`SceneGeometry::placed_as_is`]) instead of entering an
    /// instance (pbrt-v4 likewise keeps only object instances in object space). On the
    /// matched Killeroo scene of issue 11 this made Embree renders 9 % faster.
    ///
    /// Which meshes move depends on the surfaces alone, never on who else holds a mesh
    /// ([`Mesh::move_to_world`] copies a shared one): a batch job and a `render` of the same
    /// settings trace the same triangles and write the same bytes (docs/batch.md). A mesh
    /// whose moved vertices would overflow f32 stays an instance.
    pub fn bake_single_placements(&mut self) {
        self.bake_single_placements_with(Mesh::move_to_world);
    }

    /// [`SceneGeometry::bake_single_placements`], each mesh moved by `place` (the arguments
    /// and result of [`Mesh::move_to_world`], which `place` must match bit for bit: a batch
    /// hands out the copies it moved for an earlier job).
    pub fn bake_single_placements_with(
        &mut self,
        mut place: impl FnMut(&mut Arc<Mesh>, &Affine3A, &Mat3) -> bool,
    ) {
        let placements = self.placements();
        for s in &mut self.surfaces {
            let Shape::Mesh {
                mesh,
                world_from_object,
                normal_matrix,
            } = &mut s.shape
            else {
                continue;
            };
            if placements[*mesh] != 1 || *world_from_object == Affine3A::IDENTITY {
                continue;
            }
            if place(&mut self.meshes[*mesh], world_from_object, normal_matrix) {
                *world_from_object = Affine3A::IDENTITY;
                *normal_matrix = Mat3::IDENTITY;
            }
        }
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

    /// The meshes that surfaces place, each once, and each buffer of theirs once: the
    /// variants of one file's mesh (each with its own materials, `scene::objects`) share its
    /// triangles and texture coordinates, and a variant no surface places is not built.
    fn placed_meshes(&self) -> impl Iterator<Item = (&Mesh, bool, bool)> {
        let mut placed = vec![false; self.meshes.len()];
        for s in &self.surfaces {
            if let Shape::Mesh { mesh, .. } = s.shape {
                placed[mesh] = true;
            }
        }
        let (mut triangles, mut uvs) = (HashSet::new(), HashSet::new());
        self.meshes
            .iter()
            .zip(placed)
            .filter(|(_, placed)| *placed)
            .map(move |(m, _)| {
                let new_triangles = triangles.insert(Arc::as_ptr(&m.triangles));
                let new_uvs = m.uvs.as_ref().is_some_and(|uv| uvs.insert(uv.as_ptr()));
                (&**m, new_triangles, new_uvs)
            })
    }

    /// The bytes of the placed meshes' buffers, each buffer once.
    pub fn buffer_bytes(&self) -> BufferBytes {
        self.placed_meshes()
            .map(|(m, new_triangles, new_uvs)| {
                let mut b = m.buffer_bytes();
                if !new_triangles {
                    (b.positions, b.indices) = (0, 0);
                }
                if !new_uvs {
                    b.uvs = 0;
                }
                b
            })
            .fold(BufferBytes::default(), |a, b| a + b)
    }

    /// Triangles stored: the placed meshes' triangles, each buffer once (however many
    /// variants share it), and each quad's two.
    pub fn unique_triangles(&self) -> usize {
        let quads = self
            .surfaces
            .iter()
            .filter(|s| matches!(s.shape, Shape::Quad { .. }))
            .count();
        self.placed_meshes()
            .filter(|(_, new_triangles, _)| *new_triangles)
            .map(|(m, ..)| m.triangles.triangle_count())
            .sum::<usize>()
            + 2 * quads
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    /// A unit right triangle in z = 0, with one (tilted) vertex normal per corner.
    fn mesh() -> Arc<Mesh> {
        let corners = [Vec3::ZERO, Vec3::X, Vec3::Y];
        Arc::new(Mesh {
            triangles: Arc::new(TriangleMesh::new(&corners, vec![[0, 1, 2]]).unwrap()),
            normals: [[0.0, 0.6, 0.8], [0.0, 0.0, 1.0], [0.6, 0.0, 0.8]]
                .map(|n| OctNormal::encode(Vec3::from(n)))
                .to_vec(),
            uvs: None,
            materials: MeshMaterials::Uniform(0),
            bvh: None,
            cutout: None,
        })
    }

    fn surface(mesh: usize, m: Affine3A) -> Surface {
        Surface {
            shape: Shape::mesh(mesh, m),
            material: None,
            light: None,
            triangle_lights: None,
            name: format!("mesh #{mesh}"),
        }
    }

    #[test]
    fn variants_of_one_mesh_count_its_triangles_once_and_unplaced_ones_not_at_all() {
        // Mesh 0 and its variant 1 (the same triangles with other materials) placed, variant 2
        // of the same triangles and mesh 3 (its own) placed by no surface.
        let base = mesh();
        let variant = || {
            Arc::new(Mesh {
                materials: MeshMaterials::Uniform(1),
                ..(*base).clone()
            })
        };
        let g = SceneGeometry {
            meshes: vec![base.clone(), variant(), variant(), mesh()],
            surfaces: vec![
                surface(0, Affine3A::IDENTITY),
                surface(1, Affine3A::IDENTITY),
            ],
        };
        assert_eq!(g.unique_triangles(), 1);
        let b = g.buffer_bytes();
        assert_eq!(b.indices, 12);
        assert_eq!(b.positions, base.buffer_bytes().positions);
        // Each placed variant keeps normals of its own.
        assert_eq!(b.normals, 2 * base.buffer_bytes().normals);
    }

    #[test]
    fn baking_moves_lone_placements_and_keeps_their_interactions() {
        // Mesh 0 placed once by a rotation, non-uniform scale and translation; mesh 1 placed
        // twice; mesh 2 placed once but shared with another holder (a batch's cache).
        let m = Affine3A::from_scale_rotation_translation(
            Vec3::new(2.0, 0.5, 3.0),
            glam::Quat::from_axis_angle(Vec3::new(1.0, 2.0, 3.0).normalize(), 0.7),
            Vec3::new(10.0, -4.0, 2.5),
        );
        let shared = mesh();
        let geometry = |third: Arc<Mesh>| SceneGeometry {
            meshes: vec![mesh(), mesh(), third],
            surfaces: vec![
                surface(0, m),
                surface(1, m),
                surface(1, Affine3A::IDENTITY),
                surface(2, m),
            ],
        };
        let (before, mut g) = (geometry(mesh()), geometry(shared.clone()));
        g.bake_single_placements();
        let moved: Vec<bool> = g
            .surfaces
            .iter()
            .map(|s| matches!(s.shape, Shape::Mesh { world_from_object, .. } if world_from_object == Affine3A::IDENTITY))
            .collect();
        assert_eq!(moved, [true, false, true, true]);
        // The shared mesh moved in a copy, its other holder keeping the original, and the
        // copy is the lone mesh 0 moved in place, bit for bit.
        assert!(!Arc::ptr_eq(&g.meshes[2], &shared));
        assert_eq!(shared.triangles, mesh().triangles);
        assert_eq!(shared.normals, mesh().normals);
        assert_eq!(g.meshes[2].triangles, g.meshes[0].triangles);
        assert_eq!(g.meshes[2].normals, g.meshes[0].normals);
        assert_ne!(g.meshes[0].triangles, mesh().triangles);
        // The same point, geometric and shading normal at every barycentric hit, to rounding.
        let hit = |u, v| Hit {
            t: 1.0,
            ng: Vec3::Z,
            u,
            v,
            prim: 0,
            target: Target::Surface(0),
        };
        let ray = Ray::new(Vec3::new(0.0, 0.0, 50.0), Vec3::NEG_Z);
        for (u, v) in [(0.0, 0.0), (0.2, 0.3), (0.9, 0.05), (0.3, 0.7)] {
            let (a, b) = (
                before.interaction(0, &ray, &hit(u, v)),
                g.interaction(0, &ray, &hit(u, v)),
            );
            assert!(
                (a.p - b.p).length() < 1e-5 * (1.0 + a.p.length()),
                "{a:?} {b:?}"
            );
            assert!((a.ng - b.ng).length() < 1e-5, "{a:?} {b:?}");
            // Normals are moved per vertex, then interpolated (pbrt-v4's convention): equal
            // at a vertex, and in between the interpolation of the moved vertex normals.
            let Shape::Mesh { normal_matrix, .. } = before.surfaces[0].shape else {
                unreachable!()
            };
            // (The moved normals are encoded again: 1e-4 for their quantization, OctNormal.)
            let moved = |k: usize| (normal_matrix * mesh().normals[k].decode()).normalize();
            let want = ((1.0 - u - v) * moved(0) + u * moved(1) + v * moved(2)).normalize();
            assert!((b.ns - want).length() < 1e-4, "{b:?} against {want}");
            if (u, v) == (0.0, 0.0) {
                assert!((a.ns - b.ns).length() < 1e-4, "{a:?} {b:?}");
            }
        }
    }

    #[test]
    fn a_placement_that_would_overflow_stays_an_instance() {
        let huge = Affine3A::from_scale(Vec3::splat(f32::MAX));
        let mut g = SceneGeometry {
            meshes: vec![mesh()],
            surfaces: vec![surface(
                0,
                Affine3A::from_translation(Vec3::splat(f32::MAX)) * huge,
            )],
        };
        let before = g.meshes[0].triangles.padded_positions().to_vec();
        g.bake_single_placements();
        assert_eq!(g.meshes[0].triangles.padded_positions(), before.as_slice());
        assert!(
            matches!(g.surfaces[0].shape, Shape::Mesh { world_from_object, .. } if world_from_object != Affine3A::IDENTITY)
        );
    }
}
