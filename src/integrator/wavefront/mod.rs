//! The wavefront form of the `path` integrator (docs/design.md §3.9): a tile's camera paths
//! advance together, one vertex at a time, as queues of structure-of-arrays state
//! ([`queues`]) that each stage ([`stages`]) processes whole: generate the camera rays,
//! intersect the ray queue (camera rays in packets of 16), carry the rays that may meet a medium through the
//! scalar [`Tracer`](crate::transport::Tracer) one lane at a time (the media queue), shade
//! every arrival, and trace the shadow rays in packets of occlusion queries.
//!
//! The estimator is the scalar tracer's: shading is [`Estimator::scatter`], the one vertex of
//! every path integrator, with its light samples queued instead of traced there and then, and
//! each lane keeps its own sampler and tracer. A lane draws the same random numbers in the
//! same order, its tracer sees the same queries in the same order, and its radiance adds up
//! the same terms in the same order as [`radiance::li`]'s; each pixel sums its samples in
//! sample order. So the image is the scalar `path` image up to what a packet query answers
//! differently from a single-ray one, whatever the number of threads and passes.
//!
//! Each stage call is timed, and the queries of each kind counted, in a [`Profile`] that the
//! render's statistics sum over tiles and threads (`render --stats`).
//!
//! [`Estimator::scatter`]: super::radiance::Estimator::scatter
//! [`radiance::li`]: super::radiance::li

mod profile;
mod queues;
mod stages;

use std::ops::Range;
use std::time::Instant;

use super::accumulation::TileSums;
use super::{TileCounts, add_sample};
use crate::accel::Accel;
use crate::transport::TransportError;
use crate::world::World;
pub use profile::{Packets, Profile, Stage};
use queues::{Lanes, Queues};

/// Most camera paths a tile keeps in flight: its pixels times as many of the pass's samples as
/// fit (at least one). Enough for full packets at every depth of a few bounces, small enough
/// for the lanes' state to stay in the core's caches.
const MAX_LANES: usize = 1024;

/// The lanes and queues of a thread's tiles: their buffers, kept from tile to tile so that a
/// tile allocates nothing once they have grown.
#[derive(Default)]
pub(super) struct Workspace<'a> {
    lanes: Lanes<'a>,
    queues: Queues,
}

/// [`super::render_tile`] as a wavefront: adds samples `samples` of every pixel of `tile` to
/// its sums, a chunk of samples at a time, in the buffers of `ws`; returns the rays traced,
/// the samples dropped and the stages' [`Profile`].
///
/// # Errors
/// [`TransportError`] when a ray query fails.
pub(super) fn render_tile<'a>(
    world: &'a World,
    ws: &mut Workspace<'a>,
    tile: &mut TileSums,
    samples: Range<u32>,
) -> Result<TileCounts, TransportError> {
    let pixels = (tile.size.x * tile.size.y) as usize;
    let chunk = (MAX_LANES / pixels.max(1)).max(1) as u32;
    let mut counts = TileCounts::default();
    let p = &mut Profile::new(world.accel.packet_width());
    let Workspace { lanes, queues } = ws;
    let mut start = samples.start;
    while start < samples.end {
        let end = samples.end.min(start + chunk);
        let t = Instant::now();
        stages::generate(world, tile, start..end, lanes);
        p.spent(Stage::Generate, t);
        queues.start(lanes.len());
        while !queues.rays.is_empty() {
            let t = Instant::now();
            stages::intersect(world, lanes, queues, p)?;
            p.spent(Stage::Intersect, t);
            if !queues.media.is_empty() {
                let t = Instant::now();
                stages::media(lanes, queues)?;
                p.spent(Stage::Media, t);
            }
            let t = Instant::now();
            stages::shade(world, lanes, queues)?;
            p.spent(Stage::Shade, t);
            let t = Instant::now();
            stages::shadow(world, lanes, queues, p)?;
            p.spent(Stage::Shadow, t);
        }
        for l in 0..lanes.len() {
            let (pixel, r) = (lanes.pixel[l], lanes.radiance(l));
            add_sample(
                world,
                tile,
                pixel.at,
                pixel.sample,
                &lanes.camera[l],
                r,
                &mut counts,
            );
        }
        start = end;
    }
    counts.profile = p.clone();
    Ok(counts)
}
