//! Renderer physics and determinism, through the library (small images, few samples).
//!
//! Tolerances come from the data: a pixel mean over M pixels is compared with its expected
//! value within 5 standard errors (σ̂/√M, σ̂ the pixels' spread), plus a small allowance
//! stated per test.

use std::path::Path;

use metarender::render::film::Film;
use metarender::world::World;

use crate::common::Dir;

fn load(path: &Path) -> World {
    crate::common::world(path)
}

fn render(world: &World, threads: usize) -> Film {
    metarender::integrator::render(world, threads)
        .expect("render")
        .0
}

/// Mean and standard error of the mean of `xs`.
fn mean_se(xs: &[f64]) -> (f64, f64) {
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / n;
    let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
    (mean, (var / n).sqrt())
}

/// Whether pixel (x, y) of a w×h image from a camera at distance `dist` looking at the origin
/// with vertical fov `fov` sees a sphere of radius `r` at the origin over its whole footprint.
fn inside_sphere(x: u32, y: u32, w: u32, h: u32, fov: f32, dist: f32, r: f32) -> bool {
    let t = (0.5 * fov.to_radians()).tan();
    // The sphere's silhouette subtends asin(r/dist) from the eye; test the pixel's corners.
    let lim = (r / dist).asin().tan() * 0.97;
    [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)]
        .iter()
        .all(|(dx, dy)| {
            let ndc_x = (2.0 * (x as f32 + dx) / w as f32 - 1.0) * t * w as f32 / h as f32;
            let ndc_y = (1.0 - 2.0 * (y as f32 + dy) / h as f32) * t;
            (ndc_x * ndc_x + ndc_y * ndc_y).sqrt() < lim
        })
}

fn furnace_scene(dir: &Dir, integrator: &str, material: &str) -> std::path::PathBuf {
    dir.write(
        "furnace.toml",
        &format!(
            r#"
[render]
width = 32
height = 32
spp = 16
max_depth = 50
integrator = "{integrator}"
seed = 3

[camera]
eye = [0.0, 0.0, 4.0]
look_at = [0.0, 0.0, 0.0]
fov = 30.0

[[materials]]
name = "m"
{material}

[[lights]]
type = "environment"
radiance = 2.0

[[objects]]
type = "sphere"
center = [0.0, 0.0, 0.0]
radius = 1.0
material = "m"
"#
        ),
    )
}

/// Sphere pixels and background pixels (red channel).
fn split(film: &Film) -> (Vec<f64>, Vec<f64>) {
    let (mut inside, mut outside) = (Vec::new(), Vec::new());
    for y in 0..film.height {
        for x in 0..film.width {
            let v = f64::from(film.get(x, y).x);
            if inside_sphere(x, y, film.width, film.height, 30.0, 4.0, 1.0) {
                inside.push(v);
            } else if !inside_sphere(x, y, film.width, film.height, 30.0, 4.0, 1.3) {
                outside.push(v);
            }
        }
    }
    (inside, outside)
}

#[test]
fn white_furnace_diffuse_sphere_returns_albedo_times_environment() {
    // A convex diffuse object never sees itself: under uniform radiance L it reflects exactly
    // ρL. Every integrator, ρ = 0.5 and 0.9, L = 2; path and path-scalar with Russian roulette
    // from the first bounce (rr_depth 0) too.
    for (integrator, rr_depth) in [
        ("path", 5),
        ("path", 0),
        ("direct", 5),
        ("path-scalar", 5),
        ("path-scalar", 0),
    ] {
        for rho in [0.5, 0.9] {
            let dir = Dir::new();
            let path = furnace_scene(
                &dir,
                integrator,
                &format!("type = \"diffuse\"\nreflectance = {rho}"),
            );
            let mut world = load(&path);
            world.scene.settings.rr_depth = rr_depth;
            let film = render(&world, 2);
            let (inside, outside) = split(&film);
            assert!(inside.len() > 150, "{} sphere pixels", inside.len());
            let (mean, se) = mean_se(&inside);
            let want = rho * 2.0;
            eprintln!(
                "furnace {integrator} (rr_depth {rr_depth}) ρ={rho}: {mean:.5} vs {want} (σ_mean {se:.5}, {} px)",
                inside.len()
            );
            assert!(
                (mean - want).abs() < 5.0 * se + 2e-3 * want,
                "{integrator} ρ={rho}: {mean} vs {want} (σ_mean {se})"
            );
            assert!(outside.iter().all(|&v| (v - 2.0).abs() < 1e-6));
        }
    }
}

