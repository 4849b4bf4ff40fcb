//! Scenes: the file format ([`file`]), OBJ meshes ([`obj`]), and loading into a [`World`]
//! that the renderer can trace.

pub mod file;
pub mod obj;

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

use glam::Vec3;

use crate::accel::embree::{BuildQuality, Device, Scene, SceneBuilder};
use crate::geometry::{Spheres, TriangleMesh};
use crate::render::camera::Camera;
use file::{LightSection, Locator, MaterialSection, MeshObject, SceneError};

/// Render settings after validation.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderSettings {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Samples per pixel.
    pub spp: u32,
    /// Seed of the sample sequence.
    pub seed: u64,
    /// Worker threads; 0 = one per core.
    pub threads: usize,
}

/// A point light.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointLight {
    /// Where it is.
    pub position: Vec3,
    /// Radiant intensity per channel.
    pub intensity: Vec3,
}

/// What the renderer needs to shade a hit on one Embree geometry.
#[derive(Debug, Clone)]
pub enum Surface {
    /// A triangle mesh with a diffuse albedo per triangle.
    Mesh {
        /// The triangles.
        mesh: Arc<TriangleMesh>,
        /// Diffuse albedo per triangle (or one entry for all).
        albedo: Vec<Vec3>,
    },
    /// Analytic spheres with one diffuse albedo.
    Spheres {
        /// Their albedo.
        albedo: Vec3,
    },
}

impl Surface {
    /// The diffuse albedo of primitive `prim`.
    pub fn albedo(&self, prim: u32) -> Vec3 {
        match self {
            Surface::Mesh { albedo, .. } => albedo[(prim as usize).min(albedo.len() - 1)],
            Surface::Spheres { albedo } => *albedo,
        }
    }
}

/// Statistics of a load.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LoadStats {
    /// Triangles in the scene.
    pub triangles: usize,
    /// Time to build Embree's BVH.
    pub build_time: Duration,
}

/// A loaded scene, ready to render.
pub struct World {
    /// Embree's scene of everything visible.
    pub accel: Scene,
    /// The camera.
    pub camera: Camera,
    /// Settings from `[render]`.
    pub settings: RenderSettings,
    /// Point lights.
    pub lights: Vec<PointLight>,
    /// Shading data by Embree geometry id.
    pub surfaces: Vec<Surface>,
    /// Load statistics.
    pub stats: LoadStats,
}

const GREY: Vec3 = Vec3::splat(0.5);

