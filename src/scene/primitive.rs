//! What the renderer needs to shade a hit: primitives by top-level Embree geometry id, and the
//! surface interaction built from a hit.

use std::sync::Arc;

use glam::{Affine3A, Mat3, Vec3};

use crate::accel::{Hit, Ray};
use crate::geometry::TriangleMesh;

/// A triangle mesh as loaded once per file, shared by every instance of it.
#[derive(Debug, Clone)]
pub struct MeshData {
    /// The triangles, in object space.
    pub mesh: Arc<TriangleMesh>,
    /// One unit normal per vertex (object space), or empty for flat shading.
    pub normals: Vec<Vec3>,
    /// Per-triangle material index from the file's MTL colours (into the world's materials).
    pub material_ids: Vec<u32>,
}

impl MeshData {
    /// Area-weighted vertex normals, following the triangles' winding.
    pub fn smooth_normals(mesh: &TriangleMesh) -> Vec<Vec3> {
        let mut n = vec![Vec3::ZERO; mesh.vertex_count()];
        for (t, tri) in mesh.indices().iter().enumerate() {
            let [a, b, c] = mesh.triangle(t as u32);
            let face = (b - a).cross(c - a);
            for &i in tri {
                n[i as usize] += face;
            }
        }
        n.into_iter()
            .map(|v| v.try_normalize().unwrap_or(Vec3::Z))
            .collect()
    }
}

/// The shape of a primitive.
#[derive(Debug, Clone)]
pub enum Shape {
    /// An instance of a mesh.
    Mesh {
        /// The shared mesh.
        data: Arc<MeshData>,
        /// Object to world.
        world_from_object: Affine3A,
        /// Inverse transpose of its linear part, for normals.
        normal_matrix: Mat3,
    },
    /// An analytic sphere.
    Sphere {
        /// Centre.
        center: Vec3,
        /// Radius.
        radius: f32,
    },
    /// A parallelogram (two triangles) with one normal.
    Quad {
        /// Unit normal edge1 × edge2.
        normal: Vec3,
    },
}

/// One top-level geometry of the scene.
#[derive(Debug, Clone)]
pub struct Primitive {
    /// Its shape.
    pub shape: Shape,
    /// Material index; `None` for a mesh that uses its file's colours per triangle.
    pub material: Option<u32>,
    /// The area light it is, if any.
    pub light: Option<usize>,
}

/// A ray's hit, ready to shade.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfaceInteraction {
    /// The point.
    pub p: Vec3,
    /// Unit geometric normal, outward (sphere) or by winding (triangles).
    pub ng: Vec3,
    /// Unit shading normal, on the same side as `ng`.
    pub ns: Vec3,
    /// Material index.
    pub material: u32,
    /// The area light hit, if any.
    pub light: Option<usize>,
}

impl Primitive {
    /// The interaction of `ray` with this primitive at `hit`.
    pub fn interaction(&self, ray: &Ray, hit: &Hit) -> SurfaceInteraction {
        let (p, ng, ns, material) = match &self.shape {
            Shape::Mesh {
                data,
                world_from_object,
                normal_matrix,
            } => {
                let idx = data.mesh.indices()[hit.prim as usize];
                let [a, b, c] = data.mesh.triangle(hit.prim);
                let (u, v) = (hit.u, hit.v);
                let w = 1.0 - u - v;
                let (a, b, c) = (
                    world_from_object.transform_point3(a),
                    world_from_object.transform_point3(b),
                    world_from_object.transform_point3(c),
                );
                let p = w * a + u * b + v * c;
                let ng = (b - a).cross(c - a).normalize_or_zero();
                let ns = if data.normals.is_empty() {
                    ng
                } else {
                    let n = w * data.normals[idx[0] as usize]
                        + u * data.normals[idx[1] as usize]
                        + v * data.normals[idx[2] as usize];
                    (*normal_matrix * n).try_normalize().unwrap_or(ng)
                };
                // Follow the shading normal's side (pbrt's convention for vertex normals).
                let ng = if ng.dot(ns) < 0.0 { -ng } else { ng };
                let material = self
                    .material
                    .unwrap_or_else(|| data.material_ids[hit.prim as usize]);
                (p, ng, ns, material)
            }
            Shape::Sphere { center, radius } => {
                let p0 = ray.at(hit.t);
                let n = (p0 - *center).normalize_or_zero();
                // Reproject onto the surface to remove the intersection's error.
                (*center + *radius * n, n, n, self.material.unwrap_or(0))
            }
            Shape::Quad { normal } => (ray.at(hit.t), *normal, *normal, self.material.unwrap_or(0)),
        };
        let ng = if ng == Vec3::ZERO {
            -ray.dir.normalize()
        } else {
            ng
        };
        SurfaceInteraction {
            p,
            ng,
            ns: if ns == Vec3::ZERO { ng } else { ns },
            material,
            light: self.light,
        }
    }
}
