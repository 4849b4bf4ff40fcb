//! [`decode`]: an image file into a [`Texture`].
//!
//! The format is found from the file's content (its magic number) and, for TGA, which has
//! none, from its extension. PNG, JPEG, TGA, BMP and Radiance HDR go through the `image`
//! crate, OpenEXR through `exr`. The size is checked from the header before any texel is
//! allocated.

use std::fs::File;
use std::io::{BufRead, BufReader, Seek};
use std::path::Path;

use image::{DynamicImage, ImageDecoder, ImageError, ImageFormat, ImageReader, Limits};

use crate::encoding::{Encoding, srgb_to_linear};
use crate::error::TextureError;
use crate::level::{Layout, Level, SampleFormat, Samples};
use crate::texture::Texture;
use crate::wrap::Wrap;

/// The four bytes every OpenEXR file starts with.
const EXR_MAGIC: [u8; 4] = [0x76, 0x2f, 0x31, 0x01];

/// The image file at `path` as a texture, its MIP pyramid built.
///
/// `encoding` says how 8- and 16-bit colour channels are to be read (alpha is always linear);
/// HDR and EXR files are linear whatever it says. 8-bit files keep one byte a sample, 16-bit
/// and floating-point files are stored as `f32`; grey files keep one channel (two with alpha)
/// and RGB files three. Every failure is a [`TextureError`] naming `path`; none panics.
pub fn decode(path: &Path, encoding: Encoding, wrap: Wrap) -> Result<Texture, TextureError> {
    // Streamed, not read whole: the file's bytes are not held (or page-faulted in) beside the
    // decoded texels.
    let file = File::open(path).map_err(|e| TextureError::io(path, &e))?;
    let mut reader = BufReader::with_capacity(1 << 20, file);
    let head = reader.fill_buf().map_err(|e| TextureError::io(path, &e))?;
    let extension = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let guessed = image::guess_format(head).ok();
    if head.starts_with(&EXR_MAGIC) || (guessed.is_none() && extension.as_deref() == Some("exr")) {
        return decode_exr(path, reader, wrap);
    }
    let format = match guessed {
        Some(format) => format,
        None => ImageFormat::from_path(path)
            .map_err(|_| TextureError::unsupported(path, "unknown format"))?,
    };
    if !matches!(
        format,
        ImageFormat::Png
            | ImageFormat::Jpeg
            | ImageFormat::Tga
            | ImageFormat::Bmp
            | ImageFormat::Hdr
    ) {
        return Err(TextureError::unsupported(path, format_args!("{format:?}")));
    }
    let mut reader = ImageReader::with_format(reader, format);
    reader.no_limits();
    let mut decoder = reader.into_decoder().map_err(|e| image_error(path, e))?;
    let (width, height) = decoder.dimensions();
    TextureError::check_size(path, width.into(), height.into())?;
    let mut limits = Limits::no_limits();
    limits.max_image_width = Some(crate::MAX_SIDE);
    limits.max_image_height = Some(crate::MAX_SIDE);
    decoder
        .set_limits(limits)
        .map_err(|e| image_error(path, e))?;
    let image = DynamicImage::from_decoder(decoder).map_err(|e| image_error(path, e))?;
    // A decoder could disagree with its own header; the texels decide.
    TextureError::check_size(path, image.width().into(), image.height().into())?;
    let (level, layout) = image_level(image, encoding);
    Ok(Texture::from_level(level, layout, wrap))
}

