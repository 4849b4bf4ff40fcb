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

/// The largest magnitude of a coordinate or a length in a scene, 2⁴⁰ ≈ 1.1·10¹²: the ray
/// tracers' triangle tests (Embree's and obvhs's, in f32) multiply three lengths, whose product
/// overflows f32 past 2^42.7, and differences of coordinates may double them. Past it a
/// surface silently vanishes, or a shadow ray is blocked and a light lights nothing, so a
/// value beyond is refused where it is read.
pub const MAX_COORDINATE: f32 = (1u64 << 40) as f32;

/// Why `x` cannot be a coordinate or a length, if it cannot.
pub fn out_of_range(x: f32) -> Option<String> {
    if !x.is_finite() {
        Some(format!("{x} is not finite"))
    } else if x.abs() > MAX_COORDINATE {
        Some(format!(
            "{x:e} is beyond ±{MAX_COORDINATE:e} (2^40), the largest coordinate the ray \
             tracers' single-precision arithmetic carries"
        ))
    } else {
        None
    }
}

/// A point whose coordinates are finite and within ±[`MAX_COORDINATE`].
///
/// # Errors
/// [`SceneError`] at the value.
pub fn point(loc: &Locator<'_>, v: &Spanned<Vec3>, what: &str) -> Result<Vec3, SceneError> {
    let p = *v.get_ref();
    match p.to_array().into_iter().find_map(out_of_range) {
        Some(why) => Err(loc.error(v.span(), format!("{what}: {why}"))),
        None => Ok(p),
    }
}

/// A positive length within [`MAX_COORDINATE`].
///
/// # Errors
/// [`SceneError`] at the value.
pub fn length(loc: &Locator<'_>, v: &Spanned<f32>, what: &str) -> Result<f32, SceneError> {
    let x = positive(loc, v, what)?;
    match out_of_range(x) {
        Some(why) => Err(loc.error(v.span(), format!("{what}: {why}"))),
        None => Ok(x),
    }
}

/// The unit vector along `v`, scaled by its largest component first so that a long finite
/// vector (whose squared length overflows f32) is not taken for zero; `None` for zero.
pub fn unit(v: Vec3) -> Option<Vec3> {
    let m = v.abs().max_element();
    (m > 0.0 && m.is_finite()).then(|| (v.as_dvec3() / f64::from(m)).normalize().as_vec3())
}

/// The corners and edges of a parallelogram `corner + s·edge1 + t·edge2`, as a scene gives
/// them, in its table.
pub struct Parallelogram<'a> {
    /// The table.
    pub table: Range<usize>,
    /// One corner.
    pub corner: &'a Spanned<Vec3>,
    /// The first edge.
    pub edge1: &'a Spanned<Vec3>,
    /// The second edge.
    pub edge2: &'a Spanned<Vec3>,
}

/// A parallelogram whose four corners are within ±[`MAX_COORDINATE`] and whose edges span a
/// non-zero area (computed in f64, so that neither long nor short edges are taken for
/// parallel ones); returns its unit normal edge1 × edge2.
///
/// # Errors
/// [`SceneError`] at the key at fault (`corner`, or the edge that carries a corner out of
/// range), or at the table for edges that span no area.
pub fn quad(loc: &Locator<'_>, q: &Parallelogram<'_>, what: &str) -> Result<Vec3, SceneError> {
    let corner = point(loc, q.corner, &format!("{what}: corner"))?;
    let e1 = point(loc, q.edge1, &format!("{what}: edge1"))?;
    let e2 = point(loc, q.edge2, &format!("{what}: edge2"))?;
    let far = [
        ("corner + edge1", corner + e1, q.edge1),
        ("corner + edge2", corner + e2, q.edge2),
        ("corner + edge1 + edge2", corner + e1 + e2, q.edge2),
    ];
    for (name, c, key) in far {
        if let Some(why) = c.to_array().into_iter().find_map(out_of_range) {
            return Err(loc.error(key.span(), format!("{what}: {name} = {c}: {why}")));
        }
    }
    crate::geometry::shape::parallelogram_normal(e1, e2).ok_or_else(|| {
        loc.error(
            q.table.clone(),
            format!("{what}: edge1 and edge2 span zero area (edge1 {e1} and edge2 {e2} are parallel or zero)"),
        )
    })
}
