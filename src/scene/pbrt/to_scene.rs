//! The translation of pbrt-v4 directives into the TOML scene format (`docs/scene-format.md`,
//! section "pbrt-v4 scenes"), which the loader then reads like any scene file.
//!
//! Each directive is applied to the [`GraphicsState`] or becomes tables: `[render]` and
//! `[camera]` from `Film`, `Sampler`, `Integrator` and `Camera`; a `[[materials]]` table per
//! `Material`, `MakeNamedMaterial` and area light; `[[lights]]` per `LightSource`;
//! `[[objects]]` per shape, a shape inside `ObjectBegin` once with its `instances`. Whatever
//! cannot be expressed is one located warning saying whether it was skipped or approximated,
//! and every parameter the translation did not read is one too ([`ParamList`] marks what it
//! reads).
//!
//! **Handedness.** pbrt's camera space is left-handed (`LookAt` makes `right = up × dir`), the
//! scene format's camera right-handed (`right = dir × up`). Where the two disagree — every
//! plain `LookAt`; not after pbrt's customary `Scale -1 1 1` — the whole world is reflected in
//! the plane through the eye spanned by the view and up directions, which leaves the camera
//! where it is and makes the image pbrt's.

use std::collections::{HashMap, HashSet};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::{DMat4, DVec3, DVec4};

use super::Loc;
use super::graphics_state::{self, GraphicsState, MaterialRef};
use super::meshes::{self, InlineMesh};
use super::params::{Colour, Float, ParamList, SpectrumUse};
use super::parser::{Directive, Error, Param};
use super::spectra;
use crate::scene::translated::{Source, Table, Translated, matrix, num, string, vec3};

mod surface;

/// Translates the directives of a pbrt file (`path`, whose directory resolves relative file
/// names, as pbrt's search directory).
///
/// # Errors
/// The location and cause of the first error: a directive whose values make no sense (a
/// singular transform, a mesh index out of range, an unknown named material).
pub fn translate(path: &Path, directives: &[Directive]) -> Result<Translated, Error> {
    let mut b = Builder {
        path: path.to_path_buf(),
        dir: path.parent().map_or_else(PathBuf::new, Path::to_path_buf),
        stem: path.file_stem().map(|s| s.to_string_lossy().into_owned()),
        resolution: (1280, 720),
        mirror: DMat4::IDENTITY,
        ..Builder::default()
    };
    for d in directives {
        if !d.strs.is_empty() {
            let what: Vec<String> = d.strs.iter().map(|s| format!("{s:?}")).collect();
            b.what.insert(
                (d.loc.file.clone(), d.loc.line, d.loc.col),
                format!("{} {}", d.name, what.join(" ")),
            );
        }
        b.directive(d)?;
        for p in d.params.iter().filter(|p| !p.used.get()) {
            let what = d.strs.first().map_or(String::new(), |s| format!(" {s:?}"));
            b.warn(
                &p.loc,
                format!(
                    "{}{what}: parameter \"{} {}\" skipped",
                    d.name, p.ty, p.name
                ),
            );
        }
    }
    let open: Vec<Loc> = b.gs.open_blocks().cloned().collect();
    for loc in open {
        b.warn(
            &loc,
            "block not closed before the end of the file: closed there".into(),
        );
    }
    b.finish()
}

/// A texture as the scene format can take it: a constant, or a constant × an image.
#[derive(Debug, Clone)]
struct Tex {
    /// The constant, or the image's factor.
    value: DVec3,
    /// The image, where the texture is one (pbrt's `imagemap`, scaled).
    image: Option<Image>,
}

/// A pbrt `imagemap` as a `reflectance_texture` table.
#[derive(Debug, Clone)]
struct Image {
    /// The file, made absolute.
    file: PathBuf,
    /// pbrt's `uscale`, `vscale`, `udelta`, `vdelta`: (u, v) ↦ (su·u + du, sv·v + dv).
    mapping: [f64; 4],
    /// The scene format's `wrap` and `encoding`.
    wrap: &'static str,
    encoding: &'static str,
    /// The texture's name and definition, for warnings.
    name: String,
    loc: Loc,
}

impl Image {
    /// The `{ file, scale, offset, wrap, encoding }` table. pbrt's texture coordinates are the
    /// mesh files' (origin at the image's bottom-left), the table's transform glTF's (origin
    /// top-left, conjugated by v ↦ 1 − v): pbrt's (su, sv, du, dv) is scale (su, sv) and
    /// offset (du, 1 − sv − dv) there.
    fn table(&self) -> String {
        let [su, sv, du, dv] = self.mapping;
        format!(
            "{{ file = {}, scale = [{}, {}], offset = [{}, {}], wrap = {}, encoding = {} }}",
            string(&self.file.to_string_lossy()),
            num(su),
            num(sv),
            num(du),
            num(1.0 - sv - dv),
            string(self.wrap),
            string(self.encoding)
        )
    }
}

/// How a material's surfaces must be oriented (see [`Builder::orient`]).
#[derive(Debug, Clone, Copy, PartialEq)]
enum Sidedness {
    /// Two-sided: orientation does not matter.
    Any,
    /// Glass: its inside is opposite the normal.
    Dielectric,
    /// A one-sided emitter: it emits on the side of its winding normal.
    Emitter,
}

/// A shape as the scene format places it: a mesh file, or a sphere.
#[derive(Debug, Clone)]
enum Placed {
    Mesh {
        /// The object-space mesh, or the file it is in.
        source: MeshSource,
        /// Levels of Loop subdivision.
        subdivide: u32,
        /// Flat shading (pbrt shades a mesh without normals flat).
        flat: bool,
        material: String,
        sidedness: Sidedness,
        reverse: bool,
        /// Object to world (inside an object: to the object's space).
        ctm: DMat4,
        loc: Loc,
    },
    Sphere {
        radius: f64,
        material: String,
        ctm: DMat4,
        loc: Loc,
    },
}

#[derive(Debug, Clone, PartialEq, Eq, Hash)]
enum MeshSource {
    /// Written inline (index into `Builder::inline`).
    Inline(usize),
    /// A PLY file.
    File(PathBuf),
}

/// An `ObjectBegin` definition and its instances.
#[derive(Debug, Default)]
struct Object {
    shapes: Vec<Placed>,
    /// World from instance, for each `ObjectInstance`.
    instances: Vec<DMat4>,
}

#[derive(Debug, Default)]
struct Builder {
    /// The file the import started from.
    path: PathBuf,
    dir: PathBuf,
    stem: Option<String>,
    gs: GraphicsState,
    warnings: Vec<String>,
    seen: HashSet<String>,
    /// `[render]` keys, their TOML values and the directives that set them (a key set twice
    /// keeps its last value).
    render: Vec<(&'static str, String, Loc)>,
    /// `[camera]`, once `Camera` is read.
    camera: Vec<(String, String)>,
    /// The `Camera` and `Film` directives, once read.
    camera_at: Option<Loc>,
    film_at: Option<Loc>,
    /// The camera's world-from-camera matrix and parameters, kept until the film's aspect
    /// ratio is known.
    camera_def: Option<(DMat4, f64, f64, f64)>,
    resolution: (u32, u32),
    /// The reflection that makes pbrt's handedness the scene format's (see the module doc).
    mirror: DMat4,
    in_world: bool,
    /// `[[materials]]`, `[[lights]]` and `[[objects]]` tables.
    materials: Vec<Table>,
    lights: Vec<Table>,
    objects: Vec<Table>,
    /// Each directive with strings, as its tables' sources name it (`Texture "t" "spectrum"
    /// "imagemap"`), by position.
    what: HashMap<(Arc<Path>, usize, usize), String>,
    /// The `Texture` that made each image table (its text, as in a material), for the
    /// material's [`Table::within`].
    images: HashMap<String, Loc>,
    /// Each `Material` directive's name in the TOML and what [`Builder::material`] made of it.
    anonymous: Vec<(String, Option<(String, Sidedness)>)>,
    /// Named materials: what [`Builder::material`] made of them.
    named: HashMap<String, Option<(String, Sidedness)>>,
    /// Whether pbrt's default material has been written.
    default_written: bool,
    /// `AreaLightSource` emissions: radiance, two-sided, whether written, and where.
    area_lights: Vec<(DVec3, bool, bool, Loc)>,
    textures: HashMap<String, Tex>,
    inline: Vec<InlineMesh>,
    /// Meshes already written, by source and whether their winding is flipped and their
    /// normals negated.
    written: HashMap<(MeshSource, bool, bool), PathBuf>,
    objects_def: HashMap<String, Object>,
    /// The materials with a shape's alpha written so far, by material and alpha keys.
    alpha_variants: HashMap<(String, String), String>,
    object_order: Vec<String>,
    /// The object being defined.
    current_object: Option<String>,
    /// `ActiveTransform EndTime`: transforms apply to the end time only (skipped).
    end_time_only: bool,
}

fn point(m: DMat4, p: DVec3) -> DVec3 {
    m.transform_point3(p)
}

/// Whether `m` is affine, finite and invertible (the scene format takes nothing else).
fn usable(m: DMat4) -> bool {
    let det = m.determinant();
    m.row(3) == DVec4::new(0.0, 0.0, 0.0, 1.0) && det.is_finite() && det.abs() > 1e-300
}

impl Builder {
    /// A file a directive names, found as pbrt finds it (against the directory of the file
    /// the import started from) and made absolute, so that the TOML names it from anywhere.
    fn resolve(&self, file: &str) -> PathBuf {
        let path = self.dir.join(file);
        std::path::absolute(&path).unwrap_or(path)
    }

