//! Wavefront OBJ meshes through `tobj`, with errors that name the file and line.
//!
//! `tobj` parses; when it fails (it reports only the kind of problem), [`locate`] re-reads the
//! file to find the first line with that problem, so the user is told where to look.

use std::path::{Path, PathBuf};

use glam::Vec3;

use crate::geometry::{MeshError, TriangleMesh};

/// A mesh loaded from an OBJ file, with its MTL diffuse colour when the file names one.
#[derive(Debug, Clone)]
pub struct ObjMesh {
    /// The triangles (polygons triangulated as fans).
    pub mesh: TriangleMesh,
    /// Per-triangle index into `diffuse`, or `None` where no material applies.
    pub material_ids: Vec<Option<u32>>,
    /// The MTL `Kd` colours by material index.
    pub diffuse: Vec<Vec3>,
    /// Vertex normals from the file (one per vertex), or empty when it has none.
    pub normals: Vec<Vec3>,
    /// The MTL files it names (read, or missing).
    pub mtl_files: Vec<PathBuf>,
}

/// An OBJ file that could not be loaded.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}{}: {message}", path.display(), line.map(|l| format!(":{l}")).unwrap_or_default())]
pub struct ObjError {
    /// The file.
    pub path: PathBuf,
    /// The 1-based line, where known.
    pub line: Option<usize>,
    /// What is wrong.
    pub message: String,
    /// The file does not exist.
    pub missing_file: bool,
}

/// Loads every object of an OBJ file into one triangle mesh.
///
/// # Errors
/// [`ObjError`] naming the file (and line, where there is one) for a missing or unreadable file,
/// a malformed statement, an index out of range, or a non-finite vertex.
pub fn load(path: &Path) -> Result<ObjMesh, ObjError> {
    let err = |line, message: String| ObjError {
        path: path.to_owned(),
        line,
        message,
        missing_file: false,
    };
    let text =
        crate::input::read_text(path).map_err(|e| err(e.position.map(|(l, _)| l), e.message))?;
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ignore_points: true,
        ignore_lines: true,
    };
    // MTL files go through `mtl::load` (regular files only, values checked); tobj's loader
    // callback can only return tobj's error, so the first real one is kept here.
    let mtl_files = std::cell::RefCell::new(Vec::new());
    let mtl_error = std::cell::RefCell::new(None);
    let loaded = tobj::load_obj_buf(&mut text.as_bytes(), &options, |mtl| {
        let mtl_path = path.parent().unwrap_or(Path::new(".")).join(mtl);
        let result = super::mtl::load(&mtl_path);
        mtl_files.borrow_mut().push(mtl_path);
        match result {
            Ok(materials) => {
                let by_name = materials.iter().enumerate();
                let by_name = by_name.map(|(i, m)| (m.name.clone(), i)).collect();
                Ok((materials, by_name))
            }
            Err(e) => {
                mtl_error.borrow_mut().get_or_insert(e);
                Err(tobj::LoadError::GenericFailure)
            }
        }
    });
    // A missing MTL file loses only the colours: the geometry is still right.
    if let Some(e) = mtl_error.into_inner().filter(|e| !e.missing_file) {
        return Err(e);
    }
    let (models, materials) = loaded.map_err(|e| {
        let (line, what) = locate(&text, &e);
        err(line, what)
    })?;
    let diffuse: Vec<Vec3> = materials
        .map(|ms| {
            ms.iter()
                .map(|m| m.diffuse.map_or(Vec3::splat(0.5), Vec3::from))
                .collect()
        })
        .unwrap_or_default();

    let mut positions = Vec::new();
    let mut indices = Vec::new();
    let mut material_ids = Vec::new();
    let mut normals = Vec::new();
    let all_have_normals = models
        .iter()
        .all(|m| m.mesh.normals.len() == m.mesh.positions.len());
    for model in &models {
        let m = &model.mesh;
        let base = u32::try_from(positions.len())
            .map_err(|_| err(None, "too many vertices for 32-bit indices".into()))?;
        if all_have_normals {
            normals.extend(
                m.normals
                    .chunks_exact(3)
                    .map(|n| Vec3::new(n[0], n[1], n[2])),
            );
        }
        positions.extend(
            m.positions
                .chunks_exact(3)
                .map(|p| Vec3::new(p[0], p[1], p[2])),
        );
        indices.extend(
            m.indices
                .chunks_exact(3)
                .map(|t| [t[0] + base, t[1] + base, t[2] + base]),
        );
        let id = m.material_id.and_then(|i| u32::try_from(i).ok());
        let id = id.filter(|&i| (i as usize) < diffuse.len());
        material_ids.extend(std::iter::repeat_n(id, m.indices.len() / 3));
    }
    if indices.is_empty() {
        return Err(err(None, "no triangles".into()));
    }
    let mesh = TriangleMesh::new(&positions, indices).map_err(|e| match e {
        MeshError::NonFiniteVertex { .. } => err(
            first_line(&text, bad_vertex),
            "vertex coordinate is not a finite number".into(),
        ),
        other => err(None, other.to_string()),
    })?;
    if normals.iter().any(|n| !n.is_finite()) {
        normals.clear();
    }
    Ok(ObjMesh {
        mesh,
        material_ids,
        diffuse,
        normals,
        mtl_files: mtl_files.into_inner(),
    })
}

