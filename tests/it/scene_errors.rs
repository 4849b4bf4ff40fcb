//! Every error class of the scene format: the message names FILE:LINE:COL and the cause, the
//! exit status is 2, and no output is written.

use crate::common::{Dir, assert_error, metarender};

/// A valid scene; each test breaks one thing in it.
const BASE: &str = r#"[render]
width = 8
height = 8
spp = 1

[camera]
eye = [0.0, 0.0, 5.0]
look_at = [0.0, 0.0, 0.0]
fov = 40.0

[[materials]]
name = "white"
type = "diffuse"
reflectance = 0.8

[[lights]]
type = "point"
position = [0.0, 3.0, 3.0]
intensity = 10.0

[[objects]]
type = "sphere"
center = [0.0, 0.0, 0.0]
radius = 1.0
material = "white"
"#;

/// Renders `text` as `s.toml` and checks the one-line error contains `s.toml:LINE:COL: ` and
/// every needle, and that nothing was written.
fn fails(text: &str, line_col: Option<(usize, usize)>, needles: &[&str]) {
    let dir = Dir::new();
    dir.write("s.toml", text);
    let out = metarender(&dir.path(""), &["render", "s.toml", "-o", "o.exr"]);
    let mut all = needles.to_vec();
    let loc = line_col.map(|(l, c)| format!("s.toml:{l}:{c}: "));
    if let Some(loc) = &loc {
        all.push(loc);
    }
    assert_error(&out, &all);
    assert_eq!(
        dir.files(),
        vec!["s.toml".to_string()],
        "output was written"
    );
}

/// `BASE` with `from` replaced by `to` (which must occur).
fn edit(from: &str, to: &str) -> String {
    assert!(BASE.contains(from), "{from}");
    BASE.replacen(from, to, 1)
}

