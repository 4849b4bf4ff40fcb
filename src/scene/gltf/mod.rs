//! glTF 2.0 scenes (`.gltf` with its buffers and images, `.glb`), read through the `gltf`
//! crate and translated into the TOML scene format, so that everything downstream — `render`,
//! `validate`, `--set`, `batch`, `base =` — works on them unchanged.
//!
//! - [`document`]: the file, its signature, the schema checks, its buffers;
//! - [`uri`]: `data:` URIs and percent-encoded file names;
//! - [`nodes`]: the node hierarchy and each node's world transform;
//! - [`meshes`]: primitives written as PLY files, every accessor checked first;
//! - [`images`]: images as files (embedded ones written out, named by their content);
//! - [`materials`]: glTF materials as `pbr` materials;
//! - [`to_scene`]: the translation, with a warning for everything skipped or approximated.
//!
//! `docs/scene-format.md` ("glTF 2.0 scenes") says what maps to what.

pub mod document;
pub mod images;
pub mod materials;
pub mod meshes;
pub mod nodes;
pub mod to_scene;
pub mod uri;

use std::path::Path;

use super::error::SceneError;
use super::translated::Translated;

/// Reads the glTF file `path` and translates it into TOML.
///
/// # Errors
/// [`SceneError`] naming the file (and for JSON syntax, the line and column) and the first
/// problem.
pub fn translate(path: &Path) -> Result<Translated, SceneError> {
    to_scene::translate(&document::read(path)?)
}
