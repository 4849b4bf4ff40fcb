//! Grammar-aware fuzzing on stable Rust (proptest): scene TOML, OBJ/MTL text, expressions,
//! batch manifests, `--set` values and PLY files.
//!
//! Properties, for every generated input: no panic; no case runs longer than [`CASE_BOUND`]
//! (a watchdog aborts the test binary, printing the input); every error is one line that names
//! its file first (`FILE:` or `FILE:LINE[:COL]:`); and, through the real binary (each case in a
//! fresh directory, under an address-space limit where memory is the question), a non-zero exit
//! prints exactly one `error: ` line, stderr holds no raw control character, and nothing is left
//! behind but the pair of a successful render. Manifests: `batch --dry-run` lists at most
//! [`MAX_JOBS`] jobs whose outputs are distinct files, and creates nothing. PLY: a valid file
//! reads the triangles it was written with, in all three formats.
//!
//! Short mode (every `cargo test`): a fixed number of cases per target from a fixed seed
//! ([`CASES`] for the old in-process targets, fewer for the new ones, [`BINARY_CASES`] runs of
//! the binary). Long mode: `METARENDER_FUZZ_SECS=600` runs each target for that many seconds
//! from random seeds (`cargo test --test it fuzz -- --test-threads 1`).

use std::io::Read;
use std::path::{Component, Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use metarender::batch::expand::MAX_JOBS;
use metarender::scene::Purpose;
use metarender_meshio::{MeshBuffers, Positions};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestCaseError, TestRng, TestRunner};

use crate::common::Dir;

/// In-process cases per target in short mode.
const CASES: u32 = 10_000;
/// Runs of the real binary in short mode.
const BINARY_CASES: u32 = 40;
/// In-process cases per new target (manifests, `--set`, PLY) in short mode.
const NEW_CASES: u32 = 2_000;
/// Longest time one case may take.
const CASE_BOUND: Duration = Duration::from_secs(10);
/// The address space a run of the binary may take: what a tiny scene needs (threads' stacks
/// and allocator arenas included) with room to spare, far below what trusting a count in a
/// small file would allocate.
const MEMORY_LIMIT: u64 = 2 << 30;

// ---- generators -------------------------------------------------------------------------------

/// A TOML number as text: ordinary values, boundaries, and values beyond f32.
fn number() -> impl Strategy<Value = String> {
    prop_oneof![
        4 => (-10.0f64..10.0).prop_map(|x| format!("{x:.3}")),
        2 => (-3i64..2000).prop_map(|n| n.to_string()),
        1 => prop::sample::select(vec![
            "0", "-0.0", "1e39", "-1e39", "1e308", "3.4e38", "1e-45", "nan", "inf", "-inf",
            "4294967296", "-1", "1_000", "0x10", "1e999",
        ])
        .prop_map(str::to_string),
    ]
}

/// A TOML string as text.
fn string() -> impl Strategy<Value = String> {
    prop_oneof![
        prop::sample::select(vec![
            "path",
            "direct",
            "clamp",
            "aces",
            "reinhard",
            "albedo",
            "depth",
            "m",
            "grey",
            "smooth",
            "flat",
            "m.obj",
            "missing.obj",
            "/dev/zero",
            ".",
            "env.exr",
        ])
        .prop_map(|s| format!("\"{s}\"")),
        "[a-zA-Z0-9 é\\\\\"/._-]{0,12}".prop_map(|s| format!("{s:?}")),
    ]
}

/// A TOML value: numbers, strings, arrays (vectors, colours, matrices), inline tables.
fn value() -> impl Strategy<Value = String> {
    let leaf = prop_oneof![4 => number(), 2 => string(), 1 => Just("true".to_string())];
    leaf.prop_recursive(3, 24, 5, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..5).prop_map(|v| format!("[{}]", v.join(", "))),
            (
                prop::sample::select(vec!["translate", "scale", "rotate", "matrix"]),
                inner
            )
                .prop_map(|(k, v)| format!("{{ {k} = {v} }}")),
        ]
    })
}

/// A vector of three numbers.
fn vec3() -> impl Strategy<Value = String> {
    prop_oneof![
        4 => (number(), number(), number()).prop_map(|(a, b, c)| format!("[{a}, {b}, {c}]")),
        1 => value(),
    ]
}

/// `key = value` lines with keys from `keys` (and sometimes an unknown one).
fn keys(keys: &'static [&'static str]) -> impl Strategy<Value = String> {
    let key = prop_oneof![9 => prop::sample::select(keys), 1 => Just("bogus")];
    let line =
        (key, prop_oneof![2 => vec3(), 3 => value()]).prop_map(|(k, v)| format!("{k} = {v}"));
    prop::collection::vec(line, 0..6).prop_map(|v| v.join("\n"))
}

/// One `[[materials]]`, `[[lights]]` or `[[objects]]` table.
fn table() -> impl Strategy<Value = String> {
    let material = (
        prop::sample::select(vec![
            "diffuse",
            "conductor",
            "mirror",
            "dielectric",
            "coated-diffuse",
            "emissive",
            "x",
        ]),
        keys(&[
            "name",
            "reflectance",
            "eta",
            "k",
            "roughness",
            "radiance",
            "two_sided",
        ]),
    )
        .prop_map(|(t, k)| format!("[[materials]]\ntype = \"{t}\"\nname = \"m\"\n{k}"));
    let light = (
        prop::sample::select(vec![
            "point",
            "spot",
            "sphere",
            "quad",
            "environment",
            "environment-map",
        ]),
        keys(&[
            "position",
            "intensity",
            "look_at",
            "cone_angle",
            "cone_delta",
            "center",
            "radius",
            "radiance",
            "corner",
            "edge1",
            "edge2",
            "file",
            "scale",
            "up",
        ]),
    )
        .prop_map(|(t, k)| format!("[[lights]]\ntype = \"{t}\"\n{k}"));
    let object = (
        prop::sample::select(vec!["mesh", "sphere", "quad", "box"]),
        keys(&[
            "file",
            "material",
            "transform",
            "shading",
            "center",
            "radius",
            "corner",
            "edge1",
            "edge2",
            "name",
        ]),
    )
        .prop_map(|(t, k)| format!("[[objects]]\ntype = \"{t}\"\n{k}"));
    let medium = (
        prop::sample::select(vec![
            "pendry-cloak",
            "luneburg",
            "eaton",
            "maxwell-fisheye",
            "linear",
            "index",
        ]),
        keys(&[
            "center",
            "radius",
            "inner_radius",
            "outer_radius",
            "matrix",
            "method",
        ]),
        expression(),
    )
        .prop_map(|(m, k, n)| {
            format!("[[objects]]\ntype = \"medium\"\nmedium = \"{m}\"\nn = {n:?}\n{k}")
        });
    prop_oneof![3 => material, 3 => light, 4 => object, 1 => medium]
}

/// A whole scene file; `tiny` keeps the image small enough to render quickly.
fn scene_toml(tiny: bool) -> impl Strategy<Value = String> {
    let render = keys(&[
        "width",
        "height",
        "spp",
        "max_depth",
        "seed",
        "integrator",
        "threads",
        "aovs",
        "tonemap",
        "exposure",
    ]);
    let camera = keys(&[
        "eye",
        "look_at",
        "up",
        "fov",
        "lens_radius",
        "focus_distance",
    ]);
    let noise = prop_oneof![
        8 => Just(String::new()),
        1 => "[\\[\\]=\"#a-z0-9 .,{}\n]{0,40}",
        1 => Just("\n[render]\n".to_string()),
    ];
    (render, camera, prop::collection::vec(table(), 0..6), noise).prop_map(
        move |(r, c, tables, noise)| {
            // A tiny render section replaces the generated one.
            let r = if tiny { "width = 8\nheight = 6\nspp = 1".to_string() } else { r };
            format!(
                "[render]\n{r}\n\n[camera]\neye = [0, 0, 3]\nlook_at = [0, 0, 0]\n{c}\n\n{}\n{noise}",
                tables.join("\n\n")
            )
        },
    )
}

/// OBJ text, statement by statement.
fn obj_text() -> impl Strategy<Value = String> {
    let index = prop_oneof![
        (-6i64..10).prop_map(|i| i.to_string()),
        Just("x".to_string())
    ];
    let corner = prop_oneof![
        index.clone(),
        (index.clone(), index.clone()).prop_map(|(a, b)| format!("{a}/{b}")),
        (index.clone(), index.clone(), index.clone()).prop_map(|(a, b, c)| format!("{a}/{b}/{c}")),
        (index.clone(), index).prop_map(|(a, c)| format!("{a}//{c}")),
    ];
    let line = prop_oneof![
        6 => prop::collection::vec(number(), 2..8).prop_map(|v| format!("v {}", v.join(" "))),
        2 => prop::collection::vec(number(), 0..4).prop_map(|v| format!("vt {}", v.join(" "))),
        2 => prop::collection::vec(number(), 0..4).prop_map(|v| format!("vn {}", v.join(" "))),
        6 => prop::collection::vec(corner, 0..6).prop_map(|v| format!("f {}", v.join(" "))),
        1 => prop::sample::select(vec![
            "mtllib m.mtl", "mtllib missing.mtl", "mtllib /dev/zero", "mtllib ", "mtllib .",
            "usemtl a", "usemtl b", "usemtl", "o thing", "g", "s 1", "# comment", "l 1 2", "p 1",
        ])
        .prop_map(str::to_string),
        1 => "[a-z0-9 ./#-]{0,16}",
    ];
    prop::collection::vec(line, 0..24).prop_map(|v| v.join("\n"))
}

