//! Integrators: radiance along a camera ray, `Integrator::li`.
//!
//! - [`IntegratorKind::Direct`]: direct lighting with shadow rays (light samples and one BSDF
//!   sample combined by MIS), following specular chains — what the paper used for its figures.
//! - [`IntegratorKind::Path`] (traced here one path at a time as [`IntegratorKind::PathScalar`],
//!   and as a wavefront by [`super::wavefront`]): unidirectional path tracing with next-event estimation,
//!   multiple importance sampling (power heuristic) and Russian roulette ([PBR4] pbrt-v4
//!   §13.4).
//!
//! Both sample every light at each bounce when there are few, else one chosen by power
//! ([`LightChoice`], docs/design.md §3.7).
//!
//! A path's vertex is [`Estimator::scatter`], and a light sample before its shadow ray a
//! [`NeeSample`]: the loop here ([`li`]) and the [wavefront](super::wavefront) both run them, so
//! the two tracers share every term of the estimator (docs/design.md §3.9).
//!
//! Metamaterial volumes are delta events (docs/design.md §3, "Rendering through media"): a ray
//! that meets one is carried through it by the [`crate::transport`] and goes on from the exit
//! with its throughput unchanged, so a ray's [`Arrival`] is what it reaches after every medium
//! on its way. Next-event estimation evaluates the sampled light direction ω by that transported
//! ray, and both MIS strategies weigh ω by the pdfs of sampling ω itself: the light's
//! straight-line pdf (`Light::pdf_li_straight`) and the BSDF's. Through a perfect cloak the
//! transported ray is the straight one, so the estimator equals the empty scene's.

use glam::Vec3;

use crate::geometry::{Hit, Ray, SurfaceInteraction};
use crate::render::bsdf::{Bsdf, BsdfSample};
use crate::render::bump::Tangents;
use crate::render::light::{Light, LightSample};
use crate::render::material;
use crate::render::ray_cone::RayCone;
use crate::render::sampler::Sampler;
use crate::render::sampling::{Frame, power_heuristic};
use crate::render::texture::TexCoord;
pub use crate::scene::IntegratorKind;
use crate::transport::{Arrival, Loss, Reach, Spans, Tracer, TransportError, shadow_t_max, spawn};
use crate::world::World;

/// Radiance and first-hit data of one camera sample.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Radiance {
    /// Radiance along the camera ray.
    pub l: Vec3,
    /// The first surface's albedo.
    pub albedo: Vec3,
    /// The first surface's shading normal, facing the camera.
    pub normal: Vec3,
    /// Distance of the first hit along the ray (None: nothing hit).
    pub t: Option<f32>,
    /// Rays traced.
    pub rays: u64,
    /// The first ray of the path (camera, bounce or shadow ray) that a medium could not carry:
    /// the path ended there, or the light sample counted as dark.
    pub lost: Option<Loss>,
}

/// A shading point: its BSDF, frame and the geometric normal on the viewer's side
/// (the outward normal for materials with an inside).
pub(super) struct Shading {
    pub(super) bsdf: Bsdf,
    pub(super) frame: Frame,
    pub(super) ng: Vec3,
}

impl Shading {
    /// Samples the BSDF for the direction leaving towards `wo`: the sample and its world
    /// direction, or None when there is none or it crosses the geometric surface of a
    /// reflection-only BSDF.
    pub(super) fn sample(&self, wo: Vec3, lobe: f32, u: glam::Vec2) -> Option<(BsdfSample, Vec3)> {
        let bs = self.bsdf.sample_f(self.frame.to_local(wo), lobe, u)?;
        let wi = self.frame.from_local(bs.wi);
        let transmits = matches!(
            self.bsdf,
            Bsdf::Dielectric { .. } | Bsdf::ThinDielectric { .. }
        );
        (transmits || self.ng.dot(wi) * self.ng.dot(wo) > 0.0).then_some((bs, wi))
    }
}

/// Sampler dimensions (pairs) the camera ray takes before the first bounce: the film position
/// and the lens position, drawn where camera rays are made.
pub(super) const CAMERA_DIMENSIONS: u32 = 2;

