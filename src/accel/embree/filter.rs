//! Alpha cut-outs on Embree: the intersect and occluded filter function of a triangle geometry
//! with an [`AlphaMask`], which rejects the candidate hits the mask calls transparent, so that
//! Embree goes on to the next surface.
//!
//! The geometry's user pointer is a [`CutoutSlot`] that the scene owns (boxed, at a fixed
//! address) for as long as the `RTCScene` lives. Embree calls the filter for every candidate
//! hit of the geometry, in the space of the geometry (object space when it is reached through
//! an instance), with the ray's `tfar` set to the candidate's distance. A panic in the mask is
//! caught and recorded in the query's [`QueryCtx`](super::user::QueryCtx) as a user geometry's
//! is ([`guarded`]), and the hit is kept; the query then returns
//! [`QueryError::CallbackPanicked`](crate::accel::QueryError::CallbackPanicked).

use std::ffi::c_void;
use std::sync::Arc;

use embree4_sys as sys;

use super::user::{guarded, layout, read_ray};
use crate::geometry::AlphaMask;

/// What a cut-out geometry's user pointer points at.
pub(super) struct CutoutSlot {
    /// The mesh's mask.
    pub mask: Arc<dyn AlphaMask>,
}

impl CutoutSlot {
    /// The user pointer to register for this slot.
    pub fn user_ptr(&self) -> *mut c_void {
        self as *const CutoutSlot as *mut c_void
    }
}

/// The filter function of a cut-out geometry, for intersect and occluded queries alike: for
/// each active lane (`valid[i] == -1`), asks the mask about the candidate hit and sets
/// `valid[i] = 0` where it is transparent.
///
/// # Safety
/// Embree calls it with valid arguments of a geometry whose user pointer is a live
/// [`CutoutSlot`], during a query whose context is a `QueryCtx`.
pub(super) unsafe extern "C" fn cutout_filter(args: *const sys::RTCFilterFunctionNArguments) {
    // SAFETY: Embree passes valid arguments for the duration of the call.
    let args = unsafe { &*args };
    // SAFETY: the user pointer is the CutoutSlot registered with this geometry; the scene that
    // holds the geometry owns the slot and drops it only after releasing the RTCScene.
    let slot = unsafe { &*(args.geometryUserPtr as *const CutoutSlot) };
    let n = args.N as usize;
    let (ray, hit) = (args.ray as *const f32, args.hit as *const f32);
    for i in 0..n {
        // SAFETY: `valid` has `N` entries, which Embree lets the filter write.
        let valid = unsafe { &mut *args.valid.add(i) };
        if *valid != -1 {
            continue;
        }
        // SAFETY: `ray` is an RTCRayN and `hit` an RTCHitN of width `n`, and `i < n`; the
        // hit's fields are words `k * n + i` from its start (`RTCHitN_u`, `_v`, `_primID`).
        let (r, prim, u, v) = unsafe {
            let h = |k: usize| hit.add(k * n + i);
            (
                read_ray(ray, n, i),
                *h(layout::PRIM_ID).cast::<u32>(),
                *h(layout::U),
                *h(layout::V),
            )
        };
        // SAFETY: every query of this module's scenes passes a QueryCtx as its context, live
        // and used by no one else for the query's duration.
        let opaque = unsafe { guarded(args.context, || slot.mask.opaque(prim, u, v, &r)) };
        if opaque == Some(false) {
            *valid = 0;
        }
    }
}
