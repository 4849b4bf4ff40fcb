//! `[[objects]]`: meshes from OBJ files, spheres, quads and metamaterial media.

use std::path::PathBuf;
use std::sync::Arc;

use glam::{Affine3A, Vec3};
use serde::Deserialize;
use toml::Spanned;
use toml::de::DeValue;

use metarender_meshio::NO_MATERIAL;
use metarender_texture::TextureCache;
use rayon::prelude::*;

use super::cache::{CachedMesh, MadeFor, MeshKey};
use super::error::SceneError;
use super::locator::Locator;
use super::materials::Materials;
use super::mesh_file::{self, MeshFile};
use super::mtl_material::{self, Defined, MtlTextures};
use super::transform::TransformOp;
use super::{Loader, check, transform};
use crate::geometry::BvhFlavor;
use crate::geometry::ball_grid::BallGrid;
use crate::geometry::cutout::AlphaMask;
use crate::geometry::{Mesh, MeshMaterials, OctNormal, Shape, TriangleMesh};
use crate::render::cutout::MaterialCutout;
use crate::render::light::Light;
use metarender_media::medium::Medium;
use metarender_media::spec::MediumSpec;

/// The most copies one surface's `instances` may make.
pub const MAX_INSTANCES: u64 = 1 << 24;

/// The known `type`s of `[[objects]]`.
pub const KINDS: &str = "mesh, sphere, quad, medium";

