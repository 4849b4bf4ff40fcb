//! Decoding real files written into a temporary directory, and the cache over them.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::{Vec2, Vec4};
use metarender_texture::{
    Encoding, SampleFormat, TextureCache, TextureError, TextureKey, Wrap, decode,
    encoding::SRGB_TABLE,
};

/// The 4x4 RGBA8 test image: texel (x, y), y from the top, is
/// (17 x + 3 y, 40 y + 5, 255 - 16 x - y, 60 x + 20 y + 15).
fn texels_4x4() -> Vec<u8> {
    let mut raw = Vec::new();
    for y in 0..4u8 {
        for x in 0..4u8 {
            raw.extend([
                17 * x + 3 * y,
                40 * y + 5,
                255 - 16 * x - y,
                60 * x + 20 * y + 15,
            ]);
        }
    }
    raw
}

fn write_png(path: &Path, width: u32, height: u32, raw: &[u8], colour: image::ExtendedColorType) {
    image::save_buffer_with_format(path, raw, width, height, colour, image::ImageFormat::Png)
        .unwrap();
}

/// The (u, v) of the centre of texel (x, y), y from the top.
fn centre(x: u32, y: u32, w: u32, h: u32) -> Vec2 {
    Vec2::new(
        (x as f32 + 0.5) / w as f32,
        1.0 - (y as f32 + 0.5) / h as f32,
    )
}

fn srgb(b: u8) -> f32 {
    let c = f64::from(b) / 255.0;
    (if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }) as f32
}

/// A 4x4 RGBA PNG decoded as sRGB returns every texel through `lookup` at level 0 (colour
/// sRGB-decoded, alpha linear) within 1e-6; decoded as linear, `b / 255`. Memory is one byte
/// per sample over the 3 levels: (16 + 4 + 1) x 4.
#[test]
fn png_rgba_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("a.png");
    let raw = texels_4x4();
    write_png(&path, 4, 4, &raw, image::ExtendedColorType::Rgba8);
    let t = decode(&path, Encoding::Srgb, Wrap::Repeat).unwrap();
    assert_eq!(
        (t.width(), t.height(), t.levels(), t.channels()),
        (4, 4, 3, 4)
    );
    assert!(t.has_alpha());
    assert_eq!(t.sample_format(), SampleFormat::Srgb8);
    assert_eq!(t.bytes(), (16 + 4 + 1) * 4);
    let linear = decode(&path, Encoding::Linear, Wrap::Repeat).unwrap();
    assert_eq!(linear.sample_format(), SampleFormat::Linear8);
    for y in 0..4 {
        for x in 0..4 {
            let b = &raw[(y * 4 + x) as usize * 4..][..4];
            let want = Vec4::new(srgb(b[0]), srgb(b[1]), srgb(b[2]), f32::from(b[3]) / 255.0);
            let got = t.lookup(centre(x, y, 4, 4), 0.0);
            assert!(
                (got - want).abs().max_element() < 1e-6,
                "({x}, {y}): {got} vs {want}"
            );
            let want = Vec4::from_array(std::array::from_fn(|c| f32::from(b[c]) / 255.0));
            let got = linear.lookup(centre(x, y, 4, 4), 1.0 / 8.0);
            assert!(
                (got - want).abs().max_element() < 1e-6,
                "linear ({x}, {y}): {got} vs {want}"
            );
        }
    }
}

