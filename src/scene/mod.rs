//! Scenes: loading a scene file into a back-end-neutral [`SceneDesc`].
//!
//! - [`file`]: the TOML format, with every error located at its line and column;
//! - [`settings`]: `[render]` and `[camera]`;
//! - [`materials`], [`lights`], [`objects`]: the tables of each kind;
//! - [`obj`], [`image`], [`transform`]: OBJ meshes, environment images, object transforms;
//! - [`desc`]: the description loading produces, which back-ends build from.
//!
//! Each OBJ file is loaded once into one [`crate::geometry::Mesh`]; every `mesh` object is a
//! surface that places it (so the Killeroo drawn twice is stored once).

pub mod check;
pub mod desc;
pub mod file;
pub mod image;
pub mod lights;
pub mod materials;
pub mod mtl;
pub mod obj;
pub mod objects;
pub mod settings;
pub mod transform;

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use toml::Spanned;
use toml::de::DeValue;

pub use desc::SceneDesc;
use file::{Locator, SceneError};
use materials::Materials;
pub use settings::{IntegratorKind, RenderSettings, SppmParams};

use crate::geometry::{SceneGeometry, Shape, Surface};
use crate::render::light::Light;
use metarender_media::medium::Medium;

/// What a scene is loaded for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Purpose {
    /// Rendering: the scene needs a `[camera]`.
    Render,
    /// Tracing single rays: a missing `[camera]` is replaced by a default one.
    Trace,
}

/// Loads a scene file and everything it refers to, for `purpose`.
///
/// # Errors
/// [`SceneError`] naming the file, line and column of the first problem.
pub fn load(path: &Path, purpose: Purpose) -> Result<SceneDesc, SceneError> {
    let (file, text) = file::parse(path)?;
    let loc = Locator { path, text: &text };
    let settings = settings::settings(&loc, &file.render)?;
    let camera = match (&file.camera, purpose) {
        (None, Purpose::Trace) => settings::default_camera(),
        (cam, _) => settings::camera(&loc, cam.as_ref(), &settings)?,
    };
    let mut loader = Loader {
        loc: &loc,
        dir: path
            .parent()
            .map_or_else(|| PathBuf::from("."), Path::to_path_buf),
        materials: Materials::default(),
        lights: Vec::new(),
        geometry: SceneGeometry::default(),
        media: Vec::new(),
        meshes: HashMap::new(),
        inputs: vec![path.to_owned()],
    };
    for (kind, value) in loc.tables("materials")? {
        loader.material(&kind, &value)?;
    }
    for (i, (kind, value)) in loc.tables("lights")?.into_iter().enumerate() {
        let name = object_name(&value, || format!("light #{i}"));
        loader.light(&kind, &value, name)?;
    }
    for (i, (kind, value)) in loc.objects()?.into_iter().enumerate() {
        let name = object_name(&value, || format!("{kind} #{i}"));
        loader.object(&kind, &value, name)?;
    }
    let Loader {
        materials,
        lights,
        geometry,
        media,
        inputs,
        ..
    } = loader;
    let infinite_lights = (0..lights.len())
        .filter(|&i| lights[i].is_infinite())
        .collect();
    Ok(SceneDesc {
        geometry,
        media: media.into(),
        material_names: materials.names(),
        materials: materials.list,
        lights,
        infinite_lights,
        camera,
        settings,
        inputs,
    })
}

/// A table's `name` key, else `fallback()`.
fn object_name(table: &Spanned<DeValue<'_>>, fallback: impl Fn() -> String) -> String {
    let name = table
        .get_ref()
        .get("name")
        .and_then(|v| v.get_ref().as_str());
    name.map_or_else(fallback, str::to_owned)
}

/// Loading state: what the tables read so far have added.
struct Loader<'a> {
    loc: &'a Locator<'a>,
    /// The scene file's directory, against which its paths are resolved.
    dir: PathBuf,
    materials: Materials,
    lights: Vec<Light>,
    geometry: SceneGeometry,
    /// The `type = "medium"` objects, in file order.
    media: Vec<Medium>,
    /// Mesh files already loaded: (canonical path, flat) → index in `geometry.meshes`.
    meshes: HashMap<(PathBuf, bool), usize>,
    /// The files read so far.
    inputs: Vec<PathBuf>,
}

impl Loader<'_> {
    /// Adds a surface.
    fn add_surface(
        &mut self,
        shape: Shape,
        material: Option<u32>,
        light: Option<usize>,
        name: String,
    ) {
        self.geometry.surfaces.push(Surface {
            shape,
            material,
            light,
            name,
        });
    }
}
