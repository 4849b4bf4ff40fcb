//! What real pbrt-v4 scenes put on surfaces besides a material (`src/scene/pbrt/to_scene/
//! surface.rs`, `src/scene/surface_maps.rs`): a shape's `alpha` (constant or a float image
//! texture, read by pbrt-v4's channel rule), a material's `displacement` (a bump map in world
//! units) and the disk's texture coordinates, each against a closed form.

use glam::{Vec2, Vec3};
use metarender::render::bump::Tangents;
use metarender::render::texture::TexCoord;

use crate::common::{Dir, repo};
use crate::pbrt::{load, region_mean, render};

/// A 48×48 view, 16 samples per pixel, one bounce, under a uniform sky of radiance 1: a
/// surface nothing occludes shows its reflectance, the sky behind a hole 1.
const VIEW: &str = "LookAt 0 0 5  0 0 0  0 1 0\nCamera \"perspective\" \"float fov\" 20\n\
    Film \"rgb\" \"integer xresolution\" 48 \"integer yresolution\" 48\n\
    Sampler \"halton\" \"integer pixelsamples\" 16\nIntegrator \"path\" \"integer maxdepth\" 1\n\
    WorldBegin\nLightSource \"infinite\" \"rgb L\" [1 1 1]\n";

/// The quad that fills the view (pbrt's uv 0..1 over it).
const QUAD: &str = "\"point3 P\" [ -1 -1 0  1 -1 0  1 1 0  -1 1 0 ] \
    \"point2 uv\" [ 0 0  1 0  1 1  0 1 ] \"integer indices\" [ 0 1 2  0 2 3 ]";

/// Writes an 8-bit PNG of `kind` (`w` × `h`, rows from the top) with `texel` per pixel.
fn png(path: &std::path::Path, kind: png::ColorType, w: u32, texels: &[&[u8]]) {
    let file = std::fs::File::create(path).unwrap();
    let h = (texels.len() as u32) / w;
    let mut enc = png::Encoder::new(std::io::BufWriter::new(file), w, h);
    enc.set_color(kind);
    enc.set_depth(png::BitDepth::Eight);
    let data: Vec<u8> = texels.iter().flat_map(|t| t.iter().copied()).collect();
    enc.write_header().unwrap().write_image_data(&data).unwrap();
}

/// 4×4 texels in 2×2 blocks: `on` top-left and bottom-right, `off` elsewhere.
fn checker<'a>(on: &'a [u8], off: &'a [u8]) -> Vec<&'a [u8]> {
    (0..16)
        .map(|i| {
            let (x, y) = (i % 4, i / 4);
            if (x < 2) == (y < 2) { on } else { off }
        })
        .collect()
}

/// The shading normal at each of `uvs` on the view's quad whose material is what `material`
/// (pbrt directives, a `Material` last) defines, imported with no warning: the normal map of
/// the import's material `#0` in the quad's frame (n = z, ∂p/∂u = 2x, ∂p/∂v = 2y).
fn quad_shading_normals(dir: &Dir, material: &str, uvs: &[Vec2]) -> Vec<Vec3> {
    let path = dir.write(
        "scene.pbrt",
        &format!("{VIEW}{material}\nShape \"trianglemesh\" {QUAD}\n"),
    );
    let t = metarender::scene::pbrt::translate(&path).unwrap();
    assert!(t.warnings.is_empty(), "{:?}", t.warnings);
    let desc = load(&path, &[]);
    let i = desc.material_names.iter().position(|n| n == "#0").unwrap();
    let map = desc.materials[i].normal_map.as_ref().expect("a normal map");
    let frame = Tangents {
        ns: Vec3::Z,
        dpdu: 2.0 * Vec3::X,
        dpdv: 2.0 * Vec3::Y,
    };
    uvs.iter()
        .map(|&uv| map.shading_normal(&frame, &TexCoord { uv, footprint: 0.0 }))
        .collect()
}

