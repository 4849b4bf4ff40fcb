//! The TOML scene format (documented in `docs/scene-format.md`): the file's top level
//! ([`SceneFile`]), and [`parse`], which reads it.
//!
//! Top-level tables per docs/design.md §5: `[render]`, `[camera]`, `[[materials]]`, `[[lights]]`,
//! `[[objects]]`. Each table's section sits beside the code that checks it: `[render]` and
//! `[camera]` in [`super::settings`], each `type` of the arrays of tables in
//! [`super::materials`], [`super::lights`] and [`super::objects`], which read them through
//! [`super::locator`], and transform steps in [`super::transform`]. Unknown keys and wrong types
//! are errors with file, line and column, as are values that parse but make no sense (a negative
//! radius, a field of view out of range), `nan`, `inf`, and numbers beyond f32's range (but in
//! media, which compute in f64).

use std::ops::Range;
use std::path::Path;

use serde::Deserialize;
use toml::Spanned;
use toml::de::{DeTable, DeValue};

use super::error::SceneError;
use super::overrides::{Override, Resolved};
use super::settings::{CameraSection, RenderSection};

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

/// Reads a scene file, applies `overrides` (see [`super::overrides`]) and parses the result;
/// a `.pbrt`, `.gltf` or `.glb` file is translated into this format first
/// ([`super::import`]), as is a TOML file's `base` ([`super::base`]), and the warnings of that
/// import are returned.
///
/// # Errors
/// [`SceneError`] for an unreadable file, an override that does not fit, or any syntax, key or
/// type error (located in the file, or naming the override that caused it); what an import
/// fails with.
pub fn parse(
    path: &Path,
    overrides: &[Override],
) -> Result<(SceneFile, Resolved, Vec<String>), SceneError> {
    let (source, warnings) = match super::import::format(path) {
        Some(_) => super::import::resolve(path, overrides)?,
        None => super::base::resolve(path, overrides)?,
    };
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
    Ok((file, source, warnings))
}

/// The span of the first `nan` or `inf` among `values` and everything inside them, or of a
/// float beyond f32's range where `f32_range` holds: everywhere but in media, which compute
/// in f64 (a `max_drift = 1e300` is meaningful there).
pub(crate) fn non_finite<'a, 'i: 'a>(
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
