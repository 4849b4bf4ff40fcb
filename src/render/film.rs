//! The film: an RGB float image, encoded as EXR and as an sRGB PNG preview (written as one
//! pair by `crate::util::output`), with an optional denoised layer (`crate::render::denoise`)
//! that goes into the EXR as `denoised.R/G/B` and into a PNG of its own.

use std::io::{Seek, Write};

use glam::Vec3;

/// Which extra channels (arbitrary output variables) the EXR gets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Aovs {
    /// `albedo.R/G/B`: the first non-specular surface's albedo (denoisers' guide).
    pub albedo: bool,
    /// `normal.X/Y/Z`: its world-space shading normal.
    pub normal: bool,
    /// `Z`: depth along the camera's view axis (0 where nothing was hit).
    pub depth: bool,
}

/// The key under which the EXR header (a string attribute) and the PNG (a `tEXt` chunk) record
/// the hash of the settings that made the image (see `crate::scene::overrides::Resolved::hash`).
pub const SETTINGS_KEY: &str = "metarenderSettings";

/// How the PNG preview maps linear radiance to [0, 1] before the sRGB curve.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ToneMap {
    /// Clip at 1 (what pbrt's `imgtool convert` does).
    #[default]
    Clamp,
    /// x / (1 + x) on each channel.
    Reinhard,
    /// Narkowicz's fit of the ACES filmic curve.
    Aces,
}

impl ToneMap {
    /// Maps one linear value.
    pub fn map(self, x: f32) -> f32 {
        let x = x.max(0.0);
        match self {
            ToneMap::Clamp => x.min(1.0),
            ToneMap::Reinhard => x / (1.0 + x),
            ToneMap::Aces => {
                let (a, b, c, d, e) = (2.51, 0.03, 2.43, 0.59, 0.14);
                ((x * (a * x + b)) / (x * (c * x + d) + e)).clamp(0.0, 1.0)
            }
        }
    }
}

/// A width × height RGB image in linear radiance, with optional extra channels.
#[derive(Debug, Clone, PartialEq)]
pub struct Film {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Row-major pixels, top row first.
    pub pixels: Vec<Vec3>,
    /// Albedo per pixel (when enabled).
    pub albedo: Option<Vec<Vec3>>,
    /// Normal per pixel (when enabled).
    pub normal: Option<Vec<Vec3>>,
    /// Depth per pixel (when enabled).
    pub depth: Option<Vec<f32>>,
    /// The denoised image (`render --denoise`), beside `pixels`, never in their place.
    pub denoised: Option<Vec<Vec3>>,
}

impl Film {
    /// A black image with the extra channels `aovs`.
    pub fn new(width: u32, height: u32) -> Film {
        Film::with_aovs(width, height, Aovs::default())
    }

    /// A black image with the extra channels `aovs`.
    pub fn with_aovs(width: u32, height: u32, aovs: Aovs) -> Film {
        let n = width as usize * height as usize;
        Film {
            width,
            height,
            pixels: vec![Vec3::ZERO; n],
            albedo: aovs.albedo.then(|| vec![Vec3::ZERO; n]),
            normal: aovs.normal.then(|| vec![Vec3::ZERO; n]),
            depth: aovs.depth.then(|| vec![0.0; n]),
            denoised: None,
        }
    }

    /// Pixel (x, y).
    pub fn get(&self, x: u32, y: u32) -> Vec3 {
        self.pixels[(y * self.width + x) as usize]
    }

    /// Encodes a 32-bit float EXR (`R`, `G`, `B` and any extra channels) into `out`, with
    /// `record(pixels)` as the header's [`SETTINGS_KEY`] string attribute, where `pixels` is
    /// the [`samples_digest`] of the channels written (so that a reader can tell damaged
    /// pixels from the header alone: `crate::batch::resume`). A non-finite value (which the
    /// renderer never produces) is written as 0. Nothing in the file depends on the time: the
    /// same image and record give the same bytes.
    ///
    /// # Errors
    /// A message when encoding or writing fails.
    pub fn encode_exr(
        &self,
        out: impl Write + Seek,
        record: impl FnOnce(&str) -> String,
    ) -> Result<(), String> {
        use exr::prelude::*;
        let (w, h) = (self.width as usize, self.height as usize);
        let finite = |x: f32| if x.is_finite() { x } else { 0.0 };
        let mut channels: Vec<AnyChannel<FlatSamples>> = Vec::new();
        let mut rgb = |prefix: &str, names: [&str; 3], data: &[Vec3]| {
            for (c, n) in names.iter().enumerate() {
                channels.push(AnyChannel::new(
                    format!("{prefix}{n}").as_str(),
                    FlatSamples::F32(data.iter().map(|p| finite(p[c])).collect()),
                ));
            }
        };
        rgb("", ["R", "G", "B"], &self.pixels);
        if let Some(a) = &self.albedo {
            rgb("albedo.", ["R", "G", "B"], a);
        }
        if let Some(n) = &self.normal {
            rgb("normal.", ["X", "Y", "Z"], n);
        }
        if let Some(d) = &self.denoised {
            rgb("denoised.", ["R", "G", "B"], d);
        }
        if let Some(z) = &self.depth {
            channels.push(AnyChannel::new(
                "Z",
                FlatSamples::F32(z.iter().map(|&d| finite(d)).collect()),
            ));
        }
        let channels = AnyChannels::sort(channels.into());
        let pixels = samples_digest(
            (w, h),
            channels.list.iter().map(|c| (&c.name, &c.sample_data)),
        );
        // One attribute only: the header's other attributes are a hash map, written in an
        // order that differs from run to run.
        let mut attributes = LayerAttributes::named("metarender");
        attributes.other.insert(
            Text::from(SETTINGS_KEY),
            AttributeValue::Text(Text::from(record(&pixels).as_str())),
        );
        let layer = Layer::new((w, h), attributes, Encoding::FAST_LOSSLESS, channels);
        Image::from_layer(layer)
            .write()
            .non_parallel()
            .to_buffered(out)
            .map_err(|e| e.to_string())
    }

