//! Huge and tiny finite numbers in every position of a scene (issue 21, class 2 and "Done
//! when"): the image of a scene whose numbers are finite is either right or refused.
//!
//! Two targets, driven by [`super::fuzz::fuzz`] (short mode: a fixed seed and few cases, since
//! each case renders; long mode under `METARENDER_FUZZ_SECS`):
//! - **every position**: one scene with each number (positions, radii, sizes, radiance,
//!   exposure, the camera, transforms, media parameters) either ordinary or drawn from values
//!   like ±10²⁰, ±3.4·10³⁸, 10⁻³⁸ and subnormals. It loads, builds and renders to an image of
//!   finite pixels, or is refused by one located `FILE:LINE:COL: cause` line; never a panic.
//! - **scale invariance**: a random scene of area, distant and environment lights (whose
//!   images do not depend on the scene's size) scaled as a whole, camera included, by s. Its
//!   image equals the unscaled twin's within [`TWIN_TOLERANCE`] or it is refused, located;
//!   and it is refused only past the largest coordinate (2⁴⁰), never below it.
//!
//! A few cases of each also run through the binary, which must exit 0 with an EXR of finite
//! pixels, or 1 or 2 with one located `error:` line and no output.

use proptest::prelude::*;
use proptest::test_runner::TestCaseError;

use super::fuzz::{Watchdog, fuzz, located};
use crate::common::Dir;

/// In-process cases per target in short mode (each renders a tiny image).
const CASES: u32 = 48;
/// Through the binary, per target, in short mode.
const BINARY_CASES: u32 = 6;
/// Mean |a − b| of a scaled scene's image and its twin's, relative to the twin's mean: the
/// same seed draws the same paths, so they differ only where rounding moves a hit across an
/// edge.
const TWIN_TOLERANCE: f64 = 0.02;
/// The largest coordinate a scene may have (`scene::check::MAX_COORDINATE`).
const MAX_COORDINATE: f64 = (1u64 << 40) as f64;

// ---- generators -------------------------------------------------------------------------------

/// A number far from 1, or a boundary of f32, as TOML text.
fn extreme() -> impl Strategy<Value = String> {
    prop::sample::select(vec![
        "1e20",
        "-1e20",
        "3.4e38",
        "-3.4e38",
        "3.4028235e38",
        "1e-38",
        "-1e-38",
        "1e-45",
        "1.4e-45",
        "1e-40",
        "1.0995116e12",
        "1.2e12",
        "-1e19",
        "1e30",
        "1e-30",
        "0.0",
    ])
    .prop_map(str::to_string)
}

/// An ordinary number `x`, or (one time in twenty) an extreme one: a scene has about two,
/// so that some scenes have none or one that renders, and not only refusals.
fn number(x: f64) -> impl Strategy<Value = String> {
    prop_oneof![19 => Just(format!("{x:?}")), 1 => extreme()]
}

/// Three numbers about `v`, each maybe extreme.
fn vec3(v: [f64; 3]) -> impl Strategy<Value = String> {
    (number(v[0]), number(v[1]), number(v[2])).prop_map(|(a, b, c)| format!("[{a}, {b}, {c}]"))
}

