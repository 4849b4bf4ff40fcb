//! Scenes: building (triangles, instances, user geometry), single-ray and packet queries.

use std::sync::{Arc, Mutex};

use embree4_sys as sys;
use glam::{Affine3A, Vec3};

use super::device::{Device, EmbreeError};
use super::filter::{CutoutSlot, cutout_filter};
use super::user::{
    QueryCtx, UserSlot, bounds_trampoline, intersect_trampoline, occluded_trampoline, user_ptr,
};
use crate::accel::{Coherence, QueryError};
use crate::geometry::TriangleMesh;
use crate::geometry::{AlphaMask, CustomPrimitives, Ray};

/// A hit as Embree reports it: geometry and instance ids of this scene.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RawHit {
    /// Ray parameter of the hit.
    pub t: f32,
    /// Unnormalized geometric normal, in the space of the geometry hit (object space for a
    /// hit through an instance: Embree does not transform it).
    pub ng: Vec3,
    /// Barycentric surface coordinates (0 for user geometry).
    pub u: f32,
    /// Barycentric surface coordinates (0 for user geometry).
    pub v: f32,
    /// Primitive index within its geometry.
    pub prim: u32,
    /// Geometry id within the scene that holds it.
    pub geom: u32,
    /// Geometry id of the instance the geometry was reached through, if any.
    pub inst: Option<u32>,
}

/// Embree's BVH build quality.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum BuildQuality {
    /// Fastest build, slower traversal.
    Low,
    /// Embree's default.
    #[default]
    Medium,
    /// Spatial splits: slowest build, fastest traversal.
    High,
}

impl BuildQuality {
    fn raw(self) -> sys::RTCBuildQuality {
        match self {
            BuildQuality::Low => sys::RTCBuildQuality::RTC_BUILD_QUALITY_LOW,
            BuildQuality::Medium => sys::RTCBuildQuality::RTC_BUILD_QUALITY_MEDIUM,
            BuildQuality::High => sys::RTCBuildQuality::RTC_BUILD_QUALITY_HIGH,
        }
    }
}

/// Embree scene flags.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SceneFlags {
    /// Robust (watertight, slower) traversal.
    pub robust: bool,
    /// Compact BVH nodes: about half the memory, slightly slower traversal.
    pub compact: bool,
}

/// What a scene keeps alive for Embree: the buffers and user data it reads, and the scenes its
/// instances point at.
#[derive(Default)]
struct Owned {
    meshes: Vec<Arc<TriangleMesh>>,
    // Boxed on purpose: Embree holds pointers to the slots, which must not move as this grows.
    #[allow(clippy::vec_box)]
    users: Vec<Box<UserSlot>>,
    // Boxed for the same reason: the cut-out filters' user pointers.
    #[allow(clippy::vec_box)]
    cutouts: Vec<Box<CutoutSlot>>,
    children: Vec<Scene>,
}

/// A scene under construction.
pub struct SceneBuilder {
    /// The build quality of the scene, and of each triangle mesh in it: with low quality,
    /// Embree builds a two-level structure whose meshes get their own quality, and only a mesh
    /// of low quality gets the fast (Morton) build.
    quality: BuildQuality,
    device: Device,
    raw: sys::RTCScene,
    owned: Owned,
}

/// A committed, immutable scene. Cloning is cheap (the scene is shared), which is how one scene
/// is instanced many times.
#[derive(Clone)]
pub struct Scene {
    inner: Arc<SceneInner>,
}

struct SceneInner {
    device: Device,
    raw: sys::RTCScene,
    _owned: Owned,
}

// SAFETY: a committed Embree scene is immutable and may be queried from any number of threads
// at once (Embree's API documentation on rtcIntersect1); the owned buffers are read-only.
unsafe impl Send for SceneInner {}
// SAFETY: as above.
unsafe impl Sync for SceneInner {}

impl Drop for SceneBuilder {
    fn drop(&mut self) {
        if !self.raw.is_null() {
            // SAFETY: the builder owns this reference to the scene.
            unsafe { sys::rtcReleaseScene(self.raw) };
        }
    }
}

