//! Stochastic progressive photon mapping: [`render`].
//!
//! [HJ09] T. Hachisuka, H. W. Jensen, "Stochastic progressive photon mapping", SIGGRAPH Asia
//! 2009. [KZ11] C. Knaus, M. Zwicker, "Progressive photon mapping: a probabilistic approach",
//! ACM TOG 30(3), 2011. [PBR3] pbrt-v3 §16.2 (SPPM); pbrt-v4's `SPPMIntegrator` has the same
//! parameters (initial radius, α = 2/3, photons per iteration).
//!
//! Each iteration (one `spp`):
//! 1. **Camera pass**: one camera path per pixel follows specular chains and the media it meets
//!    (the tracer of [`super::radiance`], so media bend it exactly as they bend path-traced
//!    rays) to its *visible point*, the first non-specular surface, adding the emission it sees
//!    on the way.
//! 2. **Photon pass**: photons leave the lights (chosen by power, `World::light_sampler`, then `Light::sample_le`) and are
//!    carried by the same tracer through media — marching or geodesics, the interface law with
//!    reflection and total internal reflection, surfaces inside media — and scattered by the
//!    surfaces' BSDFs with Russian roulette. Every non-specular hit is stored, the first one
//!    included: there is no next-event estimation, so the light that reaches a surface only
//!    through a lens (or from a `beam`, which nothing else can reach) is found like any other.
//! 3. **Gather**: a hash grid over the photons ([`super::photon_grid`]) gives each visible
//!    point the photons within its radius; [HJ09, Eq. 9–12] then shrink the radius and rescale
//!    the accumulated flux τ: N ← N + αM, r ← r √((N + αM)/(N + M)), τ ← (τ + Φ) r′²/r².
//!
//! The pixel's radiance after k iterations of P photons is L_e/k + τ / (k P π r²): consistent
//! as r → 0 ([HJ09, §4]; [KZ11]: α = 2/3 balances the variance and the bias of the radius).
//!
//! A ray that a medium cannot carry ([`crate::transport::Loss`]) ends its camera path (which
//! keeps the emission it saw before, and gathers nothing) or its photon (which keeps the hits
//! it stored before), as it ends a `path` render's camera path: both are counted in the state
//! ([`super::accumulation::SppmSums`]: checkpoints keep them) and the render fails only past
//! [`super::MAX_LOST_FRACTION`] of either (docs/design.md §3.4, docs/reliability.md).
//!
//! Determinism: camera samples are seeded by (pixel, iteration) and photons by (iteration,
//! index) ([`photon_sampler`]: each iteration's photons scrambled on their own), chunks of photons have fixed boundaries, and each pixel gathers its photons in the
//! grid's sorted order, so the image does not depend on the thread count. Memory per
//! iteration is bounded: the photon buffers, the grid and the visible points are reused.

use std::ops::Range;

use glam::{DVec3, Vec2, Vec3};
use rayon::prelude::*;

use super::accumulation::{FilmState, PixelState, Sums};
use super::photon_grid::PhotonGrid;
use super::radiance::{Estimator, LightChoice, Prev};
use super::{LostPaths, RenderError};
use crate::render::bsdf::Bsdf;
use crate::render::ray_cone::RayCone;
use crate::render::sampler::Sampler;
use crate::render::sampling::Frame;
use crate::transport::{Loss, Reach, TransportError, spawn};
use crate::world::World;

/// Photons traced by one task: fixed, so chunk boundaries do not depend on the thread count.
const CHUNK: usize = 1024;

/// Seed offset of the photon streams, so that they differ from the camera streams.
const PHOTON_SEED: u64 = 0x5350_504d_5048_4f54;

/// Where a camera path stopped to gather photons.
#[derive(Debug, Clone, Copy)]
struct VisiblePoint {
    p: Vec3,
    /// Unit direction back along the camera path.
    wo: Vec3,
    bsdf: Bsdf,
    frame: Frame,
    /// Throughput of the camera path.
    beta: Vec3,
    /// Scattering events before it (specular bounces).
    depth: u32,
}

/// A photon stored where it met a non-specular surface.
#[derive(Debug, Clone, Copy)]
struct PhotonHit {
    /// Unit direction back towards where the photon came from.
    wi: Vec3,
    /// Flux it carries.
    beta: Vec3,
    /// Surface scatterings before this hit.
    depth: u32,
}

