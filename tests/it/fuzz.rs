//! Grammar-aware fuzzing on stable Rust (proptest): scene TOML, OBJ/MTL text, expressions.
//!
//! Properties, for every generated input: no panic; no case runs longer than [`CASE_BOUND`]
//! (a watchdog aborts the test binary, printing the input); every error is one line that names
//! its file first (`FILE:` or `FILE:LINE[:COL]:`); and, through the real binary, a non-zero
//! exit prints exactly one `error: ` line and leaves no file behind.
//!
//! Short mode (CI): [`CASES`] in-process cases per target, from a fixed seed, and
//! [`BINARY_CASES`] runs of the binary. Long mode: `METARENDER_FUZZ_SECS=600` runs each target
//! for that many seconds from random seeds (`cargo test --test it fuzz -- --test-threads 1`).

use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use metarender::scene::Purpose;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestCaseError, TestRng, TestRunner};

use crate::common::Dir;

/// In-process cases per target in short mode.
const CASES: u32 = 10_000;
/// Runs of the real binary in short mode.
const BINARY_CASES: u32 = 40;
/// Longest time one case may take.
const CASE_BOUND: Duration = Duration::from_secs(10);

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
    let dir = Dir::new();
    dir.write("m.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    let before = dir.files();
    let cases = if std::env::var_os("METARENDER_FUZZ_SECS").is_some() {
        400
    } else {
        BINARY_CASES
    };
    let mut runner = TestRunner::new_with_rng(
        Config {
            cases,
            failure_persistence: None,
            ..Config::default()
        },
        TestRng::deterministic_rng(RngAlgorithm::ChaCha),
    );
    let result = runner.run(&(scene_toml(true), prop::bool::ANY), |(text, validate)| {
        std::fs::write(dir.path("s.toml"), &text).unwrap();
        let args: &[&str] = if validate {
            &["validate", "s.toml"]
        } else {
            &["render", "s.toml", "-o", "out.exr"]
        };
        let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_metarender"))
            .current_dir(dir.path(""))
            .args(args)
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        let start = Instant::now();
        while child.try_wait().unwrap().is_none() {
            if start.elapsed() > CASE_BOUND * 3 {
                let _ = child.kill();
                return Err(TestCaseError::fail(format!("hung on:\n{text}")));
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        let code = out.status.code();
        prop_assert!(
            matches!(code, Some(0..=2)),
            "{:?}: {err}\n{text}",
            out.status
        );
        let mut files = dir.files();
        files.retain(|f| !before.contains(f) && f != "s.toml");
        if code == Some(0) {
            prop_assert!(
                files.is_empty() || files == ["out.exr", "out.png"],
                "{files:?}"
            );
        } else {
            let lines: Vec<&str> = err.lines().collect();
            prop_assert_eq!(lines.len(), 1, "{}\n{}", err, text);
            prop_assert!(
                lines[0].starts_with("error: s.toml") || lines[0].starts_with("error: /dev/"),
                "{err}\n{text}"
            );
            prop_assert!(
                files.is_empty() || files == ["out.exr", "out.png"],
                "{files:?}"
            );
        }
        for f in files {
            std::fs::remove_file(dir.path(&f)).unwrap();
        }
        Ok(())
    });
    if let Err(e) = result {
        panic!("fuzz binary: {e}");
    }
}
