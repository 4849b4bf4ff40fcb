//! Tracing one ray through media in empty space ([`trace`], for the oracles), and the JSON of
//! a traced ray ([`TraceResult`]), which `metarender trace` prints for the renderer's own
//! transport.
//!
//! \[Etter\] "Developing an Algorithm for Visualizing Metamaterials" (../shared/paper).
//!
//! [`trace`] follows a straight ray to the nearest medium, lets [`Medium::transport`]
//! carry it through, and repeats until it escapes, hits, or a budget runs out. The
//! serialized [`TraceResult`] is exactly docs/design.md §5's JSON:
//! `{"events": [{"kind", "object", "position", "direction"}], "final": {"position",
//! "direction", "status"}, "path": [[x, y, z], …]}` with unit directions in world space.
//! The `escape` event has `"object": null`. `status` is `escaped`, `hit`, `max_steps`, or
//! `trapped` (the one addition to §5): the ray started in a cloak's sealed cavity
//! ([`Status::Trapped`]); its events are then empty and `final` is where it met the inner sphere.
//!
//! ```
//! use metarender_media::{spec::MediumSpec, trace::{trace, FinalStatus}};
//! let spec: MediumSpec = serde_json::from_str(
//!     r#"{"type": "medium", "medium": "pendry-cloak", "name": "cloak",
//!         "inner_radius": 0.5, "outer_radius": 1.0}"#).unwrap();
//! let media = vec![spec.build().unwrap()];
//! let r = trace(&media, glam::DVec3::new(-3.0, 0.3, 0.0), glam::DVec3::X).unwrap();
//! assert_eq!(r.final_state.status, FinalStatus::Escaped);
//! println!("{}", serde_json::to_string(&r).unwrap());
//! ```

use crate::error::MediaError;
use crate::medium::{Chord, EventKind, Medium, Status};
use glam::DVec3;
use serde::{Deserialize, Serialize};

/// One event of the §5 JSON.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TraceEvent {
    /// `enter`, `exit`, `refract`, `reflect`, `hit` or `escape`.
    pub kind: EventKind,
    /// The medium's name (`null` for `escape`).
    pub object: Option<String>,
    /// World position.
    pub position: [f64; 3],
    /// World unit direction after the event.
    pub direction: [f64; 3],
}

/// The final status of the §5 JSON.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FinalStatus {
    /// Left all media.
    Escaped,
    /// Hit geometry.
    Hit,
    /// A step or event budget ran out.
    MaxSteps,
    /// The ray is sealed in a cloak's cavity ([`Status::Trapped`]).
    Trapped,
}

/// The `final` object of the §5 JSON.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FinalState {
    /// Last position (exit point of the last medium, or the origin).
    pub position: [f64; 3],
    /// Unit direction there.
    pub direction: [f64; 3],
    /// How the trace ended.
    pub status: FinalStatus,
}

/// The whole §5 JSON object.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TraceResult {
    /// Events in order.
    pub events: Vec<TraceEvent>,
    /// The end of the ray.
    #[serde(rename = "final")]
    pub final_state: FinalState,
    /// Points along the ray (origin, entries, steps inside media, exits).
    pub path: Vec<[f64; 3]>,
}

/// An error of [`trace`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TraceError {
    /// The ray starts inside a medium.
    #[error("trace: origin is inside medium \"{object}\"")]
    OriginInside {
        /// Its name.
        object: String,
    },
    /// The direction has zero length or is not finite.
    #[error("trace: direction must be a nonzero finite vector")]
    BadDirection,
    /// A medium failed.
    #[error("medium \"{object}\": {cause}")]
    Medium {
        /// Its name.
        object: String,
        /// The cause.
        cause: MediaError,
    },
}

/// Most media crossings per trace before reporting `max_steps`.
pub const MAX_CROSSINGS: usize = 1000;

/// Traces the ray `origin + t direction` through `media` in empty space: the media crate's
/// own tracer, which the oracles run on the media alone. `metarender trace` runs the
/// renderer's transport instead, among the scene's surfaces.
///
/// # Errors
/// The origin is inside a medium, the direction is degenerate, or a medium reports
/// an error (non-positive-definite metric, singular Jacobian …, naming the point).
pub fn trace(media: &[Medium], origin: DVec3, direction: DVec3) -> Result<TraceResult, TraceError> {
    let mut dir = direction
        .try_normalize()
        .filter(|d| d.is_finite())
        .ok_or(TraceError::BadDirection)?;
    if let Some(m) = media.iter().find(|m| m.contains(origin)) {
        return Err(TraceError::OriginInside {
            object: m.name.clone(),
        });
    }
    // record the path and events inside each medium (a cheap copy: the fields are shared)
    let media: Vec<Medium> = media.iter().map(Medium::recording).collect();
    let arr = |v: DVec3| v.to_array();
    let mut pos = origin;
    let mut events = Vec::new();
    let mut path = vec![arr(origin)];
    let mut status = FinalStatus::MaxSteps;
    for _ in 0..MAX_CROSSINGS {
        // nearest entry along the straight ray
        let scale = 1.0 + pos.abs().max_element();
        let next = media
            .iter()
            .filter_map(|m| {
                m.intersect(pos, dir, 1e-9 * scale, f64::INFINITY)
                    .map(|t| (t, m))
            })
            .min_by(|a, b| a.0.total_cmp(&b.0));
        let Some((t, m)) = next else {
            events.push(TraceEvent {
                kind: EventKind::Escape,
                object: None,
                position: arr(pos),
                direction: arr(dir),
            });
            status = FinalStatus::Escaped;
            break;
        };
        let entry = pos + dir * t;
        let mut chord = |_: &Chord| None;
        let tr = m
            .transport(entry, dir, &mut chord)
            .map_err(|cause| TraceError::Medium {
                object: m.name.clone(),
                cause,
            })?;
        events.extend(tr.events.iter().map(|e| TraceEvent {
            kind: e.kind,
            object: Some(m.name.clone()),
            position: arr(e.position),
            direction: arr(e.direction),
        }));
        path.extend(tr.path.iter().map(|p| arr(*p)));
        pos = tr.position;
        dir = tr.direction;
        match tr.status {
            Status::Exited => {}
            Status::Hit => {
                status = FinalStatus::Hit;
                break;
            }
            Status::MaxSteps => {
                status = FinalStatus::MaxSteps;
                break;
            }
            Status::Trapped => {
                status = FinalStatus::Trapped;
                break;
            }
        }
    }
    if path.last() != Some(&arr(pos)) {
        path.push(arr(pos));
    }
    Ok(TraceResult {
        events,
        final_state: FinalState {
            position: arr(pos),
            direction: arr(dir),
            status,
        },
        path,
    })
}
