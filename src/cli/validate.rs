//! `metarender validate SCENE`: check a scene without rendering it.

use std::path::PathBuf;

use anyhow::{Context, Result};

use crate::budget;
use crate::scene::Purpose;
use crate::scene::cache::MeshCache;
use crate::scene::overrides::Override;
use crate::world::World;

/// A checked `validate` command line.
#[derive(Debug, Clone)]
pub struct ValidateConfig {
    /// The scene file.
    pub scene: PathBuf,
    /// Overrides `render.accel`: the back-end that must accept the scene.
    pub accel: Option<crate::accel::AccelKind>,
    /// `--set KEY=VALUE` overrides.
    pub overrides: Vec<Override>,
    /// Print the `--stats` line (memory per unique triangle, times) after the verdict.
    pub stats: bool,
}

/// The scene has a problem: `validate` found it (STYLE §4: exit status 1, not 2).
///
/// `main` can tell it apart with `err.downcast_ref::<Invalid>()`.
#[derive(Debug, thiserror::Error)]
#[error(transparent)]
pub struct Invalid(#[from] pub crate::scene::error::SceneError);

/// Loads the scene and everything it refers to (meshes, images; media are checked with the
/// media crate) and checks that a render fits in memory, reporting the first problem, or the
/// memory estimate on success.
///
/// # Errors
/// [`Invalid`] for the first problem found, located in its file; other errors (the back-end
/// cannot start or rejects the geometry) as they come.
pub fn validate(cfg: &ValidateConfig) -> Result<()> {
    let started = std::time::Instant::now();
    let (mut scene, _) = crate::scene::load_with(
        &cfg.scene,
        Purpose::Render,
        &cfg.overrides,
        &mut MeshCache::default(),
    )
    .map_err(Invalid)?;
    let loaded = started.elapsed();
    scene.print_warnings();
    if let Some(a) = cfg.accel {
        scene.settings.accel = a;
    }
    let threads = budget::threads(scene.settings.threads).0;
    let (estimate, limit) = budget::check_memory(&scene, &cfg.scene, threads).map_err(Invalid)?;
    let world = World::build(scene).with_context(|| format!("{}", cfg.scene.display()))?;
    let s = &world.scene;
    let available = limit.map_or(String::new(), |l| {
        format!(", {} available", crate::util::sys::bytes(l))
    });
    crate::util::stdio::note(&format!(
        "{}: ok ({} triangles, {} lights, {} materials; a render needs about {} of memory{available})",
        cfg.scene.display(),
        s.geometry.triangles(),
        s.lights.len(),
        s.material_names.len(),
        crate::util::sys::bytes(estimate.total()),
    ));
    if cfg.stats {
        crate::util::stdio::note(&super::stats::line(&world, loaded));
    }
    Ok(())
}
