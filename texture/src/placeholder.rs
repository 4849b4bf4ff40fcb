//! [`placeholder`]: the visible stand-in for a texture that could not be loaded.

use std::sync::{Arc, LazyLock};

use crate::level::{Layout, Level, SampleFormat, Samples};
use crate::texture::Texture;
use crate::wrap::Wrap;

/// The one shared placeholder, built straight from its samples (no size check to fail).
static PLACEHOLDER: LazyLock<Arc<Texture>> = LazyLock::new(|| {
    let samples = (0..64)
        .flat_map(|i| {
            if (i % 8 + i / 8) % 2 == 0 {
                [1.0, 0.0, 1.0]
            } else {
                [0.0, 0.0, 0.0]
            }
        })
        .collect();
    Arc::new(Texture::from_level(
        Level {
            width: 8,
            height: 8,
            samples: Samples::F32(samples),
        },
        Layout {
            format: SampleFormat::Float32,
            channels: 3,
        },
        Wrap::Repeat,
    ))
});

/// The stand-in for a missing texture: an 8x8 checkerboard of magenta (1, 0, 1) and black
/// texels, texel (0, 0) magenta, opaque, [`Wrap::Repeat`], so a missing map is never a silent
/// grey. Every call returns the same shared texture.
pub fn placeholder() -> Arc<Texture> {
    Arc::clone(&PLACEHOLDER)
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec4;

    #[test]
    fn magenta_black_checkerboard() {
        let p = placeholder();
        assert_eq!((p.width(), p.height(), p.levels()), (8, 8, 4));
        assert!(Arc::ptr_eq(&p, &placeholder()));
        let magenta = Vec4::new(1.0, 0.0, 1.0, 1.0);
        assert_eq!(p.texel(0, 0, 0), magenta);
        assert_eq!(p.texel(0, 1, 0), Vec4::new(0.0, 0.0, 0.0, 1.0));
        assert_eq!(p.texel(0, 1, 1), magenta);
        assert_eq!(p.texel(0, 8, 0), magenta);
        assert!(
            (p.texel(3, 0, 0) - Vec4::new(0.5, 0.0, 0.5, 1.0))
                .abs()
                .max_element()
                < 1e-6
        );
    }
}