/// Finds the first line of `text` showing the problem `tobj` reported, and words it.
fn locate(text: &str, e: &tobj::LoadError) -> (Option<usize>, String) {
    use tobj::LoadError as E;
    match e {
        E::PositionParseError => (
            first_line(text, bad_vertex),
            "malformed vertex (expected `v x y z`)".into(),
        ),
        E::NormalParseError => (
            first_line(text, |s| bad_floats(s, "vn", 3)),
            "malformed normal (expected `vn x y z`)".into(),
        ),
        E::TexcoordParseError => (
            first_line(text, |s| bad_floats(s, "vt", 1)),
            "malformed texture coordinate (expected `vt u [v]`)".into(),
        ),
        E::FaceParseError | E::InvalidPolygon => (
            first_line(text, |s| face_indices(s).is_some_and(|ix| ix.is_err())),
            "malformed face (expected `f` and at least three vertex indices)".into(),
        ),
        E::ColorParseError => (
            first_line(text, |s| {
                statement(s, "v") && matches!(s.split_whitespace().count(), 3 | 6 | 8..)
            }),
            "malformed vertex (expected `v x y z [w]` or `v x y z r g b`)".into(),
        ),
        E::FaceVertexOutOfBounds | E::FaceTexCoordOutOfBounds | E::FaceNormalOutOfBounds => {
            let (keyword, slot, noun) = match e {
                E::FaceVertexOutOfBounds => ("v", 0, "vertex"),
                E::FaceTexCoordOutOfBounds => ("vt", 1, "texture coordinate"),
                _ => ("vn", 2, "normal"),
            };
            let (line, index) = first_out_of_range(text, keyword, slot);
            let which = index.map(|i| format!(" ({i})")).unwrap_or_default();
            (
                line,
                format!("face refers to a {noun} that does not exist{which}"),
            )
        }
        other => (None, other.to_string()),
    }
}

/// The 1-based number of the first line that satisfies `bad`.
fn first_line(text: &str, bad: impl Fn(&str) -> bool) -> Option<usize> {
    text.lines().position(|l| bad(l.trim())).map(|i| i + 1)
}

/// A `v` line whose first three coordinates are missing, unparsable or not finite.
fn bad_vertex(line: &str) -> bool {
    bad_floats(line, "v", 3)
        || (statement(line, "v")
            && line
                .split_whitespace()
                .skip(1)
                .take(3)
                .any(|t| t.parse::<f32>().is_ok_and(|v| !v.is_finite())))
}

