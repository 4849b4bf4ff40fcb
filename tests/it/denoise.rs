//! `render --denoise`: Open Image Denoise on the final image, as an extra EXR layer and PNG.
//!
//! The oracle is a high-spp render of the same scene: the denoised image must be closer to it
//! than the noisy one by a stated factor (relMSE, Rousselle et al. 2011), and the noisy image
//! must be bit for bit the one a render without `--denoise` writes.

use std::io::Write;
use std::path::Path;

use metarender::render::denoise::{self, AVAILABLE, DenoiseError};
use metarender::render::film::Film;

use crate::common::{Dir, assert_error, exr_channel, metarender, repo};

/// The shipped scene, small: killeroo.toml at 64 × 64, on two threads (the renders are
/// deterministic whatever the count).
const SIZE: [&str; 6] = [
    "--set",
    "render.width=64",
    "--set",
    "render.height=64",
    "--threads",
    "2",
];

/// Renders scenes/killeroo.toml at `spp` into `dir/NAME.exr` with `extra` arguments.
fn render(dir: &Dir, name: &str, spp: u32, extra: &[&str]) {
    let scene = repo().join("scenes/killeroo.toml");
    let out = dir.path(&format!("{name}.exr"));
    let spp = spp.to_string();
    let mut args = vec![
        "render",
        scene.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--spp",
        spp.as_str(),
    ];
    args.extend(SIZE);
    args.extend(extra);
    let o = metarender(dir.path("").as_path(), &args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// The image's RGB channels (`prefix` "" or "denoised.") as one interleaved vector.
fn rgb(path: &Path, prefix: &str) -> Vec<f32> {
    let [r, g, b] = ["R", "G", "B"].map(|c| exr_channel(path, &format!("{prefix}{c}")));
    (0..r.len()).flat_map(|i| [r[i], g[i], b[i]]).collect()
}

/// Relative MSE against `reference`: mean of (x − r)² / (r² + 0.01) over the channels of the
/// pixels where `keep` (pixel index) holds.
fn rel_mse(x: &[f32], reference: &[f32], keep: impl Fn(usize) -> bool) -> f64 {
    assert_eq!(x.len(), reference.len());
    let (sum, n) = x
        .iter()
        .zip(reference)
        .enumerate()
        .filter(|(i, _)| keep(i / 3))
        .fold((0.0, 0), |(sum, n), (_, (&x, &r))| {
            let (x, r) = (f64::from(x), f64::from(r));
            (sum + (x - r).powi(2) / (r * r + 0.01), n + 1)
        });
    sum / f64::from(n)
}

/// Whether pixel `i` of the 64-wide `reference` is more than 3 pixels (Chebyshev) from any
/// pixel brighter than 100 (the directly seen light, radiance 2000; the room is below 1).
fn away_from_the_light(reference: &[f32], i: usize) -> bool {
    let (x, y) = ((i % 64) as i64, (i / 64) as i64);
    !reference.chunks_exact(3).enumerate().any(|(j, p)| {
        let (u, v) = ((j % 64) as i64, (j / 64) as i64);
        p.iter().any(|&c| c > 100.0) && (u - x).abs() <= 3 && (v - y).abs() <= 3
    })
}

/// Skips (out loud) a test that needs the library, in a build without it; a failure under
/// `METARENDER_REQUIRE_ASSETS` (the README's test command), as for the other optional assets.
fn library_or_skip(test: &str) -> bool {
    if AVAILABLE {
        return true;
    }
    assert!(
        std::env::var_os("METARENDER_REQUIRE_ASSETS").is_none(),
        "METARENDER_REQUIRE_ASSETS is set but this build lacks Open Image Denoise: run \
         scripts/setup.sh and build with --features denoise (scripts/test.sh does)"
    );
    // Straight to the process's stderr: `eprintln!` is captured and shown only on failure.
    let _ = writeln!(
        std::io::stderr(),
        "SKIPPED {test}: this build lacks Open Image Denoise (--features denoise)"
    );
    false
}

/// The denoised layer of killeroo.toml at 4 spp is finite, 64 × 64, and at least 2× closer
/// (relMSE) to a 256-spp reference than the 4-spp image is, away from the directly seen light
/// (measured 3.4×; next to the light, whose 2000 the filter spreads into a halo, it is worse
/// than the noisy image: docs/design.md); the 4-spp image itself is bit for bit that of a
/// render without `--denoise`, and the denoised PNG is beside it.
#[test]
fn denoise_lowers_the_error_against_a_reference() {
    if !library_or_skip("denoise_lowers_the_error_against_a_reference") {
        return;
    }
    let dir = Dir::new();
    render(&dir, "noisy", 4, &["--denoise"]);
    render(&dir, "plain", 4, &[]);
    render(&dir, "reference", 256, &[]);
    let (noisy_exr, reference_exr) = (dir.path("noisy.exr"), dir.path("reference.exr"));
    assert_eq!(
        dir.files(),
        [
            "noisy.denoised.png",
            "noisy.exr",
            "noisy.png",
            "plain.exr",
            "plain.png",
            "reference.exr",
            "reference.png"
        ]
    );

    let noisy = rgb(&noisy_exr, "");
    let denoised = rgb(&noisy_exr, "denoised.");
    let reference = rgb(&reference_exr, "");
    assert_eq!(denoised.len(), 64 * 64 * 3);
    assert!(denoised.iter().all(|x| x.is_finite() && *x >= 0.0));
    // Never in place of the unbiased image: the same bits as without --denoise.
    assert_eq!(noisy, rgb(&dir.path("plain.exr"), ""));
    assert_eq!(
        std::fs::read(dir.path("noisy.png")).unwrap(),
        std::fs::read(dir.path("plain.png")).unwrap()
    );

    let keep = |i| away_from_the_light(&reference, i);
    let (e_noisy, e_denoised) = (
        rel_mse(&noisy, &reference, keep),
        rel_mse(&denoised, &reference, keep),
    );
    let near = |i| !away_from_the_light(&reference, i);
    let _ = writeln!(
        std::io::stderr(),
        "denoise: relMSE against 256 spp away from the light: 4 spp {e_noisy:.5}, denoised \
         {e_denoised:.5} ({:.1}x lower); near it: 4 spp {:.5}, denoised {:.5}",
        e_noisy / e_denoised,
        rel_mse(&noisy, &reference, near),
        rel_mse(&denoised, &reference, near),
    );
    assert!(
        e_noisy >= 2.0 * e_denoised,
        "relMSE: noisy {e_noisy}, denoised {e_denoised}"
    );

    // The denoised PNG is a real preview of the denoised layer: same size, and not the
    // noisy PNG's bytes.
    let png = std::fs::read(dir.path("noisy.denoised.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    assert_eq!(
        png[16..24],
        [0, 0, 0, 64, 0, 0, 0, 64],
        "IHDR width, height"
    );
    assert_ne!(png, std::fs::read(dir.path("noisy.png")).unwrap());

    // OpenEXR's own tool reads the layer. CI installs it; elsewhere it may be missing.
    match std::process::Command::new("exrheader")
        .arg(&noisy_exr)
        .output()
    {
        Ok(o) => {
            assert!(
                o.status.success(),
                "exrheader: {}",
                String::from_utf8_lossy(&o.stderr)
            );
            let text = String::from_utf8_lossy(&o.stdout);
            for c in [
                "denoised.R",
                "denoised.G",
                "denoised.B",
                "albedo.R",
                "normal.X",
            ] {
                assert!(
                    text.contains(&format!("{c}, 32-bit floating-point")),
                    "{text}"
                );
            }
        }
        Err(e) if std::env::var_os("CI").is_some() => panic!("exrheader is required in CI: {e}"),
        Err(_) => eprintln!("exrheader not installed: skipped the OpenEXR check"),
    }
}

/// The guides are required: a film without the albedo or normal AOV is refused, named, in
/// every build (the check comes before the library).
#[test]
fn denoise_needs_both_guides() {
    let mut film = Film::new(4, 4);
    assert_eq!(
        denoise::denoise(&film),
        Err(DenoiseError::MissingGuide("albedo"))
    );
    film.albedo = Some(vec![glam::Vec3::ONE; 16]);
    assert_eq!(
        denoise::denoise(&film),
        Err(DenoiseError::MissingGuide("normal"))
    );
}

/// Without the library, `--denoise` is one clear line before anything is rendered or written;
/// with it, a name too long for the denoised PNG is refused likewise.
#[test]
fn denoise_refusals_are_one_line_and_write_nothing() {
    let dir = Dir::new();
    let scene = repo().join("scenes/killeroo.toml");
    let scene = scene.to_str().unwrap();
    if AVAILABLE {
        // 251 + ".exr" fits in 255 bytes; 251 + ".denoised.png" does not.
        let out = format!("{}.exr", "n".repeat(251));
        let o = metarender(
            dir.path("").as_path(),
            &["render", scene, "-o", &out, "--denoise"],
        );
        assert_error(&o, &[".denoised.png: the file name has 264 bytes"]);
    } else {
        let o = metarender(
            dir.path("").as_path(),
            &["render", scene, "-o", "x.exr", "--denoise"],
        );
        assert_error(
            &o,
            &[
                "--denoise needs Intel Open Image Denoise",
                "--features denoise",
            ],
        );
    }
    assert!(dir.files().is_empty(), "{:?}", dir.files());
}

/// A render without `--denoise` removes the `NAME.denoised.png` that an earlier render wrote
/// beside its pair (it showed the image being replaced), and keeps a file of that name that
/// no render wrote. Works without the library: the rendered PNG stands in for a denoised one
/// (both carry the settings chunk that marks a render's PNG).
#[test]
fn a_render_without_denoise_retires_a_stale_denoised_png() {
    let dir = Dir::new();
    render(&dir, "a", 1, &[]);
    std::fs::copy(dir.path("a.png"), dir.path("a.denoised.png")).unwrap();
    render(&dir, "a", 1, &[]);
    assert!(
        !dir.path("a.denoised.png").exists(),
        "the stale preview stayed"
    );
    // Files that are not a render's PNG stay, byte for byte: not a PNG, and a PNG with text
    // of another key.
    let mut foreign = Vec::new();
    let mut enc = png::Encoder::new(&mut foreign, 1, 1);
    enc.set_color(png::ColorType::Grayscale);
    enc.add_text_chunk("Software".into(), "another program".into())
        .unwrap();
    enc.write_header().unwrap().write_image_data(&[7]).unwrap();
    for mine in [b"mine".as_slice(), &foreign] {
        std::fs::write(dir.path("a.denoised.png"), mine).unwrap();
        render(&dir, "a", 1, &[]);
        assert_eq!(std::fs::read(dir.path("a.denoised.png")).unwrap(), mine);
    }
    let mut files = dir.files();
    files.sort();
    assert_eq!(files, ["a.denoised.png", "a.exr", "a.png"]);
}
