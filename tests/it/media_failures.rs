//! Rays that media cannot carry (docs/reliability.md): a ray near a singularity is integrated
//! again, finer; one that still cannot be carried, or that runs out of steps, ends its path,
//! counted and named in the render's summary, without stopping the render; past
//! `MAX_LOST_FRACTION` of the camera paths the render fails with one line. `sppm` does the same
//! with its camera paths and its photons, and its checkpoints keep the counts. An SDF far under
//! the distance renders as the exact one.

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

/// Runs the binary on `dir`'s scene and asserts that its summary counts `lost` of `traced`
/// camera paths; returns its stderr.
fn summary_counts(dir: &Dir, lost: u64, traced: u64) -> String {
    let stderr = render_binary(dir);
    assert_eq!(lost_in_summary(&stderr), lost, "{stderr}");
    assert!(
        stderr.contains(&format!("lost {lost} of {traced} camera paths")),
        "{stderr}"
    );
    stderr
}

/// Asserts that there was a first loss and that it begins with `start`.
fn assert_first_loss(first: &Option<String>, start: &str) {
    let first = first.as_deref().expect("the first loss");
    assert!(first.starts_with(start), "{first}");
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
    assert_first_loss(
        &stats.lost.first,
        "medium \"starved\": the ray ran out of steps at (",
    );
    let stderr = summary_counts(&dir, dark, 9216);
    assert!(
        stderr.contains("the first: medium \"starved\": the ray ran out"),
        "{stderr}"
    );
}

