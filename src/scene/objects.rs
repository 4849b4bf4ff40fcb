//! `[[objects]]`: meshes from OBJ files, spheres, quads and metamaterial media.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::{Affine3A, Vec3};
use toml::Spanned;
use toml::de::DeValue;

use super::cache::CachedMesh;
use super::file::{self, Locator, SceneError};
use super::{Loader, check, obj, transform};
use crate::geometry::ball_grid::BallGrid;
use crate::geometry::{Mesh, Shape};
use crate::media_bridge::medium_ball;
use crate::render::light::Light;
use metarender_media::medium::Medium;
use metarender_media::spec::MediumSpec;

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
                let mesh = self.mesh(&obj_path, flat, &m.file)?;
                self.add_surface(Shape::mesh(mesh, world_from_object), material, None, name);
            }
            "sphere" => {
                let s: file::SphereObject = loc.object(value)?;
                let radius = check::positive(loc, &s.radius, "sphere radius")?;
                let material = self.lookup(s.material.as_ref())?;
                let light = self.emitter(material, || Light::Sphere {
                    center: s.center,
                    radius,
                    radiance: Vec3::ZERO,
                });
                let shape = Shape::Sphere {
                    center: s.center,
                    radius,
                };
                self.add_surface(shape, Some(material), light, name);
            }
            "quad" => {
                let s: file::QuadObject = loc.object(value)?;
                check::quad(loc, value.span(), (s.corner, s.edge1, s.edge2), "quad")?;
                let material = self.lookup(s.material.as_ref())?;
                let light = self.emitter(material, || Light::Quad {
                    corner: s.corner,
                    edge1: s.edge1,
                    edge2: s.edge2,
                    normal: s.edge1.cross(s.edge2).normalize(),
                    radiance: Vec3::ZERO,
                    two_sided: false,
                });
                let shape = Shape::Quad {
                    corner: s.corner,
                    edge1: s.edge1,
                    edge2: s.edge2,
                };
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
        let grid = BallGrid::new(self.media.iter().map(medium_ball).collect());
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

    /// The index of the mesh of an OBJ file (with its shading), loaded once.
    fn mesh(
        &mut self,
        path: &Path,
        flat: bool,
        span: &Spanned<PathBuf>,
    ) -> Result<usize, SceneError> {
        let key = (
            std::fs::canonicalize(path).unwrap_or_else(|_| path.to_owned()),
            flat,
        );
        if let Some(&i) = self.meshes.get(&key) {
            return Ok(i);
        }
        let loc = self.loc;
        let cached = self.cache.get_or_read(key.clone(), || {
            let obj = obj::load(path).map_err(|e| loc.error(span.span(), e.to_string()))?;
            let normals = if flat {
                Vec::new()
            } else if obj.normals.is_empty() {
                Mesh::smooth_normals(&obj.mesh)
            } else {
                obj.normals.iter().map(|n| n.normalize_or_zero()).collect()
            };
            Ok(CachedMesh {
                triangles: Arc::new(obj.mesh),
                material_ids: obj.material_ids,
                diffuse: obj.diffuse,
                normals,
                mtl_files: obj.mtl_files,
                last: None,
            })
        })?;
        self.inputs.push(path.to_owned());
        self.inputs.extend(cached.mtl_files.iter().cloned());
        let material_ids = cached
            .material_ids
            .iter()
            .map(|id| match id {
                Some(i) => self.materials.mtl_diffuse(cached.diffuse[*i as usize]),
                None => self.materials.default_diffuse(),
            })
            .collect();
        let mesh = cached.mesh(material_ids);
        let i = self.geometry.meshes.len();
        self.geometry.meshes.push(mesh);
        self.meshes.insert(key, i);
        Ok(i)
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
