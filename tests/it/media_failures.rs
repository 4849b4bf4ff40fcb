//! Rays that media cannot carry (docs/reliability.md): a ray near a singularity is integrated
//! again, finer; one that still cannot be carried, or that runs out of steps, ends its path,
//! counted and named in the render's summary, without stopping the render; past
//! `MAX_LOST_FRACTION` of the camera paths the render fails with one line. An SDF far under the
//! distance renders as the exact one.

use glam::{DVec3, Vec2};
use metarender::integrator::{MAX_LOST_FRACTION, RenderStats};
use metarender::render::film::Film;
use metarender::scene::Purpose;
use metarender::world::World;

use crate::common::{Dir, assert_error, metarender};

/// A scene of `size`² pixels at 1 spp, the camera at (−4, 0, 0) looking at the origin, and
/// `rest` (lights, objects).
fn scene(size: u32, rest: &str) -> String {
    format!(
        "[render]\nwidth = {size}\nheight = {size}\nspp = 1\nmax_depth = 1\nintegrator = \"path\"\n\
         [camera]\neye = [-4.0, 0.0, 0.0]\nlook_at = [0.0, 0.0, 0.0]\nup = [0.0, 0.0, 1.0]\n\
         fov = 40.0\n{rest}"
    )
}

/// Writes `text` as `s.toml` and loads and renders it as `metarender render` does (the media
/// at the render's tolerances).
fn render(dir: &Dir, text: &str) -> (World, Result<(Film, RenderStats), String>) {
    let path = dir.write("s.toml", text);
    let mut desc =
        metarender::scene::load(&path, Purpose::Render).unwrap_or_else(|e| panic!("{e}"));
    desc.prepare_for_rendering();
    let world = World::build(desc).unwrap_or_else(|e| panic!("{e}"));
    let result = metarender::integrator::render(&world, 2).map_err(|e| e.to_string());
    (world, result)
}

/// The impact parameter (distance from the origin) of the camera ray through the centre of
/// pixel (x, y).
fn impact(world: &World, x: u32, y: u32) -> f64 {
    let s = &world.scene.settings;
    let film =
        Vec2::new(x as f32 + 0.5, y as f32 + 0.5) / Vec2::new(s.width as f32, s.height as f32);
    let ray = world.scene.camera.ray_lens(film, Vec2::splat(0.5));
    let (o, d) = (ray.origin.as_dvec3(), ray.dir.as_dvec3().normalize());
    o.cross(d).length()
}

/// The number N of "lost N of" in a render's summary, 0 without one.
fn lost_in_summary(stderr: &str) -> u64 {
    stderr
        .split("; lost ")
        .nth(1)
        .map_or(0, |s| s.split(' ').next().unwrap().parse().unwrap())
}

/// Runs `metarender render s.toml` in `dir`, asserting exit 0; returns its stderr.
fn render_binary(dir: &Dir) -> String {
    let out = metarender(dir.path("").as_path(), &["render", "s.toml", "-o", "s.exr"]);
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    stderr
}

const EATON: &str =
    "[[objects]]\ntype = \"medium\"\nname = \"lens\"\nmedium = \"eaton\"\nradius = 1.0\n";

/// An emitting quad behind the camera at x = −6, facing +x: what the Eaton lens sends back.
const LIGHT_BEHIND: &str = "[[lights]]\ntype = \"quad\"\ncorner = [-6.0, -10.0, -10.0]\n\
    edge1 = [0.0, 20.0, 0.0]\nedge2 = [0.0, 0.0, 20.0]\nradiance = 2.0\n";

#[test]
fn an_eaton_lens_seen_head_on_renders_and_counts_what_it_loses() {
    // Regression: the rays near the lens's centre drifted past `max_drift` at the render's
    // tolerance and stopped the render. The lens sends every ray back (oracle 5), onto the
    // light behind the camera: its disc shows the light's radiance 2, the rest is black; a
    // path that is lost is black and counted.
    let dir = Dir::new();
    let (world, result) = render(&dir, &scene(48, &format!("{LIGHT_BEHIND}{EATON}")));
    let (film, stats) = result.expect("the render goes on");
    let (mut lit, mut dark_in_disc, mut disc) = (0, 0, 0);
    for y in 0..48 {
        for x in 0..48 {
            let (v, b) = (film.get(x, y).x, impact(&world, x, y));
            if b < 0.9 {
                disc += 1;
                if (v - 2.0).abs() <= 2e-3 {
                    lit += 1;
                } else {
                    assert_eq!(v, 0.0, "pixel ({x}, {y}) at b = {b}: {v}");
                    dark_in_disc += 1;
                }
            } else if b > 1.1 {
                assert_eq!(v, 0.0, "pixel ({x}, {y}) off the lens at b = {b}: {v}");
            }
        }
    }
    // (the disc b < 0.9 is about π (tan 13°/tan 20°)²/4 of the image, 730 pixels)
    assert!(disc > 700, "{lit} of {disc} pixels show the light");
    assert_eq!(stats.lost.paths, dark_in_disc, "{:?}", stats.lost);
    assert!(stats.lost.paths as f64 <= MAX_LOST_FRACTION * stats.samples as f64);
    // the binary renders it too, and its summary counts the same paths
    assert_eq!(lost_in_summary(&render_binary(&dir)), stats.lost.paths);
}

