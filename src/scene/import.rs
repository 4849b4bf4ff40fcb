//! Scene files of other formats, chosen by extension and translated into the TOML format
//! ([`super::translated::Translated`]): pbrt-v4 (`.pbrt`, [`super::pbrt`]) and glTF 2.0
//! (`.gltf`, `.glb`, [`super::gltf`]).

use std::path::Path;

use super::error::SceneError;
use super::overrides::{Override, Resolved};
use super::translated::Translated;

/// A format that is imported.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// pbrt-v4.
    Pbrt,
    /// glTF 2.0, as JSON (`.gltf`) or binary (`.glb`).
    Gltf,
}

/// The imported format `path` names by its extension (in any case), if any.
pub fn format(path: &Path) -> Option<Format> {
    let e = path.extension()?.to_str()?.to_ascii_lowercase();
    match e.as_str() {
        "pbrt" => Some(Format::Pbrt),
        "gltf" | "glb" => Some(Format::Gltf),
        _ => None,
    }
}

/// Translates the scene file `path` of an imported format into TOML.
///
/// # Errors
/// [`SceneError`] at the first problem; a file of no imported format.
pub fn translate(path: &Path) -> Result<Translated, SceneError> {
    match format(path) {
        Some(Format::Pbrt) => super::pbrt::translate(path),
        Some(Format::Gltf) => super::gltf::translate(path),
        None => Err(SceneError {
            path: path.to_owned(),
            position: None,
            message: "not a pbrt-v4 or glTF 2.0 file (supported: .pbrt, .gltf, .glb)".into(),
        }),
    }
}

/// [`translate`], with `overrides` applied to the translated TOML as to a scene file's
/// ([`super::overrides::resolve_translated`]: errors in its tables are located at their
/// sources); also returns the import's warnings.
///
/// # Errors
/// As [`translate`]; an override that does not fit.
pub fn resolve(path: &Path, overrides: &[Override]) -> Result<(Resolved, Vec<String>), SceneError> {
    let t = translate(path)?;
    let resolved = super::overrides::resolve_translated(path, &t, overrides)?;
    Ok((resolved, t.warnings))
}
