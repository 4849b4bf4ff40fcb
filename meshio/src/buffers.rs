//! [`MeshBuffers`]: one triangle mesh as the plain buffers that Embree and obvhs read in place.
//!
//! Every reader of this crate writes straight into these buffers, once; a back-end shares them
//! (Embree's `rtcSetSharedGeometryBuffer`) instead of copying. Positions live in [`Positions`],
//! which keeps one float of padding after the last vertex, because Embree reads the last vertex
//! with a 16-byte load.
//!
//! ```
//! use metarender_meshio::{MeshBuffers, Positions};
//! let mesh = MeshBuffers::new(Positions::from_points(&[[0., 0., 0.], [1., 0., 0.], [0., 1., 0.]]), vec![[0, 1, 2]]);
//! assert_eq!(mesh.positions.padded().len(), 3 * 3 + 1);
//! assert_eq!(mesh.material_of(0), None);
//! ```

/// A per-triangle material slot meaning "no `usemtl` applies".
pub const NO_MATERIAL: u32 = u32::MAX;

/// Vertex positions stored flat with one trailing float of padding (always 0).
#[derive(Debug, Clone, PartialEq)]
pub struct Positions {
    /// Invariant: `3 * n + 1` floats for `n` points; the last is padding.
    flat: Vec<f32>,
}

impl Positions {
    /// `n` points at the origin.
    pub fn zeroed(n: usize) -> Self {
        Positions {
            flat: vec![0.0; 3 * n + 1],
        }
    }

    /// `n` points computed in parallel by `point(i)`, each written once into fresh memory
    /// (no zero fill first).
    pub fn par_from_fn(n: usize, point: impl Fn(usize) -> [f32; 3] + Sync + Send) -> Self {
        use rayon::prelude::*;
        // One spare point of capacity, so that the padding float needs no reallocation.
        let mut points: Vec<[f32; 3]> = Vec::with_capacity(n + 1);
        (0..n)
            .into_par_iter()
            .map(point)
            .collect_into_vec(&mut points);
        let mut flat: Vec<f32> = bytemuck::allocation::cast_vec(points);
        flat.push(0.0);
        Positions { flat }
    }

    /// A copy of `points`.
    pub fn from_points(points: &[[f32; 3]]) -> Self {
        let mut flat = Vec::with_capacity(3 * points.len() + 1);
        flat.extend(points.iter().flatten());
        flat.push(0.0);
        Positions { flat }
    }

    /// The number of points.
    pub fn len(&self) -> usize {
        self.flat.len() / 3
    }

    /// Whether there are no points.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The points.
    pub fn points(&self) -> &[[f32; 3]] {
        bytemuck::cast_slice(&self.flat[..self.flat.len() - 1])
    }

    /// The points, to write in place.
    pub fn points_mut(&mut self) -> &mut [[f32; 3]] {
        let n = self.flat.len() - 1;
        bytemuck::cast_slice_mut(&mut self.flat[..n])
    }

    /// All floats including the padding: hand this to Embree as the vertex buffer
    /// (stride 12 bytes, `len()` vertices).
    pub fn padded(&self) -> &[f32] {
        &self.flat
    }

    /// The padded floats themselves (as [`Positions::padded`]), handing the buffer over without
    /// a copy.
    pub fn into_padded(self) -> Vec<f32> {
        self.flat
    }
}

/// An object or group (`o`/`g`) and the first triangle that belongs to it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct GroupStart {
    /// The name as written after `o` or `g`.
    pub name: String,
    /// The index of its first triangle (its triangles run to the next group's first).
    pub first_triangle: usize,
}

/// One triangle mesh as plain, shareable buffers.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshBuffers {
    /// Vertex positions, padded for Embree.
    pub positions: Positions,
    /// Triangles as indices into `positions` (and `normals`, `uvs`), counter-clockwise as written.
    pub indices: Vec<[u32; 3]>,
    /// One normal per vertex, when every triangle corner of the file has one.
    pub normals: Option<Vec<[f32; 3]>>,
    /// One texture coordinate per vertex, when some triangle corner of the file has one (a
    /// corner without one has (0, 0)).
    pub uvs: Option<Vec<[f32; 2]>>,
    /// How many triangle corners had no texture coordinate of their own, although `uvs` is
    /// kept (0 when `uvs` is `None`): a reader's cue to warn.
    pub uv_missing: usize,
    /// Per triangle, an index into `material_names` or [`NO_MATERIAL`]; empty when the file
    /// names no material at all (every triangle then has none).
    pub face_material: Vec<u32>,
    /// The material names of `usemtl` statements, in order of first use.
    pub material_names: Vec<String>,
    /// The material libraries of `mtllib` statements, as written (relative to the file's folder).
    pub mtllibs: Vec<String>,
    /// The objects and groups, in file order.
    pub groups: Vec<GroupStart>,
}

impl MeshBuffers {
    /// A mesh of positions and triangles only.
    pub fn new(positions: Positions, indices: Vec<[u32; 3]>) -> Self {
        MeshBuffers {
            positions,
            indices,
            normals: None,
            uvs: None,
            uv_missing: 0,
            face_material: Vec::new(),
            material_names: Vec::new(),
            mtllibs: Vec::new(),
            groups: Vec::new(),
        }
    }

    /// The number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.indices.len()
    }

    /// The `usemtl` name that applies to triangle `t`, if any.
    pub fn material_of(&self, t: usize) -> Option<&str> {
        let slot = *self.face_material.get(t)?;
        self.material_names.get(slot as usize).map(String::as_str)
    }

    /// The bounding box `(min, max)` of the positions, or `None` without any.
    pub fn bounds(&self) -> Option<([f32; 3], [f32; 3])> {
        let points = self.positions.points();
        let first = *points.first()?;
        Some(points.iter().fold((first, first), |(lo, hi), p| {
            (
                [lo[0].min(p[0]), lo[1].min(p[1]), lo[2].min(p[2])],
                [hi[0].max(p[0]), hi[1].max(p[1]), hi[2].max(p[2])],
            )
        }))
    }
}