    /// Sets `[render]` key `key` to the TOML `value`, as the directive at `at` says.
    fn set(&mut self, key: &'static str, value: String, at: &Loc) {
        self.render.retain(|(k, ..)| *k != key);
        self.render.push((key, value, at.clone()));
    }

    /// Where the directive at `at` is, or the file with `default` where there is none.
    fn source_or(&self, at: Option<&Loc>, default: &str) -> Source {
        at.map_or_else(
            || Source {
                file: self.path.clone(),
                position: None,
                what: default.into(),
            },
            |loc| self.source(loc),
        )
    }

    /// Where the directive at `loc` is, as a table's source.
    fn source(&self, loc: &Loc) -> Source {
        let key = (loc.file.clone(), loc.line, loc.col);
        Source {
            file: loc.file.to_path_buf(),
            position: (loc.line > 0).then_some((loc.line, loc.col)),
            what: self.what.get(&key).cloned().unwrap_or_default(),
        }
    }

    /// The `[[materials]]` table of `body`, made by the directive at `loc`, its images
    /// located at their textures.
    fn material_table(&self, body: String, loc: &Loc) -> Table {
        let mut within = Vec::new();
        let mut from = 0;
        while let Some(i) = body[from..].find("{ file = ").map(|i| from + i) {
            let end = body[i..].find(" }").map_or(body.len(), |j| i + j + 2);
            if let Some(at) = self.images.get(&body[i..end]) {
                within.push((i..end, self.source(at)));
            }
            from = end;
        }
        Table {
            within,
            ..Table::new(body, self.source(loc))
        }
    }

    fn warn(&mut self, loc: &Loc, message: String) {
        let line = format!("{loc}: {message}");
        if self.seen.insert(line.clone()) {
            self.warnings.push(line);
        }
    }

    fn directive(&mut self, d: &Directive) -> Result<(), Error> {
        let loc = &d.loc;
        let n = &d.nums;
        let v3 = |i: usize| DVec3::new(n[i], n[i + 1], n[i + 2]);
        let transform = match d.name.as_str() {
            "Identity" => Some(None),
            "Translate" => Some(Some(DMat4::from_translation(v3(0)))),
            "Scale" => Some(Some(DMat4::from_scale(v3(0)))),
            "Rotate" => match graphics_state::rotate(n[0], v3(1)) {
                Some(m) => Some(Some(m)),
                None => return Err((loc.clone(), "Rotate: the axis is zero".into())),
            },
            "LookAt" => match graphics_state::look_at(v3(0), v3(3), v3(6)) {
                Some(m) => Some(Some(m)),
                None => {
                    return Err((
                        loc.clone(),
                        "LookAt: the eye is the target, or up is parallel to the view".into(),
                    ));
                }
            },
            "Transform" => Some(Some(graphics_state::from_pbrt_order(n))),
            "ConcatTransform" => Some(Some(graphics_state::from_pbrt_order(n))),
            _ => None,
        };
        if let Some(m) = transform {
            if self.end_time_only {
                self.warn(
                    loc,
                    format!("{} for the end time only (motion blur): skipped", d.name),
                );
                return Ok(());
            }
            match (d.name.as_str(), m) {
                ("Identity", _) => self.gs.cur.ctm = DMat4::IDENTITY,
                ("Transform", Some(m)) => self.gs.cur.ctm = m,
                (_, Some(m)) => self.gs.concat(m),
                (_, None) => {}
            }
            return Ok(());
        }
        match d.name.as_str() {
            "AttributeBegin" | "TransformBegin" => {
                self.gs.push(d.name == "TransformBegin", loc.clone());
            }
            "AttributeEnd" | "TransformEnd" => {
                if let Err(why) = self.gs.pop(d.name == "TransformEnd") {
                    self.warn(loc, format!("{} {why}", d.name));
                }
            }
            "ReverseOrientation" => self.gs.cur.reverse_orientation ^= true,
            "CoordinateSystem" => self.gs.name_coordinate_system(&d.strs[0]),
            "CoordSysTransform" => {
                if !self.gs.use_coordinate_system(&d.strs[0]) {
                    self.warn(
                        loc,
                        format!(
                            "CoordSysTransform: unknown coordinate system {:?}: skipped",
                            d.strs[0]
                        ),
                    );
                }
            }
            "ActiveTransform" => {
                self.end_time_only = d.strs[0] == "EndTime";
                if d.strs[0] != "StartTime" {
                    self.warn(loc, format!("ActiveTransform {} (motion blur): approximated by the start time's transforms", d.strs[0]));
                }
            }
            "TransformTimes" => self.warn(loc, "TransformTimes (motion blur) skipped".into()),
            "Camera" => self.camera(d)?,
            "Film" => self.film(d)?,
            "Sampler" => {
                if let Some(spp) = d.params.int("pixelsamples")? {
                    self.set("spp", spp.max(1).to_string(), loc);
                }
                if let Some(seed) = d.params.int("seed")? {
                    self.set("seed", seed.max(0).to_string(), loc);
                }
            }
            "Integrator" => self.integrator(d)?,
            "WorldBegin" => {
                self.world_begin();
            }
            "WorldEnd" => {}
            "Option" | "ColorSpace" | "PixelFilter" | "Accelerator" | "MakeNamedMedium"
            | "MediumInterface" | "Attribute" => {
                // Their parameters are not read: this warning covers them.
                for p in &d.params {
                    p.used.set(true);
                }
                let what = d.strs.first().map_or(String::new(), |s| format!(" {s:?}"));
                let how = match d.name.as_str() {
                    "PixelFilter" => "approximated by a box filter",
                    _ => "skipped",
                };
                self.warn(loc, format!("{}{what} {how}", d.name));
            }
            "Texture" => self.texture(d)?,
            "Material" => {
                let name = format!("#{}", self.anonymous.len());
                let made = self.material(&d.strs[0], &d.params, loc)?;
                if let Some((body, _)) = &made {
                    let t = self.material_table(format!("name = {}\n{body}", string(&name)), loc);
                    self.materials.push(t);
                }
                self.anonymous.push((name, made));
                self.gs.cur.material = MaterialRef::Anonymous(self.anonymous.len() - 1);
            }
            "MakeNamedMaterial" => {
                let name = d.strs[0].clone();
                let Some((kind, _)) = d.params.string("type")? else {
                    return Err((
                        loc.clone(),
                        format!("MakeNamedMaterial {name:?}: no \"string type\""),
                    ));
                };
                let made = self.material(&kind, &d.params, loc)?;
                if self.named.contains_key(&name) {
                    self.warn(loc, format!("MakeNamedMaterial {name:?} redefined: the first definition is kept, this one skipped"));
                } else {
                    if let Some((body, _)) = &made {
                        let t =
                            self.material_table(format!("name = {}\n{body}", string(&name)), loc);
                        self.materials.push(t);
                    }
                    self.named.insert(name, made);
                }
            }
            "NamedMaterial" => {
                self.gs.cur.material = MaterialRef::Named(d.strs[0].clone(), loc.clone());
            }
            "LightSource" => self.light(d)?,
            "AreaLightSource" => {
                if d.strs[0] != "diffuse" {
                    self.warn(loc, format!("AreaLightSource {:?} skipped", d.strs[0]));
                    for p in &d.params {
                        p.used.set(true);
                    }
                    self.gs.cur.area_light = None;
                    return Ok(());
                }
                let l = self.emission(&d.params, "L", loc)?;
                let two_sided = d.params.boolean("twosided")?.unwrap_or(false);
                self.area_lights.push((l, two_sided, false, loc.clone()));
                self.gs.cur.area_light = Some(self.area_lights.len() - 1);
            }
            "Shape" => self.shape(d)?,
            "ObjectBegin" => {
                if let Some(open) = &self.current_object {
                    return Err((
                        loc.clone(),
                        format!("ObjectBegin inside the definition of object {open:?}"),
                    ));
                }
                self.gs.push(false, loc.clone());
                let name = d.strs[0].clone();
                if self.objects_def.contains_key(&name) {
                    self.warn(loc, format!("ObjectBegin {name:?} redefined: its shapes are added to the first definition (approximated)"));
                } else {
                    self.object_order.push(name.clone());
                    self.objects_def.insert(name.clone(), Object::default());
                }
                self.current_object = Some(name);
            }
            "ObjectEnd" => {
                if self.current_object.take().is_none() {
                    self.warn(loc, "ObjectEnd without ObjectBegin: skipped".into());
                } else if let Err(why) = self.gs.pop(false) {
                    self.warn(loc, format!("ObjectEnd {why}"));
                }
            }
            "ObjectInstance" => {
                let at = self.mirror * self.gs.cur.ctm;
                if !usable(at) {
                    return Err((
                        loc.clone(),
                        "ObjectInstance: the transform is singular or projective".into(),
                    ));
                }
                match self.objects_def.get_mut(&d.strs[0]) {
                    Some(o) => o.instances.push(at),
                    None => {
                        return Err((
                            loc.clone(),
                            format!("ObjectInstance: no object named {:?}", d.strs[0]),
                        ));
                    }
                }
            }
            other => unreachable!("the parser knows no directive {other}"),
        }
        Ok(())
    }

