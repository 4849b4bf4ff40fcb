//! Many lights (docs/design.md §3.7): the power-weighted alias table, triangle lights, and
//! emissive meshes lighting a scene as the equivalent quad light does, at a per-sample cost
//! that does not grow with the number of emitters.
//!
//! Statistical tolerances are 4 standard errors, each computed from the test's own samples.

use std::f64::consts::PI;
use std::path::Path;

use glam::{Vec2, Vec3};
use metarender::integrator::RenderStats;
use metarender::render::emission::SceneSphere;
use metarender::render::light::Light;
use metarender::render::light_sampler::LightSampler;
use metarender::render::sampling::uniform_sphere;

use crate::common::{Dir, Rng};

#[test]
fn alias_table_draws_items_in_proportion_to_their_weights() {
    let weights = [1.0f32, 2.0, 3.0, 0.0, 4.0];
    let sampler = LightSampler::new(&weights);
    let total: f32 = weights.iter().sum();
    let pmf_sum: f32 = (0..weights.len()).map(|k| sampler.pmf(k)).sum();
    assert!((pmf_sum - 1.0).abs() < 1e-6, "pmf sums to {pmf_sum}");
    let n = 1_000_000u32;
    let mut counts = [0u32; 5];
    // The remapped numbers of each item: uniform on [0, 1), so their mean is ½.
    let mut remapped = [0.0f64; 5];
    let mut rng = Rng(7);
    for _ in 0..n {
        let (k, pmf, u) = sampler.sample(rng.next_f64() as f32);
        assert_eq!(pmf, sampler.pmf(k));
        assert!((0.0..1.0).contains(&u), "{u}");
        counts[k] += 1;
        remapped[k] += f64::from(u);
    }
    assert_eq!(counts[3], 0, "a zero weight was drawn");
    for (k, &w) in weights.iter().enumerate() {
        let p = f64::from(w / total);
        assert!((f64::from(sampler.pmf(k)) - p).abs() < 1e-6);
        // Binomial: σ = √(n p (1 − p)).
        let sigma = (f64::from(n) * p * (1.0 - p)).sqrt();
        let dev = f64::from(counts[k]) - f64::from(n) * p;
        assert!(dev.abs() <= 4.0 * sigma, "item {k}: {dev} off, σ {sigma}");
        if counts[k] > 0 {
            // σ of a mean of uniforms: 1/√(12 m).
            let m = f64::from(counts[k]);
            let mean = remapped[k] / m;
            assert!(
                (mean - 0.5).abs() < 4.0 / (12.0 * m).sqrt(),
                "item {k}: {mean}"
            );
        }
    }
    // All weights zero: uniform.
    let uniform = LightSampler::new(&[0.0; 4]);
    assert!((0..4).all(|k| uniform.pmf(k) == 0.25));
}

/// A one-sided triangle facing −z, 1 above the origin, of area 2.
fn triangle(radiance: Vec3, two_sided: bool) -> Light {
    let vertices = [
        Vec3::new(-1.0, -1.0, 1.0),
        Vec3::new(0.0, 1.0, 1.0),
        Vec3::new(1.0, -1.0, 1.0),
    ];
    Light::Triangle {
        vertices,
        normal: -Vec3::Z,
        radiance,
        two_sided,
        texture: None,
    }
}

