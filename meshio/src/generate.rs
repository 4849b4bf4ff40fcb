//! Benchmark meshes made on demand, so that no large file is committed: copies of a mesh (the
//! Stanford dragon from the shared test data, or a subdivided sphere) on a grid, written as OBJ
//! or binary PLY with at least a requested number of triangles.
//!
//! ```no_run
//! use metarender_meshio::generate::{Format, icosphere, shared_data, write_copies};
//! let dragon = metarender_meshio::load_obj(&shared_data("stanford-dragon.obj").unwrap())?;
//! let path = "/tmp/dragons-10M.obj".as_ref();
//! let triangles = write_copies(&dragon, 10_000_000, path, Format::Obj)?;
//! # let _ = icosphere(3);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use rayon::prelude::*;

use crate::buffers::{MeshBuffers, Positions};
use crate::ply::{PlyEncoding, PlyLayout, PlyWriter};
use crate::subdivide::subdivide;

/// A test or benchmark mesh by file name, if it exists: under `$METARENDER_SHARED_DATA` when
/// that is set, else the first of the repository's `scenes/` (the Killeroo cage),
/// `meshio/tests/data/` (pbrt's Loop-1 Killeroo, the subdivision oracle) and the project's
/// shared data beside the repository (`shared/data/`: the bunny and the dragons).
pub fn shared_data(name: &str) -> Option<PathBuf> {
    if let Some(dir) = std::env::var_os("METARENDER_SHARED_DATA") {
        return Some(Path::new(&dir).join(name)).filter(|p| p.is_file());
    }
    let crate_dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let repo_dirs = ["../scenes", "tests/data"].map(|d| crate_dir.join(d));
    let shared = crate_dir.ancestors().map(|a| a.join("shared/data"));
    repo_dirs
        .into_iter()
        .chain(shared)
        .map(|d| d.join(name))
        .find(|p| p.is_file())
}

/// A unit sphere: an icosahedron refined by `levels` of Loop subdivision, projected onto the
/// sphere (20 · 4^levels triangles, normals radial).
///
/// # Panics
/// For more than 13 levels (beyond 32-bit indices).
pub fn icosphere(levels: u32) -> MeshBuffers {
    let t = (1.0 + 5f32.sqrt()) / 2.0;
    let p = [
        [-1., t, 0.],
        [1., t, 0.],
        [-1., -t, 0.],
        [1., -t, 0.],
        [0., -1., t],
        [0., 1., t],
        [0., -1., -t],
        [0., 1., -t],
        [t, 0., -1.],
        [t, 0., 1.],
        [-t, 0., -1.],
        [-t, 0., 1.],
    ];
    let tris = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    let ico = MeshBuffers::new(Positions::from_points(&p), tris);
    // The icosahedron is closed, manifold and consistently oriented.
    let mut sphere = subdivide(&ico, levels).expect("an icosahedron subdivides");
    let unit = |q: &[f32; 3]| {
        let len = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2]).sqrt();
        q.map(|x| x / len)
    };
    sphere
        .positions
        .points_mut()
        .par_iter_mut()
        .for_each(|q| *q = unit(q));
    sphere.normals = Some(sphere.positions.points().to_vec());
    sphere
}

/// Where the copies of `base` go: enough copies for `min_triangles`, on a cubic grid with
/// spacing 1.1 × the largest extent.
fn grid(base: &MeshBuffers, min_triangles: u64) -> Vec<[f32; 3]> {
    let per = base.triangle_count().max(1) as u64;
    let copies = min_triangles.div_ceil(per).max(1);
    let side = (copies as f64).cbrt().ceil() as u64;
    let (lo, hi) = base.bounds().unwrap_or(([0.0; 3], [1.0; 3]));
    let step = 1.1
        * (0..3)
            .map(|i| hi[i] - lo[i])
            .fold(0.0f32, f32::max)
            .max(1e-3);
    (0..copies)
        .map(|c| [c % side, (c / side) % side, c / (side * side)].map(|k| k as f32 * step))
        .collect()
}

/// The file format of [`write_copies`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// Wavefront OBJ: `v` and `f` statements.
    Obj,
    /// Binary little-endian PLY (normals too, when the mesh has them).
    Ply,
}

/// Writes copies of `base` on a grid as one file with at least `min_triangles` triangles;
/// returns the number written.
///
/// # Errors
/// What creating or writing `path` fails with, and `InvalidInput` for a PLY file past 32-bit
/// indices.
pub fn write_copies(
    base: &MeshBuffers,
    min_triangles: u64,
    path: &Path,
    format: Format,
) -> std::io::Result<u64> {
    let offsets = grid(base, min_triangles);
    let file = File::create(path)?;
    match format {
        Format::Obj => obj_copies(base, &offsets, file)?,
        Format::Ply => ply_copies(base, &offsets, file)?,
    }
    Ok(offsets.len() as u64 * base.triangle_count() as u64)
}