/// [PBR4, §9.5.2]: refraction scales radiance by 1/η′², which the BSDF includes for camera
/// paths; photons carry flux, which refraction does not scale, so they undo it.
fn importance_scale(bsdf: &Bsdf, wo: Vec3, wi: Vec3) -> f32 {
    match *bsdf {
        Bsdf::Dielectric { eta, .. } if wo.z * wi.z < 0.0 => {
            let etap = if wo.z > 0.0 { eta } else { 1.0 / eta };
            etap * etap
        }
        _ => 1.0,
    }
}

/// What a part of a pass traced: the rays, and the paths lost (in the pass's order).
#[derive(Debug, Default)]
struct Traced {
    rays: u64,
    lost: LostPaths,
}

impl Traced {
    /// These and then one path of `rays` rays, lost if `lost`.
    fn and(mut self, (rays, lost): (u64, Option<Loss>)) -> Traced {
        self.rays += rays;
        if let Some(loss) = lost {
            self.lost.merge(LostPaths {
                paths: 1,
                first: Some(loss.to_string()),
            });
        }
        self
    }

    /// These and then `later` (associative: rayon's reduce keeps the order of the parts, so
    /// the first loss is the sequential one whatever the threads).
    fn then(mut self, later: Traced) -> Traced {
        self.rays += later.rays;
        self.lost.merge(later.lost);
        self
    }
}

/// The shared state of one render.
struct Sppm<'a> {
    world: &'a World,
    photons: usize,
    alpha: f64,
}

