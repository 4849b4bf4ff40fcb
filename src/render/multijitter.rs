//! Correlated multi-jittered film positions [Kensler13]: the `n` samples of a pixel on a grid of
//! m × k cells (m ≈ √n columns, m k ≥ n) with at most one point per cell and, in each of the
//! m k thin columns and thin rows, at most one point (the "N-rooks" property; for n = m k,
//! exactly one). Each sample on its own is uniform over the pixel. The offsets inside the cells
//! are shared along a grid row or column, shuffled once, then jittered ("correlated"), which
//! spreads the points more evenly than independent shuffles. This is the pattern Mitsuba's
//! `multijitter` sampler draws.
//!
//! Film positions are where it pays: a pixel on a silhouette integrates an edge, and
//! multi-jittering estimates an edge's coverage with lower squared error than hash-scrambled
//! Sobol points (the sampler's tests hold it to that; docs/benchmarks.md has the numbers).
//!
//! [Kensler13] A. Kensler, "Correlated Multi-Jittered Sampling", Pixar Technical Memo 13-01
//! (2013).
//!
//! ```
//! use metarender::render::multijitter::Pattern;
//! let pattern = Pattern::new(16, 7);
//! let pts: Vec<_> = (0..16).map(|s| pattern.point(s)).collect();
//! // one point in each of the 4×4 cells
//! for cx in 0..4 {
//!     for cy in 0..4 {
//!         let inside = |p: &glam::Vec2| (p.x * 4.0) as u32 == cx && (p.y * 4.0) as u32 == cy;
//!         assert_eq!(pts.iter().filter(|p| inside(p)).count(), 1);
//!     }
//! }
//! ```

use glam::Vec2;

use crate::util::hash::{ONE_MINUS_EPSILON, mix};

/// A permutation of [0, n) keyed by `key` (a hash), evaluated at `i` < n: a bijection of the
/// words of ⌈log₂ n⌉ bits (three rounds of xor with a key, multiplication by an odd number and
/// an xor-shift, each bijective on those bits; the rounds' keys are rotations of `key`),
/// walked along its cycle until it lands below n.
fn permute(i: u32, n: u32, key: u64) -> u32 {
    debug_assert!(i < n);
    let mask = n.checked_next_power_of_two().map_or(u32::MAX, |p| p - 1);
    let shift = (u32::BITS - mask.leading_zeros()) / 2 + 1;
    let mut x = i;
    loop {
        for r in 0..3 {
            let k = key.rotate_left(21 * r);
            x ^= k as u32 & mask;
            x = x.wrapping_mul((k >> 32) as u32 | 1) & mask;
            x ^= x >> shift;
        }
        if x < n {
            return x;
        }
    }
}

/// A 24-bit fraction in [0, 1).
fn unit(bits: u64) -> f32 {
    (bits & 0xff_ffff) as f32 / (1u32 << 24) as f32
}

/// One pixel's pattern of `n` film positions, keyed by a hash of the seed and the pixel: made
/// once per pixel and kept across its samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Pattern {
    n: u32,
    /// Columns and rows of cells.
    m: u32,
    rows: u32,
    /// Keys of the cells' order, of the shuffles along columns and rows, and of the jitter.
    keys: [u64; 4],
}

impl Pattern {
    /// The pattern of `n` points keyed by `key` (`n` ≥ 1).
    pub fn new(n: u32, key: u64) -> Pattern {
        let n = n.max(1);
        let m = ((n as f32).sqrt().round() as u32).max(1);
        let k = |j: u64| mix(key ^ j.wrapping_mul(0xd1b5_4a32_d192_ed03));
        Pattern {
            n,
            m,
            rows: n.div_ceil(m),
            keys: [k(1), k(2), k(3), k(4)],
        }
    }

    /// How many points the pattern has.
    pub fn count(&self) -> u32 {
        self.n
    }

