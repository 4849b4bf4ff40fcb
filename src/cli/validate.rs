//! `metarender validate SCENE`: check a scene without rendering it.

use std::path::PathBuf;

use anyhow::Result;

use crate::limits;

/// A checked `validate` command line.
#[derive(Debug, Clone)]
pub struct ValidateConfig {
    /// The scene file.
    pub scene: PathBuf,
}

/// The scene has a problem: `validate` found it (STYLE §4: exit status 1, not 2).
///
/// `main` can tell it apart with `err.downcast_ref::<Invalid>()`.
#[derive(Debug, thiserror::Error)]
#[error(transparent)]
pub struct Invalid(#[from] pub crate::scene::file::SceneError);

/// Loads the scene and everything it refers to (meshes, images; media are checked with the
/// media crate) and checks that a render fits in memory, reporting the first problem, or the
/// memory estimate on success.
///
/// # Errors
/// [`Invalid`] for the first problem found, located in its file; other errors (Embree
/// cannot start) as they come.
pub fn validate(cfg: &ValidateConfig) -> Result<()> {
    let device = crate::accel::embree::Device::new()?;
    let world = crate::scene::load(&cfg.scene, &device).map_err(Invalid)?;
    let threads = limits::threads(world.settings.threads).0;
    let (estimate, limit) = limits::check_memory(&world, &cfg.scene, threads).map_err(Invalid)?;
    let available = limit.map_or(String::new(), |l| {
        format!(", {} available", limits::bytes(l))
    });
    super::note(&format!(
        "{}: ok ({} triangles, {} lights, {} materials; a render needs about {} of memory{available})",
        cfg.scene.display(),
        world.stats.triangles,
        world.lights.len(),
        world.materials.len().saturating_sub(2),
        limits::bytes(estimate.total()),
    ));
    Ok(())
}
