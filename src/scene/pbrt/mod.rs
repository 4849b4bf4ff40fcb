//! pbrt-v4 scenes (`.pbrt`), read by translating them into the TOML scene format, so that
//! everything downstream — `render`, `validate`, `--set`, `batch` — works on them unchanged.
//!
//! - [`tokenizer`]: strings, brackets, comments and words, each located;
//! - [`parser`]: directives and their `"type name" value` parameters, `Include`/`Import`;
//! - [`params`]: a parameter list read by name and type, marking what was read;
//! - [`graphics_state`]: the CTM, attribute blocks, named coordinate systems;
//! - [`spectra`]: pbrt-v4's named spectra, blackbodies and sampled spectra as RGB;
//! - [`meshes`]: inline meshes written as PLY files the scene format can name;
//! - [`to_scene`]: the translation, with a located warning for everything skipped or
//!   approximated.
//!
//! A TOML scene built on a pbrt one (`base = "scene.pbrt"`) is [`crate::scene::base`]'s.
//!
//! The semantics follow pbrt-v4's own parser and scene builder (src/pbrt/parser.cpp and
//! scene.cpp); `docs/scene-format.md` ("pbrt-v4 scenes") says what maps to what.

pub mod graphics_state;
pub mod meshes;
pub mod params;
pub mod parser;
pub mod spectra;
pub mod to_scene;
pub mod tokenizer;

use std::fmt;
use std::path::Path;
use std::sync::Arc;

use super::error::SceneError;
use super::translated::Translated;

/// A position in a pbrt file: 1-based line and column (0 for the file as a whole).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Loc {
    /// The file.
    pub file: Arc<Path>,
    /// 1-based line; 0 when the position is the whole file.
    pub line: usize,
    /// 1-based column, in characters.
    pub col: usize,
}

impl fmt::Display for Loc {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line {
            0 => write!(f, "{}", self.file.display()),
            l => write!(f, "{}:{l}:{}", self.file.display(), self.col),
        }
    }
}

/// Reads the pbrt file `path` (and what it includes) and translates it into TOML.
///
/// # Errors
/// [`SceneError`] at the file, line and column of the first problem.
pub fn translate(path: &Path) -> Result<Translated, SceneError> {
    let located = |(loc, message): parser::Error| SceneError {
        path: loc.file.to_path_buf(),
        position: (loc.line > 0).then_some((loc.line, loc.col)),
        message,
    };
    let directives = parser::parse_file(path).map_err(located)?;
    to_scene::translate(path, &directives).map_err(located)
}
