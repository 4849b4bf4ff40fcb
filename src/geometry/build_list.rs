//! The build list: a scene's geometry lowered once into what an accelerator back-end builds,
//! so that every back-end makes the same decisions about it (as Mitsuba 3's shape IR feeds
//! each of its accelerators).
//!
//! A [`BuildList`] holds one [`Entry`] per surface, in surface order, so that an entry's index
//! is the surface's id (what hits report as [`super::Target::Surface`]):
//! - [`Entry::Triangles`]: world-space triangles placed as they are, for a back-end's top
//!   level: a mesh placed once with the identity whose own BVH flavour is the scene's
//!   ([`SceneGeometry::placed_as_is`]), or a quad's two triangles ([`Shape::quad_triangles`]);
//! - [`Entry::Instance`]: one of the list's [`InstancedMesh`]es placed through a transform (a
//!   mesh placed more than once, or moved, or of a flavour of its own);
//! - [`Entry::Sphere`]: an analytic sphere.
//!
//! Beside the entries: the unique instanced meshes with the flavour of their own structure,
//! which surfaces are area lights, the custom primitives and the scene's flavour.
//!
//! A mesh's alpha mask ([`Mesh::cutout`](super::Mesh::cutout)) travels with its triangles:
//! in its [`Entry::Triangles`] when it is placed as it is (one entry per surface, never merged
//! with another's, so the mask's `prim` is the mesh's own triangle index, which
//! [`SceneGeometry::bake_single_placements`] keeps), else in its [`InstancedMesh`], whose
//! triangles are in object space. A back-end that merges entries (obvhs's flat structure)
//! must keep a masked one apart.

use std::fmt;
use std::sync::Arc;

use glam::{Affine3A, Mat3, Vec3};

use super::{Aabb, AlphaMask, BvhFlavor, CustomPrimitives, SceneGeometry, Shape, TriangleMesh};

/// What one surface is built as.
#[derive(Debug, Clone, PartialEq)]
pub enum Entry {
    /// Triangles in world space, placed as they are.
    Triangles {
        /// The triangles.
        triangles: Arc<TriangleMesh>,
        /// Their alpha mask (the mesh's; `None` for opaque ones and quads).
        cutout: Option<Arc<dyn AlphaMask>>,
    },
    /// An instanced mesh placed in the world.
    Instance {
        /// Index into [`BuildList::meshes`].
        mesh: usize,
        /// Object to world.
        world_from_object: Affine3A,
        /// Object to world for normals: the inverse transpose of the placement's linear part.
        normal_matrix: Mat3,
    },
    /// An analytic sphere.
    Sphere {
        /// Centre.
        center: Vec3,
        /// Radius.
        radius: f32,
    },
}

/// A mesh that instances place: its triangles in object space and the flavour of the
/// structure to build over them (the mesh's own, else the scene's).
#[derive(Debug, Clone, PartialEq)]
pub struct InstancedMesh {
    /// The triangles, in object space.
    pub triangles: Arc<TriangleMesh>,
    /// The flavour of its structure.
    pub flavor: BvhFlavor,
    /// Its alpha mask (the mesh's), which every placement shares.
    pub cutout: Option<Arc<dyn AlphaMask>>,
}

/// A quad whose corners are not all finite (`corner + edge1 + edge2` may overflow even when
/// the corner and the edges are finite): it has no triangles to build.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("quad {name:?} has a non-finite corner")]
pub struct NonFiniteQuad {
    /// The surface's index.
    pub surface: usize,
    /// The surface's name.
    pub name: String,
}

/// A scene's geometry lowered for the back-ends: see the [module](self) documentation.
#[derive(Clone)]
pub struct BuildList {
    entries: Vec<Entry>,
    meshes: Vec<InstancedMesh>,
    area_lights: Vec<bool>,
    custom: Option<Arc<dyn CustomPrimitives>>,
    flavor: BvhFlavor,
}

impl fmt::Debug for BuildList {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("BuildList")
            .field("entries", &self.entries)
            .field("meshes", &self.meshes)
            .field("area_lights", &self.area_lights)
            .field("custom", &self.custom.as_ref().map(|c| c.count()))
            .field("flavor", &self.flavor)
            .finish()
    }
}