impl Drop for SceneInner {
    fn drop(&mut self) {
        // SAFETY: the scene owns this reference; `_owned` is dropped after it, so Embree never
        // sees freed buffers or user data.
        unsafe { sys::rtcReleaseScene(self.raw) };
    }
}

impl SceneBuilder {
    /// Starts a scene with the given build quality and flags.
    ///
    /// # Errors
    /// [`EmbreeError::Api`] when Embree rejects the scene.
    pub fn new(
        device: &Device,
        quality: BuildQuality,
        flags: SceneFlags,
    ) -> Result<SceneBuilder, EmbreeError> {
        // SAFETY: the device is live.
        let raw = unsafe { sys::rtcNewScene(device.raw()) };
        device.check()?;
        let mut bits = sys::RTCSceneFlags::RTC_SCENE_FLAG_NONE.0;
        if flags.robust {
            bits |= sys::RTCSceneFlags::RTC_SCENE_FLAG_ROBUST.0;
        }
        if flags.compact {
            bits |= sys::RTCSceneFlags::RTC_SCENE_FLAG_COMPACT.0;
        }
        let flags = sys::RTCSceneFlags(bits);
        // SAFETY: `raw` is a live scene of this device.
        unsafe {
            sys::rtcSetSceneFlags(raw, flags);
            sys::rtcSetSceneBuildQuality(raw, quality.raw());
        }
        device.check()?;
        Ok(SceneBuilder {
            quality,
            device: device.clone(),
            raw,
            owned: Owned::default(),
        })
    }

    /// Adds a geometry of `kind`, configured by `setup`, and returns its id. Whatever the
    /// geometry reads must already be in `self.owned`, so that no error path can free it while
    /// the scene holds a pointer to it.
    fn attach(
        &mut self,
        kind: sys::RTCGeometryType,
        mask: u32,
        setup: impl FnOnce(sys::RTCGeometry),
    ) -> Result<u32, EmbreeError> {
        // SAFETY: the device is live.
        let geom = unsafe { sys::rtcNewGeometry(self.device.raw(), kind) };
        self.device.check()?;
        setup(geom);
        if let Err(e) = self.device.check() {
            // SAFETY: `geom` is live and not attached: this releases it.
            unsafe { sys::rtcReleaseGeometry(geom) };
            return Err(e);
        }
        // SAFETY: `geom` is a live geometry and `self.raw` a live scene; the scene takes its own
        // reference, so ours is released.
        let id = unsafe {
            sys::rtcSetGeometryMask(geom, mask);
            sys::rtcCommitGeometry(geom);
            let id = sys::rtcAttachGeometry(self.raw, geom);
            sys::rtcReleaseGeometry(geom);
            id
        };
        self.device.check()?;
        Ok(id)
    }

    /// Adds a triangle mesh whose buffers Embree reads in place (no copy), and returns its
    /// geometry id. `mask` is the geometry's ray mask.
    ///
    /// # Errors
    /// [`EmbreeError::Api`] when Embree rejects the mesh.
    pub fn add_triangles(
        &mut self,
        mesh: Arc<TriangleMesh>,
        mask: u32,
    ) -> Result<u32, EmbreeError> {
        self.add_triangle_geometry(mesh, None, mask)
    }

    /// Adds a triangle mesh as [`SceneBuilder::add_triangles`] does, cut out by `cutout`: its
    /// intersect and occluded filter functions reject the hits the mask calls transparent
    /// (see [`super::filter`]).
    ///
    /// # Errors
    /// [`EmbreeError::Api`] when Embree rejects the mesh.
    pub fn add_cut_out_triangles(
        &mut self,
        mesh: Arc<TriangleMesh>,
        cutout: Arc<dyn AlphaMask>,
        mask: u32,
    ) -> Result<u32, EmbreeError> {
        self.add_triangle_geometry(mesh, Some(cutout), mask)
    }

