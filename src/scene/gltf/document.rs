//! Reading a glTF file: the signature its extension promises (`glTF` for `.glb`, a JSON object
//! for `.gltf`), the JSON checked against the glTF 2.0 schema (the `gltf` crate's validation),
//! and the bytes of every buffer (the GLB `BIN` chunk, `data:` URIs, `.bin` files).

use std::path::{Path, PathBuf};

use gltf::json::validation::Validate;

use super::uri::{self, Uri};
use crate::scene::error::SceneError;

/// A glTF file as read.
pub struct Document {
    /// The file.
    pub path: PathBuf,
    /// Its folder, against which URIs are resolved.
    pub dir: PathBuf,
    /// The parsed and checked JSON.
    pub gltf: gltf::Document,
    /// The bytes of each buffer, by index.
    pub buffers: Vec<Vec<u8>>,
}

/// An error about `path` as a whole (JSON positions aside).
fn error(path: &Path, message: impl Into<String>) -> SceneError {
    SceneError {
        path: path.to_owned(),
        position: None,
        message: message.into(),
    }
}

/// Reads the glTF (`.gltf`) or binary glTF (`.glb`) file `path` and its buffers.
///
/// # Errors
/// [`SceneError`] for a file that cannot be read, whose content is not what its extension
/// says, that is not valid glTF 2.0 (the first problem, at its JSON line and column or path),
/// that requires an extension this importer does not read, or whose buffers cannot be read or
/// are shorter than declared.
pub fn read(path: &Path) -> Result<Document, SceneError> {
    let bytes = std::fs::read(path).map_err(|e| error(path, format!("cannot read: {e}")))?;
    let binary = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("glb"));
    let magic = bytes.starts_with(b"glTF");
    let text = bytes.strip_prefix(b"\xef\xbb\xbf").unwrap_or(&bytes);
    let json = text.iter().find(|c| !c.is_ascii_whitespace()) == Some(&b'{');
    match (binary, magic, json) {
        (true, false, true) => {
            return Err(error(path, "is glTF JSON, not binary glTF: name it .gltf"));
        }
        (true, false, false) => {
            return Err(error(
                path,
                "not a binary glTF file (it does not start with `glTF`)",
            ));
        }
        (false, true, _) => {
            return Err(error(path, "is binary glTF (GLB), not JSON: name it .glb"));
        }
        (false, false, false) => {
            return Err(error(path, "not a glTF file (it is not a JSON object)"));
        }
        _ => {}
    }
    let gltf::Gltf { document, blob } =
        gltf::Gltf::from_slice_without_validation(text).map_err(|e| match e {
            gltf::Error::Deserialize(j) if j.line() > 0 => SceneError {
                path: path.to_owned(),
                position: Some((j.line(), j.column())),
                message: format!("not valid glTF: {}", strip_position(&j.to_string())),
            },
            other => error(path, format!("not valid glTF: {other}")),
        })?;
    validate(path, &document)?;
    let dir = path.parent().unwrap_or(Path::new(".")).to_path_buf();
    let mut buffers = Vec::new();
    for b in document.buffers() {
        let at = format!("buffers[{}]", b.index());
        let data = match b.source() {
            gltf::buffer::Source::Bin => blob.clone().ok_or_else(|| {
                error(
                    path,
                    format!("{at}: refers to a GLB BIN chunk the file does not have"),
                )
            })?,
            gltf::buffer::Source::Uri(u) => {
                match uri::parse(u, &dir).map_err(|m| error(path, format!("{at}: {m}")))? {
                    Uri::Data(data, _) => data,
                    Uri::File(file) => std::fs::read(&file)
                        .map_err(|e| error(path, format!("{at}: {}: {e}", file.display())))?,
                }
            }
        };
        if data.len() < b.length() {
            return Err(error(
                path,
                format!(
                    "{at}: {} bytes, but it declares byteLength {}",
                    data.len(),
                    b.length()
                ),
            ));
        }
        buffers.push(data);
    }
    Ok(Document {
        path: path.to_owned(),
        dir,
        gltf: document,
        buffers,
    })
}

/// serde_json's message without its " at line L column C" (the position is the error's).
fn strip_position(message: &str) -> &str {
    message
        .rfind(" at line ")
        .map_or(message, |i| &message[..i])
}

/// The glTF 2.0 schema checks of the `gltf` crate (indices in range, required values there),
/// the first failure made an error at its JSON path; before them, a required extension that
/// is not read.
fn validate(path: &Path, document: &gltf::Document) -> Result<(), SceneError> {
    let root = document.as_json();
    // A required extension that is not read explains the rest (Draco's accessors have no
    // buffer views): it comes first.
    let enabled = gltf::json::extensions::ENABLED_EXTENSIONS;
    if let Some(n) = root
        .extensions_required
        .iter()
        .find(|e| !enabled.contains(&e.as_str()))
    {
        return Err(error(
            path,
            format!(
                "requires extension {n}, which is not supported (supported: {})",
                enabled.join(", ")
            ),
        ));
    }
    let mut errors = Vec::new();
    root.validate(root, gltf::json::Path::new, &mut |at, e| {
        errors.push((at(), e))
    });
    match errors.into_iter().next() {
        None => Ok(()),
        Some((at, e)) => Err(error(
            path,
            format!("{at}: {}", e.to_string().to_lowercase()),
        )),
    }
}