/// MTL text, statement by statement.
fn mtl_text() -> impl Strategy<Value = String> {
    let key = prop::sample::select(vec!["Ka", "Kd", "Ks", "Ke", "Ns", "Ni", "d", "Tr", "illum"]);
    let line = prop_oneof![
        2 => prop::sample::select(vec!["newmtl a", "newmtl b", "newmtl", "map_Kd t.png", "map_Kd"])
            .prop_map(str::to_string),
        6 => (key, prop::collection::vec(number(), 0..5))
            .prop_map(|(k, v)| format!("{k} {}", v.join(" "))),
        1 => "[a-zA-Z0-9 ._-]{0,16}",
    ];
    prop::collection::vec(line, 0..12).prop_map(|v| v.join("\n"))
}

/// An expression in x, y, z, r: literals, variables, operators, calls, and some garbage.
fn expression() -> impl Strategy<Value = String> {
    let leaf = prop_oneof![
        3 => number().prop_map(|n| n.replace('_', "")),
        3 => prop::sample::select(vec!["x", "y", "z", "r", "pi", "e"]).prop_map(str::to_string),
        1 => prop::sample::select(vec!["", "(", ")", ",", "q", "sqrt", "1e", "--", "^"])
            .prop_map(str::to_string),
    ];
    leaf.prop_recursive(5, 40, 3, |inner| {
        let f1 = prop::sample::select(vec![
            "sqrt", "exp", "ln", "log10", "sin", "cos", "tan", "asin", "acos", "atan", "sinh",
            "cosh", "tanh", "abs",
        ]);
        let f2 = prop::sample::select(vec!["atan2", "min", "max", "hypot", "pow"]);
        let op = prop::sample::select(vec!["+", "-", "*", "/", "^"]);
        prop_oneof![
            (inner.clone(), op, inner.clone()).prop_map(|(a, o, b)| format!("{a} {o} {b}")),
            inner.clone().prop_map(|a| format!("-({a})")),
            (f1, inner.clone()).prop_map(|(f, a)| format!("{f}({a})")),
            (f2, inner.clone(), inner).prop_map(|(f, a, b)| format!("{f}({a}, {b})")),
        ]
    })
}

/// `s` as a one-line TOML basic string, its control characters escaped (`\u001B`).
fn toml_str(s: &str) -> String {
    let mut out = String::from("\"");
    for c in s.chars() {
        match c {
            '"' | '\\' => {
                out.push('\\');
                out.push(c);
            }
            c if c.is_control() => out += &format!("\\u{:04X}", c as u32),
            c => out.push(c),
        }
    }
    out + "\""
}

/// The pairs of `kv` whose key has not come before (a TOML table holds each key once).
fn first_of_each<V>(kv: Vec<(&'static str, V)>) -> Vec<(&'static str, V)> {
    let mut seen = std::collections::HashSet::new();
    kv.into_iter().filter(|(k, _)| seen.insert(*k)).collect()
}

/// Text with control characters: ESC sequences, CR, NUL, line breaks, tabs, DEL, C1.
fn control_text() -> impl Strategy<Value = String> {
    let piece = prop_oneof![
        3 => "[a-z]{1,4}",
        2 => prop::sample::select(vec![
            "\u{1b}[31m", "\r", "\0", "\n", "\t", "\u{7f}", "\u{9b}", "\u{7}", "\r\n",
            "\u{1b}]0;title\u{7}", "\u{8}",
        ])
        .prop_map(str::to_string),
    ];
    prop::collection::vec(piece, 1..5).prop_map(|v| v.concat())
}

// ---- generators: `--set` ----------------------------------------------------------------------

/// The scene the `--set` targets override: two objects named `twin` (an ambiguous name), one
/// named `my.ball` (a name with a dot), a mesh with an inline-table transform.
const SET_SCENE: &str = "[render]\nwidth = 8\nheight = 6\nspp = 1\n\n[camera]\neye = [0, 0, 3]\n\
    look_at = [0, 0, 0]\n\n[[materials]]\ntype = \"diffuse\"\nname = \"m\"\nreflectance = 0.5\n\n\
    [[lights]]\ntype = \"point\"\nposition = [0, 2, 2]\nintensity = 10\n\n\
    [[objects]]\ntype = \"sphere\"\nname = \"ball\"\ncenter = [0, 0, 0]\nradius = 0.5\nmaterial = \"m\"\n\n\
    [[objects]]\ntype = \"sphere\"\nname = \"my.ball\"\ncenter = [1, 0, 0]\nradius = 0.2\n\n\
    [[objects]]\ntype = \"sphere\"\nname = \"twin\"\ncenter = [-1, 0, 0]\nradius = 0.2\n\n\
    [[objects]]\ntype = \"sphere\"\nname = \"twin\"\ncenter = [-1, 1, 0]\nradius = 0.2\n\n\
    [[objects]]\ntype = \"mesh\"\nname = \"tri\"\nfile = \"m.obj\"\ntransform = { translate = [0, 0, -1] }\n";

/// The mesh [`SET_SCENE`] names.
const TRIANGLE_OBJ: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";

/// A `--set` key: known, unknown, ambiguous (`twin`), by index, a name with a dot, a table, a
/// prefix of another key, empty parts, control characters.
fn set_key() -> impl Strategy<Value = String> {
    prop_oneof![
        8 => prop::sample::select(vec![
            "render.spp", "render.width", "render.height", "render.integrator",
            "render.exposure", "render.tonemap", "render.seed", "render.max_depth",
            "camera.fov", "camera.eye", "camera.look_at", "camera.up", "camera.lens_radius",
            "objects.ball.radius", "objects.ball.center", "objects.0.radius", "objects.1.center",
            "objects.my.ball.radius", "objects.twin.radius", "objects.3.radius",
            "objects.99.radius", "objects.-1.radius", "objects.18446744073709551616.radius",
            "objects.tri.transform", "objects.tri.transform.scale", "objects.tri.file",
            "objects.ball.new_key", "objects.ball", "objects", "materials.m.reflectance",
            "materials.0.type", "materials.m", "lights.0.intensity", "lights.0.position",
            "lights.key.intensity", "render", "render.bogus", "camera.fox", "render.spp.x",
            "objects.nope.radius", "x.y.z", "render..spp", ".spp", "render.", "",
        ])
        .prop_map(str::to_string),
        1 => (
            prop::sample::select(vec!["render.", "objects.ball.", "objects.", "camera.", ""]),
            control_text()
        )
            .prop_map(|(p, s)| format!("{p}{s}")),
    ]
}

/// A `--set` value: every TOML type, nested arrays, inline tables, bare words, huge numbers,
/// strings with control characters, text after a line break, garbage.
fn set_value() -> impl Strategy<Value = String> {
    prop_oneof![
        4 => value(),
        2 => prop::sample::select(vec![
            "direct", "path", "\"direct\"", "'literal'", "true", "false",
            "1979-05-27T07:32:00Z", "1979-05-27", "07:32:00", "99999999999999999999",
            "-9223372036854775808", "9223372036854775807", "1e400", "-1e400", "1e-400",
            "4294967296", "0x7fffffff", "0o17", "0b101", "+inf", "-nan", "1_0", "[]", "[[]]",
            "{}", "{ a = { b = 1 } }", "{ scale = 1e300 }", "[1, \"a\", true]", "", " ", "=",
            "==1", "[1,", "{", "\"unterminated", "\"\"\"a\nb\"\"\"",
        ])
        .prop_map(str::to_string),
        1 => control_text(),
        1 => control_text().prop_map(|s| toml_str(&s)),
        1 => (value(), control_text(), value()).prop_map(|(a, s, b)| format!("{a}{s}{b}")),
        1 => (
            value(),
            prop::sample::select(vec![
                "\nrender.width=8", "\n[render]\nwidth = 8", " # comment", "\r\nx=1", "\n",
            ])
        )
            .prop_map(|(a, b)| format!("{a}{b}")),
    ]
}

/// One `--set` argument, `KEY=VALUE` (sometimes without the `=`).
fn set_arg() -> impl Strategy<Value = String> {
    prop_oneof![
        12 => (set_key(), set_value()).prop_map(|(k, v)| format!("{k}={v}")),
        1 => prop::sample::select(vec!["render.spp", "=1", "render.spp= ", " render.spp = 2 "])
            .prop_map(str::to_string),
    ]
}

// ---- generators: manifests --------------------------------------------------------------------

/// A manifest's frame number as written: small, negative, past the job bound (with any start
/// here: a count at the bound is accepted and lists a million jobs, too slow for a case),
/// beyond i64, fractional, not finite, not a number.
fn frame_number() -> impl Strategy<Value = String> {
    prop_oneof![
        16 => (-3i64..6).prop_map(|n| n.to_string()),
        1 => prop::sample::select(vec![
            "1000006", "-1000004", "1000000000000", "9223372036854775807", "-9223372036854775808",
            "9223372036854775808", "2.5", "-0.0", "1e300", "nan", "inf", "-inf", "\"3\"", "true",
        ])
        .prop_map(str::to_string),
    ]
}

/// A zero-padding width in `{frame:N}`: ordinary, at and past the bound, beyond u64, not one.
fn width() -> impl Strategy<Value = &'static str> {
    prop::sample::select(vec![
        "0",
        "1",
        "2",
        "04",
        "8",
        "64",
        "65",
        "99999",
        "18446744073709551616",
        "-1",
        "x",
        " 4",
        "",
    ])
}