/// A decoded image as level 0 and its layout.
fn image_level(image: DynamicImage, encoding: Encoding) -> (Level, Layout) {
    let (width, height) = (image.width(), image.height());
    let eight_bit = match encoding {
        Encoding::Srgb => SampleFormat::Srgb8,
        Encoding::Linear => SampleFormat::Linear8,
    };
    let bytes = |channels: usize, samples: Vec<u8>| {
        (
            Level {
                width,
                height,
                samples: Samples::U8(samples),
            },
            Layout {
                format: eight_bit,
                channels,
            },
        )
    };
    let floats = |channels: usize, samples: Vec<f32>| {
        let samples = samples
            .into_iter()
            .map(|v| if v.is_finite() { v } else { 0.0 })
            .collect();
        (
            Level {
                width,
                height,
                samples: Samples::F32(samples),
            },
            Layout {
                format: SampleFormat::Float32,
                channels,
            },
        )
    };
    // 16-bit samples: colour channels decoded per `encoding`, alpha (the last of 2 or 4) linear.
    let words = |channels: usize, samples: Vec<u16>| {
        let alpha = channels == 2 || channels == 4;
        let samples = samples
            .into_iter()
            .enumerate()
            .map(|(i, w)| {
                let v = f64::from(w) / 65535.0;
                let is_alpha = alpha && i % channels == channels - 1;
                if encoding == Encoding::Srgb && !is_alpha {
                    srgb_to_linear(v) as f32
                } else {
                    v as f32
                }
            })
            .collect();
        floats(channels, samples)
    };
    match image {
        DynamicImage::ImageLuma8(i) => bytes(1, i.into_raw()),
        DynamicImage::ImageLumaA8(i) => bytes(2, i.into_raw()),
        DynamicImage::ImageRgb8(i) => bytes(3, i.into_raw()),
        DynamicImage::ImageRgba8(i) => bytes(4, i.into_raw()),
        DynamicImage::ImageLuma16(i) => words(1, i.into_raw()),
        DynamicImage::ImageLumaA16(i) => words(2, i.into_raw()),
        DynamicImage::ImageRgb16(i) => words(3, i.into_raw()),
        DynamicImage::ImageRgba16(i) => words(4, i.into_raw()),
        DynamicImage::ImageRgb32F(i) => floats(3, i.into_raw()),
        DynamicImage::ImageRgba32F(i) => floats(4, i.into_raw()),
        // A layout added to `image` later: as linear RGBA floats.
        other => floats(4, other.into_rgba32f().into_raw()),
    }
}

/// An `image` error as a [`TextureError`].
fn image_error(path: &Path, error: ImageError) -> TextureError {
    match error {
        ImageError::Unsupported(e) => TextureError::unsupported(path, e),
        e => TextureError::corrupt(path, e),
    }
}

/// The pixels of an EXR's first RGB layer as they are read: RGBA samples, and whether the
/// layer has an A channel.
struct ExrPixels {
    width: usize,
    alpha: bool,
    samples: Vec<f32>,
}

/// An OpenEXR file's first layer with R, G and B channels (A optional, 1 when missing), at its
/// largest resolution level. Non-finite samples are read as 0.
fn decode_exr(
    path: &Path,
    mut reader: BufReader<File>,
    wrap: Wrap,
) -> Result<Texture, TextureError> {
    use exr::prelude::{MetaData, ReadChannels, ReadLayers, RgbaChannels, Vec2, read};

    let meta = MetaData::read_from_buffered(&mut reader, false).map_err(|e| exr_error(path, e))?;
    reader.rewind().map_err(|e| TextureError::io(path, &e))?;
    for header in &meta.headers {
        TextureError::check_size(
            path,
            header.layer_size.width() as u64,
            header.layer_size.height() as u64,
        )?;
    }
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .rgba_channels(
            |size: Vec2<usize>, channels: &RgbaChannels| ExrPixels {
                width: size.width(),
                alpha: channels.3.is_some(),
                samples: vec![0.0; size.area() * 4],
            },
            |pixels: &mut ExrPixels, at: Vec2<usize>, (r, g, b, a): (f32, f32, f32, f32)| {
                let i = (at.y() * pixels.width + at.x()) * 4;
                if let Some(texel) = pixels.samples.get_mut(i..i + 4) {
                    texel.copy_from_slice(&[r, g, b, a]);
                }
            },
        )
        .first_valid_layer()
        .all_attributes()
        .from_buffered(reader)
        .map_err(|e| exr_error(path, e))?;
    let size = image.layer_data.size;
    let (width, height) = (size.width() as u64, size.height() as u64);
    TextureError::check_size(path, width, height)?;
    let pixels = image.layer_data.channel_data.pixels;
    let finite = |v: f32| if v.is_finite() { v } else { 0.0 };
    let (channels, samples): (usize, Vec<f32>) = if pixels.alpha {
        (4, pixels.samples.into_iter().map(finite).collect())
    } else {
        (
            3,
            pixels
                .samples
                .chunks_exact(4)
                .flat_map(|t| [finite(t[0]), finite(t[1]), finite(t[2])])
                .collect(),
        )
    };
    // Both sides were checked to be at most MAX_SIDE, so they fit u32.
    let level = Level {
        width: width as u32,
        height: height as u32,
        samples: Samples::F32(samples),
    };
    Ok(Texture::from_level(
        level,
        Layout {
            format: SampleFormat::Float32,
            channels,
        },
        wrap,
    ))
}

/// An `exr` error as a [`TextureError`].
fn exr_error(path: &Path, error: exr::error::Error) -> TextureError {
    match error {
        exr::error::Error::NotSupported(what) => TextureError::unsupported(path, what),
        e => TextureError::corrupt(path, e),
    }
}
