//! Stochastic progressive photon mapping against independent truths: conservation of a beam's
//! flux through a Luneburg lens, the lens's focus, path tracing on scenes both integrators
//! render (diffuse only; the white furnace), and a perfect cloak's invisibility.
//!
//! Timings are for the test profile on 2 threads; the slowest test takes a few seconds.

use metarender::render::film::Film;

use crate::common::Dir;

/// Renders scene `text` with `threads` threads.
fn render(text: &str, threads: usize) -> Film {
    let dir = Dir::new();
    let path = dir.write("s.toml", text);
    let world = crate::common::world(&path);
    metarender::integrator::render(&world, threads)
        .expect("render")
        .0
}

/// A diffuse room corner (floor and back wall) with `render` settings, `light` and `extra`
/// objects (TOML).
fn room(render: &str, light: &str, extra: &str) -> String {
    format!(
        r#"[render]
width = 32
height = 24
max_depth = 3
{render}

[camera]
eye = [0.0, 1.0, 6.0]
look_at = [0.0, 0.5, 0.0]
fov = 45.0

[[materials]]
name = "white"
type = "diffuse"
reflectance = 0.7

[[materials]]
name = "red"
type = "diffuse"
reflectance = [0.8, 0.1, 0.1]

[[objects]]
type = "quad"
corner = [-5.0, -1.0, -5.0]
edge1 = [0.0, 0.0, 10.0]
edge2 = [10.0, 0.0, 0.0]
material = "white"

[[objects]]
type = "quad"
corner = [-5.0, -1.0, -3.0]
edge1 = [10.0, 0.0, 0.0]
edge2 = [0.0, 8.0, 0.0]
material = "white"
{light}
{extra}"#
    )
}

/// A quad lamp over the room.
const QUAD_LAMP: &str = r#"
[[materials]]
name = "lamp"
type = "emissive"
radiance = 20.0

[[objects]]
type = "quad"
corner = [-1.0, 4.0, -1.0]
edge1 = [2.0, 0.0, 0.0]
edge2 = [0.0, 0.0, 2.0]
material = "lamp"
"#;

/// A sphere light over the room.
const SPHERE_LIGHT: &str = r#"
[[lights]]
type = "sphere"
center = [0.0, 3.5, 0.5]
radius = 0.5
radiance = 10.0
"#;

/// Means over blocks of `b`×`b` pixels (luminance-free: the channel sum).
fn blocks(f: &Film, b: u32) -> Vec<f64> {
    let mut out = Vec::new();
    for by in 0..f.height / b {
        for bx in 0..f.width / b {
            let mut s = 0.0;
            for y in by * b..(by + 1) * b {
                for x in bx * b..(bx + 1) * b {
                    s += f64::from(f.get(x, y).element_sum());
                }
            }
            out.push(s / f64::from(b * b));
        }
    }
    out
}

/// A collimated beam of flux 1 along +x through a Luneburg lens (R = 1, at the origin) onto a
/// diffuse screen at x = 2, seen from far away at 60° to the screen's normal (so that no view
/// ray to the lit region crosses the lens); photons stop at the screen (`max_depth = 1`).
fn luneburg_beam(render: &str) -> String {
    format!(
        r#"[render]
width = 48
height = 48
max_depth = 1
integrator = "sppm"
{render}

[camera]
eye = [-3.0, 0.0, 8.660254]
look_at = [2.0, 0.0, 0.0]
fov = 10.0

[[materials]]
name = "screen"
type = "diffuse"
reflectance = 0.5

[[lights]]
type = "beam"
position = [-3.0, 0.0, 0.0]
direction = [1.0, 0.0, 0.0]
radius = 0.5
flux = 1.0

[[objects]]
type = "medium"
medium = "luneburg"
radius = 1.0

[[objects]]
type = "quad"
corner = [2.0, -3.0, -3.0]
edge1 = [0.0, 6.0, 0.0]
edge2 = [0.0, 0.0, 6.0]
material = "screen"
"#
    )
}

