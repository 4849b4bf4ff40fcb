//! Textured OBJ scenes end to end: image textures under their texture coordinates, alpha
//! cut-outs on both back-ends, and the third-party assets of Debian's `assimp-testmodels`
//! (`scripts/test-assets.sh` unpacks them; with `METARENDER_REQUIRE_ASSETS` set their absence
//! fails the tests, else those tests print a note and pass).
//!
//! Tolerances: a pixel mean over M pixels within 5 standard errors plus the allowance stated
//! per test.

use std::path::{Path, PathBuf};

use metarender::accel::AccelKind;
use metarender::render::film::Film;
use metarender::render::material::Scattering;
use metarender::render::texture::ColorTexture;
use metarender::scene::{Purpose, SceneDesc};
use metarender::world::World;

use crate::common::Dir;

/// Writes an RGBA 8-bit PNG of `w`×`h` texels (row 0 at the top) to `path`.
pub(crate) fn png(path: &Path, w: u32, h: u32, texel: impl Fn(u32, u32) -> [u8; 4]) {
    let file = std::fs::File::create(path).unwrap();
    let mut enc = png::Encoder::new(std::io::BufWriter::new(file), w, h);
    enc.set_color(png::ColorType::Rgba);
    enc.set_depth(png::BitDepth::Eight);
    let data: Vec<u8> = (0..h)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .flat_map(|(x, y)| texel(x, y))
        .collect();
    enc.write_header().unwrap().write_image_data(&data).unwrap();
}

