//! A scene description with its back-end and its media index built: what the integrators and
//! `trace` take.

use std::sync::Arc;

use glam::Vec3;

use crate::accel::{AccelKind, Accelerator, BuildError};
use crate::geometry::{Aabb, CustomPrimitives};
use crate::render::emission::SceneSphere;
use crate::render::light_sampler::LightSampler;
use crate::scene::SceneDesc;
use crate::transport::{MediaIndex, Tracer, Volumes};

/// A loaded scene and its acceleration structure.
pub struct World {
    /// The scene description.
    pub scene: SceneDesc,
    /// The back-end built over its surfaces and media.
    pub accel: Accelerator,
    /// Where the media are.
    pub media: MediaIndex,
    /// Per light, the surface that shows it (sphere and quad lights), if any.
    light_surfaces: Vec<Option<u32>>,
    /// A sphere around the surfaces and media (lights at infinity emit through it).
    pub sphere: SceneSphere,
    /// The lights by power: the one-light choice of next-event estimation past a few lights,
    /// and of photons (docs/design.md §3.7).
    pub light_sampler: LightSampler,
    /// Per material, whether it reads an image (only then is a hit's texture footprint
    /// worked out).
    textured: Vec<bool>,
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
    pub fn build_with(mut scene: SceneDesc, kind: AccelKind) -> Result<World, BuildError> {
        scene.geometry.bake_single_placements();
        let custom = (!scene.media.is_empty()).then(|| {
            Arc::new(Volumes {
                media: scene.media.clone(),
            }) as Arc<dyn CustomPrimitives>
        });
        let accel = Accelerator::build(kind, &scene.geometry, custom, scene.settings.bvh)?;
        Ok(World::new(scene, accel))
    }

    /// A world of `scene` and a back-end already built over its geometry and media.
    pub fn new(scene: SceneDesc, accel: Accelerator) -> World {
        let media = MediaIndex::new(scene.media.clone(), &scene.geometry);
        let sphere = scene_sphere(&scene);
        World {
            light_surfaces: light_surfaces(&scene),
            light_sampler: LightSampler::by_power(&scene.lights, &sphere),
            textured: textured(&scene),
            sphere,
            scene,
            accel,
            media,
        }
    }

    /// The same back-end with another description whose geometry and media are those it was
    /// built over (a batch job that moved the camera or changed a material), meshes placed
    /// once already moved into world space as [`World::build`] moves them
    /// ([`crate::geometry::SceneGeometry::bake_single_placements`]): the hits' barycentrics
    /// are read against the description's triangles, so an instance here where the back-end
    /// traced world-space triangles would shade other points than a `render` does.
    /// The lights are the new description's (a material made emissive adds some).
    pub fn with_scene(self, scene: SceneDesc) -> World {
        World {
            light_surfaces: light_surfaces(&scene),
            light_sampler: LightSampler::by_power(&scene.lights, &self.sphere),
            textured: textured(&scene),
            scene,
            ..self
        }
    }

    /// Whether the scene has any metamaterial volume.
    pub fn has_media(&self) -> bool {
        !self.media.is_empty()
    }

    /// A tracer over this world's surfaces and media.
    pub fn tracer(&self) -> Tracer<'_> {
        Tracer::new(&self.accel, &self.media, &self.scene.geometry)
    }

    /// Whether material `m` reads an image.
    pub fn is_textured(&self, m: u32) -> bool {
        self.textured.get(m as usize).copied().unwrap_or(false)
    }

    /// The surface that shows light `k` (an area light), if any.
    pub fn light_surface(&self, k: usize) -> Option<u32> {
        self.light_surfaces.get(k).copied().flatten()
    }
}

/// Per material of `scene`, whether it reads an image.
fn textured(scene: &SceneDesc) -> Vec<bool> {
    scene.materials.iter().map(|m| m.is_textured()).collect()
}

/// Per light of `scene`, the surface that shows it: sphere and quad lights have one (a shadow
/// ray leaves it out); a mesh triangle's light has none, its shadow ray stopping short of it.
fn light_surfaces(scene: &SceneDesc) -> Vec<Option<u32>> {
    let mut light_surfaces = vec![None; scene.lights.len()];
    for (i, s) in scene.geometry.surfaces.iter().enumerate() {
        if let Some(slot) = s.light.and_then(|k| light_surfaces.get_mut(k)) {
            *slot = u32::try_from(i).ok();
        }
    }
    light_surfaces
}

/// A sphere around the scene's surfaces and media (lights at infinity emit through it); the
/// unit sphere for a scene of neither.
fn scene_sphere(scene: &SceneDesc) -> SceneSphere {
    let g = &scene.geometry;
    let mut b = g
        .surfaces
        .iter()
        .fold(Aabb::EMPTY, |b, s| b.union(s.shape.bounds(&g.meshes)));
    for m in scene.media.iter() {
        let (lo, hi) = m.bounds();
        b = b.include(lo.as_vec3()).include(hi.as_vec3());
    }
    if !(b.min.is_finite() && b.max.is_finite()) {
        return SceneSphere {
            center: Vec3::ZERO,
            radius: 1.0,
        };
    }
    SceneSphere {
        center: 0.5 * (b.min + b.max),
        radius: (0.5 * (b.max - b.min).length()).max(1e-3),
    }
}
