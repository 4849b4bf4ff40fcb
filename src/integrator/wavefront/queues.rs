//! The wavefront's state: per lane (one camera path), structure-of-arrays columns, and the
//! queues of lane indices and shadow rays that the stages hand each other.

use glam::Vec3;

use super::super::radiance::{Estimator, NeeSample, PathState, Radiance};
use crate::accel::ShadowRay;
use crate::geometry::{Hit, Ray};
use crate::render::sampler::Sampler;
use crate::transport::{Arrival, Spans};

/// Which pixel sample a lane traces.
#[derive(Debug, Clone, Copy)]
pub(super) struct PixelSample {
    /// The pixel's (row, column) in its tile.
    pub(super) at: (usize, usize),
    /// The sample's index.
    pub(super) sample: u32,
}

/// The camera paths of a chunk, one lane each, column by column.
pub(super) struct Lanes<'a> {
    /// Each path's estimator: its tracer, with its rays and first lost ray.
    pub(super) est: Vec<Estimator<'a>>,
    /// Each path's state between vertices.
    pub(super) path: Vec<PathState>,
    /// Each path's sampler.
    pub(super) sampler: Vec<Sampler>,
    /// Each path's pixel sample.
    pub(super) pixel: Vec<PixelSample>,
    /// Each path's camera ray (for the depth AOV).
    pub(super) camera: Vec<Ray>,
}

impl<'a> Lanes<'a> {
    /// How many lanes.
    pub(super) fn len(&self) -> usize {
        self.path.len()
    }

    /// Each lane's pixel sample, camera ray and radiance, in lane order.
    pub(super) fn finish(self) -> impl Iterator<Item = (PixelSample, Ray, Radiance)> + 'a {
        let radiance = self
            .est
            .into_iter()
            .zip(self.path)
            .map(|(e, p)| e.finish(p));
        self.pixel
            .into_iter()
            .zip(self.camera)
            .zip(radiance)
            .map(|((p, c), r)| (p, c, r))
    }
}

/// A light sample waiting for its shadow ray.
pub(super) struct Shadow {
    /// The lane whose path sampled it.
    pub(super) lane: u32,
    /// The path's throughput at the vertex.
    pub(super) beta: Vec3,
    /// The sample.
    pub(super) nee: NeeSample,
    /// Its straight shadow ray and the spans of invisible media on it, or `None` when it is
    /// transported ([`Estimator::plain_shadow_ray`]).
    pub(super) plain: Option<(Ray, Spans)>,
}

impl Shadow {
    /// Its shadow ray when one occlusion query of the whole segment answers for it (no
    /// invisible medium on it either): a packet's.
    pub(super) fn packet_ray(&self) -> Option<Ray> {
        self.plain
            .filter(|(_, spans)| spans.as_slice().is_empty())
            .map(|(ray, _)| ray)
    }
}

/// The queues between the stages, reused from chunk to chunk.
#[derive(Default)]
pub(super) struct Queues {
    /// Lanes whose ray is to be traced, in lane order.
    pub(super) rays: Vec<u32>,
    /// Each queued ray's arrival, once traced (parallel to `rays`).
    pub(super) arrivals: Vec<Option<Arrival>>,
    /// Positions in `rays` of the rays that may meet a medium: the media queue.
    pub(super) media: Vec<usize>,
    /// The packet queue's rays, and their closest hits.
    pub(super) packet: Vec<Ray>,
    pub(super) hits: Vec<Option<Hit>>,
    /// Light samples waiting for their shadow rays, by lane then in sampling order.
    pub(super) shadows: Vec<Shadow>,
    /// The straight shadow rays of `shadows`, and whether each is blocked.
    pub(super) occlusion: Vec<ShadowRay>,
    pub(super) blocked: Vec<bool>,
}

impl Queues {
    /// Starts a chunk of `lanes` camera paths: every lane's camera ray queued.
    pub(super) fn start(&mut self, lanes: usize) {
        self.rays.clear();
        self.rays.extend(0..lanes as u32);
    }
}