#[test]
fn the_smooth_cloaks_centre_renders_with_geodesics() {
    // Regression: with `method = "geodesic"`, rays near the centre line graze the inner sphere
    // (DΦ⁻¹ singular) and drifted past `max_drift`, stopping the render. The quad in the plane
    // z = 0 (edge-on to the camera, which no ray in a plane through the x axis meets) makes the
    // renderer integrate with chord queries. The cloak is invisible in a uniform sky: every
    // pixel is the sky's 1, or black and counted.
    let dir = Dir::new();
    let rest = "[[lights]]\ntype = \"environment\"\nradiance = 1.0\n\
        [[materials]]\nname = \"white\"\ntype = \"diffuse\"\nreflectance = 0.8\n\
        [[objects]]\ntype = \"quad\"\nname = \"plane\"\ncorner = [-3.0, -3.0, 0.0]\n\
        edge1 = [6.0, 0.0, 0.0]\nedge2 = [0.0, 6.0, 0.0]\nmaterial = \"white\"\n\
        [[objects]]\ntype = \"medium\"\nname = \"cloak\"\nmedium = \"smooth-cloak\"\n\
        inner_radius = 0.5\nouter_radius = 1.0\nmethod = \"geodesic\"\n";
    let (_, result) = render(&dir, &scene(32, rest));
    let (film, stats) = result.expect("the render goes on");
    let dark = film.pixels.iter().filter(|p| p.x == 0.0).count() as u64;
    for p in &film.pixels {
        assert!(p.x == 0.0 || (p.x - 1.0).abs() <= 1e-5, "{p}");
    }
    assert_eq!(stats.lost.paths, dark, "{:?}", stats.lost);
    assert!(stats.lost.paths as f64 <= MAX_LOST_FRACTION * stats.samples as f64);
    assert_eq!(lost_in_summary(&render_binary(&dir)), stats.lost.paths);
}

/// A small Eaton lens of radius `r` at the origin with a step budget of 3, which no ray
/// through it gets across, in a uniform sky of radiance 1.
fn starved_lens(r: f64) -> String {
    format!(
        "[[lights]]\ntype = \"environment\"\nradiance = 1.0\n\
         [[objects]]\ntype = \"medium\"\nname = \"starved\"\nmedium = \"eaton\"\nradius = {r}\n\
         max_steps = 3\n"
    )
}

#[test]
fn a_path_that_runs_out_of_steps_is_counted_and_named() {
    // Regression: a ray that used up a medium's step budget was absorbed silently (a black
    // pixel, no count). A lens of a few pixels: every ray through it runs out of steps, and
    // the summary counts exactly the black pixels and names the medium and a point on it.
    let dir = Dir::new();
    let (_, result) = render(&dir, &scene(96, &starved_lens(0.03)));
    let (film, stats) = result.expect("below the allowed fraction");
    let dark = film.pixels.iter().filter(|p| p.x == 0.0).count() as u64;
    assert!(dark >= 1, "no sample met the lens");
    assert!(film.pixels.iter().all(|p| p.x == 0.0 || p.x == 1.0));
    assert_eq!(stats.lost.paths, dark);
    let first = stats.lost.first.expect("the first loss").to_string();
    assert!(
        first.starts_with("medium \"starved\": the ray ran out of steps at ("),
        "{first}"
    );
    let stderr = render_binary(&dir);
    assert_eq!(lost_in_summary(&stderr), dark, "{stderr}");
    assert!(
        stderr.contains(&format!("lost {dark} of 9216 camera paths")),
        "{stderr}"
    );
    assert!(
        stderr.contains("the first: medium \"starved\": the ray ran out"),
        "{stderr}"
    );
}