#[test]
fn glass_furnace_conserves_energy() {
    // Smooth glass absorbs nothing and, in a sphere, never traps light by total internal
    // reflection: under uniform radiance L every pixel sees L (up to paths cut at max_depth,
    // whose weight after 50 bounces is negligible).
    let dir = Dir::new();
    let path = furnace_scene(&dir, "path", "type = \"dielectric\"\neta = 1.5");
    let mut world = load(&path);
    world.scene.settings.spp = 64;
    let film = render(&world, 2);
    let (inside, _) = split(&film);
    let (mean, se) = mean_se(&inside);
    eprintln!(
        "glass furnace: {mean:.5} vs 2 (σ_mean {se:.5}, {} px)",
        inside.len()
    );
    assert!(
        (mean - 2.0).abs() < 5.0 * se + 4e-3,
        "glass: {mean} vs 2 (σ_mean {se})"
    );
}

const PLANE: &str = r#"
[camera]
eye = [0.0, 0.0, 5.0]
look_at = [0.0, 0.0, 0.0]
up = [0.0, 1.0, 0.0]
fov = 60.0

[[materials]]
name = "white"
type = "diffuse"
reflectance = 0.5

[[objects]]
type = "quad"
corner = [-10.0, -10.0, 0.0]
edge1 = [20.0, 0.0, 0.0]
edge2 = [0.0, 20.0, 0.0]
material = "white"
"#;

#[test]
fn diffuse_plane_under_point_light_matches_inverse_square_cosine_law() {
    // L = ρ/π · E with E = I cosθ / d², averaged over each pixel's footprint (8×8 grid).
    let dir = Dir::new();
    let (w, h, i_light, height, rho) = (48u32, 48u32, 10.0f64, 2.0f64, 0.5f64);
    let path = dir.write(
        "plane.toml",
        &format!(
            "[render]\nwidth = {w}\nheight = {h}\nspp = 64\nintegrator = \"direct\"\n{PLANE}\n\
             [[lights]]\ntype = \"point\"\nposition = [0.0, 0.0, {height}]\nintensity = {i_light}\n"
        ),
    );
    let film = render(&load(&path), 2);
    let t = (30f64).to_radians().tan();
    let mut worst = 0.0f64;
    for y in (0..h).step_by(3) {
        for x in (0..w).step_by(3) {
            let mut want = 0.0;
            for k in 0..64 {
                let (sx, sy) = ((k % 8) as f64 + 0.5, (k / 8) as f64 + 0.5);
                let nx = (2.0 * (f64::from(x) + sx / 8.0) / f64::from(w) - 1.0) * t;
                let ny = (1.0 - 2.0 * (f64::from(y) + sy / 8.0) / f64::from(h)) * t;
                // The ray from (0, 0, 5) along (nx, ny, −1) meets z = 0 at 5·(nx, ny).
                let (px, py) = (5.0 * nx, 5.0 * ny);
                let d2 = px * px + py * py + height * height;
                let cos = height / d2.sqrt();
                want += rho / std::f64::consts::PI * i_light * cos / d2 / 64.0;
            }
            let got = f64::from(film.get(x, y).x);
            worst = worst.max((got - want).abs() / want);
        }
    }
    eprintln!("point light: worst relative error {worst:.2e}");
    // Only the pixel-filter integration differs (stratified 64 samples vs an 8×8 grid).
    assert!(worst < 5e-3, "worst relative error {worst}");
}