    /// `WorldBegin`: resets the CTM, names `world`, fixes the handedness reflection.
    fn world_begin(&mut self) {
        self.in_world = true;
        self.gs.cur.ctm = DMat4::IDENTITY;
        self.gs.name_coordinate_system("world");
        let world_from_camera = self.camera_def.map_or(DMat4::IDENTITY, |c| c.0);
        let eye = point(world_from_camera, DVec3::ZERO);
        let forward = world_from_camera.transform_vector3(DVec3::Z);
        let up = world_from_camera.transform_vector3(DVec3::Y);
        let right = world_from_camera.transform_vector3(DVec3::X);
        let ours = forward.cross(up);
        self.mirror = match ours.try_normalize() {
            Some(n) if right.dot(n) < 0.0 => {
                // p ↦ p − 2((p − eye)·n) n
                let lin =
                    glam::DMat3::IDENTITY - 2.0 * glam::DMat3::from_cols(n * n.x, n * n.y, n * n.z);
                DMat4::from_translation(eye) * DMat4::from_mat3(lin) * DMat4::from_translation(-eye)
            }
            _ => DMat4::IDENTITY,
        };
        self.write_camera();
    }

    fn camera(&mut self, d: &Directive) -> Result<(), Error> {
        let loc = &d.loc;
        if d.strs[0] != "perspective" {
            self.warn(
                loc,
                format!(
                    "Camera {:?}: approximated by a perspective camera",
                    d.strs[0]
                ),
            );
        }
        let world_from_camera = self.gs.cur.ctm.inverse();
        if !usable(world_from_camera) || !usable(self.gs.cur.ctm) {
            return Err((
                loc.clone(),
                "Camera: the transform is singular or projective".into(),
            ));
        }
        self.gs.name_matrix("camera", world_from_camera);
        let fov = d.params.float("fov")?.unwrap_or(90.0);
        if !(fov > 0.0 && fov < 180.0) {
            return Err((loc.clone(), format!("Camera: fov {fov} is not in (0, 180)")));
        }
        let lens = d.params.float("lensradius")?.unwrap_or(0.0);
        let focus = d.params.float("focaldistance")?.unwrap_or(1e6);
        if lens < 0.0 || focus <= 0.0 {
            return Err((
                loc.clone(),
                "Camera: lensradius must be ≥ 0 and focaldistance > 0".into(),
            ));
        }
        self.camera_def = Some((world_from_camera, fov, lens, focus));
        self.camera_at = Some(loc.clone());
        Ok(())
    }

    /// `[camera]`, from the camera and the film (pbrt's `fov` is that of the shorter side; the
    /// scene format's is vertical).
    fn write_camera(&mut self) {
        let (world_from_camera, fov, lens, focus) =
            self.camera_def.unwrap_or((DMat4::IDENTITY, 90.0, 0.0, 1e6));
        let m = self.mirror * world_from_camera;
        let eye = point(m, DVec3::ZERO);
        let forward = m.transform_vector3(DVec3::Z).normalize();
        let up = m.transform_vector3(DVec3::Y);
        let (w, h) = self.resolution;
        let vfov = if w < h {
            2.0 * ((fov.to_radians() / 2.0).tan() * f64::from(h) / f64::from(w))
                .atan()
                .to_degrees()
        } else {
            fov
        };
        let mut c = vec![
            ("eye", vec3(eye)),
            ("look_at", vec3(eye + forward)),
            ("up", vec3(up)),
            ("fov", num(vfov)),
        ];
        if lens > 0.0 {
            c.extend([("lens_radius", num(lens)), ("focus_distance", num(focus))]);
        }
        self.camera = c.into_iter().map(|(k, v)| (k.to_owned(), v)).collect();
    }

    fn film(&mut self, d: &Directive) -> Result<(), Error> {
        let loc = &d.loc;
        if d.strs[0] != "rgb" {
            self.warn(
                loc,
                format!("Film {:?}: approximated by an RGB film", d.strs[0]),
            );
        }
        let x = d.params.int("xresolution")?.unwrap_or(1280);
        let y = d.params.int("yresolution")?.unwrap_or(720);
        if x <= 0 || y <= 0 || x > i64::from(u32::MAX) || y > i64::from(u32::MAX) {
            return Err((
                loc.clone(),
                format!("Film: resolution {x}×{y} is not positive"),
            ));
        }
        self.resolution = (x as u32, y as u32);
        self.film_at = Some(loc.clone());
        if let Some((name, at)) = d.params.string("filename")? {
            let default = self.stem.as_ref().map(|s| format!("{s}.exr"));
            if Some(&name) != default.as_ref() {
                self.warn(
                    &at,
                    format!("Film filename {name:?} skipped: the output is named by `render -o`"),
                );
            }
        }
        Ok(())
    }

