//! A placed metamaterial: domain Ω, metric and/or transform, method and interface law.
//!
//! \[Etter\] "Developing an Algorithm for Visualizing Metamaterials" (../shared/paper).
//!
//! [`Medium::transport`] is the one entry point the renderer calls: given a world-space
//! point on ∂Ω and an incoming direction, it refracts in ([Etter, Eq. 19–31], outside
//! metric I, inside g(x_i)), runs the medium's method — transformed distance-estimator
//! marching ([`crate::march`]) or geodesic integration ([`crate::geodesic`]) — passes
//! every chord inside Ω to the caller's geometry callback, and refracts out (or
//! reflects, [Etter, Eq. 23], and continues). `interface = none` skips both
//! refractions (the paper's fig. 7). [`Medium::transport_clear`] is the same crossing for a
//! medium that no surface overlaps: no chord queries, and the closed forms of
//! [`crate::exact`] where the medium has one. The inner loops run on the built-in transform
//! or metric by value (static dispatch), not through the trait object.
//!
//! Coordinates: a medium lives in its local frame, world = center + scale · rotation ·
//! local. The metric is given in local coordinates (a rigid motion and a uniform
//! scale leave the optics unchanged: geodesics of s²g are those of g).
//!
//! ```
//! use metarender_media::medium::{Medium, Status};
//! use metarender_media::spec::MediumSpec;
//! let spec: MediumSpec = serde_json::from_str(
//!     r#"{"type": "medium", "medium": "luneburg", "radius": 1.0, "center": [0, 0, 5]}"#).unwrap();
//! let lens = spec.build().unwrap();
//! let b = 0.5f64;
//! let entry = glam::DVec3::new(-(1.0 - b * b).sqrt(), b, 5.0);
//! let out = lens.transport(entry, glam::DVec3::X, &mut |_chord| None).unwrap();
//! assert_eq!(out.status, Status::Exited);
//! assert!((out.position - glam::DVec3::new(1.0, 0.0, 5.0)).length() < 1e-6);
//! ```

use crate::error::{MediaError, Point, Result};
use crate::geodesic::{GeodesicOptions, GeodesicResult, GeodesicStatus, Stepper, integrate};
use crate::interface::{Interaction, cholesky, refract};
use crate::march::{MarchOptions, MarchResult, MarchStatus, march_among};
use crate::metric::{self, Isotropic, Metric, PushForward};
use crate::sdf::Sdf;
use crate::transform::{self, Transform};
use glam::{DMat3, DVec3};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// The algorithm used inside a medium.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// Transformed distance-estimator marching [Etter, Eq. 8–16] (needs a transform).
    TransformedSdf,
    /// Numerical integration of geodesics [Etter, Eq. 17].
    Geodesic,
}

/// What happens at ∂Ω.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum InterfaceMode {
    /// The generalized Snell's law at entry and exit (default).
    Physical,
    /// No refraction at ∂Ω (reproduces the paper's fig. 7).
    None,
}

/// A straight segment inside the medium, in world space, for geometry queries.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Chord {
    /// Start.
    pub start: DVec3,
    /// End.
    pub end: DVec3,
}

/// The kind of an event along a ray (docs/design.md §5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum EventKind {
    /// Crossed into Ω (direction: inside, after refraction).
    Enter,
    /// Left Ω (direction: outside, after refraction).
    Exit,
    /// Refracted at an internal discontinuity.
    Refract,
    /// Reflected at ∂Ω (total internal or external reflection).
    Reflect,
    /// Hit scene geometry (reported by the callback).
    Hit,
    /// Left the scene.
    Escape,
}

/// One event, in world space, with a unit direction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Event {
    /// What happened.
    pub kind: EventKind,
    /// Where.
    pub position: DVec3,
    /// The (Euclidean unit) direction after the event.
    pub direction: DVec3,
}

/// How a transport ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// Left Ω (possibly by reflection at the entry point).
    Exited,
    /// Hit geometry inside Ω.
    Hit,
    /// A step budget ran out.
    MaxSteps,
    /// The ray is in a cloak's hidden cavity and cannot leave it: the inner sphere r = R1 is
    /// the image of the single virtual point x′ = 0 [Etter, Eq. 32–35], so no path leads from
    /// the cavity into the shell. The renderer treats it as absorbed (black); `trace` reports
    /// the status `trapped`.
    Trapped,
}

