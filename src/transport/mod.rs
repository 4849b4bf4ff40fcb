//! Carrying a ray through the scene: straight segments against the surfaces, and every medium
//! on the way crossed by its own algorithm. `path`, `direct`, `sppm` and `metarender trace`
//! all run this one [`Tracer`]; `trace` only adds a [`Recorder`] that writes down what
//! happened (docs/design.md §7).
//!
//! A ray's journey: the back-end finds the closest hit of the straight segment
//! ([`Accel::intersect`]). A surface ends it ([`Reach::Surface`]). A medium (a custom
//! primitive, [`Volumes`]) is a deterministic delta event (docs/design.md §3, "Rendering through
//! media"): [`crossing`] carries the ray through Ω, querying the surfaces on every chord the
//! medium steps along, and the ray goes on from the exit with its throughput unchanged, as a
//! new straight segment; a medium the ray cannot see ([`Transport::unbent`]) is crossed on the
//! ray's own line. The loop ends at a surface, out of the scene, or after [`MAX_CROSSINGS`].
//!
//! Where the ray's line is known in f64 (`trace`'s origin and direction, a medium's exit), it
//! is kept beside the back-end's f32 ray, and a medium's entry point is the medium's own f64
//! intersection with it: a crossing starts where the medium's algorithm would start it from
//! the exact ray, not from the f32 rounding of the hit (what keeps `trace` at the closed forms
//! to 1e-9). A ray the renderer spawns is its f32 ray, and enters at the back-end's hit.
//!
//! [`Transport::unbent`]: metarender_media::medium::Transport::unbent

pub mod crossing;
mod loss;
mod media_index;
mod record;
mod volumes;

use glam::{DVec3, Vec3};
use metarender_media::medium::{Medium, Status};

pub use crossing::{Stop, TransportError};
pub use loss::{Loss, LossCause};
pub use media_index::{MediaIndex, Spans};
pub use record::{EventLog, Recorder, Silent};
pub use volumes::Volumes;

use crate::accel::{Accel, Accelerator, QueryError};
use crate::geometry::{Hit, Ray, SceneGeometry, SurfaceInteraction, Target};

/// Most media one ray may cross before it counts as absorbed.
pub const MAX_CROSSINGS: usize = 64;

/// Offset scale for spawned rays, relative to the coordinates' magnitude.
pub fn epsilon(p: Vec3) -> f32 {
    3e-5 * (1.0 + p.abs().max_element())
}

/// A ray leaving `p` along `w`, offset along `ng` to the side `w` goes.
pub fn spawn(p: Vec3, ng: Vec3, w: Vec3) -> Ray {
    let off = epsilon(p) * if ng.dot(w) >= 0.0 { ng } else { -ng };
    Ray::new(p + off, w)
}

/// Where a shadow ray from `p` to a light sample at distance `dist` stops short of the light.
pub fn shadow_t_max(p: Vec3, dist: f32) -> f32 {
    if dist.is_finite() {
        dist * (1.0 - 1e-3) - epsilon(p)
    } else {
        f32::INFINITY
    }
}

/// What a ray reaches once the media on its way have carried it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Reach {
    /// A surface to shade.
    Surface(SurfaceInteraction),
    /// Nothing: the ray left the scene.
    Escaped,
    /// A cloak trapped the ray in its cavity, or a medium could not carry it (its maths failed,
    /// or a step budget ran out, or the ray crossed [`MAX_CROSSINGS`] media: [`Tracer::lost`]
    /// tells): it carries no light.
    Absorbed,
    /// The target point asked for (a point light's position), before anything else.
    Target,
}

/// The end of a ray's journey through the media it meets.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Arrival {
    /// What the ray reached.
    pub reach: Reach,
    /// The last straight segment: its direction is the direction of arrival.
    pub ray: Ray,
    /// Whether a medium carried the ray, so that it is no longer its own straight line.
    pub bent: bool,
}