impl Loader<'_> {
    /// Reads one `[[objects]]` table, naming what it adds `name`.
    pub(super) fn object(
        &mut self,
        kind: &str,
        value: &Spanned<DeValue<'_>>,
        name: String,
    ) -> Result<(), SceneError> {
        let loc = self.loc;
        match kind {
            "mesh" => {
                let m: MeshObject = loc.object(value)?;
                let material = match &m.material {
                    Some(name) => Some(self.lookup(Some(name))?),
                    None => None,
                };
                let flat = match m.shading.get_ref().as_str() {
                    "smooth" => false,
                    "flat" => true,
                    other => {
                        return Err(loc.error(
                            m.shading.span(),
                            format!("unknown shading {other:?} (known: smooth, flat)"),
                        ));
                    }
                };
                let bvh = match &m.bvh {
                    Some(b) => Some(
                        b.get_ref()
                            .parse::<BvhFlavor>()
                            .map_err(|e| loc.error(b.span(), e))?,
                    ),
                    None => None,
                };
                let world_from_object = match &m.transform {
                    Some(t) => transform::compose(t.get_ref())
                        .map_err(|e| loc.error(t.span(), e.to_string()))?,
                    None => Affine3A::IDENTITY,
                };
                let placements = match &m.instances {
                    Some(i) => instances(i.get_ref())
                        .map_err(|e| loc.error(i.span(), format!("instances: {e}")))?,
                    None => vec![Affine3A::IDENTITY],
                };
                let key = MeshKey {
                    path: self.dir.join(m.file.get_ref()),
                    flat,
                    subdivide: m.subdivide.as_ref().map_or(0, |s| *s.get_ref()),
                    bvh,
                };
                let mesh = self.mesh(key, &m, material)?;
                // The placed mesh within the largest coordinate: its box's corners, placed.
                let local = self.geometry.meshes[mesh]
                    .triangles
                    .bounds(&Affine3A::IDENTITY);
                let empty = !local.min.cmple(local.max).all();
                for placement in placements.iter().filter(|_| !empty) {
                    let at = *placement * world_from_object;
                    let why = box_corners(local)
                        .map(|c| at.transform_point3(c))
                        .iter()
                        .flat_map(|c| c.to_array())
                        .find_map(check::out_of_range);
                    if let Some(why) = why {
                        let span = match (&m.instances, &m.transform) {
                            (Some(i), _) if placements.len() > 1 => i.span(),
                            (_, Some(t)) => t.span(),
                            _ => m.file.span(),
                        };
                        return Err(loc.error(span, format!("mesh: a vertex placed at {why}")));
                    }
                }
                let single = placements.len() == 1;
                for (i, placement) in placements.into_iter().enumerate() {
                    let name = if single {
                        name.clone()
                    } else {
                        format!("{name} [{i}]")
                    };
                    let shape = Shape::mesh(mesh, placement * world_from_object);
                    self.add_surface(shape, material, None, name);
                }
            }
            "sphere" => {
                let s: SphereObject = loc.object(value)?;
                let center = check::point(loc, &s.center, "sphere: center")?;
                let radius = check::length(loc, &s.radius, "sphere radius")?;
                let material = self.lookup(s.material.as_ref())?;
                let light = self.emitter(material, || Light::Sphere {
                    center,
                    radius,
                    radiance: Vec3::ZERO,
                });
                let shape = Shape::Sphere { center, radius };
                self.add_surface(shape, Some(material), light, name);
            }
            "quad" => {
                let s: QuadObject = loc.object(value)?;
                let sides = check::Parallelogram {
                    table: value.span(),
                    corner: &s.corner,
                    edge1: &s.edge1,
                    edge2: &s.edge2,
                };
                let normal = check::quad(loc, &sides, "quad")?;
                let (corner, edge1, edge2) =
                    (*s.corner.get_ref(), *s.edge1.get_ref(), *s.edge2.get_ref());
                let shape = Shape::Quad {
                    corner,
                    edge1,
                    edge2,
                };
                let material = self.lookup(s.material.as_ref())?;
                let light = self.emitter(material, || Light::Quad {
                    corner,
                    edge1,
                    edge2,
                    normal,
                    radiance: Vec3::ZERO,
                    two_sided: false,
                });
                self.add_surface(shape, Some(material), light, name);
            }
            "medium" => {
                self.media.push(medium(loc, value)?);
                self.media_spans.push(value.span());
            }
            other => {
                return Err(loc.error(
                    value.span(),
                    format!("unknown object type {other:?} (known: {KINDS})"),
                ));
            }
        }
        Ok(())
    }

    /// Refuses the first medium that overlaps an earlier one (the tracer carries a ray
    /// through one medium at a time), in near-linear time over the media.
    pub(super) fn check_media_overlap(&self) -> Result<(), SceneError> {
        let grid = BallGrid::new(self.media.iter().map(Medium::bounding_ball).collect());
        let Some((first, second)) = grid.first_overlap() else {
            return Ok(());
        };
        let (a, b) = (&self.media[first], &self.media[second]);
        Err(self.loc.error(
            self.media_spans[second].clone(),
            format!(
                "medium {:?} overlaps medium {:?}: media may not overlap",
                b.name, a.name
            ),
        ))
    }

    /// Registers an emissive sphere or quad as an area light (so it is sampled).
    fn emitter(&mut self, material: u32, shape: impl FnOnce() -> Light) -> Option<usize> {
        let e = self.materials.list[material as usize].emission()?;
        let light = match shape() {
            Light::Sphere { center, radius, .. } => Light::Sphere {
                center,
                radius,
                radiance: e.radiance,
            },
            Light::Quad {
                corner,
                edge1,
                edge2,
                normal,
                ..
            } => Light::Quad {
                corner,
                edge1,
                edge2,
                normal,
                radiance: e.radiance,
                two_sided: e.two_sided,
            },
            other => other,
        };
        self.lights.push(light);
        Some(self.lights.len() - 1)
    }

    /// The index of the mesh `key` names for an object with its own `material`, if it names
    /// one, loaded once per key and read once per batch (through the loader's
    /// [`super::cache::MeshCache`]); errors point at `object`'s `file` (or `subdivide`) key.
    ///
    /// Objects that place one file share its mesh (the file's `usemtl` materials; an object's
    /// own material replaces them where it is shaded). Only where the material decides which
    /// triangles are there or which texture coordinates are kept — the object's material reads
    /// images or has an alpha, or the file's materials do — does the object get a mesh of its
    /// own, every triangle with its material.
    fn mesh(
        &mut self,
        key: MeshKey,
        object: &MeshObject,
        material: Option<u32>,
    ) -> Result<usize, SceneError> {
        let shared = self.mesh_with(&key, object, None)?;
        let Some(m) = material else {
            return Ok(shared);
        };
        let own = &self.materials.list[m as usize];
        let file = &self.geometry.meshes[shared];
        if own.is_textured() || own.alpha.is_some() || file.uvs.is_some() || file.cutout.is_some() {
            self.mesh_with(&key, object, Some(m))
        } else {
            Ok(shared)
        }
    }

    /// The mesh of `key` whose triangles have `material` (all of them), or the file's
    /// `usemtl` materials (`None`), made once per load.
    fn mesh_with(
        &mut self,
        key: &MeshKey,
        object: &MeshObject,
        material: Option<u32>,
    ) -> Result<usize, SceneError> {
        let canonical = MeshKey {
            path: std::fs::canonicalize(&key.path).unwrap_or_else(|_| key.path.clone()),
            ..key.clone()
        };
        if let Some(&i) = self.meshes.get(&(canonical.clone(), material)) {
            return Ok(i);
        }
        let loc = self.loc;
        let (cached, textures) = self
            .cache
            .get_or_read(canonical.clone(), || read_mesh(loc, key, object))?;
        // Once per file: its object-material variants come after the shared mesh.
        if material.is_none() {
            self.inputs.push(key.path.clone());
            self.inputs.extend(cached.mtl_files.iter().cloned());
            self.warnings.extend(cached.warnings.iter().cloned());
        }
        let (ids, default) = match material {
            Some(m) => (vec![m; cached.material_names.len()], Some(m)),
            None => (
                material_ids(
                    &mut self.materials,
                    textures,
                    (&mut self.warnings, &mut self.inputs),
                    cached,
                ),
                cached.unnamed.then(|| self.materials.default_diffuse()),
            ),
        };
        let textured = ids
            .iter()
            .chain(&default)
            .any(|&i| self.materials.list[i as usize].is_textured());
        if textured && cached.uvs.is_none() {
            self.warnings.push(format!(
                "{}: textured materials on a mesh without texture coordinates (`vt`): the textures are read at the triangles' barycentric coordinates",
                key.path.display()
            ));
        }
        let list = &self.materials.list;
        let alphas = ids
            .iter()
            .chain(&default)
            .map(|&i| list[i as usize].alpha.clone())
            .collect();
        let made_for = MadeFor {
            ids,
            default,
            alphas,
        };
        let mesh = cached.mesh(made_for, textured, |triangles, uvs, materials| {
            let used = match materials {
                MeshMaterials::Uniform(m) => *m as usize,
                MeshMaterials::PerTriangle(ids) => ids.iter().copied().max().unwrap_or(0) as usize,
            };
            let alpha: Arc<[_]> = list[..=used].iter().map(|m| m.alpha.clone()).collect();
            MaterialCutout::new(triangles.clone(), uvs.cloned(), materials.clone(), alpha)
                .map(|c| Arc::new(c) as Arc<dyn AlphaMask>)
        });
        let i = self.geometry.meshes.len();
        self.geometry.meshes.push(mesh);
        self.meshes.insert((canonical, material), i);
        Ok(i)
    }
}

