//! Scenes: the file format ([`file`]), OBJ meshes ([`obj`]), transforms ([`transform`]),
//! environment images ([`image`]), and loading into a [`World`] that the renderer can trace.
//!
//! Each OBJ file is loaded once into its own Embree scene; every `mesh` object is an instance
//! of it (so the Killeroo drawn twice costs one BVH). Spheres are user geometry, quads two
//! triangles. Shading data lives in [`World::primitives`], indexed by the *top-level* geometry
//! id: a hit's `inst` for meshes, its `geom` for the rest.

pub mod file;
pub mod image;
pub mod mtl;
pub mod obj;
pub mod primitive;
pub mod transform;

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

use glam::{Affine3A, Vec3};
use toml::Spanned;
use toml::de::DeValue;

use crate::accel::embree::{BuildQuality, Device, Scene, SceneBuilder};
use crate::accel::{Hit, Ray};
use crate::geometry::{Spheres, TriangleMesh};
use crate::render::bsdf::ConductorFresnel;
use crate::render::camera::Camera;
use crate::render::film::{Aovs, ToneMap};
use crate::render::integrator::IntegratorKind;
use crate::render::light::{EnvMap, Light};
use crate::render::material::{Emission, Material};
use crate::render::sampling::Frame;
use crate::volume::{MEDIUM_MASK, Volumes};
use file::{Locator, SceneError};
use metarender_media::medium::Medium;
use metarender_media::spec::MediumSpec;
use primitive::{MeshData, Primitive, Shape, SurfaceInteraction};

/// Render settings after validation.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderSettings {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Samples per pixel.
    pub spp: u32,
    /// Longest path in bounces.
    pub max_depth: u32,
    /// Seed of the sample sequence.
    pub seed: u64,
    /// The light transport algorithm.
    pub integrator: IntegratorKind,
    /// Worker threads; 0 = one per core.
    pub threads: usize,
    /// Extra EXR channels.
    pub aovs: Aovs,
    /// PNG tone mapping.
    pub tonemap: ToneMap,
    /// PNG exposure in stops.
    pub exposure: f32,
}

/// Statistics of a load.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LoadStats {
    /// Triangles in the scene, counting each instance.
    pub triangles: usize,
    /// Distinct triangles stored (each mesh file once).
    pub unique_triangles: usize,
    /// Time to build Embree's BVHs.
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
    /// Materials by index.
    pub materials: Vec<Material>,
    /// All lights.
    pub lights: Vec<Light>,
    /// Indices of the lights escaping rays see.
    pub infinite_lights: Vec<usize>,
    /// Shading data by top-level Embree geometry id.
    pub primitives: Vec<Primitive>,
    /// The object name of each primitive (its `name`, else `KIND #INDEX`), for `trace`.
    pub names: Vec<String>,
    /// The metamaterial volumes, primitive `i` of the user geometry `media_geom`.
    pub media: Arc<[Medium]>,
    /// The Embree geometry id of the volumes, when there are any.
    pub media_geom: Option<u32>,
    /// Load statistics.
    pub stats: LoadStats,
    /// Every file the scene was read from: the scene file, meshes, MTL files, images.
    pub inputs: Vec<PathBuf>,
}

impl World {
    /// The surface interaction of `ray` at `hit`.
    pub fn interaction(&self, ray: &Ray, hit: &Hit) -> SurfaceInteraction {
        let id = hit.inst.unwrap_or(hit.geom) as usize;
        self.primitives[id].interaction(ray, hit)
    }
}

const GREY: Vec3 = Vec3::splat(0.5);

/// Loads a scene file and everything it refers to, and builds the Embree scene: surfaces, and
/// the media as one user geometry of metamaterial volumes (added last, so that the surfaces'
/// geometry ids index `primitives`).
///
/// # Errors
/// [`SceneError`] naming the file, line and column of the first problem.
pub fn load(path: &Path, device: &Device) -> Result<World, SceneError> {
    load_for(path, device, Purpose::Render)
}

/// What a scene is loaded for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Purpose {
    /// Rendering: the scene needs a `[camera]`.
    Render,
    /// Tracing single rays: a missing `[camera]` is replaced by a default one.
    Trace,
}