/// Grey and grey + alpha PNGs stay 1 and 2 bytes a texel and read (g, g, g, a); RGB stays 3.
#[test]
fn png_grey_and_rgb_layouts() {
    let dir = tempfile::tempdir().unwrap();
    let grey = dir.path().join("g.png");
    write_png(
        &grey,
        2,
        2,
        &[0, 128, 255, 10],
        image::ExtendedColorType::L8,
    );
    let t = decode(&grey, Encoding::Linear, Wrap::Clamp).unwrap();
    assert_eq!((t.channels(), t.bytes(), t.has_alpha()), (1, 4 + 1, false));
    let v = t.texel(0, 1, 0);
    assert!(
        (v - Vec4::new(128.0 / 255.0, 128.0 / 255.0, 128.0 / 255.0, 1.0))
            .abs()
            .max_element()
            < 1e-6
    );
    let grey_alpha = dir.path().join("ga.png");
    write_png(&grey_alpha, 1, 1, &[128, 51], image::ExtendedColorType::La8);
    let t = decode(&grey_alpha, Encoding::Srgb, Wrap::Clamp).unwrap();
    assert_eq!((t.channels(), t.bytes(), t.has_alpha()), (2, 2, true));
    let g = SRGB_TABLE[128];
    assert!(
        (t.texel(0, 0, 0) - Vec4::new(g, g, g, 0.2))
            .abs()
            .max_element()
            < 1e-6
    );
    let rgb = dir.path().join("rgb.png");
    write_png(
        &rgb,
        2,
        1,
        &[255, 0, 10, 0, 128, 255],
        image::ExtendedColorType::Rgb8,
    );
    let t = decode(&rgb, Encoding::Srgb, Wrap::Clamp).unwrap();
    assert_eq!(
        (t.channels(), t.bytes(), t.has_alpha()),
        (3, (2 + 1) * 3, false)
    );
    assert!(
        (t.texel(0, 1, 0) - Vec4::new(0.0, SRGB_TABLE[128], 1.0, 1.0))
            .abs()
            .max_element()
            < 1e-6
    );
}

/// A 16-bit PNG is stored as f32, sRGB decoded exactly.
#[test]
fn png_16_bit_is_float() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("w.png");
    let words: [u16; 3] = [0, 32768, 65535];
    let raw: Vec<u8> = words.iter().flat_map(|w| w.to_ne_bytes()).collect();
    write_png(&path, 1, 1, &raw, image::ExtendedColorType::Rgb16);
    let t = decode(&path, Encoding::Srgb, Wrap::Repeat).unwrap();
    assert_eq!(
        (t.sample_format(), t.channels(), t.bytes()),
        (SampleFormat::Float32, 3, 12)
    );
    let mid = ((32768.0 / 65535.0 + 0.055) / 1.055f64).powf(2.4) as f32;
    assert!(
        (t.texel(0, 0, 0) - Vec4::new(0.0, mid, 1.0, 1.0))
            .abs()
            .max_element()
            < 1e-6
    );
}

/// An sRGB 2x2 black/white checkerboard's level 1 is the LINEAR average 0.5 (within the
/// 8-bit re-encoding's 0.005), not the sRGB-space average (0.216).
#[test]
fn srgb_levels_filter_in_linear_space() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("c.png");
    write_png(&path, 2, 2, &[0, 255, 255, 0], image::ExtendedColorType::L8);
    let t = decode(&path, Encoding::Srgb, Wrap::Repeat).unwrap();
    let v = t.lookup(Vec2::new(0.3, 0.6), 1.0);
    assert!((v.x - 0.5).abs() < 0.005, "{v}");
}

/// EXR round trip: RGBA f32 samples come back exactly, whatever the encoding asked; an RGB
/// file reads alpha 1 and has no alpha.
#[test]
fn exr_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    let rgba = dir.path().join("a.exr");
    let value = |x: usize, y: usize| {
        (
            x as f32 * 0.25,
            y as f32 * 2.5,
            -0.125,
            0.5 + 0.1 * x as f32,
        )
    };
    exr::prelude::write_rgba_file(&rgba, 3, 2, value).unwrap();
    let t = decode(&rgba, Encoding::Srgb, Wrap::Repeat).unwrap();
    assert_eq!(
        (t.width(), t.height(), t.levels(), t.channels()),
        (3, 2, 2, 4)
    );
    assert!(t.has_alpha());
    assert_eq!(t.sample_format(), SampleFormat::Float32);
    assert_eq!(t.bytes(), (6 + 1) * 4 * 4);
    for y in 0..2 {
        for x in 0..3 {
            let (r, g, b, a) = value(x, y);
            assert_eq!(
                t.texel(0, x as i64, y as i64),
                Vec4::new(r, g, b, a),
                "({x}, {y})"
            );
        }
    }
    let rgb = dir.path().join("b.exr");
    exr::prelude::write_rgb_file(&rgb, 2, 2, |x, y| (x as f32, y as f32, 4.0f32)).unwrap();
    let t = decode(&rgb, Encoding::Linear, Wrap::Repeat).unwrap();
    assert!(!t.has_alpha());
    assert_eq!(t.channels(), 3);
    assert_eq!(t.texel(0, 1, 0), Vec4::new(1.0, 0.0, 4.0, 1.0));
    assert_eq!(t.texel(1, 0, 0), Vec4::new(0.5, 0.5, 4.0, 1.0));
}

