//! Integrators: radiance along a camera ray, `Integrator::li`.
//!
//! - [`IntegratorKind::Direct`]: direct lighting with shadow rays (every light, one light
//!   sample and one BSDF sample combined by MIS), following specular chains — what the paper
//!   used for its figures.
//! - [`IntegratorKind::Path`]: unidirectional path tracing with next-event estimation, multiple
//!   importance sampling (power heuristic) and Russian roulette ([PBR4] pbrt-v4 §13.4).
//!
//! A ray meets an [`Event`]: a surface to shade, or — for metamaterial volumes later — a
//! delta "transport" event that moves the ray to an exit point and direction without changing
//! its throughput (DESIGN.md §3, "Rendering through media"). Both integrators already handle
//! the second kind by continuing the path with the transported ray.

use glam::Vec3;

use super::bsdf::Bsdf;
use super::sampler::Sampler;
use super::sampling::{Frame, power_heuristic};
use crate::accel::{Accel, QueryError, Ray};
use crate::scene::World;
use crate::scene::primitive::SurfaceInteraction;

/// The light transport algorithm.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum IntegratorKind {
    /// Path tracing with NEE, MIS and Russian roulette.
    #[default]
    Path,
    /// Direct lighting with shadow rays and specular chains.
    Direct,
}

/// What a ray meets.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Event {
    /// A surface.
    Surface(SurfaceInteraction),
    /// A delta volume event: the ray continues as this one, throughput unchanged.
    Transport(Ray),
}

/// Radiance and first-hit data of one camera sample.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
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
}

/// A shading point: its BSDF, frame and the geometric normal on the viewer's side
/// (the outward normal for materials with an inside).
struct Shading {
    bsdf: Bsdf,
    frame: Frame,
    ng: Vec3,
}

/// The random numbers one bounce uses, drawn in a fixed order so every bounce uses the same
/// sampler dimensions whatever branch it takes.
struct BounceSamples {
    light: f32,
    u_light: glam::Vec2,
    lobe: f32,
    u_bsdf: glam::Vec2,
    rr: f32,
}

impl BounceSamples {
    fn draw(s: &mut Sampler) -> BounceSamples {
        BounceSamples {
            light: s.next_1d(),
            u_light: s.next_2d(),
            lobe: s.next_1d(),
            u_bsdf: s.next_2d(),
            rr: s.next_1d(),
        }
    }
}

/// Offset scale for spawned rays, relative to the coordinates' magnitude.
fn epsilon(p: Vec3) -> f32 {
    3e-5 * (1.0 + p.abs().max_element())
}

/// A ray leaving `p` along `w`, offset along `ng` to the side `w` goes.
fn spawn(p: Vec3, ng: Vec3, w: Vec3) -> Ray {
    let off = epsilon(p) * if ng.dot(w) >= 0.0 { ng } else { -ng };
    Ray::new(p + off, w)
}

struct Tracer<'a> {
    world: &'a World,
    rays: u64,
}

impl Tracer<'_> {
    fn event(&mut self, ray: &Ray) -> Result<Option<Event>, QueryError> {
        self.rays += 1;
        Ok(self
            .world
            .accel
            .intersect(ray)?
            .map(|hit| Event::Surface(self.world.interaction(ray, &hit))))
    }

    fn unoccluded(&mut self, p: Vec3, ng: Vec3, wi: Vec3, dist: f32) -> Result<bool, QueryError> {
        self.rays += 1;
        let ray = spawn(p, ng, wi);
        let t_max = if dist.is_finite() {
            dist * (1.0 - 1e-3) - epsilon(p)
        } else {
            f32::INFINITY
        };
        if t_max <= 0.0 {
            return Ok(true);
        }
        Ok(!self.world.accel.occluded(&ray.segment(0.0, t_max))?)
    }

    fn shading(&self, si: &SurfaceInteraction, wo: Vec3) -> Option<Shading> {
        let material = &self.world.materials[si.material as usize];
        let bsdf = material.bsdf()?;
        let (mut ng, mut ns) = (si.ng, si.ns);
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
    /// sampling from `prev` would have chosen the direction `-wo` (before light selection).
    fn emitted(&self, si: &SurfaceInteraction, wo: Vec3, prev: Vec3) -> (Vec3, f32) {
        if let Some(j) = si.light {
            let light = &self.world.lights[j];
            let le = light.l(si.ng, wo);
            let pdf = light.pdf_li(prev, -wo, si.p, si.ng);
            (le, pdf)
        } else if let Some(e) = self.world.materials[si.material as usize].emission() {
            (e.l(si.ng, wo), 0.0)
        } else {
            (Vec3::ZERO, 0.0)
        }
    }

    /// One light sample for light `k` chosen with probability `pl`, MIS-weighted against
    /// BSDF sampling.
    fn sample_light(
        &mut self,
        k: usize,
        pl: f32,
        si: &SurfaceInteraction,
        sh: &Shading,
        wo: Vec3,
        u: glam::Vec2,
    ) -> Result<Vec3, QueryError> {
        let light = &self.world.lights[k];
        let Some(ls) = light.sample_li(si.p, u) else {
            return Ok(Vec3::ZERO);
        };
        if ls.li == Vec3::ZERO || ls.pdf <= 0.0 {
            return Ok(Vec3::ZERO);
        }
        // No light through the geometric surface for reflection-only BSDFs.
        if sh.ng.dot(ls.wi) * sh.ng.dot(wo) <= 0.0 {
            return Ok(Vec3::ZERO);
        }
        let (wo_l, wi_l) = (sh.frame.to_local(wo), sh.frame.to_local(ls.wi));
        let f = sh.bsdf.f(wo_l, wi_l) * wi_l.z.abs();
        if f == Vec3::ZERO || !self.unoccluded(si.p, sh.ng, ls.wi, ls.distance)? {
            return Ok(Vec3::ZERO);
        }
        let w = if light.is_delta() {
            1.0
        } else {
            power_heuristic(pl * ls.pdf, sh.bsdf.pdf(wo_l, wi_l))
        };
        Ok(f * ls.li * w / (pl * ls.pdf))
    }

    /// Radiance from the environment along an escaping ray, MIS-weighted against light
    /// sampling from `prev` (unless the previous bounce was specular).
    fn escaped(&self, dir: Vec3, specular: bool, prev: Vec3, pdf_bsdf: f32, pl: f32) -> Vec3 {
        let mut l = Vec3::ZERO;
        for &j in &self.world.infinite_lights {
            let light = &self.world.lights[j];
            let le = light.le(dir);
            l += if specular {
                le
            } else {
                le * power_heuristic(pdf_bsdf, pl * light.pdf_li(prev, dir, prev, dir))
            };
        }
        l
    }
}