    /// Adds a triangle mesh, with the filter functions of `cutout` when there is one.
    fn add_triangle_geometry(
        &mut self,
        mesh: Arc<TriangleMesh>,
        cutout: Option<Arc<dyn AlphaMask>>,
        mask: u32,
    ) -> Result<u32, EmbreeError> {
        self.owned.meshes.push(mesh.clone());
        let quality = self.quality.raw();
        let filter = cutout.map(|mask| {
            let slot = Box::new(CutoutSlot { mask });
            let ptr = slot.user_ptr();
            // Moving the Box into the Vec leaves the slot where it is.
            self.owned.cutouts.push(slot);
            ptr
        });
        self.attach(
            sys::RTCGeometryType::RTC_GEOMETRY_TYPE_TRIANGLE,
            mask,
            |geom| {
                // `TriangleMesh` guarantees every index is in range and that its position
                // buffer has one float of padding for Embree's 16-byte loads; `self.owned` keeps the
                // mesh alive as long as the scene.
                let buffers = [
                    (
                        sys::RTCBufferType::RTC_BUFFER_TYPE_VERTEX,
                        sys::RTCFormat::RTC_FORMAT_FLOAT3,
                        mesh.padded_positions().as_ptr().cast(),
                        mesh.vertex_count(),
                    ),
                    (
                        sys::RTCBufferType::RTC_BUFFER_TYPE_INDEX,
                        sys::RTCFormat::RTC_FORMAT_UINT3,
                        mesh.indices().as_ptr().cast(),
                        mesh.triangle_count(),
                    ),
                ];
                for (kind, format, ptr, count) in buffers {
                    // SAFETY: see above; items are 12 bytes: three f32 coordinates, or three
                    // u32 indices.
                    unsafe {
                        sys::rtcSetSharedGeometryBuffer(geom, kind, 0, format, ptr, 0, 12, count)
                    };
                }
                // SAFETY: `geom` is a live triangle geometry, not yet committed.
                unsafe { sys::rtcSetGeometryBuildQuality(geom, quality) };
                if let Some(ptr) = filter {
                    // SAFETY: `ptr` points at the boxed CutoutSlot in `self.owned`, which lives
                    // at a fixed address as long as the scene: `SceneInner` releases the
                    // RTCScene (and with it this geometry) before it drops `_owned`, and a
                    // child scene is kept alive by every scene that instances it, so no query
                    // can reach the filter after the slot is gone. `cutout_filter` reads it as
                    // a CutoutSlot.
                    unsafe {
                        sys::rtcSetGeometryUserData(geom, ptr);
                        sys::rtcSetGeometryIntersectFilterFunction(geom, Some(cutout_filter));
                        sys::rtcSetGeometryOccludedFilterFunction(geom, Some(cutout_filter));
                    }
                }
            },
        )
    }

    /// Adds an instance of a committed scene placed by `world_from_child`, and returns its
    /// geometry id (which hits report as [`Hit::inst`]).
    ///
    /// # Errors
    /// [`EmbreeError::Api`] when Embree rejects the instance.
    pub fn add_instance(
        &mut self,
        child: &Scene,
        world_from_child: Affine3A,
        mask: u32,
    ) -> Result<u32, EmbreeError> {
        let m = world_from_child.matrix3;
        let t = world_from_child.translation;
        let xfm: [f32; 12] = [
            m.x_axis.x, m.x_axis.y, m.x_axis.z, m.y_axis.x, m.y_axis.y, m.y_axis.z, m.z_axis.x,
            m.z_axis.y, m.z_axis.z, t.x, t.y, t.z,
        ];
        self.owned.children.push(child.clone());
        self.attach(
            sys::RTCGeometryType::RTC_GEOMETRY_TYPE_INSTANCE,
            mask,
            |geom| {
                // SAFETY: `child` is committed and kept alive in `self.owned`; Embree copies `xfm`.
                unsafe {
                    sys::rtcSetGeometryInstancedScene(geom, child.inner.raw);
                    sys::rtcSetGeometryTransform(
                        geom,
                        0,
                        sys::RTCFormat::RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR,
                        xfm.as_ptr().cast(),
                    );
                }
            },
        )
    }

