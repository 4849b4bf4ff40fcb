//! The translation of a glTF document into the TOML scene format (`docs/scene-format.md`,
//! "glTF 2.0 scenes"): a `pbr` material per glTF material, a `mesh` object per primitive of
//! each mesh the scene uses (with an `instances` list where several nodes place it), the first
//! perspective camera (or a view of the whole scene), and `KHR_lights_punctual` lights.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use glam::{DMat4, DVec3};
use gltf::khr_lights_punctual::Kind;

use super::document::Document;
use super::meshes::{self, NotWritten};
use super::nodes::{self, Placed};
use super::{images, materials};
use crate::scene::error::SceneError;
use crate::scene::translated::{Source, Table, Translated, matrix, num, string, vec3};

/// The extensions the translation reads.
pub const SUPPORTED: [&str; 5] = [
    "KHR_lights_punctual",
    "KHR_materials_emissive_strength",
    "KHR_texture_transform",
    "KHR_materials_transmission",
    "KHR_materials_ior",
];

/// The image height of a translated scene; the width follows the camera's aspect ratio (16:9
/// without one).
const HEIGHT: u32 = 720;

/// The vertical field of view of the view made when the file has no perspective camera.
const DEFAULT_FOV: f64 = 40.0;

/// Translates the glTF document `doc`.
///
/// # Errors
/// [`SceneError`] for a malformed mesh (an accessor of the wrong type or outside its buffer,
/// an index out of range), a node hierarchy with a cycle, or a file that cannot be written.
pub fn translate(doc: &Document) -> Result<Translated, SceneError> {
    let path = &doc.path;
    let fail = |m: String| SceneError {
        path: path.clone(),
        position: None,
        message: m,
    };
    let source = |what: String| Source {
        file: path.clone(),
        position: None,
        what,
    };
    let mut warnings = Vec::new();
    for e in doc.gltf.extensions_used() {
        if !SUPPORTED.contains(&e) {
            warnings.push(format!("extensionsUsed: {e} is not supported: skipped"));
        }
    }
    let animations = doc.gltf.animations().len();
    if animations > 0 {
        warnings.push(format!(
            "{animations} animation(s) skipped: the scene is rendered at rest"
        ));
    }
    let placed = nodes::placed(&doc.gltf, &mut warnings).map_err(fail)?;
    let images = images::files(doc).map_err(fail)?;
    let names = materials::names(&doc.gltf);
    let mut material_tables = Vec::new();
    let mut uv_sets = Vec::new();
    for (m, name) in doc.gltf.materials().zip(&names) {
        let t = materials::translate(&m, name, &images, &mut warnings);
        material_tables.push(Table::new(t.table, source(t.what)));
        uv_sets.push(t.uv_set);
    }
    // Each mesh with the world transforms of the nodes that place it.
    let mut uses: BTreeMap<usize, Vec<DMat4>> = BTreeMap::new();
    for p in &placed {
        let Some(mesh) = p.node.mesh() else { continue };
        let at = format!("nodes[{}]", p.node.index());
        if p.node.skin().is_some() {
            warnings.push(format!(
                "{at}: skin skipped: the mesh is drawn at the node, unposed"
            ));
        }
        if p.world.determinant().abs() < 1e-300 || !p.world.is_finite() {
            warnings.push(format!(
                "{at}: a singular or non-finite transform: mesh skipped"
            ));
            continue;
        }
        uses.entry(mesh.index()).or_default().push(p.world);
    }
    let mut objects = Vec::new();
    let mut lo = DVec3::splat(f64::INFINITY);
    let mut hi = -lo;
    let mut default_material = false;
    for (&index, at) in &uses {
        let Some(mesh) = doc.gltf.meshes().nth(index) else {
            continue;
        };
        let mesh_at = format!("meshes[{index}]");
        if mesh.primitives().any(|p| p.morph_targets().len() > 0) {
            warnings.push(format!(
                "{mesh_at}: morph targets skipped: the base shape is drawn"
            ));
        }
        for prim in mesh.primitives() {
            let prim_at = format!("{mesh_at}.primitives[{}]", prim.index());
            if prim.get(&gltf::Semantic::Colors(0)).is_some() {
                warnings.push(format!("{prim_at}: COLOR_0 (vertex colours) skipped"));
            }
            let material = prim.material().index();
            let uv_set = material.map_or(0, |m| uv_sets[m]);
            let written = match meshes::write(doc, &mesh, &prim, uv_set) {
                Ok(w) => w,
                Err(NotWritten::Skipped(w)) => {
                    warnings.push(w);
                    continue;
                }
                Err(NotWritten::Error(e)) => return Err(fail(e)),
            };
            let name = match material {
                Some(m) => names[m].clone(),
                None => {
                    default_material = true;
                    materials::DEFAULT.to_owned()
                }
            };
            let mut t = format!(
                "type = \"mesh\"\nname = {}\nfile = {}\nmaterial = {}\n",
                string(&format!("{} {prim_at}", mesh.name().unwrap_or("mesh"))),
                string(&written.file.to_string_lossy()),
                string(&name)
            );
            if !written.normals {
                t.push_str("shading = \"flat\"\n");
            }
            match at.as_slice() {
                [one] => {
                    let _ = writeln!(t, "transform = [{}]", matrix(*one));
                }
                many => {
                    let list: Vec<String> =
                        many.iter().map(|m| format!("[{}]", matrix(*m))).collect();
                    let _ = writeln!(t, "instances = [{}]", list.join(", "));
                }
            }
            for m in at {
                for c in corners(written.bounds) {
                    let p = m.transform_point3(c);
                    lo = lo.min(p);
                    hi = hi.max(p);
                }
            }
            objects.push(Table::new(t, source(prim_at)));
        }
    }
    if default_material {
        material_tables.push(Table::new(
            materials::default_table(),
            source("glTF's default material".into()),
        ));
    }
    let lights = lights(path, &placed, &mut warnings);
    let (camera, aspect, view) = camera(&placed, (lo, hi), &mut warnings);
    let width = (f64::from(HEIGHT) * aspect).round().max(1.0) as u32;
    let size = source(format!(
        "the image size (height {HEIGHT}, the aspect ratio of {view})"
    ));
    let render = vec![
        ("width".to_owned(), width.to_string(), size.clone()),
        ("height".to_owned(), HEIGHT.to_string(), size),
    ];
    let view = source(view);
    let camera = camera
        .into_iter()
        .map(|(k, v)| (k, v, view.clone()))
        .collect();
    let file = path.display().to_string();
    let warnings = warnings
        .into_iter()
        .map(|w| format!("{file}: {w}"))
        .collect();
    Ok(Translated::new(
        "Translated from glTF 2.0 by metarender (src/scene/gltf).",
        render,
        camera,
        [&material_tables, &lights, &objects],
        warnings,
    ))
}