/// The random numbers of one bounce, each drawn from a fixed dimension of the bounce's own
/// range (so a dimension always serves the same purpose), and only for a vertex that scatters:
/// a path that escapes draws nothing for its last segment.
#[derive(Debug, Clone, Copy)]
pub(super) struct BounceSamples {
    /// The light sample's point; its first coordinate also chooses the light (see
    /// [`LightChoice::OneByPower`]).
    light: glam::Vec2,
    /// The point that samples the BSDF's direction.
    bsdf: glam::Vec2,
    /// The number that picks the BSDF's lobe, and the one for Russian roulette.
    lobe_and_roulette: glam::Vec2,
}

impl BounceSamples {
    /// Dimensions per bounce: the light sample, the BSDF direction, and the lobe with Russian
    /// roulette.
    const DIMENSIONS: u32 = 3;

    /// The first dimension of the bounce at `depth`.
    fn first(depth: u32) -> u32 {
        CAMERA_DIMENSIONS + depth * Self::DIMENSIONS
    }

    /// The numbers of the bounce at `depth` of `s`'s stream.
    pub(super) fn draw(s: &mut Sampler, depth: u32) -> BounceSamples {
        s.set_dimension(Self::first(depth));
        BounceSamples {
            light: s.next_2d(),
            bsdf: s.next_2d(),
            lobe_and_roulette: s.next_2d(),
        }
    }
}

/// The bounce numbers of many lanes at once, one column of points per dimension: what
/// [`BounceSamples::draw`] gives each of them, drawn over the lanes ([`Sampler::points_2d`]).
#[derive(Default)]
pub(super) struct LaneDraws([Vec<glam::Vec2>; BounceSamples::DIMENSIONS as usize]);

impl LaneDraws {
    /// The numbers of the bounce at `depth` of each of `streams`, in their order.
    pub(super) fn draw(&mut self, streams: &[Sampler], depth: u32) {
        let first = BounceSamples::first(depth);
        for (d, points) in (first..).zip(self.0.iter_mut()) {
            Sampler::points_2d(streams, d, points);
        }
    }

    /// The light samples' points of the streams of the last [`LaneDraws::draw`], in their
    /// order.
    pub(super) fn light_points(&self) -> &[glam::Vec2] {
        &self.0[0]
    }

    /// The numbers of the `i`-th stream of the last [`LaneDraws::draw`].
    pub(super) fn get(&self, i: usize) -> BounceSamples {
        let [light, bsdf, lobe] = &self.0;
        BounceSamples {
            light: light[i],
            bsdf: bsdf[i],
            lobe_and_roulette: lobe[i],
        }
    }
}

/// Where the random numbers and light samples of a path's vertex come from
/// ([`Estimator::scatter`]): drawn and sampled there and then ([`Drawing`], the scalar
/// tracer's), or over the lanes beforehand (the wavefront's, [`LaneDraws`] and
/// [`Light::sample_lanes`]). Either way the same numbers and the same samples.
pub(super) trait VertexSamples {
    /// The bounce's random numbers; asked once, and only of a vertex that scatters.
    fn bounce(&mut self) -> BounceSamples;

    /// Light `k`'s sample ([`Light::sample_li`]) from `p` with the numbers `u`.
    fn light(&mut self, world: &World, k: usize, p: Vec3, u: glam::Vec2) -> Option<LightSample>;
}

/// A vertex's numbers drawn from the path's `sampler` when asked, at the bounce of `depth`,
/// and its light samples sampled when asked.
pub(super) struct Drawing<'s> {
    pub(super) sampler: &'s mut Sampler,
    pub(super) depth: u32,
}

impl VertexSamples for Drawing<'_> {
    fn bounce(&mut self) -> BounceSamples {
        BounceSamples::draw(self.sampler, self.depth)
    }

    fn light(&mut self, world: &World, k: usize, p: Vec3, u: glam::Vec2) -> Option<LightSample> {
        world.scene.lights[k].sample_li(p, u)
    }
}

/// Most lights that next-event estimation samples all of at every bounce, one shadow ray
/// each; with more, each bounce samples one chosen by power ([`LightChoice`]). Sampling each
/// light removes the noise of choosing between lights that differ (a small bright sphere and a
/// dim sky), and a few lights cost only a few shadow rays (docs/benchmarks.md has the trade
/// measured).
const EVERY_LIGHT_UP_TO: usize = 8;