    fn integrator(&mut self, d: &Directive) -> Result<(), Error> {
        let kind = match d.strs[0].as_str() {
            "path" | "volpath" => "path",
            "sppm" => "sppm",
            other => {
                self.warn(
                    &d.loc,
                    format!("Integrator {other:?}: approximated by \"path\""),
                );
                "path"
            }
        };
        self.set("integrator", string(kind), &d.loc);
        if let Some(depth) = d.params.int("maxdepth")? {
            self.set("max_depth", depth.clamp(1, 1000).to_string(), &d.loc);
        }
        if kind == "sppm" {
            let mut sppm = Vec::new();
            if let Some(r) = d.params.float("radius")? {
                sppm.push(format!("radius = {}", num(r)));
            }
            if let Some(p) = d.params.int("photonsperiteration")?.filter(|&p| p > 0) {
                sppm.push(format!("photons = {p}"));
            }
            if let Some(seed) = d.params.int("seed")? {
                self.set("seed", seed.max(0).to_string(), &d.loc);
            }
            if !sppm.is_empty() {
                self.set("sppm", format!("{{ {} }}", sppm.join(", ")), &d.loc);
            }
        }
        Ok(())
    }

    /// An emitter's colour `name` × `scale` (pbrt-v4: default white, RGB as it is).
    fn emission(&mut self, params: &[Param], name: &str, loc: &Loc) -> Result<DVec3, Error> {
        let scale = params.float("scale")?.unwrap_or(1.0);
        let c = match params.colour(name, SpectrumUse::Illuminant)? {
            None => DVec3::ONE,
            Some(Colour::Rgb(c, note)) => {
                if let Some(note) = note {
                    self.warn(loc, format!("\"{name}\": {note}"));
                }
                c
            }
            Some(Colour::Texture(_, at)) => {
                self.warn(
                    &at,
                    format!("\"texture {name}\": textured emission approximated by white"),
                );
                DVec3::ONE
            }
            Some(Colour::File(file, at)) => self.spectrum_file(&file, &at, name, DVec3::ONE),
        };
        Ok(c * scale)
    }

    /// A spectrum file (`"spectrum name" "file.spd"`) as RGB, approximated: read at the three
    /// wavelengths; a missing file by the named spectrum its name stands for
    /// ([`spectra::named_for_file`]), else `default`. Each case is one warning.
    fn spectrum_file(&mut self, file: &str, at: &Loc, name: &str, default: DVec3) -> DVec3 {
        let path = self.resolve(file);
        let text = std::fs::read_to_string(&path).ok();
        if let Some(text) = &text {
            if let Some(c) = spectra::from_file_text(text) {
                self.warn(at, format!("\"spectrum {name}\": file {file:?} read at 611, 549 and 464 nm: approximated"));
                return c;
            }
        }
        let why = if text.is_some() {
            "is not wavelength-value pairs"
        } else {
            "not found"
        };
        match spectra::named_for_file(file) {
            Some((named, c)) => {
                self.warn(at, format!("\"spectrum {name}\": file {file:?} {why}: approximated by pbrt-v4's named spectrum {named:?}"));
                c
            }
            None => {
                self.warn(
                    at,
                    format!(
                        "\"spectrum {name}\": file {file:?} {why}: skipped (the default {})",
                        vec3(default)
                    ),
                );
                default
            }
        }
    }

    /// A colour parameter of a material, textures reduced to constants.
    fn colour(&mut self, params: &[Param], name: &str, default: DVec3) -> Result<DVec3, Error> {
        let (c, image) = self.albedo(params, name, default)?;
        Ok(match image {
            Some(i) => self.reduce(c, &i, name),
            None => c,
        })
    }

    /// A colour parameter of a material that may be an image: the constant (an image's
    /// factor) and the image.
    fn albedo(
        &mut self,
        params: &[Param],
        name: &str,
        default: DVec3,
    ) -> Result<(DVec3, Option<Image>), Error> {
        Ok(match params.colour(name, SpectrumUse::Plain)? {
            None => (default, None),
            Some(Colour::Rgb(c, note)) => {
                if let Some(note) = note {
                    let at = params.find(name, &["spectrum"]).map(|p| p.loc.clone());
                    if let Some(at) = at {
                        self.warn(&at, format!("\"spectrum {name}\": {note}"));
                    }
                }
                (c, None)
            }
            Some(Colour::Texture(t, at)) => {
                let t = self.texture_named(&t, &at)?;
                (t.value, t.image)
            }
            Some(Colour::File(file, at)) => (self.spectrum_file(&file, &at, name, default), None),
        })
    }

    /// A float parameter of a material, textures reduced to constants.
    fn float(&mut self, params: &[Param], name: &str, default: f64) -> Result<f64, Error> {
        Ok(match params.float_or_texture(name)? {
            None => default,
            Some(Float::Value(x)) => x,
            Some(Float::Texture(t, at)) => {
                let t = self.texture_named(&t, &at)?;
                self.constant(&t, name).x
            }
        })
    }

    fn texture_named(&self, name: &str, at: &Loc) -> Result<Tex, Error> {
        match self.textures.get(name) {
            Some(t) => Ok(t.clone()),
            None => Err((at.clone(), format!("no texture named {name:?}"))),
        }
    }

    /// The constant `t` is reduced to where the scene format takes no image (`what` names the
    /// parameter): an image's factor × grey 0.5, with a warning at the image's definition.
    fn constant(&mut self, t: &Tex, what: &str) -> DVec3 {
        match &t.image {
            Some(i) => self.reduce(t.value, i, what),
            None => t.value,
        }
    }

    fn reduce(&mut self, factor: DVec3, image: &Image, what: &str) -> DVec3 {
        self.warn(
            &image.loc,
            format!(
                "Texture {:?} \"imagemap\" read as {what:?}, which takes no image here: approximated by grey 0.5 × its scale",
                image.name
            ),
        );
        0.5 * factor
    }

    /// `Texture "name" "spectrum"|"float" "class"`: a constant, a constant × an image, or
    /// (approximated) the constant nearest it.
    fn texture(&mut self, d: &Directive) -> Result<(), Error> {
        let (name, class, loc) = (&d.strs[0], d.strs[2].as_str(), &d.loc);
        let float = match d.strs[1].as_str() {
            "float" => true,
            "spectrum" | "color" => false,
            other => {
                return Err((
                    loc.clone(),
                    format!(
                        "Texture {name:?}: type {other:?} is neither \"float\" nor \"spectrum\""
                    ),
                ));
            }
        };
        let p = &d.params;
        // A texture parameter: a value, or another texture; `scale` and `amount` are float
        // textures whatever the texture's type.
        let arg = |b: &mut Builder, key: &str, default: f64, float: bool| -> Result<Tex, Error> {
            let value = |v: DVec3| Tex {
                value: v,
                image: None,
            };
            if float {
                match p.float_or_texture(key)? {
                    None => Ok(value(DVec3::splat(default))),
                    Some(Float::Value(x)) => Ok(value(DVec3::splat(x))),
                    Some(Float::Texture(t, at)) => b.texture_named(&t, &at),
                }
            } else {
                let (c, image) = b.albedo(p, key, DVec3::splat(default))?;
                Ok(Tex { value: c, image })
            }
        };
        let tex = match class {
            "constant" => arg(self, "value", 1.0, float)?,
            "scale" => {
                let (t, s) = (
                    arg(self, "tex", 1.0, float)?,
                    arg(self, "scale", 1.0, true)?,
                );
                match (t.image, s.image) {
                    (Some(i), Some(j)) => {
                        let s = self.reduce(s.value, &j, "scale");
                        Tex {
                            value: t.value * s.x,
                            image: Some(i),
                        }
                    }
                    (i, j) => Tex {
                        value: t.value * s.value.x,
                        image: i.or(j),
                    },
                }
            }
            "mix" => {
                let (t1, t2) = (
                    arg(self, "tex1", 0.0, float)?,
                    arg(self, "tex2", 1.0, float)?,
                );
                let a = arg(self, "amount", 0.5, true)?;
                let amount = self.constant(&a, "amount").x;
                match amount {
                    0.0 => t1,
                    1.0 => t2,
                    _ => Tex {
                        value: self
                            .constant(&t1, "tex1")
                            .lerp(self.constant(&t2, "tex2"), amount),
                        image: None,
                    },
                }
            }
            "checkerboard" => {
                let (t1, t2) = (
                    arg(self, "tex1", 1.0, float)?,
                    arg(self, "tex2", 0.0, float)?,
                );
                self.warn(
                    loc,
                    format!("Texture {name:?} \"checkerboard\": approximated by the mean of its two textures"),
                );
                for q in p {
                    q.used.set(true);
                }
                Tex {
                    value: 0.5 * (self.constant(&t1, "tex1") + self.constant(&t2, "tex2")),
                    image: None,
                }
            }
            "imagemap" => self.imagemap(name, p, loc)?,
            other => {
                for q in p {
                    q.used.set(true);
                }
                self.warn(
                    loc,
                    format!("Texture {name:?} {other:?}: approximated by grey 0.5"),
                );
                Tex {
                    value: DVec3::splat(0.5),
                    image: None,
                }
            }
        };
        if let Some(i) = &tex.image {
            self.images
                .entry(i.table())
                .or_insert_with(|| i.loc.clone());
        }
        self.textures.insert(name.clone(), tex);
        Ok(())
    }

