//! A uniform grid over balls, for the questions about media that must not cost O(N) each:
//! which ball contains a point, and whether any two balls overlap.
//!
//! Media are balls that may not overlap, so a cell of about the balls' typical size holds a
//! bounded number of them and both questions take near-constant time per ball or point. The
//! cell size adapts to the balls' count and extent, and the grid never has more than a fixed
//! multiple of N entries unless single balls span many cells (then the cost is that of the
//! cells they cover).

use std::collections::HashMap;

use glam::{DVec3, IVec3};

/// Balls (centre, radius) binned into cubic cells.
#[derive(Debug, Clone, Default)]
pub struct BallGrid {
    balls: Vec<(DVec3, f64)>,
    cell: f64,
    cells: HashMap<IVec3, Vec<u32>>,
    /// The box around all balls: points outside it need no lookup.
    lo: DVec3,
    hi: DVec3,
}

/// Most cells one ball is entered into along an axis before the grid is made coarser.
const MAX_SPAN: f64 = 64.0;

impl BallGrid {
    /// Bins `balls`.
    pub fn new(balls: Vec<(DVec3, f64)>) -> BallGrid {
        if balls.is_empty() {
            return BallGrid::default();
        }
        let (lo, hi) = balls.iter().fold(
            (DVec3::INFINITY, DVec3::NEG_INFINITY),
            |(lo, hi), &(c, r)| (lo.min(c - r), hi.max(c + r)),
        );
        let extent = (hi - lo).max_element().max(f64::MIN_POSITIVE);
        let n = balls.len() as f64;
        // About one ball per cell for balls spread through their bounds; never finer than a
        // ball's diameter over MAX_SPAN, so that no ball fills more than MAX_SPAN³ cells.
        let largest = balls.iter().map(|b| b.1).fold(0.0, f64::max);
        let cell = (extent / n.cbrt()).max(2.0 * largest / MAX_SPAN);
        let mut grid = BallGrid {
            balls,
            cell,
            cells: HashMap::new(),
            lo,
            hi,
        };
        for i in 0..grid.balls.len() {
            let (c, r) = grid.balls[i];
            let (a, b) = (grid.key(c - r), grid.key(c + r));
            for z in a.z..=b.z {
                for y in a.y..=b.y {
                    for x in a.x..=b.x {
                        grid.cells
                            .entry(IVec3::new(x, y, z))
                            .or_default()
                            .push(i as u32);
                    }
                }
            }
        }
        grid
    }

    /// The cell of `p`.
    fn key(&self, p: DVec3) -> IVec3 {
        let q = (p / self.cell).floor();
        // Coordinates far beyond the grid clamp to its range (no such ball exists there).
        let clamp = |v: f64| v.clamp(f64::from(i32::MIN / 2), f64::from(i32::MAX / 2)) as i32;
        IVec3::new(clamp(q.x), clamp(q.y), clamp(q.z))
    }

    /// The balls whose cells hold `p`: a superset of those that contain it.
    pub fn candidates(&self, p: DVec3) -> &[u32] {
        // (a NaN or infinite point is outside too; an empty grid has no cells)
        if !(p.cmpge(self.lo).all() && p.cmple(self.hi).all()) {
            return &[];
        }
        self.cells.get(&self.key(p)).map_or(&[], Vec::as_slice)
    }

    /// The first ball `j` (in order) that overlaps an earlier ball `i < j`, as `(i, j)`: balls
    /// overlap when their centres are closer than the sum of their radii.
    pub fn first_overlap(&self) -> Option<(usize, usize)> {
        let mut best: Option<(usize, usize)> = None;
        for list in self.cells.values() {
            for (k, &j) in list.iter().enumerate() {
                let (cj, rj) = self.balls[j as usize];
                for &i in &list[..k] {
                    let (ci, ri) = self.balls[i as usize];
                    if ci.distance(cj) < ri + rj {
                        let pair = (i.min(j) as usize, i.max(j) as usize);
                        if best.is_none_or(|b| (pair.1, pair.0) < (b.1, b.0)) {
                            best = Some(pair);
                        }
                    }
                }
            }
        }
        best
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Balls on a lattice of spacing 3, radius 1: none overlap.
    fn lattice(n: i32) -> Vec<(DVec3, f64)> {
        let mut v = Vec::new();
        for x in 0..n {
            for y in 0..n {
                for z in 0..n {
                    v.push((3.0 * DVec3::new(x.into(), y.into(), z.into()), 1.0));
                }
            }
        }
        v
    }

    #[test]
    fn finds_the_containing_ball_among_thousands() {
        let balls = lattice(12);
        let grid = BallGrid::new(balls.clone());
        for (i, &(c, _)) in balls.iter().enumerate().step_by(37) {
            let p = c + DVec3::new(0.5, -0.4, 0.3);
            let hits: Vec<u32> = grid
                .candidates(p)
                .iter()
                .copied()
                .filter(|&j| balls[j as usize].0.distance(p) < 1.0)
                .collect();
            assert_eq!(hits, vec![i as u32]);
            // Near-constant work: a handful of candidates, not thousands.
            assert!(
                grid.candidates(p).len() <= 8,
                "{}",
                grid.candidates(p).len()
            );
        }
        assert!(grid.candidates(DVec3::splat(-100.0)).is_empty());
        assert!(grid.candidates(DVec3::NAN).is_empty());
    }

    #[test]
    fn overlap_is_the_first_pair_in_file_order() {
        let mut balls = lattice(10);
        assert_eq!(BallGrid::new(balls.clone()).first_overlap(), None);
        // Two late balls overlap earlier ones; the earliest second member is reported.
        balls.push((DVec3::new(1.5, 0.0, 0.0), 0.6));
        balls.push((DVec3::new(0.0, 1.9, 0.0), 1.0));
        let n = balls.len();
        assert_eq!(
            BallGrid::new(balls.clone()).first_overlap(),
            Some((0, n - 2))
        );
        // Touching is not overlapping.
        let touching = vec![(DVec3::ZERO, 1.0), (DVec3::new(2.0, 0.0, 0.0), 1.0)];
        assert_eq!(BallGrid::new(touching).first_overlap(), None);
    }

    #[test]
    fn a_huge_ball_among_small_ones_stays_bounded() {
        let mut balls = lattice(6);
        balls.push((DVec3::splat(1000.0), 500.0));
        let grid = BallGrid::new(balls.clone());
        let entries: usize = grid.cells.values().map(Vec::len).sum();
        assert!(entries < 100 * balls.len(), "{entries} entries");
        assert_eq!(grid.first_overlap(), None);
        assert!(
            grid.candidates(DVec3::splat(1000.0))
                .contains(&(balls.len() as u32 - 1))
        );
    }
}
