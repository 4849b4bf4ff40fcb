//! The wavefront's stages, each over a whole queue ([`super`]). They stay separate functions
//! (`inline(never)`) so that a profile tells their times apart (docs/benchmarks.md).

use std::ops::Range;

use glam::{Vec2, Vec3};

use super::super::IntegratorKind;
use super::super::accumulation::TileSums;
use super::super::camera_sample;
use super::super::radiance::{
    BounceSamples, Estimator, LaneDraws, LightChoice, NeeSample, PathState, VertexSamples,
};
use super::profile::Profile;
use super::queues::{Lanes, PixelSample, Queues, Shadow, ShadowKind};
use crate::accel::{Accel, Coherence, ShadowRay};
use crate::render::light::{LaneSamples, LightSample};
use crate::render::sampler::Sampler;
use crate::transport::{Reach, TransportError};
use crate::world::World;

/// The camera paths of samples `samples` of every pixel of `tile`: sample by sample, row by
/// row, so that a packet of 16 is one row of a tile at one sample (the scalar tracer's camera
/// packets), in `lanes` (emptied first).
#[inline(never)]
pub(super) fn generate<'a>(
    world: &'a World,
    tile: &TileSums,
    samples: Range<u32>,
    lanes: &mut Lanes<'a>,
) {
    let s = &world.scene.settings;
    let (origin, size) = (tile.origin, tile.size);
    lanes.clear();
    let patterns: Vec<_> = (0..size.y)
        .flat_map(|r| (0..size.x).map(move |c| (origin.x + c, origin.y + r)))
        .map(|(x, y)| Sampler::film_pattern(s.seed, x, y, s.spp))
        .collect();
    for i in samples {
        for row in 0..size.y {
            for col in 0..size.x {
                let pattern = &patterns[(row * size.x + col) as usize];
                let (x, y) = (origin.x + col, origin.y + row);
                let (ray, sampler) = camera_sample(world, pattern, x, y, i);
                let est = Estimator::new(world);
                lanes.path.push(PathState::camera(&est, ray));
                lanes.est.push(est);
                lanes.sampler.push(sampler);
                lanes.pixel.push(PixelSample {
                    at: (row as usize, col as usize),
                    sample: i,
                });
                lanes.camera.push(ray);
            }
        }
    }
}

/// Traces the ray queue: the rays that may meet a medium go to the media queue; the rest, in
/// queue order, to the back-end, each hit then ending its ray in its lane's tracer
/// ([`Tracer::trace_hit`]; in a world without media [`Tracer::straight_hit`], which cannot
/// fail, so that no `Result` of each arrival is copied through). All go in packets
/// ([`Accel::intersect_packet`]): camera rays (the round of depth 0: every lane of a round is
/// at one depth) flagged coherent, bounce rays, which diverge, incoherent (Embree's coherent
/// traversal of them cost more than single rays, its incoherent one less: docs/benchmarks.md,
/// "Bounce rays in incoherent packets"). Counts the queries in `p`.
///
/// # Errors
/// [`TransportError`] when a ray query fails.
///
/// [`Tracer::trace_hit`]: crate::transport::Tracer::trace_hit
/// [`Tracer::straight_hit`]: crate::transport::Tracer::straight_hit
#[inline(never)]
pub(super) fn intersect(
    world: &World,
    lanes: &mut Lanes<'_>,
    q: &mut Queues,
    p: &mut Profile,
) -> Result<(), TransportError> {
    let media = world.has_media();
    q.media.clear();
    q.packet.clear();
    for (at, &lane) in q.rays.iter().enumerate() {
        let lane = lane as usize;
        let ray = lanes.path[lane].ray;
        if media && lanes.est[lane].tr.may_meet_media(&ray) {
            q.media.push(at);
        } else {
            q.packet.push(ray);
        }
    }
    q.hits.resize(q.packet.len(), None);
    let coherent = q
        .rays
        .first()
        .is_some_and(|&l| lanes.path[l as usize].depth == 0);
    p.media += q.media.len() as u64;
    let coherence = if coherent {
        p.camera_packets(q.packet.len());
        Coherence::Coherent
    } else {
        p.bounce_packets(q.packet.len());
        Coherence::Incoherent
    };
    world
        .accel
        .intersect_packet(&q.packet, &mut q.hits, coherence)?;
    q.arrivals.clear();
    if !media {
        // Every ray went to the back-end, in queue order, and its hit ends it.
        for (&lane, (ray, &hit)) in q.rays.iter().zip(q.packet.iter().zip(&q.hits)) {
            q.arrivals
                .push(Some(lanes.est[lane as usize].tr.straight_hit(ray, hit)));
        }
        return Ok(());
    }
    q.arrivals.resize(q.rays.len(), None);
    let mut hits = q.hits.iter();
    let mut media = q.media.iter().peekable();
    for (at, &lane) in q.rays.iter().enumerate() {
        if media.next_if_eq(&&at).is_some() {
            continue;
        }
        let (lane, hit) = (lane as usize, hits.next().copied().flatten());
        let ray = lanes.path[lane].ray;
        q.arrivals[at] = Some(lanes.est[lane].tr.trace_hit(&ray, hit)?);
    }
    Ok(())
}

