//! The glTF 2.0 importer (`src/scene/gltf/`) on the Khronos samples of Debian's
//! `assimp-testmodels`: their counts, their textures in the renders (against an untextured
//! negative control), the `.gltf`, `.glb` and embedded variants against each other,
//! `KHR_texture_transform` against the sample's own markers and the extension's formula, the
//! malformed samples as one-line errors, and `base = "….gltf"`.

use std::path::{Path, PathBuf};

use glam::{Vec2, Vec3};
use metarender::render::bsdf::Bsdf;
use metarender::render::texture::TexCoord;
use metarender::scene::cache::MeshCache;
use metarender::scene::overrides::Override;
use metarender::scene::{Purpose, SceneDesc};

use crate::common::{Dir, assert_error, exr_channel, metarender};

/// The glTF 2.0 samples of `assimp-testmodels` (see [`crate::common::assimp_models`]).
fn samples() -> Option<PathBuf> {
    crate::common::assimp_models().map(|m| m.join("glTF2"))
}

fn load(path: &Path, sets: &[&str]) -> SceneDesc {
    let sets: Vec<Override> = sets.iter().map(|s| Override::parse(s).unwrap()).collect();
    metarender::scene::load_with(path, Purpose::Render, &sets, &mut MeshCache::default())
        .unwrap_or_else(|e| panic!("{e}"))
        .0
}

/// The translated TOML of `path`, as a table, and the warnings.
fn translated(path: &Path) -> (toml::Table, Vec<String>) {
    let t = metarender::scene::gltf::translate(path).unwrap_or_else(|e| panic!("{e}"));
    (
        t.toml.parse().unwrap_or_else(|e| panic!("{e}\n{}", t.toml)),
        t.warnings,
    )
}

fn count(t: &toml::Table, key: &str) -> usize {
    t.get(key).and_then(|v| v.as_array()).map_or(0, |a| a.len())
}

/// A scene on `base` (absolute) lit by a white sky, `size`² pixels at `spp`.
fn lit(dir: &Dir, name: &str, base: &Path, extra: &str) -> PathBuf {
    dir.write(
        name,
        &format!(
            "base = {:?}\n[render]\nwidth = 48\nheight = 48\nspp = 16\nmax_depth = 2\n\n\
             [[lights]]\ntype = \"environment\"\nradiance = 1.0\n{extra}",
            base.display().to_string()
        ),
    )
}