/// Radiance along `ray` by `kind`, following at most `max_depth` bounces.
///
/// # Errors
/// [`QueryError`] when a ray query fails.
pub fn li(
    world: &World,
    kind: IntegratorKind,
    max_depth: u32,
    ray: Ray,
    sampler: &mut Sampler,
) -> Result<Radiance, QueryError> {
    let mut tr = Tracer { world, rays: 0 };
    let mut out = Radiance::default();
    let mut ray = ray;
    let mut beta = Vec3::ONE;
    let mut specular = true;
    let mut prev = (ray.origin, 0.0f32);
    let mut depth = 0u32;
    let n_lights = world.lights.len();
    let pl = match kind {
        IntegratorKind::Path => 1.0 / n_lights.max(1) as f32,
        IntegratorKind::Direct => 1.0,
    };
    loop {
        let us = BounceSamples::draw(sampler);
        let si = match tr.event(&ray)? {
            None => {
                out.l += beta * tr.escaped(ray.dir, specular, prev.0, prev.1, pl);
                break;
            }
            Some(Event::Transport(next)) => {
                ray = next;
                depth += 1;
                if depth > max_depth {
                    break;
                }
                continue;
            }
            Some(Event::Surface(si)) => si,
        };
        let wo = -ray.dir.normalize();
        // Emission seen by this ray.
        let (le, pdf_light) = tr.emitted(&si, wo, prev.0);
        if le != Vec3::ZERO {
            let w = if specular || pdf_light == 0.0 {
                1.0
            } else {
                power_heuristic(prev.1, pl * pdf_light)
            };
            out.l += beta * le * w;
        }
        let sh = tr.shading(&si, wo);
        if depth == 0 {
            out.t = Some((si.p - ray.origin).length());
            out.normal = sh.as_ref().map_or(si.ns, |s| s.frame.n);
            out.albedo = sh.as_ref().map_or(Vec3::ZERO, |s| s.bsdf.albedo());
        }
        let Some(sh) = sh else { break };
        if depth >= max_depth {
            break;
        }
        let wo_l = sh.frame.to_local(wo);
        if !sh.bsdf.is_specular() && n_lights > 0 {
            match kind {
                IntegratorKind::Path => {
                    let k = ((us.light * n_lights as f32) as usize).min(n_lights - 1);
                    out.l += beta * tr.sample_light(k, pl, &si, &sh, wo, us.u_light)?;
                }
                IntegratorKind::Direct => {
                    for k in 0..n_lights {
                        out.l += beta * tr.sample_light(k, 1.0, &si, &sh, wo, us.u_light)?;
                    }
                }
            }
        }
        // Sample the BSDF for the next direction.
        let Some(bs) = sh.bsdf.sample_f(wo_l, us.lobe, us.u_bsdf) else {
            break;
        };
        let wi = sh.frame.from_local(bs.wi);
        let transmits = matches!(sh.bsdf, Bsdf::Dielectric { .. });
        if !transmits && sh.ng.dot(wi) * sh.ng.dot(wo) <= 0.0 {
            break;
        }
        beta *= bs.f * bs.wi.z.abs() / bs.pdf;
        if !beta.is_finite() || beta == Vec3::ZERO {
            break;
        }
        specular = bs.specular;
        prev = (si.p, bs.pdf);
        ray = spawn(si.p, sh.ng, wi);
        depth += 1;
        if kind == IntegratorKind::Direct && !specular {
            // The BSDF strategy of direct lighting: this ray's emission only, then stop.
            match tr.event(&ray)? {
                None => out.l += beta * tr.escaped(ray.dir, false, prev.0, prev.1, pl),
                Some(Event::Surface(s2)) => {
                    let wo2 = -ray.dir.normalize();
                    let (le, pdf_light) = tr.emitted(&s2, wo2, prev.0);
                    let w = if pdf_light == 0.0 {
                        1.0
                    } else {
                        power_heuristic(prev.1, pl * pdf_light)
                    };
                    out.l += beta * le * w;
                }
                Some(Event::Transport(_)) => {}
            }
            break;
        }
        // Russian roulette once the path has some length.
        if kind == IntegratorKind::Path && depth > 1 && beta.max_element() < 1.0 {
            let q = (1.0 - beta.max_element()).max(0.0);
            if us.rr < q {
                break;
            }
            beta /= 1.0 - q;
        }
    }
    out.rays = tr.rays;
    Ok(out)
}
