//! The MIP pyramid: each level halves the one above it (rounding down, never below 1), down to
//! 1x1, by an exact box filter computed in linear space.
//!
//! A destination texel `j` of a side going from `n` to `m = max(1, n / 2)` texels covers the
//! source interval `[j n / m, (j + 1) n / m)`; every source texel contributes the length of its
//! overlap with that interval, divided by `n / m`. For even `n` that is the usual 2x2 average;
//! for odd `n` (`5 -> 2`: weights 0.4, 0.4, 0.2) nothing is dropped or counted twice. The two
//! axes are separable, so a texel's weight is the product of its row's and column's.
//!
//! 8-bit levels are filtered from the previous level's unquantized linear values, so rounding
//! does not accumulate down the pyramid. Rows of a level are computed in parallel.

use rayon::prelude::*;

use crate::level::{Layout, Level, SampleFormat, Samples};

/// The weights one destination texel gives the source texels: `(source index, weight)`,
/// summing to 1.
type Taps = Vec<(usize, f32)>;

/// The box-filter taps of every destination texel along a side of `n` source texels.
fn axis_taps(n: u32) -> Vec<Taps> {
    let m = (n / 2).max(1);
    let scale = f64::from(n) / f64::from(m);
    (0..m)
        .map(|j| {
            let (a, b) = (f64::from(j) * scale, f64::from(j + 1) * scale);
            let first = a.floor() as u32;
            let last = (b.ceil() as u32).min(n);
            (first..last)
                .filter_map(|i| {
                    let overlap = b.min(f64::from(i) + 1.0) - a.max(f64::from(i));
                    (overlap > 1e-12).then(|| (i as usize, (overlap / scale) as f32))
                })
                .collect()
        })
        .collect()
}

/// The next smaller level of a `width` x `height` image of `channels` interleaved `samples`
/// (row-major from the top), sample `v` of channel `c` having the linear value `linear(c, v)`:
/// its size and linear samples.
///
/// Each destination sample is `sum over (sy, wy) of sum over (sx, wx) of (wy * wx) * value`,
/// accumulated in `f32` from 0 in that order (rows outer, columns inner), so the result does not
/// depend on how rows are split among threads.
fn downsample<T: Copy + Sync>(
    width: u32,
    height: u32,
    channels: usize,
    samples: &[T],
    linear: impl Fn(usize, T) -> f32 + Sync,
) -> (u32, u32, Vec<f32>) {
    let (xs, ys) = (axis_taps(width), axis_taps(height));
    let (w, h) = (xs.len(), ys.len());
    let row_len = w * channels;
    let source_row = width as usize * channels;
    let mut out = vec![0.0f32; row_len * h];
    out.par_chunks_mut(row_len)
        .zip(ys.par_iter())
        .for_each(|(row, y_taps)| {
            for (texel, x_taps) in row.chunks_exact_mut(channels).zip(&xs) {
                // Summed here and stored once: the output's fresh pages are written before they
                // are ever read, so each faults in once (no zero page then copy-on-write).
                let mut sums = [0.0f32; 4];
                let sum = &mut sums[..texel.len()];
                for &(sy, wy) in y_taps {
                    let source = samples.get(sy * source_row..).unwrap_or_default();
                    for &(sx, wx) in x_taps {
                        let weight = wy * wx;
                        let from = source.get(sx * channels..).unwrap_or_default();
                        for (c, (value, &v)) in sum.iter_mut().zip(from).enumerate() {
                            *value += weight * linear(c, v);
                        }
                    }
                }
                texel.copy_from_slice(sum);
            }
        });
    (w as u32, h as u32, out)
}