/// [`load`], for `purpose`.
///
/// # Errors
/// [`SceneError`] naming the file, line and column of the first problem.
pub fn load_for(path: &Path, device: &Device, purpose: Purpose) -> Result<World, SceneError> {
    let (file, text) = file::parse(path)?;
    let loc = Locator { path, text: &text };
    let dir = path
        .parent()
        .map_or_else(|| PathBuf::from("."), Path::to_path_buf);
    let settings = settings(&loc, &file.render)?;
    let camera = match (&file.camera, purpose) {
        (None, Purpose::Trace) => Camera::new(Vec3::Z, Vec3::ZERO, Vec3::Y, 40.0, 1.0),
        (cam, _) => camera(&loc, cam.as_ref(), &settings)?,
    };
    let mut loader = Loader {
        loc: &loc,
        dir,
        device,
        builder: SceneBuilder::new(device, BuildQuality::Medium, false)
            .map_err(|e| loc.error(0..0, e.to_string()))?,
        materials: Vec::new(),
        names: Vec::new(),
        lights: Vec::new(),
        primitives: Vec::new(),
        meshes: HashMap::new(),
        stats: LoadStats::default(),
        mtl: HashMap::new(),
        media: Vec::new(),
        object_names: Vec::new(),
        inputs: vec![path.to_owned()],
    };
    // Index 0: the default grey; 1: black (light geometry).
    loader
        .materials
        .push(Material::Diffuse { reflectance: GREY });
    loader.materials.push(Material::Diffuse {
        reflectance: Vec3::ZERO,
    });
    loader.names.push(String::new());
    loader.names.push(String::new());
    for (kind, value) in loc.tables("materials")? {
        loader.material(&kind, &value)?;
    }
    for (i, (kind, value)) in loc.tables("lights")?.into_iter().enumerate() {
        loader.light(&kind, &value)?;
        loader.name_new_primitives(&value, || format!("light #{i}"));
    }
    for (i, (kind, value)) in loc.objects()?.into_iter().enumerate() {
        loader.object(&kind, &value)?;
        loader.name_new_primitives(&value, || format!("{kind} #{i}"));
    }
    let start = Instant::now();
    let Loader {
        mut builder,
        materials,
        lights,
        primitives,
        mut stats,
        media,
        object_names: names,
        inputs,
        ..
    } = loader;
    let media: Arc<[Medium]> = media.into();
    let media_geom = if media.is_empty() {
        None
    } else {
        let volumes = Volumes {
            media: media.clone(),
        };
        let id = builder
            .add_user(Box::new(volumes), MEDIUM_MASK)
            .map_err(|e| loc.error(0..0, e.to_string()))?;
        debug_assert_eq!(id as usize, primitives.len());
        Some(id)
    };
    let accel = builder
        .commit()
        .map_err(|e| loc.error(0..0, e.to_string()))?;
    stats.build_time += start.elapsed();
    let infinite_lights = (0..lights.len())
        .filter(|&i| lights[i].is_infinite())
        .collect();
    Ok(World {
        accel,
        camera,
        settings,
        materials,
        lights,
        infinite_lights,
        primitives,
        names,
        media,
        media_geom,
        stats,
        inputs,
    })
}

/// Builds one `type = "medium"` object, locating a bad key at its value in the file.
///
/// # Errors
/// [`SceneError`] for unknown keys, wrong types, or values the medium rejects.
pub fn medium(loc: &Locator<'_>, table: &Spanned<DeValue<'_>>) -> Result<Medium, SceneError> {
    let spec: MediumSpec = loc.object(table)?;
    spec.build().map_err(|e| {
        // A key like `phi[1]` points at that element of the array.
        let (name, index) = match e.key.split_once('[') {
            Some((n, rest)) => (n, rest.trim_end_matches(']').parse::<usize>().ok()),
            None => (e.key.as_str(), None),
        };
        let value = table.get_ref().get(name);
        let element = value.and_then(|v| index.and_then(|i| v.get_ref().as_array()?.get(i)));
        let span = element.or(value).map_or(table.span(), |v| v.span());
        loc.error(span, format!("medium: {e}"))
    })
}

