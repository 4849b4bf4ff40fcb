//! The pbrt-v4 importer (`src/scene/pbrt/`): its tokenizer and parser to exact values, its
//! transforms against matrices computed by hand, pbrt-v4's Killeroo scene against the hand
//! conversion `scenes/killeroo.toml`, and its warnings and errors located.

use std::path::Path;
use std::sync::Arc;

use glam::{DMat4, DVec3, DVec4, Vec3};
use metarender::render::light::Light;
use metarender::scene::cache::MeshCache;
use metarender::scene::overrides::Override;
use metarender::scene::pbrt::graphics_state::{self, GraphicsState};
use metarender::scene::pbrt::parser::{self, Values};
use metarender::scene::pbrt::tokenizer::{Kind, tokenize};
use metarender::scene::{Purpose, SceneDesc};

use crate::common::{Dir, assert_error, metarender, repo};

/// pbrt-v4's `killeroo-simple.pbrt`, copied into the test data with its geometry.
fn killeroo_pbrt() -> std::path::PathBuf {
    repo().join("tests/data/pbrt-killeroos/killeroo-simple.pbrt")
}

pub(crate) fn load(path: &Path, sets: &[&str]) -> SceneDesc {
    let sets: Vec<Override> = sets.iter().map(|s| Override::parse(s).unwrap()).collect();
    metarender::scene::load_with(path, Purpose::Render, &sets, &mut MeshCache::default())
        .unwrap_or_else(|e| panic!("{e}"))
        .0
}

/// The translated TOML of `text`, written as `scene.pbrt` in `dir`, as a table.
fn translated(dir: &Dir, text: &str) -> (toml::Table, Vec<String>) {
    let path = dir.write("scene.pbrt", text);
    let t = metarender::scene::pbrt::translate(&path).unwrap_or_else(|e| panic!("{e}"));
    (
        t.toml.parse().unwrap_or_else(|e| panic!("{e}\n{}", t.toml)),
        t.warnings,
    )
}

fn floats(v: &toml::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_float().unwrap())
        .collect()
}

fn close(a: &[f64], b: &[f64], tol: f64) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() <= tol)
}

#[test]
fn tokenizer_gives_each_token_its_kind_and_position() {
    let file: Arc<Path> = Arc::from(Path::new("t.pbrt"));
    let text = "Shape \"sphere\" # a comment [ \"not a token\"\n  \"float radius\" [ -2.5e1 ]\n\"a\\\"b\\n\"";
    let tokens = tokenize(&file, text).unwrap();
    let got: Vec<(Kind, usize, usize)> = tokens
        .into_iter()
        .map(|t| (t.kind, t.loc.line, t.loc.col))
        .collect();
    let word = |w: &str| Kind::Word(w.into());
    let string = |s: &str| Kind::Str(s.into());
    assert_eq!(
        got,
        vec![
            (word("Shape"), 1, 1),
            (string("sphere"), 1, 7),
            (string("float radius"), 2, 3),
            (Kind::Open, 2, 18),
            (word("-2.5e1"), 2, 20),
            (Kind::Close, 2, 27),
            (string("a\"b\n"), 3, 1),
        ]
    );
    let err = tokenize(&file, "Shape\n  \"sphere").unwrap_err();
    assert_eq!((err.0.line, err.0.col), (2, 3), "{}", err.1);
}

#[test]
fn parser_reads_parameters_by_type_and_includes_against_the_main_files_folder() {
    let dir = Dir::new();
    std::fs::create_dir(dir.path("sub")).unwrap();
    // `sub/a.pbrt` includes `sub/b.pbrt` by a path relative to the main file's folder, as
    // pbrt's search directory resolves it.
    dir.write("sub/a.pbrt", "Include \"sub/b.pbrt\"\nTranslate 1 2 3\n");
    dir.write("sub/b.pbrt", "ReverseOrientation\n");
    let main = dir.write(
        "main.pbrt",
        "Shape \"trianglemesh\" \"point P\" [0 0 0 1 0 0 0 1 0] \"integer indices\" [0 1 2]\n\
         \"bool flag\" \"true\" \"bool other\" false \"string name\" \"x\" \"color c\" [0.1 0.2 0.3]\n\
         \"spectrum eta\" \"metal-Ag-eta\"\nImport \"sub/a.pbrt\"\nTransform [1 0 0 0 0 1 0 0 0 0 1 0 5 6 7 1]\n",
    );
    let ds = parser::parse_file(&main).unwrap();
    let names: Vec<&str> = ds.iter().map(|d| d.name.as_str()).collect();
    assert_eq!(
        names,
        ["Shape", "ReverseOrientation", "Translate", "Transform"]
    );
    let shape = &ds[0];
    assert_eq!(shape.strs, ["trianglemesh"]);
    let params: Vec<(&str, &str, &Values)> = shape
        .params
        .iter()
        .map(|p| (p.ty.as_str(), p.name.as_str(), &p.values))
        .collect();
    assert_eq!(
        params,
        vec![
            (
                "point3",
                "P",
                &Values::Nums(vec![0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0])
            ),
            ("integer", "indices", &Values::Nums(vec![0.0, 1.0, 2.0])),
            ("bool", "flag", &Values::Bools(vec![true])),
            ("bool", "other", &Values::Bools(vec![false])),
            ("string", "name", &Values::Strs(vec!["x".into()])),
            ("rgb", "c", &Values::Nums(vec![0.1, 0.2, 0.3])),
            (
                "spectrum",
                "eta",
                &Values::Strs(vec!["metal-Ag-eta".into()])
            ),
        ]
    );
    assert_eq!((shape.params[4].loc.line, shape.params[4].loc.col), (2, 39));
    assert_eq!(ds[2].nums, [1.0, 2.0, 3.0]);
    assert!(ds[1].loc.file.ends_with("sub/b.pbrt"), "{}", ds[1].loc);
    assert_eq!(ds[3].nums[12..15], [5.0, 6.0, 7.0]);
}