/// Renders `scene` in `dir` to `out`, and returns its R, G and B channels.
fn render(dir: &Dir, scene: &Path, out: &str) -> [Vec<f32>; 3] {
    let o = metarender(
        dir.path("").as_path(),
        &["render", &scene.to_string_lossy(), "-o", out],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let exr = dir.path(out);
    ["R", "G", "B"].map(|c| exr_channel(&exr, c))
}

/// The mean colour of the pixels that are not the sky (the sky is exactly 1 in every
/// channel), and how many there are.
fn object_mean(rgb: &[Vec<f32>; 3]) -> (Vec3, usize) {
    let mut sum = Vec3::ZERO;
    let mut n = 0;
    for ((r, g), b) in rgb[0].iter().zip(&rgb[1]).zip(&rgb[2]) {
        let c = Vec3::new(*r, *g, *b);
        if (c - Vec3::ONE).abs().max_element() > 1e-4 {
            sum += c;
            n += 1;
        }
    }
    (sum / n.max(1) as f32, n)
}

/// Spread of the channels relative to their mean: 0 for a grey.
fn chroma(c: Vec3) -> f32 {
    (c.max_element() - c.min_element()) / (c.element_sum() / 3.0)
}

/// BoxTextured as `.gltf` + `.bin` + PNG, as `.glb` and as one `.gltf` with `data:` URIs: one
/// mesh, one material reading the Cesium logo, no light or camera, the same textured image
/// from all three — and not the image of the same box in white clay.
#[test]
fn box_textured_in_its_three_packagings_imports_and_renders_the_same_textured_box() {
    let Some(root) = samples() else { return };
    let variants = [
        root.join("BoxTextured-glTF/BoxTextured.gltf"),
        root.join("BoxTextured-glTF-Binary/BoxTextured.glb"),
        root.join("BoxTextured-glTF-Embedded/BoxTextured.gltf"),
    ];
    let dir = Dir::new();
    let mut images = Vec::new();
    for (i, v) in variants.iter().enumerate() {
        let (t, warnings) = translated(v);
        assert_eq!(count(&t, "materials"), 1, "{v:?}");
        assert_eq!(count(&t, "objects"), 1, "{v:?}");
        assert_eq!(count(&t, "lights"), 0, "{v:?}");
        let m = &t["materials"].as_array().unwrap()[0];
        assert_eq!(m["type"].as_str(), Some("pbr"));
        assert_eq!(m["metallic"].as_float(), Some(0.0));
        let tex = m["base_color_texture"]["file"].as_str().unwrap();
        assert!(Path::new(tex).is_file(), "{tex}");
        // The .gltf's sampler mirrors S and clamps T (one warning); the .glb and the
        // embedded file's repeat both.
        if i == 0 {
            assert_eq!(warnings.len(), 1, "{warnings:?}");
            assert!(
                warnings[0].contains("wraps S (mirror) and T (clamp)"),
                "{warnings:?}"
            );
            assert_eq!(m["base_color_texture"]["wrap"].as_str(), Some("mirror"));
        } else {
            assert!(warnings.is_empty(), "{warnings:?}");
            assert_eq!(m["base_color_texture"]["wrap"].as_str(), Some("repeat"));
        }
        let desc = load(v, &[]);
        assert_eq!(desc.geometry.surfaces.len(), 1);
        assert_eq!(desc.geometry.meshes[0].triangles.triangle_count(), 12);
        assert!(desc.materials[0].is_textured());
        let scene = lit(&dir, &format!("s{i}.toml"), v, "");
        images.push(render(&dir, &scene, &format!("v{i}.exr")));
    }
    let worst = |a: &[Vec<f32>; 3], b: &[Vec<f32>; 3]| {
        (0..3)
            .flat_map(|c| a[c].iter().zip(&b[c]).map(|(x, y)| (x - y).abs()))
            .fold(0.0f32, f32::max)
    };
    // The same bytes of image and mesh: the same render.
    assert!(
        worst(&images[1], &images[2]) <= 1e-6,
        "{}",
        worst(&images[1], &images[2])
    );
    // The .gltf's texture coordinates run over u ∈ [0, 6], a tile per face: mirrored
    // repeat shows the camera's face mirrored left to right, as the .glb's render mirrored
    // (within noise), and with the same mean.
    let mean_diff = |a: &[Vec<f32>; 3], b: &[Vec<f32>; 3], flip: bool| {
        let mut sum = 0.0;
        for y in 0..48 {
            for x in 0..48 {
                let xb = if flip { 47 - x } else { x };
                for c in 0..3 {
                    sum += (a[c][y * 48 + x] - b[c][y * 48 + xb]).abs();
                }
            }
        }
        sum / (48.0 * 48.0 * 3.0)
    };
    let (mirrored, straight) = (
        mean_diff(&images[0], &images[1], true),
        mean_diff(&images[0], &images[1], false),
    );
    assert!(
        mirrored < straight / 3.0,
        "mirrored {mirrored} vs straight {straight}"
    );
    let (m0, m1) = (object_mean(&images[0]).0, object_mean(&images[1]).0);
    assert!(
        (m0 - m1).abs().max_element() < 0.02 * m1.max_element(),
        "{m0} vs {m1}"
    );
    let (textured, n) = object_mean(&images[0]);
    assert!(n > 200, "the box covers {n} pixels");
    // The negative control: the same PLY under a white diffuse material renders grey.
    let (t, _) = translated(&variants[0]);
    let ply = t["objects"].as_array().unwrap()[0]["file"]
        .as_str()
        .unwrap()
        .to_owned();
    let transform = t["objects"].as_array().unwrap()[0]["transform"].to_string();
    let clay = dir.write(
        "clay.toml",
        &format!(
            "[render]\nwidth = 48\nheight = 48\nspp = 16\nmax_depth = 2\n\
             [camera]\neye = {}\nlook_at = {}\nfov = {}\n\
             [[lights]]\ntype = \"environment\"\nradiance = 1.0\n\
             [[materials]]\nname = \"clay\"\ntype = \"diffuse\"\nreflectance = 0.8\n\
             [[objects]]\ntype = \"mesh\"\nfile = {ply:?}\nmaterial = \"clay\"\ntransform = {transform}\n",
            t["camera"]["eye"], t["camera"]["look_at"], t["camera"]["fov"]
        ),
    );
    let (grey, m) = object_mean(&render(&dir, &clay, "clay.exr"));
    assert!(m > 200, "{m}");
    // The Cesium logo's colours: textured, the box's mean has a hue; clay has none.
    assert!(chroma(grey) < 0.02, "clay {grey}");
    assert!(chroma(textured) > 0.1, "textured {textured} vs clay {grey}");
}

/// Cameras.gltf: a square and two cameras at (0.5, 0.5, 3); the perspective one (yfov 0.7,
/// aspect 1) becomes `[camera]`, the orthographic one a warning.
#[test]
fn the_first_perspective_camera_is_the_camera_and_an_orthographic_one_a_warning() {
    let Some(root) = samples() else { return };
    let path = root.join("cameras/Cameras.gltf");
    let (t, warnings) = translated(&path);
    let f = |v: &toml::Value| -> Vec<f64> {
        v.as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_float().unwrap())
            .collect()
    };
    let cam = &t["camera"];
    let eye = f(&cam["eye"]);
    let at = f(&cam["look_at"]);
    assert!(
        (eye[0] - 0.5).abs() < 1e-6 && (eye[1] - 0.5).abs() < 1e-6 && (eye[2] - 3.0).abs() < 1e-6,
        "{eye:?}"
    );
    // Looking along −z.
    assert!(
        (at[2] - 2.0).abs() < 1e-6 && (at[0] - 0.5).abs() < 1e-6,
        "{at:?}"
    );
    let fov = cam["fov"].as_float().unwrap();
    assert!((fov - 0.7f64.to_degrees()).abs() < 1e-4, "{fov}");
    assert_eq!(t["render"]["width"].as_integer(), Some(720));
    assert_eq!(t["render"]["height"].as_integer(), Some(720));
    assert_eq!(count(&t, "objects"), 1);
    assert_eq!(count(&t, "materials"), 1, "glTF's default material");
    assert!(
        warnings
            .iter()
            .any(|w| w.contains("nodes[2]: orthographic camera skipped")),
        "{warnings:?}"
    );
    assert!(
        warnings
            .iter()
            .all(|w| w.starts_with(&path.display().to_string()))
    );
    let desc = load(&path, &["render.width=8", "render.height=8"]);
    assert_eq!(desc.geometry.surfaces.len(), 1);
}