    /// `Texture "name" … "imagemap"` (pbrt-v4's `ImageTexture` with its `UVMapping`): the
    /// image × `scale`, or grey 0.5 × `scale` when the file is not found.
    fn imagemap(&mut self, name: &str, p: &[Param], loc: &Loc) -> Result<Tex, Error> {
        let scale = p.float("scale")?.unwrap_or(1.0);
        let grey = Tex {
            value: DVec3::splat(0.5 * scale),
            image: None,
        };
        let Some((file, at)) = p.string("filename")? else {
            self.warn(
                loc,
                format!("Texture {name:?} \"imagemap\": no \"string filename\": approximated by grey 0.5 × scale"),
            );
            return Ok(grey);
        };
        let path = self.resolve(&file);
        if metarender_texture::resolve(&self.dir, &file).is_none() {
            self.warn(
                &at,
                format!("Texture {name:?} \"imagemap\": image {} not found: approximated by grey 0.5 × scale", path.display()),
            );
            for q in p {
                q.used.set(true);
            }
            return Ok(grey);
        }
        let mut mapping = [1.0, 1.0, 0.0, 0.0];
        for (m, key) in mapping
            .iter_mut()
            .zip(["uscale", "vscale", "udelta", "vdelta"])
        {
            if let Some(x) = p.float(key)? {
                *m = x;
            }
        }
        if let Some((m, at)) = p.string("mapping")?.filter(|(m, _)| m != "uv") {
            self.warn(
                &at,
                format!("Texture {name:?} \"imagemap\": mapping {m:?} approximated by \"uv\""),
            );
        }
        let wrap = match p.string("wrap")? {
            None => "repeat",
            Some((w, at)) => {
                match w.as_str() {
                    "repeat" => "repeat",
                    "clamp" => "clamp",
                    other => {
                        let (ours, how) = if other == "black" {
                            ("clamp", "\"clamp\" (the edge texels, not black)")
                        } else {
                            ("repeat", "\"repeat\"")
                        };
                        self.warn(
                        &at,
                        format!("Texture {name:?} \"imagemap\": wrap {other:?} approximated by {how}"),
                    );
                        ours
                    }
                }
            }
        };
        // pbrt-v4: sRGB for PNG files, linear for others, unless `encoding` says.
        let png = Path::new(&file)
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("png"));
        let encoding = match p.string("encoding")? {
            None if png => "srgb",
            None => "linear",
            Some((e, at)) => match e.as_str() {
                "sRGB" => "srgb",
                "linear" => "linear",
                other => {
                    self.warn(
                        &at,
                        format!("Texture {name:?} \"imagemap\": encoding {other:?} approximated by \"sRGB\""),
                    );
                    "srgb"
                }
            },
        };
        if let Some((f, at)) = p
            .string("filter")?
            .filter(|(f, _)| f != "bilinear" && f != "trilinear")
        {
            self.warn(
                &at,
                format!("Texture {name:?} \"imagemap\": filter {f:?} approximated by trilinear MIP mapping"),
            );
        }
        let _ = p.float("maxanisotropy")?;
        if p.boolean("invert")? == Some(true) {
            self.warn(
                loc,
                format!(
                    "Texture {name:?} \"imagemap\": \"invert\" skipped (the image is read as it is)"
                ),
            );
        }
        Ok(Tex {
            value: DVec3::splat(scale),
            image: Some(Image {
                file: path,
                mapping,
                wrap,
                encoding,
                name: name.to_owned(),
                loc: loc.clone(),
            }),
        })
    }

    /// The TOML body of a material of pbrt type `kind`, and its sidedness; `None` for
    /// `interface`, which marks a medium's boundary and is no surface.
    fn material(
        &mut self,
        kind: &str,
        p: &[Param],
        loc: &Loc,
    ) -> Result<Option<(String, Sidedness)>, Error> {
        // A reflectance × `factor` as TOML keys: `reflectance` (clamped to [0, 1]) and, where
        // it is an image and the material takes one (`images`), `reflectance_texture`.
        let refl = |b: &mut Builder,
                    key: &str,
                    default: f64,
                    factor: f64,
                    images: bool|
         -> Result<String, Error> {
            let (c, image) = b.albedo(p, key, DVec3::splat(default))?;
            let (c, image) = match image {
                Some(i) if !images => (b.reduce(c, &i, key), None),
                i => (c, i),
            };
            let c = c * factor;
            let clamped = c.clamp(DVec3::ZERO, DVec3::ONE);
            if clamped != c {
                b.warn(
                    loc,
                    format!(
                        "Material {kind:?}: {key} {} outside [0, 1]: approximated by clamping",
                        vec3(c)
                    ),
                );
            }
            let mut keys = format!("reflectance = {}\n", vec3(clamped));
            if let Some(i) = image {
                let _ = writeln!(keys, "reflectance_texture = {}", i.table());
            }
            Ok(keys)
        };
        // pbrt's roughness with `remaproughness` (α = √roughness, the scene format's meaning)
        // or without it (α as given).
        let roughness = |b: &mut Builder| -> Result<f64, Error> {
            let r = b.float(p, "roughness", 0.0)?;
            let u = b.float(p, "uroughness", r)?;
            let v = b.float(p, "vroughness", r)?;
            if u != v {
                b.warn(loc, format!("Material {kind:?}: anisotropic roughness ({u}, {v}) approximated by their mean"));
            }
            let r = 0.5 * (u + v);
            let remap = p.boolean("remaproughness")?.unwrap_or(true);
            Ok(if remap {
                r.max(0.0)
            } else {
                r.max(0.0).powi(2)
            })
        };
        let eta = |b: &mut Builder, default: f64| -> Result<f64, Error> {
            match p.float_or_texture("eta") {
                Ok(Some(Float::Value(x))) => Ok(x),
                _ => {
                    let c = b.colour(p, "eta", DVec3::splat(default))?;
                    if c.max_element() - c.min_element() > 1e-9 {
                        b.warn(loc, format!("Material {kind:?}: dispersion (eta {}) approximated by the green index", vec3(c)));
                    }
                    Ok(c.y)
                }
            }
        };
        let (body, sidedness) = match kind {
            "diffuse" => (
                format!(
                    "type = \"diffuse\"\n{}",
                    refl(self, "reflectance", 0.5, 1.0, true)?
                ),
                Sidedness::Any,
            ),
            "coateddiffuse" => {
                let r = refl(self, "reflectance", 0.5, 1.0, true)?;
                let rough = roughness(self)?;
                let e = eta(self, 1.5)?;
                (
                    format!(
                        "type = \"coated-diffuse\"\n{r}roughness = {}\neta = {}\n",
                        num(rough),
                        num(e.max(1.0))
                    ),
                    Sidedness::Any,
                )
            }
            "conductor" | "coatedconductor" => {
                if kind == "coatedconductor" {
                    self.warn(loc, "Material \"coatedconductor\": approximated by its conductor without the coat".into());
                }
                let (eta_key, k_key, r_key) = if kind == "conductor" {
                    ("eta", "k", "reflectance")
                } else {
                    ("conductor.eta", "conductor.k", "reflectance")
                };
                let rough = if kind == "conductor" {
                    roughness(self)?
                } else {
                    self.float(p, "conductor.roughness", 0.0)?
                };
                let body = if p.colour(r_key, SpectrumUse::Plain)?.is_some() {
                    refl(self, r_key, 1.0, 1.0, false)?
                } else {
                    let cu_eta = DVec3::new(0.3188, 0.9656, 1.1574);
                    let cu_k = DVec3::new(3.1047, 2.5776, 2.4530);
                    let e = self.colour(p, eta_key, cu_eta)?.max(DVec3::splat(1e-4));
                    let k = self.colour(p, k_key, cu_k)?.max(DVec3::ZERO);
                    format!("eta = {}\nk = {}\n", vec3(e), vec3(k))
                };
                (
                    format!("type = \"conductor\"\n{body}roughness = {}\n", num(rough)),
                    Sidedness::Any,
                )
            }
            "dielectric" | "thindielectric" => {
                let e = eta(self, 1.5)?;
                if kind == "dielectric" && roughness(self)? > 0.0 {
                    self.warn(
                        loc,
                        "Material \"dielectric\": rough glass approximated by smooth glass".into(),
                    );
                }
                let thin = if kind == "thindielectric" {
                    "thin = true\n"
                } else {
                    ""
                };
                (
                    format!(
                        "type = \"dielectric\"\neta = {}\n{thin}",
                        num(e.max(1.0 + 1e-6))
                    ),
                    Sidedness::Dielectric,
                )
            }
            "diffusetransmission" => {
                let scale = self.float(p, "scale", 1.0)?;
                let r = refl(self, "reflectance", 0.25, scale, true)?;
                self.warn(loc, "Material \"diffusetransmission\": approximated by \"diffuse\" (its transmission is lost)".into());
                let _ = self.colour(p, "transmittance", DVec3::splat(0.25))?;
                (format!("type = \"diffuse\"\n{r}"), Sidedness::Any)
            }
            "mix" => {
                let Some((names, at)) = p.strings("materials") else {
                    return Err((
                        loc.clone(),
                        "Material \"mix\": no \"string materials\"".into(),
                    ));
                };
                if names.len() != 2 {
                    return Err((
                        at,
                        "Material \"mix\": \"string materials\" takes two names".into(),
                    ));
                }
                let amount = self.float(p, "amount", 0.5)?;
                return self.mix(&names, amount, &at, loc);
            }
            "interface" => return Ok(None),
            other => {
                for q in p {
                    q.used.set(true);
                }
                self.warn(
                    loc,
                    format!("Material {other:?}: approximated by grey diffuse"),
                );
                (
                    "type = \"diffuse\"\nreflectance = 0.5\n".into(),
                    Sidedness::Any,
                )
            }
        };
        // pbrt-v4 tilts the shading normal by the normal map where a material has both.
        let (bump, normal) = (self.displacement(p)?, self.normal_map(p)?);
        let tilt = if normal.is_empty() { bump } else { normal };
        Ok(Some((body + &tilt, sidedness)))
    }

