//! Where the media are: which medium holds a point, whether a segment may meet one, which
//! surfaces may meet each medium's domain Ω, and which media no ray from outside can see.
//!
//! Built once per world. A transport asks it before every straight segment (is there anything
//! to carry the ray through?) and at every crossing (which chords inside Ω need a surface
//! query?). A shadow ray asks it where its straight segment passes through invisible media
//! ([`MediaIndex::invisible_spans`]), to test the rest with occlusion queries
//! (docs/design.md §3.6).

use std::sync::Arc;

use glam::{DVec3, Vec3};
use metarender_media::medium::Medium;

use crate::geometry::ball_grid::BallGrid;
use crate::geometry::{Aabb, Ray, SceneGeometry, Shape};

/// Most media [`MediaIndex::segment_may_meet`] tests one by one.
const MEDIA_SCANNED: usize = 64;

/// Most invisible media one straight segment is cut around ([`Spans`]).
const MOST_SPANS: usize = 4;

/// The parameter intervals, sorted and disjoint, where a straight segment passes through the
/// bounding balls of invisible media (each widened by a rounding margin): the parts of the
/// segment that a ray from outside never sees ([`MediaIndex::invisible_spans`]).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Spans {
    spans: [(f32, f32); MOST_SPANS],
    len: usize,
}

impl Spans {
    /// The intervals `(t0, t1)`, in order along the segment.
    pub fn as_slice(&self) -> &[(f32, f32)] {
        &self.spans[..self.len]
    }

    /// Adds `(t0, t1)`, merging it with the intervals it overlaps; false when there is no room.
    fn insert(&mut self, (mut t0, mut t1): (f32, f32)) -> bool {
        let mut kept = Spans::default();
        for &(a, b) in self.as_slice() {
            if b < t0 || a > t1 {
                kept.spans[kept.len] = (a, b);
                kept.len += 1;
            } else {
                (t0, t1) = (t0.min(a), t1.max(b));
            }
        }
        if kept.len == MOST_SPANS {
            return false;
        }
        let at = kept.as_slice().partition_point(|&(a, _)| a < t0);
        kept.spans.copy_within(at..kept.len, at + 1);
        kept.spans[at] = (t0, t1);
        kept.len += 1;
        *self = kept;
        true
    }
}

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
    /// Per medium, whether rays from outside cannot see it: it is crossed on the ray's own line
    /// ([`Medium::see_through_radius`]) and no surface meets Ω (a cloak's shell) or comes
    /// within [`clearance`] of it (surfaces in a cloak's cavity do not count: no ray from
    /// outside reaches them).
    invisible: Vec<bool>,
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
        let invisible = media
            .iter()
            .zip(&surfaces)
            .map(|(m, near)| m.see_through_radius().is_some() && near.is_empty())
            .collect();
        MediaIndex {
            media,
            grid: BallGrid::new(balls),
            balls: f32_balls,
            surfaces,
            invisible,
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
        let scale = ray.origin.abs().max_element();
        self.balls.iter().any(|&b| ball_meets(b, ray, scale))
    }

    /// The boxes of the surfaces that may meet medium `i`'s domain (empty: none does, and rays
    /// cross it without chord queries).
    pub fn surfaces_near(&self, i: usize) -> &[Aabb] {
        &self.surfaces[i]
    }

    /// Whether rays from outside cannot see medium `i`: it is crossed on the ray's own line,
    /// and no surface meets Ω or comes within [`clearance`] of it, whatever its cavity holds.
    pub fn invisible(&self, i: usize) -> bool {
        self.invisible[i]
    }

    /// Where the straight segment of `ray` passes through invisible media ([`Spans`]), when
    /// the rest of it meets no medium: its surfaces are then what the transported ray meets
    /// (docs/design.md §3.6). `None` when the segment may meet a medium that is not invisible,
    /// starts or ends inside an invisible one's ball (a point in a cloak's cavity, which no ray
    /// from outside reaches), passes through more than [`MOST_SPANS`] of them, or starts so far
    /// away that the margin would exceed the medium's [`clearance`].
    ///
    /// Each span is the segment's chord of the bounding ball widened by a margin of
    /// 1e-5 · (1 + |o|∞ + |c|∞ + r), far above the f32 rounding of the segment's parameters:
    /// the back-end's custom primitive is never met on the rest (it computes the same f64 line
    /// from the same f32 ray), and no surface lies within that margin of the ball.
    pub fn invisible_spans(&self, ray: &Ray) -> Option<Spans> {
        if self.media.len() > MEDIA_SCANNED {
            return None;
        }
        let mut spans = Spans::default();
        let (o, d) = (ray.origin.as_dvec3(), ray.dir.as_dvec3());
        let scale = ray.origin.abs().max_element();
        for (i, m) in self.media.iter().enumerate() {
            if !ball_meets(self.balls[i], ray, scale) {
                continue;
            }
            if !self.invisible[i] {
                return None;
            }
            let (c, r) = m.bounding_ball();
            let margin = 1e-5 * (1.0 + f64::from(scale) + c.abs().max_element() + r);
            if margin > clearance(m) {
                return None;
            }
            // The chord of the ball of radius r + margin on the line o + t d.
            let (oc, dd) = (o - c, d.length_squared());
            let b = oc.dot(d) / dd;
            let disc = b * b - (oc.length_squared() - (r + margin).powi(2)) / dd;
            if disc.is_nan() {
                return None; // a degenerate segment: left to the transport
            }
            if disc < 0.0 {
                continue; // the line passes the ball by more than the margin
            }
            let (t0, t1) = (-b - disc.sqrt(), -b + disc.sqrt());
            let (lo, hi) = (f64::from(ray.t_min), f64::from(ray.t_max));
            if t1 <= lo || t0 >= hi {
                continue; // the ball is wholly behind or beyond the segment
            }
            if t0 <= lo || t1 >= hi || !spans.insert((t0 as f32, t1 as f32)) {
                return None;
            }
        }
        Some(spans)
    }
}

