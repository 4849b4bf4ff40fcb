//! Resuming a batch: a finished pair is skipped only when it is what the job would write now.
//! Edited inputs (mesh, MTL, environment map) and damaged outputs (a truncated EXR, a flipped
//! byte in the EXR's pixels or anywhere in the PNG) are rendered again; an untouched pair, or
//! an input touched without a change, is skipped with its bytes kept.

use std::path::Path;

use crate::common::{Dir, metarender};

/// A triangle mesh (`tri.obj`, textured by `tri.mtl`'s `tex.hdr`) in front of the camera, lit
/// by an environment map (`sky.hdr`), three frames of a moving camera.
fn mesh_project(d: &Dir) {
    d.write(
        "s.toml",
        "[render]\nwidth = 24\nheight = 16\nspp = 1\nintegrator = \"direct\"\n\n\
         [camera]\neye = [0, 0, 3]\nlook_at = [0, 0, 0]\n\n\
         [[lights]]\ntype = \"environment-map\"\nfile = \"sky.hdr\"\n\n\
         [[objects]]\ntype = \"mesh\"\nfile = \"meshes/tri.obj\"\n",
    );
    std::fs::create_dir(d.path("meshes")).unwrap();
    d.write("meshes/tri.obj", &obj(1.0));
    d.write("meshes/tri.mtl", &mtl("tex.hdr"));
    hdr(d, "meshes/tex.hdr", 128);
    hdr(d, "sky.hdr", 128);
    d.write(
        "m.toml",
        "[[job]]\nname = \"tri\"\nscene = \"s.toml\"\noutput = \"out/{frame}.exr\"\n\
         [job.frames]\nend = 2\n\
         keys = [{ frame = 0, \"camera.eye\" = [-0.5, 0.0, 3.0] }, \
         { frame = 2, \"camera.eye\" = [0.5, 0.0, 3.0] }]\n",
    );
}

/// A triangle whose top vertex is at height `top`.
fn obj(top: f64) -> String {
    format!(
        "mtllib tri.mtl\nusemtl red\nv -1 -1 0\nv 1 -1 0\nv 0 {top} 0\n\
         vt 0 0\nvt 1 0\nvt 0.5 1\nf 1/1 2/2 3/3\n"
    )
}

/// The MTL of the triangle, its diffuse colour from the image `map`.
fn mtl(map: &str) -> String {
    format!("newmtl red\nKd 1 1 1\nmap_Kd {map}\n")
}

/// A uniform 8×4 Radiance HDR image `name`, RGBE (128, 128, 128, `e`): 2^(e − 129).
fn hdr(d: &Dir, name: &str, e: u8) {
    let mut hdr = b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 4 +X 8\n".to_vec();
    hdr.extend(std::iter::repeat_n([128u8, 128, 128, e], 32).flatten());
    std::fs::write(d.path(name), hdr).unwrap();
}

