//! Where the media are: which medium holds a point, whether a segment may meet one, and which
//! surfaces may meet each medium's domain Ω.
//!
//! Built once per world. A transport asks it before every straight segment (is there anything
//! to carry the ray through?) and at every crossing (which chords inside Ω need a surface
//! query?).

use std::sync::Arc;

use glam::{DVec3, Vec3};
use metarender_media::medium::Medium;

use crate::geometry::ball_grid::BallGrid;
use crate::geometry::{Aabb, Ray, SceneGeometry, Shape};

/// Most media [`MediaIndex::segment_may_meet`] tests one by one.
const MEDIA_SCANNED: usize = 64;

/// The media of a scene, indexed.
pub struct MediaIndex {
    /// The media, shared with the back-end's custom primitives.
    media: Arc<[Medium]>,
    /// The media's bounding balls, for finding the medium a point is in.
    grid: BallGrid,
    /// Per medium, its bounding ball (centre, radius) in f32, the radius grown to cover the
    /// rounding of [`MediaIndex::segment_may_meet`]'s f32 arithmetic.
    balls: Vec<(Vec3, f32)>,
    /// Per medium, the boxes of the surfaces that may meet its domain.
    surfaces: Vec<Box<[Aabb]>>,
}

impl MediaIndex {
    /// The index of `media` among the surfaces of `geometry`.
    pub fn new(media: Arc<[Medium]>, geometry: &SceneGeometry) -> MediaIndex {
        let balls: Vec<_> = media.iter().map(Medium::bounding_ball).collect();
        let f32_balls = balls
            .iter()
            .map(|&(c, r)| (c.as_vec3(), (r * (1.0 + 1e-4)) as f32))
            .collect();
        let surfaces = surfaces_near(&media, geometry);
        MediaIndex {
            media,
            grid: BallGrid::new(balls),
            balls: f32_balls,
            surfaces,
        }
    }

    /// Whether there are no media.
    pub fn is_empty(&self) -> bool {
        self.media.is_empty()
    }

    /// The media, in scene order (a custom primitive's index is its medium's).
    pub fn media(&self) -> &Arc<[Medium]> {
        &self.media
    }

    /// The index of the medium whose domain Ω contains `p`, if any (media do not overlap).
    pub fn containing(&self, p: DVec3) -> Option<usize> {
        self.grid
            .candidates(p)
            .iter()
            .map(|&i| i as usize)
            .find(|&i| self.media[i].contains(p))
    }

    /// Whether the segment of `ray` may pass through a medium's bounding ball (true when there
    /// are too many media to ask each: more than [`MEDIA_SCANNED`]).
    pub fn segment_may_meet(&self, ray: &Ray) -> bool {
        if self.media.len() > MEDIA_SCANNED {
            return true;
        }
        let (o, d) = (ray.origin, ray.dir);
        let scale = o.abs().max_element();
        self.balls.iter().any(|&(c, r)| {
            // The closest point of the segment to the centre, within the ball grown by what
            // f32 rounding of these coordinates can shift it.
            let t = ((c - o).dot(d) / d.length_squared()).clamp(ray.t_min, ray.t_max);
            let slack = 1e-5 * (r + scale + c.abs().max_element() + t.abs());
            (o + d * t).distance_squared(c) <= (r + slack) * (r + slack)
        })
    }

    /// The boxes of the surfaces that may meet medium `i`'s domain (empty: none does, and rays
    /// cross it without chord queries).
    pub fn surfaces_near(&self, i: usize) -> &[Aabb] {
        &self.surfaces[i]
    }
}

/// The world boxes of the surfaces of `geometry` that may meet each medium's domain Ω (one
/// list per medium), by the radial extent of each part against the medium's
/// ([`Medium::may_meet`]): a sphere by its ball, a quad by its box, a mesh by its box and, when
/// that is near, by each triangle's bounding ball.
fn surfaces_near(media: &[Medium], geometry: &SceneGeometry) -> Vec<Box<[Aabb]>> {
    let boxes: Vec<Aabb> = geometry
        .surfaces
        .iter()
        .map(|s| s.shape.bounds(&geometry.meshes))
        .collect();
    media
        .iter()
        .map(|m| {
            let meets = |(near, far): (f64, f64)| {
                // (rounding: f32 geometry, f64 medium)
                let pad = 1e-5 * (1.0 + far);
                m.may_meet((near - pad).max(0.0), far + pad)
            };
            let c = m.center;
            let ball = |o: DVec3, r: f64| ((o.distance(c) - r).max(0.0), o.distance(c) + r);
            geometry
                .surfaces
                .iter()
                .zip(&boxes)
                .filter(|(s, b)| match &s.shape {
                    Shape::Sphere { center, radius } => {
                        meets(ball(center.as_dvec3(), f64::from(*radius)))
                    }
                    Shape::Quad { .. } => meets(box_extent(b, c)),
                    Shape::Mesh {
                        mesh,
                        world_from_object,
                        ..
                    } => {
                        meets(box_extent(b, c)) && {
                            let t = &geometry.meshes[*mesh].triangles;
                            (0..t.triangle_count() as u32).any(|i| {
                                let v = t
                                    .triangle(i)
                                    .map(|p| world_from_object.transform_point3(p).as_dvec3());
                                let o = (v[0] + v[1] + v[2]) / 3.0;
                                let r = v.iter().map(|p| p.distance(o)).fold(0.0, f64::max);
                                meets(ball(o, r))
                            })
                        }
                    }
                })
                .map(|(_, b)| *b)
                .collect()
        })
        .collect()
}

/// The nearest and farthest distance of the box `b` from `c`.
fn box_extent(b: &Aabb, c: DVec3) -> (f64, f64) {
    let (lo, hi) = (b.min.as_dvec3(), b.max.as_dvec3());
    let far = (c - lo).abs().max((hi - c).abs());
    (c.clamp(lo, hi).distance(c), far.length())
}
