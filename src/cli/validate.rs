//! `metarender validate SCENE`: check a scene without rendering it.

use std::path::PathBuf;

use anyhow::Result;

/// A checked `validate` command line.
#[derive(Debug, Clone)]
pub struct ValidateConfig {
    /// The scene file.
    pub scene: PathBuf,
}

/// Loads the scene and everything it refers to, reporting the first problem.
///
/// # Errors
/// The first problem found, located in its file.
pub fn validate(cfg: &ValidateConfig) -> Result<()> {
    let device = crate::accel::embree::Device::new()?;
    let world = crate::scene::load(&cfg.scene, &device)?;
    eprintln!(
        "{}: ok ({} triangles)",
        cfg.scene.display(),
        world.stats.triangles
    );
    Ok(())
}