/// The result of [`Medium::transport`].
#[derive(Debug, Clone, PartialEq)]
pub struct Transport {
    /// How it ended.
    pub status: Status,
    /// World position: exit point, hit point, or where the budget ran out.
    pub position: DVec3,
    /// World unit direction leaving that point.
    pub direction: DVec3,
    /// Events in order (enter, reflect, exit, hit), when the medium's `record_events` is set
    /// (else empty: no allocation on the render path).
    pub events: Vec<Event>,
    /// World points along the path inside Ω (entry, each step, exit), when the medium's
    /// `record_path` is set (else empty: no allocation on the render path).
    pub path: Vec<DVec3>,
    /// Marching or integration steps taken.
    pub steps: usize,
    /// Metric (acceleration) evaluations (geodesic method).
    pub evals: usize,
    /// Largest relative drift of g(v, v) (geodesic method).
    pub max_drift: f64,
    /// The ray left Ω on the line it came in on, in its own direction: the medium is invisible
    /// to it ([`Medium::see_through_radius`]), and the caller may carry on the same straight ray.
    pub unbent: bool,
}

/// How near ∂Ω (relative to 1 + the largest world coordinate: 8 f32 roundings) a ray's
/// origin counts as on it ([`Medium::starts_on_boundary`]): a renderer's ray starts at an f32
/// point, which rounding puts on either side of a boundary it was placed on.
pub const ON_BOUNDARY: f64 = 1e-6;

/// The ray parameter [`Medium::intersect`] gives an entry at the ray's origin: above 0 even
/// after division by a long direction and rounding to f32, as the back-ends' custom hits must
/// be (t > t_min = 0), and the origin itself to any precision.
pub const AT_ORIGIN: f64 = 1e-30;

/// The fraction of a pixel's angle that [`Medium::for_rendering`] allows as the geodesic
/// tolerance.
pub const PIXEL_FRACTION: f64 = 0.01;

/// A metamaterial placed in the world.
#[derive(Debug, Clone)]
pub struct Medium {
    /// Object name (for events).
    pub name: String,
    /// The medium kind (e.g. `pendry-cloak`).
    pub kind: String,
    /// World position of the local origin.
    pub center: DVec3,
    /// Local → world rotation.
    pub rotation: DMat3,
    /// Local → world uniform scale.
    pub scale: f64,
    /// Ω in local coordinates.
    pub domain: Sdf,
    /// Radius of a local ball around the origin containing Ω.
    pub bound_radius: f64,
    /// The metric inside Ω (local coordinates).
    pub metric: Arc<dyn Metric>,
    /// Φ (virtual → local physical), when the metric comes from one.
    pub transform: Option<Arc<dyn Transform>>,
    /// The algorithm.
    pub method: Method,
    /// The interface law at ∂Ω.
    pub interface: InterfaceMode,
    /// Geodesic options (local units).
    pub geodesic: GeodesicOptions,
    /// Marching options (virtual units).
    pub march: MarchOptions,
    /// Most internal reflections before giving up with `MaxSteps`.
    pub max_bounces: usize,
    /// Record the path inside Ω in [`Transport::path`] (off by default; [`Medium::recording`]
    /// turns it on, as [`crate::trace::trace`] does for its own copy).
    pub record_path: bool,
    /// Record [`Transport::events`] (off by default, so that a crossing on the render path
    /// allocates nothing; [`Medium::recording`] turns it on, as [`crate::trace::trace`] does for
    /// its own copy).
    pub record_events: bool,
}

impl Medium {
    /// A medium at the origin with default options; `method` must be `Geodesic`
    /// unless a transform is given.
    pub fn new(
        kind: &str,
        domain: Sdf,
        bound_radius: f64,
        metric: Arc<dyn Metric>,
        transform: Option<Arc<dyn Transform>>,
        method: Method,
    ) -> Self {
        Medium {
            name: kind.to_string(),
            kind: kind.to_string(),
            center: DVec3::ZERO,
            rotation: DMat3::IDENTITY,
            scale: 1.0,
            domain,
            bound_radius,
            metric,
            transform,
            method,
            interface: InterfaceMode::Physical,
            geodesic: GeodesicOptions::default(),
            march: MarchOptions::default(),
            max_bounces: 16,
            record_path: false,
            record_events: false,
        }
    }