/// ∫ E dA over the plane x = `x0` seen in `film`: E = π L / ρ at each pixel times the area of
/// the pixel's footprint (its four corner rays met with the plane).
fn screen_flux(film: &Film, camera: &metarender::render::camera::Camera, x0: f32, rho: f32) -> f64 {
    let (w, h) = (film.width, film.height);
    let on_plane = |x: u32, y: u32| {
        let r = camera.ray(glam::Vec2::new(x as f32 / w as f32, y as f32 / h as f32));
        let t = (x0 - r.origin.x) / r.dir.x;
        let p = r.origin + t * r.dir;
        glam::DVec2::new(f64::from(p.y), f64::from(p.z))
    };
    let mut total = 0.0;
    for y in 0..h {
        for x in 0..w {
            let (a, b, c, d) = (
                on_plane(x, y),
                on_plane(x + 1, y),
                on_plane(x + 1, y + 1),
                on_plane(x, y + 1),
            );
            // Shoelace area of the footprint quadrilateral.
            let area = 0.5 * (a.perp_dot(b) + b.perp_dot(c) + c.perp_dot(d) + d.perp_dot(a)).abs();
            let l = f64::from(film.get(x, y).x);
            total += std::f64::consts::PI * l / f64::from(rho) * area;
        }
    }
    total
}

/// The flux test's relative error |Φ − 1| after `iterations` of `photons`, with `seed`, and
/// the render time.
fn flux_error(iterations: u32, photons: u32, seed: u64) -> (f64, std::time::Duration) {
    let dir = Dir::new();
    let path = dir.write(
        "s.toml",
        &luneburg_beam(&format!(
            "spp = {iterations}\nseed = {seed}\n[render.sppm]\nradius = 0.05\nphotons = {photons}"
        )),
    );
    let world = crate::common::world(&path);
    let (film, stats) = metarender::integrator::render(&world, 2).expect("render");
    let phi = screen_flux(&film, &world.scene.camera, 2.0, 0.5);
    ((phi - 1.0).abs(), stats.time)
}

/// RMS of [`flux_error`] over `seeds` seeds, and the mean time.
fn rms_flux_error(iterations: u32, photons: u32, seeds: u64) -> (f64, f64) {
    let (mut e2, mut t) = (0.0, 0.0);
    for seed in 0..seeds {
        let (e, time) = flux_error(iterations, photons, seed);
        e2 += e * e;
        t += time.as_secs_f64();
    }
    ((e2 / seeds as f64).sqrt(), t / seeds as f64)
}

/// The convergence table of docs/benchmarks.md (opt-in: `cargo test --release --test it
/// sppm_convergence_study -- --ignored --nocapture`).
#[test]
#[ignore = "a study of a few minutes; prints the table of docs/benchmarks.md"]
fn sppm_convergence_study() {
    println!("| iterations | photons | RMS flux error (8 seeds) | time per render (2 threads) |");
    println!("|---:|---:|---:|---:|");
    for k in [1, 2, 4, 8, 16, 32, 64, 128, 256] {
        let (e, t) = rms_flux_error(k, 100, 8);
        println!("| {k} | {} | {:.3e} | {t:.2} s |", k * 100, e);
    }
}

/// Mean absolute difference between two images, relative to the first one's mean.
fn relative_difference(a: &Film, b: &Film) -> f64 {
    let (mut diff, mut sum) = (0.0f64, 0.0f64);
    for (p, q) in a.pixels.iter().zip(&b.pixels) {
        diff += f64::from((*p - *q).abs().element_sum());
        sum += f64::from(p.element_sum());
    }
    diff / sum
}

#[test]
fn a_beams_flux_through_a_luneburg_lens_reaches_the_screen() {
    // 16 iterations of 10⁴ photons. All of the beam enters the lens (radius 0.5 < 1), n = 1 at
    // the rim reflects nothing, and the lens is lossless: every photon lands on the screen, so
    // ∫E dA = Φ = 1. Seen: 4e-4 (r = 0.05); the kernel's blur conserves energy on the flat
    // screen up to the variation of the per-pixel radii (0.45 % at r = 0.2).
    let (e, t) = flux_error(16, 10_000, 0);
    eprintln!("flux error {e:.2e} in {t:?}");
    assert!(e < 0.01, "|Φ − 1| = {e:.3e}");
}

#[test]
fn the_flux_error_falls_as_sppm_predicts() {
    // [KZ11]: with α = 2/3 the RMS error falls as k^(−1/3) in iterations k (seen in the study
    // of docs/benchmarks.md: slope −0.27 from 1 to 256 iterations). From 2 to 128 iterations
    // that is a factor 64^(−1/3) = 0.25; allow 0.6 (8 seeds leave ~25 % noise on each RMS).
    let (e2, _) = rms_flux_error(2, 100, 8);
    let (e128, _) = rms_flux_error(128, 100, 8);
    eprintln!("RMS flux error: {e2:.3e} at 2 iterations, {e128:.3e} at 128");
    assert!(e128 < 0.6 * e2, "{e128:.3e} vs {e2:.3e}");
}

