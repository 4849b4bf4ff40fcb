//! A scene description with its back-end built: what the integrators and `trace` take.

use std::sync::Arc;

use glam::{DVec3, Vec3};

use crate::accel::{Aabb, AccelKind, Accelerator, BuildError, CustomPrimitives, Hit, Ray};
use crate::geometry::SurfaceInteraction;
use crate::geometry::ball_grid::BallGrid;
use crate::media_bridge::{Volumes, medium_ball, surfaces_near};
use crate::scene::SceneDesc;

/// Most media [`World::segment_may_meet_media`] tests one by one.
const MEDIA_SCANNED: usize = 64;

/// A loaded scene and its acceleration structure.
pub struct World {
    /// The scene description.
    pub scene: SceneDesc,
    /// The back-end built over its surfaces and media.
    pub accel: Accelerator,
    /// The media's bounding balls, for finding the medium a point is in.
    media_grid: BallGrid,
    /// Per medium, its bounding ball (centre, radius) in f32, the radius grown to cover the
    /// rounding of [`World::segment_may_meet_media`]'s f32 arithmetic.
    media_balls: Vec<(Vec3, f32)>,
    /// Per medium, the boxes of the surfaces that may meet its domain.
    media_surfaces: Vec<Box<[Aabb]>>,
    /// Per light, the surface that shows it (area lights), if any.
    light_surfaces: Vec<Option<u32>>,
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
        let balls: Vec<_> = scene.media.iter().map(medium_ball).collect();
        let media_balls = balls
            .iter()
            .map(|&(c, r)| (c.as_vec3(), (r * (1.0 + 1e-4)) as f32))
            .collect();
        let media_grid = BallGrid::new(balls);
        let media_surfaces = surfaces_near(&scene.media, &scene.geometry);
        let mut light_surfaces = vec![None; scene.lights.len()];
        for (i, s) in scene.geometry.surfaces.iter().enumerate() {
            if let Some(slot) = s.light.and_then(|k| light_surfaces.get_mut(k)) {
                *slot = u32::try_from(i).ok();
            }
        }
        World {
            scene,
            accel,
            media_grid,
            media_balls,
            media_surfaces,
            light_surfaces,
        }
    }

    /// The same back-end with another description whose geometry and media are those it was
    /// built over (a batch job that moved the camera or changed a material). Whether
    /// [`World::build`] moved a mesh into world space does not matter: the hits are the same.
    pub fn with_scene(self, scene: SceneDesc) -> World {
        World { scene, ..self }
    }

    /// Whether the scene has any metamaterial volume.
    pub fn has_media(&self) -> bool {
        !self.scene.media.is_empty()
    }

    /// The index of the medium whose domain Ω contains `p`, if any (media do not overlap).
    pub fn medium_containing(&self, p: DVec3) -> Option<usize> {
        self.media_grid
            .candidates(p)
            .iter()
            .map(|&i| i as usize)
            .find(|&i| self.scene.media[i].contains(p))
    }

    /// Whether the segment of `ray` may pass through a medium's bounding ball (true when there
    /// are too many media to ask each: more than [`MEDIA_SCANNED`]).
    pub fn segment_may_meet_media(&self, ray: &Ray) -> bool {
        if self.scene.media.len() > MEDIA_SCANNED {
            return true;
        }
        let (o, d) = (ray.origin, ray.dir);
        let scale = o.abs().max_element();
        self.media_balls.iter().any(|&(c, r)| {
            // The closest point of the segment to the centre, within the ball grown by what
            // f32 rounding of these coordinates can shift it.
            let t = ((c - o).dot(d) / d.length_squared()).clamp(ray.t_min, ray.t_max);
            let slack = 1e-5 * (r + scale + c.abs().max_element() + t.abs());
            (o + d * t).distance_squared(c) <= (r + slack) * (r + slack)
        })
    }

    /// The boxes of the surfaces that may meet medium `i`'s domain (empty: none does, and rays
    /// cross it without chord queries).
    pub fn surfaces_near(&self, i: usize) -> &[Aabb] {
        &self.media_surfaces[i]
    }

    /// The surface that shows light `k` (an area light), if any.
    pub fn light_surface(&self, k: usize) -> Option<u32> {
        self.light_surfaces.get(k).copied().flatten()
    }

    /// The interaction of `ray` with surface `surface` at `hit`.
    pub fn interaction(&self, surface: u32, ray: &Ray, hit: &Hit) -> SurfaceInteraction {
        self.scene.geometry.interaction(surface, ray, hit)
    }
}
