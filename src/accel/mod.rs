//! Ray queries against a scene's geometry, behind one interface for every back-end.
//!
//! A back-end builds its acceleration structure from the back-end-neutral geometry of a scene
//! description ([`SceneGeometry`]: meshes, and the surfaces that place them) and the custom
//! primitives (the metamaterial volumes) whose intersection is Rust code
//! ([`CustomPrimitives`]), and answers the questions of [`Accel`]. This module holds the
//! interface and depends on geometry only; [`backend`] is the one place that names the
//! back-ends and picks one (static dispatch, no `dyn` per ray), and [`raw`] holds each
//! back-end's engine alone, the baseline `bench` measures the others against.
//!
//! - [`embree`]: Embree 4 (the default), through a small safe wrapper: the only `unsafe` code
//!   outside `ffi/`.
//! - [`obvhs`]: compressed wide BVHs from the `obvhs` crate's PLOC builder, in safe Rust.
//!
//! [`SceneGeometry`]: crate::geometry::SceneGeometry
//! [`CustomPrimitives`]: crate::geometry::CustomPrimitives

pub mod backend;
#[allow(unsafe_code)]
pub mod embree;
pub mod obvhs;
pub mod raw;

use std::time::Duration;

use crate::geometry::{Hit, Ray};

pub use backend::{AccelKind, Accelerator};
pub use raw::RawEngine;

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
    /// Which back-end (its [`backend::AccelKind`] name).
    pub backend: &'static str,
    /// What went wrong.
    pub message: String,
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

    /// How many rays the back-end traces together in [`Accel::intersect_packet`] and
    /// [`Accel::occluded_packet`]: longer slices go as consecutive packets of this many, the
    /// last one partial (1 for a back-end without packets, the default).
    fn packet_width(&self) -> usize {
        1
    }

    /// Closest hits of a packet of rays, which the back-end may trace as `coherence` says they
    /// are; `out[i]` answers `rays[i]`, as [`Accel::intersect`] would. Defaults to one
    /// [`Accel::intersect`] per ray.
    ///
    /// # Errors
    /// As [`Accel::intersect`].
    ///
    /// # Panics
    /// If `out` is shorter than `rays`.
    fn intersect_packet(
        &self,
        rays: &[Ray],
        out: &mut [Option<Hit>],
        _coherence: Coherence,
    ) -> Result<(), QueryError> {
        for (ray, o) in rays.iter().zip(out.iter_mut()) {
            *o = self.intersect(ray)?;
        }
        Ok(())
    }

    /// Whether each segment of a packet of shadow rays is blocked: `out[i]` is
    /// [`Accel::occluded_except`] of `rays[i]` (or [`Accel::occluded`] where it skips no
    /// surface). Defaults to one query per ray, in order: the batched loop of a back-end
    /// without packets.
    ///
    /// # Errors
    /// As [`Accel::intersect`].
    ///
    /// # Panics
    /// If `out` is shorter than `rays`.
    fn occluded_packet(&self, rays: &[ShadowRay], out: &mut [bool]) -> Result<(), QueryError> {
        assert!(out.len() >= rays.len(), "room for every answer");
        for (r, o) in rays.iter().zip(out.iter_mut()) {
            *o = match r.skip {
                Some(surface) => self.occluded_except(&r.ray, surface)?,
                None => self.occluded(&r.ray)?,
            };
        }
        Ok(())
    }
}

/// How alike the rays of a packet are ([`Accel::intersect_packet`]): what Embree's packet
/// traversal is told (`RTC_RAY_QUERY_FLAG_COHERENT` or `_INCOHERENT`), which changes how it
/// traverses, never what it answers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Coherence {
    /// Neighbouring rays from one point or nearby points in nearby directions: camera rays,
    /// traversed as a packet together.
    Coherent,
    /// Rays that diverge (bounce rays): Embree traces the packet's lanes apart where they part.
    /// For the wavefront's bounce rays 1.07× the samples/s of single-ray queries on the
    /// Killeroo, where the packet traversal of coherent rays costs more than single rays
    /// (docs/benchmarks.md, "Bounce rays in incoherent packets").
    Incoherent,
}

/// A shadow ray of a packet ([`Accel::occluded_packet`]): its segment, and the surface it may
/// leave out, if any (the area light it aims at, [`Accel::occluded_except`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShadowRay {
    /// The segment.
    pub ray: Ray,
    /// The surface the query may leave out.
    pub skip: Option<u32>,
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
