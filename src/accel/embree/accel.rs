//! The Embree back-end: a scene's [`BuildList`] built into Embree scenes.
//!
//! Each instanced mesh of the list is one Embree scene, built once however many surfaces place
//! it; the top-level scene holds, in surface order, one geometry per entry of the list (the
//! triangles of a surface placed as it is, an instance of a mesh's scene, a user geometry per
//! sphere), so that a top-level geometry id is the surface's index. The custom primitives (the
//! media) are one more user geometry, last, with a mask bit of their own ([`CUSTOM_MASK`]) so
//! that surface-only queries skip them.
//!
//! A mesh with an alpha mask gets the cut-out filter functions on its triangle geometry: in
//! the top level when it is placed as it is (world-space rays), in its own child scene when
//! it is instanced (object-space rays, and the mesh's own triangle numbering).

use std::sync::{Arc, OnceLock};
use std::time::Instant;

use glam::{Mat3, Vec3};

use super::device::{Device, EmbreeError};
use super::scene::{BuildQuality, RawHit, Scene, SceneBuilder, SceneFlags};
use crate::accel::{Accel, AccelKind, BuildError, BuildStats, Coherence, QueryError, ShadowRay};
use crate::geometry::TriangleMesh;
use crate::geometry::build_list::{BuildList, Entry};
use crate::geometry::shape::intersect_sphere;
use crate::geometry::{Aabb, BvhFlavor, CustomHit, CustomPrimitives, Hit, Ray, Target};

/// The ray-mask bit of the custom primitives.
const CUSTOM_MASK: u32 = 1 << 1;

/// The ray mask that sees every geometry except the custom primitives.
const SURFACES_MASK: u32 = !CUSTOM_MASK;

/// The first of the mask bits that area-light surfaces get one each of (the rest of the 32),
/// so that a shadow ray can leave out the light it aims at ([`Accel::occluded_except`]).
const FIRST_LIGHT_BIT: u32 = 2;

/// The rays of a packet query: `rtcIntersect16` and `rtcOccluded16`.
const PACKET: usize = 16;

/// The geometry mask of each surface (`area_lights`: per surface, whether it is an area
/// light): a bit of its own from [`FIRST_LIGHT_BIT`] on for the first area lights,
/// [`SURFACES_MASK`] for the rest. Every surface mask shares a bit with `SURFACES_MASK` and
/// `u32::MAX`, so surface queries see them all.
fn surface_masks(area_lights: &[bool]) -> Vec<u32> {
    let mut bit = FIRST_LIGHT_BIT;
    area_lights
        .iter()
        .map(|&light| {
            if light && bit < u32::BITS {
                bit += 1;
                1 << (bit - 1)
            } else {
                SURFACES_MASK
            }
        })
        .collect()
}

/// A scene description built into Embree.
pub struct EmbreeAccel {
    scene: Scene,
    /// Per surface, the matrix that takes an instance's object-space normal (which Embree
    /// reports for instance hits) to world space: the inverse transpose of its placement.
    normal_matrices: Vec<Mat3>,
    /// The top-level geometry id of the custom primitives, when there are any.
    custom_geom: Option<u32>,
    /// Per surface, the geometry mask it was given ([`surface_masks`]).
    masks: Vec<u32>,
    stats: BuildStats,
}

/// The process's Embree device, started on first use (Embree recommends one per process).
fn shared_device() -> Result<Device, EmbreeError> {
    static DEVICE: OnceLock<Result<Device, EmbreeError>> = OnceLock::new();
    DEVICE.get_or_init(Device::new).clone()
}

impl BvhFlavor {
    /// Embree's build quality (of the scene and of each of its geometries) and scene flags for
    /// this flavour. The fast flavour is compact too: at 20M triangles Embree's low-quality
    /// (Morton) build of compact leaves took 3.2 s and 51 B per triangle, against 7.2 s and
    /// 95 B without the flag (docs/benchmarks.md, "The default BVH").
    fn embree(self) -> (BuildQuality, SceneFlags) {
        let compact = SceneFlags {
            compact: true,
            ..SceneFlags::default()
        };
        match self {
            BvhFlavor::Fast => (BuildQuality::Low, compact),
            BvhFlavor::Balanced => (BuildQuality::Medium, SceneFlags::default()),
            BvhFlavor::Compact => (BuildQuality::Medium, compact),
        }
    }
}