/// An output template: directories (`a/../`, a link `l/` to `out/`), placeholders with widths,
/// sweep keys, broken braces, control characters, and an extension in any case.
fn template() -> impl Strategy<Value = String> {
    let piece = prop_oneof![
        4 => prop::sample::select(vec![
            "out/", "x", "X", "-", "a/../", "./", "b/", "out/../", "l/", "é", "/",
        ])
        .prop_map(str::to_string),
        4 => prop::sample::select(vec!["{job}", "{frame}", "{index}"]).prop_map(str::to_string),
        1 => prop::sample::select(vec![
            "{render.spp}", "{camera.eye}", "{objects.ball.radius}", "{render.integrator}",
        ])
        .prop_map(str::to_string),
        2 => (prop::sample::select(vec!["frame", "index", "job", "render.spp"]), width())
            .prop_map(|(k, w)| format!("{{{k}:{w}}}")),
        1 => prop::sample::select(vec![
            "{", "}", "{frame", "{}", "{nope}", "{:4}", "{{frame}}", "{\n}", "{\u{1b}[31m}",
        ])
        .prop_map(str::to_string),
    ];
    (
        prop::collection::vec(piece, 1..5),
        prop::sample::select(vec![".exr", ".exr", ".EXR", ".Exr", ".png", "", ".exr.exr"]),
    )
        .prop_map(|(p, ext)| format!("{}{ext}", p.concat()))
}

/// A key table of `[job.frames]`: a frame (sometimes none) and values by dotted key.
fn key_table() -> impl Strategy<Value = (Option<String>, String)> {
    let key = prop_oneof![
        8 => prop::sample::select(vec![
            "camera.fov",
            "camera.eye",
            "render.spp",
            "render.exposure",
            "render.integrator",
            "objects.ball.radius",
        ]),
        1 => prop::sample::select(vec!["objects.twin.radius", "bogus.key", "render..x"]),
    ];
    let small = (-10.0f64..10.0).prop_map(|x| format!("{x:.3}"));
    let keyed = prop_oneof![
        6 => small.clone(),
        3 => [small.clone(), small.clone(), small].prop_map(|v| format!("[{}]", v.join(", "))),
        1 => number(),
        1 => string(),
        1 => value(),
    ];
    (
        prop_oneof![40 => frame_number().prop_map(Some), 1 => Just(None)],
        prop::collection::vec((key, keyed), 0..3),
    )
        .prop_map(|(frame, kv)| {
            let values: Vec<String> = first_of_each(kv)
                .iter()
                .map(|(k, v)| format!("{} = {v}", toml_str(k)))
                .collect();
            let body = frame
                .iter()
                .map(|f| format!("frame = {f}"))
                .chain(values)
                .collect::<Vec<_>>()
                .join(", ");
            (frame, format!("{{ {body} }}"))
        })
}

/// `[job.frames]`: start, end (mostly a few frames after the start), interpolation and keys
/// (often in frame order).
fn frames() -> impl Strategy<Value = String> {
    let end = prop_oneof![
        6 => (0i64..8).prop_map(Ok),
        1 => frame_number().prop_map(Err),
    ];
    (
        prop::option::weighted(0.8, frame_number()),
        prop::option::weighted(0.97, end),
        prop::option::weighted(
            0.5,
            prop_oneof![
                8 => prop::sample::select(vec!["\"linear\"", "\"catmull-rom\""]),
                1 => prop::sample::select(vec!["\"cubic\"", "1"]),
            ],
        ),
        prop::collection::vec(key_table(), 0..5),
        prop::bool::weighted(0.8),
    )
        .prop_map(|(start, end, interpolation, mut keys, sorted)| {
            if sorted {
                let at = |f: &Option<String>| f.as_deref().and_then(|f| f.parse::<f64>().ok());
                keys.sort_by(|a, b| {
                    at(&a.0)
                        .partial_cmp(&at(&b.0))
                        .unwrap_or(std::cmp::Ordering::Equal)
                });
            }
            // An end as an offset from the start, where the start is a small number.
            let end = end.map(|e| match (e, start.as_deref().map(str::parse::<i64>)) {
                (Ok(d), Some(Ok(s))) => s.saturating_add(d).to_string(),
                (Ok(d), None) => d.to_string(),
                (Ok(d), Some(Err(_))) => d.to_string(),
                (Err(e), _) => e,
            });
            let mut t = "[job.frames]\n".to_string();
            for (k, v) in [("start", start), ("end", end)] {
                if let Some(v) = v {
                    t += &format!("{k} = {v}\n");
                }
            }
            if let Some(i) = interpolation {
                t += &format!("interpolation = {i}\n");
            }
            let keys: Vec<String> = keys.into_iter().map(|(_, k)| k).collect();
            t + &format!("keys = [{}]\n", keys.join(", "))
        })
}

/// `[job.sweep]`: keys (known, unknown, malformed) with lists of values, or not lists.
fn sweep() -> impl Strategy<Value = String> {
    let key = prop::sample::select(vec![
        "render.spp",
        "camera.fov",
        "objects.ball.radius",
        "camera.eye",
        "render.integrator",
        "bogus",
        "objects.nope.radius",
        "render..spp",
        "a\nb",
    ]);
    let list = prop_oneof![
        4 => prop::collection::vec(prop_oneof![2 => number(), 1 => string(), 1 => vec3()], 0..4)
            .prop_map(|v| format!("[{}]", v.join(", "))),
        1 => value(),
    ];
    prop::collection::vec((key, list), 0..3).prop_map(|kv| {
        let lines: String = first_of_each(kv)
            .iter()
            .map(|(k, v)| format!("{} = {v}\n", toml_str(k)))
            .collect();
        format!("[job.sweep]\n{lines}")
    })
}

/// One `[[job]]`: names that repeat, scenes that exist or not (or are the manifest), a
/// template, `set` entries (line breaks and control characters escaped as TOML does), frames,
/// a sweep, stray keys.
fn job() -> impl Strategy<Value = String> {
    (
        prop::option::weighted(
            0.98,
            prop::sample::select(vec!["a", "b", "a", "orbit", "x y", "é", ""]),
        ),
        prop::sample::select(vec![
            "s.toml",
            "s.toml",
            "s.toml",
            "missing.toml",
            "m.toml",
            "./s.toml",
            "l/../s.toml",
        ]),
        prop::option::weighted(0.98, template()),
        prop::collection::vec(
            prop_oneof![
                3 => prop::sample::select(vec!["render.spp=2", "camera.fov=30", "objects.ball.radius=0.3"])
                    .prop_map(str::to_string),
                1 => set_arg(),
            ],
            0..3,
        ),
        prop::option::weighted(0.6, frames()),
        prop::option::weighted(0.3, sweep()),
        prop_oneof![
            20 => Just(""),
            1 => prop::sample::select(vec!["bogus = 1\n", "set = \"render.spp=1\"\n"]),
        ],
    )
        .prop_map(|(name, scene, output, set, frames, sweep, stray)| {
            let mut t = "[[job]]\n".to_string();
            if let Some(n) = name {
                t += &format!("name = {}\n", toml_str(n));
            }
            t += &format!("scene = {}\n", toml_str(scene));
            if let Some(o) = output {
                t += &format!("output = {}\n", toml_str(&o));
            }
            let set: Vec<String> = set.iter().map(|s| toml_str(s)).collect();
            t += &format!("set = [{}]\n{stray}", set.join(", "));
            t + &frames.unwrap_or_default() + &sweep.unwrap_or_default()
        })
}