/// Runs the batch and returns each job's status (`rendered`, `skipped`), by frame.
fn run(d: &Dir) -> Vec<String> {
    let _ = std::fs::remove_file(d.path("log.jsonl"));
    let out = metarender(
        d.path("").as_path(),
        &["batch", "m.toml", "--log", "log.jsonl"],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut lines: Vec<(u64, String)> = std::fs::read_to_string(d.path("log.jsonl"))
        .unwrap()
        .lines()
        .map(|l| {
            let v: serde_json::Value = serde_json::from_str(l).unwrap();
            (
                v["frame"].as_u64().unwrap(),
                v["status"].as_str().unwrap().to_owned(),
            )
        })
        .collect();
    lines.sort();
    lines.into_iter().map(|(_, s)| s).collect()
}

/// The bytes of every output pair, by frame.
fn outputs(d: &Dir, frames: u32) -> Vec<(Vec<u8>, Vec<u8>)> {
    (0..frames)
        .map(|f| {
            let read = |ext: &str| std::fs::read(d.path(&format!("out/{f}.{ext}"))).unwrap();
            (read("exr"), read("png"))
        })
        .collect()
}

#[test]
fn an_edited_input_is_rendered_again_and_an_untouched_one_is_not() {
    let d = Dir::new();
    mesh_project(&d);
    assert_eq!(run(&d), ["rendered"; 3]);
    let first = outputs(&d, 3);
    // Negative controls: untouched, or rewritten with the same bytes (a new mtime): skipped,
    // the bytes as they were.
    assert_eq!(run(&d), ["skipped"; 3]);
    d.write("meshes/tri.obj", &obj(1.0));
    assert_eq!(run(&d), ["skipped"; 3]);
    assert_eq!(outputs(&d, 3), first);
    // Each input edited in turn: every frame again, and images of the edit.
    let mut before = first;
    hdr(&d, "meshes/other.hdr", 126);
    let edits: [(&str, &dyn Fn()); 4] = [
        ("the OBJ", &|| drop(d.write("meshes/tri.obj", &obj(0.2)))),
        ("the texture", &|| hdr(&d, "meshes/tex.hdr", 127)),
        ("the MTL", &|| {
            drop(d.write("meshes/tri.mtl", &mtl("other.hdr")))
        }),
        ("the environment map", &|| hdr(&d, "sky.hdr", 127)),
    ];
    for (what, edit) in edits {
        edit();
        assert_eq!(run(&d), ["rendered"; 3], "after editing {what}");
        let now = outputs(&d, 3);
        for (f, (new, old)) in now.iter().zip(&before).enumerate() {
            assert_ne!(
                new.1, old.1,
                "frame {f}'s PNG is unchanged after editing {what}"
            );
        }
        assert_eq!(run(&d), ["skipped"; 3], "after editing {what}, twice");
        before = now;
    }
}

/// Where the first block's data lies in a single-part EXR: after the header's attributes and
/// the offset table, whose first entry points at the block.
fn first_block_data(exr: &[u8]) -> std::ops::Range<usize> {
    let int = |at: usize| i32::from_le_bytes(exr[at..at + 4].try_into().unwrap()) as usize;
    // Magic and version, then `name\0type\0size value` attributes up to an empty name.
    let (mut at, mut tiled) = (8, false);
    while exr[at] != 0 {
        let nul = |from: usize| from + exr[from..].iter().position(|&b| b == 0).unwrap();
        let name_end = nul(at);
        tiled |= &exr[at..name_end] == b"tiles";
        let type_end = nul(name_end + 1);
        at = type_end + 5 + int(type_end + 1);
    }
    let table = at + 1;
    let first = u64::from_le_bytes(exr[table..table + 8].try_into().unwrap()) as usize;
    assert!(
        first > table && (first - table) % 8 == 0,
        "an offset table at {table}"
    );
    // A block: its coordinates (a tile's x, y and levels, or a line's y), size, data.
    let size_at = first + if tiled { 16 } else { 4 };
    size_at + 4..size_at + 4 + int(size_at)
}

#[test]
fn damaged_outputs_are_rendered_again_to_the_same_bytes() {
    let d = Dir::new();
    mesh_project(&d);
    // No input but the scene, so that the header ends before byte 800.
    let text = std::fs::read_to_string(d.path("s.toml")).unwrap();
    let lights = text.find("[[lights]]").unwrap();
    d.write(
        "s.toml",
        &format!(
            "{}[[lights]]\ntype = \"environment\"\nradiance = [1, 1, 1]\n\n\
             [[objects]]\ntype = \"sphere\"\ncenter = [0, 0, 0]\nradius = 0.8\n",
            &text[..lights]
        ),
    );
    assert_eq!(run(&d), ["rendered"; 3]);
    let first = outputs(&d, 3);
    let exr = &first[1].0;
    let pixels = first_block_data(exr);
    assert!(
        pixels.start < 800 && exr.len() > 800,
        "{pixels:?} of {}",
        exr.len()
    );
    type Damage = fn(&Path);
    let damages: [(&str, Damage); 4] = [
        ("the EXR truncated to 800 bytes", |p| {
            std::fs::File::options()
                .write(true)
                .open(p.with_extension("exr"))
                .unwrap()
                .set_len(800)
                .unwrap();
        }),
        ("a byte of the EXR's pixels flipped", |p| {
            let p = p.with_extension("exr");
            let mut b = std::fs::read(&p).unwrap();
            let r = first_block_data(&b);
            b[(r.start + r.end) / 2] ^= 0x10;
            std::fs::write(&p, b).unwrap();
        }),
        ("a byte of the PNG's pixels flipped", |p| {
            let p = p.with_extension("png");
            let mut b = std::fs::read(&p).unwrap();
            // Inside IDAT: the last chunk before IEND (12 bytes) and its CRC (4).
            let at = b.len() - 12 - 4 - 3;
            b[at] ^= 0x01;
            std::fs::write(&p, b).unwrap();
        }),
        ("the PNG's last byte flipped (IEND's CRC)", |p| {
            let p = p.with_extension("png");
            let mut b = std::fs::read(&p).unwrap();
            *b.last_mut().unwrap() ^= 0x80;
            std::fs::write(&p, b).unwrap();
        }),
    ];
    // Each damage on its own (the pair as first written before each), all reported at once.
    let mut seen = Vec::new();
    let mut expected = Vec::new();
    for (what, damage) in damages {
        std::fs::write(d.path("out/1.exr"), &first[1].0).unwrap();
        std::fs::write(d.path("out/1.png"), &first[1].1).unwrap();
        damage(&d.path("out/1.exr"));
        seen.push((what, run(&d), outputs(&d, 3) == first));
        expected.push((
            what,
            ["skipped", "rendered", "skipped"]
                .map(String::from)
                .to_vec(),
            true,
        ));
    }
    assert_eq!(seen, expected, "(damage, statuses, the same bytes after)");
    // The negative control: untouched, skipped, the bytes kept.
    assert_eq!(run(&d), ["skipped"; 3]);
    assert_eq!(outputs(&d, 3), first);
}