    /// Encodes an 8-bit sRGB PNG preview into `out`: scaled by 2^`exposure`, tone mapped,
    /// then the sRGB curve; `settings` goes in a [`SETTINGS_KEY`] `tEXt` chunk (and no time).
    ///
    /// # Errors
    /// A message when encoding or writing fails.
    pub fn encode_png(
        &self,
        out: impl Write,
        tonemap: ToneMap,
        exposure: f32,
        settings: &str,
    ) -> Result<(), String> {
        self.encode_png_of(&self.pixels, out, (tonemap, exposure), settings)
    }

    /// As [`Film::encode_png`], of the denoised layer.
    ///
    /// # Errors
    /// A message when the film has no denoised layer, or encoding or writing fails.
    pub fn encode_denoised_png(
        &self,
        out: impl Write,
        tonemap: ToneMap,
        exposure: f32,
        settings: &str,
    ) -> Result<(), String> {
        let pixels = self
            .denoised
            .as_deref()
            .ok_or("the film has no denoised layer")?;
        self.encode_png_of(pixels, out, (tonemap, exposure), settings)
    }

    /// The PNG of `pixels` (one per pixel of this film).
    fn encode_png_of(
        &self,
        pixels: &[Vec3],
        out: impl Write,
        (tonemap, exposure): (ToneMap, f32),
        settings: &str,
    ) -> Result<(), String> {
        let scale = exposure.exp2();
        let bytes: Vec<u8> = pixels
            .iter()
            .flat_map(|p| p.to_array())
            .map(|c| (255.0 * srgb_encode(tonemap.map(c * scale)) + 0.5) as u8)
            .collect();
        let mut enc = png::Encoder::new(out, self.width, self.height);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        // fdeflate's PNG-tuned deflate: a 1920×1080 PNG written in about 0.5 s less than by
        // the default level, for a file 15–35 % larger (docs/benchmarks.md, "The sampler over
        // lanes"). The PNG is the preview; the EXR is the render's record.
        enc.set_compression(png::Compression::Fast);
        enc.add_text_chunk(SETTINGS_KEY.into(), settings.into())
            .map_err(|e| e.to_string())?;
        let mut w = enc.write_header().map_err(|e| e.to_string())?;
        w.write_image_data(&bytes).map_err(|e| e.to_string())?;
        w.finish().map_err(|e| e.to_string())
    }
}

/// Whether `path` is a PNG that a render wrote: one with a [`SETTINGS_KEY`] `tEXt` chunk before
/// its image data (only the chunks up to the first `IDAT` are read).
pub fn is_rendered_png(path: &std::path::Path) -> bool {
    let Ok(file) = std::fs::File::open(path) else {
        return false;
    };
    let decoder = png::Decoder::new(std::io::BufReader::new(file));
    decoder.read_info().is_ok_and(|r| {
        r.info()
            .uncompressed_latin1_text
            .iter()
            .any(|t| t.keyword == SETTINGS_KEY)
    })
}

/// The SHA-256 (hex) of an EXR's samples: the size, then each channel in the order given
/// (by name, as written) with its name, sample type and little-endian values. What
/// [`Film::encode_exr`] records, and what a reader recomputes from the decoded file.
pub fn samples_digest<'a>(
    (width, height): (usize, usize),
    channels: impl Iterator<Item = (&'a exr::prelude::Text, &'a exr::prelude::FlatSamples)>,
) -> String {
    use exr::prelude::FlatSamples;
    use sha2::Digest;
    let mut h = sha2::Sha256::new();
    h.update(format!("metarender samples v1 {width}x{height}\n"));
    for (name, samples) in channels {
        h.update(name.as_slice());
        h.update([0]);
        // In blocks: one `update` per sample would cost more than the hashing.
        let mut block = |tag: &str, n: usize, bytes: &mut dyn Iterator<Item = [u8; 4]>| {
            h.update(format!("{tag} {n}:"));
            let mut buf = Vec::with_capacity(4096);
            for b in bytes {
                buf.extend_from_slice(&b);
                if buf.len() == 4096 {
                    h.update(&buf);
                    buf.clear();
                }
            }
            h.update(&buf);
        };
        match samples {
            FlatSamples::F16(v) => block(
                "f16",
                v.len(),
                &mut v.iter().map(|x| u32::from(x.to_bits()).to_le_bytes()),
            ),
            FlatSamples::F32(v) => block("f32", v.len(), &mut v.iter().map(|x| x.to_le_bytes())),
            FlatSamples::U32(v) => block("u32", v.len(), &mut v.iter().map(|x| x.to_le_bytes())),
        }
    }
    crate::util::hash::hex(&h.finalize())
}

/// The sRGB transfer curve.
pub fn srgb_encode(c: f32) -> f32 {
    if c <= 0.003_130_8 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}
