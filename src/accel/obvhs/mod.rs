//! The obvhs back-end: a scene's [`BuildList`] built into compressed wide BVHs (CWBVH) with the
//! PLOC builder of the `obvhs` crate, in safe Rust.
//!
//! Two levels, as Embree builds them:
//! - a bottom-level structure ([`Blas`]) per instanced mesh of the list, built once however
//!   many surfaces place it;
//! - the top level: the world-space triangles of the surfaces placed as they are (a mesh placed
//!   once with the identity, and each quad) in one structure of their own, traversed directly
//!   (no instance step, as Embree takes them into its top-level scene), and a CWBVH over the
//!   other surfaces' world bounds and the custom primitives' boxes ([`top::Prim`]). Traversal
//!   meets an instanced mesh's box, carries the ray into object space (origin and direction
//!   through `object_from_world`, so `t` stays in world units) and traverses that mesh's
//!   structure; spheres are intersected analytically
//!   ([`crate::geometry::shape::intersect_sphere`]); the custom primitives (the media) call
//!   [`crate::geometry::CustomPrimitives::intersect`], and surface-only queries skip them.
//!
//! Hits follow Embree's conventions: `t` in units of `|dir|`, `ng` the unnormalized world
//! geometric normal with the triangle's winding (object normal through the inverse transpose of
//! the placement, as Embree transforms instance normals), Embree's barycentrics, `prim` the
//! triangle index in its mesh.
//!
//! A mesh with an alpha mask is traversed with the mask tested inside the intersection
//! closure ([`Blas`]), so the closest opaque hit is found: an instanced mesh in object space,
//! a mesh placed as it is in a structure of its own (placed by the identity; never merged into
//! the flat one, whose triangle numbering is not the mesh's).
//!
//! A panic in custom code (custom primitives, alpha masks) is an ordinary unwind here; it is caught around that call and
//! reported as [`QueryError::CallbackPanicked`] once the query ends (a panic in `bounds` fails
//! the build), exactly as the Embree back-end reports its trampolines' panics.
//!
//! ```
//! use std::sync::Arc;
//! use glam::{Affine3A, Vec3};
//! use metarender::accel::{Accel, obvhs::ObvhsAccel};
//! use metarender::geometry::{BuildList, BvhFlavor, Ray, Target};
//! use metarender::geometry::{Mesh, MeshMaterials, SceneGeometry, Shape, Surface, TriangleMesh};
//! let tri = TriangleMesh::new(&[Vec3::ZERO, Vec3::X, Vec3::Y], vec![[0, 1, 2]]).unwrap();
//! let geometry = SceneGeometry {
//!     meshes: vec![Arc::new(Mesh {
//!         triangles: Arc::new(tri),
//!         normals: vec![],
//!         uvs: None,
//!         materials: MeshMaterials::Uniform(0),
//!         bvh: None,
//!         cutout: None,
//!     })],
//!     surfaces: vec![Surface {
//!         shape: Shape::mesh(0, Affine3A::from_translation(Vec3::X)),
//!         material: None,
//!         light: None,
//!         triangle_lights: None,
//!         name: "triangle".into(),
//!     }],
//! };
//! let list = BuildList::new(&geometry, None, BvhFlavor::Balanced).unwrap();
//! let accel = ObvhsAccel::build(&list).unwrap();
//! let hit = accel.intersect(&Ray::new(Vec3::new(1.25, 0.5, 2.0), -Vec3::Z)).unwrap().unwrap();
//! assert!((hit.t - 2.0).abs() < 1e-6 && hit.target == Target::Surface(0));
//! assert!((hit.u - 0.25).abs() < 1e-6 && (hit.v - 0.5).abs() < 1e-6);
//! ```

mod blas;
mod guard;
mod top;

use std::time::Instant;

use glam::Vec3A;
use obvhs::BvhBuildParams;
use obvhs::ray::Ray as ObRay;

pub use blas::Blas;

use crate::accel::{Accel, AccelKind, BuildError, BuildStats, QueryError};
use crate::geometry::{BuildList, BvhFlavor, Hit, Ray};

impl BvhFlavor {
    /// obvhs's build preset for this flavour: `Fast` is `fastest_build` (PLOC with the smallest
    /// search radius, no reinsertion, one primitive per leaf), `Balanced` is `medium_build`
    /// (which obvhs tunes to Embree's build time), and `Compact` is `medium_build` as well:
    /// a CWBVH node is already compressed to 80 bytes for eight children, and obvhs has no
    /// smaller layout for full-precision triangles.
    pub fn obvhs(self) -> BvhBuildParams {
        match self {
            BvhFlavor::Fast => BvhBuildParams::fastest_build(),
            BvhFlavor::Balanced | BvhFlavor::Compact => BvhBuildParams::medium_build(),
        }
    }
}

/// obvhs's ray for the segment `origin + t·dir`, `t ∈ [t_min, t_max]`.
///
/// Negative zeros in the direction become positive: obvhs's node test takes the ray's octant
/// from the sign bits but its slab order from `< 0.0`, and misses boxes when the two disagree
/// (a ray along −z written `-Vec3::Z` has direction (−0, −0, −1)). Adding +0 changes nothing
/// else.
#[inline]
fn ob_ray(origin: Vec3A, dir: Vec3A, t_min: f32, t_max: f32) -> ObRay {
    ObRay::new(origin, dir + Vec3A::ZERO, t_min, t_max)
}

/// A scene description built into obvhs CWBVHs.
pub struct ObvhsAccel {
    top: top::Top,
    stats: BuildStats,
}

impl ObvhsAccel {
    /// Builds the entries of `list` and its custom primitives with the obvhs presets
    /// ([`BvhFlavor::obvhs`]) of the list's flavour (the top level) and of each instanced
    /// mesh's.
    ///
    /// # Errors
    /// [`BuildError`] when the custom primitives' `bounds` panics.
    pub fn build(list: &BuildList) -> Result<ObvhsAccel, BuildError> {
        let start = Instant::now();
        let cpu_start = crate::util::sys::cpu_time();
        let top = top::Top::build(list).map_err(|message| BuildError {
            backend: AccelKind::Obvhs.as_str(),
            message,
        })?;
        Ok(ObvhsAccel {
            top,
            stats: BuildStats {
                time: start.elapsed(),
                cpu: crate::util::sys::cpu_since(cpu_start),
                bvh_bytes: None,
            },
        })
    }

    /// How the build went.
    pub fn build_stats(&self) -> BuildStats {
        self.stats
    }
}

impl Accel for ObvhsAccel {
    #[inline]
    fn intersect(&self, ray: &Ray) -> Result<Option<Hit>, QueryError> {
        self.top.intersect(ray, top::Skip::Nothing)
    }

    #[inline]
    fn occluded(&self, ray: &Ray) -> Result<bool, QueryError> {
        self.top.occluded(ray)
    }

    #[inline]
    fn intersect_surfaces(&self, ray: &Ray) -> Result<Option<Hit>, QueryError> {
        self.top.intersect(ray, top::Skip::Custom)
    }
}
