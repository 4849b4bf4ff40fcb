//! Metamaterial volumes in the scene: carrying rays through them against the surfaces.
//!
//! The media are the back-end's custom primitives ([`Volumes`]): a medium's bounds are its
//! bounding ball, and a ray "hits" it where it enters Ω. What happens inside is a deterministic (delta) event
//! (DESIGN.md §3, "Rendering through media"): [`transport`] carries the ray through with the
//! medium's own algorithm (transformed-SDF marching or geodesic integration, [Etter, Eq. 8–17]),
//! querying the scene's *surfaces* along every chord so that geometry inside the medium is hit,
//! and reports where and in which direction the ray leaves, or what it hit.
//! Chord queries see the surfaces only ([`Accel::intersect_surfaces`]), never the media.
//!
//! At build time [`surfaces_near`] finds, per medium, the surfaces whose bounds may meet Ω.
//! A medium with none is crossed without any chord query ([`Medium::transport_clear`]: the
//! closed forms of the media crate); otherwise only chords whose box meets one of those
//! surfaces' boxes are queried.

use std::sync::Arc;

use glam::{DVec3, Vec3};
use metarender_media::medium::{Chord, Medium, Transport};

use crate::accel::{Aabb, Accel, CustomHit, CustomPrimitives, Hit, QueryError, Ray, Target};
use crate::geometry::{SceneGeometry, Shape};

/// The bounding ball (centre, radius) of a medium in world space.
pub fn medium_ball(m: &Medium) -> (DVec3, f64) {
    let (lo, hi) = m.bounds();
    ((lo + hi) / 2.0, (hi.x - lo.x) / 2.0)
}

/// The media as rendering an image with pixels of `pixel_angle` radians needs them
/// ([`Medium::for_rendering`]: geodesic tolerances from the pixel footprint).
pub fn for_rendering(media: &[Medium], pixel_angle: f32) -> Arc<[Medium]> {
    media
        .iter()
        .map(|m| m.for_rendering(f64::from(pixel_angle)))
        .collect()
}

/// The world boxes of the surfaces of `geometry` that may meet each medium's domain Ω (one
/// list per medium), by the radial extent of each part against the medium's
/// ([`Medium::may_meet`]): a sphere by its ball, a quad by its box, a mesh by its box and, when
/// that is near, by each triangle's bounding ball.
pub fn surfaces_near(media: &[Medium], geometry: &SceneGeometry) -> Vec<Box<[Aabb]>> {
    let boxes: Vec<Aabb> = geometry
        .surfaces
        .iter()
        .map(|s| s.shape.bounds(&geometry.meshes))
        .collect();
    media
        .iter()
        .map(|m| {
            let meets = |(near, far): (f64, f64)| {
                // (rounding: f32 geometry, f64 medium)
                let pad = 1e-5 * (1.0 + far);
                m.may_meet((near - pad).max(0.0), far + pad)
            };
            let c = m.center;
            let ball = |o: DVec3, r: f64| ((o.distance(c) - r).max(0.0), o.distance(c) + r);
            geometry
                .surfaces
                .iter()
                .zip(&boxes)
                .filter(|(s, b)| match &s.shape {
                    Shape::Sphere { center, radius } => {
                        meets(ball(center.as_dvec3(), f64::from(*radius)))
                    }
                    Shape::Quad { .. } => meets(box_extent(b, c)),
                    Shape::Mesh {
                        mesh,
                        world_from_object,
                        ..
                    } => {
                        meets(box_extent(b, c)) && {
                            let t = &geometry.meshes[*mesh].triangles;
                            (0..t.triangle_count() as u32).any(|i| {
                                let v = t
                                    .triangle(i)
                                    .map(|p| world_from_object.transform_point3(p).as_dvec3());
                                let o = (v[0] + v[1] + v[2]) / 3.0;
                                let r = v.iter().map(|p| p.distance(o)).fold(0.0, f64::max);
                                meets(ball(o, r))
                            })
                        }
                    }
                })
                .map(|(_, b)| *b)
                .collect()
        })
        .collect()
}

/// The nearest and farthest distance of the box `b` from `c`.
fn box_extent(b: &Aabb, c: DVec3) -> (f64, f64) {
    let (lo, hi) = (b.min.as_dvec3(), b.max.as_dvec3());
    let far = (c - lo).abs().max((hi - c).abs());
    (c.clamp(lo, hi).distance(c), far.length())
}

/// Whether the segment `c` may meet `b` (their boxes overlap, padded for rounding).
fn chord_meets(c: &Chord, b: &Aabb) -> bool {
    let (lo, hi) = (c.start.min(c.end), c.start.max(c.end));
    let pad = |v: DVec3| DVec3::splat(1e-4 * (1.0 + v.abs().max_element()));
    let (blo, bhi) = (b.min.as_dvec3(), b.max.as_dvec3());
    (lo - pad(lo)).cmple(bhi + pad(bhi)).all() && (hi + pad(hi)).cmpge(blo - pad(blo)).all()
}

