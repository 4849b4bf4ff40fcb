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

/// The sRGB-encoded byte nearest (in encoded space) to a linear value; NaN gives 0.
pub(crate) fn encode_srgb8(linear: f32) -> u8 {
    unorm8(linear_to_srgb(f64::from(linear)) as f32)
}

/// A value in [0, 1] as the nearest byte (clamped; NaN gives 0).
pub(crate) fn unorm8(value: f32) -> u8 {
    // `as` saturates and maps NaN to 0.
    (value.clamp(0.0, 1.0) * 255.0).round() as u8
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
            assert_eq!(encode_srgb8(SRGB_TABLE[usize::from(b)]), b);
        }
        assert_eq!(encode_srgb8(f32::NAN), 0);
        assert_eq!(encode_srgb8(2.0), 255);
        assert_eq!(unorm8(0.5), 128);
    }
}