/// A Radiance HDR file (written by `image`) is linear f32 RGB whatever the encoding.
#[test]
fn hdr_is_linear() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("sky.hdr");
    let img = image::Rgb32FImage::from_raw(2, 1, vec![0.5, 2.0, 8.0, 1.0, 1.0, 1.0]).unwrap();
    image::DynamicImage::ImageRgb32F(img)
        .save_with_format(&path, image::ImageFormat::Hdr)
        .unwrap();
    let t = decode(&path, Encoding::Srgb, Wrap::Repeat).unwrap();
    assert_eq!(
        (t.sample_format(), t.channels()),
        (SampleFormat::Float32, 3)
    );
    // RGBE keeps 8 bits of mantissa: within 1 %.
    let v = t.texel(0, 0, 0);
    assert!(
        (v - Vec4::new(0.5, 2.0, 8.0, 1.0)).abs().max_element() < 0.01 * 8.0,
        "{v}"
    );
    assert!((v.y - 2.0).abs() < 0.02, "{v}");
}

/// Failures are errors naming the path, one line each.
#[test]
fn errors_name_the_path() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("tex/brick.png");
    let e = decode(&missing, Encoding::Srgb, Wrap::Repeat).unwrap_err();
    assert_eq!(
        e.to_string(),
        format!("{}: no such file", missing.display())
    );
    assert_eq!(e.path(), missing);

    let garbage = dir.path().join("a.png");
    std::fs::write(&garbage, b"this is not a png at all").unwrap();
    let e = decode(&garbage, Encoding::Srgb, Wrap::Repeat).unwrap_err();
    assert!(
        e.to_string()
            .starts_with(&format!("{}: ", garbage.display())),
        "{e}"
    );
    assert!(!e.to_string().contains('\n'));

    let unknown = dir.path().join("a.xyz");
    std::fs::write(&unknown, b"???").unwrap();
    let e = decode(&unknown, Encoding::Srgb, Wrap::Repeat).unwrap_err();
    assert_eq!(
        e.to_string(),
        format!(
            "{}: not a supported image (unknown format)",
            unknown.display()
        )
    );

    // A real PNG cut short.
    let full = dir.path().join("full.png");
    write_png(&full, 4, 4, &texels_4x4(), image::ExtendedColorType::Rgba8);
    let bytes = std::fs::read(&full).unwrap();
    let cut = dir.path().join("cut.png");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let e = decode(&cut, Encoding::Srgb, Wrap::Repeat).unwrap_err();
    assert!(matches!(e, TextureError::Corrupt { .. }), "{e}");

    let bad_exr = dir.path().join("bad.exr");
    std::fs::write(&bad_exr, [0x76, 0x2f, 0x31, 0x01, 2, 0, 0, 0, 1]).unwrap();
    let e = decode(&bad_exr, Encoding::Linear, Wrap::Repeat).unwrap_err();
    assert!(
        e.to_string()
            .starts_with(&format!("{}: ", bad_exr.display())),
        "{e}"
    );

    let directory = dir.path().join("d.png");
    std::fs::create_dir(&directory).unwrap();
    let e = decode(&directory, Encoding::Linear, Wrap::Repeat).unwrap_err();
    assert!(matches!(e, TextureError::Unreadable { .. }), "{e}");
}