    /// Adds user geometry whose callbacks run `geometry`, and returns its geometry id.
    ///
    /// # Errors
    /// [`EmbreeError::Api`] when Embree rejects the geometry.
    pub fn add_user(
        &mut self,
        geometry: Arc<dyn CustomPrimitives>,
        mask: u32,
    ) -> Result<u32, EmbreeError> {
        let count = geometry.count();
        let slot = Box::new(UserSlot {
            geometry,
            bounds_panic: Mutex::new(None),
        });
        let ptr = user_ptr(&slot);
        // Moving the Box into the Vec leaves the slot where it is.
        self.owned.users.push(slot);
        self.attach(sys::RTCGeometryType::RTC_GEOMETRY_TYPE_USER, mask, |geom| {
            // SAFETY: `ptr` points at the boxed slot, which `self.owned` keeps at a fixed address
            // for the scene's whole life; the trampolines treat it as a `UserSlot`.
            unsafe {
                sys::rtcSetGeometryUserPrimitiveCount(geom, count);
                sys::rtcSetGeometryUserData(geom, ptr);
                sys::rtcSetGeometryBoundsFunction(geom, Some(bounds_trampoline), ptr);
                sys::rtcSetGeometryIntersectFunction(geom, Some(intersect_trampoline));
                sys::rtcSetGeometryOccludedFunction(geom, Some(occluded_trampoline));
            }
        })
    }

    /// Builds the BVH and returns the immutable scene.
    ///
    /// # Errors
    /// [`EmbreeError::Api`] when the build fails; [`EmbreeError::CallbackPanicked`] when a
    /// bounds callback panicked.
    pub fn commit(mut self) -> Result<Scene, EmbreeError> {
        // SAFETY: `self.raw` is a live scene; everything it references is in `self.owned`.
        unsafe { sys::rtcCommitScene(self.raw) };
        self.device.check()?;
        for slot in &self.owned.users {
            if let Some(p) = slot.bounds_panic.lock().ok().and_then(|mut p| p.take()) {
                return Err(EmbreeError::CallbackPanicked(p));
            }
        }
        let raw = std::mem::replace(&mut self.raw, std::ptr::null_mut());
        let owned = std::mem::take(&mut self.owned);
        Ok(Scene {
            inner: Arc::new(SceneInner {
                device: self.device.clone(),
                raw,
                _owned: owned,
            }),
        })
    }
}

#[inline]
fn raw_ray(ray: &Ray, mask: u32) -> sys::RTCRay {
    sys::RTCRay {
        org_x: ray.origin.x,
        org_y: ray.origin.y,
        org_z: ray.origin.z,
        tnear: ray.t_min,
        dir_x: ray.dir.x,
        dir_y: ray.dir.y,
        dir_z: ray.dir.z,
        time: 0.0,
        tfar: ray.t_max,
        mask,
        id: 0,
        flags: 0,
    }
}

/// `rtcInitIntersectArguments`, inline-only in C, with our context.
#[inline]
fn intersect_args(ctx: &mut QueryCtx) -> sys::RTCIntersectArguments {
    sys::RTCIntersectArguments {
        flags: sys::RTCRayQueryFlags::RTC_RAY_QUERY_FLAG_INCOHERENT,
        feature_mask: sys::RTCFeatureFlags::RTC_FEATURE_FLAG_ALL,
        context: (&raw mut *ctx).cast(),
        filter: None,
        intersect: None,
    }
}

/// `rtcInitOccludedArguments`, inline-only in C, with our context.
#[inline]
fn occluded_args(ctx: &mut QueryCtx) -> sys::RTCOccludedArguments {
    sys::RTCOccludedArguments {
        flags: sys::RTCRayQueryFlags::RTC_RAY_QUERY_FLAG_INCOHERENT,
        feature_mask: sys::RTCFeatureFlags::RTC_FEATURE_FLAG_ALL,
        context: (&raw mut *ctx).cast(),
        filter: None,
        occluded: None,
    }
}

/// The valid mask of an 8-wide packet, aligned as `rtcIntersect8` requires.
#[repr(C, align(32))]
struct Valid8([i32; 8]);

/// The valid mask of a 16-wide packet, aligned as `rtcIntersect16`/`rtcOccluded16` require.
#[repr(C, align(64))]
struct Valid16([i32; 16]);