/// pbrt's `LookAt` by hand: the rows of the camera-from-world rotation are right = up × dir,
/// up' = dir × right and dir; its translation is −R·eye.
fn look_at_by_hand(eye: [f64; 3], at: [f64; 3], up: [f64; 3]) -> DMat4 {
    let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    let norm = |a: [f64; 3]| {
        let l = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
        [a[0] / l, a[1] / l, a[2] / l]
    };
    let cross = |a: [f64; 3], b: [f64; 3]| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let d = norm(sub(at, eye));
    let r = norm(cross(norm(up), d));
    let u = cross(d, r);
    let row = |v: [f64; 3]| DVec4::new(v[0], v[1], v[2], -dot(v, eye));
    DMat4::from_cols(row(r), row(u), row(d), DVec4::W).transpose()
}

#[test]
fn transforms_compose_as_pbrt_post_multiplies_them() {
    let mut gs = GraphicsState::default();
    let (eye, at, up) = ([400.0, 20.0, 30.0], [0.0, 63.0, -110.0], [0.0, 0.0, 1.0]);
    gs.concat(graphics_state::look_at(DVec3::from(eye), DVec3::from(at), DVec3::from(up)).unwrap());
    gs.concat(graphics_state::rotate(-5.0, DVec3::Z).unwrap());
    gs.concat(DMat4::from_scale(DVec3::new(2.0, 3.0, 4.0)));
    // By hand: LookAt · Rz(−5°) · S, Rz written out.
    let (s, c) = (-5f64).to_radians().sin_cos();
    let rz = DMat4::from_cols(
        DVec4::new(c, s, 0.0, 0.0),
        DVec4::new(-s, c, 0.0, 0.0),
        DVec4::Z,
        DVec4::W,
    );
    let scale = DMat4::from_diagonal(DVec4::new(2.0, 3.0, 4.0, 1.0));
    let want = look_at_by_hand(eye, at, up) * rz * scale;
    let got = gs.cur.ctm;
    for (g, w) in got.to_cols_array().iter().zip(want.to_cols_array()) {
        assert!((g - w).abs() < 1e-9, "{got} vs {want}");
    }
    // The eye maps to the camera's origin, the target onto its +z axis.
    let cam = look_at_by_hand(eye, at, up);
    let t = cam.transform_point3(DVec3::from(at));
    assert!(t.x.abs() < 1e-9 && t.y.abs() < 1e-9 && t.z > 0.0, "{t}");
    // Transform's 16 numbers are column by column: 12, 13, 14 translate.
    let m = graphics_state::from_pbrt_order(&[
        1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 5.0, 6.0, 7.0, 1.0,
    ]);
    assert_eq!(m.transform_point3(DVec3::ZERO), DVec3::new(5.0, 6.0, 7.0));
    // Attribute blocks restore the CTM; CoordSysTransform brings back a named one.
    gs.name_coordinate_system("saved");
    gs.push(false, loc());
    gs.concat(DMat4::from_translation(DVec3::X));
    gs.pop(false).unwrap();
    assert_eq!(gs.cur.ctm, got);
    gs.concat(DMat4::from_translation(DVec3::X));
    assert!(gs.use_coordinate_system("saved"));
    assert_eq!(gs.cur.ctm, got);
}

fn loc() -> metarender::scene::pbrt::Loc {
    metarender::scene::pbrt::Loc {
        file: Arc::from(Path::new("x.pbrt")),
        line: 1,
        col: 1,
    }
}

#[test]
fn handedness_a_plain_look_at_mirrors_the_world_and_scale_minus_one_does_not() {
    let dir = Dir::new();
    let scene = |prefix: &str| {
        format!(
            "{prefix}LookAt 0 0 0  0 0 -1  0 1 0\nCamera \"perspective\" \"float fov\" 45\n\
             Film \"rgb\" \"integer xresolution\" 20 \"integer yresolution\" 40\nWorldBegin\n\
             Translate 1 2 -5\nShape \"sphere\" \"float radius\" 0.5\n"
        )
    };
    // pbrt's camera looking down −z with up +y has right = up × dir = −x: the sphere at
    // x = +1 is on the image's left, so the import moves it to x = −1 (the plane through the
    // eye spanned by the view and up directions is x = 0).
    let (plain, _) = translated(&dir, &scene(""));
    let center = floats(&plain["objects"].as_array().unwrap()[0]["center"]);
    assert!(close(&center, &[-1.0, 2.0, -5.0], 1e-6), "{center:?}");
    let (flipped, _) = translated(&dir, &scene("Scale -1 1 1\n"));
    let center = floats(&flipped["objects"].as_array().unwrap()[0]["center"]);
    assert!(close(&center, &[1.0, 2.0, -5.0], 1e-6), "{center:?}");
    let cam = &flipped["camera"];
    assert!(close(&floats(&cam["eye"]), &[0.0; 3], 1e-9));
    assert!(close(&floats(&cam["look_at"]), &[0.0, 0.0, -1.0], 1e-6));
    assert!(close(&floats(&cam["up"]), &[0.0, 1.0, 0.0], 1e-6));
    // pbrt's fov is the shorter side's: 45° across the 20 pixels, 2·atan(2·tan 22.5°) high.
    let vfov = 2.0 * (2.0 * 22.5f64.to_radians().tan()).atan().to_degrees();
    let got = cam["fov"].as_float().unwrap();
    assert!((got - vfov).abs() < 1e-4, "{got} vs {vfov}");
}

