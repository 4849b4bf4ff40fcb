//! What a [`super::Tracer`] tells about a ray's journey: nothing while rendering ([`Silent`]),
//! everything for `metarender trace` ([`EventLog`], the JSON of docs/design.md §5).
//!
//! The recorder only listens: the tracer takes the same steps with either, so what `trace`
//! prints is what the renderer did (docs/design.md §7).

use glam::DVec3;
use metarender_media::medium::{EventKind, Medium, Status, Transport};
use metarender_media::trace::{FinalState, FinalStatus, TraceEvent, TraceResult};

use super::Stop;
use crate::geometry::Surface;

/// Hears the events of one ray's journey.
pub trait Recorder {
    /// A medium carried the ray: its transport (with its events and path when the medium
    /// records them, [`Medium::recording`]) and where it stopped inside, if it did.
    fn crossing(&mut self, medium: &Medium, transport: &Transport, stop: Option<&Stop>);

    /// A straight segment ended on surface `surface` at `p`.
    fn surface(&mut self, surface: u32, p: DVec3);

    /// A straight segment left the scene.
    fn escape(&mut self);

    /// The ray crossed [`super::MAX_CROSSINGS`] media.
    fn exhausted(&mut self);
}

/// Hears nothing: the renderer's recorder.
#[derive(Debug, Clone, Copy, Default)]
pub struct Silent;

impl Recorder for Silent {
    #[inline]
    fn crossing(&mut self, _: &Medium, _: &Transport, _: Option<&Stop>) {}

    #[inline]
    fn surface(&mut self, _: u32, _: DVec3) {}

    #[inline]
    fn escape(&mut self) {}

    #[inline]
    fn exhausted(&mut self) {}
}

/// Writes down the journey as `metarender trace` prints it: the events, the path and where
/// the ray ended ([`EventLog::result`]).
#[derive(Debug, Clone)]
pub struct EventLog<'a> {
    /// The scene's surfaces, for naming the one a ray hits.
    surfaces: &'a [Surface],
    events: Vec<TraceEvent>,
    path: Vec<[f64; 3]>,
    /// Where the ray is and where it goes, after the last event.
    position: DVec3,
    direction: DVec3,
    status: FinalStatus,
}

impl<'a> EventLog<'a> {
    /// A log of a ray that leaves `origin` going `direction` (unit length) among `surfaces`.
    pub fn new(surfaces: &'a [Surface], origin: DVec3, direction: DVec3) -> EventLog<'a> {
        EventLog {
            surfaces,
            events: Vec::new(),
            path: vec![origin.to_array()],
            position: origin,
            direction,
            status: FinalStatus::MaxSteps,
        }
    }

    /// The journey as the JSON of docs/design.md §5.
    pub fn result(mut self) -> TraceResult {
        let end = self.position.to_array();
        if self.path.last() != Some(&end) {
            self.path.push(end);
        }
        TraceResult {
            events: self.events,
            final_state: FinalState {
                position: end,
                direction: self.direction.to_array(),
                status: self.status,
            },
            path: self.path,
        }
    }

    fn push(&mut self, kind: EventKind, object: Option<String>) {
        self.events.push(TraceEvent {
            kind,
            object,
            position: self.position.to_array(),
            direction: self.direction.to_array(),
        });
    }
}

impl Recorder for EventLog<'_> {
    fn crossing(&mut self, medium: &Medium, transport: &Transport, stop: Option<&Stop>) {
        // A hit inside the medium names the surface's object; every other event the medium's.
        let surface = match stop {
            Some(Stop::Surface(_, _, i)) => Some(self.surfaces[*i as usize].name.clone()),
            _ => None,
        };
        self.events.extend(transport.events.iter().map(|e| {
            TraceEvent {
                kind: e.kind,
                object: match e.kind {
                    EventKind::Hit => surface.clone(),
                    _ => None,
                }
                .or_else(|| Some(medium.name.clone())),
                position: e.position.to_array(),
                direction: e.direction.to_array(),
            }
        }));
        self.path
            .extend(transport.path.iter().map(|p| p.to_array()));
        self.position = transport.position;
        self.direction = transport.direction;
        self.status = match transport.status {
            Status::Exited => self.status,
            Status::Hit => FinalStatus::Hit,
            Status::MaxSteps => FinalStatus::MaxSteps,
            Status::Trapped => FinalStatus::Trapped,
        };
    }

    fn surface(&mut self, surface: u32, p: DVec3) {
        self.position = p;
        let name = self.surfaces[surface as usize].name.clone();
        self.push(EventKind::Hit, Some(name));
        self.status = FinalStatus::Hit;
    }

    fn escape(&mut self) {
        self.push(EventKind::Escape, None);
        self.status = FinalStatus::Escaped;
    }

    fn exhausted(&mut self) {
        self.status = FinalStatus::MaxSteps;
    }
}