/// TextureTransformTest: nine materials, twelve nodes; the rotated arrow points at the
/// sample's "Correct" marker, not at its "Error" one, and every transformed material reads
/// its image where `KHR_texture_transform`'s formula says.
#[test]
fn texture_transforms_follow_the_extension_and_the_samples_markers() {
    let Some(root) = samples() else { return };
    let path = root.join("textureTransform/TextureTransformTest.gltf");
    let (t, warnings) = translated(&path);
    assert!(warnings.is_empty(), "{warnings:?}");
    assert_eq!(count(&t, "materials"), 9);
    assert_eq!(count(&t, "objects"), 9, "one per mesh");
    let desc = load(&path, &["render.width=8", "render.height=8"]);
    assert_eq!(desc.geometry.surfaces.len(), 12, "one per node");
    // The quads' PLY files keep glTF's coordinates flipped to OBJ's: the corner at
    // (−½, ½), glTF uv (0, 0) (the image's top-left), has uv (0, 1).
    let ply = t["objects"].as_array().unwrap()[0]["file"]
        .as_str()
        .unwrap();
    let b = metarender_meshio::load_ply(Path::new(ply)).unwrap_or_else(|e| panic!("{e}"));
    let uvs = b.uvs.as_ref().unwrap();
    let corner = b
        .positions
        .points()
        .iter()
        .position(|p| (p[0] + 0.5).abs() < 1e-6 && (p[1] - 0.5).abs() < 1e-6)
        .unwrap();
    assert_eq!(uvs[corner], [0.0, 1.0]);
    // The base colour: the diffuse lobe before the BSDF scaled both lobes (kd + 0.04) to
    // reflect at most 1.
    let albedo = |name: &str, uv: Vec2| -> Vec3 {
        let i = desc.material_names.iter().position(|n| n == name).unwrap();
        match desc.materials[i].bsdf(&TexCoord { uv, footprint: 0.0 }) {
            Some(Bsdf::Glossy { kd, ks, .. }) => kd * (0.04 / ks.x),
            other => panic!("{other:?}"),
        }
    };
    // The arrow quad: glTF uv (0, 0) at its top-left corner; the sample's markers sit 1.1
    // from that corner at −67.5° (correct: the image turned 22.5° clockwise), −45° (no
    // rotation) and −22.5° (the wrong way). Along the correct direction lies the black arrow.
    let along = |degrees: f32, d: f32| {
        let a = degrees.to_radians();
        // Quad-local (x, y) = corner + d (cos a, sin a); OBJ uv = (x + ½, y + ½).
        Vec2::new(d * a.cos(), 1.0 + d * a.sin())
    };
    let dark = |degrees: f32| {
        (0..5)
            .map(|k| albedo("Rotation", along(degrees, 0.35 + 0.08 * k as f32)).max_element())
            .fold(0.0f32, f32::max)
    };
    assert!(
        dark(-67.5) < 0.1,
        "along the correct marker: {}",
        dark(-67.5)
    );
    assert!(dark(-22.5) > 0.5, "along the error marker: {}", dark(-22.5));
    // Each transformed material against the formula, with the image decoded independently.
    let decode = |file: &str| {
        let p = path.parent().unwrap().join(file);
        let d = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(p).unwrap()));
        let mut r = d.read_info().unwrap();
        let mut buf = vec![0; r.output_buffer_size().unwrap()];
        let info = r.next_frame(&mut buf).unwrap();
        (
            info.width as usize,
            info.height as usize,
            info.color_type.samples(),
            buf,
        )
    };
    let srgb = |c: u8| {
        let c = f32::from(c) / 255.0;
        if c <= 0.04045 {
            c / 12.92
        } else {
            ((c + 0.055) / 1.055).powf(2.4)
        }
    };
    // Material, image, offset, rotation, scale (the file's values).
    type Case<'a> = (&'a str, &'a str, [f32; 2], f32, [f32; 2]);
    let cases: [Case<'_>; 6] = [
        ("Offset U", "UV.png", [0.5, 0.0], 0.0, [1.0, 1.0]),
        ("Offset V", "UV.png", [0.0, 0.5], 0.0, [1.0, 1.0]),
        ("Offset UV", "UV.png", [0.5, 0.5], 0.0, [1.0, 1.0]),
        (
            "Rotation",
            "Arrow.png",
            [0.0, 0.0],
            std::f32::consts::FRAC_PI_8,
            [1.0, 1.0],
        ),
        ("Scale", "Arrow.png", [0.0, 0.0], 0.0, [1.5, 1.5]),
        ("All", "Arrow.png", [-0.2, -0.1], 0.3, [1.5, 1.5]),
    ];
    for (name, file, offset, rotation, scale) in cases {
        let (w, h, channels, px) = decode(file);
        let texel = |x: i64, y: i64| {
            // The sampler clamps.
            let (x, y) = (
                x.clamp(0, w as i64 - 1) as usize,
                y.clamp(0, h as i64 - 1) as usize,
            );
            let i = (y * w + x) * channels;
            Vec3::new(srgb(px[i]), srgb(px[i + 1]), srgb(px[i + 2]))
        };
        let mut checked = 0;
        for j in 0..23 {
            for i in 0..23 {
                // glTF uv in the quad, and KHR_texture_transform's uv' = T·R·S·uv with R
                // turning +u towards −v.
                let (u, v) = ((i as f32 + 0.5) / 23.0, (j as f32 + 0.5) / 23.0);
                let (su, sv) = (u * scale[0], v * scale[1]);
                let (s, c) = rotation.sin_cos();
                let (tu, tv) = (offset[0] + c * su + s * sv, offset[1] - s * su + c * sv);
                // The 2×2 texels a bilinear lookup at (tu, tv) blends.
                let (fx, fy) = (tu * w as f32 - 0.5, tv * h as f32 - 0.5);
                let (x0, y0) = (fx.floor() as i64, fy.floor() as i64);
                let near = [
                    texel(x0, y0),
                    texel(x0 + 1, y0),
                    texel(x0, y0 + 1),
                    texel(x0 + 1, y0 + 1),
                ];
                let lo = near.iter().fold(Vec3::splat(f32::MAX), |a, b| a.min(*b));
                let hi = near.iter().fold(Vec3::splat(f32::MIN), |a, b| a.max(*b));
                let got = albedo(name, Vec2::new(u, 1.0 - v));
                assert!(
                    got.cmpge(lo - 2e-3).all() && got.cmple(hi + 2e-3).all(),
                    "{name} at glTF uv ({u}, {v}) → ({tu}, {tv}): {got} not in [{lo}, {hi}]"
                );
                checked += 1;
            }
        }
        assert_eq!(checked, 529);
    }
}

