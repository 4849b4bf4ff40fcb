//! `metarender validate SCENE`: check a scene without rendering it.

use std::path::PathBuf;

use anyhow::{Context, Result};

use crate::scene::Purpose;
use crate::world::World;

/// A checked `validate` command line.
#[derive(Debug, Clone)]
pub struct ValidateConfig {
    /// The scene file.
    pub scene: PathBuf,
    /// Overrides `render.accel`: the back-end that must accept the scene.
    pub accel: Option<crate::accel::AccelKind>,
}

/// The scene has a problem: `validate` found it (STYLE §4: exit status 1, not 2).
///
/// `main` can tell it apart with `err.downcast_ref::<Invalid>()`.
#[derive(Debug, thiserror::Error)]
#[error(transparent)]
pub struct Invalid(#[from] pub crate::scene::file::SceneError);

/// Loads the scene and everything it refers to (meshes, images; media are checked with the
/// media crate), and builds the back-end over it, reporting the first problem.
///
/// # Errors
/// [`Invalid`] for the first problem found, located in its file; other errors (the back-end
/// cannot start or rejects the geometry) as they come.
pub fn validate(cfg: &ValidateConfig) -> Result<()> {
    let mut scene = crate::scene::load(&cfg.scene, Purpose::Render).map_err(Invalid)?;
    if let Some(a) = cfg.accel {
        scene.settings.accel = a;
    }
    let world = World::build(scene).with_context(|| format!("{}", cfg.scene.display()))?;
    let s = &world.scene;
    eprintln!(
        "{}: ok ({} triangles, {} lights, {} materials)",
        cfg.scene.display(),
        s.geometry.triangles(),
        s.lights.len(),
        s.material_names.len()
    );
    Ok(())
}
