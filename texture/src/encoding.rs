//! [`Encoding`]: how a file's values relate to linear radiometric values, and the exact sRGB
//! transfer curve of IEC 61966-2-1.

use std::sync::LazyLock;

/// How an 8- or 16-bit file's colour values are to be read.
///
/// Colour maps (diffuse, specular, emission) are [`Srgb`](Encoding::Srgb); data maps (bump,
/// normal, roughness, alpha) are [`Linear`](Encoding::Linear). Alpha channels are always
/// linear, and Radiance HDR and OpenEXR files always hold linear values, whatever is asked.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Encoding {
    /// Values are sRGB-encoded (IEC 61966-2-1) and decoded to linear on lookup.
    Srgb,
    /// Values are linear: a byte `b` means `b / 255`.
    Linear,
}

/// The sRGB decoding (electro-optical) curve of IEC 61966-2-1: an encoded value in [0, 1] to
/// its linear value, exactly, in `f64`.
pub fn srgb_to_linear(encoded: f64) -> f64 {
    if encoded <= 0.04045 {
        encoded / 12.92
    } else {
        ((encoded + 0.055) / 1.055).powf(2.4)
    }
}

/// The sRGB encoding curve of IEC 61966-2-1, the inverse of [`srgb_to_linear`]: a linear value
/// to its encoded value. Values outside [0, 1] are clamped first.
pub fn linear_to_srgb(linear: f64) -> f64 {
    let linear = linear.clamp(0.0, 1.0);
    if linear <= 0.0031308 {
        linear * 12.92
    } else {
        1.055 * linear.powf(1.0 / 2.4) - 0.055
    }
}

/// The linear value of every sRGB-encoded byte: `SRGB_TABLE[b] = srgb_to_linear(b / 255)`.
pub static SRGB_TABLE: LazyLock<[f32; 256]> =
    LazyLock::new(|| std::array::from_fn(|b| srgb_to_linear(b as f64 / 255.0) as f32));

/// The linear value of every linear byte: `LINEAR8_TABLE[b] = b / 255`.
pub(crate) static LINEAR8_TABLE: LazyLock<[f32; 256]> =
    LazyLock::new(|| std::array::from_fn(|b| b as f32 / 255.0));

/// A value in [0, 1] as the nearest byte, `round(clamp(value, 0, 1) * 255)` (NaN gives 0): the
/// definition [`UNORM8`] tabulates.
pub(crate) fn unorm8_reference(value: f32) -> u8 {
    // `as` saturates and maps NaN to 0.
    (value.clamp(0.0, 1.0) * 255.0).round() as u8
}

/// The sRGB-encoded byte nearest (in encoded space) to a linear value (NaN gives 0): the exact
/// curve in `f64`, then [`unorm8_reference`]; the definition [`SRGB8`] tabulates.
pub(crate) fn encode_srgb8_reference(linear: f32) -> u8 {
    unorm8_reference(linear_to_srgb(f64::from(linear)) as f32)
}

/// [`encode_srgb8_reference`] as thresholds: how 8-bit sRGB MIP levels are quantized, without
/// a `powf` per sample.
pub(crate) static SRGB8: LazyLock<Quantizer> =
    LazyLock::new(|| Quantizer::new(encode_srgb8_reference));

/// [`unorm8_reference`] as thresholds: how linear 8-bit samples and alpha are quantized.
pub(crate) static UNORM8: LazyLock<Quantizer> = LazyLock::new(|| Quantizer::new(unorm8_reference));

/// Float bits dropped to index [`Quantizer::start`]: 2^7 buckets an octave, each narrower than
/// one step of either map below 1 (so the scan after the lookup takes at most a step or two).
const BUCKET_SHIFT: u32 = 16;

/// A non-decreasing map from `f32` to a byte, constant below 0 and above 1, as the values where
/// it steps up: `quantize(x)` equals the map at `x` for every `x`, NaN giving the map's value
/// at 0.
///
/// Built from the map itself by bisection on the bit patterns of [0, 1] (which are ordered as
/// the values are), so it is exact wherever the map is non-decreasing; the test
/// `quantizers_match_their_definitions_everywhere` checks every `f32` in [0, 1].
pub(crate) struct Quantizer {
    /// `threshold[k]`: the least `x` in (0, 1] the map sends to `k` or more (`+inf` if none);
    /// `threshold[0]` is unused.
    threshold: [f32; 256],
    /// The map at the first value of each bucket of `x.to_bits() >> BUCKET_SHIFT`, for `x` in
    /// [0, 1].
    start: Vec<u8>,
    /// The map at 0 (and below, and for NaN).
    low: u8,
    /// The map at 1 (and above).
    high: u8,
}

