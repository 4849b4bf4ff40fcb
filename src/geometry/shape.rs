//! The surfaces a scene is made of, and the surface interaction of a hit on one.

use glam::{Affine3A, Mat3, Vec3};

use super::mesh::{Mesh, TriangleMesh};
use super::ray::{Aabb, Hit, Ray};

/// The shape of a surface.
#[derive(Debug, Clone)]
pub enum Shape {
    /// An instance of a shared mesh.
    Mesh {
        /// Index of the mesh in the scene description's meshes.
        mesh: usize,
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
    /// A parallelogram `corner + s·edge1 + t·edge2`, s, t ∈ [0, 1] (two triangles).
    Quad {
        /// One corner.
        corner: Vec3,
        /// The first edge.
        edge1: Vec3,
        /// The second edge.
        edge2: Vec3,
    },
}

impl Shape {
    /// An instance of mesh `mesh` placed by `world_from_object`.
    pub fn mesh(mesh: usize, world_from_object: Affine3A) -> Shape {
        Shape::Mesh {
            mesh,
            world_from_object,
            normal_matrix: world_from_object.matrix3.inverse().transpose().into(),
        }
    }

    /// A quad's two triangles, `[corner, +e1, +e1+e2]` and `[corner, +e1+e2, +e2]`, whose
    /// winding gives the normal `edge1 × edge2`; `None` for other shapes, and for a quad with
    /// a non-finite corner (which the loader refuses).
    pub fn quad_triangles(&self) -> Option<TriangleMesh> {
        let Shape::Quad {
            corner,
            edge1,
            edge2,
        } = *self
        else {
            return None;
        };
        let verts = [
            corner,
            corner + edge1,
            corner + edge1 + edge2,
            corner + edge2,
        ];
        TriangleMesh::new(&verts, vec![[0, 1, 2], [0, 2, 3]]).ok()
    }