fn settings(loc: &Locator<'_>, r: &file::RenderSection) -> Result<RenderSettings, SceneError> {
    for (v, key) in [(&r.width, "width"), (&r.height, "height"), (&r.spp, "spp")] {
        if *v.get_ref() == 0 {
            return Err(loc.error(v.span(), format!("render.{key} must be positive")));
        }
    }
    if *r.max_depth.get_ref() > crate::limits::MAX_DEPTH {
        return Err(loc.error(
            r.max_depth.span(),
            format!(
                "render.max_depth must be at most {}",
                crate::limits::MAX_DEPTH
            ),
        ));
    }
    let integrator = match r.integrator.get_ref().as_str() {
        "path" => IntegratorKind::Path,
        "direct" => IntegratorKind::Direct,
        other => {
            return Err(loc.error(
                r.integrator.span(),
                format!("unknown integrator {other:?} (known: path, direct)"),
            ));
        }
    };
    let mut aovs = Aovs::default();
    for a in &r.aovs {
        match a.get_ref().as_str() {
            "albedo" => aovs.albedo = true,
            "normal" => aovs.normal = true,
            "depth" => aovs.depth = true,
            other => {
                return Err(loc.error(
                    a.span(),
                    format!("unknown aov {other:?} (known: albedo, normal, depth)"),
                ));
            }
        }
    }
    let tonemap = match r.tonemap.get_ref().as_str() {
        "clamp" => ToneMap::Clamp,
        "reinhard" => ToneMap::Reinhard,
        "aces" => ToneMap::Aces,
        other => {
            return Err(loc.error(
                r.tonemap.span(),
                format!("unknown tonemap {other:?} (known: clamp, reinhard, aces)"),
            ));
        }
    };
    if !r.exposure.is_finite() {
        return Err(loc.error(0..0, "render.exposure must be finite"));
    }
    Ok(RenderSettings {
        width: *r.width.get_ref(),
        height: *r.height.get_ref(),
        spp: *r.spp.get_ref(),
        max_depth: *r.max_depth.get_ref(),
        seed: r.seed,
        integrator,
        threads: r.threads,
        aovs,
        tonemap,
        exposure: r.exposure,
    })
}

fn camera(
    loc: &Locator<'_>,
    cam: Option<&Spanned<file::CameraSection>>,
    s: &RenderSettings,
) -> Result<Camera, SceneError> {
    let cam = cam.ok_or_else(|| loc.error(0..0, "no [camera]: rendering needs one"))?;
    let c = cam.get_ref();
    let fov = *c.fov.get_ref();
    if !(fov > 0.0 && fov < 180.0) {
        return Err(loc.error(
            c.fov.span(),
            format!("camera.fov must be in (0, 180) degrees, not {fov}"),
        ));
    }
    if !(c.eye.is_finite() && c.look_at.is_finite() && c.up.is_finite())
        || (c.look_at - c.eye).length() == 0.0
        || (c.look_at - c.eye).cross(c.up).length() == 0.0
    {
        return Err(loc.error(
            cam.span(),
            "camera: eye, look_at and up must be finite and span a frame",
        ));
    }
    let lens = *c.lens_radius.get_ref();
    if !(lens >= 0.0 && lens.is_finite()) {
        return Err(loc.error(
            c.lens_radius.span(),
            format!("camera.lens_radius must be ≥ 0, not {lens}"),
        ));
    }
    let focus = match &c.focus_distance {
        Some(f) => {
            let d = *f.get_ref();
            if !(d > 0.0 && d.is_finite()) {
                return Err(loc.error(
                    f.span(),
                    format!("camera.focus_distance must be positive, not {d}"),
                ));
            }
            d
        }
        None => (c.look_at - c.eye).length(),
    };
    let aspect = s.width as f32 / s.height as f32;
    Ok(Camera::new(c.eye, c.look_at, c.up, fov, aspect).with_lens(lens, focus))
}

/// Loading state.
struct Loader<'a> {
    loc: &'a Locator<'a>,
    dir: PathBuf,
    device: &'a Device,
    builder: SceneBuilder,
    materials: Vec<Material>,
    names: Vec<String>,
    lights: Vec<Light>,
    primitives: Vec<Primitive>,
    /// Mesh files already loaded: (path, flat) → child scene and data.
    meshes: HashMap<(PathBuf, bool), (Scene, Arc<MeshData>)>,
    /// MTL colours already turned into materials.
    mtl: HashMap<[u32; 3], u32>,
    stats: LoadStats,
    /// The `type = "medium"` objects, in file order.
    media: Vec<Medium>,
    /// One object name per primitive.
    object_names: Vec<String>,
    /// The files read so far.
    inputs: Vec<PathBuf>,
}