#[test]
fn killeroo_pbrt_matches_the_hand_conversion() {
    let sets = [
        "render.width=40",
        "render.height=40",
        "render.spp=16",
        "render.seed=1",
    ];
    let pbrt = load(&killeroo_pbrt(), &sets);
    let toml = load(&repo().join("scenes/killeroo.toml"), &sets);
    assert!(pbrt.warnings.is_empty(), "{:?}", pbrt.warnings);
    // The camera (the TOML folded `Rotate -5 0 0 1` into the eye, to 3 decimals).
    assert!((pbrt.camera.eye() - toml.camera.eye()).length() < 2e-3);
    assert!((pbrt.camera.forward() - toml.camera.forward()).length() < 1e-5);
    assert_eq!(pbrt.settings.max_depth, toml.settings.max_depth);
    // One sphere light, the same in both (the sphere is on the mirror plane's other side:
    // compare its distance from the eye and its height).
    assert_eq!(pbrt.lights.len(), 1);
    let sphere = |d: &SceneDesc| match d.lights[0] {
        Light::Sphere {
            center,
            radius,
            radiance,
        } => (center, radius, radiance),
        _ => panic!("not a sphere light"),
    };
    let ((pc, pr, pl), (tc, tr, tl)) = (sphere(&pbrt), sphere(&toml));
    assert_eq!((pr, pl), (tr, tl));
    assert!(((pc - pbrt.camera.eye()).length() - (tc - toml.camera.eye()).length()).abs() < 1e-2);
    assert!((pc.z - tc.z).abs() < 1e-3);
    // Triangles: the two Killeroos are one mesh (the Include'd cage, subdivided once: 33,264
    // triangles), the floor and wall two triangles each, as the TOML's quads count; five
    // surfaces with the light's sphere.
    assert_eq!(pbrt.geometry.unique_triangles(), 33_264 + 4);
    assert_eq!(
        pbrt.geometry.unique_triangles(),
        toml.geometry.unique_triangles()
    );
    assert_eq!(pbrt.geometry.surfaces.len(), 5);
    assert_eq!(pbrt.geometry.surfaces.len(), toml.geometry.surfaces.len());
    // The image is the hand conversion's mirrored (pbrt's camera is left-handed, the TOML's
    // right-handed): each half's mean equals the other image's opposite half within noise.
    assert_bands(&render(pbrt), &render(toml), 2, true, 0.02);
}

/// Each of `bands` vertical strips of `a` (the import) has the mean of `b`'s (the hand
/// conversion's) strip, mirrored left to right where `mirrored`, within 5 standard errors of
/// the difference plus `allowance` × the mean (for what the conversion rounds), and some strip
/// differs from its mirror image by more than 10%: an import mirrored the wrong way against
/// the hand conversion fails.
fn assert_bands(
    a: &metarender::render::film::Film,
    b: &metarender::render::film::Film,
    bands: u32,
    mirrored: bool,
    allowance: f64,
) {
    let (w, h) = (a.width, a.height);
    let strips = |f: &metarender::render::film::Film, mirror: bool| {
        let mut out = vec![Vec::new(); bands as usize];
        for y in 0..h {
            for x in 0..w {
                let xx = if mirror { w - 1 - x } else { x };
                let v = f64::from(f.get(xx, y).dot(Vec3::splat(1.0 / 3.0)));
                out[(x * bands / w) as usize].push(v);
            }
        }
        out
    };
    let stats = |xs: &[f64]| {
        let n = xs.len() as f64;
        let m = xs.iter().sum::<f64>() / n;
        let var = xs.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0);
        (m, var / n)
    };
    let (sa, sb) = (strips(a, false), strips(b, mirrored));
    let mut means = Vec::new();
    for (i, (x, y)) in sa.iter().zip(&sb).enumerate() {
        let ((mx, vx), (my, vy)) = (stats(x), stats(y));
        // Pixel means are correlated with the scene's content, not only noise.
        let tol = 5.0 * (vx + vy).sqrt() + allowance * my;
        assert!(
            (mx - my).abs() <= tol,
            "strip {i} of {bands}: {mx} vs {my} (tolerance {tol})"
        );
        means.push(mx);
    }
    // The image is not symmetric: without the mirror the comparison would fail.
    let n = means.len();
    let top = means.iter().copied().fold(0.0, f64::max);
    let asymmetry = (0..n)
        .map(|i| (means[i] - means[n - 1 - i]).abs())
        .fold(0.0, f64::max);
    assert!(asymmetry > 0.1 * top, "strips {means:?}");
}

#[test]
fn unsupported_directives_and_parameters_are_one_located_warning_each() {
    let dir = Dir::new();
    let path = dir.write(
        "scene.pbrt",
        "LookAt 0 -5 0  0 0 0  0 0 1\nCamera \"perspective\" \"float fov\" 40\n\
         PixelFilter \"gaussian\"\nWorldBegin\n\
         Shape \"cylinder\" \"float radius\" 1\n\
         Material \"diffuse\" \"rgb reflectance\" [0.5 0.5 0.5] \"float sigma\" 20\n\
         Shape \"sphere\" \"float radius\" 1 \"float zmax\" 0.5\n\
         LightSource \"point\" \"point3 from\" [0 -3 3] \"blackbody I\" 3000\n\
         LightSource \"goniometric\" \"string filename\" \"g.exr\"\n",
    );
    let desc = load(&path, &["render.width=8", "render.height=8"]);
    let p = path.display();
    let want = [
        format!("{p}:3:1: PixelFilter \"gaussian\" approximated by a box filter"),
        format!("{p}:5:1: Shape \"cylinder\" skipped"),
        format!("{p}:6:52: Material \"diffuse\": parameter \"float sigma\" skipped"),
        format!(
            "{p}:7:1: Shape \"sphere\": a partial sphere (zmin, zmax, phimax) approximated by the whole sphere"
        ),
        format!("{p}:9:1: LightSource \"goniometric\" skipped"),
    ];
    assert_eq!(desc.warnings, want);
    // What was read was kept: the sphere, the point light (a blackbody of luminance 1).
    assert_eq!(desc.geometry.surfaces.len(), 1);
    let Light::Point { intensity, .. } = desc.lights[0] else {
        panic!("not a point light");
    };
    let lum = intensity.dot(Vec3::new(0.2126, 0.7152, 0.0722));
    assert!(
        (lum - 1.0).abs() < 1e-5 && intensity.x > intensity.z,
        "{intensity}"
    );
}

#[test]
fn a_malformed_file_is_one_located_error() {
    let dir = Dir::new();
    let cases = [
        (
            "Camera \"perspective\"\n  \"float fov\" [ 40\nWorldBegin\n",
            "bad.pbrt:2:3: parameter \"fov\": list not closed",
        ),
        (
            "WorldBegin\nShap \"sphere\"\n",
            "bad.pbrt:2:1: unknown directive `Shap`",
        ),
        (
            "WorldBegin\nTranslate 1 x 3\n",
            "bad.pbrt:2:13: expected a number, found `x`",
        ),
        (
            "WorldBegin\nShape \"trianglemesh\" \"point3 P\" [0 0 0 1 0 0 0 1 0] \"integer indices\" [0 1 3]\n",
            "bad.pbrt:2:53: Shape \"trianglemesh\": index 3 out of range (the mesh has 3 vertices)",
        ),
        ("WorldBegin\nInclude \"missing.pbrt\"\n", "bad.pbrt:2:1: "),
        (
            "WorldBegin\nNamedMaterial \"nothing\"\nShape \"sphere\"\n",
            "bad.pbrt:2:1: NamedMaterial: no material named \"nothing\"",
        ),
    ];
    for (text, want) in cases {
        dir.write("bad.pbrt", text);
        let out = metarender(dir.path("").as_path(), &["render", "bad.pbrt"]);
        assert_error(&out, &[want]);
    }
    assert!(!dir.files().iter().any(|f| f.ends_with(".exr")));
}

