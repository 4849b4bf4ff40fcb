//! The wavefront's state: per lane (one camera path), structure-of-arrays columns, and the
//! queues of lane indices and shadow rays that the stages hand each other.

use glam::Vec3;

use super::super::radiance::{Estimator, LaneDraws, NeeSample, PathState, Radiance};
use crate::accel::ShadowRay;
use crate::geometry::{Hit, Ray};
use crate::render::light::LaneSamples;
use crate::render::sampler::Sampler;
use crate::transport::{Arrival, Reach, Spans};

/// Which pixel sample a lane traces.
#[derive(Debug, Clone, Copy)]
pub(super) struct PixelSample {
    /// The pixel's (row, column) in its tile.
    pub(super) at: (usize, usize),
    /// The sample's index.
    pub(super) sample: u32,
}

/// The camera paths of a chunk, one lane each, column by column; reused from chunk to chunk
/// and tile to tile ([`super::Workspace`]).
#[derive(Default)]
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

impl Lanes<'_> {
    /// How many lanes.
    pub(super) fn len(&self) -> usize {
        self.path.len()
    }

    /// No lanes (the buffers kept).
    pub(super) fn clear(&mut self) {
        self.est.clear();
        self.path.clear();
        self.sampler.clear();
        self.pixel.clear();
        self.camera.clear();
    }

    /// Lane `l`'s radiance, once its path has ended, taken out of the lane
    /// ([`Estimator::finish`]).
    pub(super) fn radiance(&mut self, l: usize) -> Radiance {
        self.est[l].finish(&mut self.path[l])
    }
}

/// A light sample waiting for its shadow ray, in the order its lane sampled it.
pub(super) struct Shadow {
    /// The lane whose path sampled it.
    pub(super) lane: u32,
    /// The path's throughput at the vertex.
    pub(super) beta: Vec3,
    /// How its shadow ray is traced.
    pub(super) ray: ShadowKind,
}

/// How a [`Shadow`]'s ray is traced.
pub(super) enum ShadowKind {
    /// In the packets of occlusion queries: its straight ray is the next one of
    /// [`Queues::occlusion`] (no invisible medium on it), and `estimate` is its light sample's
    /// contribution if that ray is clear ([`NeeSample::contribution`] of its `li`).
    Packet {
        /// The contribution when unblocked.
        estimate: Vec3,
    },
    /// By its lane's tracer ([`Estimator::arriving`]): the sample and its straight shadow ray
    /// with the spans of invisible media on it, or `None` when it is transported
    /// ([`Estimator::plain_shadow_ray`]), at this index of [`Queues::carried`].
    Carried(u32),
}

/// The queues between the stages, reused from chunk to chunk and tile to tile
/// ([`super::Workspace`]).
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
    /// The shading order: positions in `rays` binned by what their ray reached
    /// ([`Queues::bin_by_material`]), and each bin's count then start.
    pub(super) order: Vec<usize>,
    pub(super) bins: Vec<usize>,
    /// The samplers of the queued lanes that may scatter, and their bounce's random numbers
    /// ([`LaneDraws`]); `drawn_for[at]` is the index in `draws` of the numbers of `rays[at]`'s
    /// lane, past its end for a lane that does not scatter (parallel to `rays`).
    pub(super) streams: Vec<Sampler>,
    pub(super) draws: LaneDraws,
    pub(super) drawn_for: Vec<u32>,
    /// The surface points of those lanes (in `draws`' order), and when next-event estimation
    /// samples every light, what each light's samples from them took over the lanes
    /// ([`Light::sample_lanes`]), in the scene's order of lights (none otherwise).
    ///
    /// [`Light::sample_lanes`]: crate::render::light::Light::sample_lanes
    pub(super) points: Vec<Vec3>,
    pub(super) lit: Vec<LaneSamples>,
    /// Whether each queued lane's path goes on (parallel to `rays`).
    pub(super) going_on: Vec<bool>,
    /// Light samples waiting for their shadow rays, each lane's in sampling order.
    pub(super) shadows: Vec<Shadow>,
    /// The straight shadow rays of the [`ShadowKind::Packet`] shadows, in their order, and
    /// whether each is blocked.
    pub(super) occlusion: Vec<ShadowRay>,
    pub(super) blocked: Vec<bool>,
    /// The [`ShadowKind::Carried`] shadows' samples, with their
    /// [`Estimator::plain_shadow_ray`].
    pub(super) carried: Vec<(NeeSample, Option<(Ray, Spans)>)>,
}

impl Queues {
    /// Starts a chunk of `lanes` camera paths: every lane's camera ray queued.
    pub(super) fn start(&mut self, lanes: usize) {
        self.rays.clear();
        self.rays.extend(0..lanes as u32);
    }

    /// Sets `order` to the positions of `arrivals` binned by the material of the surface each
    /// reached (a counting sort over the scene's `materials`; first the rays that reached no
    /// surface), in queue order within a bin, so that the shade stage runs each material's
    /// code over consecutive lanes.
    pub(super) fn bin_by_material(&mut self, materials: usize) {
        let bin = |a: &Option<Arrival>| match a.map(|a| a.reach) {
            Some(Reach::Surface(si)) => si.material as usize + 1,
            _ => 0,
        };
        self.bins.clear();
        self.bins.resize(materials + 2, 0);
        for a in &self.arrivals {
            self.bins[bin(a) + 1] += 1;
        }
        for b in 1..self.bins.len() {
            self.bins[b] += self.bins[b - 1];
        }
        self.order.clear();
        self.order.resize(self.arrivals.len(), 0);
        for (at, a) in self.arrivals.iter().enumerate() {
            let next = &mut self.bins[bin(a)];
            self.order[*next] = at;
            *next += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use glam::{Vec2, Vec3};

    use super::Queues;
    use crate::geometry::Ray;
    use crate::geometry::shape::SurfaceInteraction;
    use crate::transport::{Arrival, Reach};

    #[test]
    fn binning_is_a_stable_sort_by_material_after_the_rays_that_met_no_surface() {
        // Materials of 12 arrivals (None: escaped): the order must list each position once,
        // the escaped first, then material 0, 1, 2, each bin in queue order.
        let materials = [
            Some(2),
            None,
            Some(0),
            Some(2),
            Some(1),
            None,
            Some(0),
            Some(2),
            Some(1),
            Some(0),
            None,
            Some(2),
        ];
        let arrival = |m: Option<u32>| Arrival {
            reach: m.map_or(Reach::Escaped, |material| {
                Reach::Surface(SurfaceInteraction {
                    p: Vec3::ZERO,
                    ng: Vec3::Z,
                    ns: Vec3::Z,
                    uv: Vec2::ZERO,
                    dpdu: Vec3::X,
                    dpdv: Vec3::Y,
                    material,
                    light: None,
                })
            }),
            ray: Ray::new(Vec3::ZERO, Vec3::Z),
            bent: false,
        };
        let mut q = Queues::default();
        // Twice, so that the reused buffers start from the first call's contents.
        for _ in 0..2 {
            q.arrivals = materials.iter().map(|&m| Some(arrival(m))).collect();
            q.bin_by_material(3);
            assert_eq!(q.order, [1, 5, 10, 2, 6, 9, 4, 8, 0, 3, 7, 11]);
        }
    }
}
