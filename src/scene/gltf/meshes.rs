//! glTF mesh primitives as PLY files: positions, normals and one set of texture coordinates
//! (v flipped, glTF's origin being the image's top-left corner and this format's the
//! bottom-left), triangle strips and fans made triangles.
//!
//! Every accessor is checked before it is read — its element type, its count, and that it
//! lies inside its buffer view — so that a malformed file is an error naming the accessor,
//! never a panic in the reader; so are the indices against the vertex count and the positions
//! for finite values.

use std::path::PathBuf;

use gltf::accessor::{DataType, Dimensions};
use gltf::mesh::Mode;

use super::document::Document;
use crate::scene::pbrt::meshes::{self, InlineMesh};

/// The directory glTF meshes and embedded images are written in.
pub fn cache_dir() -> PathBuf {
    std::env::temp_dir().join("metarender-gltf")
}

/// A primitive written as a PLY file.
#[derive(Debug, Clone)]
pub struct Written {
    /// The PLY file.
    pub file: PathBuf,
    /// Whether it has vertex normals (else glTF shades it flat).
    pub normals: bool,
    /// The bounds of its positions, in the mesh's space.
    pub bounds: (glam::DVec3, glam::DVec3),
}

/// Why a primitive is not written: skipped (a warning) or malformed (an error).
#[derive(Debug)]
pub enum NotWritten {
    /// Skipped, with what to warn.
    Skipped(String),
    /// An error.
    Error(String),
}

/// Checks that `a` holds `dims` elements of one of `types`, at least one, inside its buffer
/// view (and its sparse parts inside theirs).
fn check(a: &gltf::Accessor<'_>, dims: Dimensions, types: &[DataType]) -> Result<(), String> {
    let at = format!("accessors[{}]", a.index());
    if a.dimensions() != dims || !types.contains(&a.data_type()) {
        return Err(format!(
            "{at}: {:?} of {:?}, expected {dims:?} of {}",
            a.dimensions(),
            a.data_type(),
            types
                .iter()
                .map(|t| format!("{t:?}"))
                .collect::<Vec<_>>()
                .join(" or ")
        ));
    }
    let fits = |view: &gltf::buffer::View<'_>, offset: usize, count: usize, size: usize| {
        let stride = view.stride().unwrap_or(size);
        stride >= size
            && count >= 1
            && stride
                .checked_mul(count - 1)
                .and_then(|x| x.checked_add(offset))
                .and_then(|x| x.checked_add(size))
                .is_some_and(|end| end <= view.length())
    };
    if a.count() == 0 {
        return Err(format!("{at}: count 0"));
    }
    if let Some(view) = a.view() {
        if !fits(&view, a.offset(), a.count(), a.size()) {
            return Err(format!("{at}: extends past bufferViews[{}]", view.index()));
        }
    }
    if let Some(sparse) = a.sparse() {
        let n = sparse.count();
        let (i, v) = (sparse.indices(), sparse.values());
        let ok = n >= 1
            && n <= a.count()
            && fits(&i.view(), i.offset(), n, i.index_type().size())
            && fits(&v.view(), v.offset(), n, a.size());
        if !ok {
            return Err(format!(
                "{at}: its sparse values do not fit their buffer views"
            ));
        }
    }
    Ok(())
}

