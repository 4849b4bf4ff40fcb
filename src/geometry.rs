//! Triangle meshes as the accelerators read them.

use glam::Vec3;

/// Why a mesh was rejected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MeshError {
    /// A vertex coordinate is NaN or infinite.
    #[error("vertex {index} is not finite ({x}, {y}, {z})")]
    NonFiniteVertex {
        /// Zero-based vertex index.
        index: usize,
        /// Its coordinates.
        x: f32,
        /// Its coordinates.
        y: f32,
        /// Its coordinates.
        z: f32,
    },
    /// A triangle names a vertex that does not exist.
    #[error("triangle {triangle} uses vertex {vertex}, but the mesh has {count} vertices")]
    IndexOutOfRange {
        /// Zero-based triangle index.
        triangle: usize,
        /// The offending vertex index.
        vertex: u32,
        /// How many vertices there are.
        count: usize,
    },
    /// More vertices or triangles than 32-bit indices can address.
    #[error("mesh too large: {0} elements")]
    TooLarge(usize),
}

/// A validated triangle mesh: every vertex finite, every index in range.
///
/// Positions are stored flat with one float of padding, so Embree may read the last vertex
/// with a 16-byte load while sharing the buffer in place.
#[derive(Debug, Clone, PartialEq)]
pub struct TriangleMesh {
    positions: Vec<f32>,
    indices: Vec<[u32; 3]>,
}

impl TriangleMesh {
    /// Checks and stores a mesh.
    ///
    /// # Errors
    /// [`MeshError`] for a non-finite vertex, an index out of range, or a mesh over 2³² elements.
    pub fn new(positions: &[Vec3], indices: Vec<[u32; 3]>) -> Result<Self, MeshError> {
        for n in [positions.len(), indices.len()] {
            if u32::try_from(n).is_err() {
                return Err(MeshError::TooLarge(n));
            }
        }
        if let Some((index, p)) = positions.iter().enumerate().find(|(_, p)| !p.is_finite()) {
            return Err(MeshError::NonFiniteVertex {
                index,
                x: p.x,
                y: p.y,
                z: p.z,
            });
        }
        for (triangle, tri) in indices.iter().enumerate() {
            if let Some(&vertex) = tri.iter().find(|&&v| v as usize >= positions.len()) {
                return Err(MeshError::IndexOutOfRange {
                    triangle,
                    vertex,
                    count: positions.len(),
                });
            }
        }
        let mut flat = Vec::with_capacity(3 * positions.len() + 1);
        flat.extend(positions.iter().flat_map(|p| p.to_array()));
        flat.push(0.0);
        Ok(TriangleMesh {
            positions: flat,
            indices,
        })
    }

    /// Number of vertices.
    pub fn vertex_count(&self) -> usize {
        self.positions.len() / 3
    }

    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.indices.len()
    }

    /// Vertex `i`.
    pub fn position(&self, i: u32) -> Vec3 {
        let i = 3 * i as usize;
        Vec3::new(
            self.positions[i],
            self.positions[i + 1],
            self.positions[i + 2],
        )
    }

    /// The three corners of triangle `t`.
    pub fn triangle(&self, t: u32) -> [Vec3; 3] {
        self.indices[t as usize].map(|i| self.position(i))
    }

    /// The triangles' vertex indices.
    pub fn indices(&self) -> &[[u32; 3]] {
        &self.indices
    }

    /// `x y z` per vertex, then one float of padding.
    pub fn padded_positions(&self) -> &[f32] {
        &self.positions
    }
}

/// Analytic spheres, intersected in Rust through Embree's user-geometry callbacks.
#[derive(Debug, Clone, PartialEq)]
pub struct Spheres {
    /// Centre and radius of each sphere.
    pub spheres: Vec<(Vec3, f32)>,
}

impl crate::accel::embree::UserGeometry for Spheres {
    fn count(&self) -> u32 {
        u32::try_from(self.spheres.len()).unwrap_or(u32::MAX)
    }

    fn bounds(&self, prim: u32) -> crate::accel::Aabb {
        let (c, r) = self.spheres[prim as usize];
        crate::accel::Aabb {
            min: c - Vec3::splat(r),
            max: c + Vec3::splat(r),
        }
    }

    fn intersect(
        &self,
        prim: u32,
        ray: &crate::accel::Ray,
    ) -> Option<crate::accel::embree::UserHit> {
        let (c, r) = self.spheres[prim as usize];
        // Solve |o + t d − c|² = r² in the numerically stable form (pbrt-v4 §6.2.2).
        let o = ray.origin - c;
        let a = ray.dir.length_squared();
        let b = o.dot(ray.dir);
        let f = o - (b / a) * ray.dir;
        let disc = r * r - f.length_squared();
        if disc < 0.0 {
            return None;
        }
        let q = -(b + b.signum() * (a * disc).sqrt());
        let (t0, t1) = {
            let (x, y) = (q / a, o.length_squared() - r * r);
            let y = if q != 0.0 { y / q } else { x };
            (x.min(y), x.max(y))
        };
        let t = [t0, t1]
            .into_iter()
            .find(|&t| t > ray.t_min && t < ray.t_max)?;
        let ng = ray.at(t) - c;
        Some(crate::accel::embree::UserHit {
            t,
            ng,
            u: 0.0,
            v: 0.0,
        })
    }
}