/// The malformed samples — wrong JSON types, indices out of range, schema failures, a
/// missing buffer, infinite positions, a node that is its own ancestor — and files whose
/// content is not what their extension says are one line each, exit status 2, no panic.
#[test]
fn malformed_samples_are_one_line_errors() {
    let Some(root) = samples() else { return };
    let dir = Dir::new();
    let cases: Vec<(PathBuf, &str)> = vec![
        (root.join("wrongTypes/badArray.gltf"), "badArray.gltf:"),
        (root.join("wrongTypes/badNumber.gltf"), "badNumber.gltf:"),
        (root.join("wrongTypes/badObject.gltf"), "badObject.gltf:"),
        (root.join("wrongTypes/badString.gltf"), "badString.gltf:"),
        (root.join("wrongTypes/badUint.gltf"), "badUint.gltf:"),
        (
            root.join("IndexOutOfRange/IndexOutOfRange.gltf"),
            "out of range",
        ),
        (
            root.join("IndexOutOfRange/AllIndicesOutOfRange.gltf"),
            "out of range",
        ),
        (
            root.join("SchemaFailures/sceneWrongType.gltf"),
            "sceneWrongType.gltf:",
        ),
        (root.join("MissingBin/BoxTextured.gltf"), "buffers[0]: "),
        (
            root.join("BoxWithInfinites-glTF-Binary/BoxWithInfinites.glb"),
            "BoxWithInfinites.glb: meshes[0].primitives[0].attributes[\"POSITION\"].min: missing data",
        ),
        (
            root.join("RecursiveNodes/RecursiveNodes.gltf"),
            "the hierarchy has a cycle",
        ),
        (
            root.join("draco/2CylinderEngine.gltf"),
            "requires extension KHR_draco_mesh_compression, which is not supported",
        ),
    ];
    for (file, want) in &cases {
        let out = metarender(dir.path("").as_path(), &["render", &file.to_string_lossy()]);
        assert_error(&out, &[want]);
    }
    // Content against extension: JSON named .glb, GLB named .gltf, neither.
    let json = std::fs::read(root.join("BoxTextured-glTF-Embedded/BoxTextured.gltf")).unwrap();
    let glb = std::fs::read(root.join("BoxTextured-glTF-Binary/BoxTextured.glb")).unwrap();
    std::fs::write(dir.path("json.glb"), &json).unwrap();
    std::fs::write(dir.path("binary.gltf"), &glb).unwrap();
    std::fs::write(dir.path("text.glb"), "hello").unwrap();
    std::fs::write(dir.path("text.gltf"), "hello").unwrap();
    for (name, want) in [
        (
            "json.glb",
            "json.glb: is glTF JSON, not binary glTF: name it .gltf",
        ),
        (
            "binary.gltf",
            "binary.gltf: is binary glTF (GLB), not JSON: name it .glb",
        ),
        ("text.glb", "text.glb: not a binary glTF file"),
        ("text.gltf", "text.gltf: not a glTF file"),
    ] {
        let out = metarender(dir.path("").as_path(), &["render", name]);
        assert_error(&out, &[want]);
    }
    // A JSON syntax error is located at its line and column.
    std::fs::write(
        dir.path("syntax.gltf"),
        "{\n  \"asset\": {\"version\": \"2.0\"},\n  \"nodes\": [,]\n}",
    )
    .unwrap();
    let out = metarender(dir.path("").as_path(), &["render", "syntax.gltf"]);
    assert_error(&out, &["syntax.gltf:3:"]);
    assert!(!dir.files().iter().any(|f| f.ends_with(".exr")));
}