/// A scene with every number of it possibly extreme.
fn extreme_scene() -> impl Strategy<Value = String> {
    let camera = (
        vec3([0.0, 1.0, 4.0]),
        vec3([0.0, 0.0, 0.0]),
        vec3([0.0, 1.0, 0.0]),
        number(40.0),
    )
        .prop_map(|(eye, at, up, fov)| {
            format!("[camera]\neye = {eye}\nlook_at = {at}\nup = {up}\nfov = {fov}\n")
        });
    let render = number(1.0).prop_map(|e| {
        format!("[render]\nwidth = 8\nheight = 6\nspp = 2\nmax_depth = 3\nexposure = {e}\n")
    });
    let floor = (vec3([-2.0, 0.0, -2.0]), vec3([0.0, 0.0, 4.0]), vec3([4.0, 0.0, 0.0]))
        .prop_map(|(c, a, b)| {
            format!("[[objects]]\ntype = \"quad\"\nmaterial = \"white\"\ncorner = {c}\nedge1 = {a}\nedge2 = {b}\n")
        });
    let ball = (vec3([0.5, 0.5, 0.0]), number(0.5)).prop_map(|(c, r)| {
        format!(
            "[[objects]]\ntype = \"sphere\"\nmaterial = \"white\"\ncenter = {c}\nradius = {r}\n"
        )
    });
    let mesh = (number(0.3), vec3([-0.5, 0.2, 0.0]), number(20.0)).prop_map(|(s, t, angle)| {
        format!(
            "[[objects]]\ntype = \"mesh\"\nfile = \"m.obj\"\nmaterial = \"white\"\n\
             transform = [{{ scale = {s} }}, {{ rotate = [0.0, 1.0, 0.0, {angle}] }}, {{ translate = {t} }}]\n"
        )
    });
    let lights = (
        (vec3([0.0, 2.0, 0.0]), number(0.3), number(4.0)),
        (vec3([-0.5, 2.5, -0.5]), vec3([1.0, 0.0, 0.0]), vec3([0.0, 0.0, 1.0]), number(3.0)),
        (vec3([1.0, 3.0, 1.0]), number(10.0)),
        (vec3([0.0, -1.0, -0.3]), number(1.0)),
        (vec3([0.0, 3.0, 0.0]), number(0.5), number(2.0)),
        number(0.1),
    )
        .prop_map(|((c, r, l), (qc, e1, e2, ql), (pp, pi), (dd, de), (bp, br, bf), env)| {
            format!(
                "[[lights]]\ntype = \"sphere\"\ncenter = {c}\nradius = {r}\nradiance = {l}\n\n\
                 [[lights]]\ntype = \"quad\"\ncorner = {qc}\nedge1 = {e1}\nedge2 = {e2}\nradiance = {ql}\n\n\
                 [[lights]]\ntype = \"point\"\nposition = {pp}\nintensity = {pi}\n\n\
                 [[lights]]\ntype = \"distant\"\ndirection = {dd}\nirradiance = {de}\n\n\
                 [[lights]]\ntype = \"beam\"\nposition = {bp}\ndirection = [0.0, -1.0, 0.0]\nradius = {br}\nflux = {bf}\n\n\
                 [[lights]]\ntype = \"environment\"\nradiance = {env}\n"
            )
        });
    let medium = (vec3([-1.0, 1.0, 0.0]), number(0.4)).prop_map(|(c, r)| {
        format!(
            "[[objects]]\ntype = \"medium\"\nmedium = \"luneburg\"\ncenter = {c}\nradius = {r}\n"
        )
    });
    (
        render,
        camera,
        floor,
        ball,
        mesh,
        lights,
        medium,
        prop::bool::ANY,
    )
        .prop_map(
            |(render, camera, floor, ball, mesh, lights, medium, with_medium)| {
                let medium = if with_medium { medium } else { String::new() };
                format!(
                    "{render}\n{camera}\n[[materials]]\nname = \"white\"\ntype = \"diffuse\"\n\
                 reflectance = 0.5\n\n{floor}\n{ball}\n{mesh}\n{lights}\n{medium}"
                )
            },
        )
}

/// An ordinary scene of lights whose image does not depend on its size, and a scale.
#[derive(Debug, Clone)]
struct Twin {
    /// Floor corner and the camera's eye; the ball's centre and radius; the quad light's
    /// height and width; the sphere light's centre and radius.
    eye: [f64; 3],
    ball: ([f64; 3], f64),
    quad_light: (f64, f64),
    sphere_light: ([f64; 3], f64),
    /// The scale: 2^k, or a number that is not a power of two.
    scale: f64,
}

fn twin() -> impl Strategy<Value = Twin> {
    let coord = || -1.0f64..1.0;
    let scale = prop_oneof![
        (0i32..60).prop_map(|k| 2f64.powi(k)),
        prop::sample::select(vec![1e3, 7.5e9, 1e11, 1.8e11, 2e11, 1e17, 1e20, 3.4e38]),
    ];
    (
        (coord(), 0.5f64..2.0, 2.5f64..5.0),
        ((coord(), 0.1f64..0.6, coord()), 0.1f64..0.5),
        (2.0f64..4.0, 0.3f64..1.5),
        ((coord(), 2.0f64..4.0, coord()), 0.1f64..0.8),
        scale,
    )
        .prop_map(
            |((ex, ey, ez), ((bx, by, bz), br), quad_light, ((sx, sy, sz), sr), scale)| Twin {
                eye: [ex, ey, ez],
                ball: ([bx, by, bz], br),
                quad_light,
                sphere_light: ([sx, sy, sz], sr),
                scale,
            },
        )
}