    /// World-space bounds (meshes need their mesh, from `meshes`).
    pub fn bounds(&self, meshes: &[std::sync::Arc<Mesh>]) -> Aabb {
        match self {
            Shape::Mesh {
                mesh,
                world_from_object,
                ..
            } => meshes[*mesh].triangles.bounds(world_from_object),
            Shape::Sphere { center, radius } => Aabb::of_ball(*center, *radius),
            Shape::Quad {
                corner,
                edge1,
                edge2,
            } => [
                *corner + *edge1,
                *corner + *edge1 + *edge2,
                *corner + *edge2,
            ]
            .into_iter()
            .fold(Aabb::EMPTY.include(*corner), Aabb::include),
        }
    }
}

/// The closest intersection of `ray` with the sphere of `center` and `radius` strictly inside
/// `(ray.t_min, ray.t_max)`: its parameter and the (unnormalized) outward normal there.
///
/// Solves |o + t d − c|² = r² in the numerically stable form of [PBR4] pbrt-v4 §6.2.2, in
/// f64: the squares of lengths overflow f32 past 1.8·10¹⁹ (and lose their digits below
/// 10⁻¹⁹), which would make a large sphere vanish.
pub fn intersect_sphere(center: Vec3, radius: f32, ray: &Ray) -> Option<(f32, Vec3)> {
    let o = ray.origin.as_dvec3() - center.as_dvec3();
    let d = ray.dir.as_dvec3();
    let r2 = f64::from(radius) * f64::from(radius);
    let a = d.length_squared();
    let b = o.dot(d);
    let f = o - (b / a) * d;
    let disc = r2 - f.length_squared();
    if disc < 0.0 {
        return None;
    }
    let q = -(b + b.signum() * (a * disc).sqrt());
    let (t0, t1) = {
        let (x, y) = (q / a, o.length_squared() - r2);
        let y = if q != 0.0 { y / q } else { x };
        (x.min(y), x.max(y))
    };
    let t = [t0, t1]
        .into_iter()
        .map(|t| t as f32)
        .find(|&t| t > ray.t_min && t < ray.t_max)?;
    Some((t, ray.at(t) - center))
}

/// The unit normal edge1 × edge2 of a parallelogram, in f64 so that neither long edges (whose
/// product overflows f32) nor short ones (whose product underflows) lose it; `None` for
/// parallel or zero edges.
pub fn parallelogram_normal(edge1: Vec3, edge2: Vec3) -> Option<Vec3> {
    let n = edge1.as_dvec3().cross(edge2.as_dvec3());
    (n.length_squared() > 0.0).then(|| n.normalize().as_vec3())
}

/// One surface of the scene: a shape with its appearance.
#[derive(Debug, Clone)]
pub struct Surface {
    /// Its shape.
    pub shape: Shape,
    /// Material index; `None` for a mesh that uses its file's materials per triangle.
    pub material: Option<u32>,
    /// The area light it is, if any (a sphere or quad light).
    pub light: Option<usize>,
    /// Per triangle of a mesh, the light it is (`u32::MAX`: none), when any of its triangles
    /// emits (docs/design.md §3.7).
    pub triangle_lights: Option<std::sync::Arc<[u32]>>,
    /// The object's name (its `name`, else `KIND #INDEX`), for `trace`.
    pub name: String,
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
    /// Texture coordinates: a mesh's own (interpolated), else a parametrisation of the shape.
    pub uv: glam::Vec2,
    /// ∂p/∂u and ∂p/∂v in world space: how far a step in the texture coordinates moves on the
    /// surface (bump mapping's tangents, and the texture footprint of a ray cone).
    pub dpdu: Vec3,
    /// See `dpdu`.
    pub dpdv: Vec3,
    /// Material index.
    pub material: u32,
    /// The area light hit, if any.
    pub light: Option<usize>,
}

impl Surface {
    /// The interaction of `ray` with this surface at `hit` (`meshes` are the scene's).
    pub fn interaction(
        &self,
        meshes: &[std::sync::Arc<Mesh>],
        ray: &Ray,
        hit: &Hit,
    ) -> SurfaceInteraction {
        // Spheres and quads always carry their own material (the loader guarantees it).
        let own = || {
            debug_assert!(
                self.material.is_some(),
                "a non-mesh surface without a material"
            );
            self.material.unwrap_or_default()
        };
        let (p, ng, ns, material, (uv, dpdu, dpdv)) = match &self.shape {
            Shape::Mesh {
                mesh,
                world_from_object,
                normal_matrix,
            } => {
                let data = &meshes[*mesh];
                let idx = data.triangles.indices()[hit.prim as usize];
                let [a, b, c] = data.triangles.triangle(hit.prim);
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
                    let normal = |k: usize| data.normals[idx[k] as usize].decode();
                    let n = w * normal(0) + u * normal(1) + v * normal(2);
                    (*normal_matrix * n).try_normalize().unwrap_or(ng)
                };
                // Follow the shading normal's side (pbrt's convention for vertex normals).
                let ng = if ng.dot(ns) < 0.0 { -ng } else { ng };
                let material = self.material.unwrap_or_else(|| data.materials.of(hit.prim));
                let tangents = match &data.uvs {
                    Some(_) => {
                        let uvs = data.triangle_uvs(hit.prim);
                        let uv = w * uvs[0] + u * uvs[1] + v * uvs[2];
                        triangle_tangents([a, b, c], uvs, uv, ng)
                    }
                    // pbrt-v4's default (0, 0), (1, 0), (1, 1): p = a + (u + v)(b − a) + v(c − b).
                    None => (glam::Vec2::new(u + v, v), b - a, c - b),
                };
                (p, ng, ns, material, tangents)
            }
            Shape::Sphere { center, radius } => {
                let p0 = ray.at(hit.t);
                let n = (p0 - *center).normalize_or_zero();
                // Reproject onto the surface to remove the intersection's error.
                (
                    *center + *radius * n,
                    n,
                    n,
                    own(),
                    sphere_tangents(n, *radius),
                )
            }
            Shape::Quad {
                corner,
                edge1,
                edge2,
            } => {
                let n = parallelogram_normal(*edge1, *edge2).unwrap_or(Vec3::Z);
                let p = ray.at(hit.t);
                // (s, t) of p = corner + s edge1 + t edge2, in the quad's plane, by the normal
                // equations: products of four lengths, so in f64.
                let (e1, e2) = (edge1.as_dvec3(), edge2.as_dvec3());
                let d = p.as_dvec3() - corner.as_dvec3();
                let (e11, e12, e22) = (e1.dot(e1), e1.dot(e2), e2.dot(e2));
                let (d1, d2) = (d.dot(e1), d.dot(e2));
                let det = (e11 * e22 - e12 * e12).max(f64::MIN_POSITIVE);
                let uv = glam::DVec2::new(e22 * d1 - e12 * d2, e11 * d2 - e12 * d1) / det;
                (p, n, n, own(), (uv.as_vec2(), *edge1, *edge2))
            }
        };
        SurfaceInteraction {
            p,
            ng,
            ns: if ns == Vec3::ZERO { ng } else { ns },
            uv,
            dpdu,
            dpdv,
            material,
            light: match &self.triangle_lights {
                Some(table) => table
                    .get(hit.prim as usize)
                    .filter(|&&k| k != u32::MAX)
                    .map(|&k| k as usize),
                None => self.light,
            },
        }
    }
}