/// A set of media as the back-end's custom primitives; primitive `i` is `media[i]`.
#[derive(Debug, Clone)]
pub struct Volumes {
    /// The media, shared with whoever transports rays through them.
    pub media: Arc<[Medium]>,
}

impl CustomPrimitives for Volumes {
    fn count(&self) -> u32 {
        u32::try_from(self.media.len()).unwrap_or(u32::MAX)
    }

    fn bounds(&self, prim: u32) -> Aabb {
        let (lo, hi) = self.media[prim as usize].bounds();
        // Round outwards so that the f32 box still contains the f64 ball.
        let pad = |v: DVec3| 1e-6 * (1.0 + v.abs().max_element());
        Aabb {
            min: (lo - pad(lo)).as_vec3(),
            max: (hi + pad(hi)).as_vec3(),
        }
    }

    fn intersect(&self, prim: u32, ray: &Ray) -> Option<CustomHit> {
        let m = &self.media[prim as usize];
        let len = f64::from(ray.dir.length());
        let (o, d) = (ray.origin.as_dvec3(), ray.dir.as_dvec3() / len);
        let t_max = if ray.t_max.is_finite() {
            f64::from(ray.t_max) * len
        } else {
            f64::INFINITY
        };
        let t = m.intersect(o, d, f64::from(ray.t_min) * len, t_max)?;
        let ng = m.normal(o + t * d).as_vec3();
        Some(CustomHit {
            t: (t / len) as f32,
            ng,
        })
    }
}

/// Why a ray could not be carried through a medium.
#[derive(Debug, thiserror::Error)]
pub enum TransportError {
    /// A geometry query inside the medium failed.
    #[error(transparent)]
    Query(#[from] QueryError),
    /// The medium failed at a point the ray reached (named in the message).
    #[error("medium {name:?}: {cause}")]
    Medium {
        /// The medium's name.
        name: String,
        /// What went wrong, and where (part of the message, so not also a `source`).
        cause: metarender_media::MediaError,
    },
}

/// Where a transport that ended inside the medium stopped.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Stop {
    /// On a surface: the hit, with the chord ray it was found on (`t` is along that ray), and
    /// the surface's index.
    Surface(Ray, Hit, u32),
    /// At the target point (a point light) that the path passed through.
    Target,
}

/// Carries a ray that enters `medium` at `entry` going `dir` through it, querying the surfaces
/// of `accel` along each chord that meets a box of `near` (the surfaces that may meet Ω, from
/// [`surfaces_near`]), and stopping at `target` if the path passes through it first. With no
/// surface near and no target inside the medium's bounds, the crossing queries nothing.
/// Returns the transport and, when it ended inside the medium, where.
///
/// # Errors
/// [`TransportError`] when a chord query fails or the medium reports an error.
pub fn transport(
    accel: &impl Accel,
    medium: &Medium,
    near: &[Aabb],
    (entry, dir): (DVec3, DVec3),
    target: Option<Vec3>,
) -> Result<(Transport, Option<Stop>), TransportError> {
    let (c, r) = medium_ball(medium);
    let target_inside = target.is_some_and(|q| q.as_dvec3().distance(c) <= r * (1.0 + 1e-6));
    if near.is_empty() && !target_inside {
        let t = medium
            .transport_clear(entry, dir)
            .map_err(|cause| TransportError::Medium {
                name: medium.name.clone(),
                cause,
            })?;
        return Ok((t, None));
    }
    carry(accel, medium, near, target, |chords| {
        medium.transport(entry, dir, chords)
    })
}

/// As [`transport`], for a ray that starts at `start` inside the medium (it left a surface
/// within it).
///
/// # Errors
/// [`TransportError`] when a chord query fails or the medium reports an error.
pub fn transport_from(
    accel: &impl Accel,
    medium: &Medium,
    near: &[Aabb],
    (start, dir): (DVec3, DVec3),
    target: Option<Vec3>,
) -> Result<(Transport, Option<Stop>), TransportError> {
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

/// Runs `run` with a chord callback that queries the surfaces of `accel` on chords that meet a
/// box of `near` (and looks for `target` on every chord), and keeps where the path stopped.
fn carry(
    accel: &impl Accel,
    medium: &Medium,
    near: &[Aabb],
    target: Option<Vec3>,
    run: impl FnOnce(
        &mut dyn FnMut(&Chord) -> Option<f64>,
    ) -> Result<Transport, metarender_media::MediaError>,
) -> Result<(Transport, Option<Stop>), TransportError> {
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
    let t = result.map_err(|cause| TransportError::Medium {
        name: medium.name.clone(),
        cause,
    })?;
    let hit = (t.status == metarender_media::medium::Status::Hit)
        .then_some(last)
        .flatten();
    Ok((t, hit))
}