/// Writes `ray` (with ray mask `mask`) into lane `i` of the packet ray `$r` (an `RTCRayN`).
macro_rules! packet_lane {
    ($r:expr, $i:expr, $ray:expr, $mask:expr) => {{
        let (r, i, ray) = (&mut $r, $i, $ray);
        (r.org_x[i], r.org_y[i], r.org_z[i]) = (ray.origin.x, ray.origin.y, ray.origin.z);
        (r.dir_x[i], r.dir_y[i], r.dir_z[i]) = (ray.dir.x, ray.dir.y, ray.dir.z);
        (r.tnear[i], r.tfar[i], r.mask[i]) = (ray.t_min, ray.t_max, $mask);
    }};
}

/// The body of a packet closest-hit query of one width: the valid mask type, the
/// `RTCRayHitN` type and Embree's `rtcIntersectN` for it.
macro_rules! intersect_packet {
    ($scene:expr, $rays:expr, $out:expr, $mask:expr, $flags:expr, $valid:ident, $rayhit:ident, $query:ident) => {{
        let (rays, out): (&[Ray], &mut [Option<RawHit>]) = ($rays, $out);
        let mut valid = $valid(Default::default());
        let width = valid.0.len();
        assert!(
            rays.len() <= width && out.len() >= rays.len(),
            "at most {width} rays, and room for them"
        );
        let mut rh = sys::$rayhit::default();
        for (i, r) in rays.iter().enumerate() {
            valid.0[i] = -1;
            packet_lane!(rh.ray, i, r, $mask);
            rh.hit.geomID[i] = sys::RTC_INVALID_ID;
            rh.hit.instID[0][i] = sys::RTC_INVALID_ID;
        }
        let mut ctx = QueryCtx::new();
        let mut args = intersect_args(&mut ctx);
        args.flags = $flags;
        // SAFETY: the scene is committed; `valid` and `rh` (aligned to the packet's width by
        // their types, as Embree requires), `args` and the QueryCtx it points at live for the
        // whole call.
        unsafe { sys::$query(valid.0.as_ptr(), $scene.inner.raw, &mut rh, &mut args) };
        if let Some(p) = ctx.panic {
            return Err(QueryError::CallbackPanicked(p));
        }
        let h = &rh.hit;
        for (i, o) in out.iter_mut().enumerate().take(rays.len()) {
            let inst = h.instID[0][i];
            *o = (h.geomID[i] != sys::RTC_INVALID_ID).then(|| RawHit {
                t: rh.ray.tfar[i],
                ng: Vec3::new(h.Ng_x[i], h.Ng_y[i], h.Ng_z[i]),
                u: h.u[i],
                v: h.v[i],
                prim: h.primID[i],
                geom: h.geomID[i],
                inst: (inst != sys::RTC_INVALID_ID).then_some(inst),
            });
        }
        Ok(())
    }};
}

impl Scene {
    /// The device the scene was built on.
    pub fn device(&self) -> &Device {
        &self.inner.device
    }

    /// The bounds of everything in the scene.
    pub fn bounds(&self) -> crate::geometry::Aabb {
        let mut b = sys::RTCBounds::default();
        // SAFETY: the scene is committed; `b` is a valid output struct.
        unsafe { sys::rtcGetSceneBounds(self.inner.raw, &mut b) };
        crate::geometry::Aabb {
            min: Vec3::new(b.lower_x, b.lower_y, b.lower_z),
            max: Vec3::new(b.upper_x, b.upper_y, b.upper_z),
        }
    }

    /// The closest hit on the segment among all geometry.
    ///
    /// # Errors
    /// [`QueryError::CallbackPanicked`] when a user callback panicked during the query.
    #[inline]
    pub fn intersect(&self, ray: &Ray) -> Result<Option<RawHit>, QueryError> {
        self.intersect_masked(ray, u32::MAX)
    }

    /// Whether any geometry lies on the segment.
    ///
    /// # Errors
    /// [`QueryError::CallbackPanicked`] when a user callback panicked during the query.
    #[inline]
    pub fn occluded(&self, ray: &Ray) -> Result<bool, QueryError> {
        self.occluded_masked(ray, u32::MAX)
    }

