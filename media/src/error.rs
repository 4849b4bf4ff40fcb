//! Errors of the metamaterial maths.
//!
//! Every error that depends on where a ray went names the point (in the
//! medium's local coordinates inside the maths, in world coordinates once a
//! [`crate::medium::Medium`] hands it back).

use glam::DVec3;

/// Formats a point as `(x, y, z)` for error messages.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Point(pub DVec3);

impl std::fmt::Display for Point {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "({}, {}, {})", self.0.x, self.0.y, self.0.z)
    }
}

/// An error of the metamaterial maths.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MediaError {
    /// The metric is not symmetric positive definite at a point reached by a ray.
    #[error("metric is not positive definite at {point}")]
    NotPositiveDefinite {
        /// Where the metric was evaluated.
        point: Point,
    },
    /// A Jacobian of the transform is singular at a point reached by a ray.
    #[error("transform Jacobian is singular at {point}")]
    SingularJacobian {
        /// Where the Jacobian was evaluated.
        point: Point,
    },
    /// An expression or formula produced NaN or infinity.
    #[error("{what} is not finite at {point}")]
    NonFinite {
        /// What was evaluated.
        what: &'static str,
        /// Where.
        point: Point,
    },
    /// The adaptive integrator's step size fell below its minimum.
    #[error("geodesic step size underflow at {point}")]
    StepUnderflow {
        /// Where the integrator stalled.
        point: Point,
    },
    /// The geodesic invariant g(v, v) drifted beyond the allowed bound: the integration
    /// lost accuracy (a ray too close to a singularity, or too coarse a step).
    #[error(
        "geodesic invariant g(v, v) drifted by {drift:.1e} at {point} (allowed {allowed:.0e}; tighten `tolerance` or `step`)"
    )]
    InvariantDrift {
        /// Relative drift reached.
        drift: f64,
        /// The allowed relative drift.
        allowed: f64,
        /// Where.
        point: Point,
    },
    /// A direction of zero length was given.
    #[error("direction has zero length")]
    ZeroDirection,
    /// An error caused by the scene-file key `key` of the medium (an expression that is not
    /// finite, or a metric that is not positive definite, where a ray went).
    #[error("{key}: {cause}")]
    Key {
        /// The key, as [`crate::spec::SpecError::key`] names keys (`n`, `xx`, `phi[1]`, `sdf`).
        key: &'static str,
        /// What went wrong there.
        cause: Box<MediaError>,
    },
}

impl MediaError {
    /// The point the error names, if any.
    pub fn point(&self) -> Option<DVec3> {
        match self {
            MediaError::NotPositiveDefinite { point }
            | MediaError::SingularJacobian { point }
            | MediaError::NonFinite { point, .. }
            | MediaError::StepUnderflow { point }
            | MediaError::InvariantDrift { point, .. } => Some(point.0),
            MediaError::ZeroDirection => None,
            MediaError::Key { cause, .. } => cause.point(),
        }
    }

    /// The scene-file key responsible, if known (the loader can point at its line and column).
    pub fn key(&self) -> Option<&'static str> {
        match self {
            MediaError::Key { key, .. } => Some(key),
            _ => None,
        }
    }

    /// The same error with its point mapped by `f` (local → world).
    pub fn map_point(self, f: impl Fn(DVec3) -> DVec3 + Copy) -> Self {
        match self {
            MediaError::NotPositiveDefinite { point } => MediaError::NotPositiveDefinite {
                point: Point(f(point.0)),
            },
            MediaError::SingularJacobian { point } => MediaError::SingularJacobian {
                point: Point(f(point.0)),
            },
            MediaError::NonFinite { what, point } => MediaError::NonFinite {
                what,
                point: Point(f(point.0)),
            },
            MediaError::StepUnderflow { point } => MediaError::StepUnderflow {
                point: Point(f(point.0)),
            },
            MediaError::InvariantDrift {
                drift,
                allowed,
                point,
            } => MediaError::InvariantDrift {
                drift,
                allowed,
                point: Point(f(point.0)),
            },
            MediaError::ZeroDirection => MediaError::ZeroDirection,
            MediaError::Key { key, cause } => MediaError::Key {
                key,
                cause: Box::new(cause.map_point(f)),
            },
        }
    }
}

/// Shorthand used throughout the crate.
pub type Result<T, E = MediaError> = std::result::Result<T, E>;
