//! The top level, and the closest-hit and occlusion traversals through it: the world-space
//! triangles of the surfaces placed as they are (the build list's [`Entry::Triangles`]: meshes
//! placed once with the identity, and quads) in one structure of their own ([`Flat`]), and a
//! CWBVH over everything else (the instances, the cut-out meshes placed as they are, the
//! spheres and the custom primitives). A ray
//! traverses the first, then the second up to the first's hit; either is left out when it
//! would be empty, so a scene of one mesh placed as it is traverses that mesh's BVH alone, with
//! no instance step.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Arc;
use std::time::Duration;

use glam::{Affine3A, Mat3, Vec3, Vec3A};
use obvhs::cwbvh::CwBvh;
use obvhs::cwbvh::builder::build_cwbvh;
use obvhs::ray::{Ray as ObRay, RayHit};

use super::blas::{Blas, push_triangles};
use super::guard::guarded;
use super::ob_ray;
use crate::accel::{QueryError, panic_message};
use crate::geometry::build_list::{BuildList, Entry};
use crate::geometry::shape::intersect_sphere;
use crate::geometry::{CustomPrimitives, Hit, Ray, Target};

/// What a closest-hit query leaves out.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Skip {
    /// Nothing: surfaces and custom primitives.
    Nothing,
    /// The custom primitives (surface-only queries).
    Custom,
}

/// A primitive of the top-level BVH.
#[derive(Clone, Copy)]
enum Prim {
    /// A mesh surface: bottom-level structure `blas` placed in the world.
    Placed {
        /// Index into [`Top::blases`].
        blas: usize,
        /// World to object space, for rays.
        object_from_world: Affine3A,
        /// Object to world for normals (the inverse transpose of the placement).
        normal_matrix: Mat3,
        /// The surface's index in the description.
        surface: u32,
    },
    /// An analytic sphere.
    Sphere {
        /// Centre.
        center: Vec3,
        /// Radius.
        radius: f32,
        /// The surface's index in the description.
        surface: u32,
    },
    /// Custom primitive `prim`.
    Custom(u32),
}

/// The triangles of the surfaces placed as they are, in world space, in one structure.
struct Flat {
    /// Their triangles, surface after surface.
    blas: Blas,
    /// Per surface with triangles here, in order: the index of its first triangle in `blas`.
    first: Vec<u32>,
    /// Per surface with triangles here, in order: its index in the description.
    surface: Vec<u32>,
}

impl Flat {
    /// The closest hit on `ray` (in world space), as the surface's hit.
    #[inline]
    fn intersect(&self, ray: &ObRay, panic: &mut Option<String>) -> Option<Hit> {
        let h = self.blas.intersect(ray, panic)?;
        // The last surface starting at or before the triangle (every surface has one).
        let k = self.first.partition_point(|&f| f <= h.prim) - 1;
        Some(Hit {
            t: h.t,
            ng: h.ng,
            u: h.u,
            v: h.v,
            prim: h.prim - self.first[k],
            target: Target::Surface(self.surface[k]),
        })
    }
}

/// The top-level structures and everything they place.
pub(super) struct Top {
    /// The surfaces placed as they are; `None` when there are none with triangles (boxed, so
    /// that the back-ends' handle stays small).
    flat: Option<Box<Flat>>,
    /// The BVH over `prims`; `None` when there are none (obvhs needs at least one primitive).
    bvh: Option<CwBvh>,
    /// The primitives, in BVH primitive order.
    prims: Vec<Prim>,
    /// One per instanced mesh of the build list that has triangles.
    blases: Vec<Blas>,
    custom: Option<Arc<dyn CustomPrimitives>>,
}

/// A ray of ours as obvhs's.
#[inline]
fn world_ray(r: &Ray) -> ObRay {
    ob_ray(r.origin.into(), r.dir.into(), r.t_min, r.t_max)
}

/// obvhs's ray as ours.
#[inline]
fn our_ray(r: &ObRay) -> Ray {
    Ray {
        origin: r.origin.into(),
        dir: r.direction.into(),
        t_min: r.tmin,
        t_max: r.tmax,
    }
}