    fn light(&mut self, d: &Directive) -> Result<(), Error> {
        let (p, loc) = (&d.params, &d.loc);
        let m = self.mirror * self.gs.cur.ctm;
        let v = |key: &str, default: DVec3| -> DVec3 {
            p.nums(key, &["point3", "vector3"])
                .map_or(default, |(n, _)| DVec3::new(n[0], n[1], n[2]))
        };
        let table = match d.strs[0].as_str() {
            "point" => {
                let mut i = self.emission(p, "I", loc)?;
                if let Some(power) = p.float("power")?.filter(|&x| x > 0.0) {
                    i *= power / (4.0 * std::f64::consts::PI);
                }
                let from = point(m, v("from", DVec3::ZERO));
                format!(
                    "type = \"point\"\nposition = {}\nintensity = {}\n",
                    vec3(from),
                    vec3(i)
                )
            }
            "spot" => {
                let mut i = self.emission(p, "I", loc)?;
                let cone = p.float("coneangle")?.unwrap_or(30.0);
                let delta = p.float("conedeltaangle")?.unwrap_or(5.0).clamp(0.0, cone);
                if let Some(power) = p.float("power")?.filter(|&x| x > 0.0) {
                    let (start, end) = ((cone - delta).to_radians().cos(), cone.to_radians().cos());
                    i *= power / (2.0 * std::f64::consts::PI * (1.0 - 0.5 * (start + end)));
                }
                let from = point(m, v("from", DVec3::ZERO));
                let to = point(m, v("to", DVec3::Z));
                format!(
                    "type = \"spot\"\nposition = {}\nlook_at = {}\nintensity = {}\ncone_angle = {}\ncone_delta = {}\n",
                    vec3(from),
                    vec3(to),
                    vec3(i),
                    num(cone.clamp(1e-3, 180.0)),
                    num(delta)
                )
            }
            "distant" => {
                let mut l = self.emission(p, "L", loc)?;
                if let Some(e) = p.float("illuminance")?.filter(|&x| x > 0.0) {
                    l *= e;
                }
                let dir = m.transform_vector3(v("to", DVec3::Z) - v("from", DVec3::ZERO));
                format!(
                    "type = \"distant\"\ndirection = {}\nirradiance = {}\n",
                    vec3(dir),
                    vec3(l)
                )
            }
            "infinite" => {
                let l = self.emission(p, "L", loc)?;
                match p.string("filename")? {
                    None => format!("type = \"environment\"\nradiance = {}\n", vec3(l)),
                    Some((file, at)) => {
                        self.warn(&at, "LightSource \"infinite\": pbrt's equal-area octahedral image read as an equirectangular map: approximated".into());
                        let up = m.transform_vector3(DVec3::Z);
                        let path = self.resolve(&file);
                        format!(
                            "type = \"environment-map\"\nfile = {}\nscale = {}\nup = {}\n",
                            string(&path.to_string_lossy()),
                            vec3(l),
                            vec3(up)
                        )
                    }
                }
            }
            other => {
                for q in p {
                    q.used.set(true);
                }
                self.warn(loc, format!("LightSource {other:?} skipped"));
                return Ok(());
            }
        };
        self.lights.push(Table::new(table, self.source(loc)));
        Ok(())
    }

    /// The TOML material name of the current state (an area light's emission where one is
    /// on), and its sidedness; `None` for pbrt's `interface` (no surface).
    fn current_material(&mut self, loc: &Loc) -> Result<Option<(String, Sidedness)>, Error> {
        if let Some(i) = self.gs.cur.area_light {
            let (l, two_sided, written, _) = self.area_lights[i];
            let name = format!("area light #{i}");
            if !written {
                self.materials.push(Table::new(
                    format!(
                        "name = {}\ntype = \"emissive\"\nradiance = {}\ntwo_sided = {two_sided}\n",
                        string(&name),
                        vec3(l)
                    ),
                    self.source(&self.area_lights[i].3),
                ));
                self.area_lights[i].2 = true;
            }
            let side = if two_sided {
                Sidedness::Any
            } else {
                Sidedness::Emitter
            };
            return Ok(Some((name, side)));
        }
        let (name, made) = match self.gs.cur.material.clone() {
            MaterialRef::Default => {
                if !self.default_written {
                    self.materials.push(Table::new(
                        "name = \"pbrt default\"\ntype = \"diffuse\"\nreflectance = 0.5\n".into(),
                        self.source_or(None, "pbrt's default material"),
                    ));
                    self.default_written = true;
                }
                ("pbrt default".to_owned(), Some(Sidedness::Any))
            }
            MaterialRef::Anonymous(i) => {
                let (n, made) = &self.anonymous[i];
                (n.clone(), made.as_ref().map(|m| m.1))
            }
            MaterialRef::Named(n, at) => match self.named.get(&n) {
                Some(made) => (n.clone(), made.as_ref().map(|m| m.1)),
                None => return Err((at, format!("NamedMaterial: no material named {n:?}"))),
            },
        };
        match made {
            Some(side) => Ok(Some((name, side))),
            None => {
                self.warn(loc, "Shape with material \"interface\" (a medium boundary) skipped: media are not imported".into());
                Ok(None)
            }
        }
    }