fn statement(line: &str, keyword: &str) -> bool {
    line.split_whitespace().next() == Some(keyword)
}

/// A `keyword` line with fewer than `n` numbers, or one that does not parse.
fn bad_floats(line: &str, keyword: &str, n: usize) -> bool {
    statement(line, keyword) && {
        let args: Vec<&str> = line.split_whitespace().skip(1).collect();
        args.len() < n || args.iter().any(|t| t.parse::<f32>().is_err())
    }
}

/// For an `f` line, its position indices (1-based, negative = relative), or `Err` if malformed.
fn face_indices(line: &str) -> Option<Result<Vec<i64>, ()>> {
    face_slot(line, 0)
}

/// For an `f` line, its indices in `slot` (0 position, 1 texture coordinate, 2 normal) where
/// given, or `Err` if malformed.
fn face_slot(line: &str, slot: usize) -> Option<Result<Vec<i64>, ()>> {
    if !statement(line, "f") {
        return None;
    }
    let parsed: Result<Vec<i64>, ()> = line
        .split_whitespace()
        .skip(1)
        .filter_map(|t| match t.split('/').nth(slot) {
            Some("") | None if slot > 0 => None,
            s => Some(s.unwrap_or("").parse::<i64>().map_err(|_| ())),
        })
        .collect();
    Some(parsed.and_then(|ix| {
        if ix.len() >= 3 && !ix.contains(&0) {
            Ok(ix)
        } else {
            Err(())
        }
    }))
}

/// The first face line naming a `keyword` element (`v`, `vt`, `vn`: index `slot` of a face
/// corner) that has not been defined, and that index.
fn first_out_of_range(text: &str, keyword: &str, slot: usize) -> (Option<usize>, Option<i64>) {
    let mut vertices = 0i64;
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if statement(line, keyword) {
            vertices += 1;
        } else if let Some(Ok(ix)) = face_slot(line, slot) {
            if let Some(&bad) = ix.iter().find(|&&k| {
                let abs = if k < 0 { vertices + 1 + k } else { k };
                abs < 1 || abs > vertices
            }) {
                return (Some(i + 1), Some(bad));
            }
        }
    }
    (None, None)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    }

    #[test]
    fn quad_is_triangulated_and_mtl_colour_read() {
        let dir = tempfile::tempdir().unwrap();
        write(dir.path(), "m.mtl", "newmtl green\nKd 0.1 0.8 0.2\n");
        let p = write(
            dir.path(),
            "q.obj",
            "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nusemtl green\nf 1 2 3 4\n",
        );
        let m = load(&p).unwrap();
        assert_eq!(m.mesh.triangle_count(), 2);
        assert_eq!(m.material_ids, vec![Some(0), Some(0)]);
        assert_eq!(m.diffuse, vec![Vec3::new(0.1, 0.8, 0.2)]);
    }

    #[test]
    fn errors_name_the_line() {
        let dir = tempfile::tempdir().unwrap();
        let cases = [
            ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x\n", 4, "malformed face"),
            (
                "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n",
                4,
                "does not exist (7)",
            ),
            (
                "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n",
                2,
                "not a finite number",
            ),
            (
                "v 0 0 0\nv 1 zero 0\nv 0 1 0\nf 1 2 3\n",
                2,
                "malformed vertex",
            ),
        ];
        for (i, (text, line, what)) in cases.iter().enumerate() {
            let p = write(dir.path(), &format!("bad{i}.obj"), text);
            let e = load(&p).unwrap_err();
            assert_eq!(e.line, Some(*line), "{e}");
            assert!(e.to_string().contains(what), "{e}");
            assert!(
                e.to_string()
                    .starts_with(&format!("{}:{line}: ", p.display())),
                "{e}"
            );
        }
    }

    #[test]
    fn missing_file_names_it() {
        let e = load(Path::new("/nonexistent/x.obj")).unwrap_err();
        assert!(e.to_string().starts_with("/nonexistent/x.obj: "), "{e}");
    }
}
