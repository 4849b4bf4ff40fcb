//! User geometry: Embree callbacks that dispatch into Rust ([`CustomPrimitives`]), with panics
//! caught.
//!
//! Follows Embree's `user_geometry` tutorial: each geometry gets bounds, intersect and occluded
//! functions set on the geometry; `geometryUserPtr` points at a [`UserSlot`] that the scene owns
//! and that outlives the `RTCScene`. Per-query data travels in [`QueryCtx`], whose first field is
//! Embree's `RTCRayQueryContext`, so a callback can reach the whole struct from the pointer
//! Embree hands it.

use std::ffi::c_void;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::{Arc, Mutex};

use embree4_sys as sys;
use glam::Vec3;

use crate::accel::panic_message;
use crate::geometry::{Aabb, CustomPrimitives, Ray};

/// What `geometryUserPtr` points at: the Rust geometry and the place a panic in its bounds
/// callback (which runs on Embree's build threads) is kept until `rtcCommitScene` returns.
pub(super) struct UserSlot {
    pub geometry: Arc<dyn CustomPrimitives>,
    pub bounds_panic: Mutex<Option<String>>,
}

/// The per-query context: Embree's struct first, then ours.
#[repr(C)]
pub(super) struct QueryCtx {
    pub base: sys::RTCRayQueryContext,
    /// The first panic a callback caught during this query.
    pub panic: Option<String>,
}

impl QueryCtx {
    /// A context with no instance on the stack and no panic recorded (`rtcInitRayQueryContext`,
    /// which is inline-only in C).
    #[inline]
    pub fn new() -> Self {
        QueryCtx {
            base: sys::RTCRayQueryContext {
                instID: [sys::RTC_INVALID_ID; 1],
                instPrimID: [sys::RTC_INVALID_ID; 1],
            },
            panic: None,
        }
    }
}

/// Index helpers for Embree's SOA ray layout (`RTCRayN_*`, `RTCHitN_*`, inline-only in C):
/// field `k` of ray `i` in a packet of `n` is at `k * n + i` (in 4-byte words); in an
/// `RTCRayHitN` the hit starts at word `12 * n` (a filter function gets the `RTCHitN` on its
/// own, and its fields start at word 0).
pub(super) mod layout {
    pub const ORG: usize = 0;
    pub const TNEAR: usize = 3;
    pub const DIR: usize = 4;
    pub const TFAR: usize = 8;
    pub const HIT: usize = 12;
    pub const NG: usize = 0;
    pub const U: usize = 3;
    pub const V: usize = 4;
    pub const PRIM_ID: usize = 5;
    pub const GEOM_ID: usize = 6;
    pub const INST_ID: usize = 7;
    pub const INST_PRIM_ID: usize = 8;
}

/// Reads ray `i` of a packet of `n` at `base`.
///
/// # Safety
/// `base` must point at an `RTCRayN` (or `RTCRayHitN`) of width `n`, with `i < n`.
pub(super) unsafe fn read_ray(base: *const f32, n: usize, i: usize) -> Ray {
    // SAFETY: the caller guarantees the packet layout; every index is below 12 * n.
    let f = |k: usize| unsafe { *base.add(k * n + i) };
    Ray {
        origin: Vec3::new(f(layout::ORG), f(layout::ORG + 1), f(layout::ORG + 2)),
        dir: Vec3::new(f(layout::DIR), f(layout::DIR + 1), f(layout::DIR + 2)),
        t_min: f(layout::TNEAR),
        t_max: f(layout::TFAR),
    }
}

/// Runs a callback body (user geometry's, or a cut-out filter's), recording a panic in the
/// query context instead of unwinding.
///
/// # Safety
/// `ctx` must be the `base` field of a live [`QueryCtx`] (every query this module's scenes
/// issue passes one), used by no one else during the call.
pub(super) unsafe fn guarded<T>(
    ctx: *mut sys::RTCRayQueryContext,
    f: impl FnOnce() -> T,
) -> Option<T> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(v) => Some(v),
        Err(payload) => {
            // SAFETY: `base` is the first field of the #[repr(C)] QueryCtx the caller passed.
            let ctx = unsafe { &mut *ctx.cast::<QueryCtx>() };
            ctx.panic.get_or_insert_with(|| panic_message(&*payload));
            None
        }
    }
}

