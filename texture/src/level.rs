//! [`Level`]: one image of a MIP pyramid, its texels stored as the source had them, and
//! [`Format`], how its samples are read back as linear values.

use rayon::prelude::*;

use crate::encoding::{LINEAR8_TABLE, Quantizer, SRGB_TABLE, SRGB8, UNORM8};

/// How a texture's samples are stored in memory.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SampleFormat {
    /// One byte a sample; colour channels sRGB-encoded (decoded through
    /// [`SRGB_TABLE`](crate::encoding::SRGB_TABLE) on lookup), alpha linear.
    Srgb8,
    /// One byte a sample, all channels linear (`b / 255`).
    Linear8,
    /// One `f32` a sample, linear.
    Float32,
}

/// A texture's storage layout: its sample format and how many channels a texel has (1 grey,
/// 2 grey + alpha, 3 RGB, 4 RGBA).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Layout {
    /// How a sample is stored.
    pub format: SampleFormat,
    /// Samples per texel, 1 to 4.
    pub channels: usize,
}

impl Layout {
    /// Whether channel `c` is alpha (the last of 2 or of 4).
    fn is_alpha(self, c: usize) -> bool {
        self.has_alpha() && c + 1 == self.channels
    }

    /// The linear value of each byte, by channel, for the 8-bit formats: [`SRGB_TABLE`] for
    /// sRGB colour channels, [`LINEAR8_TABLE`] for linear ones and alpha. (Unused for
    /// [`SampleFormat::Float32`].)
    pub fn tables(self) -> [&'static [f32; 256]; 4] {
        std::array::from_fn(|c| {
            if self.format == SampleFormat::Srgb8 && !self.is_alpha(c) {
                &*SRGB_TABLE
            } else {
                &*LINEAR8_TABLE
            }
        })
    }

    /// Whether texels carry an alpha channel.
    pub fn has_alpha(self) -> bool {
        self.channels == 2 || self.channels == 4
    }
}

/// The samples of one level, row-major from the TOP row, `channels` interleaved per texel.
#[derive(Clone, Debug)]
pub(crate) enum Samples {
    /// [`SampleFormat::Srgb8`] or [`SampleFormat::Linear8`].
    U8(Vec<u8>),
    /// [`SampleFormat::Float32`].
    F32(Vec<f32>),
}

/// One level of a MIP pyramid.
#[derive(Clone, Debug)]
pub(crate) struct Level {
    /// Width in texels, at least 1.
    pub width: u32,
    /// Height in texels, at least 1.
    pub height: u32,
    /// `width * height * channels` samples.
    pub samples: Samples,
}

impl Level {
    /// A level of `width` x `height` texels from linear values (`width * height * channels` of
    /// them), stored in `layout`'s format: 8-bit formats quantize (sRGB-encoding colour
    /// channels for [`SampleFormat::Srgb8`]), rows in parallel; [`SampleFormat::Float32`] keeps
    /// a copy of `linear`.
    pub fn from_linear(width: u32, height: u32, linear: &[f32], layout: Layout) -> Level {
        let samples = match layout.format {
            SampleFormat::Float32 => Samples::F32(linear.to_vec()),
            SampleFormat::Linear8 | SampleFormat::Srgb8 => {
                let srgb = layout.format == SampleFormat::Srgb8;
                let quantizers: [&Quantizer; 4] = std::array::from_fn(|c| {
                    if srgb && !layout.is_alpha(c) {
                        &*SRGB8
                    } else {
                        &*UNORM8
                    }
                });
                let row = (width as usize * layout.channels).max(1);
                let mut bytes = vec![0u8; linear.len()];
                bytes
                    .par_chunks_mut(row)
                    .zip(linear.par_chunks(row))
                    .for_each(|(out, values)| {
                        for (texel, texel_values) in out
                            .chunks_exact_mut(layout.channels)
                            .zip(values.chunks_exact(layout.channels))
                        {
                            for ((b, &v), q) in texel.iter_mut().zip(texel_values).zip(quantizers) {
                                *b = q.quantize(v);
                            }
                        }
                    });
                Samples::U8(bytes)
            }
        };
        Level {
            width,
            height,
            samples,
        }
    }

    /// The linear value of sample `i` (texel `i / channels`, channel `i % channels`); 0 past
    /// the end.
    pub fn linear(&self, i: usize, layout: Layout) -> f32 {
        match &self.samples {
            Samples::F32(v) => v.get(i).copied().unwrap_or(0.0),
            Samples::U8(v) => {
                let b = usize::from(v.get(i).copied().unwrap_or(0));
                if layout.format == SampleFormat::Srgb8 && !layout.is_alpha(i % layout.channels) {
                    SRGB_TABLE[b]
                } else {
                    b as f32 / 255.0
                }
            }
        }
    }

    /// Bytes the samples take.
    pub fn bytes(&self) -> usize {
        match &self.samples {
            Samples::U8(v) => v.len(),
            Samples::F32(v) => v.len() * size_of::<f32>(),
        }
    }
}
