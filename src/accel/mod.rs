//! Ray queries against a scene's geometry, behind one interface for every back-end.
//!
//! A back-end builds its acceleration structure from the back-end-neutral geometry of a scene
//! description ([`SceneGeometry`]: meshes, and the surfaces that place them) alone, plus the custom primitives (the metamaterial volumes)
//! whose intersection is Rust code ([`CustomPrimitives`]), and answers the questions of
//! [`Accel`]. [`Accelerator`] is the one place that names the back-ends: the renderer holds an
//! `Accelerator` and every query is a `match` on it (static dispatch, no `dyn` per ray).
//!
//! - [`embree`]: Embree 4 (the default), through a small safe wrapper: the only `unsafe` code
//!   outside `ffi/`.
//! - [`obvhs`]: compressed wide BVHs from the `obvhs` crate's PLOC builder, in safe Rust.

#[allow(unsafe_code)]
pub mod embree;
pub mod obvhs;

use std::fmt;
use std::str::FromStr;
use std::sync::Arc;
use std::time::Duration;

use glam::Vec3;

pub use crate::geometry::{Aabb, Hit, Ray, Target};
use crate::geometry::{SceneGeometry, TriangleMesh};

/// Why a ray query could not be answered.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum QueryError {
    /// A custom-primitive callback panicked; the panic was caught before it reached the
    /// back-end's traversal.
    #[error("a custom primitive's intersection panicked: {0}")]
    CallbackPanicked(String),
}

/// A back-end could not build its structure.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{backend}: {message}")]
pub struct BuildError {
    /// Which back-end.
    pub backend: AccelKind,
    /// What went wrong.
    pub message: String,
}

/// What a custom primitive reports for a hit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CustomHit {
    /// Ray parameter.
    pub t: f32,
    /// Geometric normal (need not be unit length).
    pub ng: Vec3,
}

/// A set of primitives intersected by Rust code: bounds for the BVH, and the intersection
/// the traversal calls for each primitive whose box the ray meets.
pub trait CustomPrimitives: Send + Sync {
    /// How many primitives there are.
    fn count(&self) -> u32;

    /// The bounding box of primitive `prim`.
    fn bounds(&self, prim: u32) -> Aabb;

    /// The closest intersection of primitive `prim` with the ray, strictly inside
    /// `(ray.t_min, ray.t_max)`.
    fn intersect(&self, prim: u32, ray: &Ray) -> Option<CustomHit>;

    /// Whether primitive `prim` meets the ray segment. Defaults to
    /// [`CustomPrimitives::intersect`].
    fn occluded(&self, prim: u32, ray: &Ray) -> bool {
        self.intersect(prim, ray).is_some()
    }
}

/// The questions every back-end answers.
pub trait Accel: Send + Sync {
    /// The closest hit on the segment among surfaces and custom primitives.
    ///
    /// # Errors
    /// [`QueryError::CallbackPanicked`] when a custom primitive's code panicked.
    fn intersect(&self, ray: &Ray) -> Result<Option<Hit>, QueryError>;

    /// Whether any surface or custom primitive lies on the segment.
    ///
    /// # Errors
    /// As [`Accel::intersect`].
    fn occluded(&self, ray: &Ray) -> Result<bool, QueryError>;

    /// Whether any surface or custom primitive other than surface `skip` lies on the segment:
    /// a shadow ray that stops short of the area light `skip` it aims at, which cannot meet
    /// that light's own surface. A back-end may test `skip` too (the default is
    /// [`Accel::occluded`]); the answer is the same for such segments, only cheaper when it
    /// does not.
    ///
    /// # Errors
    /// As [`Accel::intersect`].
    fn occluded_except(&self, ray: &Ray, skip: u32) -> Result<bool, QueryError> {
        let _ = skip;
        self.occluded(ray)
    }

    /// The closest hit on the segment among the surfaces only (the chord queries inside a
    /// medium, which must not see the medium itself).
    ///
    /// # Errors
    /// As [`Accel::intersect`] (analytic surfaces run Rust code too).
    fn intersect_surfaces(&self, ray: &Ray) -> Result<Option<Hit>, QueryError>;

    /// Closest hits of a packet of rays (coherent camera rays); `out[i]` answers `rays[i]`.
    /// Defaults to one [`Accel::intersect`] per ray.
    ///
    /// # Errors
    /// As [`Accel::intersect`].
    ///
    /// # Panics
    /// If `out` is shorter than `rays`.
    fn intersect_packet(&self, rays: &[Ray], out: &mut [Option<Hit>]) -> Result<(), QueryError> {
        for (ray, o) in rays.iter().zip(out.iter_mut()) {
            *o = self.intersect(ray)?;
        }
        Ok(())
    }
}

/// The back-ends.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum AccelKind {
    /// Embree 4.
    #[default]
    Embree,
    /// obvhs 0.4 (CWBVH).
    Obvhs,
}

impl AccelKind {
    /// Every back-end, in the order `bench` runs them.
    pub const ALL: [AccelKind; 2] = [AccelKind::Embree, AccelKind::Obvhs];

    /// The name used on the command line and in `[render] accel`.
    pub fn as_str(self) -> &'static str {
        match self {
            AccelKind::Embree => "embree",
            AccelKind::Obvhs => "obvhs",
        }
    }
}

