//! The back-end-neutral scene description: what loading a scene file produces, and all that a
//! back-end and the renderer need (as pbrt-v4's `BasicScene`).

use std::sync::Arc;

use metarender_media::medium::Medium;

use super::settings::RenderSettings;
use crate::geometry::SceneGeometry;
use crate::render::camera::Camera;
use crate::render::light::Light;
use crate::render::material::Material;

/// A loaded scene, as plain data.
pub struct SceneDesc {
    /// The meshes and the surfaces that place them: what the back-ends build.
    pub geometry: SceneGeometry,
    /// The metamaterial volumes, in file order (the back-ends' custom primitives).
    pub media: Arc<[Medium]>,
    /// Materials by index (surfaces and mesh triangles refer to them by index).
    pub materials: Vec<Material>,
    /// The names of the scene file's `[[materials]]`, in the order they were defined (MTL
    /// colours and the defaults the loader adds have none).
    pub material_names: Vec<String>,
    /// All lights.
    pub lights: Vec<Light>,
    /// Indices of the lights escaping rays see.
    pub infinite_lights: Vec<usize>,
    /// The camera.
    pub camera: Camera,
    /// Settings from `[render]`.
    pub settings: RenderSettings,
    /// Every file the scene was read from: the scene file, meshes, MTL files, images (an
    /// output may be none of them).
    pub inputs: Vec<std::path::PathBuf>,
    /// Located warnings of the load (an MTL value out of range, a missing texture), one line
    /// each, for the command to print.
    pub warnings: Vec<String>,
}

impl SceneDesc {
    /// The bytes of the texture images its materials read (each image once).
    pub fn texture_bytes(&self) -> usize {
        let mut seen = std::collections::HashSet::new();
        self.materials
            .iter()
            .flat_map(Material::images)
            .filter(|m| seen.insert(std::sync::Arc::as_ptr(&m.texture)))
            .map(|m| m.texture.bytes())
            .sum()
    }

    /// Prints each of the load's warnings on stderr, one line each (`warning: …`).
    pub fn print_warnings(&self) {
        for w in &self.warnings {
            crate::util::stdio::note(&format!("warning: {}", crate::util::msg::one_line(w)));
        }
    }

    /// Readies the media for rendering an image (not for `trace`): geodesic tolerances come
    /// from the pixel footprint instead of `trace`'s ([`Medium::for_rendering`](metarender_media::medium::Medium::for_rendering)).
    pub fn prepare_for_rendering(&mut self) {
        let pixel = self.camera.pixel_angle(self.settings.height);
        self.media = self
            .media
            .iter()
            .map(|m| m.for_rendering(f64::from(pixel)))
            .collect();
    }
}