    fn shape(&mut self, d: &Directive) -> Result<(), Error> {
        let (p, loc) = (&d.params, &d.loc);
        let kind = d.strs[0].as_str();
        if !matches!(
            kind,
            "trianglemesh" | "plymesh" | "loopsubdiv" | "bilinearmesh" | "sphere" | "disk"
        ) {
            for q in p {
                q.used.set(true);
            }
            self.warn(loc, format!("Shape {kind:?} skipped"));
            return Ok(());
        }
        let alpha = self.alpha(p)?;
        if alpha == surface::Alpha::Hole {
            self.warn(
                loc,
                format!("Shape {kind:?} with alpha 0 (invisible) skipped"),
            );
            for q in p {
                q.used.set(true);
            }
            return Ok(());
        }
        let Some((material, sidedness)) = self.current_material(loc)? else {
            for q in p {
                q.used.set(true);
            }
            return Ok(());
        };
        let material = match &alpha {
            surface::Alpha::Keys(keys) => self.with_alpha(&material, keys, kind, loc),
            _ => material,
        };
        let ctm = self.gs.cur.ctm;
        if !usable(ctm) {
            return Err((
                loc.clone(),
                format!("Shape {kind:?}: the transform is singular or projective"),
            ));
        }
        let reverse = self.gs.cur.reverse_orientation;
        let placed = if kind == "sphere" {
            let radius = p.float("radius")?.unwrap_or(1.0);
            if radius <= 0.0 {
                return Err((
                    loc.clone(),
                    format!("Shape \"sphere\": radius {radius} is not positive"),
                ));
            }
            let r = radius;
            let (zmin, zmax, phimax) = (p.float("zmin")?, p.float("zmax")?, p.float("phimax")?);
            let partial = zmin.is_some_and(|z| z > -r)
                || zmax.is_some_and(|z| z < r)
                || phimax.is_some_and(|f| f < 360.0);
            if partial {
                self.warn(loc, "Shape \"sphere\": a partial sphere (zmin, zmax, phimax) approximated by the whole sphere".into());
            }
            if reverse && sidedness == Sidedness::Emitter {
                self.warn(loc, "Shape \"sphere\": ReverseOrientation (emission inwards) approximated by outward emission".into());
            }
            Placed::Sphere {
                radius,
                material,
                ctm,
                loc: loc.clone(),
            }
        } else {
            let (source, subdivide, flat) = self.mesh_source(kind, p, loc)?;
            Placed::Mesh {
                source,
                subdivide,
                flat,
                material,
                sidedness,
                reverse,
                ctm,
                loc: loc.clone(),
            }
        };
        match &self.current_object {
            Some(o) => {
                let o = o.clone();
                self.objects_def
                    .get_mut(&o)
                    .expect("defined at ObjectBegin")
                    .shapes
                    .push(placed);
            }
            None => {
                let mirror = self.mirror;
                self.place(&placed, &[mirror], loc)?;
            }
        }
        Ok(())
    }

    /// The mesh of a `Shape`: inline (checked here) or a PLY file; its subdivision levels, and
    /// whether it is shaded flat.
    fn mesh_source(
        &mut self,
        kind: &str,
        p: &[Param],
        loc: &Loc,
    ) -> Result<(MeshSource, u32, bool), Error> {
        if kind == "plymesh" {
            let Some((file, at)) = p.string("filename")? else {
                return Err((
                    loc.clone(),
                    "Shape \"plymesh\": no \"string filename\"".into(),
                ));
            };
            let path = self.resolve(&file);
            if let Err(e) = crate::util::input::check_regular(&path) {
                return Err((
                    at,
                    format!("Shape \"plymesh\": {}: {}", path.display(), e.message),
                ));
            }
            let flat = !ply_has_normals(&path);
            return Ok((MeshSource::File(path), 0, flat));
        }
        if kind == "disk" {
            let radius = p.float("radius")?.unwrap_or(1.0);
            let inner = p.float("innerradius")?.unwrap_or(0.0);
            let height = p.float("height")?.unwrap_or(0.0);
            let phimax = p.float("phimax")?.unwrap_or(360.0);
            if !(radius > 0.0 && inner >= 0.0 && inner < radius && phimax > 0.0) {
                return Err((
                    loc.clone(),
                    format!(
                        "Shape \"disk\": radius {radius}, innerradius {inner}, phimax {phimax} make no disk"
                    ),
                ));
            }
            self.warn(
                loc,
                format!(
                    "Shape \"disk\": approximated by {} triangles of its area",
                    meshes::DISK_SEGMENTS
                ),
            );
            self.inline
                .push(meshes::disk(height, radius, inner, phimax));
            return Ok((MeshSource::Inline(self.inline.len() - 1), 0, true));
        }
        let Some((pos, _)) = p.nums("P", &["point3"]) else {
            return Err((loc.clone(), format!("Shape {kind:?}: no \"point3 P\"")));
        };
        let positions: Vec<[f32; 3]> = pos
            .chunks(3)
            .map(|c| [c[0] as f32, c[1] as f32, c[2] as f32])
            .collect();
        let nv = positions.len();
        let per = if kind == "bilinearmesh" { 4 } else { 3 };
        let indices: Vec<u32> = match p.nums("indices", &["integer"]) {
            Some((ix, at)) => {
                if ix.len() % per != 0 {
                    return Err((
                        at.clone(),
                        format!(
                            "Shape {kind:?}: {} indices are not a multiple of {per}",
                            ix.len()
                        ),
                    ));
                }
                if let Some(bad) = ix.iter().find(|&&i| i < 0.0 || i >= nv as f64) {
                    return Err((
                        at.clone(),
                        format!(
                            "Shape {kind:?}: index {bad} out of range (the mesh has {nv} vertices)"
                        ),
                    ));
                }
                ix.iter().map(|&i| i as u32).collect()
            }
            None if nv == per => (0..per as u32).collect(),
            None => {
                return Err((
                    loc.clone(),
                    format!("Shape {kind:?}: no \"integer indices\""),
                ));
            }
        };
        let per_vertex = |key: &str, types: &[&str], n: usize| -> Result<Option<Vec<f64>>, Error> {
            match p.nums(key, types) {
                Some((v, _)) if v.len() == n * nv => Ok(Some(v.to_vec())),
                Some((v, at)) => Err((
                    at.clone(),
                    format!(
                        "Shape {kind:?}: {} values of {key:?} for {nv} vertices",
                        v.len()
                    ),
                )),
                None => Ok(None),
            }
        };
        let normals = per_vertex("N", &["normal3"], 3)?.map(|v| {
            v.chunks(3)
                .map(|c| [c[0] as f32, c[1] as f32, c[2] as f32])
                .collect::<Vec<_>>()
        });
        let uvs = per_vertex("uv", &["point2"], 2)?.map(|v| {
            v.chunks(2)
                .map(|c| [c[0] as f32, c[1] as f32])
                .collect::<Vec<_>>()
        });
        let (triangles, subdivide, flat) = match kind {
            "loopsubdiv" => {
                let levels = p.int("levels")?.unwrap_or(3);
                if !(0..=12).contains(&levels) {
                    return Err((
                        loc.clone(),
                        format!("Shape \"loopsubdiv\": levels {levels} not in 0..=12"),
                    ));
                }
                (
                    indices.chunks(3).map(|t| [t[0], t[1], t[2]]).collect(),
                    levels as u32,
                    false,
                )
            }
            "bilinearmesh" => {
                self.warn(
                    loc,
                    "Shape \"bilinearmesh\": each bilinear patch approximated by two triangles"
                        .into(),
                );
                // pbrt's patch p00 p10 p01 p11: triangles (p00, p10, p11) and (p00, p11, p01).
                let t = indices
                    .chunks(4)
                    .flat_map(|q| [[q[0], q[1], q[3]], [q[0], q[3], q[2]]])
                    .collect();
                (t, 0, normals.is_none())
            }
            _ => (
                indices.chunks(3).map(|t| [t[0], t[1], t[2]]).collect(),
                0,
                normals.is_none(),
            ),
        };
        self.inline.push(InlineMesh {
            positions,
            indices: triangles,
            normals,
            uvs,
        });
        Ok((MeshSource::Inline(self.inline.len() - 1), subdivide, flat))
    }

