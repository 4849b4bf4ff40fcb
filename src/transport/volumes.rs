//! The media as the back-end's custom primitives: a medium's bounds are its bounding ball, and
//! a ray "hits" it where it enters Ω. What happens inside is the transport's business
//! ([`super::crossing`]).

use std::sync::Arc;

use glam::DVec3;
use metarender_media::medium::Medium;

use crate::geometry::{Aabb, CustomHit, CustomPrimitives, Ray};

/// A set of media as the back-end's custom primitives; primitive `i` is `media[i]`.
#[derive(Debug, Clone)]
pub struct Volumes {
    /// The media, shared with whoever transports rays through them.
    pub media: Arc<[Medium]>,
}

impl CustomPrimitives for Volumes {
    fn count(&self) -> u32 {
        u32::try_from(self.media.len()).unwrap_or(u32::MAX)
    }

    fn bounds(&self, prim: u32) -> Aabb {
        let (lo, hi) = self.media[prim as usize].bounds();
        // Round outwards so that the f32 box still contains the f64 ball.
        let pad = |v: DVec3| 1e-6 * (1.0 + v.abs().max_element());
        Aabb {
            min: (lo - pad(lo)).as_vec3(),
            max: (hi + pad(hi)).as_vec3(),
        }
    }

    fn intersect(&self, prim: u32, ray: &Ray) -> Option<CustomHit> {
        let m = &self.media[prim as usize];
        let len = f64::from(ray.dir.length());
        let (o, d) = (ray.origin.as_dvec3(), ray.dir.as_dvec3() / len);
        let t_max = if ray.t_max.is_finite() {
            f64::from(ray.t_max) * len
        } else {
            f64::INFINITY
        };
        let t = m.intersect(o, d, f64::from(ray.t_min) * len, t_max)?;
        let ng = m.normal(o + t * d).as_vec3();
        Some(CustomHit {
            t: (t / len) as f32,
            ng,
        })
    }
}