pub(crate) fn srgb(c: u8) -> f64 {
    let c = f64::from(c) / 255.0;
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// An OBJ quad `[x0, x1] × [z0, z1]` at height `y`, facing +y, with texture coordinates
/// (0, 0) at (x0, z1) and (1, 1) at (x1, z0), and `usemtl name`.
fn quad_obj(name: &str, y: f32, [x0, x1, z0, z1]: [f32; 4]) -> String {
    format!(
        "mtllib m.mtl\nv {x0} {y} {z1}\nv {x1} {y} {z1}\nv {x1} {y} {z0}\nv {x0} {y} {z0}\n\
         vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 1 0\nusemtl {name}\nf 1/1/1 2/2/1 3/3/1\nf 1/1/1 3/3/1 4/4/1\n"
    )
}

fn load(path: &Path) -> SceneDesc {
    metarender::scene::load(path, Purpose::Render).unwrap_or_else(|e| panic!("{e}"))
}

fn render(scene: SceneDesc, kind: AccelKind) -> Film {
    let world = World::build_with(scene, kind).unwrap_or_else(|e| panic!("{e}"));
    metarender::integrator::render(&world, 2).expect("render").0
}

fn mean_se(xs: &[f64]) -> (f64, f64) {
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / n;
    let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
    (mean, (var / n).sqrt())
}

/// A camera straight above the origin looking down (−y) at the square [−1, 1]² (`up` = −z, so
/// image x is world x and image y is world z).
const TOP_CAMERA: &str = "[camera]\neye = [0.0, 4.0, 0.0]\nlook_at = [0.0, 0.0, 0.0]\nup = [0.0, 0.0, -1.0]\nfov = 28.07\n";

#[test]
fn a_textured_quad_under_a_uniform_sky_shows_each_texel_as_its_albedo() {
    // A flat diffuse surface under uniform radiance L reflects ρL exactly; with an 8×8 map of
    // four 4×4 colour blocks, every pixel well inside a block shows that block's sRGB-decoded
    // colour (×`Kd` 0.5 on red) under L = 1.
    let blocks = [
        [230u8, 20, 20],
        [20, 200, 20],
        [20, 20, 180],
        [128, 128, 128],
    ];
    let dir = Dir::new();
    png(&dir.path("tex.png"), 8, 8, |x, y| {
        let b = blocks[(2 * (y / 4) + x / 4) as usize];
        [b[0], b[1], b[2], 255]
    });
    dir.write("m.mtl", "newmtl t\nKd 0.5 1 1\nmap_Kd tex.png\n");
    dir.write("q.obj", &quad_obj("t", 0.0, [-1.0, 1.0, -1.0, 1.0]));
    let scene = dir.write(
        "s.toml",
        &format!(
            "[render]\nwidth = 32\nheight = 32\nspp = 16\nintegrator = \"path\"\nmax_depth = 1\n\n{TOP_CAMERA}\n\
             [[lights]]\ntype = \"environment\"\nradiance = 1.0\n\n[[objects]]\ntype = \"mesh\"\nfile = \"q.obj\"\n"
        ),
    );
    let desc = load(&scene);
    assert!(desc.warnings.is_empty(), "{:?}", desc.warnings);
    assert!(
        desc.geometry.meshes[0].uvs.is_some(),
        "the textured mesh keeps its uvs"
    );
    let film = render(desc, AccelKind::Embree);
    // Image (x, y) ↔ world (x, z) over [−1, 1]²; uv (0, 0) at (x0, z1): texel row 0 (the top
    // of the image file) is at v = 1, i.e. z = −1, the top of the render.
    for (k, b) in blocks.iter().enumerate() {
        let (bx, by) = ((k % 2) as u32, (k / 2) as u32);
        let (mut r, mut g, mut bl) = (Vec::new(), Vec::new(), Vec::new());
        for y in 16 * by + 4..16 * by + 12 {
            for x in 16 * bx + 4..16 * bx + 12 {
                let p = film.get(x, y);
                r.push(f64::from(p.x));
                g.push(f64::from(p.y));
                bl.push(f64::from(p.z));
            }
        }
        let want = [0.5 * srgb(b[0]), srgb(b[1]), srgb(b[2])];
        for (c, xs) in [r, g, bl].iter().enumerate() {
            let (mean, se) = mean_se(xs);
            eprintln!(
                "block {k} channel {c}: {mean:.4} vs {:.4} ± {se:.4}",
                want[c]
            );
            assert!(
                (mean - want[c]).abs() < 5.0 * se + 0.01 * want[c] + 1e-3,
                "block {k} channel {c}: {mean} vs {} ± {se}",
                want[c]
            );
        }
    }
}

/// A floor lit by a point light, with a leaf quad above it: `leaf` is the OBJ of the leaf.
fn shadow_scene(dir: &Dir, leaf: &str) -> PathBuf {
    dir.write("leaf.obj", leaf);
    dir.write(
        "s.toml",
        &format!(
            "[render]\nwidth = 48\nheight = 48\nspp = 16\nintegrator = \"direct\"\nseed = 5\n\n{TOP_CAMERA}\n\
             [[materials]]\nname = \"floor\"\ntype = \"diffuse\"\nreflectance = 0.8\n\n\
             [[lights]]\ntype = \"point\"\nposition = [0.0, 3.0, 0.0]\nintensity = 9.0\n\n\
             [[objects]]\ntype = \"quad\"\ncorner = [-1.0, 0.0, 1.0]\nedge1 = [2.0, 0.0, 0.0]\nedge2 = [0.0, 0.0, -2.0]\nmaterial = \"floor\"\n\n\
             [[objects]]\ntype = \"mesh\"\nfile = \"leaf.obj\"\n"
        ),
    )
}

#[test]
fn the_shadow_of_a_cut_out_leaf_is_the_shadow_of_its_opaque_part_on_both_back_ends() {
    // The leaf's alpha map is opaque on its left half (u < 0.5) and a hole on the right: a
    // 64×1 map, so the bilinear ramp between them is one texel wide and symmetric about
    // u = 0.5. Its image (the leaf itself where it is opaque, the floor and the shadow) must
    // equal that of a leaf mesh cut to the left half, on Embree and obvhs.
    let cut = Dir::new();
    png(&cut.path("alpha.png"), 64, 1, |x, _| {
        let a = if x < 32 { 255 } else { 0 };
        [40, 160, 40, a]
    });
    cut.write(
        "m.mtl",
        "newmtl leaf\nKd 0.2 0.6 0.2\nmap_d -clamp on alpha.png\n",
    );
    let cut_scene = shadow_scene(&cut, &quad_obj("leaf", 1.0, [-0.5, 0.5, -0.5, 0.5]));
    let half = Dir::new();
    half.write("m.mtl", "newmtl leaf\nKd 0.2 0.6 0.2\n");
    let half_scene = shadow_scene(&half, &quad_obj("leaf", 1.0, [-0.5, 0.0, -0.5, 0.5]));
    let none = Dir::new();
    none.write("m.mtl", "newmtl leaf\nKd 0.2 0.6 0.2\n");
    let no_leaf = shadow_scene(&none, &quad_obj("leaf", 1.0, [3.0, 3.1, 3.0, 3.1]));

    let reference = render(load(&half_scene), AccelKind::Embree);
    let unshadowed = render(load(&no_leaf), AccelKind::Embree);
    let diff = |a: &Film, b: &Film| {
        let mut d = Vec::new();
        for y in 0..a.height {
            for x in 0..a.width {
                d.push(f64::from((a.get(x, y) - b.get(x, y)).abs().max_element()));
            }
        }
        d.iter().sum::<f64>() / d.len() as f64
    };
    let shadow = diff(&reference, &unshadowed);
    assert!(shadow > 0.02, "the leaf casts no shadow? mean |Δ| {shadow}");
    // Where the leaf or its shadow is (the reference differs from the unlit-by-leaf image),
    // the cut-out's pixels minus the cut mesh's: zero mean within 4 standard errors (the
    // stochastic alpha of the one-texel ramp at u = 0.5 makes single pixels differ).
    let region: Vec<(u32, u32)> = (0..reference.height)
        .flat_map(|y| (0..reference.width).map(move |x| (x, y)))
        .filter(|&(x, y)| {
            (reference.get(x, y) - unshadowed.get(x, y))
                .abs()
                .max_element()
                > 1e-4
        })
        .collect();
    for kind in [AccelKind::Embree, AccelKind::Obvhs] {
        let film = render(load(&cut_scene), kind);
        let d: Vec<f64> = region
            .iter()
            .map(|&(x, y)| f64::from((film.get(x, y) - reference.get(x, y)).element_sum()))
            .collect();
        let (mean, se) = mean_se(&d);
        let scale = region
            .iter()
            .map(|&(x, y)| f64::from(reference.get(x, y).element_sum()))
            .sum::<f64>()
            / region.len() as f64;
        eprintln!(
            "{kind:?}: cut-out − cut mesh over {} px: {mean:.6} ± {se:.6} (pixel mean {scale:.4}; mean |Δ| {:.5}, leaf vs none {shadow:.4})",
            region.len(),
            diff(&film, &reference)
        );
        assert!(
            region.len() > 300,
            "{} pixels of leaf and shadow",
            region.len()
        );
        assert!(
            mean.abs() < 4.0 * se + 1e-3 * scale,
            "{kind:?}: {mean} ± {se}"
        );
    }
}

/// The OBJ models of `assimp-testmodels`, or `None` (with a note) when they are not unpacked
/// and not required.
fn assimp_objs() -> Option<Vec<PathBuf>> {
    let root = crate::common::assimp_models()?;
    let mut out = Vec::new();
    let mut stack = vec![root];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x.eq_ignore_ascii_case("obj")) {
                out.push(p);
            }
        }
    }
    out.sort();
    Some(out)
}

