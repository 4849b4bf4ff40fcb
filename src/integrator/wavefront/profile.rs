//! What the wavefront's stages cost and how full its packets are (docs/design.md §3.9): each
//! stage timed per call over a whole queue, never per ray, and the rays of each kind of query
//! counted per queue; summed over tiles and threads into the render's
//! [`RenderStats`](super::super::RenderStats), printed by `render --stats`.

use std::ops::AddAssign;
use std::time::{Duration, Instant};

/// A stage of the wavefront ([`super::stages`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// The camera rays.
    Generate,
    /// The ray queue's queries and hits.
    Intersect,
    /// The media queue.
    Media,
    /// Every arrival shaded.
    Shade,
    /// The shadow queue.
    Shadow,
}

impl Stage {
    /// Every stage, in the order a round runs them.
    pub const ALL: [Stage; 5] = [
        Stage::Generate,
        Stage::Intersect,
        Stage::Media,
        Stage::Shade,
        Stage::Shadow,
    ];

    /// Its name, as `--stats` prints it.
    pub fn name(self) -> &'static str {
        match self {
            Stage::Generate => "generate",
            Stage::Intersect => "intersect",
            Stage::Media => "media",
            Stage::Shade => "shade",
            Stage::Shadow => "shadow",
        }
    }
}

/// The packets of one kind of query: how many, and the rays in them.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Packets {
    /// Packets issued.
    pub packets: u64,
    /// Rays in them: lanes occupied.
    pub lanes: u64,
}

impl Packets {
    /// Counts one packet query of `rays` rays, which the back-end issues as packets of `width`
    /// ([`Accel::packet_width`](crate::accel::Accel::packet_width)): all full but the last.
    fn add(&mut self, rays: usize, width: usize) {
        self.packets += rays.div_ceil(width.max(1)) as u64;
        self.lanes += rays as u64;
    }

    /// Mean lanes occupied per packet (0 without packets).
    pub fn occupancy(&self) -> f64 {
        self.lanes as f64 / self.packets.max(1) as f64
    }
}

impl AddAssign for Packets {
    fn add_assign(&mut self, o: Packets) {
        self.packets += o.packets;
        self.lanes += o.lanes;
    }
}

/// The wavefront's counters, per tile or summed over a render.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Profile {
    /// Time in each stage ([`Stage::ALL`] order), summed over the threads.
    pub time: [Duration; 5],
    /// The back-end's packet width ([`Accel::packet_width`](crate::accel::Accel::packet_width)).
    pub width: usize,
    /// Camera rays in packets of closest-hit queries.
    pub camera: Packets,
    /// Straight shadow rays in packets of occlusion queries.
    pub shadow: Packets,
    /// Bounce rays in packets of closest-hit queries, flagged incoherent.
    pub bounce: Packets,
    /// Rays of the ray queue that went to the media queue (camera and bounce rays), whose
    /// queries their lanes' tracers make and count.
    pub media: u64,
    /// Shadow rays traced by their lanes' tracers (through media or around an invisible
    /// cloak), not in packets.
    pub carried_shadows: u64,
}

impl Profile {
    /// Counters at zero for a back-end of packet `width`.
    pub(super) fn new(width: usize) -> Profile {
        Profile {
            width,
            ..Profile::default()
        }
    }

    /// Adds the time since `start` to `stage`'s.
    pub(super) fn spent(&mut self, stage: Stage, start: Instant) {
        self.time[stage as usize] += start.elapsed();
    }

    /// The time in `stage`.
    pub fn stage(&self, stage: Stage) -> Duration {
        self.time[stage as usize]
    }

    /// Counts a packet query of `rays` camera rays.
    pub(super) fn camera_packets(&mut self, rays: usize) {
        self.camera.add(rays, self.width);
    }

    /// Counts a packet query of `rays` bounce rays.
    pub(super) fn bounce_packets(&mut self, rays: usize) {
        self.bounce.add(rays, self.width);
    }

    /// Counts a packet query of `rays` shadow rays.
    pub(super) fn shadow_packets(&mut self, rays: usize) {
        self.shadow.add(rays, self.width);
    }
}

impl AddAssign<&Profile> for Profile {
    fn add_assign(&mut self, o: &Profile) {
        for (t, o) in self.time.iter_mut().zip(o.time) {
            *t += o;
        }
        self.width = self.width.max(o.width);
        self.camera += o.camera;
        self.shadow += o.shadow;
        self.bounce += o.bounce;
        self.media += o.media;
        self.carried_shadows += o.carried_shadows;
    }
}