impl Twin {
    /// The scene scaled by `s`.
    fn scene(&self, s: f64) -> String {
        let v = |x: [f64; 3]| format!("{:?}", x.map(|c| c * s));
        let (b, br) = self.ball;
        let (h, w) = self.quad_light;
        let (c, r) = self.sphere_light;
        format!(
            "[render]\nwidth = 12\nheight = 8\nspp = 4\nmax_depth = 3\nseed = 11\n\n\
             [camera]\neye = {}\nlook_at = [0.0, 0.0, 0.0]\nfov = 50.0\n\n\
             [[materials]]\nname = \"white\"\ntype = \"diffuse\"\nreflectance = 0.6\n\n\
             [[objects]]\ntype = \"quad\"\nmaterial = \"white\"\ncorner = {}\nedge1 = {}\nedge2 = {}\n\n\
             [[objects]]\ntype = \"sphere\"\nmaterial = \"white\"\ncenter = {}\nradius = {:?}\n\n\
             [[lights]]\ntype = \"quad\"\ncorner = {}\nedge1 = {}\nedge2 = {}\nradiance = 3.0\n\n\
             [[lights]]\ntype = \"sphere\"\ncenter = {}\nradius = {:?}\nradiance = 2.0\n\n\
             [[lights]]\ntype = \"distant\"\ndirection = [0.3, -1.0, 0.2]\nirradiance = 0.5\n\n\
             [[lights]]\ntype = \"environment\"\nradiance = 0.05\n",
            v(self.eye),
            v([-3.0, 0.0, -3.0]),
            v([0.0, 0.0, 6.0]),
            v([6.0, 0.0, 0.0]),
            v(b),
            br * s,
            v([-0.5 * w, h, -0.5 * w]),
            v([w, 0.0, 0.0]),
            v([0.0, 0.0, w]),
            v(c),
            r * s,
        )
    }

    /// The largest magnitude, as the loader reads it (in f32), of a coordinate or length of
    /// the scene scaled by `s` that the loader checks (the eye among them).
    fn extent(&self, s: f64) -> f64 {
        let (b, br) = self.ball;
        let (h, w) = self.quad_light;
        let (c, r) = self.sphere_light;
        [6.0, br, h, w, r]
            .into_iter()
            .chain(b)
            .chain(c)
            .chain(self.eye)
            .map(|x| f64::from((x * s) as f32).abs())
            .fold(0.0, f64::max)
    }
}

// ---- the harness --------------------------------------------------------------------------------

/// What loading, building and rendering `path` in-process gives: the pixels, or the error.
fn run(path: &std::path::Path) -> Result<Vec<glam::Vec3>, String> {
    let scene = metarender::scene::load(path, metarender::scene::Purpose::Render)
        .and_then(|s| metarender::budget::check_memory(&s, path, 1).map(|_| s))
        .map_err(|e| e.to_string())?;
    let world = metarender::world::World::build(scene).map_err(|e| e.to_string())?;
    let (film, _) = metarender::integrator::render(&world, 1).map_err(|e| e.to_string())?;
    Ok(film.pixels)
}

/// Checks that `message` is located at a line and column of a file in `dir`.
fn at_line(message: &str, dir: &Dir) -> Result<(), TestCaseError> {
    located(message, dir)?;
    let place = message.split(": ").next().unwrap_or_default();
    let mut parts = place.rsplitn(3, ':');
    let (col, line) = (parts.next(), parts.next());
    prop_assert!(
        col.is_some_and(|c| c.parse::<u32>().is_ok())
            && line.is_some_and(|l| l.parse::<u32>().is_ok()),
        "no FILE:LINE:COL: {message}"
    );
    Ok(())
}