/// `r` in the object space of `object_from_world`; the direction is transformed unnormalized,
/// so a parameter `t` names the same point in both spaces.
#[inline]
fn object_ray(object_from_world: &Affine3A, r: &ObRay) -> ObRay {
    ob_ray(
        object_from_world.transform_point3a(r.origin),
        object_from_world.transform_vector3a(r.direction),
        r.tmin,
        r.tmax,
    )
}

/// Keeps `blas`, if any, in `blases` and returns its index.
fn place(blases: &mut Vec<Blas>, blas: Option<Blas>) -> Option<usize> {
    blas.map(|b| {
        blases.push(b);
        blases.len() - 1
    })
}

impl Top {
    /// Builds the flat structure, the bottom-level structures and the top-level BVH of `list`,
    /// the top level as the list's flavour and each instanced mesh as its own.
    ///
    /// # Errors
    /// A message for a panic in the custom primitives' `bounds`.
    pub(super) fn build(list: &BuildList) -> Result<Top, String> {
        let params = list.flavor().obvhs();
        let mut blases = Vec::new();
        // The structure of each instanced mesh (`None`: no triangles).
        let of_mesh: Vec<Option<usize>> = list
            .meshes()
            .iter()
            .map(|m| {
                let blas = Blas::build(&m.triangles, m.flavor.obvhs());
                place(&mut blases, blas.map(|b| b.cut_out_by(m.cutout.clone())))
            })
            .collect();
        let mut prims = Vec::new();
        let mut boxes = Vec::new();
        let (mut flat_tris, mut first, mut flat_surface) = (Vec::new(), Vec::new(), Vec::new());
        for (i, entry) in list.entries().iter().enumerate() {
            let id = i as u32;
            let prim = match entry {
                // Cut-out triangles keep a structure of their own, placed by the identity, so
                // that the mask sees the mesh's own triangle numbering.
                Entry::Triangles {
                    triangles,
                    cutout: Some(cutout),
                } => {
                    let blas =
                        Blas::build(triangles, params).map(|b| b.cut_out_by(Some(cutout.clone())));
                    place(&mut blases, blas).map(|blas| Prim::Placed {
                        blas,
                        object_from_world: Affine3A::IDENTITY,
                        normal_matrix: Mat3::IDENTITY,
                        surface: id,
                    })
                }
                // Other triangles placed as they are join the flat structure.
                Entry::Triangles {
                    triangles,
                    cutout: None,
                } => {
                    if triangles.triangle_count() > 0 {
                        first.push(flat_tris.len() as u32);
                        flat_surface.push(id);
                        push_triangles(&mut flat_tris, triangles);
                    }
                    None
                }
                Entry::Instance {
                    mesh,
                    world_from_object,
                    normal_matrix,
                } => of_mesh[*mesh].map(|blas| Prim::Placed {
                    blas,
                    object_from_world: world_from_object.inverse(),
                    normal_matrix: *normal_matrix,
                    surface: id,
                }),
                Entry::Sphere { center, radius } => Some(Prim::Sphere {
                    center: *center,
                    radius: *radius,
                    surface: id,
                }),
            };
            if let Some(prim) = prim {
                prims.push(prim);
                boxes.push(list.bounds(i));
            }
        }
        let custom = list.custom().cloned();
        if let Some(c) = &custom {
            for p in 0..c.count() {
                let b = catch_unwind(AssertUnwindSafe(|| c.bounds(p))).map_err(|payload| {
                    format!(
                        "custom primitive {p}: bounds panicked: {}",
                        panic_message(&*payload)
                    )
                })?;
                prims.push(Prim::Custom(p));
                boxes.push(b);
            }
        }
        let boxes: Vec<obvhs::aabb::Aabb> = boxes
            .iter()
            .map(|b| obvhs::aabb::Aabb::new(Vec3A::from(b.min), Vec3A::from(b.max)))
            .collect();
        let bvh =
            (!boxes.is_empty()).then(|| build_cwbvh(&boxes, params, &mut Duration::default()));
        // Store the primitives in BVH order, so traversal indexes them directly.
        let prims = bvh.as_ref().map_or_else(Vec::new, |bvh| {
            bvh.primitive_indices
                .iter()
                .map(|&i| prims[i as usize])
                .collect()
        });
        let flat = Blas::from_triangles(&flat_tris, params).map(|blas| {
            Box::new(Flat {
                blas,
                first,
                surface: flat_surface,
            })
        });
        Ok(Top {
            flat,
            bvh,
            prims,
            blases,
            custom,
        })
    }