/// A whole manifest: up to four jobs, and sometimes stray syntax.
fn manifest_toml() -> impl Strategy<Value = String> {
    let noise = prop_oneof![
        60 => Just(String::new()),
        1 => "[\\[\\]=\"#a-z0-9 .,{}\n]{0,40}",
        1 => Just("\n[[job]]\n".to_string()),
    ];
    let jobs = prop_oneof![
        40 => prop::collection::vec(job(), 1..3),
        1 => Just(Vec::new()),
    ];
    (jobs, noise).prop_map(|(jobs, noise)| format!("{}\n{noise}", jobs.join("\n")))
}

// ---- generators: PLY --------------------------------------------------------------------------

/// A PLY scalar type.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Ty {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

/// A PLY payload's encoding.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Format {
    Ascii,
    Little,
    Big,
}

impl Format {
    const ALL: [Format; 3] = [Format::Ascii, Format::Little, Format::Big];

    fn name(self) -> &'static str {
        match self {
            Format::Ascii => "ascii",
            Format::Little => "binary_little_endian",
            Format::Big => "binary_big_endian",
        }
    }
}

impl Ty {
    const ALL: [Ty; 8] = [
        Ty::I8,
        Ty::U8,
        Ty::I16,
        Ty::U16,
        Ty::I32,
        Ty::U32,
        Ty::F32,
        Ty::F64,
    ];
    const INTEGERS: [Ty; 6] = [Ty::I8, Ty::U8, Ty::I16, Ty::U16, Ty::I32, Ty::U32];

    /// Its name in a header: PLY's, or the sized alias.
    fn name(self, alias: bool) -> &'static str {
        let [plain, sized] = match self {
            Ty::I8 => ["char", "int8"],
            Ty::U8 => ["uchar", "uint8"],
            Ty::I16 => ["short", "int16"],
            Ty::U16 => ["ushort", "uint16"],
            Ty::I32 => ["int", "int32"],
            Ty::U32 => ["uint", "uint32"],
            Ty::F32 => ["float", "float32"],
            Ty::F64 => ["double", "float64"],
        };
        if alias { sized } else { plain }
    }

    /// The largest value it holds.
    fn max(self) -> f64 {
        match self {
            Ty::I8 => 127.0,
            Ty::U8 => 255.0,
            Ty::I16 => 32767.0,
            Ty::U16 => 65535.0,
            Ty::I32 => 2147483647.0,
            Ty::U32 => 4294967295.0,
            Ty::F32 | Ty::F64 => f64::MAX,
        }
    }

    /// `x` as this type holds it (integers convert as Rust's `as` does: saturating, NaN to 0).
    fn stored(self, x: f64) -> f64 {
        match self {
            Ty::I8 => f64::from(x as i8),
            Ty::U8 => f64::from(x as u8),
            Ty::I16 => f64::from(x as i16),
            Ty::U16 => f64::from(x as u16),
            Ty::I32 => f64::from(x as i32),
            Ty::U32 => f64::from(x as u32),
            Ty::F32 => f64::from(x as f32),
            Ty::F64 => x,
        }
    }

    /// Appends `x`, as this type holds it, in `format` (ASCII: the text, without a separator).
    fn put(self, x: f64, format: Format, out: &mut Vec<u8>) {
        macro_rules! bytes {
            ($v:expr) => {{
                let v = $v;
                out.extend_from_slice(&if format == Format::Big {
                    v.to_be_bytes()
                } else {
                    v.to_le_bytes()
                })
            }};
        }
        match (self, format) {
            (Ty::F32, Format::Ascii) => out.extend((x as f32).to_string().bytes()),
            (Ty::F64, Format::Ascii) => out.extend(x.to_string().bytes()),
            (_, Format::Ascii) => out.extend((self.stored(x) as i64).to_string().bytes()),
            (Ty::I8, _) => bytes!(x as i8),
            (Ty::U8, _) => bytes!(x as u8),
            (Ty::I16, _) => bytes!(x as i16),
            (Ty::U16, _) => bytes!(x as u16),
            (Ty::I32, _) => bytes!(x as i32),
            (Ty::U32, _) => bytes!(x as u32),
            (Ty::F32, _) => bytes!(x as f32),
            (Ty::F64, _) => bytes!(x),
        }
    }
}

/// One property of a PLY element.
#[derive(Debug, Clone)]
enum Prop {
    /// A scalar: its type, whether the header uses the sized alias, its name.
    Scalar(Ty, bool, &'static str),
    /// A list: its count type, its value type, its name.
    List(Ty, Ty, &'static str),
}

/// One PLY element: its name, its count as written, its properties.
#[derive(Debug, Clone)]
struct Elem {
    name: &'static str,
    count: String,
    props: Vec<Prop>,
}

/// A PLY file for the fuzzer, printed as escaped text.
#[derive(Clone)]
struct PlyFile(Vec<u8>);

impl std::fmt::Debug for PlyFile {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} bytes: \"{}\"", self.0.len(), self.0.escape_ascii())
    }
}

/// An element count as written: small, at 2³¹ and 2³², beyond u64, negative, not a number.
fn ply_count() -> impl Strategy<Value = String> {
    prop_oneof![
        12 => (0u64..7).prop_map(|n| n.to_string()),
        2 => prop::sample::select(vec![
            "2147483648", "4294967295", "4294967296", "4294967297", "1099511627776",
            "9223372036854775808", "18446744073709551615",
        ])
        .prop_map(str::to_string),
        1 => prop::sample::select(vec!["18446744073709551616", "-1", "1.5", "", "x"])
            .prop_map(str::to_string),
    ]
}

/// The count of a `vertex` or `face` element: mostly a few records, else [`ply_count`].
fn mesh_count() -> impl Strategy<Value = String> {
    prop_oneof![3 => (1u64..7).prop_map(|n| n.to_string()), 1 => ply_count()]
}

fn ply_type() -> impl Strategy<Value = Ty> {
    prop::sample::select(Ty::ALL.to_vec())
}

/// A `vertex` element: `x y z` (sometimes one missing) and perhaps normals, texture
/// coordinates and colours, of any types, in any order.
fn ply_vertex() -> impl Strategy<Value = Elem> {
    let names = prop_oneof![
        6 => Just(vec!["x", "y", "z"]),
        2 => Just(vec!["x", "y", "z", "nx", "ny", "nz"]),
        2 => Just(vec!["x", "y", "z", "u", "v", "red"]),
        1 => Just(vec!["x", "y", "z", "s", "t", "texture_u", "texture_v"]),
        1 => Just(vec!["x", "z"]),
    ];
    (
        names,
        mesh_count(),
        prop::collection::vec((ply_type(), prop::bool::ANY), 8),
    )
        .prop_flat_map(|(names, count, types)| {
            let props: Vec<Prop> = names
                .iter()
                .zip(types)
                .map(|(n, (t, alias))| Prop::Scalar(t, alias, n))
                .collect();
            (Just(props).prop_shuffle(), Just(count))
        })
        .prop_map(|(props, count)| Elem {
            name: "vertex",
            count,
            props,
        })
}

/// A `face` element: an index list (either name, count and value types mostly integers) and
/// perhaps a scalar or a second list; rarely no property at all.
fn ply_face() -> impl Strategy<Value = Elem> {
    let list_name = prop::sample::select(vec![
        "vertex_indices",
        "vertex_indices",
        "vertex_index",
        "other",
    ]);
    let integer = || prop_oneof![6 => prop::sample::select(Ty::INTEGERS.to_vec()), 1 => ply_type()];
    (
        mesh_count(),
        (integer(), integer(), list_name),
        prop::option::weighted(0.3, (ply_type(), prop::bool::ANY)),
        prop::bool::weighted(0.1),
        prop::bool::weighted(0.05),
    )
        .prop_map(
            |(count, (count_ty, index_ty, name), scalar, second, empty)| {
                let mut props = vec![Prop::List(count_ty, index_ty, name)];
                if let Some((t, alias)) = scalar {
                    props.insert(0, Prop::Scalar(t, alias, "flags"));
                }
                if second {
                    props.push(Prop::List(Ty::U8, Ty::F32, "texcoord"));
                }
                if empty {
                    props.clear();
                }
                Elem {
                    name: "face",
                    count,
                    props,
                }
            },
        )
}

/// Any other element: a name (some repeat `vertex` or `face`), a count, scalars and lists.
fn ply_other() -> impl Strategy<Value = Elem> {
    let prop = prop_oneof![
        3 => (ply_type(), prop::bool::ANY, prop::sample::select(vec!["junk", "x", "vertex_indices"]))
            .prop_map(|(t, a, n)| Prop::Scalar(t, a, n)),
        1 => (ply_type(), ply_type()).prop_map(|(c, t)| Prop::List(c, t, "items")),
    ];
    (
        prop::sample::select(vec!["edge", "material", "extra", "vertex", "face"]),
        ply_count(),
        prop::collection::vec(prop, 0..4),
    )
        .prop_map(|(name, count, props)| Elem { name, count, props })
}

