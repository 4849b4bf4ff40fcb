//! Where the OBJ reader is lenient because real files are: a bare `usemtl`, texture coordinates
//! on only some corners, byte-order marks.

use std::path::Path;

use metarender_meshio::{MeshBuffers, NO_MATERIAL, parse_obj};

fn parse(text: &[u8]) -> MeshBuffers {
    parse_obj(Path::new("m.obj"), text).unwrap()
}

const QUAD: &str = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n";

#[test]
fn a_bare_usemtl_ends_the_material() {
    let mesh = parse(
        format!("{QUAD}usemtl red\nf 1 2 3\nusemtl\nf 1 3 4\nusemtl red\nf 1 2 4\n").as_bytes(),
    );
    assert_eq!(mesh.face_material, [0, NO_MATERIAL, 0]);
    assert_eq!(mesh.material_names, ["red"]);
    let mesh = parse(format!("{QUAD}usemtl \nf 1 2 3\n").as_bytes());
    assert!(mesh.material_names.is_empty());
    assert_eq!(mesh.material_of(0), None);
}

#[test]
fn texture_coordinates_on_some_corners_are_kept() {
    // Aligned indices, one face without `vt`: the corners without get (0, 0) as their own
    // vertices, the others keep the file's vertices.
    let text = format!("{QUAD}vt 0.5 0.5\nvt 1 0\nvt 1 1\nvt 0 1\nf 1/1 2/2 3/3\nf 1 3 4\n");
    let mesh = parse(text.as_bytes());
    assert_eq!(mesh.uv_missing, 3);
    let uvs = mesh.uvs.as_ref().unwrap();
    let p = mesh.positions.points();
    let corner = |t: usize, k: usize| {
        let i = mesh.indices[t][k] as usize;
        (p[i], uvs[i])
    };
    assert_eq!(corner(0, 0), ([0.0; 3], [0.5, 0.5]));
    assert_eq!(corner(0, 2), ([1.0, 1.0, 0.0], [1.0, 1.0]));
    assert_eq!(corner(1, 0), ([0.0; 3], [0.0, 0.0]));
    assert_eq!(corner(1, 2), ([0.0, 1.0, 0.0], [0.0, 0.0]));
    // (v, vt, vn) triples: 1/1, 2/2, 3/3, 1/-, 3/-, 4/-.
    assert_eq!(mesh.positions.len(), 6);
    assert_eq!(mesh.indices, [[0, 1, 2], [3, 4, 5]]);

    // Within one face, with normals on every corner: the normals stay, and a shared
    // (v, -, vn) corner is one vertex.
    let text = format!("{QUAD}vt 0.25 0.75\nvn 0 0 1\nf 1/1/1 2//1 3//1\nf 1//1 3//1 4/1/1\n");
    let mesh = parse(text.as_bytes());
    assert_eq!(mesh.uv_missing, 4);
    assert_eq!(mesh.normals.as_ref().map(Vec::len), Some(5));
    assert_eq!(mesh.indices, [[0, 1, 2], [3, 2, 4]]);
    let uvs = mesh.uvs.unwrap();
    assert_eq!(
        uvs,
        [[0.25, 0.75], [0.0; 2], [0.0; 2], [0.0; 2], [0.25, 0.75]]
    );

    // Every corner has one: nothing missing; no corner has one: no texture coordinates.
    let full = parse(format!("{QUAD}vt 0 0\nf 1/1 2/1 3/1\n").as_bytes());
    assert_eq!((full.uv_missing, full.uvs.map(|t| t.len())), (0, Some(3)));
    let none = parse(format!("{QUAD}vt 0 0\nf 1 2 3\n").as_bytes());
    assert_eq!((none.uv_missing, none.uvs), (0, None));
    // Normals keep the stricter rule: dropped when some corner has none.
    let some = parse(format!("{QUAD}vn 0 0 1\nf 1//1 2 3\n").as_bytes());
    assert_eq!(some.normals, None);
}

#[test]
fn byte_order_marks_are_read() {
    let mut text = b"\xef\xbb\xbf".to_vec();
    text.extend_from_slice(format!("{QUAD}f 1 2 3\n").as_bytes());
    let mesh = parse(&text);
    assert_eq!((mesh.positions.len(), mesh.triangle_count()), (4, 1));
    let utf16: Vec<u8> = std::iter::once(0xfeff_u16)
        .chain(format!("{QUAD}f 1 2 3 4\n").encode_utf16())
        .flat_map(u16::to_be_bytes)
        .collect();
    assert_eq!(parse(&utf16).indices, [[0, 1, 2], [0, 2, 3]]);
    let e = parse_obj(Path::new("m.obj"), b"\xef\xbb\xbfv 0 0 x\n").unwrap_err();
    assert_eq!(e.to_string(), "m.obj:1: malformed number `x` in a vertex");
}