    /// This medium for rendering an image whose pixels subtend `pixel_angle` radians: the
    /// adaptive geodesic tolerance is made no tighter than [`PIXEL_FRACTION`] of that (the
    /// direction error of a crossing is about the tolerance, so the error stays a small fraction
    /// of a pixel), instead of the 1e-9 default that `metarender trace` keeps. Fixed-step RK4 and
    /// the marcher are unchanged.
    pub fn for_rendering(&self, pixel_angle: f64) -> Medium {
        let mut m = self.clone();
        let tol = PIXEL_FRACTION * pixel_angle;
        if let Stepper::Dopri5 { rtol, atol, .. } = &mut m.geodesic.integrator
            && tol.is_finite()
        {
            *rtol = rtol.max(tol);
            *atol = atol.max(tol * self.bound_radius);
        }
        m
    }

    /// This medium recording what [`Medium::transport`] does: a copy with `record_path` and
    /// `record_events` on, so that [`Transport::path`] and [`Transport::events`] are filled in
    /// (as `metarender trace` reports them). The copy is cheap: the metric, transform and
    /// expressions are shared.
    pub fn recording(&self) -> Medium {
        Medium {
            record_path: true,
            record_events: true,
            ..self.clone()
        }
    }

    /// World → local point.
    pub fn to_local(&self, p: DVec3) -> DVec3 {
        self.rotation.transpose() * (p - self.center) / self.scale
    }
    /// Local → world point.
    pub fn to_world(&self, p: DVec3) -> DVec3 {
        self.center + self.rotation * p * self.scale
    }

    /// World-space axis-aligned bounds (of the bounding ball).
    pub fn bounds(&self) -> (DVec3, DVec3) {
        let r = DVec3::splat(self.bound_radius * self.scale);
        (self.center - r, self.center + r)
    }

    /// The world-space bounding ball `(centre, radius)`: the ball whose box is
    /// [`Medium::bounds`], computed from that box as `((lo + hi) / 2, (hi.x − lo.x) / 2)`, so
    /// that a caller using both the box and the ball gets exactly the same bounds from each. It
    /// equals `center` and `bound_radius · scale` up to rounding only: in floating point
    /// `(c − r) + (c + r)` need not be `2c`, nor `(c + r) − (c − r)` be `2r`.
    pub fn bounding_ball(&self) -> (DVec3, f64) {
        let (lo, hi) = self.bounds();
        ((lo + hi) / 2.0, (hi.x - lo.x) / 2.0)
    }

    /// Whether Ω may meet a world set whose points all lie at distances in `[near, far]` from
    /// the medium's centre: false only when it certainly does not (the cloak's cavity holds
    /// no part of Ω; other domains are taken as their bounding ball).
    pub fn may_meet(&self, near: f64, far: f64) -> bool {
        let (near, far) = (near / self.scale, far / self.scale);
        match self.domain {
            Sdf::Shell { inner, outer } => near <= outer && far >= inner,
            _ => near <= self.bound_radius,
        }
    }

    /// The radius of Ω's outer sphere (local units) when no ray from outside can see the medium:
    /// Φ is a radial cloak over the shell it was built for, which is continuous and the
    /// identity on that sphere, and the interface law is physical ([`crate::exact::see_through`];
    /// for either method, whose paths are the same). The smooth cloak's metric is I on that
    /// sphere, so there skipping the refraction (`interface = "none"`) changes nothing. A ray
    /// that meets no surface inside then leaves on its own line.
    pub fn see_through_radius(&self) -> Option<f64> {
        let c = self.built_cloak()?;
        let law = match self.interface {
            InterfaceMode::Physical => true,
            InterfaceMode::None => c.profile == transform::CloakProfile::Smooth,
        };
        law.then_some(c.r2)
    }

    /// The cloak Φ is, when Ω is the shell R1 ≤ r ≤ R2 it was built for.
    fn built_cloak(&self) -> Option<transform::RadialCloak> {
        match (self.transform.as_ref()?.builtin()?, &self.domain) {
            (transform::Builtin::Cloak(c), Sdf::Shell { inner, outer })
                if *inner == c.r1 && *outer == c.r2 =>
            {
                Some(c)
            }
            _ => None,
        }
    }

    /// Whether the world point is inside Ω.
    pub fn contains(&self, p: DVec3) -> bool {
        self.domain.eval(self.to_local(p)) < 0.0
    }

