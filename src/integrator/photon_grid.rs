//! A spatial hash grid over one iteration's photons: [`PhotonGrid`], rebuilt per iteration
//! into the same buffers, so its memory is bounded by the largest iteration (it never grows
//! past it).
//!
//! Cells are cubes of side `h`; a cell's photons are found through a hash table of
//! `2^k ≥ photons` buckets, as in pbrt-v3 §16.2.5 (SPPM's grid; the hash of Teschner et al.
//! 2003). pbrt hashes the visible points and looks photons up; this grid hashes the photons and
//! each visible point gathers, so pixels accumulate without atomics. Building sorts (bucket, photon index) pairs, so the order in
//! which a lookup visits photons depends only on the photons, never on the thread count.
//!
//! ```
//! use glam::Vec3;
//! use metarender::integrator::photon_grid::PhotonGrid;
//! let mut grid = PhotonGrid::default();
//! let points = [Vec3::ZERO, Vec3::new(0.05, 0.0, 0.0), Vec3::new(3.0, 0.0, 0.0)];
//! grid.build(&points, 0.2);
//! let mut near = Vec::new();
//! grid.within(&points, Vec3::ZERO, 0.1, |i| near.push(i));
//! assert_eq!(near, [0, 1]);
//! ```

use glam::{IVec3, Vec3};
use rayon::prelude::*;

/// A hash grid over points, reusing its buffers from one build to the next.
#[derive(Debug, Default)]
pub struct PhotonGrid {
    /// Cell side.
    h: f32,
    /// (bucket, point index), sorted.
    keys: Vec<(u32, u32)>,
    /// `offsets[b]..offsets[b + 1]` are bucket b's entries in `keys`.
    offsets: Vec<u32>,
}

impl PhotonGrid {
    /// Rebuilds the grid over `points` with cells of side `h` (> 0), reusing the buffers.
    pub fn build(&mut self, points: &[Vec3], h: f32) {
        debug_assert!(h > 0.0);
        self.h = h;
        let buckets = points.len().next_power_of_two().max(1);
        let mask = (buckets - 1) as u32;
        self.keys.clear();
        self.keys.par_extend(
            points
                .par_iter()
                .enumerate()
                .map(|(i, &p)| (hash(cell(p, h)) & mask, i as u32)),
        );
        self.keys.par_sort_unstable();
        self.offsets.clear();
        self.offsets.resize(buckets + 1, 0);
        for &(b, _) in &self.keys {
            self.offsets[b as usize + 1] += 1;
        }
        for b in 0..buckets {
            self.offsets[b + 1] += self.offsets[b];
        }
    }

    /// Calls `found(i)` for every point `points[i]` (the points the grid was built over) closer
    /// to `p` than `r` (≤ h/2, so the ball meets at most 2 × 2 × 2 cells), in a fixed order.
    pub fn within(&self, points: &[Vec3], p: Vec3, r: f32, mut found: impl FnMut(usize)) {
        if self.keys.is_empty() {
            return;
        }
        debug_assert!(r <= 0.5 * self.h * (1.0 + 1e-6), "{r} > {}/2", self.h);
        let mask = (self.offsets.len() - 2) as u32;
        let (lo, hi) = (
            cell(p - Vec3::splat(r), self.h),
            cell(p + Vec3::splat(r), self.h),
        );
        // The distinct buckets of the (at most 8) cells: two cells may share a bucket.
        let mut buckets = [u32::MAX; 8];
        let mut n = 0;
        for z in lo.z..=hi.z {
            for y in lo.y..=hi.y {
                for x in lo.x..=hi.x {
                    let b = hash(IVec3::new(x, y, z)) & mask;
                    if n < buckets.len() && !buckets[..n].contains(&b) {
                        buckets[n] = b;
                        n += 1;
                    }
                }
            }
        }
        buckets[..n].sort_unstable();
        let r2 = r * r;
        for &b in &buckets[..n] {
            let range = self.offsets[b as usize] as usize..self.offsets[b as usize + 1] as usize;
            for &(_, i) in &self.keys[range] {
                if points[i as usize].distance_squared(p) < r2 {
                    found(i as usize);
                }
            }
        }
    }
}

/// The integer cell of `p` in cells of side `h`.
fn cell(p: Vec3, h: f32) -> IVec3 {
    // Saturating float → int casts keep far-away points in (clamped) cells.
    (p / h).floor().as_ivec3()
}

/// A hash of a cell (Teschner et al., "Optimized spatial hashing for collision detection of
/// deformable objects", VMV 2003).
fn hash(c: IVec3) -> u32 {
    (c.x as u32).wrapping_mul(73_856_093)
        ^ (c.y as u32).wrapping_mul(19_349_663)
        ^ (c.z as u32).wrapping_mul(83_492_791)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_exactly_the_points_in_the_ball_once_each() {
        // A seeded cloud; brute force is the truth.
        let mut s = 1u64;
        let mut next = || {
            s = s.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
            (s >> 40) as f32 / (1u64 << 24) as f32
        };
        let points: Vec<Vec3> = (0..5000)
            .map(|_| Vec3::new(next(), next(), next()) * 4.0 - 2.0)
            .collect();
        let mut grid = PhotonGrid::default();
        for h in [0.05f32, 0.3, 1.0] {
            grid.build(&points, h);
            for q in points.iter().step_by(97) {
                let r = 0.5 * h;
                let mut got = Vec::new();
                grid.within(&points, *q, r, |i| got.push(i));
                got.sort_unstable();
                let want: Vec<usize> = (0..points.len())
                    .filter(|&i| points[i].distance_squared(*q) < r * r)
                    .collect();
                assert_eq!(got, want, "h = {h}");
            }
        }
    }
}