/// Whether the segment of `ray` (whose origin's largest coordinate is `scale`) passes within
/// `ball` grown by what f32 rounding of these coordinates can shift it.
fn ball_meets((c, r): (Vec3, f32), ray: &Ray, scale: f32) -> bool {
    let (o, d) = (ray.origin, ray.dir);
    // The closest point of the segment to the centre.
    let t = ((c - o).dot(d) / d.length_squared()).clamp(ray.t_min, ray.t_max);
    let slack = 1e-5 * (r + scale + c.abs().max_element() + t.abs());
    (o + d * t).distance_squared(c) <= (r + slack) * (r + slack)
}

/// How near Ω (world units) a surface counts as meeting it: 1e-4 · (1 + |c|∞ + r), ten
/// times the margin of [`MediaIndex::invisible_spans`] for segments from within about ten
/// times the medium's distance from the origin, and above the f32 rounding of the surfaces.
fn clearance(m: &Medium) -> f64 {
    let (c, r) = m.bounding_ball();
    1e-4 * (1.0 + c.abs().max_element() + r)
}

/// The world boxes of the surfaces of `geometry` that may meet each medium's domain Ω (one
/// list per medium), by the radial extent of each part against the medium's
/// ([`Medium::may_meet`], padded by the medium's [`clearance`]): a sphere by its ball, a quad
/// by its two triangles, a mesh by its box and, when that is near, by each triangle. A
/// triangle's extent is exact (its nearest point, its farthest vertex), so that a triangle in
/// a cloak's cavity does not count however large its bounding ball, nor a large triangle that
/// passes the medium by (a floor under it).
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
                let pad = clearance(m).max(1e-5 * (1.0 + far));
                m.may_meet((near - pad).max(0.0), far + pad)
            };
            let c = m.center;
            let ball = |o: DVec3, r: f64| ((o.distance(c) - r).max(0.0), o.distance(c) + r);
            let triangle = |v: [Vec3; 3]| meets(triangle_extent(v.map(Vec3::as_dvec3), c));
            geometry
                .surfaces
                .iter()
                .zip(&boxes)
                .filter(|(s, b)| match &s.shape {
                    Shape::Sphere { center, radius } => {
                        meets(ball(center.as_dvec3(), f64::from(*radius)))
                    }
                    Shape::Quad {
                        corner,
                        edge1,
                        edge2,
                    } => {
                        let (p, q, r) = (*corner, *corner + *edge1, *corner + *edge2);
                        triangle([p, q, q + *edge2]) || triangle([p, q + *edge2, r])
                    }
                    Shape::Mesh {
                        mesh,
                        world_from_object,
                        ..
                    } => {
                        meets(box_extent(b, c)) && {
                            let t = &geometry.meshes[*mesh].triangles;
                            (0..t.triangle_count() as u32).any(|i| {
                                triangle(
                                    t.triangle(i).map(|p| world_from_object.transform_point3(p)),
                                )
                            })
                        }
                    }
                })
                .map(|(_, b)| *b)
                .collect()
        })
        .collect()
}

