//! [`Texture`]: a MIP pyramid of one image, with trilinear lookup.

use std::path::Path;
use std::sync::{Arc, LazyLock};

use glam::{Vec2, Vec4};

use crate::error::TextureError;
use crate::level::{Layout, Level, SampleFormat, Samples};
use crate::mipmap;
use crate::wrap::Wrap;

/// A MIP pyramid of one image and the wrap mode its lookups use.
///
/// Level 0 is the image itself; each further level halves both sides (rounding down, never
/// below 1) down to 1x1. All values returned are linear. See the [crate] documentation for the
/// (u, v) convention.
#[derive(Clone, Debug)]
pub struct Texture {
    /// Finest first; never empty.
    levels: Vec<Level>,
    layout: Layout,
    wrap: Wrap,
}

impl Texture {
    /// A texture of `width` x `height` linear RGBA texels, row 0 the TOP row of the image.
    ///
    /// It is stored as `f32`: RGBA if any alpha differs from 1 (then [`has_alpha`](Self::has_alpha)),
    /// RGB otherwise. Input [`try_from_rgba`](Self::try_from_rgba) refuses (a side of 0 or over
    /// [`MAX_SIDE`](crate::MAX_SIDE), or `texels.len() != width * height`) gives a copy of the
    /// [`placeholder`] checkerboard instead, so it is visible, never a panic.
    pub fn from_rgba(width: u32, height: u32, texels: Vec<[f32; 4]>, wrap: Wrap) -> Texture {
        Self::try_from_rgba(width, height, texels, wrap)
            .unwrap_or_else(|_| (*placeholder()).clone())
    }

    /// [`from_rgba`](Self::from_rgba), with an error (path `<memory>`) instead of the
    /// placeholder for a bad size.
    pub fn try_from_rgba(
        width: u32,
        height: u32,
        texels: Vec<[f32; 4]>,
        wrap: Wrap,
    ) -> Result<Texture, TextureError> {
        let path = Path::new("<memory>");
        TextureError::check_size(path, width.into(), height.into())?;
        let expected = width as usize * height as usize;
        if texels.len() != expected {
            return Err(TextureError::BadSize {
                path: path.to_owned(),
                reason: format!("{} texels for a {width}x{height} image", texels.len()),
            });
        }
        let alpha = texels.iter().any(|t| t[3] != 1.0);
        let samples: Vec<f32> = if alpha {
            texels.into_iter().flatten().collect()
        } else {
            texels
                .into_iter()
                .flat_map(|[r, g, b, _]| [r, g, b])
                .collect()
        };
        let layout = Layout {
            format: SampleFormat::Float32,
            channels: if alpha { 4 } else { 3 },
        };
        Ok(Self::from_level(
            Level {
                width,
                height,
                samples: Samples::F32(samples),
            },
            layout,
            wrap,
        ))
    }

    /// The texture whose level 0 is `base`, its sizes already checked and its samples
    /// `width * height * layout.channels`.
    pub(crate) fn from_level(base: Level, layout: Layout, wrap: Wrap) -> Texture {
        Texture {
            levels: mipmap::build(base, layout),
            layout,
            wrap,
        }
    }

    /// Width of level 0 in texels.
    pub fn width(&self) -> u32 {
        self.levels.first().map_or(1, |l| l.width)
    }

    /// Height of level 0 in texels.
    pub fn height(&self) -> u32 {
        self.levels.first().map_or(1, |l| l.height)
    }

    /// Number of MIP levels, `floor(log2(max(width, height))) + 1`.
    pub fn levels(&self) -> usize {
        self.levels.len()
    }

    /// The width and height of MIP level `level` (clamped to the last).
    pub fn level_size(&self, level: usize) -> (u32, u32) {
        self.level(level).map_or((1, 1), |l| (l.width, l.height))
    }

    /// Whether the source had an alpha channel (grey + alpha or RGBA).
    pub fn has_alpha(&self) -> bool {
        self.layout.has_alpha()
    }

    /// Channels stored per texel: 1 grey, 2 grey + alpha, 3 RGB, 4 RGBA.
    pub fn channels(&self) -> usize {
        self.layout.channels
    }

    /// How samples are stored.
    pub fn sample_format(&self) -> SampleFormat {
        self.layout.format
    }

    /// The wrap mode lookups use.
    pub fn wrap(&self) -> Wrap {
        self.wrap
    }

