//! Production scale (issue 9), CI-sized: the mesh loader against `tobj`, the `subdivide` key,
//! instances against the same scene flattened, errors in large files, BVH flavours, `--stats`.
//!
//! Image comparisons render both scenes with the same seed, so they differ only where a ray's
//! hit changes by rounding (a different BVH, or a ray transformed into an instance's space);
//! the tolerances below bound that.

use std::io::Write;
use std::path::Path;

use metarender::render::film::Film;
use metarender::world::World;
use metarender_meshio::generate::{Format, icosphere, write_copies};

use crate::common::{Dir, metarender, repo};

fn render(world: &World) -> Film {
    metarender::integrator::render(world, 0).expect("render").0
}

/// Mean |a − b| over all channels relative to the mean of `a`, and the fraction of pixels whose
/// channels all agree within `1e-3` relative (plus 1e-6 absolute).
fn image_difference(a: &Film, b: &Film) -> (f64, f64) {
    assert_eq!(a.pixels.len(), b.pixels.len());
    let mut diff = 0.0;
    let mut total = 0.0;
    let mut close = 0usize;
    for (p, q) in a.pixels.iter().zip(&b.pixels) {
        let d = (*p - *q).abs();
        diff += f64::from(d.x + d.y + d.z);
        total += f64::from(p.x + p.y + p.z);
        close += usize::from((d.cmple(p.abs() * 1e-3 + 1e-6)).all());
    }
    (
        diff / total.max(1e-30),
        close as f64 / a.pixels.len() as f64,
    )
}

/// A small scene around a mesh object: `[render]` of `w × h` at `spp`, a camera at `eye`
/// looking at `look_at`, a sky and a point light, and the mesh object's lines `object`.
fn scene(
    dir: &Dir,
    name: &str,
    (w, h, spp): (u32, u32, u32),
    eye: [f32; 3],
    look_at: [f32; 3],
    object: &str,
) -> std::path::PathBuf {
    dir.write(
        name,
        &format!(
            "[render]\nwidth = {w}\nheight = {h}\nspp = {spp}\nmax_depth = 3\nseed = 7\n\n\
             [camera]\neye = {eye:?}\nlook_at = {look_at:?}\nfov = 40.0\n\n\
             [[lights]]\ntype = \"environment\"\nradiance = 0.5\n\n\
             [[lights]]\ntype = \"point\"\nposition = {eye:?}\nintensity = 20.0\n\n\
             [[objects]]\ntype = \"mesh\"\n{object}\n"
        ),
    )
}

/// `s.toml`: an 8×8 scene for `validate`, with the mesh object's lines `object`.
fn validation_scene(dir: &Dir, object: &str) -> std::path::PathBuf {
    scene(dir, "s.toml", (8, 8, 1), [0.0, 0.0, 3.0], [0.0; 3], object)
}

/// A tiny scene of the shipped Killeroo cage, with `extra` lines in its mesh object.
fn killeroo_scene(dir: &Dir, extra: &str) -> std::path::PathBuf {
    let obj = repo().join("scenes/killeroo.obj");
    let object = format!("file = {:?}\n{extra}", obj.display().to_string());
    scene(
        dir,
        "s.toml",
        (8, 8, 1),
        [0.0, -300.0, 200.0],
        [0.0; 3],
        &object,
    )
}

/// The first mesh of the loaded [`killeroo_scene`] with `extra`.
fn killeroo_mesh(extra: &str) -> std::sync::Arc<metarender::geometry::Mesh> {
    let dir = Dir::new();
    let path = killeroo_scene(&dir, extra);
    let scene = metarender::scene::load(&path, metarender::scene::Purpose::Render)
        .unwrap_or_else(|e| panic!("{e}"));
    scene.geometry.meshes[0].clone()
}

