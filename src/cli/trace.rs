//! `metarender trace SCENE --origin X,Y,Z --direction X,Y,Z`: one ray through the scene, as JSON.
//!
//! Loads the scene as the renderer does (a `[camera]` is not needed) and follows the ray with
//! `metarender_media::trace::trace_among`: through the media by their own algorithms, and
//! against the scene's surfaces through the back-end, on straight segments and on every chord inside a
//! medium. Prints the JSON of DESIGN.md §5; a surface hit is a `hit` event naming its object.

use std::path::PathBuf;

use anyhow::{Context, Result};
use glam::DVec3;
use metarender_media::trace::{Surfaces, trace_among};

use crate::accel::{Accel, AccelKind, Ray, Target};
use crate::scene::Purpose;
use crate::scene::cache::MeshCache;
use crate::scene::overrides::Override;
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
    /// `--set KEY=VALUE` overrides.
    pub overrides: Vec<Override>,
}

/// Traces the ray and prints the JSON of DESIGN.md §5 on stdout.
///
/// # Errors
/// A scene error (located in the file), a medium that fails on this ray (naming the point), or
/// [`super::StdoutError`] when stdout cannot be written (a broken pipe is told apart).
pub fn trace(cfg: &TraceConfig) -> Result<()> {
    let (mut scene, _) = crate::scene::load_with(
        &cfg.scene,
        Purpose::Trace,
        &cfg.overrides,
        &mut MeshCache::default(),
    )?;
    if let Some(a) = cfg.accel {
        scene.settings.accel = a;
    }
    let world = World::build(scene).with_context(|| format!("{}", cfg.scene.display()))?;
    let mut surfaces = SceneSurfaces { world: &world };
    let result = trace_among(&world.scene.media, &mut surfaces, cfg.origin, cfg.direction)?;
    super::print(&serde_json::to_string(&result)?)?;
    Ok(())
}

/// The scene's surfaces, queried through the back-end (media excluded).
struct SceneSurfaces<'a> {
    world: &'a World,
}

impl Surfaces for SceneSurfaces<'_> {
    fn hit(&mut self, o: DVec3, d: DVec3, t_min: f64, t_max: f64) -> Option<(f64, String)> {
        let ray = Ray::new(o.as_vec3(), d.as_vec3()).segment(t_min as f32, t_max as f32);
        // Surfaces run no Rust callbacks that could panic but analytic spheres; a failed
        // query counts as no hit.
        let hit = self.world.accel.intersect_surfaces(&ray).ok()??;
        let Target::Surface(i) = hit.target else {
            return None;
        };
        let name = &self.world.scene.geometry.surfaces[i as usize].name;
        Some((f64::from(hit.t), name.clone()))
    }
}