/// A scene that places `obj` (absolute) under a sky, for `trace` (no camera needed).
fn scene_of(dir: &Dir, obj: &Path) -> PathBuf {
    dir.write(
        "s.toml",
        &format!(
            "[[lights]]\ntype = \"environment\"\nradiance = 1.0\n\n[[objects]]\ntype = \"mesh\"\nfile = {:?}\n",
            obj.display().to_string()
        ),
    )
}

#[test]
fn every_assimp_obj_loads_with_its_materials_or_fails_with_a_located_reason() {
    let Some(objs) = assimp_objs() else { return };
    let mut ok = 0;
    for obj in &objs {
        let dir = Dir::new();
        let scene = scene_of(&dir, obj);
        let result = std::panic::catch_unwind(|| metarender::scene::load(&scene, Purpose::Trace));
        let name = obj.file_name().unwrap().to_string_lossy().to_string();
        match result {
            Err(_) => panic!("{name}: the loader panicked"),
            Ok(Ok(desc)) => {
                ok += 1;
                eprintln!(
                    "{name}: ok ({} triangles, {} warnings)",
                    desc.geometry.unique_triangles(),
                    desc.warnings.len()
                );
                for w in &desc.warnings {
                    eprintln!("    warning: {w}");
                }
            }
            Ok(Err(e)) => {
                let m = e.to_string();
                eprintln!("{name}: {m}");
                // Located: the scene's `file` key, then the mesh or MTL file with its line or
                // a file-level reason.
                assert!(
                    m.contains(&name) || m.contains(".mtl"),
                    "{name}: unlocated: {m}"
                );
            }
        }
    }
    eprintln!("{ok} of {} OBJ files load", objs.len());
    // 18 of Debian 12's 25: the rest are points or lines only, empty, malformed on purpose
    // (`invalid/`), or assimp's number-parser test (`3.1+e2`).
    assert!(ok >= 18, "{ok} of {} load", objs.len());
}