    /// Bytes the samples of all levels take (about 4/3 of level 0's).
    pub fn bytes(&self) -> usize {
        self.levels.iter().map(Level::bytes).sum()
    }

    /// The continuous MIP level for a filter width of `footprint` in (u, v) units, 1 being the
    /// whole texture: `log2(footprint * max(width, height))`, clamped to `[0, levels - 1]`.
    /// A footprint of 0 or less, or NaN, gives 0.
    pub fn level_for(&self, footprint: f32) -> f32 {
        if footprint.is_nan() || footprint <= 0.0 {
            return 0.0;
        }
        let side = self.width().max(self.height()) as f32;
        let top = (self.levels() - 1) as f32;
        let level = (footprint * side).log2();
        if level.is_nan() {
            0.0
        } else {
            level.clamp(0.0, top)
        }
    }

    /// The filtered linear value at `uv` for a filter width `footprint` (see
    /// [`level_for`](Self::level_for)): bilinear in the two levels around that level, blended
    /// linearly by its fraction; the wrap mode applies to every texel read. A non-finite `u`
    /// or `v` is read as 0.
    pub fn lookup(&self, uv: Vec2, footprint: f32) -> Vec4 {
        let level = self.level_for(footprint);
        let fine = level.floor();
        let t = level - fine;
        let fine = fine as usize;
        let a = self.bilinear(fine, uv);
        if t > 0.0 && fine + 1 < self.levels() {
            a.lerp(self.bilinear(fine + 1, uv), t)
        } else {
            a
        }
    }

    /// The bilinear value of level `level` at `uv`.
    fn bilinear(&self, level: usize, uv: Vec2) -> Vec4 {
        let (w, h) = self.level_size(level);
        let finite = |x: f32| if x.is_finite() { f64::from(x) } else { 0.0 };
        // Continuous texel coordinates with texel centres at integers; image row 0 is v = 1.
        let s = finite(uv.x) * f64::from(w) - 0.5;
        let t = (1.0 - finite(uv.y)) * f64::from(h) - 0.5;
        let (x0, y0) = (s.floor(), t.floor());
        let (fx, fy) = ((s - x0) as f32, (t - y0) as f32);
        // `as` saturates; the neighbours are computed saturating too.
        let (x0, y0) = (x0 as i64, y0 as i64);
        let (x1, y1) = (x0.saturating_add(1), y0.saturating_add(1));
        let top = self
            .texel(level, x0, y0)
            .lerp(self.texel(level, x1, y0), fx);
        let bottom = self
            .texel(level, x0, y1)
            .lerp(self.texel(level, x1, y1), fx);
        top.lerp(bottom, fy)
    }

    /// The linear value of texel (`x`, `y`) of level `level` (clamped to the last level), the
    /// wrap mode applied to `x` and `y`; `y` counts from the TOP row. Grey texels read
    /// `(g, g, g, a)`; without alpha, a is 1.
    pub fn texel(&self, level: usize, x: i64, y: i64) -> Vec4 {
        let Some(l) = self.level(level) else {
            return Vec4::ZERO;
        };
        let (x, y) = (self.wrap.apply(x, l.width), self.wrap.apply(y, l.height));
        let c = self.layout.channels;
        let base = (y * l.width as usize + x) * c;
        let v = |i: usize| l.linear(base + i, self.layout);
        match c {
            1 => Vec4::new(v(0), v(0), v(0), 1.0),
            2 => Vec4::new(v(0), v(0), v(0), v(1)),
            3 => Vec4::new(v(0), v(1), v(2), 1.0),
            _ => Vec4::new(v(0), v(1), v(2), v(3)),
        }
    }