#[test]
fn direct_and_path_agree_without_indirect_light() {
    // A plane under a downward quad light: the plane cannot see itself and the light's back
    // is dark, so all light is direct. The light whole, and cut into 10 strips: more lights
    // than `path` samples all of, so that each bounce chooses one (direct samples each).
    for strips in [1, 10] {
        path_equals_direct_under(strips);
    }
}

fn path_equals_direct_under(strips: u32) {
    let dir = Dir::new();
    let width = 2.0 / f64::from(strips);
    let lights: String = (0..strips)
        .map(|k| {
            let x0 = -1.0 + width * f64::from(k);
            format!(
                "[[lights]]\ntype = \"quad\"\ncorner = [{x0}, -1.0, 2.0]\nedge1 = [0.0, 2.0, 0.0]\n\
                 edge2 = [{width}, 0.0, 0.0]\nradiance = 5.0\n"
            )
        })
        .collect();
    // Different seeds, so the two estimates are independent.
    let scene = |integrator: &str| {
        let seed = if integrator == "path" { 11 } else { 12 };
        dir.write(
            &format!("{integrator}.toml"),
            &format!(
                "[render]\nwidth = 24\nheight = 24\nspp = 32\nmax_depth = 8\nseed = {seed}\nintegrator = \"{integrator}\"\n{PLANE}\n{lights}"
            ),
        )
    };
    let fp = render(&load(&scene("path")), 2);
    let fd = render(&load(&scene("direct")), 2);
    let (mut dsum, mut var) = (0.0f64, 0.0f64);
    let n = fp.pixels.len() as f64;
    let diffs: Vec<f64> = fp
        .pixels
        .iter()
        .zip(&fd.pixels)
        .map(|(p, d)| f64::from(p.x - d.x))
        .collect();
    for d in &diffs {
        dsum += d;
    }
    let mean = dsum / n;
    for d in &diffs {
        var += (d - mean).powi(2) / (n - 1.0);
    }
    let total: f64 = fd.pixels.iter().map(|p| f64::from(p.x)).sum::<f64>() / n;
    assert!(total > 0.05, "scene too dark: {total}");
    let se = (var / n).sqrt();
    eprintln!("{strips} lights: path − direct: {mean:.2e} ± {se:.2e} (mean radiance {total:.4})");
    assert!(
        mean.abs() < 5.0 * se + 1e-4 * total,
        "{strips} lights: path − direct = {mean} ± {se}"
    );
}

#[test]
fn same_seed_gives_bit_identical_images_at_one_and_two_threads() {
    let mut world = load(&crate::common::repo().join("scenes/killeroo.toml"));
    world.scene.settings.width = 40;
    world.scene.settings.height = 40;
    world.scene.settings.spp = 4;
    let a = render(&world, 1);
    let b = render(&world, 2);
    assert!(
        a.pixels
            .iter()
            .zip(&b.pixels)
            .all(|(p, q)| p.to_array().map(f32::to_bits) == q.to_array().map(f32::to_bits)),
        "images differ"
    );
    assert!(a.pixels.iter().any(|p| p.x > 0.0));
    // And another seed gives another image.
    world.scene.settings.seed += 1;
    assert_ne!(render(&world, 2).pixels, a.pixels);
}