/// The eight corners of `b`.
fn box_corners(b: crate::geometry::Aabb) -> [Vec3; 8] {
    std::array::from_fn(|i| {
        let pick = |bit: usize, lo: f32, hi: f32| if i & bit == 0 { lo } else { hi };
        Vec3::new(
            pick(1, b.min.x, b.max.x),
            pick(2, b.min.y, b.max.y),
            pick(4, b.min.z, b.max.z),
        )
    })
}

/// Bytes per triangle of a subdivided mesh while it is refined and once it is built: the
/// refinement's arrays, the mesh buffers and a balanced BVH, with a margin.
const SUBDIVIDED_TRIANGLE_BYTES: u64 = 200;

/// Checks, before refining, that `triangles` refined by `levels` levels of Loop subdivision
/// (4^levels times as many) fit in the memory available: `subdivide = 15` on one triangle
/// would otherwise grow past gigabytes before any estimate.
///
/// # Errors
/// A message with the count, the memory it needs and the limit.
fn subdivision_fits(triangles: u64, levels: u32) -> Result<(), String> {
    let after = triangles.saturating_mul(4u64.saturating_pow(levels));
    crate::util::sys::fits_in_memory(after.saturating_mul(SUBDIVIDED_TRIANGLE_BYTES), || {
        format!("{levels} levels make {after} triangles from {triangles}")
    })
}