#[test]
fn shape_alpha_is_a_stochastic_cut_out_read_as_pbrt_reads_a_float_image() {
    // A quad of reflectance 0.2 over the sky: where alpha is a, a pixel is a·0.2 + (1 − a)·1
    // (pbrt-v4 keeps a hit with probability a; 0 is a hole).
    let dir = Dir::new();
    let grey = dir.path("grey.png");
    png(&grey, png::ColorType::Grayscale, 4, &checker(&[255], &[0]));
    let rgba = dir.path("rgba.png");
    png(
        &rgba,
        png::ColorType::Rgba,
        4,
        &checker(&[255, 255, 255, 255], &[255, 255, 255, 0]),
    );
    let red = dir.path("red.png");
    png(&red, png::ColorType::Rgb, 1, &[&[255, 0, 0]]);
    let scene = |textures: &str, alpha: &str| {
        let text = format!(
            "{VIEW}{textures}\nMaterial \"diffuse\" \"rgb reflectance\" [0.2 0.2 0.2]\n\
             Shape \"trianglemesh\" {alpha} {QUAD}\n"
        );
        let path = dir.write("scene.pbrt", &text);
        let desc = load(&path, &[]);
        assert!(desc.warnings.is_empty(), "{:?}", desc.warnings);
        render(desc)
    };
    let seen = |a: f64| a * 0.2 + (1.0 - a);
    // Constant alpha: the whole quad's mean; 36,864 samples make its noise 0.002.
    let all = 6..=41;
    for a in [0.25, 1.0] {
        let film = scene("", &format!("\"float alpha\" {a}"));
        let got = region_mean(&film, all.clone(), all.clone());
        assert!(
            (got - seen(a)).abs() < 0.01,
            "alpha {a}: {got} vs {}",
            seen(a)
        );
    }
    // Images: a grey one is read as it is (sRGB 0 and 255: 0 and 1), an RGBA one by its
    // alpha (its colour, white, would be opaque), an RGB one by the mean of R, G and B (red:
    // 1/3; its red channel would be 1, its luminance 0.21).
    let (near, far) = (6..=13, 34..=41);
    for (file, extra) in [(&grey, ""), (&rgba, "")] {
        let film = scene(
            &format!(
                "Texture \"mask\" \"float\" \"imagemap\" \"string filename\" {:?}{extra}",
                file.display().to_string()
            ),
            "\"texture alpha\" \"mask\"",
        );
        // The image's top-left block shows at the film's top right (pbrt's camera, right =
        // −x here, and its v up): opaque there and at the bottom left.
        for (xs, ys, a, which) in [
            (&far, &near, 1.0, "top right"),
            (&near, &near, 0.0, "top left"),
            (&far, &far, 0.0, "bottom right"),
            (&near, &far, 1.0, "bottom left"),
        ] {
            let got = region_mean(&film, xs.clone(), ys.clone());
            assert!(
                (got - seen(a)).abs() < 0.01,
                "{}: {which}: {got} vs {}",
                file.display(),
                seen(a)
            );
        }
    }
    let film = scene(
        &format!(
            "Texture \"mask\" \"float\" \"imagemap\" \"string filename\" {:?} \"string encoding\" \"linear\"",
            red.display().to_string()
        ),
        "\"texture alpha\" \"mask\"",
    );
    let got = region_mean(&film, all.clone(), all.clone());
    assert!((got - seen(1.0 / 3.0)).abs() < 0.01, "{got}");
}