    /// Whether a ray from the world point `p` going `d` starts on ∂Ω, into Ω: within
    /// [`ON_BOUNDARY`] of it, on either side. Such a ray enters Ω where it starts, by the entry
    /// law ([`Medium::intersect`] reports the entry there, and [`Medium::transport_from`]
    /// applies the law): it has no entry point ahead of it to be found, and no point of Ω behind
    /// it to have come from (issue 21, class 4: a ray from the cloak's outer sphere passed the
    /// shell as if outside it, into the cavity; one from just inside went on without the law).
    pub fn starts_on_boundary(&self, p: DVec3, d: DVec3) -> bool {
        self.starts_on_boundary_local(p, self.to_local(p), self.rotation.transpose() * d)
    }

    /// [`Medium::starts_on_boundary`] for the world point `p` given also in local coordinates,
    /// `pl`, with the local direction `dl`, for a caller that has them already.
    fn starts_on_boundary_local(&self, p: DVec3, pl: DVec3, dl: DVec3) -> bool {
        let tol = ON_BOUNDARY * (1.0 + p.abs().max_element()) / self.scale;
        self.domain.eval(pl).abs() <= tol && self.domain.normal(pl).dot(dl) < 0.0
    }

    /// The first t ∈ (t_min, t_max) where the world ray o + t d (d unit) enters Ω; a ray that
    /// starts at its origin (t_min ≤ 0) on ∂Ω going in ([`Medium::starts_on_boundary`]) enters
    /// there, at t = [`AT_ORIGIN`].
    pub fn intersect(&self, o: DVec3, d: DVec3, t_min: f64, t_max: f64) -> Option<f64> {
        let ol = self.to_local(o);
        let dl = self.rotation.transpose() * d;
        // clip to the bounding ball first (Ω lies inside it): misses cost nothing and
        // sphere tracing an expression SDF gets a finite interval
        let b = ol.dot(dl);
        let r = self.bound_radius * (1.0 + 1e-9);
        let disc = b * b - (ol.length_squared() - r * r);
        if disc < 0.0 {
            return None;
        }
        if t_min <= 0.0 && t_max > AT_ORIGIN && self.starts_on_boundary_local(o, ol, dl) {
            return Some(AT_ORIGIN);
        }
        // (start a little outside the ball: sphere tracing steps off a surface it starts on)
        let t_near = (-b - disc.sqrt() - 1e-3 * r).max(t_min / self.scale);
        let t_far = (-b + disc.sqrt()).min(t_max / self.scale);
        self.domain
            .intersect(ol, dl, t_near, t_far)
            .map(|t| t * self.scale)
    }

    /// The outward unit normal of ∂Ω at a world point.
    pub fn normal(&self, p: DVec3) -> DVec3 {
        self.rotation * self.domain.normal(self.to_local(p))
    }

    fn g_checked(&self, x: DVec3) -> Result<DMat3> {
        let g = self.metric.g(x);
        if !g.is_finite() {
            return Err(MediaError::NonFinite {
                what: "metric",
                point: Point(x),
            });
        }
        if cholesky(&g).is_none() {
            return Err(MediaError::NotPositiveDefinite { point: Point(x) });
        }
        Ok(g)
    }

    /// Carries a ray that meets ∂Ω at the world point `entry` with world direction
    /// `dir` through the medium. `geometry` receives each chord inside Ω and returns
    /// the fraction along it of the closest scene hit, if any.
    ///
    /// # Errors
    /// A metric that is not positive definite, a singular Jacobian or a non-finite
    /// value at a point the ray reached (named in world coordinates).
    pub fn transport(
        &self,
        entry: DVec3,
        dir: DVec3,
        geometry: &mut dyn FnMut(&Chord) -> Option<f64>,
    ) -> Result<Transport> {
        let d = self.local_dir(dir)?;
        self.transport_local(self.to_local(entry), d, Some(geometry))
            .map_err(|e| self.world_error(e))
    }

    /// [`Medium::transport`] for a medium whose domain Ω no surface meets (the caller knows; a
    /// cloak's Ω is its shell, and what its cavity holds does not count, since no ray from
    /// outside reaches it: docs/design.md §3.6): no chord queries, and the closed-form crossing of [`crate::exact`] when the medium has
    /// one (the cloak, `linear`, the Luneburg lens and Maxwell's fish-eye; under the physical
    /// law a cloak is crossed on the ray's own line, [`Transport::unbent`]); else the medium's
    /// method without chords. Agrees with `transport` to its tolerances (tests: 1e-9).
    ///
    /// # Errors
    /// As [`Medium::transport`].
    pub fn transport_clear(&self, entry: DVec3, dir: DVec3) -> Result<Transport> {
        let d = self.local_dir(dir)?;
        self.transport_local(self.to_local(entry), d, None)
            .map_err(|e| self.world_error(e))
    }

