//! The TOML scene format (documented in `docs/scene-format.md`).
//!
//! Top-level tables per docs/design.md §5: `[render]`, `[camera]`, `[[materials]]`, `[[lights]]`,
//! `[[objects]]`. Unknown keys and wrong types are errors with file, line and column, as are
//! values that parse but make no sense (a negative radius, a field of view out of range).

use std::ops::Range;
use std::path::{Path, PathBuf};

use glam::Vec3;
use serde::Deserialize;
use toml::Spanned;
use toml::de::{DeTable, DeValue};

use super::error::SceneError;
use super::overrides::{Override, Resolved};
use super::settings::{CameraSection, RenderSection};
use super::transform::TransformOp;

/// The whole file as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// Render settings.
    #[serde(default)]
    pub render: RenderSection,
    /// The camera; required to render, not to trace.
    pub camera: Option<Spanned<CameraSection>>,
    /// Named materials: read one by one by [`Locator::tables`], since each `type` has keys
    /// of its own.
    ///
    /// [`Locator::tables`]: super::locator::Locator::tables
    #[serde(default)]
    pub materials: Vec<serde::de::IgnoredAny>,
    /// Light sources, read like `materials`.
    #[serde(default)]
    pub lights: Vec<serde::de::IgnoredAny>,
    /// Everything else in the scene, read like `materials`.
    #[serde(default)]
    pub objects: Vec<serde::de::IgnoredAny>,
}

/// A `type = "mesh"` object.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeshObject {
    /// Always "mesh".
    #[serde(rename = "type")]
    pub kind: String,
    /// A name for messages and `trace` output.
    pub name: Option<String>,
    /// The OBJ file, relative to the scene file.
    pub file: Spanned<PathBuf>,
    /// A material from `[[materials]]`; without one, MTL colours (or grey) apply.
    pub material: Option<Spanned<String>>,
    /// Object-to-world transform steps.
    #[serde(default)]
    pub transform: Option<Spanned<Vec<TransformOp>>>,
    /// `smooth` (interpolated vertex normals, computed when the file has none) or `flat`.
    #[serde(default = "default_shading")]
    pub shading: Spanned<String>,
    /// Levels of Loop subdivision (pbrt-v4's `loopsubdiv`) [default: 0].
    pub subdivide: Option<Spanned<u32>>,
    /// This mesh's BVH flavour: `fast`, `balanced` or `compact` [default: `render.bvh`].
    pub bvh: Option<Spanned<String>>,
    /// Copies of the surface, each placed by its own transform after `transform`.
    pub instances: Option<Spanned<Instances>>,
}

/// The `instances` of a mesh object: a grid, or a list of transforms.
#[derive(Debug, Clone, Deserialize)]
#[serde(
    untagged,
    expecting = "a grid `{ grid = [nx, ny, nz], spacing = [sx, sy, sz] }` or a list of transforms `[[{ translate = [x, y, z] }], …]`"
)]
pub enum Instances {
    /// `nx × ny × nz` copies, copy `(i, j, k)` moved by `(i sx, j sy, k sz)`.
    Grid(InstanceGrid),
    /// One copy per transform (each a list of steps, as `transform`).
    List(Vec<Vec<TransformOp>>),
}

/// `instances = { grid = [nx, ny, nz], spacing = [sx, sy, sz] }`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InstanceGrid {
    /// Copies along x, y and z.
    pub grid: [u32; 3],
    /// The distance between neighbouring copies along each axis.
    pub spacing: Vec3,
}

fn default_shading() -> Spanned<String> {
    Spanned::new(0..0, "smooth".into())
}

/// A `type = "sphere"` object.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SphereObject {
    #[serde(rename = "type")]
    _kind: String,
    /// A name for messages.
    pub name: Option<String>,
    /// Centre.
    pub center: Vec3,
    /// Radius (> 0).
    pub radius: Spanned<f32>,
    /// A material from `[[materials]]` [default: grey diffuse].
    pub material: Option<Spanned<String>>,
}

/// A `type = "quad"` object: the parallelogram `corner + s·edge1 + t·edge2`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QuadObject {
    #[serde(rename = "type")]
    _kind: String,
    /// A name for messages.
    pub name: Option<String>,
    /// One corner.
    pub corner: Vec3,
    /// First edge.
    pub edge1: Vec3,
    /// Second edge (the normal is edge1 × edge2).
    pub edge2: Vec3,
    /// A material from `[[materials]]` [default: grey diffuse].
    pub material: Option<Spanned<String>>,
}

/// Reads a scene file, applies `overrides` (see [`super::overrides`]) and parses the result.
///
/// # Errors
/// [`SceneError`] for an unreadable file, an override that does not fit, or any syntax, key or
/// type error (located in the file, or naming the override that caused it).
pub fn parse(path: &Path, overrides: &[Override]) -> Result<(SceneFile, Resolved), SceneError> {
    let source = super::overrides::resolve(path, overrides)?;
    let text = source.text.as_str();
    let file = toml::from_str::<SceneFile>(text).map_err(|e| {
        let message = e.message().trim_end().replace('\n', "; ");
        source.error(path, e.span().unwrap_or(0..0), message)
    })?;
    // TOML has `nan` and `inf`; no scene value may be either, nor beyond f32's range (which
    // the conversion to f32 would turn into an infinity).
    if let Some(span) = DeTable::parse(text)
        .ok()
        .and_then(|doc| non_finite(doc.get_ref().values(), true))
    {
        let message = match &text[span.clone()] {
            lit if lit.trim_start_matches(['+', '-']).starts_with(['i', 'n']) => {
                "not a finite number".into()
            }
            lit => format!(
                "{} is not a finite number in 32-bit floating point (at most {:e} in magnitude)",
                crate::util::msg::clip(lit),
                f32::MAX
            ),
        };
        return Err(source.error(path, span, message));
    }
    Ok((file, source))
}

/// The span of the first `nan` or `inf` among `values` and everything inside them, or of a
/// float beyond f32's range where `f32_range` holds: everywhere but in media, which compute
/// in f64 (a `max_drift = 1e300` is meaningful there).
fn non_finite<'a, 'i: 'a>(
    values: impl IntoIterator<Item = &'a Spanned<DeValue<'i>>>,
    f32_range: bool,
) -> Option<Range<usize>> {
    values.into_iter().find_map(|v| match v.get_ref() {
        DeValue::Float(f) => {
            let x = f.as_str().replace('_', "").parse::<f64>();
            let finite = x.is_ok_and(|x| x.is_finite() && (!f32_range || (x as f32).is_finite()));
            (!finite).then(|| v.span())
        }
        DeValue::Array(a) => non_finite(a.iter(), f32_range),
        DeValue::Table(t) => {
            let medium = t.get("type").and_then(|k| k.get_ref().as_str()) == Some("medium");
            non_finite(t.values(), f32_range && !medium)
        }
        _ => None,
    })
}
