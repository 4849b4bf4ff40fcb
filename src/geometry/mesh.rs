//! Triangle meshes: the validated buffers the accelerators read ([`TriangleMesh`]) and the
//! shading data that goes with them ([`Mesh`]).

use std::sync::Arc;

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

/// A mesh as loaded once per file and shared by every instance of it: the triangles, with
/// their shading data.
#[derive(Debug, Clone)]
pub struct Mesh {
    /// The triangles, in object space (shared with the back-ends, which read them in place).
    pub triangles: Arc<TriangleMesh>,
    /// One unit normal per vertex (object space), or empty for flat shading.
    pub normals: Vec<Vec3>,
    /// Per-triangle material index (into the scene's materials), used where the surface that
    /// places the mesh names no material of its own.
    pub material_ids: Vec<u32>,
}

impl Mesh {
    /// Area-weighted vertex normals of `mesh`, following the triangles' winding.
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