#[test]
fn loader_mesh_equals_tobj_on_the_shipped_obj() {
    let obj = repo().join("scenes/killeroo.obj");
    let mesh = killeroo_mesh("");
    let (positions, indices) = (mesh.triangles.padded_positions(), mesh.triangles.indices());
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ..tobj::LoadOptions::default()
    };
    let (models, _) = tobj::load_obj(&obj, &options).expect("tobj reads the shipped OBJ");
    // Triangle corners in order, as position bits: tobj numbers vertices per object, the
    // renderer once per file, so the corners (not the indices) are what must agree.
    let want: Vec<[u32; 3]> = models
        .iter()
        .flat_map(|m| {
            let p = &m.mesh.positions;
            m.mesh.indices.iter().map(move |&i| {
                let i = 3 * i as usize;
                [p[i], p[i + 1], p[i + 2]].map(f32::to_bits)
            })
        })
        .collect();
    let got: Vec<[u32; 3]> = indices
        .iter()
        .flatten()
        .map(|&i| {
            let i = 3 * i as usize;
            [positions[i], positions[i + 1], positions[i + 2]].map(f32::to_bits)
        })
        .collect();
    assert_eq!(indices.len(), 8_316);
    assert_eq!(got.len(), want.len());
    let differ = got.iter().zip(&want).filter(|(a, b)| a != b).count();
    assert_eq!(
        differ,
        0,
        "{differ} of {} corners differ from tobj",
        want.len()
    );
    assert_eq!(positions.last(), Some(&0.0), "the padding float");
}

#[test]
fn subdivide_key_gives_the_loop_1_triangles() {
    let obj = repo().join("scenes/killeroo.obj");
    let mesh = killeroo_mesh("subdivide = 1");
    let (positions, indices) = (mesh.triangles.padded_positions(), mesh.triangles.indices());
    let cage = metarender_meshio::load_obj(&obj).unwrap();
    let want = metarender_meshio::subdivide(&cage, 1).unwrap();
    // The count of pbrt's `killeroo-loop1.obj`, and meshio's refinement exactly (which meshio's
    // own tests hold to pbrt's vertices within 1e-5 of the model size).
    assert_eq!(indices.len(), 33_264);
    assert_eq!(indices, &want.indices[..]);
    assert_eq!(positions, want.positions.padded());
    assert_eq!(mesh.normals.len(), want.positions.len(), "limit normals");
}

#[test]
fn shipped_killeroo_scene_renders_as_with_the_loop_1_file() {
    // scenes/killeroo.toml now refines the cage with `subdivide = 1`; the same scene on pbrt's
    // refined file differs only in the normals (limit normals against area-weighted ones) and
    // in noise. Tolerance: the mean radiance within 1 %, and the mean absolute difference no
    // more than 1.2 × that between two seeds of the same scene (the noise).
    let loop1 = repo().join("meshio/tests/data/killeroo-loop1.obj");
    let dir = Dir::new();
    let text = std::fs::read_to_string(repo().join("scenes/killeroo.toml")).unwrap();
    let cage = repo().join("scenes/killeroo.obj");
    let small = |t: &str| {
        t.replace("width = 400", "width = 80")
            .replace("height = 400", "height = 80")
    };
    let subdivided = dir.write(
        "cage.toml",
        &small(&text).replace(
            "\"killeroo.obj\"",
            &format!("{:?}", cage.display().to_string()),
        ),
    );
    let refined = dir.write(
        "loop1.toml",
        &small(&text).replace(
            "file = \"killeroo.obj\"\nsubdivide = 1",
            &format!("file = {:?}", loop1.display().to_string()),
        ),
    );
    let a = render(&crate::common::world(&subdivided));
    let b = render(&crate::common::world(&refined));
    let mut again = crate::common::world(&subdivided);
    again.scene.settings.seed += 1;
    let noise = image_difference(&a, &render(&again)).0;
    let (diff, _) = image_difference(&a, &b);
    let mean = |f: &Film| {
        f.pixels
            .iter()
            .map(|p| f64::from(p.x + p.y + p.z))
            .sum::<f64>()
    };
    let ratio = mean(&b) / mean(&a);
    eprintln!(
        "cage + subdivide vs loop-1 file: difference {diff:.4}, noise {noise:.4}, mean ratio {ratio:.4}"
    );
    assert!((ratio - 1.0).abs() < 0.01, "mean radiance ratio {ratio}");
    assert!(
        diff <= 1.2 * noise,
        "difference {diff} > 1.2 × noise {noise}"
    );
}