impl Sppm<'_> {
    /// Follows the camera sample of pixel (x, y) in `iteration` to its visible point `vp`;
    /// adds the emission it sees to `px` and returns the rays traced and, if a medium could
    /// not carry a ray of it, the loss (the path ends there, with no visible point).
    fn camera_path(
        &self,
        (x, y): (u32, u32),
        iteration: u32,
        px: &mut PixelState,
        vp: &mut Option<VisiblePoint>,
    ) -> Result<(u64, Option<Loss>), TransportError> {
        let s = &self.world.scene.settings;
        let mut tr = Estimator::new(self.world);
        let mut sampler = Sampler::new(s.seed, x, y, iteration);
        let size = Vec2::new(s.width as f32, s.height as f32);
        let pattern = Sampler::film_pattern(s.seed, x, y, s.spp);
        let film = (Vec2::new(x as f32, y as f32) + sampler.film_2d(&pattern)) / size;
        let lens = sampler.next_2d();
        let camera_ray = self.world.scene.camera.ray_lens(film, lens);
        let mut ray = camera_ray;
        let mut beta = Vec3::ONE;
        let mut le = Vec3::ZERO;
        *vp = None;
        // Specular chains only: the MIS inputs of `emitted`/`escaped` are unused.
        let prev = Prev {
            p: ray.origin,
            pdf: 0.0,
            w: ray.dir,
        };
        let mut cone = tr.camera_cone();
        for depth in 0..=s.max_depth {
            let (lobe, u) = (sampler.next_1d(), sampler.next_2d());
            let a = tr.tr.trace(&ray, f32::INFINITY, None)?;
            let si = match a.reach {
                Reach::Escaped => {
                    le += beta * tr.escaped(a.ray.dir.normalize(), true, &prev, LightChoice::Every);
                    break;
                }
                Reach::Absorbed | Reach::Target => break,
                Reach::Surface(si) => si,
            };
            let wo = -a.ray.dir.normalize();
            let distance = RayCone::distance(ray.origin, si.p);
            let tc = tr.tex_coord(&si, wo, cone.width_at(distance));
            le += beta
                * tr.emitted(&si, wo, &tc, &prev, a.bent, LightChoice::Every)
                    .0;
            let sh = tr.shading(&si, wo, &tc);
            if depth == 0 {
                let forward = self.world.scene.camera.forward();
                px.aov.depth += (si.p - camera_ray.origin).length() * camera_ray.dir.dot(forward);
                px.aov.hits += 1;
                px.aov.normal += sh.as_ref().map_or(si.ns, |s| s.frame.n);
                px.aov.albedo += sh.as_ref().map_or(Vec3::ZERO, |s| s.bsdf.albedo());
            }
            let Some(sh) = sh else { break };
            if depth >= s.max_depth {
                break;
            }
            if !sh.bsdf.is_specular() {
                *vp = Some(VisiblePoint {
                    p: si.p,
                    wo,
                    bsdf: sh.bsdf,
                    frame: sh.frame,
                    beta,
                    depth,
                });
                break;
            }
            let Some((bs, wi)) = sh.sample(wo, lobe, u) else {
                break;
            };
            beta *= bs.f * bs.wi.z.abs() / bs.pdf;
            if !beta.is_finite() || beta == Vec3::ZERO {
                break;
            }
            cone = cone.bounce(distance, true);
            ray = spawn(si.p, sh.ng, wi);
        }
        if le.is_finite() {
            px.le += le.as_dvec3();
        }
        Ok((tr.tr.rays, tr.tr.lost))
    }

    /// Traces photon `index` of `iteration`, appending its non-specular hits to `hits` and
    /// their positions to `points`; returns the rays traced and, if a medium could not carry
    /// a ray of it, the loss (the photon ends there).
    fn photon(
        &self,
        (iteration, index): (u32, u64),
        hits: &mut Vec<PhotonHit>,
        points: &mut Vec<Vec3>,
    ) -> Result<(u64, Option<Loss>), TransportError> {
        let s = &self.world.scene.settings;
        let mut tr = Estimator::new(self.world);
        let mut sampler = photon_sampler(s.seed, iteration, index);
        let (k, p_light, _) = self.world.light_sampler.sample(sampler.next_1d());
        let (u_pos, u_dir) = (sampler.next_2d(), sampler.next_2d());
        let light = &self.world.scene.lights[k];
        let Some(photon) = light.sample_le(u_pos, u_dir, &self.world.sphere) else {
            return Ok((0, None));
        };
        let mut beta = photon.beta / p_light;
        let mut ray = spawn(photon.origin, photon.dir, photon.dir);
        for depth in 0..s.max_depth {
            let (lobe, u, rr) = (sampler.next_1d(), sampler.next_2d(), sampler.next_1d());
            let a = tr.tr.trace(&ray, f32::INFINITY, None)?;
            let Reach::Surface(si) = a.reach else { break };
            let wo = -a.ray.dir.normalize();
            let tc = tr.tex_coord(&si, wo, 0.0);
            let Some(sh) = tr.shading(&si, wo, &tc) else {
                break;
            };
            if !sh.bsdf.is_specular() {
                hits.push(PhotonHit {
                    wi: wo,
                    beta,
                    depth,
                });
                points.push(si.p);
            }
            let Some((bs, wi)) = sh.sample(wo, lobe, u) else {
                break;
            };
            let scale = importance_scale(&sh.bsdf, sh.frame.to_local(wo), bs.wi);
            let beta_new = beta * bs.f * bs.wi.z.abs() / bs.pdf * scale;
            // Russian roulette by the throughput's change ([PBR3, §16.2.3]).
            let q = (1.0 - beta_new.max_element() / beta.max_element()).max(0.0);
            if rr < q {
                break;
            }
            beta = beta_new / (1.0 - q);
            if !beta.is_finite() || beta == Vec3::ZERO {
                break;
            }
            ray = spawn(si.p, sh.ng, wi);
        }
        Ok((tr.tr.rays, tr.tr.lost))
    }
}

/// The sample stream of photon `index` of `iteration`: within an iteration the photons are the
/// successive points of one shuffled, Owen-scrambled Sobol sequence (stratified over the
/// iteration), and each iteration has a scramble of its own. One stream over all iterations
/// made the iterations' photons complementary parts of one net, so that the photon count M
/// of an iteration, which shrinks the radius ([HJ09, Eq. 9–12]), was correlated with the
/// counts before it, and the progressive estimate, which assumes independent iterations,
/// read E low (issue 21, class 29: 1–3 % in the dim part of a Luneburg lens's caustic).
fn photon_sampler(seed: u64, iteration: u32, index: u64) -> Sampler {
    Sampler::new(
        seed ^ PHOTON_SEED,
        iteration,
        (index >> 32) as u32,
        index as u32,
    )
}