impl BuildList {
    /// Lowers the surfaces of `geometry`, with the custom primitives `custom` (the media), for
    /// a top level of `flavor`. Instanced meshes are listed in the order surfaces first place
    /// them; meshes and quad triangles are shared, not copied.
    ///
    /// # Errors
    /// [`NonFiniteQuad`] for the first quad whose corners are not all finite.
    pub fn new(
        geometry: &SceneGeometry,
        custom: Option<Arc<dyn CustomPrimitives>>,
        flavor: BvhFlavor,
    ) -> Result<BuildList, NonFiniteQuad> {
        let as_is = geometry.placed_as_is(flavor);
        let mut meshes = Vec::new();
        // Per mesh of the geometry, its index in `meshes` once an instance places it.
        let mut instanced: Vec<Option<usize>> = vec![None; geometry.meshes.len()];
        let mut entries = Vec::with_capacity(geometry.surfaces.len());
        for (i, surface) in geometry.surfaces.iter().enumerate() {
            let entry = match &surface.shape {
                Shape::Mesh { mesh, .. } if as_is[i] => {
                    let m = &geometry.meshes[*mesh];
                    Entry::Triangles {
                        triangles: m.triangles.clone(),
                        cutout: m.cutout.clone(),
                    }
                }
                Shape::Mesh {
                    mesh,
                    world_from_object,
                    normal_matrix,
                } => {
                    let index = *instanced[*mesh].get_or_insert_with(|| {
                        let m = &geometry.meshes[*mesh];
                        meshes.push(InstancedMesh {
                            triangles: m.triangles.clone(),
                            flavor: m.bvh.unwrap_or(flavor),
                            cutout: m.cutout.clone(),
                        });
                        meshes.len() - 1
                    });
                    Entry::Instance {
                        mesh: index,
                        world_from_object: *world_from_object,
                        normal_matrix: *normal_matrix,
                    }
                }
                Shape::Sphere { center, radius } => Entry::Sphere {
                    center: *center,
                    radius: *radius,
                },
                Shape::Quad { .. } => {
                    let triangles =
                        surface
                            .shape
                            .quad_triangles()
                            .ok_or_else(|| NonFiniteQuad {
                                surface: i,
                                name: surface.name.clone(),
                            })?;
                    Entry::Triangles {
                        triangles: Arc::new(triangles),
                        cutout: None,
                    }
                }
            };
            entries.push(entry);
        }
        Ok(BuildList {
            entries,
            meshes,
            area_lights: geometry
                .surfaces
                .iter()
                .map(|s| s.light.is_some())
                .collect(),
            custom,
            flavor,
        })
    }

    /// One entry per surface, in surface order.
    pub fn entries(&self) -> &[Entry] {
        &self.entries
    }

    /// The meshes that [`Entry::Instance`]s place, each once.
    pub fn meshes(&self) -> &[InstancedMesh] {
        &self.meshes
    }

    /// Per surface, whether it is an area light.
    pub fn area_lights(&self) -> &[bool] {
        &self.area_lights
    }

    /// The custom primitives, if any.
    pub fn custom(&self) -> Option<&Arc<dyn CustomPrimitives>> {
        self.custom.as_ref()
    }

    /// The flavour of the top level (and of instanced meshes without one of their own).
    pub fn flavor(&self) -> BvhFlavor {
        self.flavor
    }