/// The nearest and farthest distance of the triangle `v` from `c`: the distance of its closest
/// point (Ericson, Real-Time Collision Detection, §5.1.5), and of its farthest vertex.
fn triangle_extent([a, b, t]: [DVec3; 3], c: DVec3) -> (f64, f64) {
    let far = a.distance(c).max(b.distance(c)).max(t.distance(c));
    let (ab, ac, ap) = (b - a, t - a, c - a);
    let (d1, d2) = (ab.dot(ap), ac.dot(ap));
    let closest = if d1 <= 0.0 && d2 <= 0.0 {
        a
    } else {
        let bp = c - b;
        let (d3, d4) = (ab.dot(bp), ac.dot(bp));
        let cp = c - t;
        let (d5, d6) = (ab.dot(cp), ac.dot(cp));
        let (va, vb, vc) = (d3 * d6 - d5 * d4, d5 * d2 - d1 * d6, d1 * d4 - d3 * d2);
        if d3 >= 0.0 && d4 <= d3 {
            b
        } else if d6 >= 0.0 && d5 <= d6 {
            t
        } else if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
            a + ab * (d1 / (d1 - d3))
        } else if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
            a + ac * (d2 / (d2 - d6))
        } else if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
            b + (t - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)))
        } else {
            let denom = va + vb + vc;
            if denom > 0.0 {
                a + ab * (vb / denom) + ac * (vc / denom)
            } else {
                // a degenerate triangle: its nearest vertex bounds it from below only roughly,
                // so take no lower bound at all
                c
            }
        }
    };
    (closest.distance(c), far)
}

/// The nearest and farthest distance of the box `b` from `c`.
fn box_extent(b: &Aabb, c: DVec3) -> (f64, f64) {
    let (lo, hi) = (b.min.as_dvec3(), b.max.as_dvec3());
    let far = (c - lo).abs().max((hi - c).abs());
    (c.clamp(lo, hi).distance(c), far.length())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spans_stay_sorted_and_disjoint() {
        // Invisible media along one segment, met in scene order, not in order along the ray:
        // the spans come out sorted, overlapping ones merged, and a fifth disjoint one refused.
        let mut s = Spans::default();
        for span in [(5.0, 6.0), (1.0, 2.0), (3.0, 4.0), (1.5, 3.2)] {
            assert!(s.insert(span));
        }
        assert_eq!(s.as_slice(), [(1.0, 4.0), (5.0, 6.0)]);
        for span in [(7.0, 8.0), (9.0, 10.0)] {
            assert!(s.insert(span));
        }
        assert_eq!(
            s.as_slice(),
            [(1.0, 4.0), (5.0, 6.0), (7.0, 8.0), (9.0, 10.0)]
        );
        assert!(!s.insert((0.0, 0.5)), "a fifth span");
        assert!(s.insert((3.5, 9.5)), "merging makes room");
        assert_eq!(s.as_slice(), [(1.0, 10.0)]);
    }

    #[test]
    fn a_triangles_extent_is_its_nearest_point_and_farthest_vertex() {
        // Seeded triangles and points (some near degenerate), against a dense barycentric grid
        // of the triangle: the nearest distance is at most the grid's (to 1e-12) and at least
        // the grid's less its spacing times the longest edge; the farthest is the grid's (1e-12).
        let mut state = 0x9e37_79b9_7f4a_7c15_u64;
        let mut u = move || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        let n = 200;
        for k in 0..300 {
            let mut p = || DVec3::new(u(), u(), u());
            let (a, b, mut t) = (p(), p(), p());
            if k % 10 == 0 {
                t = a + (b - a) * 0.3 + p() * 1e-7; // a sliver
            }
            let c = p() * 1.5;
            let (near, far) = triangle_extent([a, b, t], c);
            let (mut grid_near, mut grid_far) = (f64::INFINITY, 0.0f64);
            for i in 0..=n {
                for j in 0..=n - i {
                    let (s, r) = (f64::from(i) / f64::from(n), f64::from(j) / f64::from(n));
                    let d = (a + (b - a) * s + (t - a) * r).distance(c);
                    grid_near = grid_near.min(d);
                    grid_far = grid_far.max(d);
                }
            }
            let edge = a.distance(b).max(b.distance(t)).max(t.distance(a));
            assert!(near <= grid_near + 1e-12, "{k}: {near} > {grid_near}");
            assert!(
                near >= grid_near - edge / f64::from(n),
                "{k}: {near} ≪ {grid_near}"
            );
            assert!((far - grid_far).abs() <= 1e-12, "{k}: {far} vs {grid_far}");
        }
    }
}