/// Writes primitive `prim` of mesh `mesh` with texture coordinates `uv_set` (if it has them)
/// into [`cache_dir`].
///
/// # Errors
/// [`NotWritten::Skipped`] for a primitive of points or lines or without positions;
/// [`NotWritten::Error`] for a malformed accessor, an index out of range, a non-finite
/// position, or a file that cannot be written.
pub fn write(
    doc: &Document,
    mesh: &gltf::Mesh<'_>,
    prim: &gltf::Primitive<'_>,
    uv_set: u32,
) -> Result<Written, NotWritten> {
    use gltf::Semantic;
    let at = format!("meshes[{}].primitives[{}]", mesh.index(), prim.index());
    let err = |m: String| NotWritten::Error(format!("{at}: {m}"));
    match prim.mode() {
        Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan => {}
        other => {
            return Err(NotWritten::Skipped(format!(
                "{at}: mode {other:?} (points or lines) skipped: only triangles are rendered"
            )));
        }
    }
    let Some(pos) = prim.get(&Semantic::Positions) else {
        return Err(NotWritten::Skipped(format!("{at}: no POSITION: skipped")));
    };
    check(&pos, Dimensions::Vec3, &[DataType::F32]).map_err(err)?;
    let normals = prim.get(&Semantic::Normals);
    if let Some(n) = &normals {
        check(n, Dimensions::Vec3, &[DataType::F32]).map_err(err)?;
    }
    let uvs = prim.get(&Semantic::TexCoords(uv_set));
    if let Some(t) = &uvs {
        check(
            t,
            Dimensions::Vec2,
            &[DataType::F32, DataType::U8, DataType::U16],
        )
        .map_err(err)?;
    }
    if let Some(i) = prim.indices() {
        check(
            &i,
            Dimensions::Scalar,
            &[DataType::U8, DataType::U16, DataType::U32],
        )
        .map_err(err)?;
    }
    let reader = prim.reader(|b| doc.buffers.get(b.index()).map(Vec::as_slice));
    let missing = |what: &str| err(format!("{what}: the accessor has no data"));
    let positions: Vec<[f32; 3]> = reader
        .read_positions()
        .ok_or_else(|| missing("POSITION"))?
        .collect();
    if let Some(p) = positions.iter().flatten().find(|x| !x.is_finite()) {
        return Err(err(format!("POSITION: a coordinate is {p}")));
    }
    let n = positions.len();
    let same = |what: &str, len: usize| {
        if len == n {
            Ok(())
        } else {
            Err(err(format!("{what} has {len} values for {n} positions")))
        }
    };
    let normals: Option<Vec<[f32; 3]>> = match normals {
        Some(_) => Some(
            reader
                .read_normals()
                .ok_or_else(|| missing("NORMAL"))?
                .collect(),
        ),
        None => None,
    };
    if let Some(v) = &normals {
        same("NORMAL", v.len())?;
    }
    let uvs: Option<Vec<[f32; 2]>> = match uvs {
        Some(_) => Some(
            reader
                .read_tex_coords(uv_set)
                .ok_or_else(|| missing("TEXCOORD"))?
                .into_f32()
                .map(|[u, v]| [u, 1.0 - v])
                .collect(),
        ),
        None => None,
    };
    if let Some(v) = &uvs {
        same("TEXCOORD", v.len())?;
    }
    let list: Vec<u32> = match reader.read_indices() {
        Some(i) => i.into_u32().collect(),
        None => (0..n as u32).collect(),
    };
    if let Some(&i) = list.iter().find(|&&i| i as usize >= n) {
        return Err(err(format!(
            "index {i} out of range (the primitive has {n} vertices)"
        )));
    }
    let indices = triangles(prim.mode(), &list);
    let mut lo = glam::DVec3::splat(f64::INFINITY);
    let mut hi = -lo;
    for p in &positions {
        let p = glam::Vec3::from(*p).as_dvec3();
        lo = lo.min(p);
        hi = hi.max(p);
    }
    let has_normals = normals.is_some();
    let file = meshes::write_in(
        &cache_dir(),
        InlineMesh {
            positions,
            indices,
            normals,
            uvs,
        },
    )
    .map_err(err)?;
    Ok(Written {
        file,
        normals: has_normals,
        bounds: (lo, hi),
    })
}

/// The triangles of `mode` over the vertex list `v` (glTF 2.0 §3.7.2.1: a strip's odd
/// triangles reversed to keep the winding, a fan around its first vertex).
fn triangles(mode: Mode, v: &[u32]) -> Vec<[u32; 3]> {
    match mode {
        Mode::TriangleStrip => (2..v.len())
            .map(|i| {
                if i % 2 == 0 {
                    [v[i - 2], v[i - 1], v[i]]
                } else {
                    [v[i - 1], v[i - 2], v[i]]
                }
            })
            .collect(),
        Mode::TriangleFan => (2..v.len()).map(|i| [v[0], v[i - 1], v[i]]).collect(),
        _ => v.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strips_and_fans_become_triangles_of_one_winding() {
        let v = [0, 1, 2, 3, 4];
        assert_eq!(
            triangles(Mode::TriangleStrip, &v),
            vec![[0, 1, 2], [2, 1, 3], [2, 3, 4]]
        );
        assert_eq!(
            triangles(Mode::TriangleFan, &v),
            vec![[0, 1, 2], [0, 2, 3], [0, 3, 4]]
        );
        assert_eq!(triangles(Mode::Triangles, &v), vec![[0, 1, 2]]);
    }
}
