//! `metarender trace SCENE --origin X,Y,Z --direction X,Y,Z`: one ray through the media, as JSON.

use std::path::PathBuf;

use anyhow::Result;
use glam::DVec3;

/// A checked `trace` command line.
#[derive(Debug, Clone)]
pub struct TraceConfig {
    /// The scene file.
    pub scene: PathBuf,
    /// Where the ray starts.
    pub origin: DVec3,
    /// Its direction (normalized here).
    pub direction: DVec3,
}

/// Traces the ray and prints the JSON of DESIGN.md §5 on stdout.
///
/// # Errors
/// A scene error, or a medium that cannot be traced.
pub fn trace(cfg: &TraceConfig) -> Result<()> {
    anyhow::bail!("{}: trace is not available yet", cfg.scene.display())
}