    /// A local error in world coordinates, with the scene-file key that caused it when the
    /// medium's kind tells: the expression behind the metric, the transform or the SDF.
    fn world_error(&self, e: MediaError) -> MediaError {
        let key = match (&e, self.kind.as_str()) {
            (MediaError::NonFinite { what: "sdf", .. }, _) => {
                self.domain.is_expr().then_some("sdf")
            }
            (MediaError::NonFinite { what: "phi", .. }, "transform") => Some("phi"),
            (
                MediaError::NonFinite { .. }
                | MediaError::NotPositiveDefinite { .. }
                | MediaError::SingularJacobian { .. },
                kind,
            ) => match kind {
                "index" => Some("n"),
                "metric" => Some("xx"),
                "transform" => Some("phi_inverse"),
                _ => None,
            },
            _ => None,
        };
        let e = e.map_point(|p| self.to_world(p));
        match key {
            Some(key) => MediaError::Key {
                key,
                cause: Box::new(e),
            },
            None => e,
        }
    }

    /// Fails unless the SDF is finite at local `x` (a NaN distance is an error at run time as
    /// well as at load time).
    fn sdf_finite(&self, x: DVec3) -> Result<()> {
        if self.domain.eval(x).is_finite() {
            return Ok(());
        }
        Err(MediaError::NonFinite {
            what: "sdf",
            point: Point(x),
        })
    }

    /// World → local unit direction.
    fn local_dir(&self, dir: DVec3) -> Result<DVec3> {
        (self.rotation.transpose() * dir)
            .try_normalize()
            .ok_or(MediaError::ZeroDirection)
    }

    /// Carries a ray that starts at the world point `start` *inside* Ω (on a surface within the
    /// medium) going `dir` out of the medium: no entry refraction, the same method and exit
    /// law as [`Medium::transport`]; but a start on ∂Ω going in ([`Medium::starts_on_boundary`])
    /// is an entry there, by [`Medium::transport`].
    ///
    /// # Errors
    /// As [`Medium::transport`].
    pub fn transport_from(
        &self,
        start: DVec3,
        dir: DVec3,
        geometry: &mut dyn FnMut(&Chord) -> Option<f64>,
    ) -> Result<Transport> {
        if self.starts_on_boundary(start, dir) {
            return self.transport(start, dir, geometry);
        }
        let d = self.local_dir(dir)?;
        let x = self.to_local(start);
        let result = self
            .sdf_finite(x)
            .and_then(|()| self.g_checked(x))
            .and_then(|g| {
                // Unit speed in the metric, as after an entry with `interface = "none"`.
                let w = d / d.dot(g * d).sqrt();
                self.carry(self.transport_start(x, d), x, w, Some(geometry))
            });
        result.map_err(|e| self.world_error(e))
    }

    /// A transport that has not moved yet from local `x` along local `d`.
    fn transport_start(&self, x: DVec3, d: DVec3) -> Transport {
        Transport {
            status: Status::Exited,
            position: self.to_world(x),
            direction: self.world_dir(d),
            events: Vec::new(),
            path: if self.record_path {
                vec![self.to_world(x)]
            } else {
                Vec::new()
            },
            steps: 0,
            evals: 0,
            max_drift: 0.0,
            unbent: false,
        }
    }

    fn world_dir(&self, d: DVec3) -> DVec3 {
        (self.rotation * d).normalize_or(DVec3::X)
    }

    /// Appends an event at local `(x, d)` to `out` if events are recorded.
    fn push_event(&self, out: &mut Transport, kind: EventKind, x: DVec3, d: DVec3) {
        if self.record_events {
            out.events.push(Event {
                kind,
                position: self.to_world(x),
                direction: self.world_dir(d),
            });
        }
    }

