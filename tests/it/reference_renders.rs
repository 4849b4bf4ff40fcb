//! The importers against independent renderers of the same files: metarender's imports of
//! pbrt-v4 scenes against pbrt-v4's own renders (`tests/data/pbrt-references/`, by
//! `scripts/pbrt-references.sh`), and of Khronos glTF samples against Blender Cycles' renders
//! (`tests/data/gltf-references/`, by `scripts/gltf-references.sh`). The READMEs there name
//! the versions and the commands.
//!
//! pbrt-v4 renders spectrally and Cycles with its Principled BSDF; metarender renders in RGB
//! with its own BSDFs. So the images are compared in blocks, not pixels: each block's mean
//! (per channel) must equal the reference's within the import's noise (5 standard errors,
//! estimated from two renders of different seeds) plus an allowance, a stated fraction of the
//! reference, for what is modelled differently (named per scene below).

use std::path::Path;

use glam::Vec3;
use metarender::scene::cache::MeshCache;
use metarender::scene::overrides::Override;
use metarender::scene::{Purpose, SceneDesc};

use crate::common::{Dir, exr_channel, repo};

/// The references' resolution (square), as `scripts/pbrt-references.sh` renders them.
const RES: u32 = 128;

/// Blocks per side of the comparison grid.
const BLOCKS: u32 = 8;

/// An image as per-block channel means.
type Blocks = Vec<[f64; 3]>;

/// The block means of the reference image `path`.
fn reference_blocks(path: &Path) -> Blocks {
    let channels: Vec<Vec<f32>> = ["R", "G", "B"]
        .iter()
        .map(|c| exr_channel(path, c))
        .collect();
    assert_eq!(
        channels[0].len(),
        (RES * RES) as usize,
        "{}",
        path.display()
    );
    blocks(|x, y| {
        let i = (y * RES + x) as usize;
        Vec3::new(channels[0][i], channels[1][i], channels[2][i])
    })
}

/// Per-block channel means of the image `pixel(x, y)`.
fn blocks(pixel: impl Fn(u32, u32) -> Vec3) -> Blocks {
    let side = RES / BLOCKS;
    let mut out = vec![[0.0; 3]; (BLOCKS * BLOCKS) as usize];
    for y in 0..RES {
        for x in 0..RES {
            let p = pixel(x, y);
            let b = &mut out[((y / side) * BLOCKS + x / side) as usize];
            for (c, v) in b.iter_mut().zip(p.to_array()) {
                *c += f64::from(v) / f64::from(side * side);
            }
        }
    }
    out
}

/// metarender's render of the scene `path` (an imported file, or a TOML scene on one) rendered at the references' resolution with
/// `spp` samples per pixel and `seed`.
fn render(path: &Path, spp: u32, seed: u32) -> metarender::render::film::Film {
    let sets: Vec<Override> = [
        format!("render.width={RES}"),
        format!("render.height={RES}"),
        format!("render.spp={spp}"),
        format!("render.seed={seed}"),
    ]
    .iter()
    .map(|s| Override::parse(s).unwrap())
    .collect();
    let desc: SceneDesc =
        metarender::scene::load_with(path, Purpose::Render, &sets, &mut MeshCache::default())
            .unwrap_or_else(|e| panic!("{e}"))
            .0;
    let world = metarender::world::World::build(desc).unwrap();
    metarender::integrator::render(&world, 0).unwrap().0
}

/// How far a render may stand from its reference, beyond its noise, as fractions of the
/// reference block's mean over its channels (a colour model's error scales with the block's
/// brightness, not with a saturated colour's dark channel).
#[derive(Clone, Copy)]
struct Allowance {
    /// For every block but `few`.
    all: f64,
    /// For at most `few` blocks: what a stated difference of models costs where it shows.
    some: f64,
    few: usize,
}

impl Allowance {
    /// The same allowance everywhere.
    const fn everywhere(all: f64) -> Allowance {
        Allowance {
            all,
            some: all,
            few: 0,
        }
    }
}

/// The render of `path` against the reference image `reference`, at `spp` samples per pixel:
/// the channel means of every block, of two renders of different seeds, within 5 standard
/// errors plus the allowance × the reference block's mean over its channels, plus 1e-3 × the
/// image's mean (for blocks black in both). At most `allowance.few` blocks may use
/// `allowance.some` instead of `allowance.all`. The standard error is the pixels': each
/// pixel's variance estimated from its two renders, (a − b)²/2. Returns the ratio of the image
/// means (render over reference).
fn assert_matches(reference: &Path, path: &Path, spp: u32, allowance: Allowance) -> f64 {
    let name = reference.display();
    let want = reference_blocks(reference);
    let (a, b) = (render(path, spp, 1), render(path, spp, 2));
    let got = blocks(|x, y| 0.5 * (a.get(x, y) + b.get(x, y)));
    // Per block: the variance of the mean of a and b, Σ σ²/(2n²) with σ² = (a − b)²/2.
    let n = f64::from((RES / BLOCKS).pow(2));
    let var = blocks(|x, y| {
        let d = a.get(x, y) - b.get(x, y);
        d * d / 4.0 * (1.0 / n as f32)
    });
    let mean = |bs: &Blocks| bs.iter().flatten().sum::<f64>() / (bs.len() * 3) as f64;
    let floor = 1e-3 * mean(&want);
    let mut beyond = Vec::new();
    let mut worst: f64 = 0.0;
    for (i, ((w, g), v)) in want.iter().zip(&got).zip(&var).enumerate() {
        let luminance = w.iter().sum::<f64>() / 3.0;
        let at = (i as u32 % BLOCKS, i as u32 / BLOCKS);
        let mut outside = false;
        for c in 0..3 {
            let (d, noise) = ((g[c] - w[c]).abs(), 5.0 * v[c].sqrt() + floor);
            worst = worst.max((d - noise).max(0.0) / luminance.max(floor));
            assert!(
                d <= noise + allowance.some * luminance,
                "{name}: block {at:?} channel {c}: render {:.5} against the reference {:.5} \
                 (noise {noise:.5}, allowance {:.5})",
                g[c],
                w[c],
                allowance.some * luminance
            );
            outside |= d > noise + allowance.all * luminance;
        }
        if outside {
            beyond.push(at);
        }
    }
    assert!(
        beyond.len() <= allowance.few,
        "{name}: {} blocks beyond {} of the reference: {beyond:?}",
        beyond.len(),
        allowance.all
    );
    let ratio = mean(&got) / mean(&want);
    eprintln!(
        "{name}: image mean ratio {ratio:.4}; largest block difference beyond noise {worst:.4} \
         of its mean; beyond {}: {beyond:?}",
        allowance.all
    );
    ratio
}