#[test]
fn instanced_scene_renders_like_the_flattened_scene() {
    // 8 spheres on a 2×2×2 grid: once as instances of one mesh, once as one OBJ holding the
    // 8 copies (meshio's generator, the same grid). Same seed: the images may differ only
    // where a ray's hit moves by rounding in the instance transform. Tolerance: mean absolute
    // difference below 0.5 % of the mean, and 99 % of the pixels within 1e-3 relative.
    let dir = Dir::new();
    // Without normals, both compute the same area-weighted vertex normals per copy.
    let mut sphere = icosphere(3);
    sphere.normals = None;
    metarender_meshio::write_ply(
        std::fs::File::create(dir.path("one.ply")).unwrap(),
        &sphere,
        metarender_meshio::PlyEncoding::BinaryLittleEndian,
    )
    .unwrap();
    let n = write_copies(
        &sphere,
        8 * sphere.triangle_count() as u64,
        &dir.path("eight.obj"),
        Format::Obj,
    )
    .unwrap();
    assert_eq!(n, 8 * 1280);
    // write_copies spaces copies by 1.1 × the largest extent (2 for the unit sphere).
    let spacing = 1.1 * 2.0;
    let view = ((48, 36, 4), [9.0, 6.0, 8.0], [1.1, 1.1, 1.1]);
    let instanced = scene(
        &dir,
        "inst.toml",
        view.0,
        view.1,
        view.2,
        &format!(
            "file = \"one.ply\"\ninstances = {{ grid = [2, 2, 2], spacing = [{spacing}, {spacing}, {spacing}] }}"
        ),
    );
    let flat = scene(
        &dir,
        "flat.toml",
        view.0,
        view.1,
        view.2,
        "file = \"eight.obj\"",
    );
    let a = crate::common::world(&instanced);
    let b = crate::common::world(&flat);
    assert_eq!(a.scene.geometry.triangles(), 8 * 1280);
    assert_eq!(a.scene.geometry.unique_triangles(), 1280);
    assert_eq!(b.scene.geometry.unique_triangles(), 8 * 1280);
    let (diff, close) = image_difference(&render(&a), &render(&b));
    eprintln!("instanced vs flattened: mean difference {diff:.2e}, pixels within 1e-3: {close:.4}");
    assert!(diff < 5e-3, "mean difference {diff}");
    assert!(close >= 0.99, "pixels within 1e-3: {close}");
}

#[test]
fn bvh_flavours_give_the_same_image() {
    // The same scene with every flavour for the scene and for the mesh. Same seed; BVHs of
    // other shapes may order ties differently, so: mean absolute difference below 0.5 % of
    // the mean, 99 % of the pixels within 1e-3 relative.
    let dir = Dir::new();
    let obj = repo().join("scenes/killeroo.obj");
    let view = ((48, 36, 2), [0.0, -300.0, 200.0], [0.0, 0.0, 0.0]);
    let film = |render_bvh: &str, mesh_bvh: &str| {
        let object = format!(
            "file = {:?}\nsubdivide = 1\nbvh = {mesh_bvh:?}",
            obj.display().to_string()
        );
        let path = scene(&dir, "s.toml", view.0, view.1, view.2, &object);
        let text = std::fs::read_to_string(&path)
            .unwrap()
            .replace("seed = 7", &format!("seed = 7\nbvh = {render_bvh:?}"));
        std::fs::write(&path, text).unwrap();
        render(&crate::common::world(&path))
    };
    let reference = film("balanced", "balanced");
    assert!(reference.pixels.iter().any(|p| p.x > 0.0));
    for (r, m) in [
        ("fast", "fast"),
        ("compact", "compact"),
        ("balanced", "fast"),
        ("fast", "compact"),
    ] {
        let (diff, close) = image_difference(&reference, &film(r, m));
        eprintln!(
            "render.bvh {r}, mesh bvh {m}: mean difference {diff:.2e}, pixels within 1e-3: {close:.4}"
        );
        assert!(diff < 5e-3 && close >= 0.99, "{r}/{m}: {diff}, {close}");
    }
}