/// How a generated PLY file is damaged after it is written.
#[derive(Debug, Clone, Copy)]
enum Damage {
    None,
    /// Cut at this fraction of its length.
    Truncate(f64),
    /// A NUL byte at this fraction.
    Nul(f64),
    /// One byte flipped at this fraction.
    Flip(f64),
    /// Bytes appended.
    Append,
}

/// A hostile PLY file: a header (format, comments with control characters and NULs, elements
/// from [`ply_vertex`], [`ply_face`], [`ply_other`], an `end_header` line that may be missing
/// or malformed), the payload the header declares (at most 6 records an element; values small,
/// huge, negative, NaN; list counts up to their type's maximum; indices in and out of range),
/// then perhaps [`Damage`].
fn ply_file() -> impl Strategy<Value = PlyFile> {
    let format = prop_oneof![
        20 => prop::sample::select(Format::ALL.to_vec()).prop_map(Some),
        1 => Just(None),
    ];
    let elements = prop_oneof![
        4 => (ply_vertex(), ply_face(), prop::collection::vec(ply_other(), 0..2))
            .prop_map(|(v, f, mut o)| { o.insert(0, f); o.insert(0, v); o }),
        1 => (ply_vertex(), ply_face()).prop_map(|(v, f)| vec![f, v]),
        1 => prop::collection::vec(prop_oneof![ply_vertex(), ply_face(), ply_other()], 0..4),
    ];
    let comment = prop_oneof![
        8 => Just(""),
        1 => prop::sample::select(vec![
            "comment made by fuzz\n",
            "comment \u{1b}[31mred\n",
            "obj_info \0\n",
            "comment é\r\n",
            "property float w\n",
            "element\n",
        ]),
    ];
    let end = prop_oneof![
        12 => Just("end_header\n"),
        1 => prop::sample::select(vec![
            "end_header \n",
            "end_header\r\n",
            "",
            "end_headerx\n",
            "end_header",
        ]),
    ];
    let damage = prop_oneof![
        12 => Just(Damage::None),
        1 => (0.0..1.0f64).prop_map(Damage::Truncate),
        1 => (0.0..1.0f64).prop_map(Damage::Nul),
        1 => (0.0..1.0f64).prop_map(Damage::Flip),
        1 => Just(Damage::Append),
    ];
    (format, elements, comment, end, any::<u64>(), damage).prop_map(
        |(format, elements, comment, end, seed, damage)| {
            let mut out = b"ply\n".to_vec();
            match format {
                Some(f) => out.extend(format!("format {} 1.0\n", f.name()).bytes()),
                None => out.extend(b"format binary 1.0\n"),
            }
            out.extend(comment.bytes());
            for e in &elements {
                out.extend(format!("element {} {}\n", e.name, e.count).bytes());
                for p in &e.props {
                    let line = match p {
                        Prop::Scalar(t, alias, n) => format!("property {} {n}\n", t.name(*alias)),
                        Prop::List(c, t, n) => {
                            format!("property list {} {} {n}\n", c.name(false), t.name(false))
                        }
                    };
                    out.extend(line.bytes());
                }
            }
            out.extend(end.bytes());
            payload(&elements, format.unwrap_or(Format::Little), seed, &mut out);
            let at = |f: f64, len: usize| ((f * len as f64) as usize).min(len.saturating_sub(1));
            match damage {
                Damage::None => {}
                Damage::Truncate(f) => out.truncate(at(f, out.len())),
                Damage::Nul(f) => {
                    let i = at(f, out.len());
                    out.insert(i, 0);
                }
                Damage::Flip(f) => {
                    let i = at(f, out.len());
                    if let Some(b) = out.get_mut(i) {
                        *b ^= 0x5a;
                    }
                }
                Damage::Append => out.extend(b"\n3 0 1 2\n\0\xff\xfe junk"),
            }
            PlyFile(out)
        },
    )
}

/// Appends the records `elements` declare (at most 6 each), values drawn from `seed`: mostly
/// what a mesh holds (small values, triangles, indices in range), sometimes not (NaN, 1e39,
/// counts up to the type's maximum, indices out of range or fractional).
fn payload(elements: &[Elem], format: Format, seed: u64, out: &mut Vec<u8>) {
    let mut rng = crate::common::Rng(seed);
    let records = |e: &Elem| e.count.parse::<u64>().map_or(0, |n| n.min(6));
    let vertices = elements
        .iter()
        .find(|e| e.name == "vertex")
        .map_or(3, records) as f64;
    // One of `usual` 49 times in 50, else one of `rare`.
    let mut pick = |usual: &[f64], rare: &[f64]| {
        let from = if rng.next_f64() < 0.98 { usual } else { rare };
        from[(rng.next_f64() * from.len() as f64) as usize]
    };
    for e in elements {
        for _ in 0..records(e) {
            let mut values = Vec::new();
            for p in &e.props {
                match p {
                    Prop::Scalar(t, ..) => {
                        let x = pick(
                            &[0.0, 1.0, -1.0, 0.5, 2.0],
                            &[1e39, f64::NAN, f64::INFINITY, 255.0],
                        );
                        values.push((*t, x));
                    }
                    Prop::List(c, t, _) => {
                        let n = pick(&[3.0, 3.0, 4.0], &[0.0, 2.0, 5.0, c.max(), -1.0]);
                        values.push((*c, n));
                        for _ in 0..c.stored(n).clamp(0.0, 7.0) as usize {
                            let k = pick(
                                &[0.0, 1.0, 2.0, vertices - 1.0],
                                &[vertices, -1.0, 1e10, 0.5],
                            );
                            values.push((*t, k));
                        }
                    }
                }
            }
            for (i, (t, x)) in values.into_iter().enumerate() {
                if format == Format::Ascii && i > 0 {
                    out.push(b' ');
                }
                t.put(x, format, out);
            }
            if format == Format::Ascii {
                out.push(b'\n');
            }
        }
    }
}

/// A valid PLY mesh and the buffers it must read as: `x y z` (and perhaps normals, a pair of
/// texture coordinates, a colour) of generated types in a shuffled order; faces of 3 to 5
/// corners (often all triangles) as a list of generated count and index types, under either
/// name, perhaps beside a scalar; an extra element; the face element first or last.
#[derive(Debug, Clone)]
struct ValidPly {
    elements: Vec<Elem>,
    /// Per element, its records: per property, the scalar or the list's values.
    records: Vec<Vec<Vec<Vec<f64>>>>,
    expected: MeshBuffers,
}

impl ValidPly {
    fn bytes(&self, format: Format) -> Vec<u8> {
        let mut out = format!("ply\nformat {} 1.0\n", format.name()).into_bytes();
        for e in &self.elements {
            out.extend(format!("element {} {}\n", e.name, e.count).bytes());
            for p in &e.props {
                out.extend(
                    match p {
                        Prop::Scalar(t, a, n) => format!("property {} {n}\n", t.name(*a)),
                        Prop::List(c, t, n) => {
                            format!("property list {} {} {n}\n", c.name(true), t.name(false))
                        }
                    }
                    .bytes(),
                );
            }
        }
        out.extend(b"end_header\n");
        for (e, records) in self.elements.iter().zip(&self.records) {
            for record in records {
                let mut values = Vec::new();
                for (p, v) in e.props.iter().zip(record) {
                    match p {
                        Prop::Scalar(t, ..) => values.push((*t, v[0])),
                        Prop::List(c, t, _) => {
                            values.push((*c, v.len() as f64));
                            values.extend(v.iter().map(|&x| (*t, x)));
                        }
                    }
                }
                for (i, (t, x)) in values.into_iter().enumerate() {
                    if format == Format::Ascii && i > 0 {
                        out.push(b' ');
                    }
                    t.put(x, format, &mut out);
                }
                if format == Format::Ascii {
                    out.push(b'\n');
                }
            }
        }
        out
    }
}

