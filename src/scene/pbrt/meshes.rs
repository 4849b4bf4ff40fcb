//! The meshes a pbrt file writes inline (`trianglemesh`, `loopsubdiv`, `bilinearmesh`), made
//! files the scene format's `mesh` objects can name (the glTF importer writes its meshes and
//! embedded images through [`write_in`] and [`store`] too).
//!
//! Each is written once as a binary PLY named by the SHA-256 of its bytes, in
//! `metarender-pbrt-meshes` under the system's temporary directory (through a temporary file
//! renamed into place, so a reader never sees half a file). The same mesh written twice (the
//! Killeroo `Include`d twice) is one file, which the loader then reads once and shares.

use std::io::Write;
use std::path::{Path, PathBuf};

use metarender_meshio::{MeshBuffers, PlyEncoding, Positions, write_ply};
use sha2::{Digest, Sha256};

/// A mesh as pbrt gives it, in object space.
#[derive(Debug, Default)]
pub struct InlineMesh {
    /// Vertex positions.
    pub positions: Vec<[f32; 3]>,
    /// Triangles.
    pub indices: Vec<[u32; 3]>,
    /// Vertex normals (`N`), if given.
    pub normals: Option<Vec<[f32; 3]>>,
    /// Texture coordinates (`uv`), if given.
    pub uvs: Option<Vec<[f32; 2]>>,
}

/// Segments of a whole disk made triangles ([`disk`]).
pub const DISK_SEGMENTS: u32 = 128;

/// pbrt's `disk` (radius `radius`, hole `inner`, swept over `phimax` degrees, in the plane
/// z = `height`, facing +z) as triangles: a fan (a ring of quads around a hole) of
/// [`DISK_SEGMENTS`] per turn, both radii scaled by √(θ / sin θ) for segments of angle θ so
/// that the area is the disk's (an area light keeps its power). Its texture coordinates are
/// pbrt-v4's (`Disk::Intersect`): u = φ / φmax, v = (radius − r) / (radius − inner), so 0 on
/// the rim and 1 at the hole or the centre, which is a vertex per triangle at its middle φ.
pub fn disk(height: f64, radius: f64, inner: f64, phimax: f64) -> InlineMesh {
    let turn = (phimax.clamp(1e-3, 360.0) / 360.0).min(1.0);
    let n = ((f64::from(DISK_SEGMENTS) * turn).ceil() as u32).max(3);
    let theta = turn * std::f64::consts::TAU / f64::from(n);
    let k = (theta / theta.sin()).sqrt();
    let ring = |r: f64| -> Vec<[f32; 3]> {
        (0..=n)
            .map(|i| {
                let phi = theta * f64::from(i);
                [
                    (k * r * phi.cos()) as f32,
                    (k * r * phi.sin()) as f32,
                    height as f32,
                ]
            })
            .collect()
    };
    let uv_ring = |v: f32| -> Vec<[f32; 2]> {
        (0..=n)
            .map(|i| [(f64::from(i) / f64::from(n)) as f32, v])
            .collect()
    };
    let mut positions = ring(radius);
    let mut uvs = uv_ring(0.0);
    let outer = |i: u32| i;
    let mut indices = Vec::new();
    if inner > 0.0 {
        positions.extend(ring(inner.min(radius)));
        uvs.extend(uv_ring(1.0));
        let hole = |i: u32| n + 1 + i;
        for i in 0..n {
            indices.push([hole(i), outer(i), outer(i + 1)]);
            indices.push([hole(i), outer(i + 1), hole(i + 1)]);
        }
    } else {
        for i in 0..n {
            let centre = n + 1 + i;
            positions.push([0.0, 0.0, height as f32]);
            uvs.push([((f64::from(i) + 0.5) / f64::from(n)) as f32, 1.0]);
            indices.push([centre, outer(i), outer(i + 1)]);
        }
    }
    InlineMesh {
        positions,
        indices,
        normals: None,
        uvs: Some(uvs),
    }
}

/// The directory the meshes are written in.
pub fn cache_dir() -> PathBuf {
    std::env::temp_dir().join("metarender-pbrt-meshes")
}

/// Writes `mesh` into [`cache_dir`] (unless the same bytes are there already) and returns its
/// path.
///
/// # Errors
/// A message naming the directory or file that could not be written.
pub fn write(mesh: InlineMesh) -> Result<PathBuf, String> {
    write_in(&cache_dir(), mesh)
}

/// Writes `mesh` as a binary PLY into `dir`, as [`store`] does.
///
/// # Errors
/// As [`store`].
pub fn write_in(dir: &Path, mesh: InlineMesh) -> Result<PathBuf, String> {
    let mut buffers = MeshBuffers::new(Positions::from_points(&mesh.positions), mesh.indices);
    buffers.normals = mesh.normals;
    buffers.uvs = mesh.uvs;
    let mut bytes = Vec::new();
    write_ply(&mut bytes, &buffers, PlyEncoding::BinaryLittleEndian)
        .map_err(|e| format!("writing a mesh: {e}"))?;
    store(dir, &bytes, "ply")
}

/// Writes `bytes` as `dir/HASH.extension`, HASH the first 128 bits of their SHA-256, unless a
/// file of that name and length is there already (written by an earlier run), through a
/// temporary file renamed into place; returns the file's path.
///
/// # Errors
/// A message naming the directory or file that could not be written.
pub fn store(dir: &Path, bytes: &[u8], extension: &str) -> Result<PathBuf, String> {
    let hash = Sha256::digest(bytes);
    let name: String = hash[..16].iter().map(|b| format!("{b:02x}")).collect();
    let path = dir.join(format!("{name}.{extension}"));
    if std::fs::metadata(&path).is_ok_and(|m| m.len() == bytes.len() as u64) {
        return Ok(path);
    }
    let fail = |e: std::io::Error| format!("{}: {e}", dir.display());
    std::fs::create_dir_all(dir).map_err(fail)?;
    let mut tmp = tempfile::NamedTempFile::new_in(dir).map_err(fail)?;
    tmp.write_all(bytes).map_err(fail)?;
    tmp.persist(&path).map_err(|e| fail(e.error))?;
    Ok(path)
}
