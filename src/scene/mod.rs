//! Scenes: loading a scene file into a back-end-neutral [`SceneDesc`].
//!
//! - [`file`]: the TOML format's top level, and reading it;
//! - [`locator`]: errors located at their line and column, and the arrays of tables read by
//!   `type`;
//! - [`settings`]: `[render]` and `[camera]`;
//! - [`materials`], [`lights`], [`objects`]: the tables of each kind; [`pbr_material`] the
//!   `pbr` materials, [`mtl_material`] those of MTL files, both onto [`textured`]'s model;
//! - [`import`]: pbrt-v4 ([`pbrt`]) and glTF 2.0 ([`gltf`]) scenes translated into the TOML
//!   format ([`translated`]), and [`base`]: a TOML scene built on one;
//! - [`emitters`]: the triangles of emissive meshes, made lights;
//! - [`mesh_file`], [`image`], [`transform`]: OBJ and PLY meshes (through `metarender-meshio`),
//!   environment images, object transforms;
//! - [`desc`]: the description loading produces, which back-ends build from.
//!
//! Each table's section (the struct serde reads it into) sits in the module that checks it.
//!
//! Each mesh file is loaded once (per shading, subdivision level and BVH flavour) into one
//! [`crate::geometry::Mesh`]; every `mesh` object, and each of its `instances`, is a surface
//! that places it (so the Killeroo drawn twice is stored once).

pub mod base;
pub mod cache;
pub mod check;
pub mod desc;
pub mod emitters;
pub mod error;
pub mod file;
pub mod gltf;
pub mod image;
pub mod import;
pub mod lights;
pub mod locator;
pub mod materials;
pub mod mesh_file;
pub mod mtl_material;
pub mod objects;
pub mod overrides;
pub mod pbr_material;
pub mod pbrt;
pub mod settings;
pub mod surface_maps;
pub mod textured;
pub mod transform;
pub mod translated;

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use toml::Spanned;
use toml::de::DeValue;

use cache::MeshCache;
pub use desc::SceneDesc;
use error::SceneError;
use locator::Locator;
use materials::Materials;
use overrides::{Override, Resolved};
pub use settings::{IntegratorKind, RenderSettings, SppmParams};

use crate::geometry::{BvhFlavor, SceneGeometry, Shape, Surface};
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
    load_with(path, purpose, &[], &mut MeshCache::default()).map(|(desc, _)| desc)
}

/// [`load`] with `overrides` applied to the file first, taking meshes from `cache` (and
/// adding those it reads); also returns the resolved text, whose hash outputs record.
///
/// # Errors
/// As [`load`]; a problem in an override's value names the override.
pub fn load_with(
    path: &Path,
    purpose: Purpose,
    overrides: &[Override],
    cache: &mut MeshCache,
) -> Result<(SceneDesc, Resolved), SceneError> {
    let (file, source, import_warnings) = file::parse(path, overrides)?;
    let loc = Locator {
        path,
        source: &source,
    };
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
        media_spans: Vec::new(),
        meshes: HashMap::new(),
        cache,
        inputs: vec![path.to_owned()],
        warnings: import_warnings,
    };
    for (kind, value) in loc.tables("materials", materials::KINDS)? {
        loader.material(&kind, &value)?;
    }
    for (i, (kind, value)) in loc.tables("lights", lights::KINDS)?.into_iter().enumerate() {
        let name = object_name(&value, || format!("light #{i}"));
        loader.light(&kind, &value, name)?;
    }
    for (i, (kind, value)) in loc
        .tables("objects", objects::KINDS)?
        .into_iter()
        .enumerate()
    {
        let name = object_name(&value, || format!("{kind} #{i}"));
        loader.object(&kind, &value, name)?;
    }
    loader.check_media_overlap()?;
    let Loader {
        materials,
        mut lights,
        mut geometry,
        media,
        inputs,
        warnings,
        ..
    } = loader;
    emitters::add_mesh_emitters(&mut geometry, &materials.list, &mut lights);
    let mut settings = settings;
    if settings.bvh_auto {
        settings.bvh = BvhFlavor::auto(geometry.unique_triangles());
    }
    let infinite_lights = (0..lights.len())
        .filter(|&i| lights[i].is_infinite())
        .collect();
    let desc = SceneDesc {
        geometry,
        media: media.into(),
        material_names: materials.names(),
        materials: materials.list,
        lights,
        infinite_lights,
        camera,
        settings,
        inputs,
        warnings,
    };
    Ok((desc, source))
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
    /// Where each medium's table stands in the file.
    media_spans: Vec<std::ops::Range<usize>>,
    /// Meshes already loaded, by key and the object's own material → index in
    /// `geometry.meshes`.
    meshes: HashMap<(cache::MeshKey, Option<u32>), usize>,
    /// Meshes read by earlier loads.
    cache: &'a mut MeshCache,
    /// The files read so far.
    inputs: Vec<PathBuf>,
    /// Located warnings: what was read otherwise than written, and lost nothing else.
    warnings: Vec<String>,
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
            triangle_lights: None,
            name,
        });
    }
}