fn valid_ply() -> impl Strategy<Value = ValidPly> {
    let layout = (
        3usize..12,
        prop::collection::vec(ply_type(), 3),
        prop::option::weighted(0.3, ply_type()),
        prop::option::weighted(0.3, (0usize..3, ply_type())),
        prop::option::weighted(0.2, ply_type()),
        prop::bool::weighted(0.5),
    );
    layout
        .prop_flat_map(|(n, xyz, normals, uv, colour, triangles)| {
            let corners = if triangles { 3..4usize } else { 3..6 };
            let faces = prop::collection::vec(prop::collection::vec(0..n as u32, corners), 1..8);
            let count_ty = prop::sample::select(Ty::INTEGERS.to_vec());
            let index_ty = prop::sample::select(
                Ty::INTEGERS
                    .iter()
                    .copied()
                    .filter(|t| t.max() >= n as f64 - 1.0)
                    .collect::<Vec<_>>(),
            );
            let order = Just((0..9usize).collect::<Vec<_>>()).prop_shuffle();
            (
                Just((xyz, normals, uv, colour)),
                prop::collection::vec(prop::collection::vec(-300.0..300.0f64, 9), n),
                faces,
                (
                    count_ty,
                    index_ty,
                    prop::sample::select(vec!["vertex_indices", "vertex_index"]),
                ),
                prop::option::weighted(0.3, (ply_type(), prop::bool::ANY)),
                order,
                (0usize..3, 0usize..3, prop::bool::ANY),
            )
        })
        .prop_map(
            |(
                (xyz, normals, uv, colour),
                values,
                faces,
                (count_ty, index_ty, list_name),
                face_scalar,
                order,
                (extra_at, extra_n, face_first),
            )| {
                let uv_names = [["u", "v"], ["s", "t"], ["texture_u", "texture_v"]];
                // Vertex properties, with the slot of `values` each reads.
                let mut props: Vec<(Prop, usize)> = ["x", "y", "z"]
                    .iter()
                    .zip(&xyz)
                    .enumerate()
                    .map(|(k, (n, t))| (Prop::Scalar(*t, k == 1, n), k))
                    .collect();
                if let Some(t) = normals {
                    props.extend(
                        ["nx", "ny", "nz"]
                            .iter()
                            .enumerate()
                            .map(|(k, n)| (Prop::Scalar(t, false, n), 3 + k)),
                    );
                }
                if let Some((which, t)) = uv {
                    props.extend(
                        uv_names[which]
                            .iter()
                            .enumerate()
                            .map(|(k, n)| (Prop::Scalar(t, true, n), 6 + k)),
                    );
                }
                if let Some(t) = colour {
                    props.push((Prop::Scalar(t, false, "red"), 8));
                }
                props.sort_by_key(|(_, slot)| order[*slot]);
                let ty = |p: &Prop| match p {
                    Prop::Scalar(t, ..) => *t,
                    Prop::List(..) => Ty::F32,
                };
                let vertex_records: Vec<Vec<Vec<f64>>> = values
                    .iter()
                    .map(|v| {
                        props
                            .iter()
                            .map(|(p, slot)| {
                                // Integers get integer values in their range; floats any.
                                let x = v[*slot];
                                vec![if ty(p) == Ty::F32 || ty(p) == Ty::F64 {
                                    x
                                } else {
                                    ty(p).stored(x.round().clamp(0.0, ty(p).max().min(300.0)))
                                }]
                            })
                            .collect()
                    })
                    .collect();
                // What the reader must give: each value as its type holds it, as f32.
                let read = |slot: usize| -> Vec<f32> {
                    let k = props.iter().position(|(_, s)| *s == slot).unwrap();
                    vertex_records
                        .iter()
                        .map(|r| ty(&props[k].0).stored(r[k][0]) as f32)
                        .collect()
                };
                let (px, py, pz) = (read(0), read(1), read(2));
                let points: Vec<[f32; 3]> =
                    (0..values.len()).map(|i| [px[i], py[i], pz[i]]).collect();
                let indices: Vec<[u32; 3]> = faces
                    .iter()
                    .flat_map(|f| (1..f.len() - 1).map(move |i| [f[0], f[i], f[i + 1]]))
                    .collect();
                let mut expected = MeshBuffers::new(Positions::from_points(&points), indices);
                if normals.is_some() {
                    let (a, b, c) = (read(3), read(4), read(5));
                    expected.normals =
                        Some((0..values.len()).map(|i| [a[i], b[i], c[i]]).collect());
                }
                if uv.is_some() {
                    let (a, b) = (read(6), read(7));
                    expected.uvs = Some((0..values.len()).map(|i| [a[i], b[i]]).collect());
                }
                let vertex = Elem {
                    name: "vertex",
                    count: values.len().to_string(),
                    props: props.into_iter().map(|(p, _)| p).collect(),
                };
                let mut face_props = vec![Prop::List(count_ty, index_ty, list_name)];
                let mut face_records: Vec<Vec<Vec<f64>>> = faces
                    .iter()
                    .map(|f| vec![f.iter().map(|&i| f64::from(i)).collect()])
                    .collect();
                if let Some((t, alias)) = face_scalar {
                    face_props.insert(0, Prop::Scalar(t, alias, "flags"));
                    for r in &mut face_records {
                        r.insert(0, vec![1.0]);
                    }
                }
                let face = Elem {
                    name: "face",
                    count: faces.len().to_string(),
                    props: face_props,
                };
                let extra = Elem {
                    name: "extra",
                    count: extra_n.to_string(),
                    props: vec![Prop::Scalar(Ty::I32, false, "junk")],
                };
                let mut elements = vec![(vertex, vertex_records), (face, face_records)];
                if face_first {
                    elements.swap(0, 1);
                }
                elements.insert(extra_at, (extra, vec![vec![vec![7.0]]; extra_n]));
                let (elements, records) = elements.into_iter().unzip();
                ValidPly {
                    elements,
                    records,
                    expected,
                }
            },
        )
}

// ---- the harness --------------------------------------------------------------------------------

/// Aborts the process when a case runs longer than [`CASE_BOUND`], printing its input.
pub(super) struct Watchdog {
    current: Arc<Mutex<Option<(Instant, String)>>>,
}

impl Watchdog {
    pub(super) fn new(target: &'static str) -> Watchdog {
        let current: Arc<Mutex<Option<(Instant, String)>>> = Arc::default();
        let watched = Arc::downgrade(&current);
        std::thread::spawn(move || {
            while let Some(current) = watched.upgrade() {
                if let Some((start, input)) = &*current.lock().unwrap() {
                    if start.elapsed() > CASE_BOUND {
                        eprintln!("fuzz {target}: a case ran longer than {CASE_BOUND:?}:\n{input}");
                        std::process::abort();
                    }
                }
                drop(current);
                std::thread::sleep(Duration::from_millis(100));
            }
        });
        Watchdog { current }
    }

    /// Runs `case` on `input` under the watchdog, turning a panic into a failed case.
    pub(super) fn run<T>(&self, input: &str, case: impl FnOnce() -> T) -> Result<T, TestCaseError> {
        *self.current.lock().unwrap() = Some((Instant::now(), input.to_string()));
        let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(case));
        *self.current.lock().unwrap() = None;
        r.map_err(|_| TestCaseError::fail(format!("panicked on:\n{input}")))
    }
}

/// Runs `property` on inputs from `strategy`: [`CASES`] from a fixed seed, or for
/// `METARENDER_FUZZ_SECS` seconds from random seeds.
pub(super) fn fuzz<S: Strategy>(
    target: &'static str,
    cases: u32,
    strategy: S,
    property: impl Fn(S::Value) -> Result<(), TestCaseError>,
) where
    S::Value: std::fmt::Debug,
{
    let secs: Option<u64> = std::env::var("METARENDER_FUZZ_SECS")
        .ok()
        .and_then(|s| s.parse().ok());
    let deadline = secs.map(|s| Instant::now() + Duration::from_secs(s));
    let mut seed = 0u64;
    let mut total = 0;
    loop {
        let config = Config {
            cases,
            failure_persistence: None,
            ..Config::default()
        };
        let rng = if deadline.is_some() {
            TestRng::from_seed(RngAlgorithm::ChaCha, &rand_seed())
        } else {
            let mut s = [0u8; 32];
            s[..8].copy_from_slice(&seed.to_le_bytes());
            TestRng::from_seed(RngAlgorithm::ChaCha, &s)
        };
        let mut runner = TestRunner::new_with_rng(config, rng);
        if let Err(e) = runner.run(&strategy, &property) {
            panic!("fuzz {target}: {e}");
        }
        total += cases;
        seed += 1;
        match deadline {
            Some(d) if Instant::now() < d => continue,
            _ => break,
        }
    }
    eprintln!("fuzz {target}: {total} cases");
}

/// 32 bytes of seed from the clock and the process.
fn rand_seed() -> [u8; 32] {
    let t = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap_or_default()
        .as_nanos();
    let mut s = [0u8; 32];
    s[..16].copy_from_slice(&t.to_le_bytes());
    s[16..20].copy_from_slice(&std::process::id().to_le_bytes());
    s
}

/// Checks that `message` is one line naming a file in `dir` first.
pub(super) fn located(message: &str, dir: &Dir) -> Result<(), TestCaseError> {
    prop_assert!(!message.contains('\n'), "more than one line: {message}");
    let prefix = dir.path("").display().to_string();
    prop_assert!(
        message.starts_with(&prefix) || message.starts_with("/dev/"),
        "not located: {message}"
    );
    let rest = message.split_once(": ").map(|(loc, _)| loc);
    prop_assert!(rest.is_some(), "no `FILE: cause`: {message}");
    Ok(())
}

