//! A ray that a medium could not carry: its integration failed near a singularity (an Eaton
//! lens's centre, a cloak's inner sphere), or it used up a step budget. The renderer ends such a
//! path there and counts it (docs/reliability.md, "rays that media cannot carry"): after hours of
//! rendering, one ray must not throw the image away, and no path goes black unreported.

use std::fmt;

use glam::DVec3;
use metarender_media::MediaError;
use metarender_media::error::Point;

/// Why a ray could not be carried.
#[derive(Debug, Clone, PartialEq)]
pub enum LossCause {
    /// The medium's maths failed on the ray (the error names the point, in world space).
    Failed(MediaError),
    /// The medium's step budget (`max_steps`, or its internal reflections) ran out at this
    /// world point.
    OutOfSteps(DVec3),
    /// The ray crossed [`super::MAX_CROSSINGS`] media, the last one this, and was at this
    /// world point.
    TooManyCrossings(DVec3),
}

/// One ray that a medium could not carry.
#[derive(Debug, Clone, PartialEq)]
pub struct Loss {
    /// The medium's name.
    pub medium: String,
    /// Why, and where.
    pub cause: LossCause,
}

impl fmt::Display for Loss {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "medium {:?}: ", self.medium)?;
        match &self.cause {
            LossCause::Failed(e) => write!(f, "{e}"),
            LossCause::OutOfSteps(p) => write!(
                f,
                "the ray ran out of steps at {} (raise `max_steps`)",
                Point(*p)
            ),
            LossCause::TooManyCrossings(p) => write!(
                f,
                "the ray crossed {} media, the most one ray may, at {}",
                super::MAX_CROSSINGS,
                Point(*p)
            ),
        }
    }
}
