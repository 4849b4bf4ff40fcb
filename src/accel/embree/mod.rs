//! A small safe API over Embree 4: the only place outside `ffi/` with `unsafe` code.
//!
//! - [`Device`] owns an `RTCDevice`; Embree's error callback becomes an [`EmbreeError`] with
//!   Embree's own message.
//! - [`SceneBuilder`] adds triangle meshes (shared vertex and index buffers; with an alpha
//!   mask, filter functions that cut them out: `filter.rs`), instances of other committed scenes, and user geometry whose bounds/intersect/occluded callbacks are a Rust
//!   [`crate::geometry::CustomPrimitives`] trait object; [`SceneBuilder::commit`] returns an
//!   immutable [`Scene`].
//! - [`Scene`] answers closest-hit and occlusion queries in Embree's terms ([`RawHit`]: geometry
//!   and instance ids), single rays and 8-wide packets.
//! - [`EmbreeAccel`] builds a scene description's geometry into such scenes and implements
//!   [`crate::accel::Accel`]: the Embree back-end.
//!
//! Panics inside user callbacks are caught in the trampolines (a panic must never unwind through
//! Embree) and come back as [`QueryError::CallbackPanicked`] or [`EmbreeError::CallbackPanicked`].
//!
//! ```no_run
//! use std::sync::Arc;
//! use metarender::accel::embree::{Device, SceneBuilder, SceneFlags, BuildQuality};
//! use metarender::geometry::Ray;
//! use metarender::geometry::TriangleMesh;
//! use glam::Vec3;
//! let device = Device::new().unwrap();
//! let mut builder = SceneBuilder::new(&device, BuildQuality::Medium, SceneFlags::default()).unwrap();
//! let mesh = TriangleMesh::new(&[Vec3::ZERO, Vec3::X, Vec3::Y], vec![[0, 1, 2]]).unwrap();
//! builder.add_triangles(Arc::new(mesh), u32::MAX).unwrap();
//! let scene = builder.commit().unwrap();
//! let hit = scene.intersect(&Ray::new(Vec3::new(0.2, 0.2, 1.0), -Vec3::Z)).unwrap();
//! assert!((hit.unwrap().t - 1.0).abs() < 1e-6);
//! ```

mod accel;
mod device;
mod filter;
mod isa;
mod scene;
mod user;

pub use accel::EmbreeAccel;
pub use device::{Device, EmbreeError};
pub use isa::isa;
pub use scene::{BuildQuality, RawHit, Scene, SceneBuilder, SceneFlags};

/// Sets flush-to-zero and denormals-are-zero on the calling thread, as Embree recommends for
/// every thread that traces rays.
pub fn set_flush_denormals() {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: setting the FTZ (bit 15) and DAZ (bit 6) bits of MXCSR changes only how this
    // thread rounds denormals; SSE2 (and so DAZ support) is part of the x86_64 baseline.
    #[allow(deprecated)]
    unsafe {
        use std::arch::x86_64::{_mm_getcsr, _mm_setcsr};
        _mm_setcsr(_mm_getcsr() | 0x8040);
    }
}