#[test]
fn assimps_spider_renders_with_its_textures() {
    let Some(objs) = assimp_objs() else { return };
    let spider = objs
        .iter()
        .find(|p| p.ends_with("OBJ/spider.obj"))
        .expect("spider.obj in assimp-testmodels");
    let dir = Dir::new();
    dir.write(
        "s.toml",
        &format!(
            "[render]\nwidth = 64\nheight = 64\nspp = 4\nintegrator = \"path\"\nmax_depth = 2\n\n\
             [camera]\neye = [0.0, 60.0, 90.0]\nlook_at = [0.0, 5.0, 0.0]\nfov = 45.0\n\n\
             [[lights]]\ntype = \"environment\"\nradiance = 1.0\n\n\
             [[objects]]\ntype = \"mesh\"\nfile = {:?}\n",
            spider.display().to_string()
        ),
    );
    let desc = load(&dir.path("s.toml"));
    // The `.\name.jpg` paths resolve: no warning, and each of the four materials the spider
    // uses (of the five its MTL defines) reads its own image.
    assert!(desc.warnings.is_empty(), "{:?}", desc.warnings);
    let textured: Vec<_> = desc
        .materials
        .iter()
        .filter(|m| {
            matches!(
                &m.scattering,
                Scattering::Diffuse {
                    reflectance: ColorTexture::Image { .. }
                }
            )
        })
        .collect();
    assert_eq!(textured.len(), 4);
    assert!(
        desc.texture_bytes() > 50_000,
        "{} texture bytes",
        desc.texture_bytes()
    );
    // The same spider with each map replaced by its factor (`Kd`): the textures must show.
    let mut plain = load(&dir.path("s.toml"));
    for m in &mut plain.materials {
        if let Scattering::Diffuse { reflectance } = &mut m.scattering {
            if let ColorTexture::Image { scale, .. } = reflectance {
                *reflectance = ColorTexture::Constant(*scale);
            }
        }
    }
    let (a, b) = (
        render(desc, AccelKind::Embree),
        render(plain, AccelKind::Embree),
    );
    let (mut diff, mut covered) = (0.0f64, 0usize);
    for y in 0..a.height {
        for x in 0..a.width {
            let (p, q) = (a.get(x, y), b.get(x, y));
            if (q - glam::Vec3::ONE).abs().max_element() > 1e-3 {
                covered += 1;
                diff += f64::from((p - q).abs().max_element());
            }
        }
    }
    let mean = diff / covered.max(1) as f64;
    eprintln!("spider: {covered} pixels, mean |textured − untextured| {mean:.4}");
    assert!(covered > 200, "the spider covers {covered} pixels");
    assert!(mean > 0.05, "textures barely change the spider: {mean}");
}

#[test]
fn environment_maps_read_from_hdr_and_png_as_from_exr() {
    // A uniform 64×32 sky of radiance 0.5 written as Radiance HDR (RGBE 128 128 128 128 is
    // exactly 0.5) and as an sRGB PNG (188 → 0.5029): ∫ L dω = 4π L within the midpoint
    // rule's 0.2 %.
    let dir = Dir::new();
    let mut hdr = b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 32 +X 64\n".to_vec();
    hdr.extend(std::iter::repeat_n([128u8, 128, 128, 128], 64 * 32).flatten());
    std::fs::write(dir.path("sky.hdr"), hdr).unwrap();
    png(&dir.path("sky.png"), 64, 32, |_, _| [188, 188, 188, 255]);
    for (file, want) in [("sky.hdr", 0.5), ("sky.png", srgb(188))] {
        let scene = dir.write(
            "s.toml",
            &format!("[[lights]]\ntype = \"environment-map\"\nfile = \"{file}\"\n"),
        );
        let desc =
            metarender::scene::load(&scene, Purpose::Trace).unwrap_or_else(|e| panic!("{e}"));
        let metarender::render::light::Light::Map(map) = &desc.lights[0] else {
            panic!("{:?}", desc.lights[0])
        };
        let l = f64::from(map.integral().x) / (4.0 * std::f64::consts::PI);
        assert!(
            (l - want).abs() < 2e-3 * want,
            "{file}: mean radiance {l} vs {want}"
        );
    }
}