/// Every other glTF 2.0 sample loads (with its skipped features as located warnings) or
/// fails with one line: skins, animations and morph targets are warnings, not silent.
#[test]
fn the_other_samples_load_and_name_what_they_skip() {
    let Some(root) = samples() else { return };
    let warns = |file: &str| {
        let path = root.join(file);
        let desc = load(&path, &["render.width=8", "render.height=8"]);
        (desc.geometry.surfaces.len(), desc.warnings)
    };
    let (n, w) = warns("simple_skin/simple_skin.gltf");
    assert_eq!(n, 1);
    assert!(w.iter().any(|w| w.contains("skin skipped")), "{w:?}");
    assert!(
        w.iter().any(|w| w.contains("1 animation(s) skipped")),
        "{w:?}"
    );
    let (_, w) = warns("glTF-Sample-Models/AnimatedMorphCube-glTF/AnimatedMorphCube.gltf");
    assert!(
        w.iter().any(|w| w.contains("morph targets skipped")),
        "{w:?}"
    );
    let (n, w) = warns("2CylinderEngine-glTF-Binary/2CylinderEngine.glb");
    assert!(n > 20, "{n} surfaces");
    assert!(w.is_empty(), "{w:?}");
    let (n, _) = warns("BoxTexcoords-glTF/boxTexcoords.gltf");
    assert!(n >= 1);
    let (_, w) = warns("BoxTextured-glTF-pbrSpecularGlossiness/BoxTextured.gltf");
    assert!(
        w.iter()
            .any(|w| w.contains("KHR_materials_pbrSpecularGlossiness is not supported")),
        "{w:?}"
    );
}