/// Reads, subdivides and checks the mesh file of `key` for the [`MeshCache`]; errors point at
/// `object`'s `file` (or `subdivide`) key.
fn read_mesh(
    loc: &Locator<'_>,
    key: &MeshKey,
    object: &MeshObject,
) -> Result<CachedMesh, SceneError> {
    let at_file = |e: &dyn std::fmt::Display| loc.error(object.file.span(), e.to_string());
    let MeshFile {
        buffers,
        mtl,
        mtl_files,
        warnings,
    } = mesh_file::load(&key.path).map_err(|e| at_file(&e))?;
    let mut buffers = match &object.subdivide {
        Some(levels) if *levels.get_ref() > 0 => {
            subdivision_fits(buffers.triangle_count() as u64, *levels.get_ref()).map_err(|m| {
                loc.error(
                    levels.span(),
                    format!("subdivide: {}: {m}", key.path.display()),
                )
            })?;
            metarender_meshio::subdivide(&buffers, *levels.get_ref()).map_err(|e| {
                loc.error(
                    levels.span(),
                    format!("subdivide: {}: {e}", key.path.display()),
                )
            })?
        }
        _ => buffers,
    };
    let slots = std::mem::take(&mut buffers.face_material);
    let unnamed = slots.is_empty() || slots.par_iter().any(|&s| s == NO_MATERIAL);
    let material_names = std::mem::take(&mut buffers.material_names);
    let file_normals = buffers.normals.take();
    let uvs = buffers.uvs.take().map(Arc::from);
    let triangles = TriangleMesh::from_buffers(buffers)
        .map_err(|e| at_file(&format!("{}: {e}", key.path.display())))?;
    let normals = match (key.flat, file_normals) {
        (true, _) => Vec::new(),
        (false, Some(n)) => n
            .par_iter()
            .map(|v| OctNormal::encode(Vec3::from(*v)))
            .collect(),
        (false, None) => Mesh::smooth_normals(&triangles),
    };
    Ok(CachedMesh {
        triangles: Arc::new(triangles),
        normals,
        uvs,
        slots,
        unnamed,
        material_names,
        mtl,
        mtl_files,
        warnings,
        bvh: key.bvh,
        made: Vec::new(),
    })
}

/// The scene material of each `usemtl` name of a mesh file: the scene material of that name,
/// else its MTL material (mapped by [`mtl_material`], with its textures loaded in parallel
/// into `textures`, their files added to `inputs`), else grey.
fn material_ids(
    materials: &mut Materials,
    textures: &mut TextureCache,
    (warnings, inputs): (&mut Vec<String>, &mut Vec<PathBuf>),
    cached: &CachedMesh,
) -> Vec<u32> {
    // The last definition of a name wins, as within one MTL file.
    let defined = |name: &String| {
        cached
            .mtl
            .iter()
            .rev()
            .find(|(_, m)| &m.name == name)
            .map(|(file, material)| Defined {
                material,
                file: &cached.mtl_files[*file],
            })
    };
    let from_mtl: Vec<Defined<'_>> = cached
        .material_names
        .iter()
        .filter(|name| materials.find(name).is_none())
        .filter_map(defined)
        .collect();
    let loaded = MtlTextures::load(textures, &from_mtl);
    inputs.extend(loaded.files().iter().cloned());
    cached
        .material_names
        .iter()
        .map(|name| match materials.find(name) {
            Some(m) => m,
            None => match defined(name) {
                Some(d) => {
                    let m = mtl_material::material(&d, &loaded, warnings);
                    materials.push(m, None)
                }
                None => materials.default_diffuse(),
            },
        })
        .collect()
}

/// The placements of `instances`, each applied after the object's `transform`.
///
/// # Errors
/// A message for an empty grid or list, more than [`MAX_INSTANCES`] copies, a
/// non-finite grid offset, or a bad transform in the list.
fn instances(spec: &Instances) -> Result<Vec<Affine3A>, String> {
    let count = match spec {
        Instances::Grid(g) => g.grid.iter().map(|&n| u64::from(n)).product::<u64>(),
        Instances::List(list) => list.len() as u64,
    };
    if count == 0 {
        return Err("no copies (a grid needs at least 1 along each axis)".into());
    }
    if count > MAX_INSTANCES {
        return Err(format!(
            "{count} copies, more than the {} a surface may have",
            MAX_INSTANCES
        ));
    }
    // Before the placements are made: each copy is a surface to describe and build.
    crate::util::sys::fits_in_memory(
        count.saturating_mul(crate::geometry::INSTANCE_BYTES),
        || format!("{count} copies"),
    )?;
    match spec {
        Instances::Grid(g) => {
            let [nx, ny, nz] = g.grid;
            let offsets =
                (0..nz).flat_map(|k| (0..ny).flat_map(move |j| (0..nx).map(move |i| [i, j, k])));
            offsets
                .map(|ijk| {
                    let d = Vec3::from(ijk.map(|n| n as f32)) * g.spacing;
                    if d.is_finite() {
                        Ok(Affine3A::from_translation(d))
                    } else {
                        Err(format!("copy {ijk:?} is moved by a non-finite offset"))
                    }
                })
                .collect()
        }
        Instances::List(list) => list
            .iter()
            .enumerate()
            .map(|(i, ops)| transform::compose(ops).map_err(|e| format!("copy {i}: {e}")))
            .collect(),
    }
}