/// The media queue: each ray that may meet a medium carried through the media by its lane's
/// tracer, one lane at a time ([`Tracer::trace`]).
///
/// # Errors
/// [`TransportError`] when a ray query fails.
///
/// [`Tracer::trace`]: crate::transport::Tracer::trace
#[inline(never)]
pub(super) fn media(lanes: &mut Lanes<'_>, q: &mut Queues) -> Result<(), TransportError> {
    for &at in &q.media {
        let lane = q.rays[at] as usize;
        let ray = lanes.path[lane].ray;
        q.arrivals[at] = Some(lanes.est[lane].tr.trace(&ray, f32::INFINITY, None)?);
    }
    Ok(())
}

/// Shades every arrival ([`Estimator::scatter`] of `path`) material by material
/// ([`Queues::bin_by_material`]), queueing the light samples' shadow rays, and requeues the
/// lanes whose paths go on, in lane order. Each lane's shading reads and writes only its own
/// state (its sampler, tracer and path), so the order changes nothing in its path.
///
/// # Errors
/// [`TransportError`] when a ray query fails.
///
/// [`Estimator::scatter`]: super::super::radiance::Estimator::scatter
#[inline(never)]
pub(super) fn shade(
    world: &World,
    lanes: &mut Lanes<'_>,
    q: &mut Queues,
) -> Result<(), TransportError> {
    let depth = world.scene.settings.max_depth;
    q.shadows.clear();
    q.occlusion.clear();
    q.carried.clear();
    q.bin_by_material(world.scene.materials.len());
    q.going_on.clear();
    q.going_on.resize(q.rays.len(), false);
    draw_bounce_samples(depth, lanes, q);
    sample_lights(world, q);
    for &at in &q.order {
        let lane = q.rays[at];
        let l = lane as usize;
        let a = q.arrivals[at].expect("every queued ray was traced");
        let (shadows, occlusion, carried) = (&mut q.shadows, &mut q.occlusion, &mut q.carried);
        let mut later = |est: &mut Estimator<'_>, nee: NeeSample, beta| {
            let ray = match est.plain_shadow_ray(&nee) {
                // One occlusion query of the whole segment answers for it: a packet's.
                Some((ray, spans)) if spans.as_slice().is_empty() => {
                    let skip = world.light_surface(nee.k);
                    occlusion.push(ShadowRay { ray, skip });
                    ShadowKind::Packet {
                        estimate: nee.contribution(nee.li_if(true)),
                    }
                }
                plain => {
                    carried.push((nee, plain));
                    ShadowKind::Carried((carried.len() - 1) as u32)
                }
            };
            shadows.push(Shadow { lane, beta, ray });
            Ok(None)
        };
        let samples = &mut Drawn {
            draws: &q.draws,
            lit: &q.lit,
            i: q.drawn_for[at] as usize,
        };
        let (est, path) = (&mut lanes.est[l], &mut lanes.path[l]);
        q.going_on[at] = est.scatter(IntegratorKind::Path, depth, path, a, samples, &mut later)?;
    }
    let mut going_on = q.going_on.iter();
    q.rays.retain(|_| going_on.next().copied().unwrap_or(false));
    Ok(())
}