#[test]
fn a_displacement_ramp_tilts_the_shading_normal_by_its_slope_in_world_units() {
    // A 4×1 ramp (linear 0, 1/3, 2/3, 1 at texel centres: dh/du = 4/3 between them) × scale
    // 1.5 on a quad 2 wide per unit of u: the displacement d rises 2 world units per unit of
    // u, so the displaced surface's ∂p/∂u = (2, 0, 0) + 2·n, and the normal leans 45°
    // towards −u (pbrt-v4's BumpMap; MTL's texel-length unit would make it atan(1/2)).
    let dir = Dir::new();
    let ramp = dir.path("ramp.png");
    png(
        &ramp,
        png::ColorType::Grayscale,
        4,
        &[&[0], &[85], &[170], &[255]],
    );
    let material = format!(
        "Texture \"ramp\" \"float\" \"imagemap\" \"string filename\" {:?} \
         \"string encoding\" \"linear\" \"float scale\" 1.5\n\
         Material \"diffuse\" \"texture displacement\" \"ramp\"",
        ramp.display().to_string()
    );
    let us = [0.4, 0.45];
    let uvs = us.map(|u| Vec2::new(u, 0.5));
    for (u, n) in us.iter().zip(quad_shading_normals(&dir, &material, &uvs)) {
        let want = Vec3::new(-1.0, 0.0, 1.0).normalize();
        assert!(n.angle_between(want) < 1e-3, "u {u}: {n} vs {want}");
    }
}

#[test]
fn a_disk_has_pbrts_texture_coordinates() {
    // tests/data/pbrt/imagemap's quadrants.png (2×2 blocks, sRGB 255 top-left, 188 top-right,
    // 128 bottom-left, 64 bottom-right) on a disk of radius 1 facing the camera: u = φ/2π
    // puts the image's left half on the upper half disk (φ near 90°), its right half on the
    // lower; v = 1 − r its bottom (v < ½) on the outer ring, its top on the inner disk.
    let dir = Dir::new();
    let image = repo().join("tests/data/pbrt/imagemap/quadrants.png");
    let text = format!(
        "{VIEW}Texture \"q\" \"spectrum\" \"imagemap\" \"string filename\" {:?}\n\
         Material \"diffuse\" \"texture reflectance\" \"q\"\nShape \"disk\" \"float radius\" 1\n",
        image.display().to_string()
    );
    let film = render(load(&dir.write("scene.pbrt", &text), &[]));
    // Pixel rows are y = (23.5 − row)/27.2 (fov 20° at distance 5); columns 22..=25 are
    // |x| < 0.06, within 20° of the vertical at r > 0.16.
    let cols = 22..=25;
    for (rows, byte, which) in [
        (2..=5, 128, "upper outer ring (r 0.68..0.79)"),
        (15..=19, 255, "upper inner disk (r 0.17..0.31)"),
        (28..=32, 188, "lower inner disk"),
        (42..=45, 64, "lower outer ring"),
    ] {
        let want = crate::textures::srgb(byte);
        let got = region_mean(&film, cols.clone(), rows);
        assert!(
            (got - want).abs() < 0.02 * want + 2e-3,
            "{which}: {got} vs {want}"
        );
    }
}

#[test]
fn a_mix_material_is_its_second_material_with_probability_amount() {
    // Two diffuse materials, 0.2 and 0.8, mixed with amount a on the quad under the sky:
    // pbrt-v4 chooses the second at a hit with probability a, so the mean is
    // (1 − a)·0.2 + a·0.8 (36,864 samples: noise 0.003); the likelier material alone, the
    // old approximation, is 0.2 at a = 0.25.
    let dir = Dir::new();
    for a in [0.25, 0.6] {
        let text = format!(
            "{VIEW}MakeNamedMaterial \"dark\" \"string type\" \"diffuse\" \"rgb reflectance\" [0.2 0.2 0.2]\n\
             MakeNamedMaterial \"light\" \"string type\" \"diffuse\" \"rgb reflectance\" [0.8 0.8 0.8]\n\
             Material \"mix\" \"string materials\" [\"dark\" \"light\"] \"float amount\" {a}\n\
             Shape \"trianglemesh\" {QUAD}\n"
        );
        let desc = load(&dir.write("scene.pbrt", &text), &[]);
        assert!(desc.warnings.is_empty(), "{:?}", desc.warnings);
        let film = render(desc);
        let want = (1.0 - a) * 0.2 + a * 0.8;
        let got = region_mean(&film, 6..=41, 6..=41);
        assert!((got - want).abs() < 0.015, "amount {a}: {got} vs {want}");
    }
}