    /// The medium's method from local `(x, w)` to ∂Ω or a hit, with chord queries if given.
    fn leg(
        &self,
        x: DVec3,
        w: DVec3,
        chord: Option<&mut dyn FnMut(DVec3, DVec3) -> Option<f64>>,
    ) -> Result<Leg> {
        match (self.method, &self.transform) {
            (Method::TransformedSdf, Some(phi)) => {
                // [Etter, Eq. 13]: x′ = Φ⁻¹(x), ω′ = DΦ⁻¹ ω (after refraction)
                let xv = phi.inverse(x);
                let wv = phi.inverse_jacobian(x) * w;
                let mo = MarchOptions {
                    record_path: self.record_path,
                    ..self.march
                };
                let (d, o) = (&self.domain, &mo);
                let r = match phi.builtin() {
                    Some(transform::Builtin::Cloak(c)) => march_among(&c, d, xv, wv, o, chord),
                    Some(transform::Builtin::Linear(l)) => march_among(&l, d, xv, wv, o, chord),
                    None => march_among(phi.as_ref(), d, xv, wv, o, chord),
                }?;
                Ok(Leg::marched(r))
            }
            _ => {
                let go = GeodesicOptions {
                    record_path: self.record_path,
                    ..self.geodesic
                };
                let mut none = |_: DVec3, _: DVec3| None;
                let c = chord.unwrap_or(&mut none);
                let (d, o) = (&self.domain, &go);
                let r = match self.metric.builtin() {
                    Some(metric::Builtin::Luneburg(l)) => integrate(&Isotropic(l), d, x, w, o, c),
                    Some(metric::Builtin::Eaton(l)) => integrate(&Isotropic(l), d, x, w, o, c),
                    Some(metric::Builtin::MaxwellFishEye(l)) => {
                        integrate(&Isotropic(l), d, x, w, o, c)
                    }
                    Some(metric::Builtin::PushForward(transform::Builtin::Cloak(t))) => {
                        integrate(&PushForward(t), d, x, w, o, c)
                    }
                    Some(metric::Builtin::PushForward(transform::Builtin::Linear(t))) => {
                        integrate(&PushForward(t), d, x, w, o, c)
                    }
                    None => integrate(self.metric.as_ref(), d, x, w, o, c),
                }?;
                Ok(Leg::integrated(r))
            }
        }
    }

    /// The closed-form leg from local `(x, w)` to ∂Ω ([`crate::exact`]), for the built-ins
    /// whose domain is the one they were built with; `None` otherwise.
    fn exact_leg(&self, x: DVec3, w: DVec3) -> Option<Leg> {
        let builtin = self.transform.as_ref().and_then(|t| t.builtin());
        let (x_o, w_o) = match (
            self.built_cloak(),
            builtin,
            self.metric.builtin(),
            &self.domain,
        ) {
            (Some(c), ..) => {
                let b = transform::Builtin::Cloak(c);
                crate::exact::transformation(&b, c.r2, c.inverse(x), c.inverse_jacobian(x) * w)
            }
            (_, Some(b @ transform::Builtin::Linear(l)), _, Sdf::Sphere { radius }) => {
                crate::exact::transformation(&b, *radius, l.inverse(x), l.inverse_jacobian(x) * w)
            }
            (_, None, Some(metric::Builtin::Luneburg(l)), Sdf::Sphere { radius })
                if *radius == l.radius =>
            {
                crate::exact::luneburg(&l, x, w)
            }
            (_, None, Some(metric::Builtin::MaxwellFishEye(l)), Sdf::Sphere { radius })
                if *radius == l.radius =>
            {
                crate::exact::fisheye(&l, x, w)
            }
            _ => None,
        }?;
        Some(Leg {
            status: Status::Exited,
            x: x_o,
            w: w_o,
            path: if self.record_path {
                vec![x_o]
            } else {
                Vec::new()
            },
            steps: 1,
            evals: 0,
            max_drift: 0.0,
        })
    }