    /// Whether a mesh of `sidedness` placed by `world` (with `reverse`) must have its winding
    /// flipped, and its normals negated, to face as pbrt's: pbrt flips a triangle's normal
    /// under `ReverseOrientation` and keeps it outward under a transform that swaps
    /// handedness; the renderer's emitters and flat-shaded glass take the winding in world
    /// space, its vertex normals (and computed smooth ones) the object's winding moved by the
    /// normal matrix.
    fn orient(
        sidedness: Sidedness,
        world: DMat4,
        reverse: bool,
        flat: bool,
        normals: bool,
    ) -> (bool, bool) {
        let swaps = world.determinant() < 0.0;
        match sidedness {
            Sidedness::Any => (false, false),
            Sidedness::Emitter => (reverse ^ swaps, reverse),
            Sidedness::Dielectric if normals => (false, reverse),
            Sidedness::Dielectric if flat => (reverse ^ swaps, false),
            Sidedness::Dielectric => (reverse, false),
        }
    }

    /// Writes the `[[objects]]` tables of `placed`, once per placement in `at` (world from
    /// its space: the reflection, then an instance's transform).
    fn place(&mut self, placed: &Placed, at: &[DMat4], loc: &Loc) -> Result<(), Error> {
        match placed {
            Placed::Sphere {
                radius,
                material,
                ctm,
                ..
            } => {
                for a in at {
                    let m = *a * *ctm;
                    let center = point(m, DVec3::ZERO);
                    let scales = DVec3::new(
                        m.x_axis.truncate().length(),
                        m.y_axis.truncate().length(),
                        m.z_axis.truncate().length(),
                    );
                    if scales.max_element() - scales.min_element() > 1e-4 * scales.max_element() {
                        self.warn(loc, "Shape \"sphere\" under a non-uniform scale approximated by a sphere of the mean radius".into());
                    }
                    let r = radius * (scales.x + scales.y + scales.z) / 3.0;
                    let t = format!(
                        "type = \"sphere\"\ncenter = {}\nradius = {}\nmaterial = {}\n",
                        vec3(center),
                        num(r),
                        string(material)
                    );
                    self.objects.push(Table::new(t, self.source(loc)));
                }
            }
            Placed::Mesh {
                source,
                subdivide,
                flat,
                material,
                sidedness,
                reverse,
                ctm,
                loc,
            } => {
                let first = at[0] * *ctm;
                let has_normals = match source {
                    MeshSource::Inline(i) => self.inline[*i].normals.is_some(),
                    MeshSource::File(_) => !*flat,
                };
                let (flip, negate) = Self::orient(
                    *sidedness,
                    first,
                    *reverse,
                    *flat && *subdivide == 0,
                    has_normals,
                );
                let file = self.mesh_file(source, (flip, negate), loc)?;
                let mut t = format!(
                    "type = \"mesh\"\nfile = {}\nmaterial = {}\nshading = {}\ntransform = [{}]\n",
                    string(&file.to_string_lossy()),
                    string(material),
                    if *flat && *subdivide == 0 {
                        "\"flat\""
                    } else {
                        "\"smooth\""
                    },
                    matrix(if at.len() == 1 { first } else { *ctm })
                );
                if *subdivide > 0 {
                    let _ = writeln!(t, "subdivide = {subdivide}");
                }
                if at.len() > 1 {
                    let list: Vec<String> =
                        at.iter().map(|a| format!("[{}]", matrix(*a))).collect();
                    let _ = writeln!(t, "instances = [{}]", list.join(", "));
                }
                self.objects.push(Table::new(t, self.source(loc)));
            }
        }
        Ok(())
    }

    /// The file of a mesh, written (inline meshes) or copied with its winding reversed
    /// (`flip`) and its vertex normals negated (`negate`), each on its own: a mesh without
    /// normals that must only have them negated is the file as it is.
    fn mesh_file(
        &mut self,
        source: &MeshSource,
        (flip, negate): (bool, bool),
        loc: &Loc,
    ) -> Result<PathBuf, Error> {
        let fail = |e: String| (loc.clone(), e);
        let oriented = |m: InlineMesh| InlineMesh {
            indices: if flip {
                m.indices.iter().map(|&[a, b, c]| [a, c, b]).collect()
            } else {
                m.indices
            },
            normals: m.normals.map(|n| {
                if negate {
                    n.iter().map(|v| v.map(|x| -x)).collect()
                } else {
                    n
                }
            }),
            ..m
        };
        let key = (source.clone(), flip, negate);
        if let Some(p) = self.written.get(&key) {
            return Ok(p.clone());
        }
        let mesh = match source {
            MeshSource::Inline(i) => {
                let m = &self.inline[*i];
                InlineMesh {
                    positions: m.positions.clone(),
                    indices: m.indices.clone(),
                    normals: m.normals.clone(),
                    uvs: m.uvs.clone(),
                }
            }
            MeshSource::File(path) if !(flip || negate && ply_has_normals(path)) => {
                return Ok(path.clone());
            }
            MeshSource::File(path) => {
                let b = metarender_meshio::load_ply(path).map_err(|e| fail(e.to_string()))?;
                InlineMesh {
                    positions: b.positions.points().to_vec(),
                    indices: b.indices,
                    normals: b.normals,
                    uvs: b.uvs,
                }
            }
        };
        let path = meshes::write(oriented(mesh)).map_err(fail)?;
        self.written.insert(key, path.clone());
        Ok(path)
    }

    /// The TOML scene.
    fn finish(mut self) -> Result<Translated, Error> {
        if !self.in_world {
            self.world_begin();
        }
        for name in std::mem::take(&mut self.object_order) {
            let o = self.objects_def.remove(&name).expect("listed");
            if o.instances.is_empty() {
                continue;
            }
            for s in &o.shapes {
                let loc = match s {
                    Placed::Mesh { loc, .. } | Placed::Sphere { loc, .. } => loc.clone(),
                };
                if let Placed::Mesh {
                    sidedness: Sidedness::Emitter,
                    ..
                } = s
                {
                    self.warn(&loc, "area light in an object instance: approximated by a non-sampled emitter per instance".into());
                }
                self.place(s, &o.instances, &loc)?;
            }
        }
        let (w, h) = self.resolution;
        let film = self.source_or(self.film_at.as_ref(), "pbrt's default film (1280×720)");
        let mut render = vec![
            ("width".to_owned(), w.to_string(), film.clone()),
            ("height".to_owned(), h.to_string(), film),
        ];
        render.extend(
            self.render
                .iter()
                .map(|(k, v, at)| ((*k).to_owned(), v.clone(), self.source(at))),
        );
        let camera = self.source_or(self.camera_at.as_ref(), "pbrt's default camera");
        let camera = self
            .camera
            .iter()
            .map(|(k, v)| (k.clone(), v.clone(), camera.clone()))
            .collect();
        Ok(Translated::new(
            "Translated from pbrt-v4 by metarender (src/scene/pbrt).",
            render,
            camera,
            [&self.materials, &self.lights, &self.objects],
            self.warnings,
        ))
    }
}

/// Whether the PLY file's header declares vertex normals (pbrt shades a mesh without them
/// flat). Reads the header only.
fn ply_has_normals(path: &Path) -> bool {
    use std::io::{BufRead, BufReader};
    let Ok(f) = std::fs::File::open(path) else {
        return false;
    };
    BufReader::new(f)
        .lines()
        .take(200)
        .map_while(Result::ok)
        .take_while(|l| l.trim() != "end_header")
        .any(|l| l.split_whitespace().last() == Some("nx"))
}