impl fmt::Display for AccelKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for AccelKind {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        AccelKind::ALL
            .into_iter()
            .find(|k| k.as_str() == s)
            .ok_or_else(|| {
                let known: Vec<&str> = AccelKind::ALL.iter().map(|k| k.as_str()).collect();
                format!("unknown accelerator {s:?} (known: {})", known.join(", "))
            })
    }
}

/// The flavour of BVH to build: what to trade between build time, memory and traversal speed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum BvhFlavor {
    /// Fastest build (Embree's low quality; obvhs's `fastest_build` preset).
    Fast,
    /// The default balance (Embree's medium quality; obvhs's `medium_build`).
    #[default]
    Balanced,
    /// Least memory (Embree's compact scene flag; obvhs's `medium_build`, whose nodes are
    /// compressed already).
    Compact,
}

impl BvhFlavor {
    /// Every flavour.
    pub const ALL: [BvhFlavor; 3] = [BvhFlavor::Fast, BvhFlavor::Balanced, BvhFlavor::Compact];

    /// The name used in scene files.
    pub fn as_str(self) -> &'static str {
        match self {
            BvhFlavor::Fast => "fast",
            BvhFlavor::Balanced => "balanced",
            BvhFlavor::Compact => "compact",
        }
    }
}

impl FromStr for BvhFlavor {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        BvhFlavor::ALL
            .into_iter()
            .find(|k| k.as_str() == s)
            .ok_or_else(|| format!("unknown bvh {s:?} (known: fast, balanced, compact)"))
    }
}

/// How a back-end's build went.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BuildStats {
    /// Wall-clock time of the build.
    pub time: Duration,
    /// CPU time of the whole process during the build (every thread), where the system tells.
    pub cpu: Option<Duration>,
    /// The bytes the back-end holds for its acceleration structures after the build (Embree:
    /// what its device's memory monitor counts), where the back-end can tell.
    pub bvh_bytes: Option<u64>,
}

/// A built back-end: the renderer's one handle on ray queries.
pub enum Accelerator {
    /// Embree 4.
    Embree(embree::EmbreeAccel),
    /// obvhs.
    Obvhs(obvhs::ObvhsAccel),
}

impl Accelerator {
    /// Builds the `kind` back-end over the surfaces of `geometry` and the custom primitives
    /// `custom` (the metamaterial volumes), if any, as a BVH of `flavor`.
    ///
    /// # Errors
    /// [`BuildError`] when the back-end cannot start or rejects the geometry.
    pub fn build(
        kind: AccelKind,
        geometry: &SceneGeometry,
        custom: Option<Arc<dyn CustomPrimitives>>,
        flavor: BvhFlavor,
    ) -> Result<Accelerator, BuildError> {
        match kind {
            AccelKind::Embree => {
                embree::EmbreeAccel::build(geometry, custom, flavor).map(Accelerator::Embree)
            }
            AccelKind::Obvhs => {
                obvhs::ObvhsAccel::build(geometry, custom, flavor).map(Accelerator::Obvhs)
            }
        }
    }

    /// Which back-end this is.
    pub fn kind(&self) -> AccelKind {
        match self {
            Accelerator::Embree(_) => AccelKind::Embree,
            Accelerator::Obvhs(_) => AccelKind::Obvhs,
        }
    }

    /// How the build went.
    pub fn build_stats(&self) -> BuildStats {
        match self {
            Accelerator::Embree(a) => a.build_stats(),
            Accelerator::Obvhs(a) => a.build_stats(),
        }
    }
}

impl Accel for Accelerator {
    #[inline]
    fn intersect(&self, ray: &Ray) -> Result<Option<Hit>, QueryError> {
        match self {
            Accelerator::Embree(a) => a.intersect(ray),
            Accelerator::Obvhs(a) => a.intersect(ray),
        }
    }

    #[inline]
    fn occluded(&self, ray: &Ray) -> Result<bool, QueryError> {
        match self {
            Accelerator::Embree(a) => a.occluded(ray),
            Accelerator::Obvhs(a) => a.occluded(ray),
        }
    }

    #[inline]
    fn occluded_except(&self, ray: &Ray, skip: u32) -> Result<bool, QueryError> {
        match self {
            Accelerator::Embree(a) => a.occluded_except(ray, skip),
            Accelerator::Obvhs(a) => a.occluded_except(ray, skip),
        }
    }

    #[inline]
    fn intersect_surfaces(&self, ray: &Ray) -> Result<Option<Hit>, QueryError> {
        match self {
            Accelerator::Embree(a) => a.intersect_surfaces(ray),
            Accelerator::Obvhs(a) => a.intersect_surfaces(ray),
        }
    }

    #[inline]
    fn intersect_packet(&self, rays: &[Ray], out: &mut [Option<Hit>]) -> Result<(), QueryError> {
        match self {
            Accelerator::Embree(a) => a.intersect_packet(rays, out),
            Accelerator::Obvhs(a) => a.intersect_packet(rays, out),
        }
    }
}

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
                    backend: kind,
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
}

/// Prepares the calling thread for tracing rays: flush-to-zero and denormals-are-zero, as
/// Embree recommends for every render thread (harmless for the other back-ends).
pub fn prepare_thread() {
    embree::set_flush_denormals();
}

/// Renders a caught panic payload as text.
pub(crate) fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_owned()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "(non-string panic payload)".to_owned()
    }
}