#[test]
fn a_gltf_file_named_as_a_mesh_is_refused_as_a_scene() {
    let dir = Dir::new();
    dir.write("m.gltf", "{}");
    dir.write(
        "s.toml",
        "[camera]\neye = [0, 0, 5]\nlook_at = [0, 0, 0]\n[[objects]]\ntype = \"mesh\"\nfile = \"m.gltf\"\n",
    );
    let out = metarender(dir.path("").as_path(), &["render", "s.toml"]);
    assert_error(&out, &["a glTF (.gltf) file is a scene, not a mesh"]);
}

#[test]
fn materials_named_spectra_and_instances_translate() {
    let dir = Dir::new();
    let (t, warnings) = translated(
        &dir,
        "Scale -1 1 1\nLookAt 0 -10 0  0 0 0  0 0 1\nCamera \"perspective\"\n\
         Sampler \"halton\" \"integer pixelsamples\" 8\nIntegrator \"sppm\" \"integer maxdepth\" 7\n\
         WorldBegin\n\
         MakeNamedMaterial \"silver\" \"string type\" \"conductor\" \"spectrum eta\" \"metal-Ag-eta\" \"spectrum k\" \"metal-Ag-k\" \"float roughness\" 0.01\n\
         MakeNamedMaterial \"glass\" \"string type\" \"dielectric\" \"spectrum eta\" \"glass-BK7\"\n\
         Texture \"t\" \"spectrum\" \"scale\" \"rgb tex\" [0.5 0.5 0.5] \"float scale\" 0.5\n\
         Material \"coateddiffuse\" \"texture reflectance\" \"t\" \"float roughness\" 0.1\n\
         ObjectBegin \"tri\"\nNamedMaterial \"silver\"\n\
         Shape \"trianglemesh\" \"point3 P\" [0 0 0 1 0 0 0 1 0]\nObjectEnd\n\
         ObjectInstance \"tri\"\nTranslate 5 0 0\nObjectInstance \"tri\"\n",
    );
    assert!(warnings.is_empty(), "{warnings:?}");
    let render = &t["render"];
    assert_eq!(render["spp"].as_integer(), Some(8));
    assert_eq!(render["max_depth"].as_integer(), Some(7));
    assert_eq!(render["integrator"].as_str(), Some("sppm"));
    let materials = t["materials"].as_array().unwrap();
    let by_name = |n: &str| {
        materials
            .iter()
            .find(|m| m["name"].as_str() == Some(n))
            .unwrap()
    };
    let silver = by_name("silver");
    assert!(close(
        &floats(&silver["eta"]),
        &[0.1299, 0.1229, 0.1543],
        1e-6
    ));
    assert!(close(
        &floats(&silver["k"]),
        &[4.1130, 3.3260, 2.4290],
        1e-6
    ));
    assert!((by_name("glass")["eta"].as_float().unwrap() - 1.5186).abs() < 1e-6);
    let coated = by_name("#0");
    assert_eq!(coated["type"].as_str(), Some("coated-diffuse"));
    assert!(close(&floats(&coated["reflectance"]), &[0.25; 3], 1e-9));
    // One mesh object with two instances, 5 apart along x.
    let objects = t["objects"].as_array().unwrap();
    assert_eq!(objects.len(), 1);
    let instances = objects[0]["instances"].as_array().unwrap();
    assert_eq!(instances.len(), 2);
    let tx = |i: usize| {
        instances[i].as_array().unwrap()[0]["matrix"]
            .as_array()
            .unwrap()[3]
            .as_float()
            .unwrap()
    };
    assert!((tx(1) - tx(0) - 5.0).abs() < 1e-9, "{} {}", tx(0), tx(1));
    // And the loader shares the mesh between them.
    let desc = load(
        &dir.path("scene.pbrt"),
        &["render.width=8", "render.height=8"],
    );
    assert_eq!(desc.geometry.surfaces.len(), 2);
    assert_eq!(desc.geometry.meshes.len(), 1);
}