/// The eight corners of the box `(lo, hi)`.
fn corners((lo, hi): (DVec3, DVec3)) -> [DVec3; 8] {
    std::array::from_fn(|i| {
        DVec3::new(
            if i & 1 == 0 { lo.x } else { hi.x },
            if i & 2 == 0 { lo.y } else { hi.y },
            if i & 4 == 0 { lo.z } else { hi.z },
        )
    })
}

/// `[camera]` keys, the aspect ratio and what they came from: the first node with a
/// perspective camera (glTF cameras look along their −z with +y up), else a view along −z of
/// the whole scene's bounds `(lo, hi)` (its bounding sphere filling the vertical field of view
/// of 40°).
fn camera(
    placed: &[Placed<'_>],
    (lo, hi): (DVec3, DVec3),
    warnings: &mut Vec<String>,
) -> (Vec<(String, String)>, f64, String) {
    let mut found = None;
    for p in placed {
        let Some(c) = p.node.camera() else { continue };
        match c.projection() {
            gltf::camera::Projection::Perspective(q) if found.is_none() => {
                let at = format!("nodes[{}]: camera {}", p.node.index(), c.index());
                found = Some((
                    p.world,
                    f64::from(q.yfov()).to_degrees(),
                    q.aspect_ratio(),
                    at,
                ));
            }
            gltf::camera::Projection::Perspective(_) => {
                warnings.push(format!(
                    "nodes[{}]: camera skipped (the first perspective camera is used)",
                    p.node.index()
                ));
            }
            gltf::camera::Projection::Orthographic(_) => {
                warnings.push(format!(
                    "nodes[{}]: orthographic camera skipped (only perspective cameras are read)",
                    p.node.index()
                ));
            }
        }
    }
    let keys = |eye: DVec3, at: DVec3, up: DVec3, fov: f64| {
        vec![
            ("eye".to_owned(), vec3(eye)),
            ("look_at".to_owned(), vec3(at)),
            ("up".to_owned(), vec3(up)),
            ("fov".to_owned(), num(fov)),
        ]
    };
    match found {
        Some((m, fov, aspect, at)) => {
            let eye = m.transform_point3(DVec3::ZERO);
            let forward = m.transform_vector3(-DVec3::Z).normalize();
            let up = m.transform_vector3(DVec3::Y);
            let aspect = aspect.map_or(16.0 / 9.0, f64::from);
            (
                keys(eye, eye + forward, up, fov.clamp(1e-3, 179.0)),
                aspect,
                at,
            )
        }
        None => {
            let (center, radius) = if lo.cmple(hi).all() {
                ((lo + hi) / 2.0, ((hi - lo).length() / 2.0).max(1e-3))
            } else {
                (DVec3::ZERO, 1.0)
            };
            let distance = radius / (DEFAULT_FOV / 2.0).to_radians().sin();
            let eye = center + DVec3::Z * distance;
            (
                keys(eye, center, DVec3::Y, DEFAULT_FOV),
                16.0 / 9.0,
                "the view of the whole scene (no perspective camera)".into(),
            )
        }
    }
}

/// `[[lights]]` tables of the `KHR_lights_punctual` lights the nodes of the file `path` place.
/// glTF's photometric intensities (candela for point and spot lights, lux for directional
/// ones) are read as this format's radiometric ones (W/sr, W/m²) without a factor.
fn lights(path: &Path, placed: &[Placed<'_>], warnings: &mut Vec<String>) -> Vec<Table> {
    let mut out = Vec::new();
    for p in placed {
        let Some(l) = p.node.light() else { continue };
        let at = format!("nodes[{}]: light {}", p.node.index(), l.index());
        let colour = DVec3::from(l.color().map(f64::from)) * f64::from(l.intensity());
        let position = p.world.transform_point3(DVec3::ZERO);
        let axis = p.world.transform_vector3(-DVec3::Z);
        if l.range().is_some() {
            warnings.push(format!(
                "{at}: range skipped (the light falls off as 1/d² everywhere)"
            ));
        }
        let table = match l.kind() {
            Kind::Point => format!(
                "type = \"point\"\nposition = {}\nintensity = {}\n",
                vec3(position),
                vec3(colour)
            ),
            Kind::Spot {
                inner_cone_angle,
                outer_cone_angle,
            } => {
                let outer = f64::from(outer_cone_angle).to_degrees().clamp(1e-3, 180.0);
                let inner = f64::from(inner_cone_angle).to_degrees().clamp(0.0, outer);
                format!(
                    "type = \"spot\"\nposition = {}\nlook_at = {}\nintensity = {}\ncone_angle = {}\ncone_delta = {}\n",
                    vec3(position),
                    vec3(position + axis.normalize()),
                    vec3(colour),
                    num(outer),
                    num(outer - inner)
                )
            }
            Kind::Directional => format!(
                "type = \"distant\"\ndirection = {}\nirradiance = {}\n",
                vec3(axis),
                vec3(colour)
            ),
        };
        let source = Source {
            file: path.to_owned(),
            position: None,
            what: at,
        };
        out.push(Table::new(table, source));
    }
    out
}