    fn transport_local(
        &self,
        x_in: DVec3,
        d: DVec3,
        geometry: Option<Geometry>,
    ) -> Result<Transport> {
        let mut out = self.transport_start(x_in, d);
        self.sdf_finite(x_in)?;
        let n = self.domain.normal(x_in);
        if d.dot(n) >= 0.0 {
            return Ok(out); // not entering: pass by
        }
        // A cloak's inner sphere is the image of the single virtual point x′ = 0: the cavity is
        // sealed, and a ray entering the shell from inside it (nearer R1 than R2, whatever the
        // rounding of the entry point) is trapped there.
        if let (Some(_), Sdf::Shell { inner, outer }) = (&self.transform, &self.domain)
            && x_in.length() < 0.5 * (inner + outer)
        {
            out.status = Status::Trapped;
            return Ok(out);
        }
        // With no surface in Ω (the shell; the cavity is out of reach), an invisible medium's
        // crossing is the ray's own line.
        if geometry.is_none()
            && let Some(x_o) = self
                .see_through_radius()
                .and_then(|r| crate::exact::see_through(r, x_in, d))
        {
            self.push_event(&mut out, EventKind::Enter, x_in, d);
            self.push_event(&mut out, EventKind::Exit, x_o, d);
            out.position = self.to_world(x_o);
            if self.record_path {
                out.path.push(out.position);
            }
            out.steps = 1;
            out.unbent = true;
            return Ok(out);
        }
        if let Some(phi) = &self.transform
            && crate::transform::is_singular(&phi.inverse_jacobian(x_in))
        {
            return Err(MediaError::SingularJacobian { point: Point(x_in) });
        }
        let g_in = self.g_checked(x_in)?;
        // refract into Ω: outside I, inside g(x_i) [Etter, Eq. 21]
        let w = match self.interface {
            InterfaceMode::Physical => match refract(&DMat3::IDENTITY, &g_in, -n, d)? {
                Interaction::Transmitted(w) => w,
                Interaction::Reflected(r) => {
                    self.push_event(&mut out, EventKind::Reflect, x_in, r);
                    out.direction = self.world_dir(r);
                    return Ok(out);
                }
            },
            InterfaceMode::None => d / d.dot(g_in * d).sqrt(),
        };
        self.push_event(&mut out, EventKind::Enter, x_in, w);
        self.carry(out, x_in, w, geometry)
    }

    /// Runs the medium's method from local `(x, w)` inside Ω to ∂Ω, then refracts out or
    /// reflects and goes on, appending to `out`. Without `geometry` (no surface in Ω) no
    /// chord is queried and closed forms replace the method where they exist.
    fn carry(
        &self,
        mut out: Transport,
        mut x: DVec3,
        mut w: DVec3,
        mut geometry: Option<Geometry>,
    ) -> Result<Transport> {
        for _ in 0..=self.max_bounces {
            // run the method from (x, w) to ∂Ω
            let leg = match geometry.as_deref_mut() {
                Some(g) => {
                    let mut chord = |a: DVec3, b: DVec3| {
                        g(&Chord {
                            start: self.to_world(a),
                            end: self.to_world(b),
                        })
                    };
                    self.leg(x, w, Some(&mut chord))?
                }
                None => match self.exact_leg(x, w) {
                    Some(leg) => leg,
                    None => self.leg(x, w, None)?,
                },
            };
            let Leg {
                status,
                x: x_o,
                w: w_o,
                path,
                ..
            } = leg.add_to(&mut out);
            out.path.extend(path.iter().map(|p| self.to_world(*p)));
            out.position = self.to_world(x_o);
            out.direction = self.world_dir(w_o);
            match status {
                Status::Hit => {
                    out.status = Status::Hit;
                    self.push_event(&mut out, EventKind::Hit, x_o, w_o);
                    return Ok(out);
                }
                Status::MaxSteps | Status::Trapped => {
                    out.status = status;
                    return Ok(out);
                }
                Status::Exited => {}
            }
            let n = self.domain.normal(x_o);
            match self.interface {
                InterfaceMode::Physical => {
                    let g_o = self.g_checked(x_o)?;
                    match refract(&g_o, &DMat3::IDENTITY, n, w_o)? {
                        Interaction::Transmitted(t) => {
                            self.push_event(&mut out, EventKind::Exit, x_o, t);
                            out.direction = self.world_dir(t);
                            return Ok(out);
                        }
                        Interaction::Reflected(r) => {
                            // total internal reflection: continue inside
                            self.push_event(&mut out, EventKind::Reflect, x_o, r);
                            x = x_o;
                            w = r;
                        }
                    }
                }
                InterfaceMode::None => {
                    self.push_event(&mut out, EventKind::Exit, x_o, w_o);
                    return Ok(out);
                }
            }
        }
        out.status = Status::MaxSteps;
        Ok(out)
    }
}

/// The caller's geometry callback (see [`Medium::transport`]).
type Geometry<'a> = &'a mut dyn FnMut(&Chord) -> Option<f64>;

