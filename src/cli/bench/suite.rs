//! The scenes `bench` measures: files given on the command line, or the default suite spanning
//! three orders of magnitude of triangles (the Killeroo, the Stanford bunny and dragon, a
//! displaced sphere of 2.6M triangles built in memory, and the physical figure-7 cloak).

use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{Context, Result};
use glam::{Affine3A, Vec3};

use crate::geometry::Aabb;
use crate::geometry::{Mesh, MeshMaterials, Shape, Surface, TriangleMesh};
use crate::scene::{Purpose, SceneDesc};

/// Where a benchmark scene comes from.
#[derive(Debug, Clone)]
pub enum Case {
    /// A scene file, as it is.
    File(PathBuf),
    /// A scene file with its `interface = "none"` lines dropped: the physical interface law
    /// (the shipped figure-7 cloak reproduces the paper's unphysical one).
    Physical(PathBuf),
    /// An OBJ mesh on a floor under a sphere light, seen from a camera fitted to its bounds.
    Obj(PathBuf),
    /// A displaced sphere of `4·n²` triangles, built in memory, staged as [`Case::Obj`].
    Generated(u32),
}

/// Subdivisions of the generated sphere: 4 · 800² = 2.56M triangles.
const GENERATED_N: u32 = 800;

/// The default suite, with paths relative to the repository root (where `bench` runs), from
/// the smallest build to the largest: the resident memory a build adds is read from the
/// process's resident set, which a smaller scene measured after a larger one would find
/// already grown.
pub fn default_suite() -> Vec<Case> {
    vec![
        Case::File("scenes/killeroo.toml".into()),
        Case::Physical("scenes/killeroo-cloak.toml".into()),
        Case::Obj("../shared/data/stanford-bunny.obj".into()),
        Case::Obj("../shared/data/stanford-dragon.obj".into()),
        Case::Generated(GENERATED_N),
    ]
}

impl Case {
    /// The file the case reads, if any.
    pub fn path(&self) -> Option<&Path> {
        match self {
            Case::File(p) | Case::Physical(p) | Case::Obj(p) => Some(p),
            Case::Generated(_) => None,
        }
    }

    /// A short name for tables and JSON.
    pub fn name(&self) -> String {
        match self {
            Case::File(p) | Case::Obj(p) => stem(p),
            Case::Physical(p) => format!("{} (physical)", stem(p)),
            Case::Generated(n) => format!("displaced sphere {n}"),
        }
    }

    /// Loads the scene; `Ok(None)` (with a note on stderr) when an optional input of the
    /// default suite (the shared meshes) is absent.
    ///
    /// # Errors
    /// A scene or mesh that exists but does not load.
    pub fn load(&self) -> Result<Option<SceneDesc>> {
        match self {
            Case::File(p) => Ok(Some(crate::scene::load(p, Purpose::Render)?)),
            Case::Physical(p) => {
                let text = std::fs::read_to_string(p).with_context(|| p.display().to_string())?;
                let kept: Vec<&str> = text
                    .lines()
                    .filter(|l| l.split_whitespace().collect::<String>() != "interface=\"none\"")
                    .collect();
                // Beside the original, so that the paths it names still resolve.
                let dir = p.parent().unwrap_or(Path::new("."));
                let file = tempfile::Builder::new()
                    .prefix(".bench-")
                    .suffix(".toml")
                    .tempfile_in(dir)?;
                std::fs::write(file.path(), kept.join("\n"))?;
                Ok(Some(crate::scene::load(file.path(), Purpose::Render)?))
            }
            Case::Obj(p) => {
                if !p.exists() {
                    eprintln!("bench: {} not found, skipped", p.display());
                    return Ok(None);
                }
                let buffers = metarender_meshio::load_obj(p)?;
                staged(TriangleMesh::from_buffers(buffers)?, &self.name()).map(Some)
            }
            Case::Generated(n) => staged(displaced_sphere(*n), &self.name()).map(Some),
        }
    }
}