/// Per-iteration buffers, reused (never reallocated once large enough).
#[derive(Default)]
struct Arena {
    /// Each chunk's photon hits and their positions.
    chunks: Vec<(Vec<PhotonHit>, Vec<Vec3>)>,
    /// All hits of the iteration, in photon order.
    hits: Vec<PhotonHit>,
    points: Vec<Vec3>,
    grid: PhotonGrid,
}

/// Photons per iteration: `render.sppm.photons`, or one per pixel.
pub fn photons(world: &World) -> u64 {
    let s = &world.scene.settings;
    s.sppm
        .photons
        .map_or(u64::from(s.width) * u64::from(s.height), u64::from)
}

/// The gather radius of the first iteration: `render.sppm.radius`, or 1% of the scene's
/// bounding-sphere radius.
pub fn initial_radius(world: &World) -> f32 {
    world
        .scene
        .settings
        .sppm
        .radius
        .unwrap_or(0.01 * world.sphere.radius)
}

/// A stochastic progressive photon mapping render of `world` ([`Run::iterations`]), with its
/// buffers reused from one iteration to the next.
pub struct Run<'a> {
    sppm: Sppm<'a>,
    arena: Arena,
    /// Each pixel's visible point of the current iteration (not kept across iterations).
    vps: Vec<Option<VisiblePoint>>,
}