    /// The closest hit on `ray`, leaving out what `skip` names.
    ///
    /// # Errors
    /// [`QueryError::CallbackPanicked`] when a custom primitive's code panicked.
    pub(super) fn intersect(&self, ray: &Ray, skip: Skip) -> Result<Option<Hit>, QueryError> {
        let mut world = world_ray(ray);
        let mut panic = None;
        let mut best = self
            .flat
            .as_ref()
            .and_then(|f| f.intersect(&world, &mut panic));
        let Some(bvh) = &self.bvh else {
            return Ok(best);
        };
        // The rest only matters before the flat structure's hit.
        if let Some(h) = &best {
            world.tmax = h.t;
        }
        let mut found = RayHit::none();
        bvh.ray_traverse(world, &mut found, |r, i| {
            let hit = match &self.prims[i] {
                Prim::Placed {
                    blas,
                    object_from_world,
                    normal_matrix,
                    surface,
                } => self.blases[*blas]
                    .intersect(&object_ray(object_from_world, r), &mut panic)
                    .map(|h| Hit {
                        t: h.t,
                        ng: *normal_matrix * h.ng,
                        u: h.u,
                        v: h.v,
                        prim: h.prim,
                        target: Target::Surface(*surface),
                    }),
                Prim::Sphere {
                    center,
                    radius,
                    surface,
                } => intersect_sphere(*center, *radius, &our_ray(r)).map(|(t, ng)| Hit {
                    t,
                    ng,
                    u: 0.0,
                    v: 0.0,
                    prim: 0,
                    target: Target::Surface(*surface),
                }),
                Prim::Custom(_) if skip == Skip::Custom => None,
                Prim::Custom(prim) => self.custom.as_ref().and_then(|c| {
                    let ray = our_ray(r);
                    guarded(&mut panic, || c.intersect(*prim, &ray))
                        .flatten()
                        .filter(|h| h.t > ray.t_min && h.t < ray.t_max)
                        .map(|h| Hit {
                            t: h.t,
                            ng: h.ng,
                            u: 0.0,
                            v: 0.0,
                            prim: *prim,
                            target: Target::Custom,
                        })
                }),
            };
            match hit {
                Some(h) if h.t < r.tmax => {
                    best = Some(h);
                    h.t
                }
                _ => f32::INFINITY,
            }
        });
        match panic {
            Some(p) => Err(QueryError::CallbackPanicked(p)),
            None => Ok(best),
        }
    }

    /// Whether anything lies on `ray`.
    ///
    /// # Errors
    /// [`QueryError::CallbackPanicked`] when a custom primitive's code panicked.
    pub(super) fn occluded(&self, ray: &Ray) -> Result<bool, QueryError> {
        let mut panic = None;
        if self
            .flat
            .as_ref()
            .is_some_and(|f| f.blas.occluded(&world_ray(ray), &mut panic))
        {
            return Ok(true);
        }
        let Some(bvh) = &self.bvh else {
            return Ok(false);
        };
        let miss = bvh.ray_traverse_miss(world_ray(ray), |r, i| {
            let hit = match &self.prims[i] {
                Prim::Placed {
                    blas,
                    object_from_world,
                    ..
                } => self.blases[*blas].occluded(&object_ray(object_from_world, r), &mut panic),
                Prim::Sphere { center, radius, .. } => {
                    intersect_sphere(*center, *radius, &our_ray(r)).is_some()
                }
                Prim::Custom(prim) => self.custom.as_ref().is_some_and(|c| {
                    let ray = our_ray(r);
                    guarded(&mut panic, || c.occluded(*prim, &ray)) == Some(true)
                }),
            };
            // Any parameter below the segment's end stops the traversal.
            if hit {
                f32::NEG_INFINITY
            } else {
                f32::INFINITY
            }
        });
        match panic {
            Some(p) => Err(QueryError::CallbackPanicked(p)),
            None => Ok(!miss),
        }
    }
}