/// A BMP header of the given size and no pixel data.
fn bmp_header(width: i32, height: i32) -> Vec<u8> {
    let mut b = Vec::new();
    b.extend(b"BM");
    b.extend(1000u32.to_le_bytes()); // file size (unchecked)
    b.extend([0; 4]);
    b.extend(54u32.to_le_bytes()); // pixel data offset
    b.extend(40u32.to_le_bytes()); // BITMAPINFOHEADER
    b.extend(width.to_le_bytes());
    b.extend(height.to_le_bytes());
    b.extend(1u16.to_le_bytes()); // planes
    b.extend(24u16.to_le_bytes()); // bits per pixel
    b.extend([0; 24]); // no compression, sizes and palette unset
    b
}

/// Over 32768 texels a side is refused from the header, before any allocation; so is a
/// zero-size image.
#[test]
fn too_large_and_zero_size_are_errors() {
    let dir = tempfile::tempdir().unwrap();
    let large = dir.path().join("large.bmp");
    std::fs::write(&large, bmp_header(40_000, 2)).unwrap();
    let e = decode(&large, Encoding::Srgb, Wrap::Repeat).unwrap_err();
    assert_eq!(
        e,
        TextureError::TooLarge {
            path: large.clone(),
            width: 40_000,
            height: 2
        }
    );
    assert!(
        e.to_string()
            .starts_with(&format!("{}: image too large (40000x2", large.display())),
        "{e}"
    );
    let zero = dir.path().join("zero.bmp");
    std::fs::write(&zero, bmp_header(0, 2)).unwrap();
    let e = decode(&zero, Encoding::Srgb, Wrap::Repeat).unwrap_err();
    assert!(
        e.to_string().starts_with(&format!("{}: ", zero.display())),
        "{e}"
    );
}

fn key(path: PathBuf) -> TextureKey {
    TextureKey {
        path,
        encoding: Encoding::Srgb,
        wrap: Wrap::Repeat,
    }
}

/// Equal keys are decoded once (one shared texture, one cache entry), results keep key order,
/// failures are returned for every key that asked and are not cached, and `bytes` is the sum
/// of the cached textures'.
#[test]
fn cache_decodes_equal_keys_once() {
    let dir = tempfile::tempdir().unwrap();
    let a = dir.path().join("a.png");
    let b = dir.path().join("b.png");
    let missing = dir.path().join("missing.png");
    write_png(&a, 4, 4, &texels_4x4(), image::ExtendedColorType::Rgba8);
    write_png(&b, 2, 2, &[9; 12], image::ExtendedColorType::Rgb8);
    let mut cache = TextureCache::default();
    assert!(cache.is_empty());
    let keys = [
        key(a.clone()),
        key(missing.clone()),
        key(b.clone()),
        key(a.clone()),
        key(missing.clone()),
    ];
    let got = cache.load(&keys);
    assert_eq!(got.len(), 5);
    let ta = got[0].as_ref().unwrap();
    assert!(Arc::ptr_eq(ta, got[3].as_ref().unwrap()));
    assert_eq!(got[2].as_ref().unwrap().width(), 2);
    for i in [1, 4] {
        assert_eq!(
            got[i].as_ref().unwrap_err().to_string(),
            format!("{}: no such file", missing.display())
        );
    }
    assert_eq!(cache.len(), 2);
    assert_eq!(cache.bytes(), (16 + 4 + 1) * 4 + (4 + 1) * 3);
    // Cached: the file is not read again.
    std::fs::remove_file(&a).unwrap();
    let again = cache.load(&[key(a.clone())]);
    assert!(Arc::ptr_eq(ta, again[0].as_ref().unwrap()));
    // Another encoding is another texture (and now fails: the file is gone).
    let linear = TextureKey {
        encoding: Encoding::Linear,
        ..key(a.clone())
    };
    assert!(cache.load(&[linear])[0].is_err());
    // The failure was not cached.
    write_png(&missing, 1, 1, &[1, 2, 3], image::ExtendedColorType::Rgb8);
    assert!(cache.load(&[key(missing)])[0].is_ok());
    assert_eq!(cache.len(), 3);
    assert!(cache.load(&[]).is_empty());
}