#[test]
fn a_thindielectric_pane_passes_what_its_two_faces_do_not_reflect() {
    // A pane of η = 1.5 in front of a white emitter, nothing else lit: at (near) normal
    // incidence each face reflects R = ((η − 1)/(η + 1))² = 0.04, and the sheet with its
    // inter-reflections R' = 2R/(1 + R); the camera sees the emitter through it at 1 − R'
    // (0.9231). Solid glass, the old approximation, lets 1 − R = 0.96 in and none out.
    let dir = Dir::new();
    let text = "LookAt 0 0 5  0 0 0  0 1 0\nCamera \"perspective\" \"float fov\" 20\n\
        Film \"rgb\" \"integer xresolution\" 48 \"integer yresolution\" 48\n\
        Sampler \"halton\" \"integer pixelsamples\" 4\nIntegrator \"path\" \"integer maxdepth\" 3\n\
        WorldBegin\n\
        AttributeBegin\nAreaLightSource \"diffuse\" \"rgb L\" [1 1 1] \"bool twosided\" true\n\
        Shape \"trianglemesh\" \"point3 P\" [ -3 -3 -1  3 -3 -1  3 3 -1  -3 3 -1 ] \
        \"integer indices\" [ 0 1 2  0 2 3 ]\nAttributeEnd\n\
        Material \"thindielectric\" \"float eta\" 1.5\n";
    let desc = load(
        &dir.write(
            "scene.pbrt",
            &format!("{text}Shape \"trianglemesh\" {QUAD}\n"),
        ),
        &[],
    );
    assert!(desc.warnings.is_empty(), "{:?}", desc.warnings);
    let r = 0.04;
    let want = 1.0 - 2.0 * r / (1.0 + r);
    let got = region_mean(&render(desc), 10..=37, 10..=37);
    assert!((got - want).abs() < 2e-3, "{got} vs {want}");
}

#[test]
fn a_normalmap_tilts_the_shading_normal_in_pbrts_texture_coordinates() {
    // A 1×2 normal map, linear: the top texel (191, 128, 238) encodes (0.5, 0, 0.866), 30°
    // towards ∂p/∂u; the bottom one (64, 128, 238) 30° away from it. pbrt-v4 looks the map up
    // at (u, 1 − v), so v = 0.75 reads the top texel and v = 0.25 the bottom one (with v read
    // as the image's rows, they swap).
    let dir = Dir::new();
    let map = dir.path("normals.png");
    png(
        &map,
        png::ColorType::Rgb,
        1,
        &[&[191, 128, 238], &[64, 128, 238]],
    );
    let material = format!(
        "Material \"diffuse\" \"string normalmap\" {:?}",
        map.display().to_string()
    );
    let cases = [(0.75, 1.0), (0.25, -1.0)];
    let uvs = cases.map(|(v, _)| Vec2::new(0.5, v));
    for ((v, sign), n) in cases
        .iter()
        .zip(quad_shading_normals(&dir, &material, &uvs))
    {
        let want = Vec3::new(sign * 0.5, 0.0, 0.75f32.sqrt());
        assert!(n.angle_between(want) < 0.01, "v {v}: {n} vs {want}");
    }
    // A missing image is one located warning and no map.
    let text = format!("{VIEW}Material \"diffuse\" \"string normalmap\" \"gone.png\"\n");
    let t = metarender::scene::pbrt::translate(&dir.write("gone.pbrt", &text)).unwrap();
    assert_eq!(t.warnings.len(), 1, "{:?}", t.warnings);
    assert!(
        t.warnings[0].contains("gone.pbrt:8:20: normalmap: image")
            && t.warnings[0].ends_with("gone.png not found: skipped"),
        "{:?}",
        t.warnings
    );
}
