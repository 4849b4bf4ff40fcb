//! glTF images as files the `pbr` material can name: an external image is found beside the
//! glTF file; an embedded one (a `data:` URI, or a buffer view of a GLB) is written into the
//! importer's directory as `HASH.png` / `HASH.jpg`, named by its content, so a rerun reuses it.

use std::path::{Path, PathBuf};

use super::document::Document;
use super::meshes::cache_dir;
use super::uri::{self, Uri};
use crate::scene::pbrt::meshes::store;

/// The file extension of an image's MIME type, for the formats glTF 2.0 allows.
fn extension(mime: &str) -> Option<&'static str> {
    match mime {
        "image/png" => Some("png"),
        "image/jpeg" => Some("jpg"),
        _ => None,
    }
}

/// The file of each image (absolute), or the warning that says why it is skipped.
///
/// # Errors
/// An embedded image that cannot be written.
pub fn files(doc: &Document) -> Result<Vec<Result<PathBuf, String>>, String> {
    let mut out = Vec::new();
    for image in doc.gltf.images() {
        let at = format!("images[{}]", image.index());
        let embedded = |bytes: &[u8], mime: &str| match extension(mime) {
            Some(ext) => store(&cache_dir(), bytes, ext).map(Ok),
            None => Ok(Err(format!(
                "{at}: MIME type {mime:?} is not PNG or JPEG: its textures are skipped"
            ))),
        };
        let file = match image.source() {
            gltf::image::Source::View { view, mime_type } => {
                let bytes = doc
                    .buffers
                    .get(view.buffer().index())
                    .and_then(|b| b.get(view.offset()..view.offset() + view.length()));
                match bytes {
                    Some(bytes) => embedded(bytes, mime_type)?,
                    None => Err(format!(
                        "{at}: bufferViews[{}] lies outside its buffer: its textures are skipped",
                        view.index()
                    )),
                }
            }
            gltf::image::Source::Uri { uri, mime_type } => match uri::parse(uri, &doc.dir) {
                Ok(Uri::Data(bytes, mime)) => embedded(&bytes, mime_type.unwrap_or(&mime))?,
                Ok(Uri::File(file)) if file.is_file() => Ok(absolute(&file)),
                Ok(Uri::File(file)) => Err(format!(
                    "{at}: {}: no such file: its textures are skipped",
                    file.display()
                )),
                Err(m) => Err(format!("{at}: {m}: its textures are skipped")),
            },
        };
        out.push(file);
    }
    Ok(out)
}

/// `file` made absolute, so that a TOML file elsewhere (with this scene as its `base`) finds it.
pub fn absolute(file: &Path) -> PathBuf {
    std::path::absolute(file).unwrap_or_else(|_| file.to_path_buf())
}