/// Runs the binary in `cwd` with `args`, under `ulimit -v` of `memory` bytes when given (an
/// allocation beyond it fails and aborts, instead of filling the machine), killing it past
/// 3 × [`CASE_BOUND`]. stdout and stderr are read as they come, so a long listing cannot block
/// it.
fn run_binary(
    cwd: &Path,
    args: &[&str],
    memory: Option<u64>,
    input: &str,
) -> Result<Output, TestCaseError> {
    let bin = env!("CARGO_BIN_EXE_metarender");
    let mut command = match memory {
        Some(bytes) => {
            let mut c = Command::new("sh");
            c.args([
                "-c",
                "ulimit -v \"$0\" && exec \"$@\"",
                &(bytes >> 10).to_string(),
                bin,
            ]);
            c
        }
        None => Command::new(bin),
    };
    let mut child = command
        .current_dir(cwd)
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let drain = |mut r: Box<dyn Read + Send>| {
        std::thread::spawn(move || {
            let mut v = Vec::new();
            let _ = r.read_to_end(&mut v);
            v
        })
    };
    let stdout = drain(Box::new(child.stdout.take().unwrap()));
    let stderr = drain(Box::new(child.stderr.take().unwrap()));
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > CASE_BOUND * 3 {
            let _ = child.kill();
            let _ = child.wait();
            return Err(TestCaseError::fail(format!("hung on {args:?}:\n{input}")));
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    Ok(Output {
        status: child.wait().unwrap(),
        stdout: stdout.join().unwrap(),
        stderr: stderr.join().unwrap(),
    })
}

/// Checks a run's exit and stderr: status 0, 1 or 2 (not a signal: no abort, no crash); no raw
/// control character (every byte below 0x20 is a line break); and after a failure exactly one
/// line, `error: ` followed by `file` when given.
fn check_run(out: &Output, file: Option<&str>, input: &str) -> Result<(), TestCaseError> {
    let err = String::from_utf8_lossy(&out.stderr);
    let code = out.status.code();
    prop_assert!(
        matches!(code, Some(0..=2)),
        "{:?}: {err}\n{input}",
        out.status
    );
    prop_assert!(
        out.stderr.iter().all(|&b| b >= 0x20 || b == b'\n'),
        "a raw control character in stderr: {err:?}\n{input}"
    );
    if code != Some(0) {
        prop_assert!(
            err.ends_with('\n') && err.lines().count() == 1,
            "want one line:\n{err}\n{input}"
        );
        let want = format!("error: {}", file.unwrap_or(""));
        prop_assert!(err.starts_with(&want), "want {want:?}…: {err}\n{input}");
    }
    Ok(())
}

/// Checks that a run left nothing in its fresh directory but its `inputs` and, after a
/// successful `render -o out.exr`, the pair `out.exr`, `out.png`: a failed run leaves no
/// output and no temporary file.
fn leaves_only(dir: &Dir, inputs: &[&str], rendered: bool) -> Result<(), TestCaseError> {
    let mut want: Vec<String> = inputs.iter().map(|s| s.to_string()).collect();
    if rendered {
        want.extend(["out.exr".to_string(), "out.png".to_string()]);
    }
    want.sort();
    let files = dir.files();
    prop_assert_eq!(&files, &want, "left behind");
    Ok(())
}

/// Every path under `root`, relative to it, sorted.
fn tree(root: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![root.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).into_iter().flatten().flatten() {
            let p = e.path();
            if e.file_type().is_ok_and(|t| t.is_dir()) {
                stack.push(p.clone());
            }
            out.push(p.strip_prefix(root).unwrap().to_path_buf());
        }
    }
    out.sort();
    out
}

/// The file of `path` as the file system resolves it, found independently of the batch code:
/// each existing prefix through its links (`canonicalize`), then the rest with `.` and `..`
/// applied.
fn on_disk(path: &Path) -> PathBuf {
    let mut p = PathBuf::new();
    for c in path.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                p.pop();
            }
            other => p.push(other),
        }
        if let Ok(real) = p.canonicalize() {
            p = real;
        }
    }
    p
}

/// Checks that the `.exr` outputs (the others fail at their job) and the PNGs beside them are
/// all different files (each directory resolved once: a million outputs share a few).
fn distinct_pairs<'a>(
    outputs: impl Iterator<Item = &'a Path>,
    input: &str,
) -> Result<(), TestCaseError> {
    let mut dirs: std::collections::HashMap<PathBuf, PathBuf> = std::collections::HashMap::new();
    let mut seen = std::collections::HashMap::new();
    for exr in outputs {
        if !exr
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("exr"))
        {
            continue;
        }
        for file in [exr.to_path_buf(), exr.with_extension("png")] {
            let real = match (file.parent(), file.file_name()) {
                (Some(dir), Some(name)) => dirs
                    .entry(dir.to_path_buf())
                    .or_insert_with(|| on_disk(dir))
                    .join(name),
                _ => on_disk(&file),
            };
            if let Some(other) = seen.insert(real, exr.to_path_buf()) {
                return Err(TestCaseError::fail(format!(
                    "{} and {} both write {}\n{input}",
                    other.display(),
                    exr.display(),
                    file.display()
                )));
            }
        }
    }
    Ok(())
}

// ---- the targets ------------------------------------------------------------------------------

#[test]
fn fuzz_scene_files_in_process() {
    let dir = Dir::new();
    dir.write(
        "m.obj",
        "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl a\nf 1 2 3\n",
    );
    dir.write("m.mtl", "newmtl a\nKd 0.5 0.5 0.5\n");
    let path = dir.path("s.toml");
    let watchdog = Watchdog::new("scene");
    fuzz("scene", CASES, scene_toml(false), |text| {
        std::fs::write(&path, &text).unwrap();
        let result = watchdog.run(&text, || {
            metarender::scene::load(&path, Purpose::Render)
                .and_then(|s| metarender::budget::check_memory(&s, &path, 1).map(|_| s))
                .map_err(|e| e.to_string())
                .and_then(|s| metarender::world::World::build(s).map_err(|e| e.to_string()))
                .map(drop)
        })?;
        if let Err(e) = result {
            located(&e.to_string(), &dir)?;
        }
        Ok(())
    });
}

#[test]
fn fuzz_obj_and_mtl_in_process() {
    let dir = Dir::new();
    let (obj, mtl) = (dir.path("m.obj"), dir.path("m.mtl"));
    let watchdog = Watchdog::new("obj");
    fuzz("obj", CASES, (obj_text(), mtl_text()), |(o, m)| {
        std::fs::write(&obj, &o).unwrap();
        std::fs::write(&mtl, &m).unwrap();
        let input = format!("{o}\n---- m.mtl ----\n{m}");
        if let Err(e) = watchdog.run(&input, || metarender::scene::mesh_file::load(&obj))? {
            located(&e.to_string(), &dir)?;
        }
        Ok(())
    });
}

#[test]
fn fuzz_expressions_in_process() {
    let watchdog = Watchdog::new("expr");
    let points = [[0.0, 0.0, 0.0], [1.0, 2.0, 3.0], [-0.5, 1e-9, 1e3]].map(glam::DVec3::from);
    fuzz("expr", CASES, expression(), |src| {
        let r = watchdog.run(&src, || {
            let e = metarender_expr::Expr::parse(&src)?;
            for p in points {
                let _ = (e.eval(p), e.eval_grad(p), e.eval_hessian(p));
            }
            Ok::<_, metarender_expr::ExprError>(())
        })?;
        if let Err(e) = r {
            let m = e.to_string();
            prop_assert!(!m.contains('\n') && !m.is_empty(), "{m}");
        }
        Ok(())
    });
}

#[test]
fn fuzz_the_binary() {
    fuzz(
        "binary",
        BINARY_CASES,
        (scene_toml(true), prop::bool::ANY),
        |(text, validate)| {
            // A fresh directory per case: what is there after the run is what this run left.
            let dir = Dir::new();
            dir.write("m.obj", TRIANGLE_OBJ);
            dir.write("s.toml", &text);
            let args: &[&str] = if validate {
                &["validate", "s.toml"]
            } else {
                &["render", "s.toml", "-o", "out.exr"]
            };
            let out = run_binary(&dir.path(""), args, None, &text)?;
            let code = out.status.code();
            if code != Some(0) {
                let err = String::from_utf8_lossy(&out.stderr);
                let file = if err.starts_with("error: /dev/") {
                    "/dev/"
                } else {
                    "s.toml"
                };
                check_run(&out, Some(file), &text)?;
            } else {
                check_run(&out, None, &text)?;
            }
            leaves_only(&dir, &["m.obj", "s.toml"], code == Some(0) && !validate)
        },
    );
}