#[test]
fn too_many_lost_paths_fail_the_render_with_one_line() {
    // Past MAX_LOST_FRACTION of the camera paths the image is wrong: the render fails, with the
    // count, the fraction allowed and the first loss on one line, and writes nothing.
    let dir = Dir::new();
    dir.write("s.toml", &scene(16, &starved_lens(1.0)));
    let out = metarender(dir.path("").as_path(), &["render", "s.toml", "-o", "s.exr"]);
    assert_error(
        &out,
        &[
            "s.toml: rendering failed: ",
            " of 256 camera paths met a ray that a medium could not carry, more than the 1e-3 allowed",
            "the first: medium \"starved\": the ray ran out of steps at (",
        ],
    );
    assert!(!dir.path("s.exr").exists() && !dir.path("s.png").exists());
}

#[test]
fn trace_reports_the_ray_through_the_eaton_centre_as_an_error() {
    // `trace` is a tool for one ray: the one ray no integration carries (through n = ∞) is its
    // error, naming the medium and a point at the centre; beside it, rays are carried.
    let dir = Dir::new();
    dir.write("s.toml", EATON);
    let out = metarender(
        dir.path("").as_path(),
        &["trace", "s.toml", "--origin=-4,0,0", "--direction", "1,0,0"],
    );
    assert_error(
        &out,
        &[
            "medium \"lens\": geodesic invariant g(v, v) drifted",
            " at (",
        ],
    );
    let out = metarender(
        dir.path("").as_path(),
        &[
            "trace",
            "s.toml",
            "--origin=-4,1e-4,0",
            "--direction",
            "1,0,0",
        ],
    );
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let d = &json["final"]["direction"];
    let d = DVec3::new(
        d[0].as_f64().unwrap(),
        d[1].as_f64().unwrap(),
        d[2].as_f64().unwrap(),
    );
    assert!((d + DVec3::X).length() < 1e-3, "sent back along −x: {d}");
}

#[test]
fn an_sdf_far_under_the_distance_renders_as_the_exact_one() {
    // Regression: `sdf = "1e-9*(r - 0.4)"` (valid: |f| ≤ distance) ran sphere tracing out of
    // steps and the glass ball vanished. It renders the image of `r - 0.4` to 1e-4 (the
    // rescaled estimator equals the distance to rounding; only the last bits of the steps
    // differ).
    let glass = |sdf: &str| {
        scene(
            32,
            &format!(
                "[[lights]]\ntype = \"sphere\"\ncenter = [-2.0, 2.0, 3.0]\nradius = 0.3\nradiance = 30.0\n\
                 [[lights]]\ntype = \"environment\"\nradiance = 0.1\n\
                 [[materials]]\nname = \"white\"\ntype = \"diffuse\"\nreflectance = 0.8\n\
                 [[objects]]\ntype = \"quad\"\nname = \"floor\"\ncorner = [-5.0, -5.0, -0.5]\n\
                 edge1 = [10.0, 0.0, 0.0]\nedge2 = [0.0, 10.0, 0.0]\nmaterial = \"white\"\n\
                 [[objects]]\ntype = \"medium\"\nname = \"glass\"\nmedium = \"index\"\n\
                 n = \"1.5\"\nradius = 1.0\nsdf = \"{sdf}\"\n"
            ),
        )
    };
    let dir = Dir::new();
    let (_, exact) = render(&dir, &glass("r - 0.4"));
    let (_, under) = render(&dir, &glass("1e-9*(r - 0.4)"));
    let (exact, under) = (exact.unwrap().0, under.unwrap().0);
    let peak = exact
        .pixels
        .iter()
        .fold(0.0f32, |m, p| m.max(p.max_element()));
    let worst = exact
        .pixels
        .iter()
        .zip(&under.pixels)
        .map(|(a, b)| (*a - *b).abs().max_element())
        .fold(0.0f32, f32::max);
    assert!(
        worst <= 1e-4 * peak,
        "largest difference {worst} (peak {peak})"
    );
    // and the ball is there: against the empty scene, its pixels differ
    let (_, empty) = render(
        &dir,
        &glass("r - 0.4").replace(
            "medium = \"index\"",
            "medium = \"index\"\ncenter = [0.0, 50.0, 0.0]",
        ),
    );
    let empty = empty.unwrap().0;
    let changed = empty
        .pixels
        .iter()
        .zip(&under.pixels)
        .filter(|(a, b)| (**a - **b).abs().max_element() > 1e-3 * peak)
        .count();
    assert!(changed > 50, "only {changed} pixels show the ball");
}