#[test]
fn triangle_light_pdf_integrates_to_one_and_samples_lie_on_the_triangle() {
    let light = triangle(Vec3::ONE, false);
    let p = Vec3::new(0.2, -0.1, 0.0);
    // ∫ pdf dω over the sphere = E[4π pdf(ω)] for uniform ω.
    let n = 1_000_000;
    let mut rng = Rng(3);
    let (mut sum, mut sum2) = (0.0f64, 0.0f64);
    for _ in 0..n {
        let u = Vec2::new(rng.next_f64() as f32, rng.next_f64() as f32);
        let x = 4.0 * PI * f64::from(light.pdf_li_straight(p, uniform_sphere(u)));
        sum += x;
        sum2 += x * x;
    }
    let mean = sum / f64::from(n);
    let se = ((sum2 / f64::from(n) - mean * mean) / f64::from(n)).sqrt();
    eprintln!("triangle light: ∫ pdf dω = {mean:.4} ± {se:.4}");
    assert!(se < 0.01, "standard error {se}");
    assert!((mean - 1.0).abs() < 4.0 * se, "{mean} ± {se}");
    // From behind, a one-sided triangle is never sampled and has no density.
    assert!(
        light
            .sample_li(Vec3::new(0.0, 0.0, 2.0), Vec2::splat(0.3))
            .is_none()
    );
    assert_eq!(
        light.pdf_li_straight(Vec3::new(0.0, 0.0, 2.0), -Vec3::Z),
        0.0
    );
    let Light::Triangle { vertices: v, .. } = light else {
        unreachable!()
    };
    for _ in 0..10_000 {
        let u = Vec2::new(rng.next_f64() as f32, rng.next_f64() as f32);
        let s = light.sample_li(p, u).expect("a sample");
        let q = p + s.distance * s.wi;
        // On the plane, and inside the edges (barycentric coordinates ≥ 0), to 1e-5.
        assert!((q.z - 1.0).abs() < 1e-5, "{q}");
        let area = |a: Vec3, b: Vec3, c: Vec3| (b - a).cross(c - a).z;
        let total = area(v[0], v[1], v[2]);
        for k in 0..3 {
            let b = area(q, v[(k + 1) % 3], v[(k + 2) % 3]) / total;
            assert!(b > -1e-5, "barycentric {b} of {q}");
        }
        let straight = light.pdf_li_straight(p, s.wi);
        assert!(
            (straight - s.pdf).abs() < 1e-3 * s.pdf,
            "{straight} vs {}",
            s.pdf
        );
    }
}

#[test]
fn triangle_light_power_is_pi_area_radiance_per_side_as_its_photons_carry() {
    let l = Vec3::new(1.0, 2.0, 3.0);
    let world = SceneSphere {
        center: Vec3::ZERO,
        radius: 5.0,
    };
    for (two_sided, sides) in [(false, 1.0), (true, 2.0)] {
        let light = triangle(l, two_sided);
        let want = l * std::f32::consts::PI * 2.0 * sides;
        let power = light.power(&world);
        assert!(
            (power - want.as_dvec3()).abs().max_element() < 1e-5,
            "{power} vs {want}"
        );
        let photon = light
            .sample_le(Vec2::new(0.3, 0.6), Vec2::new(0.7, 0.2), &world)
            .expect("a photon");
        assert!((photon.beta - want).abs().max_element() < 1e-5);
        assert!((photon.origin.z - 1.0).abs() < 1e-6);
    }
}

/// The square emitter of the lighting tests: 1 × 1 at height 2 over the floor, facing down
/// (edge1 × edge2 = −z).
const CORNER: [f64; 3] = [-0.5, -0.5, 2.0];
const EDGE1: [f64; 3] = [0.0, 1.0, 0.0];
const EDGE2: [f64; 3] = [1.0, 0.0, 0.0];

/// The emitter as an OBJ grid of `nx` × `ny` cells, two triangles each, wound as the quad
/// light's triangles (normal edge1 × edge2).
fn grid_obj(nx: usize, ny: usize) -> String {
    let at = |i: usize, j: usize| {
        let (s, t) = (i as f64 / nx as f64, j as f64 / ny as f64);
        (0..3)
            .map(|k| CORNER[k] + s * EDGE1[k] + t * EDGE2[k])
            .collect::<Vec<_>>()
    };
    let mut obj = String::new();
    for j in 0..=ny {
        for i in 0..=nx {
            let p = at(i, j);
            obj += &format!("v {} {} {}\n", p[0], p[1], p[2]);
        }
    }
    let v = |i: usize, j: usize| j * (nx + 1) + i + 1;
    for j in 0..ny {
        for i in 0..nx {
            let (a, b, c, d) = (v(i, j), v(i + 1, j), v(i + 1, j + 1), v(i, j + 1));
            obj += &format!("f {a} {b} {c}\nf {a} {c} {d}\n");
        }
    }
    obj
}