    /// Level `level`, clamped to the last.
    fn level(&self, level: usize) -> Option<&Level> {
        self.levels
            .get(level.min(self.levels.len().saturating_sub(1)))
    }
}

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

    fn grey(values: &[f32]) -> Vec<[f32; 4]> {
        values.iter().map(|&g| [g, g, g, 1.0]).collect()
    }

    #[test]
    fn level_for_256() {
        let t = Texture::from_rgba(256, 256, vec![[0.5; 4]; 256 * 256], Wrap::Repeat);
        assert_eq!(t.levels(), 9);
        for (footprint, want) in [
            (1.0 / 256.0, 0.0),
            (1.0 / 64.0, 2.0),
            (1.0, 8.0),
            (4.0, 8.0),
            (1e-9, 0.0),
        ] {
            assert!(
                (t.level_for(footprint) - want).abs() < 1e-6,
                "{footprint}: {}",
                t.level_for(footprint)
            );
        }
        assert_eq!(t.level_for(0.0), 0.0);
        assert_eq!(t.level_for(-1.0), 0.0);
        assert_eq!(t.level_for(f32::NAN), 0.0);
        assert_eq!(t.level_for(f32::INFINITY), 8.0);
    }

    /// A 2x2 black/white checkerboard: level 1 is its average, 0.5, and a lookup with a
    /// whole-texture footprint reads it anywhere; halfway between levels blends the two.
    #[test]
    fn level_one_of_checkerboard_is_average() {
        let t = Texture::from_rgba(2, 2, grey(&[0.0, 1.0, 1.0, 0.0]), Wrap::Repeat);
        assert_eq!(t.levels(), 2);
        assert!(
            (t.texel(1, 0, 0) - Vec4::new(0.5, 0.5, 0.5, 1.0))
                .abs()
                .max_element()
                < 1e-6
        );
        for uv in [
            Vec2::new(0.25, 0.25),
            Vec2::new(0.75, 0.25),
            Vec2::new(0.1, 0.9),
        ] {
            let v = t.lookup(uv, 1.0);
            assert!(
                (v - Vec4::new(0.5, 0.5, 0.5, 1.0)).abs().max_element() < 1e-6,
                "{uv}: {v}"
            );
        }
        // Texel centre (0, 0) (black) at level 0; a footprint of 1/sqrt(2) texture is level 0.5.
        assert!(t.lookup(Vec2::new(0.25, 0.75), 0.0).x.abs() < 1e-6);
        let half = t.lookup(Vec2::new(0.25, 0.75), std::f32::consts::FRAC_1_SQRT_2);
        assert!((half.x - 0.25).abs() < 1e-5, "{half}");
    }

    /// Non-power-of-two sides: 3 -> 1 is the mean of three, 5 -> 2 weighs 0.4, 0.4, 0.2.
    #[test]
    fn odd_sizes_filter_with_box_weights() {
        let t = Texture::from_rgba(3, 1, grey(&[0.0, 0.3, 0.6]), Wrap::Repeat);
        assert_eq!(t.levels(), 2);
        assert!((t.texel(1, 0, 0).x - 0.3).abs() < 1e-6);
        let t = Texture::from_rgba(
            5,
            3,
            grey(&[1.0, 2.0, 3.0, 4.0, 5.0].repeat(3)),
            Wrap::Repeat,
        );
        assert_eq!(t.levels(), 3);
        assert_eq!(t.level_size(1), (2, 1));
        assert!((t.texel(1, 0, 0).x - (0.4 + 0.8 + 0.6)).abs() < 1e-5);
        assert!((t.texel(1, 1, 0).x - (0.6 + 1.6 + 2.0)).abs() < 1e-5);
        assert_eq!(t.level_size(2), (1, 1));
        assert!((t.texel(2, 0, 0).x - 3.0).abs() < 1e-5);
    }

    /// A 4x1 row 0, 1, 2, 3 read halfway between texels beyond each edge: u = -0.25 reads the
    /// texel pair (-2, -1), u = 1.25 the pair (4, 5).
    #[test]
    fn wrap_modes_outside_unit_square() {
        let row = grey(&[0.0, 1.0, 2.0, 3.0]);
        let at = |wrap, u| {
            Texture::from_rgba(4, 1, row.clone(), wrap)
                .lookup(Vec2::new(u, 0.5), 0.0)
                .x
        };
        let cases = [
            (Wrap::Repeat, -0.25, 2.5),
            (Wrap::Repeat, 1.25, 0.5),
            (Wrap::Clamp, -0.25, 0.0),
            (Wrap::Clamp, 1.25, 3.0),
            (Wrap::Mirror, -0.25, 0.5),
            (Wrap::Mirror, 1.25, 2.5),
        ];
        for (wrap, u, want) in cases {
            let got = at(wrap, u);
            assert!(
                (got - want).abs() < 1e-5,
                "{wrap:?} at u = {u}: {got}, want {want}"
            );
        }
    }

    /// Texel reads at and past the borders for Mirror and Clamp, on a 3x2 image.
    #[test]
    fn mirror_and_clamp_texels_at_borders() {
        let values: Vec<f32> = (0..6).map(|i| i as f32).collect();
        let mirror = Texture::from_rgba(3, 2, grey(&values), Wrap::Mirror);
        let clamp = Texture::from_rgba(3, 2, grey(&values), Wrap::Clamp);
        for (x, y, m, c) in [
            (-1, 0, 0.0, 0.0),
            (3, 0, 2.0, 2.0),
            (4, 1, 4.0, 5.0),
            (0, -1, 0.0, 0.0),
            (2, 2, 5.0, 5.0),
            (-2, 3, 1.0, 3.0),
        ] {
            assert_eq!(mirror.texel(0, x, y).x, m, "mirror ({x}, {y})");
            assert_eq!(clamp.texel(0, x, y).x, c, "clamp ({x}, {y})");
        }
        // Bilinear at the left edge: clamp reads the edge texel; mirror too (texel -1 = 0).
        assert_eq!(clamp.lookup(Vec2::new(0.0, 0.75), 0.0).x, 0.0);
        assert_eq!(mirror.lookup(Vec2::new(0.0, 0.75), 0.0).x, 0.0);
        assert_eq!(clamp.lookup(Vec2::new(1.0, 0.25), 0.0).x, 5.0);
    }

    /// Row 0 (the top) is read at v near 1, the bottom row at v near 0.
    #[test]
    fn v_points_up() {
        let t = Texture::from_rgba(1, 4, grey(&[0.9, 0.6, 0.3, 0.1]), Wrap::Clamp);
        assert!((t.lookup(Vec2::new(0.5, 0.875), 0.0).x - 0.9).abs() < 1e-6);
        assert!((t.lookup(Vec2::new(0.5, 0.999), 0.0).x - 0.9).abs() < 1e-6);
        assert!((t.lookup(Vec2::new(0.5, 0.125), 0.0).x - 0.1).abs() < 1e-6);
        assert!((t.lookup(Vec2::new(0.5, 0.625), 0.0).x - 0.6).abs() < 1e-6);
    }

    #[test]
    fn bad_input_gives_placeholder_or_error() {
        assert!(Texture::try_from_rgba(0, 4, vec![], Wrap::Repeat).is_err());
        assert!(Texture::try_from_rgba(2, 2, vec![[0.0; 4]; 3], Wrap::Repeat).is_err());
        let e = Texture::try_from_rgba(40_000, 1, vec![], Wrap::Repeat).unwrap_err();
        assert!(
            matches!(e, TextureError::TooLarge { width: 40_000, .. }),
            "{e}"
        );
        let t = Texture::from_rgba(2, 2, vec![[0.0; 4]; 3], Wrap::Clamp);
        assert_eq!((t.width(), t.height()), (8, 8));
        assert_eq!(t.texel(0, 0, 0), Vec4::new(1.0, 0.0, 1.0, 1.0));
        // Non-finite uv reads as 0, not NaN.
        let t = Texture::from_rgba(2, 2, grey(&[0.2; 4]), Wrap::Repeat);
        assert!((t.lookup(Vec2::new(f32::NAN, f32::INFINITY), 0.0).x - 0.2).abs() < 1e-6);
        assert!((t.lookup(Vec2::new(1e30, -1e30), 0.0).x - 0.2).abs() < 1e-6);
        assert_eq!(t.texel(99, 0, 0), t.texel(1, 0, 0));
    }

    #[test]
    fn alpha_and_memory() {
        let opaque = Texture::from_rgba(4, 4, vec![[0.1, 0.2, 0.3, 1.0]; 16], Wrap::Repeat);
        assert!(!opaque.has_alpha());
        assert_eq!(opaque.channels(), 3);
        assert_eq!(opaque.bytes(), (16 + 4 + 1) * 3 * 4);
        let cutout = Texture::from_rgba(4, 4, vec![[0.1, 0.2, 0.3, 0.5]; 16], Wrap::Repeat);
        assert!(cutout.has_alpha());
        assert_eq!(cutout.bytes(), (16 + 4 + 1) * 4 * 4);
        assert_eq!(cutout.texel(2, 0, 0), Vec4::new(0.1, 0.2, 0.3, 0.5));
    }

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
