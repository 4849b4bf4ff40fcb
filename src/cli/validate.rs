//! `metarender validate SCENE`: check a scene without rendering it.

use std::path::PathBuf;

use anyhow::Result;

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
/// media crate), reporting the first problem.
///
/// # Errors
/// [`Invalid`] for the first problem found, located in its file; other errors (Embree
/// cannot start) as they come.
pub fn validate(cfg: &ValidateConfig) -> Result<()> {
    let device = crate::accel::embree::Device::new()?;
    let world = crate::scene::load(&cfg.scene, &device).map_err(Invalid)?;
    eprintln!(
        "{}: ok ({} triangles, {} lights, {} materials)",
        cfg.scene.display(),
        world.stats.triangles,
        world.lights.len(),
        world.materials.len().saturating_sub(2)
    );
    Ok(())
}
