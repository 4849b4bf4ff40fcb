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
                for &(sy, wy) in y_taps {
                    let source = samples.get(sy * source_row..).unwrap_or_default();
                    for &(sx, wx) in x_taps {
                        let weight = wy * wx;
                        let from = source.get(sx * channels..).unwrap_or_default();
                        for (c, (value, &v)) in texel.iter_mut().zip(from).enumerate() {
                            *value += weight * linear(c, v);
                        }
                    }
                }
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