#[test]
fn a_toml_scene_on_a_pbrt_base_adds_a_medium_and_keeps_its_own_positions() {
    let dir = Dir::new();
    let base = killeroo_pbrt();
    let text = format!(
        "base = {:?}\n[render]\nwidth = 24\n\n[[objects]]\ntype = \"medium\"\nname = \"cloak\"\n\
         medium = \"pendry-cloak\"\ncenter = [0.0, 60.0, -100.0]\ninner_radius = 10.0\nouter_radius = 20.0\n",
        base.display().to_string()
    );
    let path = dir.write("cloaked.toml", &text);
    let with = load(&path, &["render.height=16"]);
    let without = load(&base, &["render.height=16"]);
    assert_eq!((with.settings.width, with.settings.height), (24, 16));
    assert_eq!(with.settings.spp, 256, "the base's pixelsamples");
    assert_eq!(with.media.len(), 1);
    assert_eq!(with.lights.len(), without.lights.len());
    assert_eq!(
        with.geometry.surfaces.len(),
        without.geometry.surfaces.len()
    );
    assert_eq!(with.camera.eye(), without.camera.eye());
    // `--set` reaches the base's tables too: its red Killeroo's coat (`#2`, roughness 0.025)
    // made 0.3, α = √0.3; a value out of range is refused there.
    let coat = |d: &SceneDesc| {
        d.materials
            .iter()
            .filter_map(|m| match m.scattering {
                metarender::render::material::Scattering::CoatedDiffuse { alpha, .. } => {
                    Some(alpha)
                }
                _ => None,
            })
            .collect::<Vec<f32>>()
    };
    let set = load(&path, &["render.height=16", "materials.#2.roughness=0.3"]);
    assert!(
        (coat(&set)[0] - 0.3f32.sqrt()).abs() < 1e-6,
        "{:?}",
        coat(&set)
    );
    assert!(
        (coat(&with)[0] - 0.025f32.sqrt()).abs() < 1e-6,
        "{:?}",
        coat(&with)
    );
    let out = metarender(
        dir.path("").as_path(),
        &[
            "validate",
            "cloaked.toml",
            "--set",
            "materials.#2.roughness=-3",
        ],
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && stderr.contains("roughness must be ≥ 0, not -3"),
        "{stderr}"
    );
    // An error in the TOML file is still located in it.
    dir.write("cloaked.toml", &text.replace("outer_radius", "outer_radiu"));
    let out = metarender(dir.path("").as_path(), &["validate", "cloaked.toml"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("cloaked.toml:11:1"), "{stderr}");
}

/// The mean of the film's grey over the pixels `xs` × `ys`.
pub(crate) fn region_mean(
    f: &metarender::render::film::Film,
    xs: std::ops::RangeInclusive<u32>,
    ys: std::ops::RangeInclusive<u32>,
) -> f64 {
    let mut sum = 0.0;
    let mut n = 0.0;
    for y in ys {
        for x in xs.clone() {
            sum += f64::from(f.get(x, y).dot(Vec3::splat(1.0 / 3.0)));
            n += 1.0;
        }
    }
    sum / n
}

pub(crate) fn render(d: SceneDesc) -> metarender::render::film::Film {
    let world = metarender::world::World::build(d).unwrap();
    metarender::integrator::render(&world, 0).unwrap().0
}

#[test]
fn an_imagemap_reflectance_is_the_image_under_pbrts_texture_coordinates() {
    // tests/data/pbrt/imagemap: a quad filling the view under a uniform sky of radiance 1, so
    // each pixel is its reflectance (one bounce, nothing occludes): 0.8 × the texel, sRGB
    // decoded. pbrt's (u, v) = (0, 0) is the image's bottom-left and its camera's right is
    // −x here, so the image's top-left block (255) shows at the film's top right.
    let path = repo().join("tests/data/pbrt/imagemap/imagemap.pbrt");
    let t = metarender::scene::pbrt::translate(&path).unwrap();
    assert!(t.warnings.is_empty(), "{:?}", t.warnings);
    let table: toml::Table = t.toml.parse().unwrap();
    let m = &table["materials"].as_array().unwrap()[0];
    assert!(close(&floats(&m["reflectance"]), &[0.8; 3], 1e-6), "{m}");
    assert!(
        m["reflectance_texture"]["file"]
            .as_str()
            .unwrap()
            .ends_with("quadrants.png")
    );
    let film = render(load(&path, &[]));
    // Pixels 6..=13 and 34..=41 see u or v in [0.66, 0.84] (x = ±0.5 is pixel 24 ± 13.6 at
    // fov 20°), where bilinear filtering reads one 2×2 block only.
    let (near, far) = (6..=13, 34..=41);
    let quadrant = |xs: &std::ops::RangeInclusive<u32>, ys: &std::ops::RangeInclusive<u32>| {
        region_mean(&film, xs.clone(), ys.clone())
    };
    let textures = crate::textures::srgb;
    for (xs, ys, byte, which) in [
        (&far, &near, 255, "top right"),
        (&near, &near, 188, "top left"),
        (&far, &far, 128, "bottom right"),
        (&near, &far, 64, "bottom left"),
    ] {
        let want = 0.8 * textures(byte);
        let got = quadrant(xs, ys);
        // 2% for the noise of light sampling (16 spp, 64 pixels) and filtering.
        assert!(
            (got - want).abs() < 0.02 * want + 1e-3,
            "{which}: {got} vs {want}"
        );
    }
    // The old approximation, grey 0.5 × 0.8 everywhere, is outside these tolerances at
    // every quadrant but one (188 ↦ 0.50): the top right is 2.5 times the bottom left's 0.4.
    assert!(quadrant(&far, &near) > 2.0 * quadrant(&far, &far));
    // pbrt's mapping (u, v) ↦ (su·u + du, sv·v + dv): vscale 0.25 and vdelta 0.625 put every
    // row on the image's top blocks (v' in [0.66, 0.84]), the columns unchanged.
    let dir = Dir::new();
    let text = std::fs::read_to_string(&path).unwrap().replace(
        "\"string filename\" \"quadrants.png\"",
        &format!(
            "\"string filename\" {:?} \"float vscale\" 0.25 \"float vdelta\" 0.625",
            path.with_file_name("quadrants.png").display().to_string()
        ),
    );
    let film = render(load(&dir.write("shifted.pbrt", &text), &[]));
    for (xs, ys, byte) in [(&far, &near, 255), (&far, &far, 255), (&near, &far, 188)] {
        let (got, want) = (
            region_mean(&film, xs.clone(), ys.clone()),
            0.8 * textures(byte),
        );
        assert!((got - want).abs() < 0.02 * want + 1e-3, "{got} vs {want}");
    }
}

/// The warnings of `desc` that do not start with `FILE:LINE:COL: ` for a line > 0.
fn unlocated(warnings: &[String]) -> Vec<&String> {
    warnings
        .iter()
        .filter(|w| {
            let mut parts = w.split(':').skip(1);
            !matches!(
                (parts.next().map(str::parse::<usize>), parts.next().map(str::parse::<usize>)),
                (Some(Ok(l)), Some(Ok(_))) if l > 0
            )
        })
        .collect()
}

#[test]
fn killeroo_gold_pbrt_matches_its_hand_conversion() {
    // pbrt-v4-scenes' killeroo-gold.pbrt: a disk area light (ReverseOrientation: facing
    // down), a distant light along the view, a textured floor and walls (the image is not in
    // the test data), a gold Killeroo of spectrum files (not there either: pbrt-v4's named
    // metal-Au). Against tests/data/pbrt-killeroos/killeroo-gold.toml, by hand.
    let dir = repo().join("tests/data/pbrt-killeroos");
    let sets = [
        "render.width=48",
        "render.height=36",
        "render.spp=32",
        "render.seed=1",
    ];
    let pbrt = load(&dir.join("killeroo-gold.pbrt"), &sets);
    let toml = load(&dir.join("killeroo-gold.toml"), &sets);
    // Four warnings, each located in the file: the disk, the missing image, the two
    // spectrum files.
    assert_eq!(pbrt.warnings.len(), 4, "{:#?}", pbrt.warnings);
    assert!(unlocated(&pbrt.warnings).is_empty(), "{:#?}", pbrt.warnings);
    assert!(pbrt.warnings[0].contains("Shape \"disk\": approximated by 128 triangles"));
    // Counts: lights (the disk's 128 triangles and the distant light; the TOML's square and
    // the distant light), surfaces (disk, floor, two walls, Killeroo), triangles (the cage
    // subdivided once, 33,264; the floor and walls 2 each; the disk 128), materials.
    assert_eq!(pbrt.lights.len(), 128 + 1);
    assert_eq!(toml.lights.len(), 2);
    assert_eq!(pbrt.geometry.surfaces.len(), 5);
    assert_eq!(pbrt.geometry.unique_triangles(), 33_264 + 6 + 128);
    assert_eq!(toml.geometry.unique_triangles(), 33_264 + 8);
    assert!((pbrt.camera.eye() - toml.camera.eye()).length() < 1e-3);
    // The spectrum files stand for pbrt-v4's metal-Au: the hand conversion's η and k.
    let t: toml::Table = metarender::scene::pbrt::translate(&dir.join("killeroo-gold.pbrt"))
        .unwrap()
        .toml
        .parse()
        .unwrap();
    let gold = t["materials"]
        .as_array()
        .unwrap()
        .iter()
        .find(|m| m["type"].as_str() == Some("conductor"))
        .unwrap();
    assert!(close(
        &floats(&gold["eta"]),
        &[0.1239, 0.4080, 1.5675],
        1e-6
    ));
    assert!(close(&floats(&gold["k"]), &[11.7270, 2.3540, 1.7160], 1e-6));
    // The image: mirrored strips within noise, plus 3% for the disk drawn as a square of its
    // area (the floor's irradiance from 940 units away differs by < 1%).
    assert_bands(&render(pbrt), &render(toml), 4, true, 0.03);
}

#[test]
fn killeroo_coated_gold_pbrt_is_the_gold_one_with_its_coat_approximated() {
    let dir = repo().join("tests/data/pbrt-killeroos");
    let gold = metarender::scene::pbrt::translate(&dir.join("killeroo-gold.pbrt")).unwrap();
    let coated =
        metarender::scene::pbrt::translate(&dir.join("killeroo-coated-gold.pbrt")).unwrap();
    // The conductor under the coat is the gold one (η, k, roughness 0.002); the coat is one
    // warning and its roughness another, both located.
    assert_eq!(coated.tables, gold.tables);
    let extra: Vec<&String> = coated
        .warnings
        .iter()
        .filter(|w| w.contains("coatedconductor"))
        .collect();
    assert_eq!(extra.len(), 2, "{:#?}", coated.warnings);
    assert!(extra[0].contains(
        ":74:5: Material \"coatedconductor\": approximated by its conductor without the coat"
    ));
    assert!(extra[1].contains(
        ":77:9: Material \"coatedconductor\": parameter \"float interface.roughness\" skipped"
    ));
    assert_eq!(coated.warnings.len(), gold.warnings.len() + 2);
    assert!(unlocated(&coated.warnings).is_empty());
}

#[test]
fn barcelona_pavilion_materials_import_with_stub_geometry() {
    // pbrt-v4-scenes' barcelona-pavilion/materials.pbrt (19 named materials, 17 textures),
    // included by a stub scene that places a quad of each material, with 2×2 images for the
    // textures it names: every directive is mapped or one located warning, none refused.
    let dir = Dir::new();
    let data = repo().join("tests/data/pbrt/barcelona-pavilion/materials.pbrt");
    let text = std::fs::read_to_string(&data).unwrap();
    dir.write("materials.pbrt", &text);
    std::fs::create_dir(dir.path("textures")).unwrap();
    let images = [
        "Mies-BCN_M121.png",
        "grass_mid_seamless.png",
        "Mies-BCN_M01.png",
        "Mies-BCN_M11.png",
        "Mies-BCN_M081.png",
        "Mies-BCN_M081bump.png",
        "rocks.png",
        "wood.png",
    ];
    for f in images {
        crate::textures::png(&dir.path(&format!("textures/{f}")), 2, 2, |x, _| {
            [200, 150 + 50 * x as u8, 100, 255]
        });
    }
    let names: Vec<&str> = text
        .lines()
        .filter_map(|l| l.strip_prefix("MakeNamedMaterial \""))
        .map(|l| l.trim_end_matches('"'))
        .collect();
    assert_eq!(names.len(), 19);
    let mut scene = String::from(
        "LookAt 0 -40 10  0 0 0  0 0 1\nCamera \"perspective\" \"float fov\" 60\n\
         Film \"rgb\" \"integer xresolution\" 16 \"integer yresolution\" 16\nWorldBegin\n\
         LightSource \"infinite\" \"rgb L\" [1 1 1]\nInclude \"materials.pbrt\"\n",
    );
    for (i, n) in names.iter().enumerate() {
        let x = 3.0 * i as f64;
        scene += &format!(
            "NamedMaterial \"{n}\"\nShape \"trianglemesh\" \"point3 P\" [{x} 0 0 {} 0 0 {} 0 2 {x} 0 2] \
             \"point2 uv\" [0 0 1 0 1 1 0 1] \"integer indices\" [0 1 2 0 2 3]\n",
            x + 2.0,
            x + 2.0
        );
    }
    let path = dir.write("stub.pbrt", &scene);
    let t = metarender::scene::pbrt::translate(&path).unwrap_or_else(|e| panic!("{e}"));
    let table: toml::Table = t.toml.parse().unwrap();
    let materials = table["materials"].as_array().unwrap();
    let objects = table["objects"].as_array().unwrap();
    assert_eq!(materials.len(), 19);
    assert_eq!(objects.len(), 19);
    let by_name = |n: &str| {
        materials
            .iter()
            .find(|m| m["name"].as_str() == Some(n))
            .unwrap_or_else(|| panic!("{n}"))
    };
    // The 8 materials whose reflectance is an image (concrete ×2, grass, marble, marmol
    // verde, pavet, pebbles, wood) read it, × the `scale` textures' factors.
    let textured: Vec<&str> = materials
        .iter()
        .filter(|m| m.get("reflectance_texture").is_some())
        .map(|m| m["name"].as_str().unwrap())
        .collect();
    assert_eq!(textured.len(), 8, "{textured:?}");
    for (name, key, want) in [
        ("concrete", "reflectance", [0.64; 3]),
        ("grass", "reflectance", [0.3; 3]),
        ("wood", "reflectance", [1.0; 3]),
        ("metal", "eta", [1.4220, 0.9249, 0.5950]),
    ] {
        let got = floats(&by_name(name)[key]);
        assert!(close(&got, &want, 1e-6), "{name}.{key}: {got:?}");
    }
    // pavet's displacement is its image, a bump map in world units; water's is a constant
    // (its image is missing), which tilts nothing.
    assert!(
        by_name("pavet")["displacement_texture"]["file"]
            .as_str()
            .unwrap()
            .ends_with("Mies-BCN_M081bump.png")
    );
    assert!(by_name("water").get("displacement_texture").is_none());
    // Warnings, each located in materials.pbrt: `measured` (grey diffuse, its filename read
    // with it), the one image not written here.
    let p = dir.path("materials.pbrt").display().to_string();
    assert!(unlocated(&t.warnings).is_empty(), "{:#?}", t.warnings);
    let want = [
        format!("{p}:53:1: Material \"measured\": approximated by grey diffuse"),
        format!(
            "{p}:99:5: Texture \"water-bump-base\" \"imagemap\": image {} not found: approximated by grey 0.5 × scale",
            dir.path("textures/water-raindrop.png").display()
        ),
    ];
    assert_eq!(t.warnings, want);
    // And it loads and renders: 19 quads, every image read.
    let desc = load(&path, &[]);
    assert_eq!(desc.geometry.surfaces.len(), 19);
    let film = render(desc);
    assert!(region_mean(&film, 0..=15, 0..=15) > 0.0);
}

#[test]
fn an_image_where_no_image_can_go_is_grey_with_a_warning_at_its_texture() {
    // A conductor's roughness and a mix's amount take no image: grey 0.5 × the scale, one
    // warning at the Texture directive each; the mix is then its inputs' constants mixed.
    let dir = Dir::new();
    let png = repo().join("tests/data/pbrt/imagemap/quadrants.png");
    let (t, warnings) = translated(
        &dir,
        &format!(
            "WorldBegin\nTexture \"r\" \"float\" \"imagemap\" \"string filename\" {png:?} \"float scale\" 0.2\n\
             Material \"conductor\" \"texture roughness\" \"r\"\n\
             Texture \"m\" \"spectrum\" \"mix\" \"rgb tex1\" [0 0 0] \"rgb tex2\" [1 1 1] \"texture amount\" \"r\"\n\
             Material \"diffuse\" \"texture reflectance\" \"m\"\n"
        ),
    );
    let p = dir.path("scene.pbrt").display().to_string();
    assert_eq!(
        warnings,
        [
            format!(
                "{p}:2:1: Texture \"r\" \"imagemap\" read as \"roughness\", which takes no image here: approximated by grey 0.5 × its scale"
            ),
            format!(
                "{p}:2:1: Texture \"r\" \"imagemap\" read as \"amount\", which takes no image here: approximated by grey 0.5 × its scale"
            ),
        ]
    );
    let materials = t["materials"].as_array().unwrap();
    assert!((materials[0]["roughness"].as_float().unwrap() - 0.1).abs() < 1e-6);
    assert!(close(
        &floats(&materials[1]["reflectance"]),
        &[0.1; 3],
        1e-6
    ));
    assert!(materials[1].get("reflectance_texture").is_none());
}

#[test]
fn lte_orb_silver_pbrt_with_stub_geometry_matches_its_hand_conversion() {
    // pbrt-v4-scenes' lte-orb-silver.pbrt: `Scale -1 1 1` before the LookAt (no mirror), a
    // ReverseOrientation for the whole world and another in the light's block (they cancel:
    // the quad light faces −y, down onto the orb), a named silver conductor and a coated
    // diffuse. Its orb meshes are not in the test data: a stub of two spheres takes them.
    let dir = Dir::new();
    let data = repo().join("tests/data/pbrt/lte-orb/lte-orb-silver.pbrt");
    let scene = dir.write(
        "lte-orb-silver.pbrt",
        &std::fs::read_to_string(data).unwrap(),
    );
    std::fs::create_dir(dir.path("geometry")).unwrap();
    dir.write(
        "geometry/geometry.pbrt",
        "AttributeBegin\nNamedMaterial \"OuterMat\"\nShape \"sphere\" \"float radius\" 0.1\nAttributeEnd\n\
         AttributeBegin\nNamedMaterial \"InnerMat\"\nTranslate 0.12 0.02 0\nShape \"sphere\" \"float radius\" 0.05\nAttributeEnd\n",
    );
    let hand = dir.write(
        "hand.toml",
        "[render]\nwidth = 1200\nheight = 1200\nspp = 256\n\
         [camera]\neye = [-0.3, 0.5, -0.5]\nlook_at = [0.0, 0.075, 0.0]\nup = [0.0, 1.0, 0.0]\nfov = 37.0\n\
         [[materials]]\nname = \"outer\"\ntype = \"conductor\"\neta = [0.1299, 0.1229, 0.1543]\nk = [4.1130, 3.3260, 2.4290]\nroughness = 0.0025\n\
         [[materials]]\nname = \"inner\"\ntype = \"coated-diffuse\"\nreflectance = [0.2, 0.3, 0.7]\nroughness = 0.1\n\
         [[lights]]\ntype = \"quad\"\ncorner = [-1.0, 3.204597, -0.999721]\nedge1 = [2.0, 0.0, 0.0]\nedge2 = [0.0, 0.047229, 1.999442]\nradiance = 9.5\n\
         [[objects]]\ntype = \"sphere\"\ncenter = [0.0, 0.0, 0.0]\nradius = 0.1\nmaterial = \"outer\"\n\
         [[objects]]\ntype = \"sphere\"\ncenter = [0.12, 0.02, 0.0]\nradius = 0.05\nmaterial = \"inner\"\n",
    );
    let sets = [
        "render.width=32",
        "render.height=32",
        "render.spp=64",
        "render.seed=1",
    ];
    let pbrt = load(&scene, &sets);
    let toml = load(&hand, &sets);
    assert!(pbrt.warnings.is_empty(), "{:#?}", pbrt.warnings);
    // Counts: two light triangles facing down, two spheres and the light's mesh.
    assert_eq!(pbrt.lights.len(), 2);
    for l in &pbrt.lights {
        let Light::Triangle { normal, .. } = l else {
            panic!("not a triangle light");
        };
        assert!(normal.y < -0.99, "{normal}");
    }
    assert_eq!(pbrt.geometry.surfaces.len(), 3);
    assert!((pbrt.camera.eye() - toml.camera.eye()).length() < 1e-6);
    // Not mirrored (pbrt's `Scale -1 1 1` makes its camera right-handed): the strips' means
    // agree as they are, within noise plus 2%.
    assert_bands(&render(pbrt), &render(toml), 4, false, 0.02);
}

/// The one line of a failed run's stderr, without `error: `.
fn error_line(out: &std::process::Output) -> String {
    assert_error(out, &[]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    stderr.trim_end().trim_start_matches("error: ").to_owned()
}

#[test]
fn errors_in_translated_tables_are_located_at_their_directives_directly_and_through_a_base() {
    let dir = Dir::new();
    let at = |args: &[&str]| error_line(&metarender(dir.path("").as_path(), args));
    for f in ["bad.png", "bad.exr", "broken.ply"] {
        dir.write(f, "garbage\n");
    }
    let abs = |f: &str| dir.path(f).display().to_string();
    dir.write(
        "tex.pbrt",
        "# textures\n  Texture \"t\" \"spectrum\" \"imagemap\" \"string filename\" \"bad.png\"\n",
    );
    let texture = "Texture \"t\" \"spectrum\" \"imagemap\" \"string filename\" \"bad.png\"";
    let scene = format!(
        "LookAt 0 0 5  0 0 0  0 1 0\nCamera \"perspective\" \"float fov\" 45\n\
         Film \"rgb\" \"integer xresolution\" 32 \"integer yresolution\" 32\nWorldBegin\n\
         LightSource \"point\" \"rgb I\" [10 10 10] \"point3 from\" [0 0 5]\n\n{texture}\n\
         Material \"diffuse\" \"texture reflectance\" \"t\"\nShape \"sphere\" \"float radius\" 1\n"
    );
    dir.write("b3.toml", "base = \"t3.pbrt\"\n");
    let plain = scene.replace(
        "\"texture reflectance\" \"t\"",
        "\"rgb reflectance\" [0.5 0.5 0.5]",
    );
    // Each scene, and the start of its error: an image's at its texture's directive (in an
    // included file: there), a material's own at its directive (a roughness whose square is
    // beyond f32's range is written as `inf`), an environment map's at its light's, a mesh
    // file that does not load at its shape's.
    let cases = [
        (
            scene.clone(),
            format!(
                "t3.pbrt:7:1: Texture \"t\" \"spectrum\" \"imagemap\": {}: corrupt image",
                abs("bad.png")
            ),
        ),
        (
            scene.replace(texture, "Include \"tex.pbrt\""),
            "tex.pbrt:2:3: Texture \"t\" \"spectrum\" \"imagemap\": ".into(),
        ),
        (
            plain.replace(
                "\"diffuse\"",
                "\"coateddiffuse\" \"float roughness\" 1e30 \"bool remaproughness\" false",
            ),
            "t3.pbrt:8:1: Material \"coateddiffuse\": not a finite number".into(),
        ),
        (
            plain.replace(
                "LightSource \"point\" \"rgb I\" [10 10 10] \"point3 from\" [0 0 5]",
                "LightSource \"infinite\" \"string filename\" \"bad.exr\"",
            ),
            format!("t3.pbrt:5:1: LightSource \"infinite\": {}: ", abs("bad.exr")),
        ),
        (
            plain.replace(
                "Shape \"sphere\" \"float radius\" 1",
                "AttributeBegin\n  Shape \"plymesh\" \"string filename\" \"broken.ply\"\nAttributeEnd",
            ),
            format!("t3.pbrt:10:3: Shape \"plymesh\": {}: ", abs("broken.ply")),
        ),
    ];
    for (text, want) in cases {
        dir.write("t3.pbrt", &text);
        for file in ["t3.pbrt", "b3.toml"] {
            let e = at(&["render", file]);
            assert!(e.starts_with(&want), "{file}: {e}\nwant: {want}");
        }
    }
    dir.write(
        "t3.pbrt",
        &format!("Integrator \"sppm\" \"float radius\" -1\n{plain}"),
    );
    let e = at(&["render", "t3.pbrt"]);
    assert_eq!(
        e,
        "t3.pbrt:1:1: Integrator \"sppm\": render.sppm.radius must be positive, not -1"
    );
    // Through a base, the `[render]` key is written into the TOML file: it names the base.
    let e = at(&["render", "b3.toml"]);
    assert_eq!(
        e,
        "b3.toml: base t3.pbrt: render.sppm.radius must be positive, not -1"
    );
    // An override's error names the override, in the base's tables as in the TOML file's;
    // the TOML file's own text keeps its positions.
    dir.write("t3.pbrt", &plain);
    for (file, set) in [
        ("t3.pbrt", "materials.#0.reflectance=-1"),
        ("b3.toml", "materials.#0.reflectance=-1"),
        ("b3.toml", "render.spp=0"),
    ] {
        let e = at(&["render", file, "--set", set]);
        assert!(e.starts_with(&format!("{file}: --set {set}: ")), "{e}");
    }
    dir.write("b3.toml", "base = \"t3.pbrt\"\n[render]\nspq = 3\n");
    let e = at(&["render", "b3.toml"]);
    assert!(e.starts_with("b3.toml:3:1: unknown field `spq`"), "{e}");
}