#[test]
fn aovs_are_written_to_the_exr() {
    let dir = Dir::new();
    let path = furnace_scene(&dir, "path", "type = \"diffuse\"\nreflectance = 0.5");
    let text = std::fs::read_to_string(&path)
        .unwrap()
        .replace(
            "seed = 3",
            "seed = 3\naovs = [\"albedo\", \"normal\", \"depth\"]\nspp = 1",
        )
        .replace("spp = 16\n", "");
    std::fs::write(&path, text).unwrap();
    let out = crate::common::metarender(&dir.path(""), &["render", "furnace.toml", "-o", "f.exr"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let image = exr::prelude::read_all_flat_layers_from_file(dir.path("f.exr")).unwrap();
    let names: Vec<String> = image.layer_data[0]
        .channel_data
        .list
        .iter()
        .map(|c| c.name.to_string())
        .collect();
    for want in [
        "R", "G", "B", "albedo.R", "albedo.G", "albedo.B", "normal.X", "normal.Y", "normal.Z", "Z",
    ] {
        assert!(
            names.iter().any(|n| n == want),
            "{want} missing from {names:?}"
        );
    }
    assert!(dir.path("f.png").exists());
}

/// The AOVs' values, not only their names: a camera at distance 2 from the plane z = 0 with a
/// 40° field of view sees x ∈ [−0.728, 0.728]; a quad covers x < −0.2 (columns 0 to 4 of 16
/// wholly, column 5 in part). Where it is hit: the albedo is its reflectance, the normal its
/// own (−z) turned to face the camera (+z), the depth the distance along the view axis, 2.
/// Where nothing is hit: zeros.
#[test]
fn aov_values_are_the_first_hits_albedo_normal_and_depth() {
    let dir = Dir::new();
    dir.write(
        "aov.toml",
        "[render]\nwidth = 16\nheight = 16\nspp = 4\naovs = [\"albedo\", \"normal\", \"depth\"]\n\n\
         [camera]\neye = [0.0, 0.0, 2.0]\nlook_at = [0.0, 0.0, 0.0]\nfov = 40.0\n\n\
         [[materials]]\nname = \"m\"\ntype = \"diffuse\"\nreflectance = [0.2, 0.4, 0.6]\n\n\
         [[lights]]\ntype = \"point\"\nposition = [0.0, 0.0, 2.0]\nintensity = 4.0\n\n\
         [[objects]]\ntype = \"quad\"\ncorner = [-1.0, -1.0, 0.0]\nedge1 = [0.0, 2.0, 0.0]\n\
         edge2 = [0.8, 0.0, 0.0]\nmaterial = \"m\"\n",
    );
    let out = crate::common::metarender(&dir.path(""), &["render", "aov.toml", "-o", "a.exr"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let exr = dir.path("a.exr");
    let channel = |name: &str| crate::common::exr_channel(&exr, name);
    let channels = [
        ("albedo.R", 0.2, 0.0),
        ("albedo.G", 0.4, 0.0),
        ("albedo.B", 0.6, 0.0),
        ("normal.X", 0.0, 0.0),
        ("normal.Y", 0.0, 0.0),
        ("normal.Z", 1.0, 0.0),
        ("Z", 2.0, 0.0),
    ];
    for (name, hit, miss) in channels {
        let values = channel(name);
        assert_eq!(values.len(), 256, "{name}");
        for (i, v) in values.iter().enumerate() {
            let want = match i % 16 {
                0..=4 => hit,
                5 => continue,
                _ => miss,
            };
            assert!(
                (v - want).abs() < 1e-5,
                "{name} at column {}, row {}: {v}, want {want}",
                i % 16,
                i / 16
            );
        }
    }
}

#[test]
fn camera_packets_give_the_image_of_rays_traced_alone() {
    // The tiles trace their camera rays as packets, with or without media (the cloak here:
    // a packet's ray that meets it is carried on from its hit). Every pixel must equal the
    // mean of `li` on each camera ray traced alone, bit for bit, in both scenes.
    use glam::{DVec3, Vec2};
    use metarender::accel::Accel;
    use metarender::geometry::Target;
    use metarender::integrator::radiance;
    use metarender::render::sampler::Sampler;
    for scene in ["scenes/killeroo.toml", "scenes/killeroo-cloak.toml"] {
        let mut world = load(&crate::common::repo().join(scene));
        let s = &mut world.scene.settings;
        (s.width, s.height, s.spp) = (20, 16, 3);
        let film = render(&world, 2);
        let s = &world.scene.settings;
        let size = Vec2::new(s.width as f32, s.height as f32);
        assert!(world.scene.camera.is_pinhole());
        let mut into_media = 0;
        for y in 0..s.height {
            for x in 0..s.width {
                let mut sum = DVec3::ZERO;
                let pattern = Sampler::film_pattern(s.seed, x, y, s.spp);
                for i in 0..s.spp {
                    let mut sampler = Sampler::new(s.seed, x, y, i);
                    let film_pos =
                        (Vec2::new(x as f32, y as f32) + sampler.film_2d(&pattern)) / size;
                    let ray = world.scene.camera.ray_lens(film_pos, Vec2::splat(0.5));
                    let r = radiance::li(&world, s.integrator, s.max_depth, ray, &mut sampler)
                        .expect("li");
                    sum += r.l.as_dvec3();
                    let first = world.accel.intersect(&ray).expect("intersect");
                    into_media += usize::from(first.is_some_and(|h| h.target == Target::Custom));
                }
                let want = (sum / f64::from(s.spp)).as_vec3();
                assert_eq!(film.get(x, y), want, "{scene}: pixel ({x}, {y})");
            }
        }
        // The cloak covers part of the image: some packets' rays were carried through it.
        assert_eq!(
            into_media > 0,
            world.has_media(),
            "{scene}: {into_media} camera rays meet a medium"
        );
    }
}

#[test]
fn the_shadow_ray_media_test_never_misses_a_medium_ball() {
    // `MediaIndex::segment_may_meet` decides in f32 whether a shadow ray must be transported: it
    // may say yes too often, never no for a segment within a medium's bounding ball (f64
    // distance). Segments from random points towards random targets around the cloak, some
    // grazing its ball, some stopping short of it.
    use glam::DVec3;
    use metarender::geometry::Ray;
    let world = load(&crate::common::repo().join("scenes/killeroo-cloak.toml"));
    let (c, r) = world.scene.media[0].bounding_ball();
    let mut state = 0x1234_5678_u64;
    let mut unit = move || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let (mut inside, mut said_no_far) = (0, 0);
    for _ in 0..20_000 {
        let o = c + DVec3::new(unit() - 0.5, unit() - 0.5, unit() - 0.5) * 20.0 * r;
        // A target at 0.9–1.1 radii from the centre (about half the segments graze the ball),
        // or a hair inside it, where the segment stops (f32 rounding decides those).
        let dir = DVec3::new(unit() - 0.5, unit() - 0.5, unit() - 0.5).normalize();
        let hair = unit() < 0.5;
        let k = if hair {
            1.0 - 1e-6 * unit()
        } else {
            0.9 + 0.2 * unit()
        };
        let target = c + dir * r * k;
        let d = (target - o).as_vec3().normalize();
        let reach = if hair { 1.0 } else { 0.5 + unit() };
        let t_max = ((target - o).length() * reach) as f32;
        let ray = Ray::new(o.as_vec3(), d).segment(0.0, t_max);
        // The exact distance from the centre to the f32 segment, in f64.
        let (o64, d64) = (ray.origin.as_dvec3(), ray.dir.as_dvec3());
        let t = ((c - o64).dot(d64) / d64.length_squared()).clamp(0.0, f64::from(t_max));
        let dist = (o64 + d64 * t).distance(c);
        let may = world.media.segment_may_meet(&ray);
        if dist <= r {
            inside += 1;
            assert!(
                may,
                "a segment {dist} from the centre of a ball of radius {r}: {ray:?}"
            );
        } else if dist > 1.01 * r && !may {
            said_no_far += 1;
        }
    }
    assert!(inside > 2000, "{inside} segments met the ball");
    assert!(
        said_no_far > 2000,
        "{said_no_far} far segments were let through as plain rays"
    );
}