pub(super) unsafe extern "C" fn bounds_trampoline(args: *const sys::RTCBoundsFunctionArguments) {
    // SAFETY: Embree passes valid arguments whose user pointer is the UserSlot we registered.
    let args = unsafe { &*args };
    // SAFETY: the slot is owned by the scene, which outlives every build.
    let slot = unsafe { &*(args.geometryUserPtr as *const UserSlot) };
    let b = match catch_unwind(AssertUnwindSafe(|| slot.geometry.bounds(args.primID))) {
        Ok(b) => b,
        Err(payload) => {
            if let Ok(mut p) = slot.bounds_panic.lock() {
                p.get_or_insert_with(|| panic_message(&*payload));
            }
            Aabb {
                min: Vec3::ZERO,
                max: Vec3::ZERO,
            }
        }
    };
    // SAFETY: `bounds_o` points at an RTCBounds that Embree owns for this call.
    let out = unsafe { &mut *args.bounds_o };
    (out.lower_x, out.lower_y, out.lower_z) = (b.min.x, b.min.y, b.min.z);
    (out.upper_x, out.upper_y, out.upper_z) = (b.max.x, b.max.y, b.max.z);
}

/// The active lanes of a packet callback: calls `f(i, ray)` for each lane `i` whose `valid`
/// entry is -1, with the geometry's slot and the ray read from the packet.
///
/// # Safety
/// `user` must be a scene-owned [`UserSlot`], `valid` must have `n` entries and `base` must
/// point at an `RTCRayN` (or `RTCRayHitN`) of width `n`, all live for the call.
unsafe fn for_each_active(
    user: *mut c_void,
    valid: *mut i32,
    base: *mut f32,
    n: u32,
    mut f: impl FnMut(&UserSlot, usize, Ray),
) {
    // SAFETY: the caller guarantees the slot is live.
    let slot = unsafe { &*(user as *const UserSlot) };
    let n = n as usize;
    for i in 0..n {
        // SAFETY: `valid` has `n` entries.
        if unsafe { *valid.add(i) } == -1 {
            // SAFETY: the packet at `base` has width `n` and `i < n`.
            let ray = unsafe { read_ray(base, n, i) };
            f(slot, i, ray);
        }
    }
}

pub(super) unsafe extern "C" fn intersect_trampoline(
    args: *const sys::RTCIntersectFunctionNArguments,
) {
    // SAFETY: Embree passes valid arguments for the duration of the call.
    let args = unsafe { &*args };
    let (n, base) = (args.N as usize, args.rayhit as *mut f32);
    let on_ray = |slot: &UserSlot, i: usize, ray: Ray| {
        // SAFETY: our scenes always query with a QueryCtx.
        let hit = unsafe { guarded(args.context, || slot.geometry.intersect(args.primID, &ray)) };
        let Some(Some(hit)) = hit else { return };
        if !(hit.t > ray.t_min && hit.t < ray.t_max) {
            return;
        }
        // SAFETY: `context` is live for the call; the writes stay inside the RTCRayHitN.
        unsafe {
            let ctx = &*args.context;
            let w = |k: usize| base.add(k * n + i);
            let h = |k: usize| base.add((layout::HIT + k) * n + i);
            *w(layout::TFAR) = hit.t;
            *h(layout::NG) = hit.ng.x;
            *h(layout::NG + 1) = hit.ng.y;
            *h(layout::NG + 2) = hit.ng.z;
            *h(layout::U) = 0.0;
            *h(layout::V) = 0.0;
            *h(layout::PRIM_ID).cast::<u32>() = args.primID;
            *h(layout::GEOM_ID).cast::<u32>() = args.geomID;
            *h(layout::INST_ID).cast::<u32>() = ctx.instID[0];
            *h(layout::INST_PRIM_ID).cast::<u32>() = ctx.instPrimID[0];
        }
    };
    // SAFETY: Embree's arguments satisfy for_each_active's contract; the user pointer is the
    // UserSlot registered with this geometry.
    unsafe { for_each_active(args.geometryUserPtr, args.valid, base, args.N, on_ray) };
}

pub(super) unsafe extern "C" fn occluded_trampoline(
    args: *const sys::RTCOccludedFunctionNArguments,
) {
    // SAFETY: Embree passes valid arguments for the duration of the call.
    let args = unsafe { &*args };
    let (n, base) = (args.N as usize, args.ray as *mut f32);
    let on_ray = |slot: &UserSlot, i: usize, ray: Ray| {
        // SAFETY: our scenes always query with a QueryCtx.
        let hit = unsafe { guarded(args.context, || slot.geometry.occluded(args.primID, &ray)) };
        if hit == Some(true) {
            // SAFETY: the write stays inside the RTCRayN; -inf marks the ray occluded.
            unsafe { *base.add(layout::TFAR * n + i) = f32::NEG_INFINITY };
        }
    };
    // SAFETY: as in `intersect_trampoline`, with an RTCRayN.
    unsafe { for_each_active(args.geometryUserPtr, args.valid, base, args.N, on_ray) };
}

/// The user pointer to register for a slot.
pub(super) fn user_ptr(slot: &UserSlot) -> *mut c_void {
    slot as *const UserSlot as *mut c_void
}