/// A TOML scene on a glTF base adds a medium and a light and keeps the base's camera,
/// materials and objects; `--set` reaches an imported scene's material.
#[test]
fn a_toml_scene_on_a_gltf_base_adds_to_it() {
    let Some(root) = samples() else { return };
    let base = root.join("BoxTextured-glTF-Binary/BoxTextured.glb");
    let dir = Dir::new();
    let path = lit(
        &dir,
        "s.toml",
        &base,
        "[[objects]]\ntype = \"medium\"\nname = \"lens\"\nmedium = \"luneburg\"\ncenter = [0.0, 0.0, 2.0]\nradius = 0.3\n",
    );
    let with = load(&path, &[]);
    let alone = load(&base, &["materials.Texture.roughness=0.25"]);
    assert_eq!(with.media.len(), 1);
    assert_eq!(with.lights.len(), 1);
    assert_eq!(with.geometry.surfaces.len(), alone.geometry.surfaces.len());
    assert_eq!(with.camera.eye(), alone.camera.eye());
    assert_eq!((with.settings.width, with.settings.height), (48, 48));
    let tc = TexCoord::default();
    let Some(Bsdf::Glossy { distrib, .. }) = alone.materials[0].bsdf(&tc) else {
        panic!()
    };
    assert!((distrib.alpha - 0.0625).abs() < 1e-6, "{}", distrib.alpha);
}