/// Runs the binary on `s.toml` in `dir`: exit 0 with an EXR of finite pixels, or 1 or 2 with
/// one located `error:` line and no EXR.
fn binary(dir: &Dir, text: &str) -> Result<(), TestCaseError> {
    std::fs::write(dir.path("s.toml"), text).unwrap();
    let _ = std::fs::remove_file(dir.path("out.exr"));
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_metarender"))
        .current_dir(dir.path(""))
        .args(["render", "s.toml", "-o", "out.exr"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    match out.status.code() {
        Some(0) => {
            let image = exr::prelude::read_first_rgba_layer_from_file(
                dir.path("out.exr"),
                |res, _| (res.width(), vec![[0f32; 3]; res.width() * res.height()]),
                |(w, px): &mut (usize, Vec<[f32; 3]>), p, (r, g, b, _): (f32, f32, f32, f32)| {
                    px[p.y() * *w + p.x()] = [r, g, b]
                },
            )
            .map_err(|e| TestCaseError::fail(format!("{e}\n{text}")))?;
            let (_, pixels) = image.layer_data.channel_data.pixels;
            prop_assert!(pixels.iter().flatten().all(|x| x.is_finite()), "{text}");
        }
        Some(1 | 2) => {
            let lines: Vec<&str> = err.lines().collect();
            prop_assert_eq!(lines.len(), 1, "{}\n{}", err, text);
            prop_assert!(lines[0].starts_with("error: s.toml:"), "{}\n{}", err, text);
            prop_assert!(!dir.path("out.exr").exists(), "an image beside the error");
        }
        code => prop_assert!(false, "exit {code:?}: {err}\n{text}"),
    }
    Ok(())
}

// ---- the targets ------------------------------------------------------------------------------

#[test]
fn fuzz_extreme_numbers_render_finite_or_are_refused_at_their_place() {
    let dir = Dir::new();
    dir.write("m.obj", "v -1 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    let path = dir.path("s.toml");
    let watchdog = Watchdog::new("numbers");
    let rendered = std::sync::atomic::AtomicU32::new(0);
    fuzz("numbers", CASES, extreme_scene(), |text| {
        std::fs::write(&path, &text).unwrap();
        match watchdog.run(&text, || run(&path))? {
            Ok(pixels) => {
                rendered.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                prop_assert!(
                    pixels.iter().all(|p| p.is_finite()),
                    "non-finite pixels from:\n{text}"
                );
            }
            Err(e) => at_line(&e, &dir)?,
        }
        Ok(())
    });
    eprintln!(
        "fuzz numbers: {} rendered, the rest refused",
        rendered.into_inner()
    );
    fuzz("numbers (binary)", BINARY_CASES, extreme_scene(), |text| {
        binary(&dir, &text)
    });
}

#[test]
fn fuzz_a_scene_scaled_as_a_whole_renders_as_its_twin_or_is_refused() {
    let dir = Dir::new();
    let (small, big) = (dir.path("twin.toml"), dir.path("s.toml"));
    let watchdog = Watchdog::new("scale");
    fuzz("scale", CASES / 2, twin(), |t| {
        std::fs::write(&small, t.scene(1.0)).unwrap();
        let text = t.scene(t.scale);
        std::fs::write(&big, &text).unwrap();
        let reference = run(&small).map_err(TestCaseError::fail)?;
        match watchdog.run(&text, || run(&big))? {
            Ok(pixels) => {
                prop_assert!(
                    t.extent(t.scale) <= MAX_COORDINATE,
                    "past 2^40, rendered:\n{text}"
                );
                let (mut diff, mut total) = (0.0, 0.0);
                for (a, b) in pixels.iter().zip(&reference) {
                    prop_assert!(a.is_finite(), "non-finite pixel from:\n{text}");
                    diff += f64::from((*a - *b).abs().element_sum());
                    total += f64::from(b.element_sum());
                }
                let rel = diff / total;
                prop_assert!(
                    rel < TWIN_TOLERANCE,
                    "scaled by {:e}: off by {rel:.4} of the twin:\n{text}",
                    t.scale
                );
            }
            Err(e) => {
                prop_assert!(
                    t.extent(t.scale) > MAX_COORDINATE,
                    "refused within 2^40: {e}\n{text}"
                );
                at_line(&e, &dir)?;
            }
        }
        Ok(())
    });
    fuzz("scale (binary)", BINARY_CASES, twin(), |t| {
        binary(&dir, &t.scene(t.scale))
    });
}