/// A diffuse floor seen from above at `spp`, lit by `light` (TOML tables).
fn floor_scene(spp: u32, light: &str) -> String {
    format!(
        r#"[render]
width = 32
height = 32
spp = {spp}
max_depth = 4
seed = 5
integrator = "path"

[camera]
eye = [0.0, 0.0, 5.0]
look_at = [0.0, 0.0, 0.0]
up = [0.0, 1.0, 0.0]
fov = 60.0

[[materials]]
name = "white"
type = "diffuse"
reflectance = 0.5

[[materials]]
name = "glow"
type = "emissive"
radiance = 5.0

[[objects]]
type = "quad"
corner = [-10.0, -10.0, 0.0]
edge1 = [20.0, 0.0, 0.0]
edge2 = [0.0, 20.0, 0.0]
material = "white"
{light}"#
    )
}

fn quad_light() -> String {
    format!(
        "[[lights]]\ntype = \"quad\"\ncorner = {CORNER:?}\nedge1 = {EDGE1:?}\nedge2 = {EDGE2:?}\n\
         radiance = 5.0\n"
    )
}

fn mesh_light(dir: &Dir, nx: usize, ny: usize) -> String {
    let name = format!("emitter-{nx}x{ny}.obj");
    dir.write(&name, &grid_obj(nx, ny));
    format!("[[objects]]\ntype = \"mesh\"\nfile = \"{name}\"\nmaterial = \"glow\"\n")
}

/// Renders the scene file `path` on two threads: its pixels' red channel and the stats.
fn render(path: &Path) -> (Vec<f64>, RenderStats, usize) {
    let world = crate::common::world(path);
    let lights = world.scene.lights.len();
    let (film, stats) = metarender::integrator::render(&world, 2).expect("render");
    (
        film.pixels.iter().map(|p| f64::from(p.x)).collect(),
        stats,
        lights,
    )
}

fn mean(xs: &[f64]) -> f64 {
    xs.iter().sum::<f64>() / xs.len() as f64
}

#[test]
fn an_emissive_mesh_lights_the_floor_as_the_equivalent_quad_light() {
    let dir = Dir::new();
    let spp = 64;
    let (quad, _, n) = render(&dir.write("quad.toml", &floor_scene(spp, &quad_light())));
    assert_eq!(n, 1);
    let (unlit, _, _) = render(&dir.write("unlit.toml", &floor_scene(spp, "")));
    let m_quad = mean(&quad);
    assert!(m_quad > 0.01, "quad light: mean {m_quad}");
    assert!(mean(&unlit) < 1e-3 * m_quad, "unlit: mean {}", mean(&unlit));
    // Two triangles (every light sampled), and 4 × 4 cells = 32 (one light by power).
    for (nx, ny, lights) in [(1, 1, 2), (4, 4, 32)] {
        let scene = floor_scene(spp, &mesh_light(&dir, nx, ny));
        let (mesh, _, n) = render(&dir.write(&format!("mesh-{nx}.toml"), &scene));
        assert_eq!(n, lights, "each triangle a light");
        // The noise of the difference of the means, from the pixels' differences.
        let d: Vec<f64> = mesh.iter().zip(&quad).map(|(a, b)| a - b).collect();
        let md = mean(&d);
        let var = d.iter().map(|x| (x - md).powi(2)).sum::<f64>() / (d.len() - 1) as f64;
        let se = (var / d.len() as f64).sqrt();
        let rel = md / m_quad;
        eprintln!(
            "{lights} emitting triangles vs quad light: mean {:.5} vs {m_quad:.5}, \
             difference {:+.2} % (standard error {:.2} %)",
            mean(&mesh),
            100.0 * rel,
            100.0 * se / m_quad
        );
        assert!(rel.abs() < 0.03, "{lights} triangles: {rel}");
    }
}