/// The current straight line: the back-end's f32 segment, and the same line in f64 (origin and
/// unit direction) where the ray has one that is more than the f32 ray (`trace`'s origin, a
/// medium's exit). Without it, the f32 ray is the line.
#[derive(Debug, Clone, Copy)]
struct Line {
    ray: Ray,
    exact: Option<(DVec3, DVec3)>,
}

impl Line {
    /// The line of an f32 ray.
    fn of(ray: Ray) -> Line {
        Line { ray, exact: None }
    }

    /// A line leaving a medium at `p` going `d` (unit), starting the spawn offset away.
    fn leaving(p: DVec3, d: DVec3) -> Line {
        let p32 = p.as_vec3();
        Line {
            ray: Ray::new(p32, d.as_vec3()).segment(epsilon(p32), f32::INFINITY),
            exact: Some((p, d)),
        }
    }

    /// The line's origin in f64.
    fn origin(&self) -> DVec3 {
        self.exact.map_or(self.ray.origin.as_dvec3(), |(o, _)| o)
    }

    /// The line's direction in f64 (unit length where the line is exact, else the ray's).
    fn dir(&self) -> DVec3 {
        self.exact.map_or(self.ray.dir.as_dvec3(), |(_, d)| d)
    }

    /// The point at the ray's parameter `t`, in f64.
    fn at(&self, t: f32) -> DVec3 {
        match self.exact {
            Some((o, d)) => o + d * (f64::from(t) * f64::from(self.ray.dir.length())),
            None => self.ray.at(t).as_dvec3(),
        }
    }

    /// Where this line enters `medium`, which the back-end's hit at ray parameter `t` found: on
    /// an exact line, the medium's own f64 intersection with it over the same segment (the
    /// f32 hit when the f64 line just misses); else the f32 hit.
    fn entry(&self, medium: &Medium, t: f32) -> DVec3 {
        let Some((o, d)) = self.exact else {
            return self.ray.at(t).as_dvec3();
        };
        let len = f64::from(self.ray.dir.length());
        let t_max = if self.ray.t_max.is_finite() {
            f64::from(self.ray.t_max) * len
        } else {
            f64::INFINITY
        };
        medium
            .intersect(o, d, f64::from(self.ray.t_min) * len, t_max)
            .map_or_else(|| self.at(t), |s| o + d * s)
    }
}

/// Carries rays through a world's surfaces and media, counting the rays it traces; `R` hears
/// what happens on the way ([`Silent`] for rendering).
///
/// A ray that a medium cannot carry ([`Loss`]) ends there, absorbed, and the first such loss is
/// kept in [`Tracer::lost`]. A medium's failure is an error of [`Tracer::trace`], unless the
/// tracer [ends lost rays](Tracer::ending_lost_rays), as the path tracer's does: one ray near a
/// singularity must not stop a render, while `metarender trace`, a tool for one ray, reports it.
pub struct Tracer<'a, R: Recorder = Silent> {
    accel: &'a Accelerator,
    media: &'a MediaIndex,
    geometry: &'a SceneGeometry,
    recorder: R,
    /// Whether a medium's failure ends the ray ([`Reach::Absorbed`]) rather than the trace.
    end_lost_rays: bool,
    /// Rays traced so far: straight queries, and the steps of every crossing.
    pub rays: u64,
    /// The first ray so far that a medium could not carry.
    pub lost: Option<Loss>,
}

impl<'a> Tracer<'a> {
    /// A tracer over `accel` (built over `geometry` and the media of `media`).
    pub fn new(
        accel: &'a Accelerator,
        media: &'a MediaIndex,
        geometry: &'a SceneGeometry,
    ) -> Tracer<'a> {
        Tracer::recording(accel, media, geometry, Silent)
    }
}

