//! Crossing one medium: the medium's own algorithm carries the ray through Ω (transformed-SDF
//! marching or geodesic integration, [Etter, Eq. 8–17]), and every chord it steps along is a
//! query against the scene's *surfaces* (never the media, [`Accel::intersect_surfaces`]), so
//! that geometry inside the medium is hit (docs/design.md §3, "Rendering through media").
//!
//! A medium that no surface meets ([`super::MediaIndex::surfaces_near`] is empty; for a cloak,
//! none in its shell, whatever its cavity holds) is crossed without any chord query
//! ([`Medium::transport_clear`]: the closed forms of the media crate); otherwise only chords
//! whose box meets one of those surfaces' boxes are queried.

use glam::{DVec3, Vec3};
use metarender_media::MediaError;
use metarender_media::medium::{Chord, Medium, Status, Transport};

use crate::accel::{Accel, QueryError};
use crate::geometry::{Aabb, Hit, Ray, Target};

/// Why a ray could not be carried through a medium.
#[derive(Debug, thiserror::Error)]
pub enum TransportError {
    /// A geometry query failed.
    #[error(transparent)]
    Query(#[from] QueryError),
    /// The medium failed at a point the ray reached (named in the message).
    #[error("medium {name:?}: {cause}")]
    Medium {
        /// The medium's name.
        name: String,
        /// What went wrong, and where (part of the message, so not also a `source`).
        cause: MediaError,
    },
}

/// Where a crossing that ended inside the medium stopped.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Stop {
    /// On a surface: the hit, with the chord ray it was found on (`t` is along that ray), and
    /// the surface's index.
    Surface(Ray, Hit, u32),
    /// At the target point (a point light) that the path passed through.
    Target,
}

/// The crossing of a medium: the transport, and where it stopped when that was inside.
pub type Crossing = (Transport, Option<Stop>);

/// Carries a ray that enters `medium` at `entry` going `dir` through it, querying the surfaces
/// of `accel` along each chord that meets a box of `near` (the surfaces that may meet Ω), and
/// stopping at `target` if the path passes through it first. With no surface near and no
/// target inside the medium's bounds, the crossing queries nothing.
///
/// # Errors
/// [`TransportError`] when a chord query fails or the medium reports an error.
pub fn enter(
    accel: &impl Accel,
    medium: &Medium,
    near: &[Aabb],
    (entry, dir): (DVec3, DVec3),
    target: Option<Vec3>,
) -> Result<Crossing, TransportError> {
    let (c, r) = medium.bounding_ball();
    let target_inside = target.is_some_and(|q| q.as_dvec3().distance(c) <= r * (1.0 + 1e-6));
    if near.is_empty() && !target_inside {
        let t = medium
            .transport_clear(entry, dir)
            .map_err(|cause| failed(medium, cause))?;
        return Ok((t, None));
    }
    carry(accel, medium, near, target, |chords| {
        medium.transport(entry, dir, chords)
    })
}

/// As [`enter`], for a ray that starts at `start` inside the medium (it left a surface
/// within it).
///
/// # Errors
/// [`TransportError`] when a chord query fails or the medium reports an error.
pub fn leave(
    accel: &impl Accel,
    medium: &Medium,
    near: &[Aabb],
    (start, dir): (DVec3, DVec3),
    target: Option<Vec3>,
) -> Result<Crossing, TransportError> {
    carry(accel, medium, near, target, |chords| {
        medium.transport_from(start, dir, chords)
    })
}

/// The parameter `t` in `(ray.t_min, t_end)` at which `ray` passes through `q`, if it does, to
/// 1e-3 of the distance: a shadow ray starts a small offset off its surface point, so it misses
/// the light it was aimed at by about that offset.
pub fn passes_through(ray: &Ray, q: Vec3, t_end: f32) -> Option<f32> {
    let len = ray.dir.length();
    let d = ray.dir / len;
    let s = (q - ray.origin).dot(d);
    let off = (ray.origin + s * d - q).length();
    let t = s / len;
    (t > ray.t_min && t < t_end && off <= 1e-3 * (1.0 + s)).then_some(t)
}

fn failed(medium: &Medium, cause: MediaError) -> TransportError {
    TransportError::Medium {
        name: medium.name.clone(),
        cause,
    }
}

/// Whether the segment `c` may meet `b` (their boxes overlap, padded for rounding).
fn chord_meets(c: &Chord, b: &Aabb) -> bool {
    let (lo, hi) = (c.start.min(c.end), c.start.max(c.end));
    let pad = |v: DVec3| DVec3::splat(1e-4 * (1.0 + v.abs().max_element()));
    let (blo, bhi) = (b.min.as_dvec3(), b.max.as_dvec3());
    (lo - pad(lo)).cmple(bhi + pad(bhi)).all() && (hi + pad(hi)).cmpge(blo - pad(blo)).all()
}

/// Runs `run` with a chord callback that queries the surfaces of `accel` on chords that meet a
/// box of `near` (and looks for `target` on every chord), and keeps where the path stopped.
fn carry(
    accel: &impl Accel,
    medium: &Medium,
    near: &[Aabb],
    target: Option<Vec3>,
    run: impl FnOnce(&mut dyn FnMut(&Chord) -> Option<f64>) -> Result<Transport, MediaError>,
) -> Result<Crossing, TransportError> {
    let mut last: Option<Stop> = None;
    let mut failure: Option<QueryError> = None;
    let mut chord_query = |c: &Chord| -> Option<f64> {
        if failure.is_some() {
            return None;
        }
        let span = (c.end - c.start).as_vec3();
        let ray = Ray::new(c.start.as_vec3(), span).segment(0.0, 1.0);
        let hit = if near.iter().any(|b| chord_meets(c, b)) {
            match accel.intersect_surfaces(&ray) {
                Ok(hit) => hit,
                Err(e) => {
                    failure = Some(e);
                    return None;
                }
            }
        } else {
            None
        };
        let t_end = hit.map_or(1.0, |h| h.t);
        if let Some(t) = target.and_then(|q| passes_through(&ray, q, t_end)) {
            last = Some(Stop::Target);
            return Some(f64::from(t));
        }
        let hit = hit?;
        // Surface-only queries report surfaces only.
        let Target::Surface(surface) = hit.target else {
            return None;
        };
        last = Some(Stop::Surface(ray, hit, surface));
        Some(f64::from(hit.t))
    };
    let result = run(&mut chord_query);
    if let Some(e) = failure {
        return Err(e.into());
    }
    let t = result.map_err(|cause| failed(medium, cause))?;
    let stop = (t.status == Status::Hit).then_some(last).flatten();
    Ok((t, stop))
}
