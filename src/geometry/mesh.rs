//! Triangle meshes: the validated buffers the accelerators read ([`TriangleMesh`]) and the
//! shading data that goes with them ([`Mesh`]).

use std::sync::Arc;

use glam::{Affine3A, Mat3, Vec3};

use super::OctNormal;
use super::cutout::AlphaMask;
use super::{Aabb, BvhFlavor};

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
    /// A flat position buffer that is not three floats per vertex plus one of padding.
    #[error("position buffer of {0} floats is not 3 per vertex plus 1 of padding")]
    BadPadding(usize),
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
    /// Checks and stores a mesh (a copy of `positions`, padded).
    ///
    /// # Errors
    /// [`MeshError`] for a non-finite vertex, an index out of range, or a mesh over 2³² elements.
    pub fn new(positions: &[Vec3], indices: Vec<[u32; 3]>) -> Result<Self, MeshError> {
        let mut flat = Vec::with_capacity(3 * positions.len() + 1);
        flat.extend(positions.iter().flat_map(|p| p.to_array()));
        flat.push(0.0);
        TriangleMesh::from_padded(flat, indices)
    }

    /// Checks a mesh whose positions are already flat and padded (`x y z` per vertex, then one
    /// float of padding, as the mesh readers write them) and takes both buffers over without
    /// copying them. The checks run in parallel.
    ///
    /// # Errors
    /// [`MeshError::BadPadding`] for a buffer that is not `3 n + 1` floats; otherwise as
    /// [`TriangleMesh::new`].
    pub fn from_padded(positions: Vec<f32>, indices: Vec<[u32; 3]>) -> Result<Self, MeshError> {
        if positions.len() % 3 != 1 {
            return Err(MeshError::BadPadding(positions.len()));
        }
        let count = positions.len() / 3;
        for n in [count, indices.len()] {
            if u32::try_from(n).is_err() {
                return Err(MeshError::TooLarge(n));
            }
        }
        let points = &positions[..3 * count];
        // The first bad element, as a sequential scan would find it.
        let bad_vertex = first_where(points, |p| !p.iter().all(|x| x.is_finite()));
        if let Some(index) = bad_vertex {
            let [x, y, z] = [0, 1, 2].map(|k| positions[3 * index + k]);
            return Err(MeshError::NonFiniteVertex { index, x, y, z });
        }
        let bad_triangle = first_where(indices.as_flattened(), |t| {
            t.iter().any(|&v| v as usize >= count)
        });
        if let Some(triangle) = bad_triangle {
            let vertex = indices[triangle]
                .into_iter()
                .find(|&v| v as usize >= count)
                .unwrap_or_default();
            return Err(MeshError::IndexOutOfRange {
                triangle,
                vertex,
                count,
            });
        }
        Ok(TriangleMesh { positions, indices })
    }

    /// The positions and indices of `buffers` (from a mesh reader), taken over without a copy;
    /// the rest of `buffers` is dropped.
    ///
    /// # Errors
    /// As [`TriangleMesh::from_padded`].
    pub fn from_buffers(buffers: metarender_meshio::MeshBuffers) -> Result<Self, MeshError> {
        TriangleMesh::from_padded(buffers.positions.into_padded(), buffers.indices)
    }

    /// The box of the vertices placed by `placement`.
    pub fn bounds(&self, placement: &Affine3A) -> Aabb {
        (0..self.vertex_count() as u32).fold(Aabb::EMPTY, |b, i| {
            b.include(placement.transform_point3(self.position(i)))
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

    /// Whether every vertex moved by `m` is finite (a placement may overflow f32).
    fn moves_finitely(&self, m: &Affine3A) -> bool {
        use rayon::prelude::*;
        let points = &self.positions[..3 * self.vertex_count()];
        points
            .par_chunks_exact(3)
            .all(|p| m.transform_point3(Vec3::new(p[0], p[1], p[2])).is_finite())
    }

    /// Moves every vertex by `m`, in place. Only after [`TriangleMesh::moves_finitely`], so
    /// that every vertex stays finite.
    fn move_by(&mut self, m: &Affine3A) {
        use rayon::prelude::*;
        let count = self.vertex_count();
        self.positions[..3 * count]
            .par_chunks_exact_mut(3)
            .for_each(|p| {
                let q = m.transform_point3(Vec3::new(p[0], p[1], p[2]));
                p.copy_from_slice(&q.to_array());
            });
    }
}

/// The materials of a mesh's triangles: one for all (no `usemtl`, or one material throughout),
/// or one per triangle.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum MeshMaterials {
    /// Every triangle has this material.
    Uniform(u32),
    /// Triangle `t` has material `ids[t]`.
    PerTriangle(Vec<u32>),
}

impl MeshMaterials {
    /// The material index of triangle `t`.
    #[inline]
    pub fn of(&self, t: u32) -> u32 {
        match self {
            MeshMaterials::Uniform(m) => *m,
            MeshMaterials::PerTriangle(ids) => ids[t as usize],
        }
    }

    /// The bytes its buffer takes.
    pub fn bytes(&self) -> usize {
        match self {
            MeshMaterials::Uniform(_) => 0,
            MeshMaterials::PerTriangle(ids) => 4 * ids.len(),
        }
    }
}

/// The index of the first triple of `flat` (x y z, or a triangle's corners) for which `bad`
/// holds, as a sequential scan finds it, in parallel. Blocks are tested whole: a search item by
/// item (`position_first`) checks between items whether an earlier one was found, which costs
/// more than the test itself.
fn first_where<T: Sync>(flat: &[T], bad: impl Fn(&[T]) -> bool + Sync + Send) -> Option<usize> {
    use rayon::prelude::*;
    const BLOCK: usize = 3 << 14;
    let block = flat
        .par_chunks(BLOCK)
        .position_first(|b| b.chunks_exact(3).any(&bad))?;
    let start = block * BLOCK;
    let within = flat[start..].chunks_exact(3).position(&bad)?;
    Some(start / 3 + within)
}

/// A mesh as loaded once per file and shared by every instance of it: the triangles, with
/// their shading data, and the BVH flavour its own acceleration structure is built with.
#[derive(Debug, Clone)]
pub struct Mesh {
    /// The triangles, in object space, or in world space once moved there
    /// ([`Mesh::move_to_world`]); shared with the back-ends, which read them in place.
    pub triangles: Arc<TriangleMesh>,
    /// One unit normal per vertex (in the triangles' space, 4 bytes each), or empty for flat
    /// shading.
    pub normals: Vec<OctNormal>,
    /// One texture coordinate per vertex, kept only when a material of the mesh reads
    /// textures (else `None`, and a hit's (u, v) are its barycentrics, as pbrt-v4's).
    pub uvs: Option<Arc<[[f32; 2]]>>,
    /// Per-triangle material indices (into the scene's materials), used where the surface
    /// that places the mesh names no material of its own.
    pub materials: MeshMaterials,
    /// The flavour of this mesh's own BVH (the `bvh` key of its object); `None`: the scene's
    /// `[render] bvh`. Every back-end builds the mesh's bottom-level structure with it.
    pub bvh: Option<BvhFlavor>,
    /// The alpha mask that cuts the surface out where it is transparent (leaves, fences);
    /// `None`: opaque everywhere. Both back-ends skip the hits it rejects
    /// ([`super::cutout`]).
    pub cutout: Option<Arc<dyn AlphaMask>>,
}

impl Mesh {
    /// Area-weighted vertex normals of `mesh`, following the triangles' winding, in parallel
    /// ([`super::vertex_normals`]).
    pub fn smooth_normals(mesh: &TriangleMesh) -> Vec<OctNormal> {
        use rayon::prelude::*;
        super::vertex_normals::area_weighted_sums(mesh)
            .into_par_iter()
            .map(|v| OctNormal::encode(Vec3::from(v).try_normalize().unwrap_or(Vec3::Z)))
            .collect()
    }

    /// Moves the mesh placed by `m` into world space: its vertices by `m`, its vertex normals
    /// by `normal_matrix` (the inverse transpose of `m`'s linear part). In place when nothing
    /// else holds the mesh or its triangles; else `this` becomes a moved copy and the other
    /// holders (a batch's mesh cache, another variant of the file) keep the original. Either
    /// way the result is the same, bit for bit: what a mesh becomes does not depend on who
    /// else holds it. False, changing nothing, when a moved vertex would overflow f32.
    pub fn move_to_world(this: &mut Arc<Mesh>, m: &Affine3A, normal_matrix: &Mat3) -> bool {
        if !this.triangles.moves_finitely(m) {
            return false;
        }
        let mesh = Arc::make_mut(this);
        Arc::make_mut(&mut mesh.triangles).move_by(m);
        for n in &mut mesh.normals {
            *n = OctNormal::encode(*normal_matrix * n.decode());
        }
        true
    }

    /// The bytes of its buffers: positions and indices, normals, texture coordinates,
    /// per-triangle materials.
    pub fn buffer_bytes(&self) -> BufferBytes {
        BufferBytes {
            positions: 4 * self.triangles.padded_positions().len(),
            indices: 12 * self.triangles.triangle_count(),
            normals: std::mem::size_of::<OctNormal>() * self.normals.len(),
            uvs: self.uvs.as_ref().map_or(0, |uv| 8 * uv.len()),
            materials: self.materials.bytes(),
        }
    }

    /// The texture coordinates of triangle `t`'s corners: the mesh's own, or pbrt-v4's default
    /// (0, 0), (1, 0), (1, 1) without them.
    pub fn triangle_uvs(&self, t: u32) -> [glam::Vec2; 3] {
        match &self.uvs {
            Some(uv) => self.triangles.indices()[t as usize].map(|i| uv[i as usize].into()),
            None => [glam::Vec2::ZERO, glam::Vec2::X, glam::Vec2::ONE],
        }
    }
}

/// What a mesh's buffers take, in bytes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct BufferBytes {
    /// Vertex positions (with their padding).
    pub positions: usize,
    /// Triangle indices.
    pub indices: usize,
    /// Vertex normals.
    pub normals: usize,
    /// Texture coordinates.
    pub uvs: usize,
    /// Per-triangle material indices.
    pub materials: usize,
}

impl BufferBytes {
    /// All of them.
    pub fn total(&self) -> usize {
        self.positions + self.indices + self.normals + self.uvs + self.materials
    }
}

impl std::ops::Add for BufferBytes {
    type Output = BufferBytes;

    fn add(self, o: BufferBytes) -> BufferBytes {
        BufferBytes {
            positions: self.positions + o.positions,
            indices: self.indices + o.indices,
            normals: self.normals + o.normals,
            uvs: self.uvs + o.uvs,
            materials: self.materials + o.materials,
        }
    }
}