fn check_rgb(
    loc: &Locator<'_>,
    v: &Spanned<file::Rgb>,
    what: &str,
    max: Option<f32>,
) -> Result<Vec3, SceneError> {
    let c = v.get_ref().0;
    let bad = !c.is_finite() || c.min_element() < 0.0 || max.is_some_and(|m| c.max_element() > m);
    if bad {
        let range = max.map_or("≥ 0 and finite".to_string(), |m| format!("in [0, {m}]"));
        return Err(loc.error(
            v.span(),
            format!("{what} must be {range}, not [{}, {}, {}]", c.x, c.y, c.z),
        ));
    }
    Ok(c)
}

fn check_positive(loc: &Locator<'_>, v: &Spanned<f32>, what: &str) -> Result<f32, SceneError> {
    let x = *v.get_ref();
    if !(x > 0.0 && x.is_finite()) {
        return Err(loc.error(v.span(), format!("{what} must be positive, not {x}")));
    }
    Ok(x)
}

impl Loader<'_> {
    fn device_err(&self, e: crate::accel::embree::EmbreeError) -> SceneError {
        self.loc.error(0..0, e.to_string())
    }

    fn material(&mut self, kind: &str, value: &Spanned<DeValue<'_>>) -> Result<(), SceneError> {
        let loc = self.loc;
        let (name, m) = match kind {
            "diffuse" => {
                let s: file::DiffuseSection = loc.object(value)?;
                let r = check_rgb(loc, &s.reflectance, "reflectance", Some(1.0))?;
                (s.name, Material::Diffuse { reflectance: r })
            }
            "conductor" => {
                let s: file::ConductorSection = loc.object(value)?;
                let fresnel = match (&s.eta, &s.k, &s.reflectance) {
                    (Some(eta), Some(k), None) => ConductorFresnel::Complex {
                        eta: check_rgb(loc, eta, "eta", None)?.max(Vec3::splat(1e-3)),
                        k: check_rgb(loc, k, "k", None)?,
                    },
                    (None, None, Some(r)) => {
                        ConductorFresnel::Constant(check_rgb(loc, r, "reflectance", Some(1.0))?)
                    }
                    _ => {
                        return Err(loc.error(
                            value.span(),
                            format!(
                                "material {:?}: a conductor needs either `eta` and `k`, or `reflectance`",
                                s.name.get_ref()
                            ),
                        ));
                    }
                };
                let rough = *s.roughness.get_ref();
                if !(rough >= 0.0 && rough.is_finite()) {
                    return Err(loc.error(
                        s.roughness.span(),
                        format!("roughness must be ≥ 0, not {rough}"),
                    ));
                }
                let alpha = crate::render::microfacet::roughness_to_alpha(rough);
                (s.name, Material::Conductor { fresnel, alpha })
            }
            "mirror" => {
                let s: file::MirrorSection = loc.object(value)?;
                let r = match &s.reflectance {
                    Some(r) => check_rgb(loc, r, "reflectance", Some(1.0))?,
                    None => Vec3::ONE,
                };
                (
                    s.name,
                    Material::Conductor {
                        fresnel: ConductorFresnel::Constant(r),
                        alpha: 0.0,
                    },
                )
            }
            "dielectric" => {
                let s: file::DielectricSection = loc.object(value)?;
                let eta = check_positive(loc, &s.eta, "eta")?;
                (s.name, Material::Dielectric { eta })
            }
            "coated-diffuse" => {
                let s: file::CoatedDiffuseSection = loc.object(value)?;
                let r = check_rgb(loc, &s.reflectance, "reflectance", Some(1.0))?;
                let rough = *s.roughness.get_ref();
                if !(rough >= 0.0 && rough.is_finite()) {
                    return Err(loc.error(
                        s.roughness.span(),
                        format!("roughness must be ≥ 0, not {rough}"),
                    ));
                }
                let eta = check_positive(loc, &s.eta, "eta")?;
                (s.name, Material::coated_diffuse(r, rough, eta))
            }
            "emissive" => {
                let s: file::EmissiveSection = loc.object(value)?;
                let radiance = check_rgb(loc, &s.radiance, "radiance", None)?;
                (
                    s.name,
                    Material::Emissive(Emission {
                        radiance,
                        two_sided: s.two_sided,
                    }),
                )
            }
            other => {
                return Err(loc.error(
                    value.span(),
                    format!(
                        "unknown material type {other:?} (known: diffuse, conductor, mirror, dielectric, coated-diffuse, emissive)"
                    ),
                ));
            }
        };
        if name.get_ref().is_empty() {
            return Err(loc.error(name.span(), "material name must not be empty"));
        }
        if self.names.iter().any(|n| n == name.get_ref()) {
            return Err(loc.error(
                name.span(),
                format!("material {:?} is defined twice", name.get_ref()),
            ));
        }
        self.names.push(name.into_inner());
        self.materials.push(m);
        Ok(())
    }

    fn lookup(&self, name: Option<&Spanned<String>>) -> Result<u32, SceneError> {
        let Some(name) = name else { return Ok(0) };
        self.names
            .iter()
            .position(|n| !n.is_empty() && n == name.get_ref())
            .map(|i| i as u32)
            .ok_or_else(|| {
                let known: Vec<&str> = self
                    .names
                    .iter()
                    .filter(|n| !n.is_empty())
                    .map(String::as_str)
                    .collect();
                self.loc.error(
                    name.span(),
                    format!(
                        "unknown material {:?} (known: {})",
                        name.get_ref(),
                        if known.is_empty() {
                            "none defined".to_string()
                        } else {
                            known.join(", ")
                        }
                    ),
                )
            })
    }

    fn add_sphere(
        &mut self,
        center: Vec3,
        radius: f32,
        material: u32,
        light: Option<usize>,
    ) -> Result<(), SceneError> {
        let id = self
            .builder
            .add_user(
                Box::new(Spheres {
                    spheres: vec![(center, radius)],
                }),
                u32::MAX,
            )
            .map_err(|e| self.device_err(e))?;
        debug_assert_eq!(id as usize, self.primitives.len());
        self.primitives.push(Primitive {
            shape: Shape::Sphere { center, radius },
            material: Some(material),
            light,
        });
        Ok(())
    }

    fn add_quad(
        &mut self,
        corner: Vec3,
        e1: Vec3,
        e2: Vec3,
        material: u32,
        light: Option<usize>,
    ) -> Result<(), SceneError> {
        let verts = [corner, corner + e1, corner + e1 + e2, corner + e2];
        let mesh = TriangleMesh::new(&verts, vec![[0, 1, 2], [0, 2, 3]])
            .map_err(|e| self.loc.error(0..0, e.to_string()))?;
        let id = self
            .builder
            .add_triangles(Arc::new(mesh), u32::MAX)
            .map_err(|e| self.device_err(e))?;
        debug_assert_eq!(id as usize, self.primitives.len());
        self.stats.triangles += 2;
        self.stats.unique_triangles += 2;
        self.primitives.push(Primitive {
            shape: Shape::Quad {
                normal: e1.cross(e2).normalize(),
            },
            material: Some(material),
            light,
        });
        Ok(())
    }

    fn check_quad(
        &self,
        span: std::ops::Range<usize>,
        corner: Vec3,
        e1: Vec3,
        e2: Vec3,
        what: &str,
    ) -> Result<(), SceneError> {
        let area = e1.cross(e2).length();
        let finite = corner.is_finite() && e1.is_finite() && e2.is_finite();
        if !finite || area.is_nan() || area <= 0.0 {
            return Err(self.loc.error(
                span,
                format!("{what}: edge1 and edge2 span zero area (area {area})"),
            ));
        }
        Ok(())
    }

    /// Names the primitives the last table added: its `name` key, else `fallback()`.
    fn name_new_primitives(&mut self, table: &Spanned<DeValue<'_>>, fallback: impl Fn() -> String) {
        let name = table
            .get_ref()
            .get("name")
            .and_then(|v| v.get_ref().as_str());
        let name = name.map_or_else(&fallback, str::to_owned);
        let n = self.primitives.len() - self.object_names.len();
        self.object_names.extend(std::iter::repeat_n(name, n));
    }

    fn light(&mut self, kind: &str, value: &Spanned<DeValue<'_>>) -> Result<(), SceneError> {
        let loc = self.loc;
        let light = match kind {
            "point" => {
                let s: file::PointLightSection = loc.object(value)?;
                Light::Point {
                    position: s.position,
                    intensity: check_rgb(loc, &s.intensity, "intensity", None)?,
                }
            }
            "spot" => {
                let s: file::SpotLightSection = loc.object(value)?;
                let dir = *s.look_at.get_ref() - s.position;
                let Some(dir) = dir.try_normalize() else {
                    return Err(loc.error(s.look_at.span(), "spot light: look_at equals position"));
                };
                let angle = *s.cone_angle.get_ref();
                if !(angle > 0.0 && angle <= 180.0) {
                    return Err(loc.error(
                        s.cone_angle.span(),
                        format!("cone_angle must be in (0, 180] degrees, not {angle}"),
                    ));
                }
                let delta = *s.cone_delta.get_ref();
                if !(0.0..=angle).contains(&delta) {
                    return Err(loc.error(
                        s.cone_delta.span(),
                        format!("cone_delta must be in [0, cone_angle], not {delta}"),
                    ));
                }
                Light::Spot {
                    position: s.position,
                    frame: Frame::from_z(dir),
                    intensity: check_rgb(loc, &s.intensity, "intensity", None)?,
                    cos_falloff_start: (angle - delta).to_radians().cos(),
                    cos_falloff_end: angle.to_radians().cos(),
                }
            }
            "sphere" => {
                let s: file::SphereLightSection = loc.object(value)?;
                let radius = check_positive(loc, &s.radius, "sphere light radius")?;
                let radiance = check_rgb(loc, &s.radiance, "radiance", None)?;
                let i = self.lights.len();
                self.lights.push(Light::Sphere {
                    center: s.center,
                    radius,
                    radiance,
                });
                return self.add_sphere(s.center, radius, 1, Some(i));
            }
            "quad" => {
                let s: file::QuadLightSection = loc.object(value)?;
                self.check_quad(value.span(), s.corner, s.edge1, s.edge2, "quad light")?;
                let radiance = check_rgb(loc, &s.radiance, "radiance", None)?;
                let i = self.lights.len();
                self.lights.push(Light::Quad {
                    corner: s.corner,
                    edge1: s.edge1,
                    edge2: s.edge2,
                    normal: s.edge1.cross(s.edge2).normalize(),
                    radiance,
                    two_sided: s.two_sided,
                });
                return self.add_quad(s.corner, s.edge1, s.edge2, 1, Some(i));
            }
            "environment" => {
                let s: file::EnvironmentSection = loc.object(value)?;
                Light::Constant {
                    radiance: check_rgb(loc, &s.radiance, "radiance", None)?,
                }
            }
            "environment-map" => {
                let s: file::EnvironmentMapSection = loc.object(value)?;
                let path = self.dir.join(s.file.get_ref());
                self.inputs.push(path.clone());
                let image = image::read_env_exr(&path)
                    .map_err(|e| loc.error(s.file.span(), format!("{}: {e}", path.display())))?;
                let scale = match &s.scale {
                    Some(v) => check_rgb(loc, v, "scale", None)?,
                    None => Vec3::ONE,
                };
                let Some(up) = s.up.try_normalize() else {
                    return Err(loc.error(value.span(), "environment-map: up must not be zero"));
                };
                Light::Map(Box::new(EnvMap::new(Arc::new(image), scale, up)))
            }
            other => {
                return Err(loc.error(
                    value.span(),
                    format!(
                        "unknown light type {other:?} (known: point, spot, sphere, quad, environment, environment-map)"
                    ),
                ));
            }
        };
        self.lights.push(light);
        Ok(())
    }

    fn object(&mut self, kind: &str, value: &Spanned<DeValue<'_>>) -> Result<(), SceneError> {
        let loc = self.loc;
        match kind {
            "mesh" => {
                let m: file::MeshObject = loc.object(value)?;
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
                let world_from_object = match &m.transform {
                    Some(t) => transform::compose(t.get_ref())
                        .map_err(|e| loc.error(t.span(), e.to_string()))?,
                    None => Affine3A::IDENTITY,
                };
                let obj_path = self.dir.join(m.file.get_ref());
                let (child, data) = self.mesh(&obj_path, flat, &m.file)?;
                let id = self
                    .builder
                    .add_instance(&child, world_from_object, u32::MAX)
                    .map_err(|e| self.device_err(e))?;
                debug_assert_eq!(id as usize, self.primitives.len());
                self.stats.triangles += data.mesh.triangle_count();
                self.primitives.push(Primitive {
                    shape: Shape::Mesh {
                        normal_matrix: world_from_object.matrix3.inverse().transpose().into(),
                        data,
                        world_from_object,
                    },
                    material,
                    light: None,
                });
            }
            "sphere" => {
                let s: file::SphereObject = loc.object(value)?;
                let radius = check_positive(loc, &s.radius, "sphere radius")?;
                let material = self.lookup(s.material.as_ref())?;
                let light = self.emitter(material, || Light::Sphere {
                    center: s.center,
                    radius,
                    radiance: Vec3::ZERO,
                });
                self.add_sphere(s.center, radius, material, light)?;
            }
            "quad" => {
                let s: file::QuadObject = loc.object(value)?;
                self.check_quad(value.span(), s.corner, s.edge1, s.edge2, "quad")?;
                let material = self.lookup(s.material.as_ref())?;
                let light = self.emitter(material, || Light::Quad {
                    corner: s.corner,
                    edge1: s.edge1,
                    edge2: s.edge2,
                    normal: s.edge1.cross(s.edge2).normalize(),
                    radiance: Vec3::ZERO,
                    two_sided: false,
                });
                self.add_quad(s.corner, s.edge1, s.edge2, material, light)?;
            }
            "medium" => {
                let m = medium(loc, value)?;
                // The tracer carries a ray through one medium at a time.
                let ball = |m: &Medium| {
                    let (lo, hi) = m.bounds();
                    ((lo + hi) / 2.0, (hi.x - lo.x) / 2.0)
                };
                let (c, r) = ball(&m);
                if let Some(other) = self.media.iter().find(|o| {
                    let (c2, r2) = ball(o);
                    c.distance(c2) < r + r2
                }) {
                    return Err(loc.error(
                        value.span(),
                        format!(
                            "medium {:?} overlaps medium {:?}: media may not overlap",
                            m.name, other.name
                        ),
                    ));
                }
                self.media.push(m);
            }
            other => {
                return Err(loc.error(
                    value.span(),
                    format!("unknown object type {other:?} (known: mesh, sphere, quad, medium)"),
                ));
            }
        }
        Ok(())
    }

    /// Registers an emissive sphere or quad as an area light (so it is sampled).
    fn emitter(&mut self, material: u32, shape: impl FnOnce() -> Light) -> Option<usize> {
        let e = self.materials[material as usize].emission()?;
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

    /// The child scene and shading data of an OBJ file, loaded once.
    fn mesh(
        &mut self,
        path: &Path,
        flat: bool,
        span: &Spanned<PathBuf>,
    ) -> Result<(Scene, Arc<MeshData>), SceneError> {
        let key = (
            std::fs::canonicalize(path).unwrap_or_else(|_| path.to_owned()),
            flat,
        );
        if let Some(hit) = self.meshes.get(&key) {
            return Ok(hit.clone());
        }
        let obj = obj::load(path).map_err(|e| self.loc.error(span.span(), e.to_string()))?;
        self.inputs.push(path.to_owned());
        self.inputs.extend(obj.mtl_files.iter().cloned());
        let material_ids = obj
            .material_ids
            .iter()
            .map(|id| match id {
                Some(i) => self.mtl_material(obj.diffuse[*i as usize]),
                None => 0,
            })
            .collect();
        let normals = if flat {
            Vec::new()
        } else if obj.normals.is_empty() {
            MeshData::smooth_normals(&obj.mesh)
        } else {
            obj.normals.iter().map(|n| n.normalize_or_zero()).collect()
        };
        self.stats.unique_triangles += obj.mesh.triangle_count();
        let mesh = Arc::new(obj.mesh);
        let start = Instant::now();
        let mut child = SceneBuilder::new(self.device, BuildQuality::Medium, false)
            .map_err(|e| self.device_err(e))?;
        child
            .add_triangles(mesh.clone(), u32::MAX)
            .map_err(|e| self.device_err(e))?;
        let child = child.commit().map_err(|e| self.device_err(e))?;
        self.stats.build_time += start.elapsed();
        let data = Arc::new(MeshData {
            mesh,
            normals,
            material_ids,
        });
        self.meshes.insert(key, (child.clone(), data.clone()));
        Ok((child, data))
    }

    /// The diffuse material of an MTL colour (shared between equal colours).
    fn mtl_material(&mut self, kd: Vec3) -> u32 {
        let kd = kd.clamp(Vec3::ZERO, Vec3::ONE);
        let key = kd.to_array().map(f32::to_bits);
        *self.mtl.entry(key).or_insert_with(|| {
            self.materials.push(Material::Diffuse { reflectance: kd });
            self.names.push(String::new());
            (self.materials.len() - 1) as u32
        })
    }
}