/// Loads a scene file and everything it refers to, and builds the Embree scene.
///
/// # Errors
/// [`SceneError`] naming the file, line and column of the first problem.
pub fn load(path: &Path, device: &Device) -> Result<World, SceneError> {
    let (file, text) = file::parse(path)?;
    let loc = Locator { path, text: &text };
    let dir = path
        .parent()
        .map_or_else(|| PathBuf::from("."), Path::to_path_buf);

    let r = &file.render;
    for (v, key) in [(&r.width, "width"), (&r.height, "height"), (&r.spp, "spp")] {
        if *v.get_ref() == 0 {
            return Err(loc.error(v.span(), format!("render.{key} must be positive")));
        }
    }
    let settings = RenderSettings {
        width: *r.width.get_ref(),
        height: *r.height.get_ref(),
        spp: *r.spp.get_ref(),
        seed: r.seed,
        threads: r.threads,
    };
    let cam = file
        .camera
        .as_ref()
        .ok_or_else(|| loc.error(0..0, "no [camera]: rendering needs one"))?;
    let fov = *cam.get_ref().fov.get_ref();
    if !(fov > 0.0 && fov < 180.0) {
        return Err(loc.error(
            cam.get_ref().fov.span(),
            format!("camera.fov must be in (0, 180) degrees, not {fov}"),
        ));
    }
    let c = cam.get_ref();
    if (c.look_at - c.eye).length() == 0.0 || (c.look_at - c.eye).cross(c.up).length() == 0.0 {
        return Err(loc.error(cam.span(), "camera: eye, look_at and up must span a frame"));
    }
    let aspect = settings.width as f32 / settings.height as f32;
    let camera = Camera::new(c.eye, c.look_at, c.up, fov, aspect);

    let materials: Vec<(String, Vec3)> = file
        .materials
        .iter()
        .map(|m| match m.get_ref() {
            MaterialSection::Diffuse { name, reflectance } => {
                if reflectance.min_element() < 0.0 || reflectance.max_element() > 1.0 {
                    Err(loc.error(
                        m.span(),
                        format!("material {name:?}: reflectance must be in [0, 1]"),
                    ))
                } else {
                    Ok((name.clone(), *reflectance))
                }
            }
        })
        .collect::<Result<_, _>>()?;
    let lights = file
        .lights
        .iter()
        .map(|l| match l.get_ref() {
            LightSection::Point {
                position,
                intensity,
            } => PointLight {
                position: *position,
                intensity: *intensity,
            },
        })
        .collect();

    let device_err = |e: crate::accel::embree::EmbreeError| loc.error(0..0, e.to_string());
    let mut builder = SceneBuilder::new(device, BuildQuality::Medium, false).map_err(device_err)?;
    let mut surfaces = Vec::new();
    let mut triangles = 0;
    for (kind, value) in loc.objects()? {
        match kind.as_str() {
            "mesh" => {
                let m: MeshObject = loc.object(&value)?;
                let obj_path = dir.join(m.file.get_ref());
                let obj =
                    obj::load(&obj_path).map_err(|e| loc.error(m.file.span(), e.to_string()))?;
                let albedo = match &m.material {
                    Some(name) => vec![lookup(&loc, &materials, name)?],
                    None => obj
                        .material_ids
                        .iter()
                        .map(|id| id.map_or(GREY, |i| obj.diffuse[i as usize]))
                        .collect(),
                };
                triangles += obj.mesh.triangle_count();
                let mesh = Arc::new(obj.mesh);
                let id = builder
                    .add_triangles(mesh.clone(), u32::MAX)
                    .map_err(device_err)?;
                debug_assert_eq!(id as usize, surfaces.len());
                surfaces.push(Surface::Mesh { mesh, albedo });
            }
            "sphere" => {
                let s: SphereObject = loc.object(&value)?;
                let radius = *s.radius.get_ref();
                if !(radius > 0.0 && radius.is_finite()) {
                    return Err(loc.error(
                        s.radius.span(),
                        format!("sphere radius must be positive, not {radius}"),
                    ));
                }
                let albedo = match &s.material {
                    Some(name) => lookup(&loc, &materials, name)?,
                    None => GREY,
                };
                let geom = Spheres {
                    spheres: vec![(s.center, radius)],
                };
                builder
                    .add_user(Box::new(geom), u32::MAX)
                    .map_err(device_err)?;
                surfaces.push(Surface::Spheres { albedo });
            }
            other => {
                return Err(loc.error(
                    value.span(),
                    format!("unknown object type {other:?} (known: mesh, sphere)"),
                ));
            }
        }
    }
    let start = Instant::now();
    let accel = builder.commit().map_err(device_err)?;
    let stats = LoadStats {
        triangles,
        build_time: start.elapsed(),
    };
    Ok(World {
        accel,
        camera,
        settings,
        lights,
        surfaces,
        stats,
    })
}

fn lookup(
    loc: &Locator<'_>,
    materials: &[(String, Vec3)],
    name: &toml::Spanned<String>,
) -> Result<Vec3, SceneError> {
    materials
        .iter()
        .find(|(n, _)| n == name.get_ref())
        .map(|(_, a)| *a)
        .ok_or_else(|| {
            let known: Vec<&str> = materials.iter().map(|(n, _)| n.as_str()).collect();
            loc.error(
                name.span(),
                format!(
                    "unknown material {:?} (known: {})",
                    name.get_ref(),
                    known.join(", ")
                ),
            )
        })
}

/// A `type = "sphere"` object.
#[derive(Debug, Clone, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct SphereObject {
    #[serde(rename = "type")]
    _kind: String,
    #[serde(rename = "name")]
    _name: Option<String>,
    center: Vec3,
    radius: toml::Spanned<f32>,
    material: Option<toml::Spanned<String>>,
}