/// Builds one `type = "medium"` object, locating a bad key at its value in the file.
///
/// # Errors
/// [`SceneError`] for unknown keys, wrong types, or values the medium rejects.
pub fn medium(loc: &Locator<'_>, table: &Spanned<DeValue<'_>>) -> Result<Medium, SceneError> {
    let Some(kind) = table.get_ref().get("medium") else {
        return Err(loc.error(
            table.span(),
            format!(
                "medium: no `medium` kind (known: {})",
                metarender_media::spec::KINDS.join(", ")
            ),
        ));
    };
    let Some(name) = kind.get_ref().as_str() else {
        return Err(loc.error(kind.span(), "medium: `medium` must be a string"));
    };
    let spec = loc
        .object_with(table, |d| MediumSpec::deserialize_kind(name, d))
        .map_err(|e| {
            // An unknown kind points at its value.
            if e.message.starts_with("unknown variant") {
                loc.error(kind.span(), e.message)
            } else {
                e
            }
        })?;
    let medium = spec.build().map_err(|e| {
        // A key like `phi[1]` points at that element of the array.
        let (name, index) = match e.key.split_once('[') {
            Some((n, rest)) => (n, rest.trim_end_matches(']').parse::<usize>().ok()),
            None => (e.key.as_str(), None),
        };
        let value = table.get_ref().get(name);
        let element = value.and_then(|v| index.and_then(|i| v.get_ref().as_array()?.get(i)));
        let span = element.or(value).map_or(table.span(), |v| v.span());
        loc.error(span, format!("medium: {e}"))
    })?;
    // Rays meet the medium through its bounds as the ray tracers' f32 arithmetic carries them
    // (check::MAX_COORDINATE): a ball that reaches past it is refused, not silently missed.
    let (lo, hi) = medium.bounds();
    let reach = lo.abs().max(hi.abs()).max_element();
    if let Some(why) = check::out_of_range(reach as f32) {
        return Err(loc.error(
            table.span(),
            format!("medium: a corner of its bounding box: {why}"),
        ));
    }
    Ok(medium)
}

/// A `type = "mesh"` object.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeshObject {
    /// Always "mesh".
    #[serde(rename = "type")]
    pub kind: String,
    /// A name for messages and `trace` output.
    pub name: Option<String>,
    /// The OBJ file, relative to the scene file.
    pub file: Spanned<PathBuf>,
    /// A material from `[[materials]]`; without one, MTL colours (or grey) apply.
    pub material: Option<Spanned<String>>,
    /// Object-to-world transform steps.
    #[serde(default)]
    pub transform: Option<Spanned<Vec<TransformOp>>>,
    /// `smooth` (interpolated vertex normals, computed when the file has none) or `flat`.
    #[serde(default = "default_shading")]
    pub shading: Spanned<String>,
    /// Levels of Loop subdivision (pbrt-v4's `loopsubdiv`) [default: 0].
    pub subdivide: Option<Spanned<u32>>,
    /// This mesh's BVH flavour: `fast`, `balanced` or `compact` [default: `render.bvh`].
    pub bvh: Option<Spanned<String>>,
    /// Copies of the surface, each placed by its own transform after `transform`.
    pub instances: Option<Spanned<Instances>>,
}

/// The `instances` of a mesh object: a grid, or a list of transforms.
#[derive(Debug, Clone, Deserialize)]
#[serde(
    untagged,
    expecting = "a grid `{ grid = [nx, ny, nz], spacing = [sx, sy, sz] }` or a list of transforms `[[{ translate = [x, y, z] }], …]`"
)]
pub enum Instances {
    /// `nx × ny × nz` copies, copy `(i, j, k)` moved by `(i sx, j sy, k sz)`.
    Grid(InstanceGrid),
    /// One copy per transform (each a list of steps, as `transform`).
    List(Vec<Vec<TransformOp>>),
}