/// The copies as OBJ text, a few formatted in parallel at a time and written in order.
fn obj_copies(base: &MeshBuffers, offsets: &[[f32; 3]], file: File) -> std::io::Result<()> {
    let mut out = BufWriter::with_capacity(1 << 20, file);
    let n = base.positions.len() as u64;
    writeln!(
        out,
        "# {} copies of a {}-triangle mesh",
        offsets.len(),
        base.triangle_count()
    )?;
    let batch = 2 * rayon::current_num_threads();
    for (b, offsets) in offsets.chunks(batch).enumerate() {
        let texts: Vec<Vec<u8>> = offsets
            .par_iter()
            .enumerate()
            .map(|(i, o)| obj_copy(base, *o, (b * batch + i) as u64 * n))
            .collect::<std::io::Result<_>>()?;
        for t in texts {
            out.write_all(&t)?;
        }
    }
    out.flush()
}

/// One copy as OBJ text, its vertices numbered after `before` others.
fn obj_copy(base: &MeshBuffers, o: [f32; 3], before: u64) -> std::io::Result<Vec<u8>> {
    let mut text = Vec::with_capacity(40 * (base.positions.len() + base.triangle_count()));
    for p in base.positions.points() {
        writeln!(text, "v {} {} {}", p[0] + o[0], p[1] + o[1], p[2] + o[2])?;
    }
    for t in &base.indices {
        let [a, b, c] = t.map(|i| u64::from(i) + before + 1);
        writeln!(text, "f {a} {b} {c}")?;
    }
    Ok(text)
}

/// The copies as binary PLY: every copy's vertices, then every copy's triangles.
fn ply_copies(base: &MeshBuffers, offsets: &[[f32; 3]], file: File) -> std::io::Result<()> {
    let n = base.positions.len();
    let vertices = n
        .checked_mul(offsets.len())
        .filter(|&v| v < u32::MAX as usize)
        .ok_or_else(|| {
            std::io::Error::new(std::io::ErrorKind::InvalidInput, "more than 2^32 vertices")
        })?;
    let layout = PlyLayout {
        vertices,
        faces: base.triangle_count() * offsets.len(),
        normals: base.normals.is_some(),
        uvs: false,
    };
    let mut w = PlyWriter::new(file, PlyEncoding::BinaryLittleEndian, layout)?;
    for o in offsets {
        for (i, p) in base.positions.points().iter().enumerate() {
            let q = [p[0] + o[0], p[1] + o[1], p[2] + o[2]];
            w.vertex(q, base.normals.as_ref().map(|v| v[i]), None)?;
        }
    }
    for c in 0..offsets.len() {
        let before = (c * n) as u32;
        for t in &base.indices {
            w.face(t.map(|i| i + before))?;
        }
    }
    w.finish()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{load_obj, load_ply};

    #[test]
    fn icosphere_is_a_closed_outward_unit_sphere() {
        let s = icosphere(2);
        assert_eq!(s.triangle_count(), 20 * 16);
        let p = s.positions.points();
        assert!(
            p.iter()
                .all(|q| ((q[0] * q[0] + q[1] * q[1] + q[2] * q[2]).sqrt() - 1.0).abs() < 1e-6)
        );
        for t in &s.indices {
            let [a, b, c] = t.map(|i| p[i as usize]);
            let (e1, e2) = (
                [b[0] - a[0], b[1] - a[1], b[2] - a[2]],
                [c[0] - a[0], c[1] - a[1], c[2] - a[2]],
            );
            let n = [
                e1[1] * e2[2] - e1[2] * e2[1],
                e1[2] * e2[0] - e1[0] * e2[2],
                e1[0] * e2[1] - e1[1] * e2[0],
            ];
            assert!(
                n[0] * a[0] + n[1] * a[1] + n[2] * a[2] > 0.0,
                "counter-clockwise seen from outside"
            );
        }
    }

    #[test]
    fn copies_read_back_in_both_formats() {
        let base = icosphere(1);
        let dir = tempfile::tempdir().unwrap();
        let obj = dir.path().join("s.obj");
        let ply = dir.path().join("s.ply");
        let n = write_copies(&base, 1000, &obj, Format::Obj).unwrap();
        assert_eq!(n, 13 * 80, "enough copies for 1000 triangles");
        assert_eq!(write_copies(&base, 1000, &ply, Format::Ply).unwrap(), n);
        let (a, b) = (load_obj(&obj).unwrap(), load_ply(&ply).unwrap());
        assert_eq!(a.triangle_count() as u64, n);
        assert_eq!((&a.positions, &a.indices), (&b.positions, &b.indices));
        // Copy 5 is copy 0 moved by whole grid steps.
        let m = base.positions.len();
        let (p, q) = (a.positions.points()[0], a.positions.points()[5 * m]);
        assert_eq!(
            a.indices[5 * base.triangle_count()],
            base.indices[0].map(|i| i + 5 * m as u32)
        );
        assert!(q[0] - p[0] > 2.0 || q[1] - p[1] > 2.0 || q[2] - p[2] > 2.0);
    }
}