#[test]
fn a_hundred_thousand_emitters_cost_a_sample_what_a_hundred_do() {
    let dir = Dir::new();
    let mut per_sample = Vec::new();
    // 10 × 5 and 250 × 200 cells: 100 and 100 000 triangles over the same square.
    for (nx, ny) in [(10, 5), (250, 200)] {
        let scene = floor_scene(16, &mesh_light(&dir, nx, ny));
        let (pixels, stats, lights) = render(&dir.write(&format!("grid-{nx}.toml"), &scene));
        assert_eq!(lights, 2 * nx * ny);
        let m = mean(&pixels);
        assert!(m > 0.01, "{lights} emitters: mean {m}");
        let rays = stats.rays as f64 / stats.samples as f64;
        let micros = stats.time.as_secs_f64() * 1e6 / stats.samples as f64;
        eprintln!(
            "{lights} emitters: mean {m:.5}, {rays:.3} rays/sample, {micros:.2} µs/sample \
             (2 threads)"
        );
        per_sample.push(rays);
    }
    let ratio = per_sample[1] / per_sample[0];
    assert!((ratio - 1.0).abs() < 0.1, "rays per sample ratio {ratio}");
}

// ---- huge and tiny finite numbers (issue 21, class 2) -----------------------------------------

/// 2³² ≈ 4.3·10⁹: a power of two, so that a scene scaled by it has exactly scaled coordinates,
/// and with the lights below 2⁴⁰, the largest coordinate a scene may have.
const HUGE: f64 = (1u64 << 32) as f64;

/// A diffuse floor (reflectance 0.5, 2 × 2 around the origin) seen from above, lit by
/// `light`, every length multiplied by `s`: the camera, the floor and (through `light(s)`) the
/// light.
fn scaled_floor(s: f64, spp: u32, light: &str) -> String {
    let v = |x: [f64; 3]| format!("{:?}", x.map(|c| c * s));
    format!(
        "[render]\nwidth = 16\nheight = 16\nspp = {spp}\nmax_depth = 2\nseed = 3\n\n\
         [camera]\neye = {}\nlook_at = [0.0, 0.0, 0.0]\nup = [0.0, 1.0, 0.0]\nfov = 40.0\n\n\
         [[materials]]\nname = \"white\"\ntype = \"diffuse\"\nreflectance = 0.5\n\n\
         [[objects]]\ntype = \"quad\"\nmaterial = \"white\"\ncorner = {}\nedge1 = {}\n\
         edge2 = {}\n\n{light}",
        v([0.0, 0.0, 2.0]),
        v([-1.0, -1.0, 0.0]),
        v([2.0, 0.0, 0.0]),
        v([0.0, 2.0, 0.0]),
    )
}

/// A sphere light over the floor: radius `r`, its centre at height `h`, both times `s`.
fn sphere_light(s: f64, r: f64, h: f64, radiance: f64) -> String {
    format!(
        "[[lights]]\ntype = \"sphere\"\ncenter = [0.0, 0.0, {:?}]\nradius = {:?}\n\
         radiance = {radiance:?}\n",
        h * s,
        r * s
    )
}

/// A one-sided quad light facing down: `w` × `w` centred at height `h`, both times `s`.
fn quad_light_at(s: f64, w: f64, h: f64) -> String {
    format!(
        "[[lights]]\ntype = \"quad\"\ncorner = {:?}\nedge1 = {:?}\nedge2 = {:?}\nradiance = 5.0\n",
        [-0.5 * w * s, -0.5 * w * s, h * s],
        [0.0, w * s, 0.0],
        [w * s, 0.0, 0.0]
    )
}

/// Renders `text` as a scene: the red channel of its pixels.
fn render_text(dir: &Dir, name: &str, text: &str) -> Vec<f64> {
    render(&dir.write(name, text)).0
}