#[test]
fn the_luneburg_focus_lies_on_the_lens_opposite_the_light() {
    // A beam along +x above a table through the lens centre: each ray stays in its meridional
    // plane and reaches the axis only at the far pole (1, 0, 0) [DESIGN §4, oracle 4], where
    // it meets the table. The camera sees the pole from outside the lens.
    let text = r#"[render]
width = 64
height = 64
spp = 8
max_depth = 1
integrator = "sppm"
[render.sppm]
radius = 0.02
photons = 4000

[camera]
eye = [2.2, 4.0, 0.3]
look_at = [1.0, 0.0, 0.0]
fov = 20.0

[[lights]]
type = "beam"
position = [-3.0, 0.3, 0.0]
direction = [1.0, 0.0, 0.0]
radius = 0.25
flux = 1.0

[[objects]]
type = "medium"
medium = "luneburg"
radius = 1.0

[[objects]]
type = "quad"
corner = [-3.0, 0.0, -3.0]
edge1 = [0.0, 0.0, 6.0]
edge2 = [6.0, 0.0, 0.0]
"#;
    let dir = Dir::new();
    let world = crate::common::world(&dir.write("s.toml", text));
    let film = metarender::integrator::render(&world, 2).expect("render").0;
    let (w, h) = (film.width, film.height);
    let peak = (0..w * h)
        .max_by(|&a, &b| {
            let l = |i: u32| film.get(i % w, i / w).x;
            l(a).total_cmp(&l(b))
        })
        .expect("pixels");
    // The pixel whose centre ray passes closest to the pole.
    let pole = glam::Vec3::X;
    let cam = &world.scene.camera;
    let want = (0..w * h)
        .min_by(|&a, &b| {
            let miss = |i: u32| {
                let c = glam::Vec2::new((i % w) as f32 + 0.5, (i / w) as f32 + 0.5);
                let r = cam.ray(c / glam::Vec2::new(w as f32, h as f32));
                let d = r.dir.normalize();
                let v = pole - r.origin;
                (v - d * v.dot(d)).length()
            };
            miss(a).total_cmp(&miss(b))
        })
        .expect("pixels");
    let (px, py) = ((peak % w) as i64, (peak / w) as i64);
    let (wx, wy) = ((want % w) as i64, (want / w) as i64);
    eprintln!("peak at ({px}, {py}), pole at ({wx}, {wy})");
    assert!(
        (px - wx).abs() <= 1 && (py - wy).abs() <= 1,
        "peak ({px}, {py}) vs pole ({wx}, {wy})"
    );
}