    /// The closest hit on the segment among geometry whose mask shares a bit with `mask`.
    ///
    /// # Errors
    /// [`QueryError::CallbackPanicked`] when a user callback panicked during the query.
    #[inline]
    pub fn intersect_masked(&self, ray: &Ray, mask: u32) -> Result<Option<RawHit>, QueryError> {
        let mut ctx = QueryCtx::new();
        let mut args = intersect_args(&mut ctx);
        let mut rh = sys::RTCRayHit {
            ray: raw_ray(ray, mask),
            hit: sys::RTCHit::default(),
        };
        rh.hit.geomID = sys::RTC_INVALID_ID;
        rh.hit.instID[0] = sys::RTC_INVALID_ID;
        // SAFETY: the scene is committed; `rh`, `args` and the context they point at live for
        // the whole call, and the context is a QueryCtx as the trampolines expect.
        unsafe { sys::rtcIntersect1(self.inner.raw, &mut rh, &mut args) };
        if let Some(p) = ctx.panic {
            return Err(QueryError::CallbackPanicked(p));
        }
        if rh.hit.geomID == sys::RTC_INVALID_ID {
            return Ok(None);
        }
        let inst = rh.hit.instID[0];
        Ok(Some(RawHit {
            t: rh.ray.tfar,
            ng: Vec3::new(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z),
            u: rh.hit.u,
            v: rh.hit.v,
            prim: rh.hit.primID,
            geom: rh.hit.geomID,
            inst: (inst != sys::RTC_INVALID_ID).then_some(inst),
        }))
    }

    /// Whether geometry whose mask shares a bit with `mask` lies on the segment.
    ///
    /// # Errors
    /// [`QueryError::CallbackPanicked`] when a user callback panicked during the query.
    #[inline]
    pub fn occluded_masked(&self, ray: &Ray, mask: u32) -> Result<bool, QueryError> {
        let mut ctx = QueryCtx::new();
        let mut args = occluded_args(&mut ctx);
        let mut r = raw_ray(ray, mask);
        // SAFETY: as in `intersect_masked`.
        unsafe { sys::rtcOccluded1(self.inner.raw, &mut r, &mut args) };
        if let Some(p) = ctx.panic {
            return Err(QueryError::CallbackPanicked(p));
        }
        Ok(r.tfar == f32::NEG_INFINITY)
    }

    /// Closest hits of up to 8 rays traced together as one `rtcIntersect8` packet (the
    /// width `bench` measures against 16); `out[i]` answers `rays[i]`.
    ///
    /// # Errors
    /// [`QueryError::CallbackPanicked`] when a user callback panicked during the query.
    ///
    /// # Panics
    /// If `rays` holds more than 8 rays or `out` fewer than `rays`.
    pub fn intersect8(&self, rays: &[Ray], out: &mut [Option<RawHit>]) -> Result<(), QueryError> {
        intersect_packet!(
            self,
            rays,
            out,
            u32::MAX,
            sys::RTCRayQueryFlags::RTC_RAY_QUERY_FLAG_COHERENT,
            Valid8,
            RTCRayHit8,
            rtcIntersect8
        )
    }

    /// Closest hits of up to 16 rays traced together as one `rtcIntersect16` packet, flagged
    /// by their `coherence` (a tile's camera rays coherent, the wavefront's bounce rays not):
    /// `out[i]` answers `rays[i]`.
    ///
    /// # Errors
    /// [`QueryError::CallbackPanicked`] when a user callback panicked during the query.
    ///
    /// # Panics
    /// If `rays` holds more than 16 rays or `out` fewer than `rays`.
    pub fn intersect16(
        &self,
        rays: &[Ray],
        out: &mut [Option<RawHit>],
        coherence: Coherence,
    ) -> Result<(), QueryError> {
        let flags = match coherence {
            Coherence::Coherent => sys::RTCRayQueryFlags::RTC_RAY_QUERY_FLAG_COHERENT,
            Coherence::Incoherent => sys::RTCRayQueryFlags::RTC_RAY_QUERY_FLAG_INCOHERENT,
        };
        intersect_packet!(
            self,
            rays,
            out,
            u32::MAX,
            flags,
            Valid16,
            RTCRayHit16,
            rtcIntersect16
        )
    }