/// The whole pyramid whose finest level is `base`, finest first.
pub(crate) fn build(base: Level, layout: Layout) -> Vec<Level> {
    let tables = layout.tables();
    let mut levels = vec![base];
    // For 8-bit formats, the unquantized linear samples of the last level built.
    let mut exact: Option<Vec<f32>> = None;
    while let Some(last) = levels.last().filter(|l| l.width > 1 || l.height > 1) {
        let (width, height, channels) = (last.width, last.height, layout.channels);
        let (w, h, linear) = match (&exact, &last.samples) {
            (Some(buffer), _) | (None, Samples::F32(buffer)) => {
                downsample(width, height, channels, buffer, |_, v| v)
            }
            (None, Samples::U8(bytes)) => downsample(width, height, channels, bytes, |c, b| {
                tables.get(c).map_or(0.0, |t| t[usize::from(b)])
            }),
        };
        if layout.format == SampleFormat::Float32 {
            levels.push(Level {
                width: w,
                height: h,
                samples: Samples::F32(linear),
            });
        } else {
            levels.push(Level::from_linear(w, h, &linear, layout));
            exact = Some(linear);
        }
    }
    levels
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::encoding::{encode_srgb8_reference, unorm8_reference};
    use crate::level::Samples;

    /// The pyramid by its definition (the module documentation), one sample at a time: each
    /// level from the unquantized linear values of the one above, `value += (wy * wx) * source`
    /// over the taps (rows outer) in `f32`, 8-bit samples quantized by the `powf` curve.
    fn reference(base: &Level, layout: Layout) -> Vec<Level> {
        let c = layout.channels;
        let mut levels = vec![base.clone()];
        let n = base.width as usize * base.height as usize * c;
        let mut linear: Vec<f32> = (0..n).map(|i| base.linear(i, layout)).collect();
        let (mut width, mut height) = (base.width, base.height);
        while width > 1 || height > 1 {
            let (xs, ys) = (axis_taps(width), axis_taps(height));
            let mut next = Vec::new();
            for y_taps in &ys {
                for x_taps in &xs {
                    for ch in 0..c {
                        let mut value = 0.0f32;
                        for &(sy, wy) in y_taps {
                            for &(sx, wx) in x_taps {
                                value += wy * wx * linear[(sy * width as usize + sx) * c + ch];
                            }
                        }
                        next.push(value);
                    }
                }
            }
            (width, height) = (xs.len() as u32, ys.len() as u32);
            let samples = match layout.format {
                SampleFormat::Float32 => Samples::F32(next.clone()),
                format => Samples::U8(
                    next.iter()
                        .enumerate()
                        .map(|(i, &v)| {
                            let alpha = layout.has_alpha() && i % c == c - 1;
                            if format == SampleFormat::Srgb8 && !alpha {
                                encode_srgb8_reference(v)
                            } else {
                                unorm8_reference(v)
                            }
                        })
                        .collect(),
                ),
            };
            levels.push(Level {
                width,
                height,
                samples,
            });
            linear = next;
        }
        levels
    }

    /// The pyramid equals its definition bit for bit on pseudo-random images of odd (and
    /// some even) sizes, every channel count and sample format.
    #[test]
    fn pyramid_matches_definition_bit_for_bit() {
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        let sizes = [
            (1, 1),
            (1, 7),
            (7, 1),
            (3, 3),
            (5, 2),
            (13, 9),
            (31, 17),
            (33, 64),
            (97, 45),
        ];
        for (width, height) in sizes {
            for channels in 1..=4 {
                for format in [
                    SampleFormat::Srgb8,
                    SampleFormat::Linear8,
                    SampleFormat::Float32,
                ] {
                    let layout = Layout { format, channels };
                    let n = width as usize * height as usize * channels;
                    let samples = match format {
                        SampleFormat::Float32 => Samples::F32(
                            (0..n)
                                .map(|_| (next() >> 40) as f32 / (1u64 << 23) as f32)
                                .collect(),
                        ),
                        _ => Samples::U8((0..n).map(|_| next() as u8).collect()),
                    };
                    let base = Level {
                        width,
                        height,
                        samples,
                    };
                    let want = reference(&base, layout);
                    let got = build(base, layout);
                    assert_eq!(got.len(), want.len());
                    for (level, (g, w)) in got.iter().zip(&want).enumerate() {
                        let what = format!("{width}x{height} {format:?} x{channels} level {level}");
                        assert_eq!((g.width, g.height), (w.width, w.height), "{what}");
                        match (&g.samples, &w.samples) {
                            (Samples::U8(g), Samples::U8(w)) => assert_eq!(g, w, "{what}"),
                            (Samples::F32(g), Samples::F32(w)) => {
                                let bits =
                                    |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                                assert_eq!(bits(g), bits(w), "{what}");
                            }
                            _ => panic!("{what}: sample types differ"),
                        }
                    }
                }
            }
        }
    }

    /// Taps sum to 1 for every side length, cover each source texel with total weight
    /// `m / n`, and are 0.4, 0.4, 0.2 for 5 -> 2.
    #[test]
    fn taps_are_a_box_filter() {
        for n in 1..40u32 {
            let taps = axis_taps(n);
            let m = (n / 2).max(1);
            assert_eq!(taps.len(), m as usize);
            let mut cover = vec![0.0f64; n as usize];
            for t in &taps {
                let sum: f32 = t.iter().map(|&(_, w)| w).sum();
                assert!((sum - 1.0).abs() < 1e-6, "n {n}: {sum}");
                for &(i, w) in t {
                    cover[i] += f64::from(w);
                }
            }
            for c in cover {
                assert!((c - f64::from(m) / f64::from(n)).abs() < 1e-6, "n {n}: {c}");
            }
        }
        let five = axis_taps(5);
        let expect = [
            vec![(0, 0.4), (1, 0.4), (2, 0.2)],
            vec![(2, 0.2), (3, 0.4), (4, 0.4)],
        ];
        for (got, want) in five.iter().zip(&expect) {
            assert_eq!(got.len(), want.len());
            for (&(gi, gw), &(wi, ww)) in got.iter().zip(want) {
                assert_eq!(gi, wi);
                assert!((gw - ww).abs() < 1e-6);
            }
        }
    }
}