#[test]
fn base_scene_renders() {
    let dir = Dir::new();
    dir.write("s.toml", BASE);
    let out = metarender(&dir.path(""), &["render", "s.toml", "-o", "o.exr"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn missing_scene_file() {
    let dir = Dir::new();
    let out = metarender(&dir.path(""), &["render", "nope.toml", "-o", "o.exr"]);
    assert_error(&out, &["nope.toml", "No such file"]);
}

#[test]
fn missing_mesh_file() {
    let text = format!("{BASE}\n[[objects]]\ntype = \"mesh\"\nfile = \"gone.obj\"\n");
    fails(&text, Some((29, 8)), &["gone.obj", "No such file"]);
}

#[test]
fn unknown_material() {
    fails(
        &edit("material = \"white\"", "material = \"whit\""),
        Some((25, 12)),
        &["unknown material \"whit\" (known: white)"],
    );
}

#[test]
fn negative_radius() {
    fails(
        &edit("radius = 1.0", "radius = -1.0"),
        Some((24, 10)),
        &["sphere radius must be positive, not -1"],
    );
}

#[test]
fn zero_area_light() {
    let text = format!(
        "{BASE}\n[[lights]]\ntype = \"quad\"\ncorner = [0.0, 2.0, 0.0]\nedge1 = [1.0, 0.0, 0.0]\nedge2 = [2.0, 0.0, 0.0]\nradiance = 1.0\n"
    );
    fails(
        &text,
        Some((27, 1)),
        &["quad light: edge1 and edge2 span zero area"],
    );
    let text = format!(
        "{BASE}\n[[lights]]\ntype = \"sphere\"\ncenter = [0.0, 2.0, 0.0]\nradius = 0.0\nradiance = 1.0\n"
    );
    fails(
        &text,
        Some((30, 10)),
        &["sphere light radius must be positive, not 0"],
    );
}

#[test]
fn fov_out_of_range() {
    fails(
        &edit("fov = 40.0", "fov = 180.0"),
        Some((9, 7)),
        &["camera.fov must be in (0, 180) degrees, not 180"],
    );
}

#[test]
fn malformed_environment_map() {
    let dir = Dir::new();
    dir.write("env.exr", "this is not an EXR file");
    let text = format!("{BASE}\n[[lights]]\ntype = \"environment-map\"\nfile = \"env.exr\"\n");
    dir.write("s.toml", &text);
    let out = metarender(&dir.path(""), &["render", "s.toml", "-o", "o.exr"]);
    assert_error(&out, &["s.toml:29:8: ", "env.exr: ", " image ("]);
    assert!(!dir.path("o.exr").exists());
}

#[test]
fn unknown_key_and_wrong_type() {
    fails(
        &edit("radius = 1.0", "radius = 1.0\nradiu = 2.0"),
        Some((25, 1)),
        &["unknown field `radiu`"],
    );
    fails(
        &edit("spp = 1", "spp = \"many\""),
        Some((4, 7)),
        &["invalid type: string \"many\", expected u32"],
    );
    fails(
        &edit("reflectance = 0.8", "reflectance = \"white\""),
        Some((14, 15)),
        &["a number or an [r, g, b] array"],
    );
}

#[test]
fn unknown_kinds() {
    fails(
        &edit("type = \"diffuse\"", "type = \"plastic\""),
        Some((11, 1)),
        &["unknown material type \"plastic\""],
    );
    fails(
        &edit("type = \"point\"", "type = \"laser\""),
        Some((16, 1)),
        &["unknown light type \"laser\""],
    );
    fails(
        &edit("type = \"sphere\"", "type = \"torus\""),
        Some((21, 1)),
        &["unknown object type \"torus\""],
    );
    fails(
        &edit("[render]", "[render]\nintegrator = \"bdpt\""),
        Some((2, 14)),
        &["unknown integrator \"bdpt\" (known: path, direct, sppm, path-scalar)"],
    );
}

#[test]
fn bad_values() {
    fails(
        &edit("reflectance = 0.8", "reflectance = 1.5"),
        Some((14, 15)),
        &["reflectance must be in [0, 1]"],
    );
    let mesh = "\n[[objects]]\ntype = \"mesh\"\nfile = \"m.obj\"\ntransform = [{ scale = 0.0 }]\n";
    let dir = Dir::new();
    dir.write("m.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    dir.write("s.toml", &format!("{BASE}{mesh}"));
    let out = metarender(&dir.path(""), &["render", "s.toml", "-o", "o.exr"]);
    assert_error(&out, &["s.toml:30:13: ", "transform is singular"]);
}

#[test]
fn bad_medium_key_fails_the_render() {
    let text = format!(
        "{BASE}\n[[objects]]\ntype = \"medium\"\nmedium = \"pendry-cloak\"\n\
         inner_radius = 2.0\nouter_radius = 1.0\n"
    );
    fails(
        &text,
        Some((30, 16)),
        &["medium: inner_radius: must be less than outer_radius"],
    );
}

#[test]
fn nan_and_inf_are_refused_where_they_stand() {
    let text = BASE.replace("position = [0.0, 3.0, 3.0]", "position = [nan, 3.0, 3.0]");
    fails(&text, Some((18, 13)), &["not a finite number"]);
    let text = BASE.replace("radius = 1.0", "radius = -inf");
    fails(&text, Some((24, 10)), &["not a finite number"]);
}

#[test]
fn overlapping_media_are_refused() {
    let lens = |x: f32| {
        format!(
            "\n[[objects]]\ntype = \"medium\"\nmedium = \"luneburg\"\ncenter = [{x}, 0.0, 0.0]\n"
        )
    };
    let text = format!("{BASE}{}{}", lens(0.0), lens(1.5));
    fails(
        &text,
        Some((32, 1)),
        &["medium \"luneburg\" overlaps medium \"luneburg\": media may not overlap"],
    );
}

#[test]
fn validate_checks_without_rendering() {
    let dir = Dir::new();
    let good =
        format!("{BASE}\n[[objects]]\ntype = \"medium\"\nmedium = \"luneburg\"\nradius = 1.0\n");
    dir.write("good.toml", &good);
    let out = metarender(&dir.path(""), &["validate", "good.toml"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let bad = good.replace("radius = 1.0\n", "radius = -1.0\n");
    let bad = bad.replacen("radius = -1.0", "radius = 1.0", 1);
    dir.write("bad.toml", &bad);
    let out = metarender(&dir.path(""), &["validate", "bad.toml"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(
        out.status.code(),
        Some(1),
        "validate exits 1 on a scene problem: {stderr}"
    );
    assert!(
        stderr.contains("bad.toml:30:10: medium: radius"),
        "{stderr}"
    );
    assert_eq!(
        dir.files(),
        vec!["bad.toml".to_string(), "good.toml".to_string()]
    );
}

/// Class 27 (issue 21): an error of a whole table that a `--set` wrote into (the camera's
/// frame) names the `--set`, not the table's line in the file; the file's own errors keep
/// theirs, with or without an override elsewhere.
#[test]
fn an_error_caused_by_set_names_the_set_not_the_file() {
    let dir = Dir::new();
    dir.write("s.toml", BASE);
    for set in [
        "camera.look_at=[0,0,5]",
        "camera.up=[0,0,1]",
        "camera.eye=[0,0,0]",
    ] {
        let out = metarender(
            &dir.path(""),
            &["render", "s.toml", "-o", "o.exr", "--set", set],
        );
        assert_error(
            &out,
            &[&format!(
                "error: s.toml: --set {set}: camera: eye, look_at and up must be finite and span a frame"
            )],
        );
    }
    // The same error written in the file is at the table's line, an unrelated --set or not.
    dir.write(
        "s.toml",
        &edit("look_at = [0.0, 0.0, 0.0]", "look_at = [0.0, 0.0, 5.0]"),
    );
    let out = metarender(
        &dir.path(""),
        &["render", "s.toml", "-o", "o.exr", "--set", "render.spp=2"],
    );
    assert_error(&out, &["error: s.toml:6:1: camera: eye, look_at and up"]);
    assert_eq!(dir.files(), ["s.toml"]);
}

#[test]
fn a_thin_sheet_without_fresnel_is_refused_at_its_key() {
    fails(
        &edit(
            "type = \"diffuse\"\nreflectance = 0.8",
            "type = \"dielectric\"\nthin = true\nfresnel = false",
        ),
        Some((14, 8)),
        &["thin: a thin sheet always reflects by Fresnel"],
    );
}