/// pbrt-v4's reference `name` (`tests/data/pbrt-references/NAME.exr`) against the import of
/// the pbrt-v4 file `scene` of the test data; returns the ratio of the image means.
fn pbrt(name: &str, scene: &str, spp: u32, allowance: Allowance) -> f64 {
    let reference = repo().join(format!("tests/data/pbrt-references/{name}.exr"));
    let scene = repo().join("tests/data").join(scene);
    assert_matches(&reference, &scene, spp, allowance)
}

/// Cycles' reference `name` (`tests/data/gltf-references/NAME.exr`) against metarender's
/// render of the glTF sample `file` of `assimp-testmodels` as `scripts/gltf-references.sh`
/// sets it: a white sky of radiance 1, the import's own camera, at most 5 bounces. Returns
/// the ratio of the image means; `None` when the samples are absent and not required.
fn gltf(name: &str, file: &str, spp: u32, allowance: Allowance) -> Option<f64> {
    let sample = crate::common::assimp_models()?.join("glTF2").join(file);
    let dir = Dir::new();
    let scene = dir.write(
        "scene.toml",
        &format!(
            "base = {:?}\n[render]\nmax_depth = 5\n\n\
             [[lights]]\ntype = \"environment\"\nradiance = 1.0\n",
            sample.display().to_string()
        ),
    );
    let reference = repo().join(format!("tests/data/gltf-references/{name}.exr"));
    Some(assert_matches(&reference, &scene, spp, allowance))
}

#[test]
fn killeroo_simple_renders_as_pbrt_v4_renders_it() {
    let ratio = pbrt(
        "killeroo-simple",
        "pbrt-killeroos/killeroo-simple.pbrt",
        64,
        // The green Killeroo (coat roughness 0.15) is 10–15 % brighter here: pbrt-v4's
        // coateddiffuse is a random walk through a rough dielectric interface whose
        // single-scattering microfacet model loses energy on every pass; `coated-diffuse`
        // passes its light through by smooth Fresnel (docs/scene-format.md).
        Allowance {
            all: 0.02,
            some: 0.18,
            few: 6,
        },
    );
    assert!((ratio - 1.0).abs() < 0.01, "image mean ratio {ratio}");
}

#[test]
fn killeroo_gold_renders_as_pbrt_v4_renders_it() {
    let ratio = pbrt(
        "killeroo-gold",
        "pbrt-killeroos/killeroo-gold.pbrt",
        64,
        // The near-mirror Killeroo's highlights of the disk light are noisy in the reference
        // too (its noise is not in the estimate).
        Allowance {
            all: 0.03,
            some: 0.15,
            few: 6,
        },
    );
    assert!((ratio - 1.0).abs() < 0.01, "image mean ratio {ratio}");
}

#[test]
fn killeroo_coated_gold_renders_as_pbrt_v4_renders_it() {
    let ratio = pbrt(
        "killeroo-coated-gold",
        "pbrt-killeroos/killeroo-coated-gold.pbrt",
        64,
        // `coatedconductor` is imported as its conductor without the coat (a located
        // warning): the Killeroo's 29 blocks differ by up to 90 % (the coat's highlight, and
        // the energy pbrt-v4's rough interface loses), the rest of the scene within 5 %.
        Allowance {
            all: 0.05,
            some: 1.0,
            few: 32,
        },
    );
    // Without the coat the image is 9–11 % brighter than pbrt-v4's.
    assert!((ratio - 1.10).abs() < 0.03, "image mean ratio {ratio}");
}

#[test]
fn an_imagemap_renders_as_pbrt_v4_renders_it() {
    let ratio = pbrt(
        "imagemap",
        "pbrt/imagemap/imagemap.pbrt",
        16,
        Allowance::everywhere(0.02),
    );
    assert!((ratio - 1.0).abs() < 0.01, "image mean ratio {ratio}");
}

#[test]
fn box_textured_renders_as_cycles_renders_it() {
    let file = "BoxTextured-glTF/BoxTextured.gltf";
    if let Some(ratio) = gltf("box-textured", file, 32, Allowance::everywhere(0.02)) {
        assert!((ratio - 1.0).abs() < 0.01, "image mean ratio {ratio}");
    }
}

#[test]
fn two_cylinder_engine_renders_as_cycles_renders_it() {
    let file = "2CylinderEngine-glTF-Binary/2CylinderEngine.glb";
    // Cycles' Principled BSDF is not the `pbr` lobe (docs/scene-format.md): the engine's
    // shaded sides are 1–2 % brighter here.
    if let Some(ratio) = gltf("2-cylinder-engine", file, 32, Allowance::everywhere(0.03)) {
        assert!((ratio - 1.0).abs() < 0.01, "image mean ratio {ratio}");
    }
}
