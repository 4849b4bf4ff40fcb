//! `metarender trace SCENE --origin X,Y,Z --direction X,Y,Z`: one ray through the media, as JSON.
//!
//! Reads the scene's `[[objects]]` of `type = "medium"` (DESIGN.md §5), builds them with
//! `metarender_media::spec`, and prints `metarender_media::trace`'s result on stdout. Errors in
//! a medium's keys point at the key's line and column in the scene file.

use std::path::PathBuf;

use anyhow::Result;
use glam::DVec3;
use metarender_media::medium::Medium;
use metarender_media::spec::{MediumSpec, SpecError};
use toml::Spanned;
use toml::de::DeValue;

use crate::scene::file::{self, Locator, SceneError};

/// A checked `trace` command line.
#[derive(Debug, Clone)]
pub struct TraceConfig {
    /// The scene file.
    pub scene: PathBuf,
    /// Where the ray starts.
    pub origin: DVec3,
    /// Its direction (normalized by the tracer).
    pub direction: DVec3,
}

/// Traces the ray and prints the JSON of DESIGN.md §5 on stdout.
///
/// # Errors
/// A scene error (located in the file), an object that `trace` cannot follow a ray through,
/// or a medium that fails on this ray (naming the point).
pub fn trace(cfg: &TraceConfig) -> Result<()> {
    let media = load_media(&cfg.scene)?;
    let result = metarender_media::trace::trace(&media, cfg.origin, cfg.direction)?;
    println!("{}", serde_json::to_string(&result)?);
    Ok(())
}

/// The scene's media, built and validated.
///
/// # Errors
/// [`SceneError`] for a syntax error, a bad medium key, or a non-medium object.
pub fn load_media(path: &std::path::Path) -> Result<Vec<Medium>, SceneError> {
    let text = std::fs::read_to_string(path).map_err(|e| SceneError {
        path: path.to_owned(),
        position: None,
        message: e.to_string(),
    })?;
    let loc = Locator { path, text: &text };
    let mut media = Vec::new();
    for (kind, value) in loc.objects()? {
        if kind != "medium" {
            return Err(loc.error(
                value.span(),
                format!("trace follows rays through media only; this object is a {kind:?}"),
            ));
        }
        let spec: MediumSpec = loc.object(&value)?;
        let medium = spec.build().map_err(|e| spec_error(&loc, &value, &e))?;
        media.push(medium);
    }
    // The rest of the file must still be a valid scene file.
    file::parse(path)?;
    Ok(media)
}

/// Locates a medium's key error at the key's value (or the table when the key is missing).
fn spec_error(loc: &Locator<'_>, table: &Spanned<DeValue<'_>>, e: &SpecError) -> SceneError {
    let (name, index) = match e.key.split_once('[') {
        Some((n, rest)) => (n, rest.trim_end_matches(']').parse::<usize>().ok()),
        None => (e.key.as_str(), None),
    };
    let value = table.get_ref().get(name);
    let element = value.and_then(|v| index.and_then(|i| v.get_ref().as_array()?.get(i)));
    let span = element.or(value).map_or(table.span(), |v| v.span());
    loc.error(span, e.to_string())
}