/// Which lights next-event estimation samples at a bounce (docs/design.md §3.7), and so the
/// probability of choosing light j that every MIS weight of light j's strategy includes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum LightChoice {
    /// Every light, one sample each (probability 1).
    Every,
    /// One light, drawn by power from [`World::light_sampler`] with the light sample's first
    /// number, which is then stretched back over [0, 1) for sampling that light (the "sample
    /// reuse" of pbrt-v4 and Mitsuba): the samples each light gets are themselves stratified,
    /// where a separate dimension for the choice would hand each light a random subset of the
    /// pixel's stratified points.
    OneByPower,
}

impl LightChoice {
    /// The choice for a scene of `n_lights` lights.
    pub(super) fn of(n_lights: usize) -> LightChoice {
        if n_lights <= EVERY_LIGHT_UP_TO {
            LightChoice::Every
        } else {
            LightChoice::OneByPower
        }
    }

    /// The probability that a bounce's light sampling picks light `j` of `world`.
    fn pmf(self, world: &World, j: usize) -> f32 {
        match self {
            LightChoice::Every => 1.0,
            LightChoice::OneByPower => world.light_sampler.pmf(j),
        }
    }
}

/// The last scattering event: where, with what BSDF pdf, and the direction it sent the ray
/// (before any medium bent it).
pub(super) struct Prev {
    pub(super) p: Vec3,
    pub(super) pdf: f32,
    pub(super) w: Vec3,
}

/// A light sample of next-event estimation at a shading point, before its shadow ray: light
/// `k`'s sample `ls` from `p` (geometric normal `ng` on the viewer's side), with the BSDF
/// term `f` (cosine included), the MIS weight `w` and the probability `pl` of choosing the
/// light.
pub(super) struct NeeSample {
    pub(super) k: usize,
    pub(super) ls: LightSample,
    pub(super) p: Vec3,
    pub(super) ng: Vec3,
    f: Vec3,
    w: f32,
    pl: f32,
}

impl NeeSample {
    /// The radiance the light sends when its straight shadow ray is `clear`.
    pub(super) fn li_if(&self, clear: bool) -> Vec3 {
        if clear { self.ls.li } else { Vec3::ZERO }
    }

    /// The sample's estimate when radiance `li` arrives along it (the light sampling term of
    /// the MIS estimator, [PBR4] §13.4).
    pub(super) fn contribution(&self, li: Vec3) -> Vec3 {
        if li == Vec3::ZERO {
            return Vec3::ZERO;
        }
        self.f * li * self.w / (self.pl * self.ls.pdf)
    }
}

/// A camera path between vertices: its current ray, throughput, the last scattering event,
/// the depth, the ray cone, and the radiance summed so far.
pub(super) struct PathState {
    pub(super) ray: Ray,
    pub(super) beta: Vec3,
    pub(super) specular: bool,
    pub(super) prev: Prev,
    pub(super) depth: u32,
    pub(super) cone: RayCone,
    pub(super) out: Radiance,
}

impl PathState {
    /// The path of camera ray `ray`, before its first vertex.
    pub(super) fn camera(est: &Estimator<'_>, ray: Ray) -> PathState {
        PathState {
            ray,
            beta: Vec3::ONE,
            specular: true,
            prev: Prev {
                p: ray.origin,
                pdf: 0.0,
                w: ray.dir,
            },
            depth: 0,
            cone: est.camera_cone(),
            out: Radiance::default(),
        }
    }
}

/// Where a vertex's light samples go ([`Estimator::scatter`]): given the estimator, the sample
/// and the path's throughput at the vertex, the radiance to add to the path now, or `None`
/// when the caller traces the shadow ray later and adds `beta · contribution` itself, in the
/// same order.
pub(super) type NeeSink<'s, 'a> =
    dyn FnMut(&mut Estimator<'a>, NeeSample, Vec3) -> Result<Option<Vec3>, TransportError> + 's;

/// The terms of the estimators at a path's vertices (emission, light samples, escape), over
/// the world's one transport.
pub(super) struct Estimator<'a> {
    pub(super) world: &'a World,
    /// Carries every ray, and counts them.
    pub(super) tr: Tracer<'a>,
}