/// An error the loader finds in a translated table is located at the glTF element it came
/// from, imported directly and as a base; an override's still names the override.
#[test]
fn errors_in_translated_tables_name_the_gltf_element() {
    let Some(root) = samples() else { return };
    let dir = Dir::new();
    let sample = root.join("BoxTextured-glTF");
    for f in ["BoxTextured.gltf", "BoxTextured0.bin"] {
        std::fs::copy(sample.join(f), dir.path(f)).unwrap();
    }
    dir.write("CesiumLogoFlat.png", "garbage\n");
    dir.write("s.toml", "base = \"BoxTextured.gltf\"\n");
    let png = dir.path("CesiumLogoFlat.png");
    let want = format!(
        "BoxTextured.gltf: materials[0] \"Texture\": {}: corrupt image",
        png.display()
    );
    for file in ["BoxTextured.gltf", "s.toml"] {
        let out = metarender(dir.path("").as_path(), &["render", file]);
        assert_error(&out, &[]);
        let e = String::from_utf8_lossy(&out.stderr);
        assert!(e.starts_with(&format!("error: {want}")), "{file}: {e}");
    }
    std::fs::copy(sample.join("CesiumLogoFlat.png"), &png).unwrap();
    for file in ["BoxTextured.gltf", "s.toml"] {
        let set = "materials.Texture.roughness=2";
        let out = metarender(dir.path("").as_path(), &["render", file, "--set", set]);
        assert_error(
            &out,
            &[&format!(
                "error: {file}: --set {set}: roughness must be in [0, 1], not 2"
            )],
        );
    }
}

/// A `pbr` material's errors are located at the key at fault.
#[test]
fn pbr_material_errors_are_located_at_the_key() {
    let dir = Dir::new();
    let scene = |m: &str| {
        format!(
            "[camera]\neye = [0, 0, 5]\nlook_at = [0, 0, 0]\n\n[[materials]]\nname = \"p\"\ntype = \"pbr\"\n{m}\n"
        )
    };
    for (m, want) in [
        (
            "roughness = 2.0",
            "s.toml:8:13: roughness must be in [0, 1], not 2",
        ),
        (
            "alpha_mode = \"cut\"",
            "s.toml:8:14: unknown alpha_mode \"cut\"",
        ),
        ("ior = 0.5", "s.toml:8:7: ior must be ≥ 1, not 0.5"),
        ("base_color_texture = \"gone.png\"", "s.toml:8:22: "),
        (
            "normal_texture = { file = \"n.png\", wrap = \"tile\" }",
            "s.toml:8:18: unknown wrap \"tile\"",
        ),
        (
            "base_color = [1, 2, 0]",
            "s.toml:8:14: base_color must be in [0, 1]",
        ),
        ("shine = 1", "s.toml:8:1: unknown field `shine`"),
    ] {
        dir.write("s.toml", &scene(m));
        let out = metarender(dir.path("").as_path(), &["render", "s.toml"]);
        assert_error(&out, &[want]);
    }
}

/// `convert` writes the translated scene with the importer's files copied beside it: the
/// result loads on its own, like the glTF file, and names its files relatively.
#[test]
fn convert_writes_a_scene_that_stands_on_its_own() {
    let Some(root) = samples() else { return };
    let dir = Dir::new();
    std::fs::create_dir(dir.path("out")).unwrap();
    let input = root.join("BoxTextured-glTF-Binary/BoxTextured.glb");
    let out = metarender(
        dir.path("").as_path(),
        &["convert", &input.to_string_lossy(), "-o", "out/box.toml"],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(dir.path("out/box.toml")).unwrap();
    let t: toml::Table = text.parse().unwrap();
    let file = t["objects"].as_array().unwrap()[0]["file"]
        .as_str()
        .unwrap();
    assert!(!file.contains('/') && file.ends_with(".ply"), "{file}");
    assert!(dir.path("out").join(file).is_file());
    let tex = t["materials"].as_array().unwrap()[0]["base_color_texture"]["file"]
        .as_str()
        .unwrap();
    assert!(
        !tex.contains('/') && dir.path("out").join(tex).is_file(),
        "{tex}"
    );
    let converted = load(&dir.path("out/box.toml"), &[]);
    let direct = load(&input, &[]);
    assert_eq!(
        converted.geometry.surfaces.len(),
        direct.geometry.surfaces.len()
    );
    assert_eq!(converted.camera.eye(), direct.camera.eye());
    assert!(converted.materials[0].is_textured());
    // A bad input is one line and writes nothing.
    std::fs::write(dir.path("bad.glb"), "nope").unwrap();
    let out = metarender(
        dir.path("").as_path(),
        &["convert", "bad.glb", "-o", "out/bad.toml"],
    );
    assert_error(&out, &["bad.glb: not a binary glTF file"]);
    assert!(!dir.path("out/bad.toml").exists());
}