/// The numbers of a `--stats` line: `(name, bytes per triangle)` for buffers, BVH, peak RSS.
fn stats(stderr: &str) -> [f64; 3] {
    let line = stderr
        .lines()
        .find(|l| l.starts_with("stats: "))
        .unwrap_or_else(|| panic!("no stats line in:\n{stderr}"));
    ["buffers ", "BVH ", "peak RSS "].map(|key| {
        let rest = &line[line
            .find(key)
            .unwrap_or_else(|| panic!("no {key:?} in {line}"))
            + key.len()..];
        rest.split(' ')
            .next()
            .unwrap()
            .parse::<f64>()
            .unwrap_or_else(|e| panic!("{key}: {e} in {line}"))
    })
}

#[test]
fn stats_numbers_are_sane() {
    // Killeroo cage refined once (33,264 triangles, positions, indices and limit normals):
    // buffers hold at least the 12 B of indices and 6 B of positions per triangle (a closed
    // mesh has about half as many vertices as triangles); Embree's BVH takes 20–150 B per
    // triangle, compact less than balanced; the peak RSS holds both.
    let dir = Dir::new();
    let mut bvh = Vec::new();
    for flavour in ["balanced", "compact"] {
        killeroo_scene(&dir, &format!("subdivide = 1\nbvh = {flavour:?}"));
        let out = metarender(&dir.path(""), &["validate", "--stats", "s.toml"]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "{err}");
        assert!(
            err.contains("stats: 33264 unique triangles, 33264 instanced"),
            "{err}"
        );
        let [buffers, b, rss] = stats(&err);
        assert!(
            (18.0..40.0).contains(&buffers),
            "buffers {buffers} B/triangle"
        );
        assert!((20.0..150.0).contains(&b), "BVH {b} B/triangle");
        assert!(rss >= buffers + b, "peak RSS {rss} < buffers + BVH");
        bvh.push(b);
    }
    assert!(
        bvh[1] < 0.8 * bvh[0],
        "compact {} vs balanced {} B/triangle",
        bvh[1],
        bvh[0]
    );
}

#[test]
fn instances_are_checked_where_they_are_written() {
    let dir = Dir::new();
    dir.write("tri.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    for (instances, want) in [
        (
            "{ grid = [2, 0, 1], spacing = [1, 1, 1] }",
            "s.toml:25:13: instances: no copies",
        ),
        (
            "[[{ rotate = [90, 0, 0, 0] }]]",
            "s.toml:25:13: instances: copy 0: transform step 1: rotation axis must not be zero",
        ),
        ("{ grid = [2, 2] }", "s.toml:25:13: "),
    ] {
        validation_scene(
            &dir,
            &format!("file = \"tri.obj\"\ninstances = {instances}"),
        );
        let out = metarender(&dir.path(""), &["validate", "s.toml"]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{err}");
        assert!(err.contains(want), "missing {want:?} in {err}");
    }
}

/// Writes `copies` copies of `chunk` to `path` with the line `bad` after the first half, and
/// returns the 1-based line number of `bad`.
fn big_file_with_a_bad_line(path: &Path, chunk: &[u8], copies: usize, bad: &str) -> u64 {
    let lines = chunk.iter().filter(|&&b| b == b'\n').count() as u64;
    let mut out = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    for _ in 0..copies / 2 {
        out.write_all(chunk).unwrap();
    }
    writeln!(out, "{bad}").unwrap();
    for _ in copies / 2..copies {
        out.write_all(chunk).unwrap();
    }
    out.flush().unwrap();
    lines * (copies / 2) as u64 + 1
}

/// A bad line in a large OBJ is reported with its line number. CI size: about 50 MB;
/// `METARENDER_SCALE_GB=1` makes it 1 GB.
#[test]
fn bad_line_in_a_large_file_is_reported_with_its_line() {
    let dir = Dir::new();
    write_copies(&icosphere(5), 20_480, &dir.path("chunk.obj"), Format::Obj).unwrap();
    let chunk = std::fs::read(dir.path("chunk.obj")).unwrap();
    let gb: f64 = std::env::var("METARENDER_SCALE_GB")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(0.05);
    let copies = ((gb * 1e9) / chunk.len() as f64).ceil().max(2.0) as usize;
    let line = big_file_with_a_bad_line(&dir.path("big.obj"), &chunk, copies, "f 1 2 x3");
    std::fs::remove_file(dir.path("chunk.obj")).unwrap();
    validation_scene(&dir, "file = \"big.obj\"");
    // Its time is measured by benches/ingest-timing.sh (docs/benchmarks.md).
    let out = metarender(&dir.path(""), &["validate", "s.toml"]);
    let err = String::from_utf8_lossy(&out.stderr);
    eprintln!(
        "{} MB, bad line {line}: {err}",
        std::fs::metadata(dir.path("big.obj")).unwrap().len() / 1_000_000
    );
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains(&format!("big.obj:{line}: malformed face index `x3`")),
        "{err}"
    );
    assert_eq!(err.lines().count(), 1, "{err}");
}