impl<'a> Estimator<'a> {
    /// The estimator of a render: its tracer [ends lost rays](crate::transport::Tracer::ending_lost_rays),
    /// so that a ray a medium cannot carry ends its path (kept in `tr.lost`) instead of the
    /// render.
    pub(super) fn new(world: &'a World) -> Estimator<'a> {
        Estimator {
            world,
            tr: world.tracer().ending_lost_rays(),
        }
    }

    /// The radiance that light sample `s` (light `k`'s sample `ls` at `p`) delivers: `ls.li`
    /// when the straight shadow ray is clear. Through media, what the transported ray reaches
    /// of light `k`: its surface, the environment, or (for a point or spot light) its position,
    /// on a straight segment or inside a medium. `plain` is the sample's
    /// [`Estimator::plain_shadow_ray`].
    pub(super) fn arriving(
        &mut self,
        s: &NeeSample,
        plain: Option<(Ray, Spans)>,
    ) -> Result<Vec3, TransportError> {
        let (k, ls, p, ng) = (s.k, &s.ls, s.p, s.ng);
        // The straight segment first: one that meets no medium that could bend it is a plain
        // shadow ray. Only the rest are transported.
        if let Some((segment, spans)) = plain {
            let clear = self
                .tr
                .unoccluded(&segment, &spans, self.world.light_surface(k))?;
            return Ok(s.li_if(clear));
        }
        let light: &Light = &self.world.scene.lights[k];
        let target = light.delta_position();
        // A delta light is looked for along the whole way; an area light is hit as a surface.
        let t_max = if target.is_some() {
            f32::INFINITY
        } else {
            shadow_t_max(p, ls.distance)
        };
        let a = self.tr.trace(&spawn(p, ng, ls.wi), t_max, target)?;
        let dir = a.ray.dir.normalize();
        Ok(match (a.reach, a.bent) {
            (Reach::Target, _) => ls.li,
            (Reach::Escaped, false) if target.is_none() => ls.li,
            (Reach::Escaped, true) if light.is_infinite() => light.le(dir),
            // A distant light through a medium that sends the ray on in its own direction
            // (a perfect cloak), to f32 round-off.
            (Reach::Escaped, true)
                if light
                    .delta_direction()
                    .is_some_and(|w| w.dot(dir) > 1.0 - 1e-5) =>
            {
                ls.li
            }
            (Reach::Surface(si), true) if si.light == Some(k) => light.l(si.ng, -dir),
            _ => Vec3::ZERO,
        })
    }

    /// The straight shadow ray of light sample `s`, from its point towards the light, stopping
    /// short of the light (so that the light's own surface is left out of the query), with the
    /// spans of invisible media on it ([`Tracer::shadow_spans`]), when no medium that could
    /// bend it may meet it; `None` when the sample must be transported
    /// ([`Estimator::arriving`]).
    pub(super) fn plain_shadow_ray(&self, s: &NeeSample) -> Option<(Ray, Spans)> {
        let segment = spawn(s.p, s.ng, s.ls.wi).segment(0.0, shadow_t_max(s.p, s.ls.distance));
        if !self.world.has_media() {
            return Some((segment, Spans::default()));
        }
        self.tr.shadow_spans(&segment).map(|spans| (segment, spans))
    }

    /// Where `si`'s material reads its textures, for a ray of cone width `width` at the hit
    /// arriving from `wo` ([`RayCone`]).
    pub(super) fn tex_coord(&self, si: &SurfaceInteraction, wo: Vec3, width: f32) -> TexCoord {
        if !self.world.is_textured(self.material_at(si, wo)) {
            return TexCoord {
                uv: si.uv,
                footprint: 0.0,
            };
        }
        TexCoord::of_cone(si.uv, width, si.ng.dot(wo), si.dpdu, si.dpdv)
    }

    /// The camera's ray cone.
    pub(super) fn camera_cone(&self) -> RayCone {
        let scene = &self.world.scene;
        RayCone::camera(scene.camera.pixel_angle(scene.settings.height))
    }

    /// The material of `si` seen from `wo`: its own, or the one a mix chooses there.
    fn material_at(&self, si: &SurfaceInteraction, wo: Vec3) -> u32 {
        material::chosen(&self.world.scene.materials, si.material, si.p, wo)
    }

    pub(super) fn shading(
        &self,
        si: &SurfaceInteraction,
        wo: Vec3,
        tc: &TexCoord,
    ) -> Option<Shading> {
        let material = &self.world.scene.materials[self.material_at(si, wo) as usize];
        let bsdf = material.bsdf(tc)?;
        let (mut ng, mut ns) = (si.ng, si.ns);
        if let Some(map) = &material.normal_map {
            let frame = Tangents {
                ns,
                dpdu: si.dpdu,
                dpdv: si.dpdv,
            };
            ns = map.shading_normal(&frame, tc);
        }
        if !material.has_interior() {
            // Two-sided: face the viewer; a shading normal facing away falls back to ng.
            if ng.dot(wo) < 0.0 {
                ng = -ng;
                ns = -ns;
            }
            if ns.dot(wo) <= 0.0 {
                ns = ng;
            }
        }
        Some(Shading {
            bsdf,
            frame: Frame::from_z(ns),
            ng,
        })
    }

    /// Radiance an emitter at `si` sends back along `wo`, and the pdf with which light
    /// sampling from `prev` by `choice` would have chosen the ray's departure direction (the
    /// choice of this light included): `-wo` itself for a straight ray, the straight-line pdf
    /// of `prev.w` for one that media bent on the way.
    pub(super) fn emitted(
        &self,
        si: &SurfaceInteraction,
        wo: Vec3,
        tc: &TexCoord,
        prev: &Prev,
        bent: bool,
        choice: LightChoice,
    ) -> (Vec3, f32) {
        let emission = self.world.scene.materials[si.material as usize].emission();
        if let Some(j) = si.light {
            let light = &self.world.scene.lights[j];
            let mut le = light.l(si.ng, wo);
            // A textured emitter's light holds the factor; the image is read at the hit.
            if let Some(map) = emission.and_then(|e| e.texture.as_ref()) {
                le *= map.lookup(tc).truncate();
            }
            let pdf = if bent {
                light.pdf_li_straight(prev.p, prev.w)
            } else {
                light.pdf_li(prev.p, -wo, si.p, si.ng)
            };
            (le, choice.pmf(self.world, j) * pdf)
        } else if let Some(e) = emission {
            (e.l(si.ng, wo, tc), 0.0)
        } else {
            (Vec3::ZERO, 0.0)
        }
    }

    /// Light `k`'s sample `ls` (from `si`'s point), the light chosen with probability `pl`,
    /// MIS-weighted against BSDF sampling, before visibility: `None` when it cannot contribute
    /// whatever it meets.
    fn nee_sample(
        &self,
        k: usize,
        pl: f32,
        ls: Option<LightSample>,
        si: &SurfaceInteraction,
        sh: &Shading,
        wo: Vec3,
    ) -> Option<NeeSample> {
        let light = &self.world.scene.lights[k];
        let ls = ls?;
        if ls.li == Vec3::ZERO || ls.pdf <= 0.0 {
            return None;
        }
        // No light through the geometric surface for reflection-only BSDFs.
        if sh.ng.dot(ls.wi) * sh.ng.dot(wo) <= 0.0 {
            return None;
        }
        let (wo_l, wi_l) = (sh.frame.to_local(wo), sh.frame.to_local(ls.wi));
        let (f, pdf) = sh.bsdf.f_pdf(wo_l, wi_l);
        let f = f * wi_l.z.abs();
        if f == Vec3::ZERO {
            return None;
        }
        let w = if light.is_delta() {
            1.0
        } else {
            power_heuristic(pl * ls.pdf, pdf)
        };
        Some(NeeSample {
            k,
            ls,
            p: si.p,
            ng: sh.ng,
            f,
            w,
            pl,
        })
    }

    /// Radiance from the environment along an escaping ray arriving from `dir`, MIS-weighted
    /// against light sampling by `choice` of the departure direction `prev.w` (unless that
    /// bounce was specular).
    pub(super) fn escaped(
        &self,
        dir: Vec3,
        specular: bool,
        prev: &Prev,
        choice: LightChoice,
    ) -> Vec3 {
        let mut l = Vec3::ZERO;
        for &j in &self.world.scene.infinite_lights {
            let light = &self.world.scene.lights[j];
            let le = light.le(dir);
            l += if specular {
                le
            } else {
                let pl = choice.pmf(self.world, j);
                le * power_heuristic(prev.pdf, pl * light.pdf_li(prev.p, prev.w, prev.p, prev.w))
            };
        }
        l
    }

    /// The vertex where `path`'s ray arrived (`a`), by `kind` with at most `max_depth` bounces:
    /// adds what the ray sees there (the environment, or the emission of the surface it hit,
    /// MIS-weighted), the light samples of next-event estimation (through `nee`), and samples
    /// the BSDF for the next ray (with Russian roulette for `Path`), with the bounce's random
    /// numbers and its light samples from `samples`, asked only if the vertex scatters (a
    /// surface that shades, before `max_depth`). Returns whether the path goes on from
    /// `path.ray`. The one vertex of every path integrator: the scalar tracer's loop (drawing
    /// and sampling there and then, [`Drawing`]) and the wavefront's shading stage (over its
    /// lanes beforehand) both call it.
    ///
    /// Inlined into both callers: as a call from the wavefront's shade stage it cost 2–3 % of
    /// the samples/s (docs/benchmarks.md, "Light sampling over lanes").
    ///
    /// # Errors
    /// What `nee` returns.
    #[inline(always)]
    pub(super) fn scatter(
        &mut self,
        kind: IntegratorKind,
        max_depth: u32,
        path: &mut PathState,
        a: Arrival,
        samples: &mut impl VertexSamples,
        nee: &mut NeeSink<'_, 'a>,
    ) -> Result<bool, TransportError> {
        let world = self.world;
        let n_lights = world.scene.lights.len();
        let choice = LightChoice::of(n_lights);
        let si = match a.reach {
            Reach::Escaped => {
                let dir = a.ray.dir.normalize();
                path.out.l += path.beta * self.escaped(dir, path.specular, &path.prev, choice);
                return Ok(false);
            }
            // (Camera and BSDF rays ask for no target.)
            Reach::Absorbed | Reach::Target => return Ok(false),
            Reach::Surface(si) => si,
        };
        let wo = -a.ray.dir.normalize();
        let distance = RayCone::distance(path.ray.origin, si.p);
        let tc = self.tex_coord(&si, wo, path.cone.width_at(distance));
        // Emission seen by this ray.
        let (le, pdf_light) = self.emitted(&si, wo, &tc, &path.prev, a.bent, choice);
        if le != Vec3::ZERO {
            let w = if path.specular || pdf_light == 0.0 {
                1.0
            } else {
                power_heuristic(path.prev.pdf, pdf_light)
            };
            path.out.l += path.beta * le * w;
        }
        let sh = self.shading(&si, wo, &tc);
        if path.depth == 0 {
            let out = &mut path.out;
            out.t = Some((si.p - path.ray.origin).length());
            out.normal = sh.as_ref().map_or(si.ns, |s| s.frame.n);
            out.albedo = sh.as_ref().map_or(Vec3::ZERO, |s| s.bsdf.albedo());
        }
        let Some(sh) = sh else { return Ok(false) };
        if path.depth >= max_depth {
            return Ok(false);
        }
        let us = samples.bounce();
        if !sh.bsdf.is_specular() && n_lights > 0 {
            let u_light = us.light;
            let mut sample = |est: &mut Self, k: usize, pl: f32, u: glam::Vec2| {
                let ls = samples.light(world, k, si.p, u);
                let Some(s) = est.nee_sample(k, pl, ls, &si, &sh, wo) else {
                    return Ok(());
                };
                if let Some(l) = nee(est, s, path.beta)? {
                    path.out.l += path.beta * l;
                }
                Ok::<(), TransportError>(())
            };
            match choice {
                LightChoice::Every => {
                    for k in 0..n_lights {
                        sample(self, k, 1.0, u_light)?;
                    }
                }
                LightChoice::OneByPower => {
                    let (k, pl, ux) = world.light_sampler.sample(u_light.x);
                    sample(self, k, pl, glam::Vec2::new(ux, u_light.y))?;
                }
            }
        }
        // Sample the BSDF for the next direction.
        let (lobe, rr) = (us.lobe_and_roulette.x, us.lobe_and_roulette.y);
        let Some((bs, wi)) = sh.sample(wo, lobe, us.bsdf) else {
            return Ok(false);
        };
        path.beta *= bs.f * bs.wi.z.abs() / bs.pdf;
        if !path.beta.is_finite() || path.beta == Vec3::ZERO {
            return Ok(false);
        }
        path.specular = bs.specular;
        path.cone = path.cone.bounce(distance, path.specular);
        path.prev = Prev {
            p: si.p,
            pdf: bs.pdf,
            w: wi,
        };
        path.ray = spawn(si.p, sh.ng, wi);
        path.depth += 1;
        // Russian roulette once the path has `rr_depth` bounces ([PBR4] §13.4's rule for the
        // odds). Not from the second bounce as pbrt-v4: here paths are short and most
        // light comes in the first few bounces, where roulette adds more variance than the
        // time it saves (measured in docs/benchmarks.md). `Direct` ends its paths at the first
        // non-specular bounce instead.
        let beta = path.beta.max_element();
        if kind == IntegratorKind::Path && path.depth >= world.scene.settings.rr_depth && beta < 1.0
        {
            let q = (1.0 - beta).max(0.0);
            if rr < q {
                return Ok(false);
            }
            path.beta /= 1.0 - q;
        }
        Ok(true)
    }

    /// The radiance of a finished `path`, with the rays this estimator traced and its first
    /// lost ray, taken out of both (in place: the wavefront's lanes stay where they are).
    pub(super) fn finish(&mut self, path: &mut PathState) -> Radiance {
        Radiance {
            rays: self.tr.rays,
            lost: self.tr.lost.take(),
            ..std::mem::take(&mut path.out)
        }
    }
}

/// Radiance along `ray` by `kind`, following at most `max_depth` bounces (`Sppm` renders
/// whole images in [`super::sppm`]; a single ray of it is traced as `Path`). A ray that a medium
/// cannot carry ends the path, or darkens its light sample, and is told in [`Radiance::lost`].
///
/// # Errors
/// [`TransportError`] when a ray query fails.
pub fn li(
    world: &World,
    kind: IntegratorKind,
    max_depth: u32,
    ray: Ray,
    sampler: &mut Sampler,
) -> Result<Radiance, TransportError> {
    li_from(world, kind, max_depth, ray, None, sampler)
}

/// [`li`] for a camera ray whose closest hit the caller found already (`first`, traced in a
/// packet with its neighbours): the same radiance, one query fewer. The ray must start
/// outside every medium (a medium it meets carries it on from that hit).
///
/// # Errors
/// As [`li`].
pub fn li_hit(
    world: &World,
    kind: IntegratorKind,
    max_depth: u32,
    ray: Ray,
    first: Option<Hit>,
    sampler: &mut Sampler,
) -> Result<Radiance, TransportError> {
    li_from(world, kind, max_depth, ray, Some(first), sampler)
}

/// [`li`], with the camera ray's closest hit given (`first`: `Some(hit)`) or to trace.
fn li_from(
    world: &World,
    kind: IntegratorKind,
    max_depth: u32,
    ray: Ray,
    mut first: Option<Option<Hit>>,
    sampler: &mut Sampler,
) -> Result<Radiance, TransportError> {
    let mut tr = Estimator::new(world);
    let mut path = PathState::camera(&tr, ray);
    // Each light sample's shadow ray traced there and then.
    let mut now = |est: &mut Estimator<'_>, s: NeeSample, _beta: Vec3| {
        let plain = est.plain_shadow_ray(&s);
        est.arriving(&s, plain).map(|li| Some(s.contribution(li)))
    };
    loop {
        let a = match first.take() {
            // No medium to carry it on: the camera ray ends at its hit.
            Some(hit) => tr.tr.trace_hit(&path.ray, hit)?,
            None => tr.tr.trace(&path.ray, f32::INFINITY, None)?,
        };
        let samples = &mut Drawing {
            sampler,
            depth: path.depth,
        };
        if !tr.scatter(kind, max_depth, &mut path, a, samples, &mut now)? {
            break;
        }
        if kind == IntegratorKind::Direct && !path.specular {
            // The BSDF strategy of direct lighting: this ray's emission only, then stop.
            let choice = LightChoice::of(world.scene.lights.len());
            let (ray, prev, beta) = (path.ray, &path.prev, path.beta);
            let a = tr.tr.trace(&ray, f32::INFINITY, None)?;
            let out = &mut path.out;
            match a.reach {
                Reach::Escaped => {
                    out.l += beta * tr.escaped(a.ray.dir.normalize(), false, prev, choice);
                }
                Reach::Surface(s2) => {
                    let wo = -a.ray.dir.normalize();
                    let width = path.cone.width_at(RayCone::distance(ray.origin, s2.p));
                    let tc = tr.tex_coord(&s2, wo, width);
                    let (le, pdf_light) = tr.emitted(&s2, wo, &tc, prev, a.bent, choice);
                    let w = if pdf_light == 0.0 {
                        1.0
                    } else {
                        power_heuristic(prev.pdf, pdf_light)
                    };
                    out.l += beta * le * w;
                }
                Reach::Absorbed | Reach::Target => {}
            }
            break;
        }
    }
    Ok(tr.finish(&mut path))
}
