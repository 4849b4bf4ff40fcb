//! The TOML scene format (documented in `docs/scene-format.md`).
//!
//! Top-level tables per DESIGN.md §5: `[render]`, `[camera]`, `[[materials]]`, `[[lights]]`,
//! `[[objects]]`. Unknown keys and wrong types are errors with file, line and column, as are
//! values that parse but make no sense (a negative radius, a field of view out of range).

use std::ops::Range;
use std::path::{Path, PathBuf};

use glam::Vec3;
use serde::Deserialize;
use toml::Spanned;
use toml::de::{DeTable, DeValue, ValueDeserializer};

/// A scene file problem, located in the file.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}{}: {message}", path.display(), position.map(|(l, c)| format!(":{l}:{c}")).unwrap_or_default())]
pub struct SceneError {
    /// The file.
    pub path: PathBuf,
    /// 1-based line and column, where known.
    pub position: Option<(usize, usize)>,
    /// What is wrong.
    pub message: String,
}

/// The whole file as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// Render settings.
    #[serde(default)]
    pub render: RenderSection,
    /// The camera; required to render, not to trace.
    pub camera: Option<Spanned<CameraSection>>,
    /// Named materials.
    #[serde(default)]
    pub materials: Vec<Spanned<MaterialSection>>,
    /// Light sources.
    #[serde(default)]
    pub lights: Vec<Spanned<LightSection>>,
    /// Everything else in the scene: read one by one by [`Locator::objects`], since each
    /// `type` has keys of its own.
    #[serde(default)]
    pub objects: Vec<serde::de::IgnoredAny>,
}

/// `[render]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RenderSection {
    /// Image width in pixels.
    pub width: Spanned<u32>,
    /// Image height in pixels.
    pub height: Spanned<u32>,
    /// Samples per pixel.
    pub spp: Spanned<u32>,
    /// Seed of the sample sequence.
    pub seed: u64,
    /// Worker threads; 0 means one per core.
    pub threads: usize,
}

impl Default for RenderSection {
    fn default() -> Self {
        RenderSection {
            width: Spanned::new(0..0, 640),
            height: Spanned::new(0..0, 480),
            spp: Spanned::new(0..0, 4),
            seed: 0,
            threads: 0,
        }
    }
}

/// `[camera]`: a perspective camera.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraSection {
    /// Where the eye is.
    pub eye: Vec3,
    /// The point it looks at.
    pub look_at: Vec3,
    /// The up direction.
    #[serde(default = "default_up")]
    pub up: Vec3,
    /// Vertical field of view in degrees.
    #[serde(default = "default_fov")]
    pub fov: Spanned<f32>,
}

fn default_up() -> Vec3 {
    Vec3::Y
}

fn default_fov() -> Spanned<f32> {
    Spanned::new(0..0, 40.0)
}

/// `[[materials]]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, tag = "type", rename_all = "kebab-case")]
pub enum MaterialSection {
    /// Lambertian reflection.
    Diffuse {
        /// The name objects refer to.
        name: String,
        /// Albedo per channel, each in [0, 1].
        reflectance: Vec3,
    },
}

impl MaterialSection {
    /// The material's name.
    pub fn name(&self) -> &str {
        match self {
            MaterialSection::Diffuse { name, .. } => name,
        }
    }
}

/// `[[lights]]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, tag = "type", rename_all = "kebab-case")]
pub enum LightSection {
    /// An isotropic point light with radiant intensity `intensity` (W/sr per channel).
    Point {
        /// Where it is.
        position: Vec3,
        /// Radiant intensity.
        intensity: Vec3,
    },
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
}

/// Reads and parses a scene file.
///
/// # Errors
/// [`SceneError`] for an unreadable file or any syntax, key or type error.
pub fn parse(path: &Path) -> Result<(SceneFile, String), SceneError> {
    let text = std::fs::read_to_string(path).map_err(|e| SceneError {
        path: path.into(),
        position: None,
        message: e.to_string(),
    })?;
    let file = toml::from_str::<SceneFile>(&text).map_err(|e| SceneError {
        path: path.into(),
        position: e.span().map(|s| line_col(&text, s.start)),
        message: e.message().trim_end().replace('\n', "; "),
    })?;
    Ok((file, text))
}

/// 1-based line and column of byte `offset` in `text`.
pub fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

/// Errors located in one scene file.
pub struct Locator<'a> {
    /// The file.
    pub path: &'a Path,
    /// Its text.
    pub text: &'a str,
}

impl Locator<'_> {
    /// An error at `span` (or at no position for an empty span, i.e. a default value).
    pub fn error(&self, span: Range<usize>, message: impl Into<String>) -> SceneError {
        SceneError {
            path: self.path.to_owned(),
            position: (span.end > 0).then(|| line_col(self.text, span.start)),
            message: message.into(),
        }
    }

    /// The `[[objects]]` tables, each with its `type`, keeping their positions in the file.
    ///
    /// # Errors
    /// [`SceneError`] when an object has no string `type`.
    pub fn objects(&self) -> Result<Vec<(String, Spanned<DeValue<'_>>)>, SceneError> {
        let doc = DeTable::parse(self.text)
            .map_err(|e| self.error(e.span().unwrap_or(0..0), e.message()))?;
        let Some(objects) = doc.get_ref().get("objects") else {
            return Ok(Vec::new());
        };
        let Some(array) = objects.get_ref().as_array() else {
            return Err(self.error(
                objects.span(),
                "`objects` must be an array of tables ([[objects]])",
            ));
        };
        array
            .iter()
            .map(|o| {
                let kind = o.get_ref().get("type").and_then(|t| t.get_ref().as_str());
                match kind {
                    Some(k) => Ok((k.to_owned(), o.clone())),
                    None => {
                        Err(self
                            .error(o.span(), "object has no `type` (mesh, sphere, medium, ...)"))
                    }
                }
            })
            .collect()
    }

    /// Deserializes one `[[objects]]` table into `T`, locating errors in the file.
    ///
    /// # Errors
    /// [`SceneError`] for unknown keys or wrong types.
    pub fn object<T: serde::de::DeserializeOwned>(
        &self,
        table: &Spanned<DeValue<'_>>,
    ) -> Result<T, SceneError> {
        T::deserialize(ValueDeserializer::from(table.clone())).map_err(|e| {
            self.error(
                e.span().unwrap_or(table.span()),
                e.message().trim_end().replace('\n', "; "),
            )
        })
    }
}