/// Mean and standard error of the pixel differences a − b.
fn difference(a: &[f64], b: &[f64]) -> (f64, f64) {
    let d: Vec<f64> = a.iter().zip(b).map(|(x, y)| x - y).collect();
    let m = mean(&d);
    let var = d.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (d.len() - 1) as f64;
    (m, (var / d.len() as f64).sqrt())
}

/// The error `metarender validate` prints for the scene `text`.
fn validate_error(dir: &Dir, text: &str) -> String {
    dir.write("bad.toml", text);
    let out = crate::common::metarender(&dir.path(""), &["validate", "bad.toml"]);
    assert_eq!(
        out.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// A sphere light subtending 10⁻⁴ rad (sin²θ = 10⁻⁸): its cos θmax rounds to 1 in f32, so the
/// cone it was sampled in had no width and its pdf was infinite, and the floor stayed black.
/// Independent value: a diffuse floor of reflectance ρ under a sphere of radiance L subtending
/// θ reflects ρ L sin²θ (E = π L sin²θ), here 1.0, less 3·10⁻³ at the image's corners, where
/// the light is farther and oblique.
#[test]
fn a_small_distant_sphere_light_gives_the_irradiance_of_its_solid_angle() {
    let dir = Dir::new();
    for s in [1.0, HUGE] {
        let text = scaled_floor(s, 4, &sphere_light(s, 0.01, 100.0, 2e8));
        let pixels = render_text(&dir, "small-sphere.toml", &text);
        let (lo, hi) = pixels
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), &x| (a.min(x), b.max(x)));
        eprintln!(
            "sphere light of 1e-4 rad, scale {s:e}: pixels in [{lo:.5}, {hi:.5}], want 1 − <3e-3"
        );
        assert!(lo > 0.995 && hi < 1.0005, "scale {s:e}: [{lo}, {hi}]");
    }
}

/// A sphere light subtending 30°, and its twin 2³² times as large in a scene 2³² times as
/// large, light the floor alike: same seed, so the difference is rounding, bounded by 0.5 % of
/// the mean (and by 4 standard errors of the pixel differences). Past the largest coordinate
/// (a radius of 10²⁰, whose square overflows f32, so that it lit nothing), the scene is refused
/// at the value at fault (here the centre, 3.9·10²⁰ away).
#[test]
fn a_sphere_light_of_radius_huge_lights_the_floor_as_its_small_twin_or_is_refused() {
    let dir = Dir::new();
    let h = 1.0 / 15f64.to_radians().sin();
    let small = render_text(
        &dir,
        "twin.toml",
        &scaled_floor(1.0, 16, &sphere_light(1.0, 1.0, h, 1.0)),
    );
    let big = render_text(
        &dir,
        "big.toml",
        &scaled_floor(HUGE, 16, &sphere_light(HUGE, 1.0, h, 1.0)),
    );
    let (d, se) = difference(&big, &small);
    let m = mean(&small);
    eprintln!(
        "30° sphere light ×2^32: mean {:.5} vs {m:.5}, difference {d:+.2e} (se {se:.1e})",
        mean(&big)
    );
    // ρ L sin²θ = 0.5 · sin²15° = 0.0335 straight below; less off axis.
    assert!(m > 0.02 && m < 0.0335, "{m}");
    assert!(
        d.abs() < 0.005 * m && d.abs() <= 4.0 * se + 1e-6 * m,
        "{d} ± {se}"
    );
    let s = 1e20;
    let err = validate_error(&dir, &scaled_floor(1.0, 1, &sphere_light(s, 1.0, h, 1.0)));
    assert!(
        err.contains("bad.toml:28:10: sphere light: center: 3.8637032e20 is beyond ±1.0995116e12"),
        "{err}"
    );
}

