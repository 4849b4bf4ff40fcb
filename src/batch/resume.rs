//! Resuming: an output is finished when its EXR header and its PNG both record the settings
//! hash of the job that would write it.
//!
//! The pair is committed PNG first, EXR last (`crate::util::output`), so an EXR with the hash means
//! the PNG was renamed into place before it; the PNG's own `tEXt` record also catches a PNG
//! left by a later, different run that was killed between the two renames. Anything else
//! (missing, unreadable, another hash) is rendered again.

use std::path::Path;

use crate::render::film::SETTINGS_KEY;

/// The settings hash recorded in an EXR's header, if it has one.
pub fn exr_hash(path: &Path) -> Option<String> {
    let meta = exr::meta::MetaData::read_from_file(path, false).ok()?;
    let key = exr::meta::attribute::Text::from(SETTINGS_KEY);
    meta.headers
        .iter()
        .find_map(|h| match h.own_attributes.other.get(&key) {
            Some(exr::meta::attribute::AttributeValue::Text(t)) => Some(t.to_string()),
            _ => None,
        })
}

/// The settings hash recorded in a PNG's `tEXt` chunk, if it has one.
pub fn png_hash(path: &Path) -> Option<String> {
    let file = std::io::BufReader::new(std::fs::File::open(path).ok()?);
    let reader = png::Decoder::new(file).read_info().ok()?;
    reader
        .info()
        .uncompressed_latin1_text
        .iter()
        .find(|t| t.keyword == SETTINGS_KEY)
        .map(|t| t.text.clone())
}

/// Whether the pair `exr` (and its PNG beside it) is finished with settings hash `hash`.
pub fn is_done(exr: &Path, hash: &str) -> bool {
    exr_hash(exr).as_deref() == Some(hash)
        && png_hash(&exr.with_extension("png")).as_deref() == Some(hash)
}