#[test]
fn sppm_agrees_with_path_tracing_on_a_diffuse_room() {
    // Path tracing at 1024 spp is the reference (its noise: ~0.3 % per 8×8 block). sppm with
    // 64 iterations of 2·10⁴ photons (r₀ = 0.1): blocks agree to 5 % (seen: 4 % in the
    // corners, where the kernel reaches across the edge, 1–2 % elsewhere) and the image means
    // to 1.5 %.
    let path = render(&room("spp = 1024\nseed = 1", QUAD_LAMP, ""), 2);
    let sppm_settings =
        "spp = 64\nseed = 1\nintegrator = \"sppm\"\n[render.sppm]\nradius = 0.1\nphotons = 20000";
    let sppm = render(&room(sppm_settings, QUAD_LAMP, ""), 2);
    let (a, b) = (blocks(&path, 8), blocks(&sppm, 8));
    for (x, y) in a.iter().zip(&b) {
        assert!(
            (y / x - 1.0).abs() < 0.05,
            "block: path {x:.4}, sppm {y:.4}"
        );
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let (ma, mb) = (mean(&a), mean(&b));
    assert!(
        (mb / ma - 1.0).abs() < 0.015,
        "mean: path {ma:.4}, sppm {mb:.4}"
    );
}

#[test]
fn sppm_passes_the_white_furnace() {
    // A diffuse sphere of albedo 0.8 under a uniform sky of radiance 1: a convex object sees
    // only the sky, so it is exactly 0.8 (path tracing's value too), and the sky is 1. The
    // kernel on a sphere has no curvature bias (a cap within distance r has area πr²).
    let text = |integrator: &str| {
        format!(
            r#"[render]
width = 24
height = 24
spp = 32
max_depth = 4
integrator = "{integrator}"
[render.sppm]
radius = 0.05
photons = 20000

[camera]
eye = [0.0, 0.0, 4.0]
look_at = [0.0, 0.0, 0.0]
fov = 40.0

[[materials]]
name = "grey"
type = "diffuse"
reflectance = 0.8

[[lights]]
type = "environment"
radiance = 1.0

[[objects]]
type = "sphere"
center = [0.0, 0.0, 0.0]
radius = 1.0
material = "grey"
"#
        )
    };
    let dir = Dir::new();
    let world = crate::common::world(&dir.write("s.toml", &text("sppm")));
    let film = metarender::integrator::render(&world, 2).expect("render").0;
    let path = render(&text("path"), 2);
    // Pixels whose four corner rays all hit the unit sphere, or all miss it.
    let hits = |x: u32, y: u32| {
        let r = world
            .scene
            .camera
            .ray(glam::Vec2::new(x as f32, y as f32) / 24.0);
        let d = r.dir.normalize();
        let b = r.origin.dot(d);
        b * b - (r.origin.length_squared() - 1.0) > 0.0
    };
    let (mut sums, mut n) = ([0.0f64; 2], 0);
    for y in 0..24 {
        for x in 0..24 {
            let corners = [
                hits(x, y),
                hits(x + 1, y),
                hits(x, y + 1),
                hits(x + 1, y + 1),
            ];
            if corners.iter().all(|&h| !h) {
                assert!((film.get(x, y).x - 1.0).abs() < 1e-6, "sky at ({x}, {y})");
            } else if corners.iter().all(|&h| h) {
                sums[0] += f64::from(film.get(x, y).x);
                sums[1] += f64::from(path.get(x, y).x);
                n += 1;
            }
        }
    }
    let (sppm_mean, path_mean) = (sums[0] / f64::from(n), sums[1] / f64::from(n));
    eprintln!("sphere: sppm {sppm_mean:.4}, path {path_mean:.4} over {n} pixels");
    // 32 spp of path tracing over ~150 pixels: the mean's noise is well below 0.5 %. sppm's
    // (32 iterations of 2·10⁴ photons, each iteration's photons scrambled on their own) is
    // larger: over seeds 0–7 the mean of the central 8×8 pixels is 0.7994 with σ = 2.5 % (one
    // Sobol stream over all iterations, before class 29: 0.8034, σ = 1.1 %); pixels lie farther
    // apart on the sphere (0.12) than a gather's diameter (0.1), so over n ≈ 150 pixels σ ≈
    // 2.5 % · √(64/n) ≈ 1.6 %, and 5 % is 3σ.
    assert!(n > 100, "{n} pixels on the sphere");
    assert!((sppm_mean / 0.8 - 1.0).abs() < 0.05, "sppm {sppm_mean:.4}");
    assert!((path_mean / 0.8 - 1.0).abs() < 0.01, "path {path_mean:.4}");
}

/// The room under the sphere light by sppm, with `extra` objects.
fn lit_room(seed: u64, extra: &str) -> String {
    let render = format!(
        "spp = 16\nseed = {seed}\nintegrator = \"sppm\"\n[render.sppm]\nradius = 0.1\nphotons = 10000"
    );
    room(&render, SPHERE_LIGHT, extra)
}

#[test]
fn a_pendry_cloak_under_sppm_renders_as_the_empty_scene() {
    const BALL: &str = r#"
[[objects]]
type = "sphere"
center = [0.0, 0.6, 0.0]
radius = 0.45
material = "red"
"#;
    let cloaked = BALL.to_string()
        + r#"
[[objects]]
type = "medium"
medium = "pendry-cloak"
center = [0.0, 0.6, 0.0]
inner_radius = 0.5
outer_radius = 1.0
"#;
    let empty = render(&lit_room(1, ""), 2);
    // The noise bound: the empty scene under two seeds.
    let noise = relative_difference(&empty, &render(&lit_room(2, ""), 2));
    let d = relative_difference(&empty, &render(&lit_room(1, &cloaked), 2));
    eprintln!("cloak vs empty {d:.2e}; two seeds {noise:.2e}");
    // Photons and camera paths cross the cloak on their own straight lines up to f32
    // rounding, so the images share their samples: far below the seed-to-seed noise (seen:
    // 0, bit-identical; two seeds: 0.39 at 16 iterations). The oracle can fail: the bare
    // ball changes the same-seed image (seen: 5e-2).
    assert!(
        d < 1e-3 * noise,
        "cloak vs empty {d:.2e}, noise {noise:.2e}"
    );
    let ball = relative_difference(&empty, &render(&lit_room(1, BALL), 2));
    assert!(
        ball > 1e-2,
        "the bare ball changes the image by only {ball:.2e}"
    );
}

#[test]
fn sppm_images_do_not_depend_on_the_thread_count() {
    let text = lit_room(3, "");
    let (one, two) = (render(&text, 1), render(&text, 2));
    assert!(one.pixels == two.pixels, "1 and 2 threads differ");
}

/// The beam of [`luneburg_beam`] through a glass ball of index `n` (R = 1, at the origin) onto
/// the screen at x = 2: a `dielectric` sphere without Fresnel reflection (`glass = true`), or an
/// `index` medium ball (`glass = false`), whose interface law refracts every ray the same way.
/// The beam (radius 0.5) focuses near x = nR/(2(n − 1)): 1.5 for n = 1.5, 2.5 for n = 1.25.
fn ball_beam(seed: u64, glass: bool, n: f32) -> String {
    let ball = if glass {
        format!(
            "[[materials]]\nname = \"glass\"\ntype = \"dielectric\"\neta = {n}\nfresnel = false\n\n\
             [[objects]]\ntype = \"sphere\"\ncenter = [0.0, 0.0, 0.0]\nradius = 1.0\n\
             material = \"glass\"\n"
        )
    } else {
        format!("[[objects]]\ntype = \"medium\"\nmedium = \"index\"\nn = \"{n}\"\nradius = 1.0\n")
    };
    // Through the glass surface a photon bounces twice before the screen: depth 3 for both.
    let text = luneburg_beam(&format!(
        "spp = 16\nseed = {seed}\n[render.sppm]\nradius = 0.05\nphotons = 20000"
    ))
    .replace("max_depth = 1", "max_depth = 3");
    let lens = "[[objects]]\ntype = \"medium\"\nmedium = \"luneburg\"\nradius = 1.0\n";
    text.replace(lens, &ball)
}

/// Issue 12's cross-check: the same glass as a surface and as a medium throws the same caustic
/// on the screen, within the noise of two seeds; a ball of another index clearly does not.
#[test]
fn a_dielectric_ball_and_an_index_medium_throw_the_same_caustic() {
    // Compared over 4×4-pixel blocks, where the noise of a pixel averages down.
    let diff = |a: &Film, b: &Film| {
        let (a, b) = (blocks(a, 4), blocks(b, 4));
        let d: f64 = a.iter().zip(&b).map(|(x, y)| (x - y).abs()).sum();
        d / a.iter().sum::<f64>()
    };
    let surface = render(&ball_beam(1, true, 1.5), 2);
    let noise = diff(&surface, &render(&ball_beam(2, true, 1.5), 2));
    let medium = diff(&surface, &render(&ball_beam(3, false, 1.5), 2));
    let other = diff(&surface, &render(&ball_beam(3, false, 1.25), 2));
    eprintln!("surface vs medium {medium:.3e}; two seeds {noise:.3e}; n = 1.25: {other:.3e}");
    // One pair of seeds measures the noise only roughly (its own spread is tens of per cent):
    // with each iteration's photons scrambled on their own (class 29), seeds 1 and 2 differ by
    // 1.09e-3 and the medium of seed 3 by 2.61e-3 from the surface of seed 1; allow 3× the pair.
    // Another index (1.25) differs by 0.42.
    assert!(
        medium < 3.0 * noise,
        "surface vs medium {medium:.3e} against noise {noise:.3e}"
    );
    assert!(
        other > 3.0 * noise.max(medium),
        "another index differs by only {other:.3e} (noise {noise:.3e})"
    );
}

/// A collimated beam of radius `a` (flux 1, along +x) through a Luneburg lens (R = 1, at the
/// origin) onto the diffuse screen x = 2 of [`luneburg_beam`], `iterations` of `photons`,
/// seen from the side at 60° to the screen's normal over a wider field than the flux test's.
fn wide_luneburg_beam(a: f32, iterations: u32, photons: u32) -> String {
    luneburg_beam(&format!(
        "spp = {iterations}\nseed = 0\n[render.sppm]\nradius = 0.05\nphotons = {photons}"
    ))
    .replace("radius = 0.5\nflux", &format!("radius = {a}\nflux"))
    .replace("fov = 10.0", "fov = 26.0")
}

/// The irradiance of [`wide_luneburg_beam`] on the screen at distance ρ from the axis, from the
/// lens's closed form (docs/design.md §4.4): a ray at height b leaves the far pole (1, 0, 0)
/// along −x₀ = (√(1 − b²), −b), so it lands at ρ = D b/√(1 − b²) on the screen D = 1 beyond the
/// pole. Flux conservation between b and b + db, E ρ dρ = F b db with F = 1/(π a²) the beam's
/// irradiance, gives E(ρ) = F D²/(D² + ρ²)² for ρ < D a/√(1 − a²).
fn luneburg_screen_irradiance(a: f64, rho: f64) -> f64 {
    let f = 1.0 / (std::f64::consts::PI * a * a);
    f / (1.0 + rho * rho).powi(2)
}

/// Σ E dA over the pixels of [`wide_luneburg_beam`] whose footprints land on the screen where
/// rays of impact parameter b ∈ (0.4, 0.85) arrive (ρ from 0.44 to 1.61: the dim part of the
/// caustic) and whose view rays pass clear of the lens: SPPM's value (E = π L/ρ_d) and the
/// closed form's, over the same pixels.
fn dim_annulus_flux(
    film: &Film,
    camera: &metarender::render::camera::Camera,
    a: f64,
) -> (f64, f64) {
    let (w, h) = (film.width, film.height);
    let rho_of = |b: f64| b / (1.0 - b * b).sqrt();
    let (lo, hi) = (rho_of(0.4), rho_of(0.85));
    let corner = |x: f64, y: f64| {
        let r = camera.ray(glam::Vec2::new(
            (x / f64::from(w)) as f32,
            (y / f64::from(h)) as f32,
        ));
        let (o, d) = (r.origin.as_dvec3(), r.dir.as_dvec3().normalize());
        // clear of the lens's ball (with a margin)
        let b = o.dot(d);
        let clear = b * b - (o.length_squared() - 1.1 * 1.1) < 0.0 || b > 0.0;
        let t = (2.0 - o.x) / d.x;
        (o + d * t, clear)
    };
    let (mut sppm, mut exact) = (0.0, 0.0);
    for y in 0..h {
        for x in 0..w {
            let (fx, fy) = (f64::from(x), f64::from(y));
            let c = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)]
                .map(|(u, v)| corner(fx + u, fy + v));
            let (centre, clear) = corner(fx + 0.5, fy + 0.5);
            let rho = glam::DVec2::new(centre.y, centre.z).length();
            if !(clear && c.iter().all(|p| p.1) && rho > lo && rho < hi) {
                continue;
            }
            let q = c.map(|(p, _)| glam::DVec2::new(p.y, p.z));
            let area = 0.5
                * (q[0].perp_dot(q[1])
                    + q[1].perp_dot(q[2])
                    + q[2].perp_dot(q[3])
                    + q[3].perp_dot(q[0]))
                .abs();
            sppm += std::f64::consts::PI * f64::from(film.get(x, y).x) / 0.5 * area;
            exact += luneburg_screen_irradiance(a, rho) * area;
        }
    }
    (sppm, exact)
}

#[test]
fn sppm_matches_the_luneburg_closed_form_in_the_dim_annulus() {
    // Issue 21, class 29: with every iteration's photons drawn from one Sobol stream, the
    // iterations were correlated and E read 1–3 % low in the dim part of the caustic.
    let a = 0.9;
    let dir = Dir::new();
    let world = crate::common::world(&dir.write("s.toml", &wide_luneburg_beam(a as f32, 16, 8000)));
    let film = metarender::integrator::render(&world, 2).expect("render").0;
    let (sppm, exact) = dim_annulus_flux(&film, &world.scene.camera, a);
    let err = sppm / exact - 1.0;
    eprintln!("dim annulus: sppm {sppm:.5}, closed form {exact:.5}, relative {err:+.2e}");
    assert!(exact > 0.2, "the annulus holds {exact:.3} of the flux");
    assert!(err.abs() < 5e-3, "relative error {err:+.3e}");
}