/// `instances = { grid = [nx, ny, nz], spacing = [sx, sy, sz] }`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InstanceGrid {
    /// Copies along x, y and z.
    pub grid: [u32; 3],
    /// The distance between neighbouring copies along each axis.
    pub spacing: Vec3,
}

fn default_shading() -> Spanned<String> {
    Spanned::new(0..0, "smooth".into())
}

/// A `type = "sphere"` object.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SphereObject {
    #[serde(rename = "type")]
    _kind: String,
    /// A name for messages.
    pub name: Option<String>,
    /// Centre.
    pub center: Spanned<Vec3>,
    /// Radius (> 0).
    pub radius: Spanned<f32>,
    /// A material from `[[materials]]` [default: grey diffuse].
    pub material: Option<Spanned<String>>,
}

/// A `type = "quad"` object: the parallelogram `corner + s·edge1 + t·edge2`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QuadObject {
    #[serde(rename = "type")]
    _kind: String,
    /// A name for messages.
    pub name: Option<String>,
    /// One corner.
    pub corner: Spanned<Vec3>,
    /// First edge.
    pub edge1: Spanned<Vec3>,
    /// Second edge (the normal is edge1 × edge2).
    pub edge2: Spanned<Vec3>,
    /// A material from `[[materials]]` [default: grey diffuse].
    pub material: Option<Spanned<String>>,
}

#[cfg(test)]
mod tests {
    use crate::scene::{Purpose, load};

    /// Loads a scene of one quad, an object or (`light`) a light, with `corner`, `edge1` and
    /// `edge2` (TOML arrays): how many surfaces it has, or the error.
    fn load_quad(light: bool, corner: &str, edge1: &str, edge2: &str) -> Result<usize, String> {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.toml");
        let table = if light {
            "[[lights]]\ntype = \"quad\"\nradiance = 1.0\n"
        } else {
            "[[objects]]\ntype = \"quad\"\nmaterial = \"white\"\n"
        };
        let text = format!(
            "[render]\nwidth = 8\nheight = 8\nspp = 1\n\n\
             [[materials]]\nname = \"white\"\ntype = \"diffuse\"\nreflectance = 0.8\n\n\
             {table}corner = {corner}\nedge1 = {edge1}\nedge2 = {edge2}\n"
        );
        std::fs::write(&path, text).unwrap();
        load(&path, Purpose::Trace)
            .map(|desc| desc.geometry.surfaces.len())
            .map_err(|e| e.to_string())
    }

    /// A corner past the largest coordinate, given or reached by adding an edge, is refused
    /// at the key that puts it there, with the value; a quad whose f32 area overflowed (or
    /// underflowed) is not called one of zero area.
    #[test]
    fn a_quad_past_the_largest_coordinate_is_refused_at_the_key_at_fault() {
        for light in [false, true] {
            assert_eq!(
                load_quad(light, "[0, 0, 0]", "[1, 0, 0]", "[0, 1, 0]"),
                Ok(1)
            );
            let err = load_quad(light, "[3e38, 0, 0]", "[3e38, 0, 0]", "[0, 1, 0]").unwrap_err();
            assert!(err.contains("s.toml:14:10: "), "{err}");
            assert!(
                err.contains("corner: 3e38 is beyond ±1.0995116e12"),
                "{err}"
            );
            let err = load_quad(light, "[1e12, 0, 0]", "[1e12, 0, 0]", "[0, 1, 0]").unwrap_err();
            assert!(err.contains("s.toml:15:9: "), "{err}");
            assert!(
                err.contains("corner + edge1 = [2000000000000, 0, 0]: 2e12 is beyond"),
                "{err}"
            );
            // Edges of 10⁻³⁰ are short, not parallel: their area is 10⁻⁶⁰ in f64.
            assert_eq!(
                load_quad(light, "[0, 0, 0]", "[1e-30, 0, 0]", "[0, 1e-30, 0]"),
                Ok(1)
            );
            let err = load_quad(light, "[0, 0, 0]", "[1, 0, 0]", "[2, 0, 0]").unwrap_err();
            assert!(err.contains("s.toml:11:1: "), "{err}");
            assert!(err.contains("span zero area"), "{err}");
        }
    }
}
