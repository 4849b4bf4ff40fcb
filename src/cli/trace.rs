//! `metarender trace SCENE --origin X,Y,Z --direction X,Y,Z`: one ray through the scene, as JSON.
//!
//! Loads the scene as the renderer does (a `[camera]` is not needed) and follows the ray with
//! the renderer's own [`Tracer`], listening with an [`EventLog`]: the same straight segments,
//! crossings, closed forms, offsets and limits as `render` (docs/design.md §7), through the
//! media by their own algorithms and against the scene's surfaces through the back-end. Prints
//! the JSON of docs/design.md §5; a surface hit is a `hit` event naming its object.

use std::path::PathBuf;

use anyhow::{Context, Result};
use glam::DVec3;
use metarender_media::medium::Medium;

use crate::accel::AccelKind;
use crate::scene::Purpose;
use crate::scene::cache::MeshCache;
use crate::scene::overrides::Override;
use crate::transport::{EventLog, Tracer};
use crate::world::World;

/// A checked `trace` command line.
#[derive(Debug, Clone)]
pub struct TraceConfig {
    /// The scene file.
    pub scene: PathBuf,
    /// Where the ray starts.
    pub origin: DVec3,
    /// Its direction (normalized by the tracer).
    pub direction: DVec3,
    /// Overrides `render.accel`.
    pub accel: Option<AccelKind>,
    /// Give the media the tolerances `render` gives them (from the camera's pixel footprint)
    /// instead of trace's own, tighter ones.
    pub as_rendered: bool,
    /// `--set KEY=VALUE` overrides.
    pub overrides: Vec<Override>,
}

/// Traces the ray and prints the JSON of docs/design.md §5 on stdout.
///
/// # Errors
/// A scene error (located in the file), a direction that is zero or not finite, a medium that
/// fails on this ray (naming the point), or [`crate::util::stdio::StdoutError`] when stdout
/// cannot be written (a broken pipe is told apart).
pub fn trace(cfg: &TraceConfig) -> Result<()> {
    let dir = cfg
        .direction
        .try_normalize()
        .filter(|d| d.is_finite())
        .context("trace: direction must be a nonzero finite vector")?;
    let (mut scene, _) = crate::scene::load_with(
        &cfg.scene,
        Purpose::Trace,
        &cfg.overrides,
        &mut MeshCache::default(),
    )?;
    scene.print_warnings();
    if let Some(a) = cfg.accel {
        scene.settings.accel = a;
    }
    if cfg.as_rendered {
        scene.prepare_for_rendering();
    }
    // The same media, writing down their events and path.
    scene.media = scene.media.iter().map(Medium::recording).collect();
    let world = World::build(scene).with_context(|| format!("{}", cfg.scene.display()))?;
    let log = EventLog::new(&world.scene.geometry.surfaces, cfg.origin, dir);
    let mut tracer = Tracer::recording(&world.accel, &world.media, &world.scene.geometry, log);
    tracer.trace_line(cfg.origin, dir)?;
    let result = tracer.into_recorder().result();
    crate::util::stdio::print(&serde_json::to_string(&result)?)?;
    Ok(())
}