#[test]
fn the_default_bvh_is_chosen_by_the_scene_size() {
    // `render.bvh = "auto"` (the default): balanced below 2²² unique triangles, compact from
    // there on; a named flavour is kept whatever the size. The large scene is a 5.2M-triangle
    // sphere (flat, so no normals are computed), which is only loaded, not built.
    let dir = Dir::new();
    let ply = dir.path("sphere.ply");
    let sphere = icosphere(9);
    assert!(sphere.triangle_count() >= metarender::geometry::bvh::AUTO_COMPACT_FROM);
    let file = std::fs::File::create(&ply).unwrap();
    metarender_meshio::write_ply(
        file,
        &sphere,
        metarender_meshio::PlyEncoding::BinaryLittleEndian,
    )
    .unwrap();
    drop(sphere);
    let flavour = |object: &str, render_bvh: Option<&str>| {
        let path = scene(
            &dir,
            "s.toml",
            (8, 8, 1),
            [0.0, -300.0, 200.0],
            [0.0; 3],
            object,
        );
        if let Some(b) = render_bvh {
            let text = std::fs::read_to_string(&path).unwrap();
            std::fs::write(
                &path,
                text.replace("seed = 7", &format!("seed = 7\nbvh = {b:?}")),
            )
            .unwrap();
        }
        let scene = metarender::scene::load(&path, metarender::scene::Purpose::Render)
            .unwrap_or_else(|e| panic!("{e}"));
        scene.settings.bvh
    };
    use metarender::geometry::BvhFlavor::{Balanced, Compact};
    let killeroo = format!(
        "file = {:?}",
        repo().join("scenes/killeroo.obj").display().to_string()
    );
    let large = format!("file = {:?}\nshading = \"flat\"", ply.display().to_string());
    assert_eq!(flavour(&killeroo, None), Balanced);
    assert_eq!(flavour(&large, None), Compact);
    assert_eq!(flavour(&large, Some("auto")), Compact);
    assert_eq!(flavour(&large, Some("balanced")), Balanced);
    assert_eq!(flavour(&killeroo, Some("compact")), Compact);
    let path = dir.path("s.toml");
    let text = std::fs::read_to_string(&path)
        .unwrap()
        .replace("\"compact\"", "\"smallest\"");
    std::fs::write(&path, text).unwrap();
    let Err(e) = metarender::scene::load(&path, metarender::scene::Purpose::Render) else {
        panic!("an unknown bvh loaded");
    };
    assert!(
        e.to_string()
            .contains("unknown bvh \"smallest\" (known: auto, fast, balanced, compact)"),
        "{e}"
    );
}