#[test]
fn too_many_lost_paths_fail_the_render_with_one_line() {
    // Past MAX_LOST_FRACTION of the camera paths the image is wrong: the render fails, with the
    // count, the fraction allowed and the first loss on one line, and writes nothing. So does
    // an sppm render past that fraction of its camera paths, or of its photons.
    let dir = Dir::new();
    for (text, what) in [
        (scene(16, &starved_lens(1.0)), " of 256 camera paths"),
        (
            sppm_scene(16, 1, 256, &starved_lens(1.0)),
            " of 256 camera paths",
        ),
        (
            sppm_scene(16, 1, 10_000, &beam_through_starved_lens(0.2)),
            " of 10000 photon paths",
        ),
    ] {
        dir.write("s.toml", &text);
        let out = metarender(dir.path("").as_path(), &["render", "s.toml", "-o", "s.exr"]);
        assert_error(
            &out,
            &[
                "s.toml: rendering failed: ",
                &format!(
                    "{what} met a ray that a medium could not carry, more than the 1e-3 allowed"
                ),
                "the first: medium \"starved\": the ray ran out of steps at (",
            ],
        );
        assert!(!dir.path("s.exr").exists() && !dir.path("s.png").exists());
    }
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

/// [`scene`] rendered by `sppm` at `spp` iterations of `photons` photons.
fn sppm_scene(size: u32, spp: u32, photons: u32, rest: &str) -> String {
    scene(size, rest)
        .replace("integrator = \"path\"", "integrator = \"sppm\"")
        .replace("spp = 1\n", &format!("spp = {spp}\n"))
        .replace(
            "[camera]",
            &format!("[render.sppm]\nphotons = {photons}\n[camera]"),
        )
}

/// The starved lens of radius 0.03 in the sky, and a large quad behind the camera (facing
/// it, unseen) so that the scene's bounding sphere, through which the sky's photons come,
/// is about 75 wide and next to no photon meets the lens.
fn starved_lens_in_a_wide_scene() -> String {
    format!(
        "{}[[objects]]\ntype = \"quad\"\nname = \"wall\"\ncorner = [-50.0, -50.0, -50.0]\n\
         edge1 = [0.0, 100.0, 0.0]\nedge2 = [0.0, 0.0, 100.0]\n",
        starved_lens(0.03)
    )
}

/// The camera paths an `sppm` image of [`starved_lens_in_a_wide_scene`] lost: every path that
/// is not lost escapes to the sky of radiance 1 (no surface is in view, so no photon is
/// gathered), so a pixel is the fraction of its `spp` paths not lost.
fn dark_paths(film: &Film, spp: u32) -> u64 {
    film.pixels
        .iter()
        .map(|p| {
            let lost = (1.0 - p.x) * spp as f32;
            assert!(
                (lost - lost.round()).abs() < 1e-4 && p.x == p.y && p.y == p.z,
                "{p}"
            );
            lost.round() as u64
        })
        .sum()
}

#[test]
fn sppm_counts_the_camera_paths_it_loses() {
    // Regression (issue 21, class 21): one camera path of an sppm render that a medium could
    // not carry stopped the render. It ends (black from there on) and is counted.
    let dir = Dir::new();
    let (_, result) = render(
        &dir,
        &sppm_scene(96, 2, 9216, &starved_lens_in_a_wide_scene()),
    );
    let (film, stats) = result.expect("below the allowed fraction");
    let dark = dark_paths(&film, 2);
    assert!(dark >= 2, "no camera path met the lens");
    assert_eq!(stats.lost.paths, dark, "{:?}", stats.lost);
    assert!(stats.lost.paths as f64 <= MAX_LOST_FRACTION * stats.samples as f64);
    assert_eq!(stats.photons, 2 * 9216);
    assert_first_loss(
        &stats.lost.first,
        "medium \"starved\": the ray ran out of steps at (",
    );
    // the binary's summary counts the same paths, of 96² · 2
    summary_counts(&dir, dark, 18432);
}

/// A beam of radius 1 down the z axis onto a floor, through a starved lens of radius `r` on
/// its axis, away from the camera's view (y = 20).
fn beam_through_starved_lens(r: f64) -> String {
    format!(
        "[[lights]]\ntype = \"beam\"\nposition = [0.0, 20.0, 3.0]\ndirection = [0.0, 0.0, -1.0]\n\
         radius = 1.0\nirradiance = 5.0\n\
         [[materials]]\nname = \"white\"\ntype = \"diffuse\"\nreflectance = 0.8\n\
         [[objects]]\ntype = \"quad\"\nname = \"floor\"\ncorner = [-30.0, -30.0, -1.0]\n\
         edge1 = [60.0, 0.0, 0.0]\nedge2 = [0.0, 60.0, 0.0]\nmaterial = \"white\"\n\
         [[objects]]\ntype = \"medium\"\nname = \"starved\"\nmedium = \"eaton\"\nradius = {r}\n\
         center = [0.0, 20.0, 1.0]\nmax_steps = 3\n"
    )
}

#[test]
fn sppm_counts_the_photons_it_loses() {
    // Regression (issue 21, class 21): one photon that a medium could not carry stopped the
    // render. The beam's photons leave uniformly from its disc of radius 1, so those that
    // meet the lens of radius 0.02 on its axis are (0.02/1)² = 4e-4 of them: 40 of 100,000,
    // binomial σ = 6.3 (the disc is sampled stratified, closer still). Each ends and is
    // counted; no camera path meets the lens.
    let dir = Dir::new();
    let (_, result) = render(
        &dir,
        &sppm_scene(32, 1, 100_000, &beam_through_starved_lens(0.02)),
    );
    let (_, stats) = result.expect("below the allowed fraction");
    assert_eq!((stats.lost.paths, stats.photons), (0, 100_000));
    let lost = stats.lost_photons.paths;
    assert!((22..=58).contains(&lost), "{lost} lost, 40 ± 6.3 expected");
    assert_first_loss(
        &stats.lost_photons.first,
        "medium \"starved\": the ray ran out of steps at (",
    );
    let stderr = render_binary(&dir);
    assert!(
        stderr.contains(&format!(
            "; lost {lost} of 100000 photon paths to rays that media could not carry"
        )),
        "{stderr}"
    );
    assert!(stderr.contains("the first: medium \"starved\""), "{stderr}");
}

#[test]
fn sppm_counts_the_photons_a_singularity_loses() {
    // Regression (issue 21, class 21): a photon through the Eaton lens's centre drifted past
    // `max_drift` and stopped the sppm render ("geodesic invariant g(v, v) drifted"). A needle
    // beam (radius 1e-9) down onto the centre of a lens, beside a wide beam onto the floor:
    // every needle photon meets the singularity and is lost, and the lights are chosen by
    // power (the first, stratified dimension), so the lost count is the needle's share of the
    // power, 1e5 · Pₙ/(Pₙ + P_w) = 49.975 (binomial σ = 7; stratified within a few).
    let dir = Dir::new();
    let (needle, wide) = (2.5e15 * 1e-18, 5.0);
    let want = 1e5 * needle / (needle + wide);
    let rest = "[[lights]]\ntype = \"beam\"\nposition = [0.0, 0.0, 3.0]\ndirection = [0.0, 0.0, -1.0]\n\
        radius = 1.0\nirradiance = 5.0\n\
        [[lights]]\ntype = \"beam\"\nposition = [0.0, 20.0, 3.0]\ndirection = [0.0, 0.0, -1.0]\n\
        radius = 1e-9\nirradiance = 2.5e15\n\
        [[materials]]\nname = \"white\"\ntype = \"diffuse\"\nreflectance = 0.8\n\
        [[objects]]\ntype = \"quad\"\nname = \"floor\"\ncorner = [-30.0, -30.0, -1.0]\n\
        edge1 = [60.0, 0.0, 0.0]\nedge2 = [0.0, 60.0, 0.0]\nmaterial = \"white\"\n\
        [[objects]]\ntype = \"medium\"\nname = \"lens\"\nmedium = \"eaton\"\nradius = 0.5\n\
        center = [0.0, 20.0, 1.0]\n";
    let (_, result) = render(&dir, &sppm_scene(32, 1, 100_000, rest));
    let (_, stats) = result.expect("below the allowed fraction");
    assert_eq!(stats.lost.paths, 0);
    let lost = stats.lost_photons.paths as f64;
    assert!((lost - want).abs() <= 5.0, "{lost} lost, {want} expected");
    assert_first_loss(
        &stats.lost_photons.first,
        "medium \"lens\": geodesic invariant g(v, v) drifted by ",
    );
}

#[test]
fn a_resumed_sppm_render_keeps_the_paths_lost_before() {
    // The lost counts are part of sppm's state: a render stopped after its first iteration by
    // a time limit and resumed from its checkpoint counts the same paths, and writes the same
    // bytes, as one uninterrupted render.
    let dir = Dir::new();
    dir.write(
        "s.toml",
        &sppm_scene(96, 4, 2304, &starved_lens_in_a_wide_scene()),
    );
    let run = |extra: &[&str]| {
        let mut args = vec!["render", "s.toml", "-o", "s.exr", "--pass-spp", "1"];
        args.extend_from_slice(extra);
        let out = metarender(dir.path("").as_path(), &args);
        let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
        assert_eq!(out.status.code(), Some(0), "{stderr}");
        stderr
    };
    let full = lost_in_summary(&run(&[]));
    let bytes = std::fs::read(dir.path("s.exr")).unwrap();
    assert!(full >= 2, "{full} lost");
    let first = lost_in_summary(&run(&["--time-limit", "0s", "--checkpoint", "1h"]));
    assert!(dir.path("s.exr.checkpoint").exists());
    assert!(
        (1..full).contains(&first),
        "the first iteration lost {first} of {full}"
    );
    let resumed = run(&["--resume"]);
    assert_eq!(lost_in_summary(&resumed), full, "{resumed}");
    assert!(resumed.contains("resumed at 1 spp"), "{resumed}");
    assert_eq!(std::fs::read(dir.path("s.exr")).unwrap(), bytes);
}

#[test]
fn batch_reports_the_paths_each_job_lost() {
    // Regression: a batch job that lost paths below the failing fraction said nothing of them.
    // Its `end` event, its log line and its note on stderr carry the counts that the same
    // scene's render counts: camera paths (a path job) and photons (an sppm job).
    let dir = Dir::new();
    let path_scene = scene(96, &starved_lens(0.03));
    let sppm_text = sppm_scene(32, 1, 100_000, &beam_through_starved_lens(0.02));
    let (_, path_render) = render(&dir, &path_scene);
    let (_, sppm_render) = render(&dir, &sppm_text);
    let (path_stats, sppm_stats) = (path_render.unwrap().1, sppm_render.unwrap().1);
    assert!(path_stats.lost.paths >= 1 && sppm_stats.lost_photons.paths >= 1);
    dir.write("path.toml", &path_scene);
    dir.write("sppm.toml", &sppm_text);
    dir.write(
        "m.toml",
        "[[job]]\nname = \"p\"\nscene = \"path.toml\"\noutput = \"p.exr\"\n\
         [[job]]\nname = \"q\"\nscene = \"sppm.toml\"\noutput = \"q.exr\"\n",
    );
    let out = metarender(
        dir.path("").as_path(),
        &[
            "batch",
            "m.toml",
            "--progress",
            "json",
            "--log",
            "log.jsonl",
        ],
    );
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    let ends: Vec<serde_json::Value> = String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| serde_json::from_str::<serde_json::Value>(l).expect("a JSON line"))
        .filter(|e| e["event"] == "end")
        .collect();
    let log: Vec<serde_json::Value> = std::fs::read_to_string(dir.path("log.jsonl"))
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).expect("a JSON line"))
        .collect();
    assert_eq!((ends.len(), log.len()), (2, 2));
    for (k, stats) in [&path_stats, &sppm_stats].into_iter().enumerate() {
        let want = serde_json::json!({
            "camera_paths": stats.lost.paths,
            "photon_paths": stats.lost_photons.paths,
            "first": stats.first_loss().unwrap(),
        });
        assert_eq!(ends[k]["lost"], want, "{:?}", ends[k]);
        assert_eq!(log[k]["lost"], want, "{:?}", log[k]);
        let job = ["p", "q"][k];
        let note = format!(
            "batch: job \"{job}\" frame 0: {}",
            stats.lost_summary().unwrap()
        );
        assert!(stderr.contains(&note), "{note}\n{stderr}");
    }
}