    /// The world-space bounds of surface `surface`: of its vertices, placed, for triangles and
    /// instances (as [`Shape::bounds`]), of its ball for a sphere.
    pub fn bounds(&self, surface: usize) -> Aabb {
        match &self.entries[surface] {
            Entry::Triangles { triangles, .. } => triangles.bounds(&Affine3A::IDENTITY),
            Entry::Instance {
                mesh,
                world_from_object,
                ..
            } => self.meshes[*mesh].triangles.bounds(world_from_object),
            Entry::Sphere { center, radius } => Aabb::of_ball(*center, *radius),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{Mesh, MeshMaterials, Surface};

    fn mesh(bvh: Option<BvhFlavor>) -> Arc<Mesh> {
        let corners = [Vec3::ZERO, Vec3::X, Vec3::Y];
        Arc::new(Mesh {
            triangles: Arc::new(TriangleMesh::new(&corners, vec![[0, 1, 2]]).unwrap()),
            normals: Vec::new(),
            uvs: None,
            materials: MeshMaterials::Uniform(0),
            bvh,
            cutout: None,
        })
    }

    fn surface(shape: Shape, light: Option<usize>) -> Surface {
        Surface {
            shape,
            material: Some(0),
            light,
            triangle_lights: None,
            name: "s".into(),
        }
    }

    fn lower(meshes: Vec<Arc<Mesh>>, shapes: Vec<Shape>) -> BuildList {
        let geometry = SceneGeometry {
            meshes,
            surfaces: shapes.into_iter().map(|s| surface(s, None)).collect(),
        };
        BuildList::new(&geometry, None, BvhFlavor::Balanced).unwrap()
    }

    fn instance(mesh: usize, m: Affine3A) -> Entry {
        let Shape::Mesh { normal_matrix, .. } = Shape::mesh(0, m) else {
            unreachable!()
        };
        Entry::Instance {
            mesh,
            world_from_object: m,
            normal_matrix,
        }
    }

    #[test]
    fn a_lone_mesh_as_it_is_is_its_triangles() {
        let m = mesh(None);
        let list = lower(vec![m.clone()], vec![Shape::mesh(0, Affine3A::IDENTITY)]);
        assert_eq!(
            list.entries(),
            [Entry::Triangles {
                triangles: m.triangles.clone(),
                cutout: None
            }]
        );
        let Entry::Triangles { triangles: t, .. } = &list.entries()[0] else {
            unreachable!()
        };
        assert!(
            Arc::ptr_eq(t, &m.triangles),
            "the mesh is shared, not copied"
        );
        assert!(list.meshes().is_empty());
    }

    #[test]
    fn a_mesh_placed_twice_is_two_instances_of_one_mesh() {
        let m = mesh(None);
        let moved = Affine3A::from_translation(Vec3::new(1.0, 2.0, 3.0));
        let list = lower(
            vec![m.clone()],
            vec![Shape::mesh(0, Affine3A::IDENTITY), Shape::mesh(0, moved)],
        );
        assert_eq!(
            list.entries(),
            [instance(0, Affine3A::IDENTITY), instance(0, moved)]
        );
        assert_eq!(
            list.meshes(),
            [InstancedMesh {
                triangles: m.triangles.clone(),
                flavor: BvhFlavor::Balanced,
                cutout: None,
            }]
        );
    }

    #[derive(Debug)]
    struct Holes;

    impl AlphaMask for Holes {
        fn opaque(&self, prim: u32, _: f32, _: f32, _: &crate::geometry::Ray) -> bool {
            prim % 2 == 1
        }
    }

    #[test]
    fn a_mask_travels_with_its_mesh_as_it_is_and_instanced() {
        let mask: Arc<dyn AlphaMask> = Arc::new(Holes);
        let masked = |m: Arc<Mesh>| {
            Arc::new(Mesh {
                cutout: Some(mask.clone()),
                ..(*m).clone()
            })
        };
        let (lone, twice) = (masked(mesh(None)), masked(mesh(None)));
        let moved = Affine3A::from_translation(Vec3::X);
        let list = lower(
            vec![lone.clone(), twice, mesh(None)],
            vec![
                Shape::mesh(0, Affine3A::IDENTITY),
                Shape::mesh(1, Affine3A::IDENTITY),
                Shape::mesh(1, moved),
                Shape::mesh(2, moved),
            ],
        );
        let Entry::Triangles { triangles, cutout } = &list.entries()[0] else {
            panic!("{:?}", list.entries()[0])
        };
        assert!(Arc::ptr_eq(triangles, &lone.triangles));
        assert!(cutout.as_ref().is_some_and(|c| Arc::ptr_eq(c, &mask)));
        assert!(matches!(list.entries()[1], Entry::Instance { mesh: 0, .. }));
        assert!(matches!(list.entries()[2], Entry::Instance { mesh: 0, .. }));
        assert!(matches!(list.entries()[3], Entry::Instance { mesh: 1, .. }));
        let cutouts: Vec<bool> = list.meshes().iter().map(|m| m.cutout.is_some()).collect();
        assert_eq!(cutouts, [true, false]);
        assert!(list.meshes()[0].cutout == Some(mask));
    }

    #[test]
    fn a_moved_lone_mesh_is_an_instance() {
        let moved = Affine3A::from_scale_rotation_translation(
            Vec3::new(2.0, 0.5, 3.0),
            glam::Quat::from_rotation_z(0.7),
            Vec3::new(10.0, -4.0, 2.5),
        );
        let list = lower(vec![mesh(None)], vec![Shape::mesh(0, moved)]);
        assert_eq!(list.entries(), [instance(0, moved)]);
        let Shape::Mesh { normal_matrix, .. } = Shape::mesh(0, moved) else {
            unreachable!()
        };
        assert_eq!(
            normal_matrix,
            Mat3::from(moved.matrix3.inverse().transpose())
        );
    }

    #[test]
    fn a_mesh_of_another_flavour_is_an_instance_of_that_flavour() {
        let list = lower(
            vec![mesh(Some(BvhFlavor::Fast)), mesh(Some(BvhFlavor::Balanced))],
            vec![
                Shape::mesh(0, Affine3A::IDENTITY),
                Shape::mesh(1, Affine3A::IDENTITY),
            ],
        );
        // Mesh 0 asks for its own flavour; mesh 1 asks for the scene's, so it is as it is.
        assert!(matches!(list.entries()[0], Entry::Instance { mesh: 0, .. }));
        assert!(matches!(list.entries()[1], Entry::Triangles { .. }));
        assert_eq!(list.meshes().len(), 1);
        assert_eq!(list.meshes()[0].flavor, BvhFlavor::Fast);
    }

    #[test]
    fn instanced_meshes_are_listed_in_the_order_they_are_first_placed() {
        let m = Affine3A::from_translation(Vec3::X);
        let list = lower(
            vec![mesh(None), mesh(None), mesh(None)],
            vec![
                Shape::mesh(2, m),
                Shape::mesh(1, Affine3A::IDENTITY),
                Shape::mesh(0, m),
                Shape::mesh(2, Affine3A::IDENTITY),
            ],
        );
        assert_eq!(
            list.entries(),
            [
                instance(0, m),
                list.entries()[1].clone(),
                instance(1, m),
                instance(0, Affine3A::IDENTITY),
            ]
        );
        assert!(matches!(list.entries()[1], Entry::Triangles { .. }));
        assert_eq!(list.meshes().len(), 2);
    }

    #[test]
    fn a_quad_is_its_two_triangles() {
        let quad = Shape::Quad {
            corner: Vec3::new(1.0, 2.0, 3.0),
            edge1: Vec3::new(2.0, 0.0, 0.0),
            edge2: Vec3::new(0.0, 0.0, -1.0),
        };
        let list = lower(Vec::new(), vec![quad.clone()]);
        assert_eq!(
            list.entries(),
            [Entry::Triangles {
                triangles: Arc::new(quad.quad_triangles().unwrap()),
                cutout: None
            }]
        );
        assert_eq!(list.bounds(0), quad.bounds(&[]));
    }

    #[test]
    fn a_sphere_is_a_sphere() {
        let (center, radius) = (Vec3::new(0.0, 4.0, -1.0), 2.5);
        let sphere = Shape::Sphere { center, radius };
        let list = lower(Vec::new(), vec![sphere.clone()]);
        assert_eq!(list.entries(), [Entry::Sphere { center, radius }]);
        assert_eq!(list.bounds(0), sphere.bounds(&[]));
    }

    #[test]
    fn instance_bounds_are_those_of_the_shape() {
        let m = Affine3A::from_scale_rotation_translation(
            Vec3::new(2.0, 0.5, 3.0),
            glam::Quat::from_axis_angle(Vec3::new(1.0, 2.0, 3.0).normalize(), 0.7),
            Vec3::new(10.0, -4.0, 2.5),
        );
        let meshes = vec![mesh(None)];
        let shape = Shape::mesh(0, m);
        let list = lower(meshes.clone(), vec![shape.clone()]);
        assert_eq!(list.bounds(0), shape.bounds(&meshes));
    }

    #[test]
    fn area_lights_are_marked_per_surface() {
        let sphere = Shape::Sphere {
            center: Vec3::ZERO,
            radius: 1.0,
        };
        let geometry = SceneGeometry {
            meshes: Vec::new(),
            surfaces: vec![
                surface(sphere.clone(), None),
                surface(sphere.clone(), Some(3)),
                surface(sphere, None),
            ],
        };
        let list = BuildList::new(&geometry, None, BvhFlavor::Fast).unwrap();
        assert_eq!(list.area_lights(), [false, true, false]);
        assert_eq!(list.flavor(), BvhFlavor::Fast);
        assert!(list.custom().is_none());
    }

    #[test]
    fn the_custom_primitives_are_kept() {
        struct Boxes;
        impl CustomPrimitives for Boxes {
            fn count(&self) -> u32 {
                3
            }
            fn bounds(&self, _: u32) -> Aabb {
                Aabb::EMPTY
            }
            fn intersect(
                &self,
                _: u32,
                _: &crate::geometry::Ray,
            ) -> Option<crate::geometry::CustomHit> {
                None
            }
        }
        let custom: Arc<dyn CustomPrimitives> = Arc::new(Boxes);
        let list = BuildList::new(
            &SceneGeometry::default(),
            Some(custom.clone()),
            BvhFlavor::Compact,
        )
        .unwrap();
        assert!(list.entries().is_empty());
        assert!(list.custom().is_some_and(|c| Arc::ptr_eq(c, &custom)));
    }

    #[test]
    fn a_quad_with_a_corner_that_overflows_is_refused() {
        let big = Vec3::new(f32::MAX, 0.0, 0.0);
        let geometry = SceneGeometry {
            meshes: Vec::new(),
            surfaces: vec![
                surface(
                    Shape::Sphere {
                        center: Vec3::ZERO,
                        radius: 1.0,
                    },
                    None,
                ),
                Surface {
                    name: "far".into(),
                    ..surface(
                        Shape::Quad {
                            corner: big,
                            edge1: big,
                            edge2: Vec3::Y,
                        },
                        None,
                    )
                },
            ],
        };
        let err = BuildList::new(&geometry, None, BvhFlavor::Balanced).unwrap_err();
        assert_eq!(
            err,
            NonFiniteQuad {
                surface: 1,
                name: "far".into()
            }
        );
        assert_eq!(err.to_string(), "quad \"far\" has a non-finite corner");
    }
}