/// A file name without its extension.
fn stem(p: &Path) -> String {
    p.file_stem().map_or_else(
        || p.display().to_string(),
        |s| s.to_string_lossy().into_owned(),
    )
}

/// A scene of `mesh` (y up) on a floor, lit by a sphere light, with a camera fitted to it.
fn staged(mesh: TriangleMesh, name: &str) -> Result<SceneDesc> {
    let b = (0..mesh.vertex_count() as u32).fold(Aabb::EMPTY, |b, i| b.include(mesh.position(i)));
    let (c, r) = ((b.min + b.max) / 2.0, (b.max - b.min).length() / 2.0);
    let eye = c + 2.2 * r * Vec3::new(0.6, 0.35, 0.75).normalize();
    let light = c + Vec3::new(-1.0, 2.0, 1.0) * r;
    let (floor, side) = (b.min.y, 20.0 * r);
    let v = |v: Vec3| format!("[{}, {}, {}]", v.x, v.y, v.z);
    let text = format!(
        r#"[render]
width = 320
height = 240
spp = 4
max_depth = 5
seed = 1
integrator = "path"

[camera]
eye = {eye}
look_at = {c}
up = [0.0, 1.0, 0.0]
fov = 40.0

[[materials]]
name = "white"
type = "diffuse"
reflectance = 0.7

[[lights]]
type = "sphere"
center = {light}
radius = {radius}
radiance = 50.0

[[objects]]
type = "quad"
name = "floor"
corner = {corner}
edge1 = [0.0, 0.0, {side}]
edge2 = [{side}, 0.0, 0.0]
material = "white"
"#,
        eye = v(eye),
        c = v(c),
        light = v(light),
        radius = 0.2 * r,
        corner = v(Vec3::new(c.x - side / 2.0, floor, c.z - side / 2.0)),
    );
    let file = tempfile::Builder::new().suffix(".toml").tempfile()?;
    std::fs::write(file.path(), text)?;
    let mut desc = crate::scene::load(file.path(), Purpose::Render)?;
    let material = desc.geometry.surfaces[0].material;
    let triangles = Arc::new(mesh);
    desc.geometry.meshes.push(Arc::new(Mesh {
        normals: Mesh::smooth_normals(&triangles),
        uvs: None,
        materials: MeshMaterials::Uniform(material.unwrap_or_default()),
        bvh: None,
        cutout: None,
        triangles,
    }));
    desc.geometry.surfaces.push(Surface {
        shape: Shape::mesh(desc.geometry.meshes.len() - 1, Affine3A::IDENTITY),
        material,
        light: None,
        triangle_lights: None,
        name: name.into(),
    });
    Ok(desc)
}

/// A sphere of radius 50 with a bumpy radius, as a latitude-longitude grid of `n` rows and
/// `2n` columns: `4n²` triangles (those at the poles degenerate to lines).
fn displaced_sphere(n: u32) -> TriangleMesh {
    use std::f32::consts::PI;
    let cols = 2 * n;
    let mut positions = Vec::with_capacity(((n + 1) * cols) as usize);
    for i in 0..=n {
        let theta = PI * i as f32 / n as f32;
        for j in 0..cols {
            let phi = 2.0 * PI * j as f32 / cols as f32;
            let r = 50.0
                * (1.0
                    + 0.08 * (7.0 * theta).sin() * (9.0 * phi).cos()
                    + 0.02 * (41.0 * theta).sin() * (37.0 * phi).sin());
            positions.push(
                r * Vec3::new(
                    theta.sin() * phi.cos(),
                    theta.cos(),
                    theta.sin() * phi.sin(),
                ),
            );
        }
    }
    let at = |i: u32, j: u32| i * cols + j % cols;
    let indices = (0..n)
        .flat_map(|i| {
            (0..cols).flat_map(move |j| {
                let (a, b, c, d) = (at(i, j), at(i, j + 1), at(i + 1, j + 1), at(i + 1, j));
                [[a, b, c], [a, c, d]]
            })
        })
        .collect();
    // Every index is in range and every vertex finite by construction.
    TriangleMesh::new(&positions, indices).expect("a valid grid")
}
