//! The colour value of scene files ([`Rgb`]), and range checks for scene values, with the
//! error at the value's place in the file.

use std::ops::Range;

use glam::Vec3;
use serde::Deserialize;
use toml::Spanned;

use super::error::SceneError;
use super::locator::Locator;

/// An RGB colour: one number (grey) or `[r, g, b]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rgb(pub Vec3);

impl<'de> Deserialize<'de> for Rgb {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged, expecting = "a number or an [r, g, b] array")]
        enum Repr {
            Grey(f32),
            Rgb([f32; 3]),
        }
        Ok(Rgb(match Repr::deserialize(d)? {
            Repr::Grey(g) => Vec3::splat(g),
            Repr::Rgb(c) => Vec3::from(c),
        }))
    }
}

/// An RGB value ≥ 0 and finite, and at most `max` where given.
///
/// # Errors
/// [`SceneError`] at the value.
pub fn rgb(
    loc: &Locator<'_>,
    v: &Spanned<Rgb>,
    what: &str,
    max: Option<f32>,
) -> Result<Vec3, SceneError> {
    let c = v.get_ref().0;
    let bad = !c.is_finite() || c.min_element() < 0.0 || max.is_some_and(|m| c.max_element() > m);
    if bad {
        let range = max.map_or("≥ 0 and finite".to_string(), |m| format!("in [0, {m}]"));
        return Err(loc.error(
            v.span(),
            format!("{what} must be {range}, not [{}, {}, {}]", c.x, c.y, c.z),
        ));
    }
    Ok(c)
}

/// A positive, finite number.
///
/// # Errors
/// [`SceneError`] at the value.
pub fn positive(loc: &Locator<'_>, v: &Spanned<f32>, what: &str) -> Result<f32, SceneError> {
    let x = *v.get_ref();
    if !(x > 0.0 && x.is_finite()) {
        return Err(loc.error(v.span(), format!("{what} must be positive, not {x}")));
    }
    Ok(x)
}

/// A roughness ≥ 0 and finite.
///
/// # Errors
/// [`SceneError`] at the value.
pub fn roughness(loc: &Locator<'_>, v: &Spanned<f32>) -> Result<f32, SceneError> {
    let rough = *v.get_ref();
    if !(rough >= 0.0 && rough.is_finite()) {
        return Err(loc.error(v.span(), format!("roughness must be ≥ 0, not {rough}")));
    }
    Ok(rough)
}

/// A parallelogram with finite corners and non-zero area. A finite corner and edges may still
/// sum to a corner that overflows f32; such a quad has no triangles to build, so it is refused
/// here, where quad objects and quad lights are read.
///
/// # Errors
/// [`SceneError`] at `span` (the table).
pub fn quad(
    loc: &Locator<'_>,
    span: Range<usize>,
    (corner, e1, e2): (Vec3, Vec3, Vec3),
    what: &str,
) -> Result<(), SceneError> {
    let area = e1.cross(e2).length();
    let finite = corner.is_finite() && e1.is_finite() && e2.is_finite();
    if !finite || area.is_nan() || area <= 0.0 {
        return Err(loc.error(
            span,
            format!("{what}: edge1 and edge2 span zero area (area {area})"),
        ));
    }
    let far = [corner + e1, corner + e2, corner + e1 + e2];
    if !far.iter().all(|c| c.is_finite()) {
        return Err(loc.error(
            span,
            format!("{what}: a corner of it (corner + edge1, + edge2 or + both) overflows f32"),
        ));
    }
    Ok(())
}
