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
        let p = self.0;
        write!(f, "({}, {}, {})", short(p.x), short(p.y), short(p.z))
    }
}

/// A number for a message: six significant digits, trailing zeros dropped (`-0.323333`,
/// `0.8`), and scientific notation outside [1e-4, 1e6) (`1.5e-9`); `0`, `inf` and `NaN` as
/// they are.
pub fn short(x: f64) -> String {
    let a = x.abs();
    if x == 0.0 || !x.is_finite() {
        format!("{x}")
    } else if (1e-4..1e6).contains(&a) {
        let decimals = (5 - a.log10().floor() as i32).max(0) as usize;
        let s = format!("{x:.decimals$}");
        let s = if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.')
        } else {
            &s
        };
        s.to_owned()
    } else {
        let s = format!("{x:.5e}");
        let (m, e) = s.split_once('e').unwrap_or((&s, "0"));
        let m = if m.contains('.') {
            m.trim_end_matches('0').trim_end_matches('.')
        } else {
            m
        };
        format!("{m}e{e}")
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

#[cfg(test)]
mod tests {
    use super::short;

    #[test]
    fn numbers_in_messages_are_short() {
        let cases = [
            (-0.323_333_333_333_333_36, "-0.323333"),
            (0.8, "0.8"),
            (0.0, "0"),
            (-0.97, "-0.97"),
            (123_456.789, "123457"),
            (1.5e-9, "1.5e-9"),
            (1e300, "1e300"),
            (f64::INFINITY, "inf"),
            (f64::NAN, "NaN"),
        ];
        for (x, want) in cases {
            assert_eq!(short(x), want, "{x:e}");
        }
    }
}