/// One run of a medium's method from a point inside Ω to ∂Ω or a hit, in local coordinates.
struct Leg {
    status: Status,
    x: DVec3,
    w: DVec3,
    path: Vec<DVec3>,
    steps: usize,
    evals: usize,
    max_drift: f64,
}

impl Leg {
    fn marched(r: MarchResult) -> Leg {
        Leg {
            status: match r.status {
                MarchStatus::Exit => Status::Exited,
                MarchStatus::Hit => Status::Hit,
                MarchStatus::MaxSteps => Status::MaxSteps,
            },
            x: r.x,
            w: r.direction,
            path: r.path,
            steps: r.steps,
            evals: 0,
            max_drift: 0.0,
        }
    }

    fn integrated(r: GeodesicResult) -> Leg {
        Leg {
            status: match r.status {
                GeodesicStatus::Exit => Status::Exited,
                GeodesicStatus::Hit => Status::Hit,
                GeodesicStatus::MaxSteps => Status::MaxSteps,
            },
            x: r.x,
            w: r.v,
            path: r.path,
            steps: r.steps,
            evals: r.evals,
            max_drift: r.max_drift,
        }
    }

    /// Adds the leg's counters to `out` and returns it.
    fn add_to(self, out: &mut Transport) -> Leg {
        out.steps += self.steps;
        out.evals += self.evals;
        out.max_drift = out.max_drift.max(self.max_drift);
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metric::Luneburg;

    /// A Luneburg lens of radius 0.3 placed off the origin, rotated and scaled.
    fn placed_lens() -> Medium {
        let mut m = Medium::new(
            "luneburg",
            Sdf::Sphere { radius: 0.3 },
            0.3,
            Arc::new(Isotropic(Luneburg { radius: 0.3 })),
            None,
            Method::Geodesic,
        );
        m.center = DVec3::new(-2.0, 0.1, 3.1);
        m.rotation = DMat3::from_rotation_z(0.4) * DMat3::from_rotation_x(-1.1);
        m.scale = 1.7;
        m
    }

    #[test]
    fn the_bounding_ball_is_the_ball_of_the_bounds() {
        let m = placed_lens();
        let (c, r) = m.bounding_ball();
        // bit for bit the ball of the box
        let (lo, hi) = m.bounds();
        assert_eq!((c, r), ((lo + hi) / 2.0, (hi.x - lo.x) / 2.0));
        // the placement's centre and radius up to rounding, and here not exactly: the box's
        // sum and difference round c.y = 0.1 and r = 0.3 · 1.7 (about c.x = −2)
        assert_close!(c, m.center, 1e-15);
        assert_close!(r, m.bound_radius * m.scale, 1e-15);
        assert_ne!(c.y, m.center.y);
        assert_ne!(r, m.bound_radius * m.scale);
        // it holds Ω: points of ∂Ω in world space lie within r of c (to rounding)
        let mut u = crate::test_util::uniform(21);
        for _ in 0..200 {
            let Some(dir) = DVec3::new(u(), u(), u()).try_normalize() else {
                continue;
            };
            let p = m.to_world(dir * 0.3);
            assert!((p - c).length() <= r * (1.0 + 1e-12), "{p}");
        }
    }

    #[test]
    fn a_recording_copy_records_path_and_events() {
        let m = placed_lens();
        let rec = m.recording();
        assert!(rec.record_path && rec.record_events);
        assert!(!m.record_path && !m.record_events);
        assert_eq!(
            (rec.name.as_str(), rec.center, rec.scale),
            ("luneburg", m.center, m.scale)
        );
        // the same crossing, now with its events and path
        let d = m.rotation * DVec3::X;
        let o = m.to_world(DVec3::new(-1.0, 0.1, 0.0));
        let t = m.intersect(o, d, 0.0, f64::INFINITY).unwrap();
        let plain = m.transport(o + d * t, d, &mut |_| None).unwrap();
        let recorded = rec.transport(o + d * t, d, &mut |_| None).unwrap();
        assert!(plain.events.is_empty() && plain.path.is_empty());
        let kinds: Vec<_> = recorded.events.iter().map(|e| e.kind).collect();
        assert_eq!(kinds, [EventKind::Enter, EventKind::Exit]);
        assert!(recorded.path.len() > 2);
        assert_eq!(recorded.status, plain.status);
        assert_eq!(recorded.position, plain.position);
        assert_eq!(recorded.direction, plain.direction);
    }
}