    /// Point `s` (< the count).
    pub fn point(&self, s: u32) -> Vec2 {
        debug_assert!(s < self.n);
        let (m, rows) = (self.m, self.rows);
        // The cell of the sample: one of the m · rows cells (n of them are used), in an order
        // of its own. Drawing from all the cells, rather than from the first n as [Kensler13]
        // does, keeps each sample uniform over the pixel when n is not m · rows (Kensler's last
        // row is short, which weighs the pixel unevenly: a filter that is no longer a box).
        // The offsets are shared along the cell's row and its column.
        let s = permute(s, m * rows, self.keys[0]);
        let (col, row) = (s % m, s / m);
        let sx = permute(col, m, self.keys[1]);
        let sy = permute(row, rows, self.keys[2]);
        let j = mix(self.keys[3] ^ u64::from(s));
        let (jx, jy) = (unit(j >> 40), unit(j));
        let x = (col as f32 + (sy as f32 + jx) / rows as f32) / m as f32;
        let y = (row as f32 + (sx as f32 + jy) / m as f32) / rows as f32;
        Vec2::new(x.min(ONE_MINUS_EPSILON), y.min(ONE_MINUS_EPSILON))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn permutations_are_permutations() {
        for n in 1..300u32 {
            for key in [0u64, 1, 0xdead_beef, u64::MAX] {
                let mut seen = vec![false; n as usize];
                for i in 0..n {
                    let p = permute(i, n, key);
                    assert!(p < n && !seen[p as usize], "n = {n}, key {key}: {i} → {p}");
                    seen[p as usize] = true;
                }
            }
        }
    }

    #[test]
    fn one_point_per_cell_and_per_thin_column_and_row() {
        for n in [1u32, 2, 3, 7, 12, 16, 63, 64, 100, 1000] {
            for key in [3u64, 77, 0x1234_5678_9abc] {
                let pattern = Pattern::new(n, key);
                let pts: Vec<Vec2> = (0..n).map(|s| pattern.point(s)).collect();
                assert!(
                    pts.iter()
                        .all(|p| p.cmpge(Vec2::ZERO).all() && p.cmplt(Vec2::ONE).all())
                );
                let m = ((n as f32).sqrt().round() as u32).max(1);
                let rows = n.div_ceil(m);
                let count = |f: &dyn Fn(&Vec2) -> u32, cells: u32| {
                    let mut c = vec![0u32; cells as usize];
                    pts.iter().for_each(|p| c[f(p) as usize] += 1);
                    c
                };
                let cells = count(
                    &|p| (p.y * rows as f32) as u32 * m + (p.x * m as f32) as u32,
                    m * rows,
                );
                assert!(cells.iter().all(|&c| c <= 1), "n = {n}: cells {cells:?}");
                let thin = m * rows;
                let cols = count(&|p| (p.x * thin as f32) as u32, thin);
                let rws = count(&|p| (p.y * thin as f32) as u32, thin);
                assert!(cols.iter().all(|&c| c <= 1), "n = {n}: columns {cols:?}");
                assert!(rws.iter().all(|&c| c <= 1), "n = {n}: rows {rws:?}");
            }
        }
    }

    #[test]
    fn every_sample_is_uniform_over_the_pixel() {
        // Counts that fill no grid (32 on 6 × 6 cells, 7 on 3 × 3) as well as one that does: the
        // points of 2,000 patterns, pooled and one sample alone, fall into each sixth of the
        // pixel's width and height as often as uniform points would (5σ; a short last row of
        // cells, as in [Kensler13], puts 2/32 instead of 1/6 of them in the top sixth)
        for n in [32u32, 7, 64] {
            let mut pooled = [[0u32; 6]; 2];
            let mut last = [[0u32; 6]; 2];
            for key in 0..2000u64 {
                let pattern = Pattern::new(n, mix(key));
                for s in 0..n {
                    let p = pattern.point(s);
                    for (axis, v) in [p.x, p.y].into_iter().enumerate() {
                        pooled[axis][(v * 6.0) as usize] += 1;
                        if s == n - 1 {
                            last[axis][(v * 6.0) as usize] += 1;
                        }
                    }
                }
            }
            for (counts, total) in [(pooled, 2000.0 * n as f64), (last, 2000.0)] {
                let want = total / 6.0;
                let sigma = (total * (1.0 / 6.0) * (5.0 / 6.0)).sqrt();
                for axis in counts {
                    for c in axis {
                        let off = (f64::from(c) - want).abs();
                        assert!(
                            off < 5.0 * sigma,
                            "n = {n}: {axis:?} against {want:.0} each"
                        );
                    }
                }
            }
        }
    }
}
