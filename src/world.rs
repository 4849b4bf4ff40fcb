//! A scene description with its back-end built: what the integrators and `trace` take.

use std::sync::Arc;

use crate::accel::{AccelKind, Accelerator, BuildError, CustomPrimitives, Hit, Ray};
use crate::geometry::SurfaceInteraction;
use crate::media_bridge::Volumes;
use crate::scene::SceneDesc;

/// A loaded scene and its acceleration structure.
pub struct World {
    /// The scene description.
    pub scene: SceneDesc,
    /// The back-end built over its surfaces and media.
    pub accel: Accelerator,
}

impl World {
    /// Builds the back-end that `scene.settings.accel` names over the scene's surfaces, with the
    /// media as its custom primitives.
    ///
    /// # Errors
    /// [`BuildError`] when the back-end cannot start or rejects the geometry.
    pub fn build(scene: SceneDesc) -> Result<World, BuildError> {
        let kind = scene.settings.accel;
        World::build_with(scene, kind)
    }

    /// [`World::build`] with the back-end `kind`.
    ///
    /// # Errors
    /// As [`World::build`].
    pub fn build_with(scene: SceneDesc, kind: AccelKind) -> Result<World, BuildError> {
        let custom = (!scene.media.is_empty()).then(|| {
            Arc::new(Volumes {
                media: scene.media.clone(),
            }) as Arc<dyn CustomPrimitives>
        });
        let accel = Accelerator::build(kind, &scene.geometry, custom, scene.settings.bvh)?;
        Ok(World { scene, accel })
    }

    /// Whether the scene has any metamaterial volume.
    pub fn has_media(&self) -> bool {
        !self.scene.media.is_empty()
    }

    /// The interaction of `ray` with surface `surface` at `hit`.
    pub fn interaction(&self, surface: u32, ray: &Ray, hit: &Hit) -> SurfaceInteraction {
        self.scene.geometry.interaction(surface, ray, hit)
    }
}