/// An analytic sphere as Embree user geometry: primitive 0 is the sphere; primitive 1, a point
/// at its centre that no ray hits, is there only so that the BVH has a node whose boxes
/// Embree tests (the BVH of a lone primitive is a leaf, and its callback would run for every
/// ray of the scene).
struct SphereGeometry {
    center: Vec3,
    radius: f32,
}

impl CustomPrimitives for SphereGeometry {
    fn count(&self) -> u32 {
        2
    }

    fn bounds(&self, prim: u32) -> Aabb {
        Aabb::of_ball(self.center, if prim == 0 { self.radius } else { 0.0 })
    }

    fn intersect(&self, prim: u32, ray: &Ray) -> Option<CustomHit> {
        if prim != 0 {
            return None;
        }
        intersect_sphere(self.center, self.radius, ray).map(|(t, ng)| CustomHit { t, ng })
    }
}

impl EmbreeAccel {
    /// Builds the entries of `list` and its custom primitives, the top level as a BVH of the
    /// list's flavour and each instanced mesh as its own.
    ///
    /// # Errors
    /// [`BuildError`] when Embree cannot start or rejects the geometry.
    pub fn build(list: &BuildList) -> Result<EmbreeAccel, BuildError> {
        let err = |e: EmbreeError| BuildError {
            backend: AccelKind::Embree.as_str(),
            message: e.to_string(),
        };
        let start = Instant::now();
        let cpu_start = crate::util::sys::cpu_time();
        let device = shared_device().map_err(err)?;
        let (quality, flags) = list.flavor().embree();
        let mut top = SceneBuilder::new(&device, quality, flags).map_err(err)?;
        // One child scene per instanced mesh, with the mesh's flavour.
        let children = list
            .meshes()
            .iter()
            .map(|m| {
                let (quality, flags) = m.flavor.embree();
                let mut b = SceneBuilder::new(&device, quality, flags)?;
                match &m.cutout {
                    Some(c) => b.add_cut_out_triangles(m.triangles.clone(), c.clone(), u32::MAX)?,
                    None => b.add_triangles(m.triangles.clone(), u32::MAX)?,
                };
                b.commit()
            })
            .collect::<Result<Vec<Scene>, EmbreeError>>()
            .map_err(err)?;
        let mut normal_matrices = Vec::with_capacity(list.entries().len());
        let masks = surface_masks(list.area_lights());
        for (i, entry) in list.entries().iter().enumerate() {
            let mask = masks[i];
            let id = match entry {
                // Triangles placed as they are go straight into the top level: one BVH, no
                // instance to enter (what a flat scene gets from raw Embree). Their hits are
                // no instance's, so their normal matrix is never read.
                Entry::Triangles { triangles, cutout } => {
                    normal_matrices.push(Mat3::IDENTITY);
                    match cutout {
                        Some(c) => top.add_cut_out_triangles(triangles.clone(), c.clone(), mask),
                        None => top.add_triangles(triangles.clone(), mask),
                    }
                }
                Entry::Instance {
                    mesh,
                    world_from_object,
                    normal_matrix,
                } => {
                    normal_matrices.push(*normal_matrix);
                    top.add_instance(&children[*mesh], *world_from_object, mask)
                }
                Entry::Sphere { center, radius } => {
                    normal_matrices.push(Mat3::IDENTITY);
                    top.add_user(
                        Arc::new(SphereGeometry {
                            center: *center,
                            radius: *radius,
                        }),
                        mask,
                    )
                }
            }
            .map_err(err)?;
            debug_assert_eq!(id as usize, i, "top-level geometry ids follow the surfaces");
        }
        let custom_geom = match list.custom() {
            Some(c) if c.count() > 0 => Some(top.add_user(c.clone(), CUSTOM_MASK).map_err(err)?),
            _ => None,
        };
        let scene = top.commit().map_err(err)?;
        Ok(EmbreeAccel {
            scene,
            normal_matrices,
            custom_geom,
            masks,
            stats: BuildStats {
                time: start.elapsed(),
                cpu: crate::util::sys::cpu_since(cpu_start),
                // The device is the process's: what it holds is every scene built on it.
                bvh_bytes: Some(device.memory().current.max(0) as u64),
            },
        })
    }