/// A quad light 2³² times as large and as far as its twin lights the floor alike (the same
/// tolerance); one of edge 10²⁰ (whose area overflowed f32: it lit nothing) is refused at the
/// edge.
#[test]
fn a_quad_light_of_huge_edges_lights_the_floor_as_its_small_twin_or_is_refused() {
    let dir = Dir::new();
    let small = render_text(
        &dir,
        "twin.toml",
        &scaled_floor(1.0, 16, &quad_light_at(1.0, 1.0, 2.0)),
    );
    let big = render_text(
        &dir,
        "big.toml",
        &scaled_floor(HUGE, 16, &quad_light_at(HUGE, 1.0, 2.0)),
    );
    let (d, se) = difference(&big, &small);
    let m = mean(&small);
    eprintln!(
        "quad light ×2^32: mean {:.5} vs {m:.5}, difference {d:+.2e} (se {se:.1e})",
        mean(&big)
    );
    assert!(m > 0.05, "{m}");
    assert!(
        d.abs() < 0.005 * m && d.abs() <= 4.0 * se + 1e-6 * m,
        "{d} ± {se}"
    );
    let err = validate_error(
        &dir,
        &scaled_floor(1.0, 1, &quad_light_at(1e20, 1.0, 2e-20)),
    );
    assert!(
        err.contains("bad.toml:28:10: quad light: corner: -5e19 is beyond ±1.0995116e12"),
        "{err}"
    );
}