#[test]
fn a_leftover_pair_or_temporary_file_is_caught() {
    // A failed render, then the pair and a temporary file planted as if it had left them.
    let dir = Dir::new();
    dir.write("s.toml", "[render]\nspp = 0\n");
    let out = run_binary(
        &dir.path(""),
        &["render", "s.toml", "-o", "out.exr"],
        None,
        "",
    )
    .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(leaves_only(&dir, &["s.toml"], false).is_ok());
    dir.write("out.exr", "old");
    dir.write("out.png", "old");
    assert!(
        leaves_only(&dir, &["s.toml"], false).is_err(),
        "a pair after a failure"
    );
    assert!(leaves_only(&dir, &["s.toml"], true).is_ok());
    dir.write(".out.exr.1234.tmp", "");
    assert!(
        leaves_only(&dir, &["s.toml"], true).is_err(),
        "a temporary file"
    );
}

/// A directory for manifests: the scene `s.toml`, `out/`, and `l`, a link to `out`.
fn manifest_dir() -> Dir {
    let dir = Dir::new();
    dir.write("s.toml", "[render]\nwidth = 8\nheight = 6\nspp = 1\n[camera]\neye = [0, 0, 3]\nlook_at = [0, 0, 0]\n[[objects]]\ntype = \"sphere\"\nname = \"ball\"\ncenter = [0, 0, 0]\nradius = 0.5\n");
    std::fs::create_dir(dir.path("out")).unwrap();
    std::os::unix::fs::symlink("out", dir.path("l")).unwrap();
    dir
}

#[test]
fn fuzz_manifests_in_process() {
    let dir = manifest_dir();
    let path = dir.path("m.toml");
    let watchdog = Watchdog::new("manifest");
    fuzz("manifest", NEW_CASES, manifest_toml(), |text| {
        std::fs::write(&path, &text).unwrap();
        let result = watchdog.run(&text, || {
            let (manifest, read) = metarender::batch::manifest::Manifest::read(&path)?;
            metarender::batch::expand::expand(&path, &read, &manifest, &[])
        })?;
        match result {
            // As the binary prints it (a placeholder's name is echoed raw: see
            // `manifest_messages_escape_what_they_echo`).
            Err(e) => located(&metarender::util::msg::one_line(&e.to_string()), &dir),
            Ok(jobs) => {
                prop_assert!(jobs.count() as u64 <= MAX_JOBS);
                let outputs: Vec<PathBuf> = jobs.outputs().collect();
                distinct_pairs(outputs.iter().map(PathBuf::as_path), &text)
            }
        }
    });
}

#[test]
fn fuzz_batch_dry_run() {
    fuzz("batch", BINARY_CASES, manifest_toml(), |text| {
        let dir = manifest_dir();
        dir.write("m.toml", &text);
        let before = tree(&dir.path(""));
        let out = run_binary(
            &dir.path(""),
            &["batch", "m.toml", "--dry-run"],
            Some(MEMORY_LIMIT),
            &text,
        )?;
        check_run(&out, Some("m.toml"), &text)?;
        prop_assert!(
            matches!(out.status.code(), Some(0 | 2)),
            "{:?}\n{text}",
            out.status
        );
        prop_assert_eq!(
            tree(&dir.path("")),
            before,
            "--dry-run changed the tree\n{}",
            text
        );
        if out.status.code() == Some(0) {
            let listing = String::from_utf8_lossy(&out.stdout);
            let outputs: Vec<PathBuf> = listing
                .lines()
                .map(|l| dir.path(l.split('\t').nth(3).unwrap_or("")))
                .collect();
            prop_assert!(outputs.len() as u64 <= MAX_JOBS);
            distinct_pairs(outputs.iter().map(PathBuf::as_path), &text)?;
        }
        Ok(())
    });
}

#[test]
fn fuzz_set_values_in_process() {
    let dir = Dir::new();
    dir.write("m.obj", TRIANGLE_OBJ);
    let path = dir.write("s.toml", SET_SCENE);
    let cache = std::cell::RefCell::new(metarender::scene::cache::MeshCache::default());
    let watchdog = Watchdog::new("set");
    fuzz(
        "set",
        NEW_CASES,
        prop::collection::vec(set_arg(), 1..3),
        |args| {
            let input = format!("{args:?}");
            let parsed: Result<Vec<_>, _> = watchdog.run(&input, || {
                args.iter()
                    .map(|a| metarender::scene::overrides::Override::parse(a))
                    .collect()
            })?;
            let overrides = match parsed {
                Ok(o) => o,
                Err(e) => {
                    // A command-line error names the argument.
                    let m = metarender::util::msg::one_line(&e.to_string());
                    prop_assert!(m.starts_with("--set "), "{m}\n{input}");
                    return Ok(());
                }
            };
            let loaded = watchdog.run(&input, || {
                metarender::scene::load_with(
                    &path,
                    Purpose::Render,
                    &overrides,
                    &mut cache.borrow_mut(),
                )
                .map(drop)
            })?;
            if let Err(e) = loaded {
                located(&metarender::util::msg::one_line(&e.to_string()), &dir)?;
            }
            Ok(())
        },
    );
}

#[test]
fn fuzz_set_values_through_the_binary() {
    let args = (prop::collection::vec(set_arg(), 1..3), prop::bool::ANY);
    fuzz("set-binary", BINARY_CASES, args, |(sets, validate)| {
        let input = format!("{sets:?} validate={validate}");
        let dir = Dir::new();
        dir.write("m.obj", TRIANGLE_OBJ);
        dir.write("s.toml", SET_SCENE);
        let mut args: Vec<&str> = vec![if validate { "validate" } else { "render" }, "s.toml"];
        // An argument cannot hold a NUL (the in-process target has them).
        let sets: Vec<String> = sets.iter().map(|s| s.replace('\0', "\u{1}")).collect();
        for s in &sets {
            args.extend(["--set", s]);
        }
        if !validate {
            // Later overrides win: the image stays tiny whatever the fuzzed ones ask.
            args.extend([
                "--set",
                "render.width=8",
                "--set",
                "render.height=6",
                "--spp",
                "1",
                "-o",
                "out.exr",
            ]);
        }
        let out = run_binary(&dir.path(""), &args, None, &input)?;
        check_run(&out, None, &input)?;
        leaves_only(
            &dir,
            &["m.obj", "s.toml"],
            out.status.code() == Some(0) && !validate,
        )
    });
}

#[test]
fn fuzz_ply_in_process() {
    let path = Path::new("f.ply");
    let watchdog = Watchdog::new("ply");
    fuzz("ply", NEW_CASES, ply_file(), |ply| {
        let input = format!("{ply:?}");
        match watchdog.run(&input, || metarender_meshio::parse_ply(path, &ply.0))? {
            Err(e) => {
                let m = e.to_string();
                eprintln!(
                    "STAT err {}",
                    m.split(": ")
                        .skip(1)
                        .collect::<Vec<_>>()
                        .join(": ")
                        .chars()
                        .take(50)
                        .collect::<String>()
                );
                prop_assert!(!m.contains('\n') && m.starts_with("f.ply:"), "{m}\n{input}");
            }
            // What was read fits in the file: a vertex takes at least 3 bytes, a triangle 1.
            Ok(mesh) => {
                eprintln!("STAT ok");
                prop_assert!(
                    mesh.positions.len() * 3 <= ply.0.len() && mesh.indices.len() <= ply.0.len(),
                    "{} vertices and {} triangles from {input}",
                    mesh.positions.len(),
                    mesh.indices.len()
                )
            }
        }
        Ok(())
    });
}

#[test]
fn fuzz_valid_ply_reads_its_triangles_in_every_format() {
    let path = Path::new("f.ply");
    fuzz("ply-twins", NEW_CASES, valid_ply(), |ply| {
        for format in Format::ALL {
            let bytes = ply.bytes(format);
            let read = metarender_meshio::parse_ply(path, &bytes).map_err(|e| {
                TestCaseError::fail(format!("{format:?}: {e}\n{:?}", PlyFile(bytes.clone())))
            })?;
            prop_assert_eq!(&read, &ply.expected, "{:?}: {:?}", format, PlyFile(bytes));
        }
        Ok(())
    });
}

#[test]
fn fuzz_ply_through_the_binary() {
    let dir = Dir::new();
    dir.write(
        "s.toml",
        "[render]\nwidth = 8\nheight = 6\nspp = 1\n[camera]\neye = [0, 0, 3]\nlook_at = [0, 0, 0]\n[[objects]]\ntype = \"mesh\"\nfile = \"m.ply\"\n",
    );
    fuzz("ply-binary", BINARY_CASES, ply_file(), |ply| {
        std::fs::write(dir.path("m.ply"), &ply.0).unwrap();
        let input = format!("{ply:?}");
        let out = run_binary(
            &dir.path(""),
            &["validate", "s.toml"],
            Some(MEMORY_LIMIT),
            &input,
        )?;
        check_run(&out, None, &input)?;
        if out.status.code() != Some(0) {
            let err = String::from_utf8_lossy(&out.stderr);
            prop_assert!(err.contains("m.ply"), "not about m.ply: {err}\n{input}");
        }
        leaves_only(&dir, &["m.ply", "s.toml"], false)
    });
}
