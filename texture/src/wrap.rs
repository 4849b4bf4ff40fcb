//! [`Wrap`]: what a texel index outside the image reads.

/// How texel indices outside `0..size` map into the image, applied per index (so also to the
/// neighbours a bilinear lookup reads at the border).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Wrap {
    /// The image tiles the plane: index `i` reads `i mod size` (Euclidean).
    #[default]
    Repeat,
    /// Indices are clamped to the edge texels.
    Clamp,
    /// The image tiles the plane mirrored every other tile: `-1` reads `0`, `size` reads
    /// `size - 1`.
    Mirror,
}

impl Wrap {
    /// The in-image index `index` reads, for a side of `size` texels (`size` 0 is read as 1).
    pub fn apply(self, index: i64, size: u32) -> usize {
        let size = i64::from(size.max(1));
        let wrapped = match self {
            Self::Repeat => index.rem_euclid(size),
            Self::Clamp => index.clamp(0, size - 1),
            Self::Mirror => {
                let m = index.rem_euclid(2 * size);
                if m < size { m } else { 2 * size - 1 - m }
            }
        };
        // `wrapped` is in 0..size, and size fits u32.
        wrapped as usize
    }
}

#[cfg(test)]
mod tests {
    use super::Wrap;

    #[test]
    fn borders() {
        let n = 4;
        assert_eq!(Wrap::Repeat.apply(-1, n), 3);
        assert_eq!(Wrap::Repeat.apply(4, n), 0);
        assert_eq!(Wrap::Repeat.apply(-9, n), 3);
        assert_eq!(Wrap::Clamp.apply(-5, n), 0);
        assert_eq!(Wrap::Clamp.apply(4, n), 3);
        assert_eq!(Wrap::Clamp.apply(i64::MAX, n), 3);
        assert_eq!(Wrap::Mirror.apply(-1, n), 0);
        assert_eq!(Wrap::Mirror.apply(-4, n), 3);
        assert_eq!(Wrap::Mirror.apply(-5, n), 3);
        assert_eq!(Wrap::Mirror.apply(4, n), 3);
        assert_eq!(Wrap::Mirror.apply(7, n), 0);
        assert_eq!(Wrap::Mirror.apply(8, n), 0);
        assert_eq!(Wrap::Mirror.apply(i64::MIN, n), Wrap::Mirror.apply(0, n));
        assert_eq!(Wrap::Repeat.apply(5, 0), 0);
    }
}