/// The bounce's random numbers of every queued lane whose path may scatter where its ray
/// arrived (at a surface, before `max_depth`), drawn over the lanes at once
/// ([`LaneDraws`](super::super::radiance::LaneDraws)) into `q.draws`, at `q.drawn_for` of each
/// queued ray (past the end for the others), and the surface points in `q.points`. Every
/// lane of a round is at one depth, so the lanes draw the same dimensions.
fn draw_bounce_samples(max_depth: u32, lanes: &Lanes<'_>, q: &mut Queues) {
    let Some(&first) = q.rays.first() else {
        return;
    };
    let depth = lanes.path[first as usize].depth;
    q.streams.clear();
    q.drawn_for.clear();
    q.points.clear();
    for (&lane, a) in q.rays.iter().zip(&q.arrivals) {
        let path = &lanes.path[lane as usize];
        debug_assert_eq!(path.depth, depth, "a round's lanes share their depth");
        if let Some(Reach::Surface(si)) = a.map(|a| a.reach)
            && depth < max_depth
        {
            q.drawn_for.push(q.streams.len() as u32);
            q.streams.push(lanes.sampler[lane as usize].clone());
            q.points.push(si.p);
        } else {
            // Past the draws: `scatter` asks no numbers of a lane that does not scatter.
            q.drawn_for.push(u32::MAX);
        }
    }
    q.draws.draw(&q.streams, depth);
}

/// The light samples of the lanes drawn for ([`draw_bounce_samples`]) when next-event
/// estimation samples every light ([`LightChoice::Every`]): what each light's samples from
/// every lane's point with the lane's light numbers take over the lanes
/// ([`Light::sample_lanes`]), into `q.lit`. Lanes whose vertex then samples no light (a
/// specular BSDF) cost a sample each; a choice of one light by power draws its light per
/// lane, so those lanes sample in `scatter` itself.
///
/// [`Light::sample_lanes`]: crate::render::light::Light::sample_lanes
fn sample_lights(world: &World, q: &mut Queues) {
    let lights = &world.scene.lights;
    if LightChoice::of(lights.len()) != LightChoice::Every {
        q.lit.clear();
        return;
    }
    q.lit.resize_with(lights.len(), LaneSamples::default);
    for (light, lit) in lights.iter().zip(&mut q.lit) {
        light.sample_lanes(&q.points, q.draws.light_points(), lit);
    }
}

/// A queued lane's bounce numbers and light samples, drawn and sampled over the lanes
/// ([`draw_bounce_samples`], [`sample_lights`]): the `i`-th of the draws.
struct Drawn<'q> {
    draws: &'q LaneDraws,
    lit: &'q [LaneSamples],
    i: usize,
}

impl VertexSamples for Drawn<'_> {
    fn bounce(&mut self) -> BounceSamples {
        self.draws.get(self.i)
    }

    /// The sample from what was taken over the lanes; sampled here when nothing was (one
    /// light chosen by power, whose `u` is the lane's own).
    fn light(&mut self, world: &World, k: usize, p: Vec3, u: Vec2) -> Option<LightSample> {
        let light = &world.scene.lights[k];
        match self.lit.get(k) {
            Some(lanes) => light.lane_sample(lanes, self.i, p, u),
            None => light.sample_li(p, u),
        }
    }
}

/// Traces the shadow queue: the straight shadow rays through no invisible medium in packets
/// of occlusion queries ([`Accel::occluded_packet`]); the rest by their lanes' tracers
/// ([`Estimator::arriving`]): a segment through an invisible cloak is cut around the cloak's
/// ball (a packet's query would find the cloak in the way), any other is transported; then adds each light sample's estimate to its path, in queue
/// order (so in each path's sampling order). Counts the queries in `p`.
///
/// # Errors
/// [`TransportError`] when a ray query fails.
///
/// [`Estimator::arriving`]: super::super::radiance::Estimator::arriving
#[inline(never)]
pub(super) fn shadow(
    world: &World,
    lanes: &mut Lanes<'_>,
    q: &mut Queues,
    p: &mut Profile,
) -> Result<(), TransportError> {
    q.blocked.resize(q.occlusion.len(), false);
    p.shadow_packets(q.occlusion.len());
    p.carried_shadows += q.carried.len() as u64;
    world.accel.occluded_packet(&q.occlusion, &mut q.blocked)?;
    let mut blocked = q.blocked.iter();
    for s in &q.shadows {
        let est = &mut lanes.est[s.lane as usize];
        let estimate = match s.ray {
            ShadowKind::Packet { estimate } => {
                // The lane's tracer counts the packet's shadow ray as its own.
                est.tr.rays += 1;
                let clear = !blocked.next().copied().unwrap_or(true);
                if clear { estimate } else { Vec3::ZERO }
            }
            ShadowKind::Carried(i) => {
                let (nee, plain) = &q.carried[i as usize];
                nee.contribution(est.arriving(nee, *plain)?)
            }
        };
        lanes.path[s.lane as usize].out.l += s.beta * estimate;
    }
    Ok(())
}