/// The texture coordinates at a triangle's hit and its tangents ∂p/∂u, ∂p/∂v from its world
/// corners `p` and texture coordinates `uv` (pbrt-v4 §6.5.3); a triangle whose texture
/// coordinates are degenerate gets an orthonormal pair about `ng`.
fn triangle_tangents(
    p: [Vec3; 3],
    uv: [glam::Vec2; 3],
    at: glam::Vec2,
    ng: Vec3,
) -> (glam::Vec2, Vec3, Vec3) {
    let (duv02, duv12) = (uv[0] - uv[2], uv[1] - uv[2]);
    let (dp02, dp12) = (p[0] - p[2], p[1] - p[2]);
    let det = duv02.x * duv12.y - duv02.y * duv12.x;
    let tangents = (det.abs() > 1e-12).then(|| {
        let inv = 1.0 / det;
        (
            (duv12.y * dp02 - duv02.y * dp12) * inv,
            (duv02.x * dp12 - duv12.x * dp02) * inv,
        )
    });
    match tangents {
        Some((dpdu, dpdv)) if dpdu.cross(dpdv).length_squared() > 0.0 && dpdu.is_finite() => {
            (at, dpdu, dpdv)
        }
        _ => {
            let n = if ng == Vec3::ZERO { Vec3::Z } else { ng };
            let (t, b) = n.any_orthonormal_pair();
            (at, t, b)
        }
    }
}

/// A sphere's (u, v) = (φ/2π, θ/π) at unit normal `n`, with its tangents (pbrt-v4 §6.2.2, the
/// z axis as the pole).
fn sphere_tangents(n: Vec3, radius: f32) -> (glam::Vec2, Vec3, Vec3) {
    use std::f32::consts::{PI, TAU};
    let phi = n.y.atan2(n.x).rem_euclid(TAU);
    let theta = n.z.clamp(-1.0, 1.0).acos();
    let dpdu = Vec3::new(-n.y, n.x, 0.0) * (TAU * radius);
    let dpdv = Vec3::new(n.z * phi.cos(), n.z * phi.sin(), -theta.sin()) * (PI * radius);
    let dpdu = if dpdu.length_squared() > 0.0 {
        dpdu
    } else {
        n.any_orthonormal_vector() * (TAU * radius)
    };
    (glam::Vec2::new(phi / TAU, theta / PI), dpdu, dpdv)
}