impl<'a> Run<'a> {
    /// The buffers of a render of `world`.
    pub fn new(world: &'a World) -> Run<'a> {
        let s = &world.scene.settings;
        Run {
            sppm: Sppm {
                world,
                photons: photons(world) as usize,
                alpha: f64::from(s.sppm.alpha),
            },
            arena: Arena::default(),
            vps: vec![None; s.width as usize * s.height as usize],
        }
    }

    /// Runs `iterations` (each of `render.sppm.photons` photons) on the current rayon pool,
    /// updating the pixels and the lost paths of `state`; `on_step(done, spp)` after each.
    ///
    /// # Errors
    /// [`RenderError`] when a ray query fails (a ray a medium cannot carry is counted, not an
    /// error: [`super::render_passes`] checks the counts).
    pub fn iterations(
        &mut self,
        state: &mut FilmState,
        iterations: Range<u32>,
        on_step: &(dyn Fn(u64, u64) + Sync),
    ) -> Result<(), RenderError> {
        let Sums::Sppm(sums) = &mut state.sums else {
            unreachable!("an sppm render's state has pixels");
        };
        for iteration in iterations {
            let (camera, photons) = self.iteration(&mut sums.pixels, iteration)?;
            state.rays += camera.rays + photons.rays;
            sums.lost.merge(camera.lost);
            sums.lost_photons.merge(photons.lost);
            on_step(u64::from(iteration) + 1, u64::from(state.spp));
        }
        Ok(())
    }

    /// One iteration over `pixels`; returns what its camera pass and its photon pass traced.
    fn iteration(
        &mut self,
        pixels: &mut [PixelState],
        iteration: u32,
    ) -> Result<(Traced, Traced), TransportError> {
        let (sppm, arena) = (&self.sppm, &mut self.arena);
        let world = sppm.world;
        let s = &world.scene.settings;
        let w = s.width as usize;
        // 1. Camera pass.
        let camera = pixels
            .par_chunks_mut(w)
            .zip(self.vps.par_chunks_mut(w))
            .enumerate()
            .map(|(y, (row, vps))| {
                row.iter_mut().zip(vps).enumerate().try_fold(
                    Traced::default(),
                    |t, (x, (px, vp))| {
                        Ok::<_, TransportError>(t.and(sppm.camera_path(
                            (x as u32, y as u32),
                            iteration,
                            px,
                            vp,
                        )?))
                    },
                )
            })
            .try_reduce(Traced::default, |a, b| Ok(a.then(b)))?;
        if world.scene.lights.is_empty() {
            return Ok((camera, Traced::default()));
        }
        // 2. Photon pass, in chunks of fixed size.
        let n_chunks = sppm.photons.div_ceil(CHUNK);
        arena.chunks.resize_with(n_chunks, Default::default);
        let photons = arena
            .chunks
            .par_iter_mut()
            .enumerate()
            .map(|(c, (hits, points))| {
                hits.clear();
                points.clear();
                let end = ((c + 1) * CHUNK).min(sppm.photons);
                (c * CHUNK..end).try_fold(Traced::default(), |t, j| {
                    Ok::<_, TransportError>(t.and(sppm.photon(
                        (iteration, j as u64),
                        hits,
                        points,
                    )?))
                })
            })
            .try_reduce(Traced::default, |a, b| Ok(a.then(b)))?;
        arena.hits.clear();
        arena.points.clear();
        for (hits, points) in &arena.chunks {
            arena.hits.extend_from_slice(hits);
            arena.points.extend_from_slice(points);
        }
        // 3. Gather: cells twice the largest radius, so a ball meets at most 8 cells.
        let r_max = pixels
            .iter()
            .zip(&self.vps)
            .filter(|(_, vp)| vp.is_some())
            .fold(0.0f32, |m, (p, _)| m.max(p.r));
        if r_max > 0.0 {
            arena.grid.build(&arena.points, 2.0 * r_max);
        }
        let (grid, hits, points) = (&arena.grid, &arena.hits, &arena.points);
        pixels.par_iter_mut().zip(&self.vps).for_each(|(px, vp)| {
            let Some(vp) = vp else { return };
            let (mut phi, mut m) = (DVec3::ZERO, 0u64);
            let wo = vp.frame.to_local(vp.wo);
            grid.within(points, vp.p, px.r, |i| {
                let hit = &hits[i];
                if vp.depth + hit.depth >= s.max_depth {
                    return;
                }
                let f = vp.bsdf.f(wo, vp.frame.to_local(hit.wi));
                phi += (hit.beta * f).as_dvec3();
                m += 1;
            });
            if m > 0 && phi.is_finite() {
                // [HJ09, Eq. 9–12]: keep α of the new photons, shrink the radius to match.
                let n_new = px.n + sppm.alpha * m as f64;
                let ratio = (n_new / (px.n + m as f64)).sqrt();
                px.tau = (px.tau + vp.beta.as_dvec3() * phi) * ratio * ratio;
                px.r *= ratio as f32;
                px.n = n_new;
            }
        });
        Ok((camera, photons))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// How many of the 2P strata of width 1/(2P) hold two of the first draws of two sets of P
    /// photons (each set one point per stratum of width 1/P).
    fn shared_strata(a: &[f32], b: &[f32]) -> usize {
        let n = a.len() * 2;
        let mut count = vec![0u32; n];
        for &u in a.iter().chain(b) {
            count[(u * n as f32) as usize] += 1;
        }
        count.iter().filter(|&&c| c == 2).count()
    }

    #[test]
    fn each_iteration_has_a_photon_stream_of_its_own() {
        // Issue 21, class 29. P = 256 photons per iteration: each iteration's first dimension
        // is a 256-net (one draw per stratum of width 1/256). Independent scrambles put the two
        // iterations' draws of a stratum in the same half of it with probability ½: of the 512
        // half-strata, Binomial(256, ½) hold two (mean 128, σ = 8); one stream over both
        // iterations (main's global photon index) makes their union a 512-net, with none.
        const P: u32 = 256;
        let first = |f: &dyn Fn(u32) -> Sampler| (0..P).map(|j| f(j).next_1d()).collect::<Vec<_>>();
        for seed in [0, 1, 7] {
            let it = |k: u32| first(&|j| photon_sampler(seed, k, u64::from(j)));
            let (a, b) = (it(0), it(1));
            for draws in [&a, &b] {
                let mut strata: Vec<u32> = draws.iter().map(|u| (u * P as f32) as u32).collect();
                strata.sort_unstable();
                assert_eq!(
                    strata,
                    (0..P).collect::<Vec<_>>(),
                    "seed {seed}: stratified"
                );
            }
            // The Laine–Karras hash is not a perfect Owen scramble, so the count is not quite
            // binomial (seed 1 gives 86, −5σ): the bound is half the independent mean, far
            // from the 0 of one stream.
            let shared = shared_strata(&a, &b);
            assert!(
                (64..=192).contains(&shared),
                "seed {seed}: {shared} shared (independent: 128 ± 8)"
            );
            // The negative control: one stream, indexed globally, shares none.
            let one = |k: u32| first(&|j| Sampler::new(seed ^ PHOTON_SEED, u32::MAX, 0, k * P + j));
            assert_eq!(shared_strata(&one(0), &one(1)), 0, "seed {seed}");
        }
    }
}
