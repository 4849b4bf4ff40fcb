//! The parallel OBJ parser reads every file of `tests/corpus` exactly as `tobj` does with the
//! options the renderer used (`triangulate`, `single_index`): the same triangles, corner by
//! corner (position, normal, texture coordinate, material, group), bit for bit.

use std::path::{Path, PathBuf};

use metarender_meshio::{MeshBuffers, load_obj, parse_obj};

/// One triangle corner: position, normal, texture coordinate (as bits), material, group.
type Corner = (
    [u32; 3],
    Option<[u32; 3]>,
    Option<[u32; 2]>,
    Option<String>,
    String,
);

fn corpus() -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/corpus");
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "obj"))
        .collect();
    files.sort();
    files
}

fn bits<const N: usize>(v: &[f32]) -> [u32; N] {
    std::array::from_fn(|i| v[i].to_bits())
}

const UNNAMED: &str = "unnamed_object";

fn ours(mesh: &MeshBuffers) -> Vec<Corner> {
    let p = mesh.positions.points();
    let mut out = Vec::new();
    for (t, tri) in mesh.indices.iter().enumerate() {
        let group = mesh
            .groups
            .iter()
            .rev()
            .find(|g| g.first_triangle <= t)
            .map_or(
                UNNAMED,
                |g| if g.name.is_empty() { UNNAMED } else { &g.name },
            );
        for &i in tri {
            let i = i as usize;
            out.push((
                bits(&p[i]),
                mesh.normals.as_ref().map(|n| bits(&n[i])),
                mesh.uvs.as_ref().map(|t| bits(&t[i])),
                mesh.material_of(t).map(str::to_owned),
                group.to_owned(),
            ));
        }
    }
    out
}

/// `tobj`'s reading, flattened the way the renderer's loader did (normals only when every model
/// has one per vertex; the same rule for texture coordinates).
fn reference(text: &[u8], dir: &Path) -> (Vec<Corner>, Vec<String>) {
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ignore_points: true,
        ignore_lines: true,
    };
    let (models, materials) =
        tobj::load_obj_buf(&mut &text[..], &options, |m| tobj::load_mtl(dir.join(m))).unwrap();
    let materials: Vec<String> = materials
        .unwrap_or_default()
        .into_iter()
        .map(|m| m.name)
        .collect();
    let all_normals = models
        .iter()
        .all(|m| m.mesh.normals.len() == m.mesh.positions.len());
    let all_uvs = models
        .iter()
        .all(|m| m.mesh.texcoords.len() / 2 == m.mesh.positions.len() / 3);
    let mut out = Vec::new();
    for m in &models {
        let mesh = &m.mesh;
        for &i in &mesh.indices {
            let i = i as usize;
            out.push((
                bits(&mesh.positions[3 * i..]),
                all_normals.then(|| bits(&mesh.normals[3 * i..])),
                all_uvs.then(|| bits(&mesh.texcoords[2 * i..])),
                mesh.material_id.map(|k| materials[k].clone()),
                m.name.clone(),
            ));
        }
    }
    (out, materials)
}

/// `tobj` has no line continuations: it reads the text with them joined.
fn joined(text: &[u8]) -> Vec<u8> {
    String::from_utf8(text.to_vec())
        .unwrap()
        .replace("\\\r\n", " ")
        .replace("\\\n", " ")
        .into_bytes()
}

#[test]
fn corpus_parses_as_tobj_does() {
    let mut corners = 0;
    for path in corpus() {
        let text = std::fs::read(&path).unwrap();
        let mesh = load_obj(&path).unwrap_or_else(|e| panic!("{e}"));
        let got = ours(&mesh);
        let (want, known) = reference(&joined(&text), path.parent().unwrap());
        assert_eq!(got.len(), want.len(), "{}: corner count", path.display());
        for (k, (g, w)) in got.iter().zip(&want).enumerate() {
            // tobj names only materials its MTL defines; we keep every usemtl name.
            let material_ok =
                g.3 == w.3 || (w.3.is_none() && g.3.as_ref().is_none_or(|n| !known.contains(n)));
            assert!(
                (&g.0, &g.1, &g.2, &g.4) == (&w.0, &w.1, &w.2, &w.4) && material_ok,
                "{}: corner {k} (triangle {}): ours {g:?}, tobj {w:?}",
                path.display(),
                k / 3
            );
        }
        eprintln!(
            "{}: {} triangles, {} vertices, normals {}, uvs {}, materials {:?}",
            path.file_name().unwrap().to_string_lossy(),
            mesh.triangle_count(),
            mesh.positions.len(),
            mesh.normals.is_some(),
            mesh.uvs.is_some(),
            mesh.material_names
        );
        corners += got.len();
    }
    assert!(corners > 100, "the corpus has {corners} corners");
}

#[test]
fn corpus_features_are_present() {
    let load = |name: &str| {
        load_obj(
            &Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("tests/corpus")
                .join(name),
        )
        .unwrap()
    };
    let split = load("normals_split.obj");
    assert_eq!(
        (split.triangle_count(), split.positions.len()),
        (12, 24),
        "one vertex per cube corner and side"
    );
    assert!(split.normals.is_some() && split.uvs.is_some());
    let aligned = load("normals_aligned.obj");
    assert_eq!(
        aligned.positions.len(),
        4,
        "aligned indices keep the file's vertices"
    );
    let missing = load("normals_missing.obj");
    assert!(missing.normals.is_none() && missing.uvs.is_some());
    let groups = load("groups_materials.obj");
    assert_eq!(groups.mtllibs, ["materials.mtl"]);
    assert_eq!(groups.material_names, ["red", "green", "blue"]);
    assert_eq!(groups.face_material[0], metarender_meshio::NO_MATERIAL);
    let names: Vec<&str> = groups.groups.iter().map(|g| g.name.as_str()).collect();
    assert_eq!(names, ["first object", "a group", "", "second"]);
    let w = load("weights_comments.obj");
    assert_eq!(
        w.positions.points(),
        &[[1., 2., 3.], [1., 0., 0.], [0., 6., 0.]]
    );
    let c = load("continuation.obj");
    assert_eq!((c.triangle_count(), c.material_of(2)), (3, Some("green")));
}

#[test]
fn chunked_parse_equals_one_chunk() {
    // A file large enough for many chunks, with continuations and CRLF at chunk-sized strides.
    let mut text = String::new();
    let mut expected_triangles = 0;
    for i in 0..60_000 {
        text.push_str(&format!("v {i} {}.5 -{i}e-3\r\n", i % 7));
        if i >= 3 {
            if i % 97 == 0 {
                text.push_str("f -1 -2 \\\r\n -3 -4\n");
                expected_triangles += 2;
            } else {
                text.push_str(&format!("f {} -2 {}\n", i + 1, i - 1));
                expected_triangles += 1;
            }
        }
        if i % 5000 == 0 {
            text.push_str(&format!("usemtl m{}\ng part{i}\n", i % 3));
        }
    }
    let mesh = parse_obj("big.obj".as_ref(), text.as_bytes()).unwrap();
    assert_eq!(mesh.triangle_count(), expected_triangles);
    assert!(
        text.len() > 1 << 20,
        "{} bytes make several chunks",
        text.len()
    );
    let (want, _) = reference(&joined(text.as_bytes()), Path::new("."));
    let got = ours(&mesh);
    assert_eq!(got.len(), want.len());
    for (g, w) in got.iter().zip(&want) {
        assert_eq!((&g.0, &g.4), (&w.0, &w.4));
    }
}