    /// Whether geometry lies on each of up to 16 segments traced together as one
    /// `rtcOccluded16` packet, segment `i` seeing the geometry whose mask shares a bit with
    /// `masks[i]`: `out[i]` answers `rays[i]`.
    ///
    /// # Errors
    /// [`QueryError::CallbackPanicked`] when a user callback panicked during the query.
    ///
    /// # Panics
    /// If `rays` holds more than 16 rays, or `masks` or `out` fewer than `rays`.
    pub fn occluded16(
        &self,
        rays: &[Ray],
        masks: &[u32],
        out: &mut [bool],
    ) -> Result<(), QueryError> {
        assert!(
            rays.len() <= 16 && masks.len() >= rays.len() && out.len() >= rays.len(),
            "at most 16 rays, a mask each, and room for them"
        );
        let mut valid = Valid16([0; 16]);
        let mut r = sys::RTCRay16::default();
        for (i, (ray, &mask)) in rays.iter().zip(masks).enumerate() {
            valid.0[i] = -1;
            packet_lane!(r, i, ray, mask);
        }
        let mut ctx = QueryCtx::new();
        let mut args = occluded_args(&mut ctx);
        // SAFETY: the scene is committed; `valid` and `r` (64-byte aligned by their types, as
        // rtcOccluded16 requires), `args` and the QueryCtx it points at live for the whole
        // call.
        unsafe { sys::rtcOccluded16(valid.0.as_ptr(), self.inner.raw, &mut r, &mut args) };
        if let Some(p) = ctx.panic {
            return Err(QueryError::CallbackPanicked(p));
        }
        for (i, o) in out.iter_mut().enumerate().take(rays.len()) {
            *o = r.tfar[i] == f32::NEG_INFINITY;
        }
        Ok(())
    }

    /// Closest hits of `rays`, 16 consecutive rays at a time, through raw coherent
    /// `rtcIntersect16` calls with no wrapper in between: the baseline the benchmark compares
    /// the back-end's packets (the wavefront's camera rays, [`Scene::intersect16`]) against.
    /// Returns how many hit.
    #[doc(hidden)]
    pub fn raw_intersect16_count(&self, rays: &[Ray]) -> usize {
        let mut hits = 0;
        let mut ctx = QueryCtx::new();
        let mut args = intersect_args(&mut ctx);
        args.flags = sys::RTCRayQueryFlags::RTC_RAY_QUERY_FLAG_COHERENT;
        for packet in rays.chunks(16) {
            let mut valid = Valid16([0; 16]);
            let mut rh = sys::RTCRayHit16::default();
            for (i, r) in packet.iter().enumerate() {
                valid.0[i] = -1;
                packet_lane!(rh.ray, i, r, u32::MAX);
                rh.hit.geomID[i] = sys::RTC_INVALID_ID;
            }
            // SAFETY: the scene is committed; `valid` and `rh` (64-byte aligned by their
            // types, as rtcIntersect16 requires), `args` and `ctx` live for the whole call.
            unsafe { sys::rtcIntersect16(valid.0.as_ptr(), self.inner.raw, &mut rh, &mut args) };
            let geoms = &rh.hit.geomID[..packet.len()];
            hits += geoms.iter().filter(|&&g| g != sys::RTC_INVALID_ID).count();
        }
        hits
    }

    /// Closest hits of `rays` through raw `rtcIntersect1` calls with no wrapper in between: the
    /// baseline the benchmark compares the wrapper against. Returns how many hit.
    #[doc(hidden)]
    pub fn raw_intersect_count(&self, rays: &[Ray]) -> usize {
        let mut hits = 0;
        let mut ctx = QueryCtx::new();
        let mut args = intersect_args(&mut ctx);
        for ray in rays {
            let mut rh = sys::RTCRayHit {
                ray: raw_ray(ray, u32::MAX),
                hit: sys::RTCHit::default(),
            };
            rh.hit.geomID = sys::RTC_INVALID_ID;
            // SAFETY: the scene is committed; `rh`, `args` and `ctx` live for the call.
            unsafe { sys::rtcIntersect1(self.inner.raw, &mut rh, &mut args) };
            hits += usize::from(rh.hit.geomID != sys::RTC_INVALID_ID);
        }
        hits
    }
}