impl<'a, R: Recorder> Tracer<'a, R> {
    /// [`Tracer::new`], telling `recorder` what happens.
    pub fn recording(
        accel: &'a Accelerator,
        media: &'a MediaIndex,
        geometry: &'a SceneGeometry,
        recorder: R,
    ) -> Tracer<'a, R> {
        Tracer {
            accel,
            media,
            geometry,
            recorder,
            end_lost_rays: false,
            rays: 0,
            lost: None,
        }
    }

    /// This tracer, ending a ray that a medium fails on as absorbed (kept in [`Tracer::lost`])
    /// instead of failing the trace.
    #[must_use]
    pub fn ending_lost_rays(self) -> Tracer<'a, R> {
        Tracer {
            end_lost_rays: true,
            ..self
        }
    }

    /// The recorder, with what it heard.
    pub fn into_recorder(self) -> R {
        self.recorder
    }

    /// Whether the world has any medium.
    pub fn has_media(&self) -> bool {
        !self.media.is_empty()
    }

    /// Follows `ray` through every medium it meets (up to `t_max` while it is still straight)
    /// to the surface it reaches, or out of the scene; with a `target`, stops there if the ray
    /// passes through it first.
    ///
    /// # Errors
    /// [`TransportError`] when a ray query fails, or a medium fails on the ray and the tracer
    /// does not [end lost rays](Tracer::ending_lost_rays).
    pub fn trace(
        &mut self,
        ray: &Ray,
        t_max: f32,
        target: Option<Vec3>,
    ) -> Result<Arrival, TransportError> {
        let ray = ray.segment(ray.t_min, t_max);
        if target.is_none() && !self.has_media() {
            // Nothing to carry the ray on: its closest hit is where it ends.
            self.rays += 1;
            let hit = self.accel.intersect(&ray)?;
            return Ok(self.straight(&Line::of(ray), hit, false));
        }
        self.follow(Line::of(ray), target, None)
    }

    /// [`Tracer::trace`] of a ray from outside every medium whose closest hit the caller found
    /// already (a camera ray traced in a packet): the same arrival, one query fewer.
    ///
    /// # Errors
    /// As [`Tracer::trace`].
    pub fn trace_hit(&mut self, ray: &Ray, hit: Option<Hit>) -> Result<Arrival, TransportError> {
        debug_assert!(self.media.containing(ray.origin.as_dvec3()).is_none());
        if !self.has_media() {
            return Ok(self.straight_hit(ray, hit));
        }
        self.follow(Line::of(*ray), None, Some(hit))
    }

    /// [`Tracer::trace_hit`] for a tracer without media ([`Tracer::has_media`] false), where
    /// the ray is its straight segment and nothing can fail: the arrival itself, not wrapped in
    /// a `Result` that a caller's loop over many rays would copy it through.
    pub fn straight_hit(&mut self, ray: &Ray, hit: Option<Hit>) -> Arrival {
        debug_assert!(!self.has_media());
        self.rays += 1;
        self.straight(&Line::of(*ray), hit, false)
    }

    /// [`Tracer::trace`] of the exact line `origin + s·dir` (`dir` unit length, f64): the
    /// media start from it, the back-end queries its f32 rounding (`metarender trace`).
    ///
    /// # Errors
    /// As [`Tracer::trace`].
    pub fn trace_line(&mut self, origin: DVec3, dir: DVec3) -> Result<Arrival, TransportError> {
        let ray = Ray::new(origin.as_vec3(), dir.as_vec3());
        let exact = Some((origin, dir));
        self.follow(Line { ray, exact }, None, None)
    }

    /// Whether the straight `segment` is clear of every surface, or of every one but surface
    /// `skip` (the area light a shadow ray aims at, [`Accel::occluded_except`]), as the ray
    /// carried through the media sees them, where that ray is the straight one: the parts of
    /// the segment inside invisible media (`spans`, its [`Tracer::shadow_spans`]: a cloak with
    /// no surface in its shell, whatever its cavity holds) are left out, and the rest is one
    /// occlusion query per piece. A segment without shadow spans (it may meet another medium)
    /// is transported instead. A segment that ends before it starts (a light sample nearer than
    /// the spawn offset) is clear without a query.
    ///
    /// # Errors
    /// [`QueryError`] when a custom primitive's code panicked.
    pub fn unoccluded(
        &mut self,
        segment: &Ray,
        spans: &Spans,
        skip: Option<u32>,
    ) -> Result<bool, QueryError> {
        if segment.t_max <= segment.t_min {
            self.rays += 1;
            return Ok(true);
        }
        let mut t_min = segment.t_min;
        let ends = spans.as_slice().iter().copied();
        for (t0, t1) in ends.chain([(segment.t_max, segment.t_max)]) {
            if t0 > t_min {
                self.rays += 1;
                let piece = segment.segment(t_min, t0);
                let blocked = match skip {
                    Some(surface) => self.accel.occluded_except(&piece, surface)?,
                    None => self.accel.occluded(&piece)?,
                };
                if blocked {
                    return Ok(false);
                }
            }
            t_min = t1;
        }
        Ok(true)
    }

    /// Whether the straight `segment` may meet a medium that could bend it, so that a shadow
    /// ray along it must be transported ([`Tracer::trace`]) rather than tested with
    /// [`Tracer::unoccluded`]: it may meet a medium's bounding ball (tested in f32 with a
    /// rounding margin, [`MediaIndex::segment_may_meet`]) other than those of invisible media,
    /// or starts or ends inside one of those ([`MediaIndex::invisible_spans`]).
    pub fn may_meet_media(&self, segment: &Ray) -> bool {
        self.shadow_spans(segment).is_none()
    }

    /// Where the straight shadow `segment` passes through invisible media, for
    /// [`Tracer::unoccluded`] to leave out ([`MediaIndex::invisible_spans`]); `None` when it
    /// may meet a medium that could bend it, and must be transported. No spans: one occlusion
    /// query of the whole segment answers for it (a packet's, say): no medium's primitive lies
    /// on it.
    pub fn shadow_spans(&self, segment: &Ray) -> Option<Spans> {
        self.media.invisible_spans(segment)
    }

    /// The loop of [`Tracer::trace`] from `line`, with the first straight segment's closest hit
    /// already found when `first` is `Some`.
    fn follow(
        &mut self,
        mut line: Line,
        target: Option<Vec3>,
        mut first: Option<Option<Hit>>,
    ) -> Result<Arrival, TransportError> {
        let media = self.media.media();
        let mut bent = false;
        // A ray leaving a surface inside a medium is carried out of it first (a ray whose hit
        // is given starts outside every medium).
        let mut inside = if first.is_some() {
            None
        } else {
            self.media.containing(line.origin())
        };
        let mut last = None;
        for _ in 0..MAX_CROSSINGS {
            let ray = line.ray;
            let (i, crossed) = if let Some(i) = inside.take() {
                let start = (line.origin(), line.dir());
                let near = self.media.surfaces_near(i);
                (
                    i,
                    crossing::leave(self.accel, &media[i], near, start, target),
                )
            } else {
                self.rays += 1;
                let hit = match first.take() {
                    Some(hit) => hit,
                    // A segment that meets no medium's ball is a query of the surfaces alone:
                    // the back-end runs no custom primitive's code on it.
                    None if !self.media.segment_may_meet(&ray) => {
                        self.accel.intersect_surfaces(&ray)?
                    }
                    None => self.accel.intersect(&ray)?,
                };
                let t_end = hit.map_or(ray.t_max, |h| h.t);
                if target.is_some_and(|q| crossing::passes_through(&ray, q, t_end).is_some()) {
                    return Ok(Arrival {
                        reach: Reach::Target,
                        ray,
                        bent,
                    });
                }
                let Some(hit) = hit.filter(|h| h.target == Target::Custom) else {
                    return Ok(self.straight(&line, hit, bent));
                };
                let i = hit.prim as usize;
                let entry = (line.entry(&media[i], hit.t), line.dir());
                let near = self.media.surfaces_near(i);
                (
                    i,
                    crossing::enter(self.accel, &media[i], near, entry, target),
                )
            };
            last = Some(i);
            let (t, stop) = match crossed {
                Ok(c) => c,
                Err(TransportError::Medium { name, cause }) if self.end_lost_rays => {
                    let cause = LossCause::Failed(cause);
                    return Ok(self.lose(name, cause, ray, true));
                }
                Err(e) => return Err(e),
            };
            self.rays += t.steps as u64;
            self.recorder.crossing(&media[i], &t, stop.as_ref());
            if t.status == Status::Exited && t.unbent {
                // The medium was invisible to the ray: the same straight ray goes on past the
                // exit, as if the medium were not there.
                let p = t.position.as_vec3();
                let len = ray.dir.length();
                let s = ((p - ray.origin).dot(ray.dir) / len + epsilon(p)) / len;
                if s < ray.t_max {
                    line.ray = ray.segment(s, ray.t_max);
                    continue;
                }
                // The segment ends inside the medium's bounds but in no part of Ω that a
                // surface meets: in a cloak's cavity (a light there), which no ray from outside
                // reaches.
                return Ok(Arrival {
                    reach: Reach::Absorbed,
                    ray,
                    bent: true,
                });
            }
            bent = true;
            match (t.status, stop) {
                (Status::Hit, Some(Stop::Surface(chord, hit, surface))) => {
                    let si = self.geometry.interaction(surface, &chord, &hit);
                    return Ok(Arrival {
                        reach: Reach::Surface(si),
                        ray: chord,
                        bent,
                    });
                }
                (Status::Hit, Some(Stop::Target)) => {
                    return Ok(Arrival {
                        reach: Reach::Target,
                        ray,
                        bent,
                    });
                }
                (Status::Exited, _) => line = Line::leaving(t.position, t.direction),
                (Status::MaxSteps, _) => {
                    let cause = LossCause::OutOfSteps(t.position);
                    return Ok(self.lose(media[i].name.clone(), cause, ray, bent));
                }
                _ => {
                    return Ok(Arrival {
                        reach: Reach::Absorbed,
                        ray,
                        bent,
                    });
                }
            }
        }
        self.recorder.exhausted();
        if let Some(i) = last {
            let cause = LossCause::TooManyCrossings(line.origin());
            self.keep_loss(media[i].name.clone(), cause);
        }
        Ok(Arrival {
            reach: Reach::Absorbed,
            ray: line.ray,
            bent,
        })
    }

    /// Ends the ray on `ray` that medium `medium` could not carry, for `cause`.
    fn lose(&mut self, medium: String, cause: LossCause, ray: Ray, bent: bool) -> Arrival {
        self.keep_loss(medium, cause);
        Arrival {
            reach: Reach::Absorbed,
            ray,
            bent,
        }
    }

    /// Keeps the loss in [`Tracer::lost`] if it is the first.
    fn keep_loss(&mut self, medium: String, cause: LossCause) {
        self.lost.get_or_insert(Loss { medium, cause });
    }

    /// Where the straight segment of `line` ends with closest hit `hit`, a surface or nothing
    /// (`hit` is no medium: [`Tracer::follow`] carries rays through those).
    fn straight(&mut self, line: &Line, hit: Option<Hit>, bent: bool) -> Arrival {
        debug_assert!(hit.is_none_or(|h| h.target != Target::Custom));
        let ray = line.ray;
        let reach = match hit {
            Some(
                h @ Hit {
                    target: Target::Surface(i),
                    ..
                },
            ) => {
                self.recorder.surface(i, line.at(h.t));
                Reach::Surface(self.geometry.interaction(i, &ray, &h))
            }
            _ => {
                self.recorder.escape();
                Reach::Escaped
            }
        };
        Arrival { reach, ray, bent }
    }
}