impl Quantizer {
    fn new(map: fn(f32) -> u8) -> Quantizer {
        let one = 1.0f32.to_bits();
        let mut threshold = [f32::INFINITY; 256];
        for (k, t) in threshold.iter_mut().enumerate().skip(1) {
            // The least bit pattern in [0, one] mapping to k or more, if any.
            let k = k as u8;
            if map(1.0) < k {
                continue;
            }
            let (mut lo, mut hi) = (0u32, one);
            while lo < hi {
                let mid = lo + (hi - lo) / 2;
                if map(f32::from_bits(mid)) >= k {
                    hi = mid;
                } else {
                    lo = mid + 1;
                }
            }
            *t = f32::from_bits(lo);
        }
        let start = (0..=one >> BUCKET_SHIFT)
            .map(|b| map(f32::from_bits(b << BUCKET_SHIFT)))
            .collect();
        Quantizer {
            threshold,
            start,
            low: map(0.0),
            high: map(1.0),
        }
    }

    /// The map at `x`.
    pub(crate) fn quantize(&self, x: f32) -> u8 {
        if x.is_nan() || x <= 0.0 {
            return self.low;
        }
        if x >= 1.0 {
            return self.high;
        }
        let bucket = (x.to_bits() >> BUCKET_SHIFT) as usize;
        let mut k = self.start.get(bucket).copied().unwrap_or(self.high);
        while k < u8::MAX && x >= self.threshold[usize::from(k) + 1] {
            k += 1;
        }
        k
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The table against the formula written out here independently, at 0, 10, 128 and 255.
    #[test]
    fn table_matches_formula() {
        let formula = |b: f64| {
            let c = b / 255.0;
            if c <= 0.04045 {
                c / 12.92
            } else {
                ((c + 0.055) / 1.055).powf(2.4)
            }
        };
        for b in [0usize, 10, 128, 255] {
            let got = f64::from(SRGB_TABLE[b]);
            assert!((got - formula(b as f64)).abs() < 1e-6, "byte {b}: {got}");
        }
        assert_eq!(SRGB_TABLE[0], 0.0);
        assert!((SRGB_TABLE[10] - 10.0 / 255.0 / 12.92).abs() < 1e-6);
        assert!((SRGB_TABLE[128] - 0.215_860_5).abs() < 1e-6);
        assert!((SRGB_TABLE[255] - 1.0).abs() < 1e-6);
    }

    /// Every byte survives decode then encode.
    #[test]
    fn bytes_round_trip() {
        for b in 0..=255u8 {
            assert_eq!(SRGB8.quantize(SRGB_TABLE[usize::from(b)]), b);
        }
        assert_eq!(SRGB8.quantize(f32::NAN), 0);
        assert_eq!(SRGB8.quantize(2.0), 255);
        assert_eq!(UNORM8.quantize(0.5), 128);
    }

    /// A quantizer and the definition it tabulates.
    type Pair = (&'static Quantizer, fn(f32) -> u8);

    /// Both quantizers, each with its definition.
    fn quantizers() -> [Pair; 2] {
        [
            (&SRGB8, encode_srgb8_reference),
            (&UNORM8, unorm8_reference),
        ]
    }

    /// Both quantizers against their definitions at every threshold and its neighbours, at
    /// special values, and at a million pseudo-random floats spread over [0, 1] by bit pattern.
    #[test]
    fn quantizers_match_their_definitions() {
        let pairs = quantizers();
        for (q, map) in pairs {
            let specials = [
                0.0,
                -0.0,
                -1.0,
                f32::MIN_POSITIVE,
                1e-40,
                1.0,
                1.5,
                f32::INFINITY,
                f32::NEG_INFINITY,
                f32::NAN,
            ];
            for x in specials {
                assert_eq!(q.quantize(x), map(x), "{x}");
            }
            for &t in q.threshold.iter().skip(1).filter(|t| t.is_finite()) {
                for bits in t.to_bits().saturating_sub(2)..=t.to_bits() + 2 {
                    let x = f32::from_bits(bits);
                    assert_eq!(q.quantize(x), map(x), "{x:e}");
                }
            }
            let mut state = 0x9e37_79b9_7f4a_7c15u64;
            for _ in 0..1_000_000 {
                state = state
                    .wrapping_mul(6_364_136_223_846_793_005)
                    .wrapping_add(1_442_695_040_888_963_407);
                let x = f32::from_bits((state >> 33) as u32 % (1.0f32.to_bits() + 1));
                assert_eq!(q.quantize(x), map(x), "{x:e}");
            }
        }
    }

    /// Every `f32` in [0, 1] (about 10^9 of them): the quantizers equal their definitions, so
    /// the definitions are non-decreasing there and the thresholds are exact. Slow (about a
    /// minute on two cores), so run on demand:
    /// `cargo test -p metarender-texture --lib -- --ignored everywhere`.
    #[test]
    #[ignore]
    fn quantizers_match_their_definitions_everywhere() {
        use rayon::prelude::*;
        let pairs = quantizers();
        for (q, map) in pairs {
            let wrong = (0..=1.0f32.to_bits())
                .into_par_iter()
                .filter(|&bits| q.quantize(f32::from_bits(bits)) != map(f32::from_bits(bits)))
                .count();
            assert_eq!(wrong, 0);
        }
    }
}