    /// Embree alone over one triangle mesh, as a BVH of `flavor`: the raw engine that `bench`
    /// measures the back-end against (query it with [`Scene::raw_intersect_count`]).
    ///
    /// # Errors
    /// [`BuildError`] when Embree cannot start or rejects the mesh.
    pub fn raw_scene(mesh: Arc<TriangleMesh>, flavor: BvhFlavor) -> Result<Scene, BuildError> {
        let err = |e: EmbreeError| BuildError {
            backend: AccelKind::Embree.as_str(),
            message: e.to_string(),
        };
        let device = shared_device().map_err(err)?;
        let (quality, flags) = flavor.embree();
        let mut b = SceneBuilder::new(&device, quality, flags).map_err(err)?;
        b.add_triangles(mesh, u32::MAX).map_err(err)?;
        b.commit().map_err(err)
    }

    /// How the build went.
    pub fn build_stats(&self) -> BuildStats {
        self.stats
    }

    /// The ray mask of a shadow ray that leaves out surface `skip` ([`Accel::occluded_except`]):
    /// a mask without the surface's bit when it has a bit of its own, else every geometry.
    #[inline]
    fn mask_except(&self, skip: Option<u32>) -> u32 {
        match skip.and_then(|s| self.masks.get(s as usize)) {
            Some(&m) if m != SURFACES_MASK => !m,
            _ => u32::MAX,
        }
    }

    /// The neutral hit of an Embree hit.
    #[inline]
    fn hit(&self, h: RawHit) -> Hit {
        let (target, ng) = match h.inst {
            Some(inst) => (
                Target::Surface(inst),
                self.normal_matrices[inst as usize] * h.ng,
            ),
            None if Some(h.geom) == self.custom_geom => (Target::Custom, h.ng),
            None => (Target::Surface(h.geom), h.ng),
        };
        Hit {
            t: h.t,
            ng,
            u: h.u,
            v: h.v,
            prim: h.prim,
            target,
        }
    }
}

impl Accel for EmbreeAccel {
    #[inline]
    fn intersect(&self, ray: &Ray) -> Result<Option<Hit>, QueryError> {
        Ok(self.scene.intersect(ray)?.map(|h| self.hit(h)))
    }

    #[inline]
    fn occluded(&self, ray: &Ray) -> Result<bool, QueryError> {
        self.scene.occluded(ray)
    }

    #[inline]
    fn occluded_except(&self, ray: &Ray, skip: u32) -> Result<bool, QueryError> {
        self.scene
            .occluded_masked(ray, self.mask_except(Some(skip)))
    }

    #[inline]
    fn intersect_surfaces(&self, ray: &Ray) -> Result<Option<Hit>, QueryError> {
        Ok(self
            .scene
            .intersect_masked(ray, SURFACES_MASK)?
            .map(|h| self.hit(h)))
    }

    fn packet_width(&self) -> usize {
        PACKET
    }

    fn intersect_packet(
        &self,
        rays: &[Ray],
        out: &mut [Option<Hit>],
        coherence: Coherence,
    ) -> Result<(), QueryError> {
        let mut raw = [None; PACKET];
        for (rays, out) in rays.chunks(PACKET).zip(out.chunks_mut(PACKET)) {
            self.scene
                .intersect16(rays, &mut raw[..rays.len()], coherence)?;
            for (o, h) in out.iter_mut().zip(&raw) {
                *o = h.map(|h| self.hit(h));
            }
        }
        Ok(())
    }

    fn occluded_packet(&self, rays: &[ShadowRay], out: &mut [bool]) -> Result<(), QueryError> {
        let (mut segments, mut masks) =
            ([Ray::new(Vec3::ZERO, Vec3::Z); PACKET], [u32::MAX; PACKET]);
        for (rays, out) in rays.chunks(PACKET).zip(out.chunks_mut(PACKET)) {
            for ((s, m), r) in segments.iter_mut().zip(&mut masks).zip(rays) {
                (*s, *m) = (r.ray, self.mask_except(r.skip));
            }
            self.scene
                .occluded16(&segments[..rays.len()], &masks, out)?;
        }
        Ok(())
    }
}
