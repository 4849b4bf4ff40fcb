//! `metarender trace SCENE --origin X,Y,Z --direction X,Y,Z`: one ray through the media, as JSON.
//!
//! Reads the scene's `[[objects]]` of `type = "medium"` (DESIGN.md §5), builds them with
//! `metarender_media::spec`, and prints `metarender_media::trace`'s result on stdout. Errors in
//! a medium's keys point at the key's line and column in the scene file.

use std::path::PathBuf;

use anyhow::Result;
use glam::DVec3;
use metarender_media::medium::Medium;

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
    let (_, text) = file::parse(path)?;
    let loc = Locator { path, text: &text };
    let mut media = Vec::new();
    for (kind, value) in loc.objects()? {
        if kind != "medium" {
            return Err(loc.error(
                value.span(),
                format!("trace follows rays through media only; this object is a {kind:?}"),
            ));
        }
        media.push(crate::scene::medium(&loc, &value)?);
    }
    Ok(media)
}