/// A floor 2³² times as large, seen from 2³² times as far, is hit and lit as its twin; one
/// of 10²⁰ (which the back-ends missed, or panicked on) is refused at its edge, and a quad
/// whose f32 area overflowed is not called zero (class 27): the key at fault, with the cause.
#[test]
fn a_huge_floor_is_hit_or_refused_at_the_key_at_fault() {
    let dir = Dir::new();
    let sun = "[[lights]]\ntype = \"distant\"\ndirection = [0.0, 0.0, -1.0]\nirradiance = 3.0\n";
    for s in [1.0, HUGE] {
        let pixels = render_text(&dir, "floor.toml", &scaled_floor(s, 1, sun));
        // ρ E / π = 0.5 · 3 / π everywhere.
        let want = 1.5 / std::f64::consts::PI;
        assert!(
            pixels.iter().all(|p| (p / want - 1.0).abs() < 1e-4),
            "scale {s:e}: {pixels:?}"
        );
    }
    // The eye stays near: a camera past 2^40 is refused first (the next test).
    let far_floor =
        scaled_floor(1e20, 1, sun).replace("eye = [0.0, 0.0, 2e20]", "eye = [0.0, 0.0, 2.0]");
    let err = validate_error(&dir, &far_floor);
    assert!(
        err.contains("bad.toml:22:10: quad: corner: -1e20 is beyond"),
        "{err}"
    );
    let tilted = scaled_floor(1.0, 1, sun)
        .replace("edge1 = [2.0, 0.0, 0.0]", "edge1 = [1e10, 1e20, 0.0]")
        .replace("edge2 = [0.0, 2.0, 0.0]", "edge2 = [1e10, 1e20, 1.0]");
    let err = validate_error(&dir, &tilted);
    assert!(
        err.contains("bad.toml:23:9: quad: edge1: 1e20 is beyond"),
        "{err}"
    );
    assert!(!err.contains("zero area"), "{err}");
    // A mesh placed past the largest coordinate, at its transform.
    dir.write("tri.obj", "v -1 -1 0\nv 1 -1 0\nv 0 1 0\nf 1 2 3\n");
    let mesh = "[[objects]]\ntype = \"mesh\"\nfile = \"tri.obj\"\ntransform = [{ translate = [1e20, 0.0, 0.0] }]\n";
    let err = validate_error(&dir, &scaled_floor(1.0, 1, &format!("{sun}\n{mesh}")));
    assert!(
        err.contains("bad.toml:34:13: mesh: a vertex placed at 1e20 is beyond"),
        "{err}"
    );
    // Edges of 10⁻³⁰ are small, not parallel: the quad has an area (10⁻⁶⁰, in f64).
    let tiny = scaled_floor(1.0, 1, sun)
        .replace("edge1 = [2.0, 0.0, 0.0]", "edge1 = [1e-30, 0.0, 0.0]")
        .replace("edge2 = [0.0, 2.0, 0.0]", "edge2 = [0.0, 1e-30, 0.0]");
    dir.write("tiny.toml", &tiny);
    let out = crate::common::metarender(&dir.path(""), &["validate", "tiny.toml"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The camera's eye and a medium's bounding ball are coordinates the ray tracers carry in f32,
/// as geometry's are (class 2): past 2^40 a camera at 2·10²⁰ saw a black frame and a lens at
/// 10²⁰ was never met; they are refused at their table. Within it they render (the scaled
/// floor above puts the eye at 2^39).
#[test]
fn a_far_camera_and_a_far_medium_are_refused_at_their_table() {
    let dir = Dir::new();
    let sun = "[[lights]]\ntype = \"distant\"\ndirection = [0.0, 0.0, -1.0]\nirradiance = 3.0\n";
    let far_eye =
        scaled_floor(1.0, 1, sun).replace("eye = [0.0, 0.0, 2.0]", "eye = [0.0, 0.0, 2e20]");
    let err = validate_error(&dir, &far_eye);
    assert!(
        err.contains("bad.toml:8:1: camera: eye: 2e20 is beyond ±1.0995116e12 (2^40)"),
        "{err}"
    );
    let lens = |x: f64| {
        format!(
            "{}\n[[objects]]\ntype = \"medium\"\nmedium = \"luneburg\"\nradius = 0.5\ncenter = [{x:e}, 0.0, 0.0]\n",
            scaled_floor(1.0, 1, sun)
        )
    };
    let err = validate_error(&dir, &lens(1e20));
    assert!(
        err.contains(
            "bad.toml:31:1: medium: a corner of its bounding box: 1e20 is beyond ±1.0995116e12"
        ),
        "{err}"
    );
    dir.write("near.toml", &lens(1e11));
    let out = crate::common::metarender(&dir.path(""), &["validate", "near.toml"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

// ---- what the scene file multiplies, estimated before it is built (issue 21, class 16) --------

/// `instances` are counted against the memory limit before one placement is made: 64³ =
/// 262,144 copies need about 151 MB (576 B each), so under a 100 MB limit they are refused at
/// the `instances` key with the numbers; before, every copy was made and then the whole scene
/// was refused at `render.width` (with the documented maximum of 2²⁴ copies, after ~10 GB).
#[test]
fn instances_beyond_the_memory_are_refused_at_their_key_before_they_are_made() {
    let dir = Dir::new();
    dir.write("tri.obj", "v -1 -1 0\nv 1 -1 0\nv 0 1 0\nf 1 2 3\n");
    let scene = |n: u32| {
        format!(
            "[render]\nwidth = 8\nheight = 8\nspp = 1\n\n[camera]\neye = [0.0, 0.0, 3.0]\n\
             look_at = [0.0, 0.0, 0.0]\n\n[[objects]]\ntype = \"mesh\"\nfile = \"tri.obj\"\n\
             instances = {{ grid = [{n}, {n}, {n}], spacing = [3.0, 3.0, 3.0] }}\n"
        )
    };
    let run = |n: u32| {
        dir.write("s.toml", &scene(n));
        std::process::Command::new(env!("CARGO_BIN_EXE_metarender"))
            .current_dir(dir.path(""))
            .args(["validate", "s.toml"])
            .env("METARENDER_MEMORY_LIMIT", "100M")
            .output()
            .expect("run metarender")
    };
    let out = run(64);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains(
            "s.toml:13:13: instances: 262144 copies, about 151.0 MB of memory, more than the \
             104.9 MB available"
        ),
        "{stderr}"
    );
    // 16³ = 4096 copies (2.4 MB) are made.
    let out = run(16);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}
