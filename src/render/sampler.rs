//! Per-sample random numbers that depend only on (seed, pixel, sample index).
//!
//! A sample's film position is its point of the pixel's multi-jittered pattern
//! ([`Sampler::film_2d`], [`crate::render::multijitter`]). Every other dimension pair
//! [`Sampler`] draws from a shuffled, Owen-scrambled Sobol (0,2)-sequence
//! [Burley20]: sample `i` of a pixel takes point `shuffle(i)` of the sequence, scrambled with a
//! hash of (seed, pixel, dimension). Any power-of-two prefix of a pixel's samples is then a
//! stratified (0,m,2)-net in every dimension pair, dimensions are decorrelated from each other,
//! and the image is the same whatever the number of threads or the order tiles finish in.
//!
//! [Burley20] B. Burley, "Practical Hash-based Owen Scrambling", JCGT 9(4), 2020.
//!
//! ```
//! use metarender::render::sampler::Sampler;
//! let mut s = Sampler::new(1, 10, 20, 0);
//! let u = s.next_2d();
//! assert!(u.x >= 0.0 && u.x < 1.0 && u.y >= 0.0 && u.y < 1.0);
//! ```

use glam::Vec2;

use crate::render::lanes::over_lanes;
use crate::render::multijitter::Pattern;
use crate::util::hash::{ONE_MINUS_EPSILON, mix};

/// [Burley20, Listing 2]: the Laine–Karras permutation, where each bit depends only on the
/// bits below it.
#[inline]
fn laine_karras(mut x: u32, seed: u32) -> u32 {
    x = x.wrapping_add(seed);
    x ^= x.wrapping_mul(0x6c50_b47c);
    x ^= x.wrapping_mul(0xb82f_1e52);
    x ^= x.wrapping_mul(0xc7af_e638);
    x ^= x.wrapping_mul(0x8d22_f6e6);
    x
}

/// The second Sobol dimension (the first is the bit-reversed index), bit-reversed: the XOR of
/// the reversed direction numbers of the set bits of `i`, a byte at a time from
/// [`SOBOL_1_REVERSED`]. Reversed because Owen scrambling ([Burley20, Listing 3]) reverses its input first.
#[inline]
fn sobol_1_reversed(i: u32) -> u32 {
    let t = &SOBOL_1_REVERSED;
    t[0][(i & 0xff) as usize]
        ^ t[1][((i >> 8) & 0xff) as usize]
        ^ t[2][((i >> 16) & 0xff) as usize]
        ^ t[3][(i >> 24) as usize]
}

/// `SOBOL_1_REVERSED[b][x]`: the XOR of the second dimension's direction numbers vₖ, each
/// bit-reversed, for the set bits of `x` as byte `b` of the index (v₀ = 2³¹,
/// vₖ₊₁ = vₖ ⊕ (vₖ >> 1): the Pascal matrix mod 2).
static SOBOL_1_REVERSED: [[u32; 256]; 4] = sobol_1_table();

const fn sobol_1_table() -> [[u32; 256]; 4] {
    let mut dirs = [0u32; 32];
    let mut v = 1u32 << 31;
    let mut k = 0;
    while k < 32 {
        dirs[k] = v.reverse_bits();
        v ^= v >> 1;
        k += 1;
    }
    let mut t = [[0u32; 256]; 4];
    let mut b = 0;
    while b < 4 {
        let mut x = 0;
        while x < 256 {
            let mut r = 0;
            let mut j = 0;
            while j < 8 {
                if (x >> j) & 1 != 0 {
                    r ^= dirs[b * 8 + j];
                }
                j += 1;
            }
            t[b][x] = r;
            x += 1;
        }
        b += 1;
    }
    t
}

/// Dimensions whose hash [`DIM_HASH`] holds: two for the camera and three per bounce cover
/// paths of 20 bounces.
const DIM_TABLE: usize = 64;

/// `DIM_HASH[d]` = `mix(d + 0x9e37_79b9)`: the per-dimension half of [`Sampler::seeds`]'s
/// hash, computed at compile time (one `mix` per dimension saved).
static DIM_HASH: [u64; DIM_TABLE] = {
    let mut t = [0u64; DIM_TABLE];
    let mut d = 0;
    while d < DIM_TABLE {
        t[d] = mix(d as u64 + 0x9e37_79b9);
        d += 1;
    }
    t
};

/// The per-dimension hash of dimension `dim`, from [`DIM_HASH`] where it reaches.
#[inline]
fn dim_hash(dim: u32) -> u64 {
    if (dim as usize) < DIM_TABLE {
        DIM_HASH[dim as usize]
    } else {
        mix(u64::from(dim) + 0x9e37_79b9)
    }
}

/// The hash of (seed, pixel) that a pixel's streams start from.
fn pixel_hash(seed: u64, x: u32, y: u32) -> u64 {
    mix(seed ^ mix((u64::from(x) << 32) | u64::from(y)))
}

/// What keys a pixel's film pattern apart from its dimensions' scrambles.
const FILM_KEY: u64 = 0x6a09_e667_f3bc_c909;

/// 2⁻³² as f32.
const TO_UNIT: f32 = 1.0 / 4_294_967_296.0;

/// The sample stream of one camera sample: dimension after dimension, each pair stratified.
#[derive(Debug, Clone)]
pub struct Sampler {
    /// Hash of (seed, pixel).
    pixel: u64,
    /// Sample index within the pixel, bit-reversed (what Owen scrambling of it starts from).
    index_reversed: u32,
    /// Next dimension (pair) to draw.
    dim: u32,
}

impl Sampler {
    /// The stream of sample `index` of pixel (x, y) under `seed`.
    pub fn new(seed: u64, x: u32, y: u32, index: u32) -> Sampler {
        Sampler {
            pixel: pixel_hash(seed, x, y),
            index_reversed: index.reverse_bits(),
            dim: 0,
        }
    }

    /// Goes on from dimension `dim`: callers that draw a variable number of dimensions per
    /// step (a path's bounces) give each step a fixed range, so that a dimension always serves
    /// the same purpose whatever was drawn before it.
    #[inline]
    pub fn set_dimension(&mut self, dim: u32) {
        self.dim = dim;
    }

    /// The shuffled index and the second seed of the current dimension ([`shuffled`]);
    /// advances the dimension.
    #[inline]
    fn next_shuffled(&mut self) -> (u32, u32) {
        let dh = dim_hash(self.dim);
        self.dim += 1;
        shuffled(self.pixel, self.index_reversed, dh)
    }

    /// A stratified number in [0, 1).
    #[inline]
    pub fn next_1d(&mut self) -> f32 {
        let (i, s1) = self.next_shuffled();
        // The radical inverse of i, scrambled: owen_scramble(i.reverse_bits(), s1).
        to_unit(laine_karras(i, s1).reverse_bits())
    }

    /// The film pattern of pixel (x, y) under `seed` for `count` samples: the correlated
    /// multi-jittered positions ([`crate::render::multijitter`], which estimate edges better
    /// than the Sobol pairs) that [`Sampler::film_2d`] draws the pixel's samples from.
    pub fn film_pattern(seed: u64, x: u32, y: u32, count: u32) -> Pattern {
        Pattern::new(count, mix(pixel_hash(seed, x, y) ^ FILM_KEY))
    }

    /// The film position of this sample: its point of `pattern`, its pixel's
    /// ([`Sampler::film_pattern`]), or [`Sampler::next_2d`] for a sample past the pattern's
    /// count. Takes one dimension, as `next_2d` does.
    pub fn film_2d(&mut self, pattern: &Pattern) -> Vec2 {
        let index = self.index_reversed.reverse_bits();
        if index >= pattern.count() {
            return self.next_2d();
        }
        self.dim += 1;
        pattern.point(index)
    }

    /// A point in [0, 1)², stratified as a (0,2)-sequence over the pixel's samples.
    #[inline]
    pub fn next_2d(&mut self) -> Vec2 {
        let dh = dim_hash(self.dim);
        self.dim += 1;
        point_2d(self.pixel, self.index_reversed, dh)
    }

    /// What [`Sampler::next_2d`] of each of `streams` draws at dimension `dim`, all at once
    /// into `out` (resized to them), leaving the streams as they are: the wavefront's draws
    /// of one dimension over its lanes. The same maths ([`point_2d`]) as a loop over the
    /// streams that the compiler vectorizes ([`over_lanes!`]; AVX-512's 64-bit multiply
    /// serves the hash): 2.2–3.2× the scalar draws with AVX2, 3.4–4.0× with AVX-512
    /// (docs/benchmarks.md, "The sampler over lanes").
    pub fn points_2d(streams: &[Sampler], dim: u32, out: &mut Vec<Vec2>) {
        out.resize(streams.len(), Vec2::ZERO);
        points_2d_lanes(streams, dim_hash(dim), out);
    }
}

over_lanes! {
    /// [`Sampler::points_2d`]'s loop, for the dimension hashed `dh`.
    fn points_2d_lanes(streams: &[Sampler], dh: u64, out: &mut [Vec2]) {
        for (o, s) in out.iter_mut().zip(streams) {
            *o = point_2d(s.pixel, s.index_reversed, dh);
        }
    }
}

/// Two 32-bit seeds for the dimension hashed `dh` ([`dim_hash`]) of the stream of pixel hash
/// `pixel`, and the sample's shuffled index ([Burley20, §4]): a permutation of the pixel's
/// samples of its own per dimension.
#[inline(always)]
fn shuffled(pixel: u64, index_reversed: u32, dh: u64) -> (u32, u32) {
    let h = mix(pixel ^ dh);
    let (s0, s1) = (h as u32, (h >> 32) as u32);
    // owen_scramble(index, s0), with the index's reversal done once in `Sampler::new`.
    (laine_karras(index_reversed, s0).reverse_bits(), s1)
}

/// The point of the dimension hashed `dh` of a stream ([`Sampler::next_2d`]): the Sobol point
/// of the shuffled index, each coordinate scrambled on its own: owen_scramble(i.reverse_bits(),
/// s1) and owen_scramble(sobol_1(i), s1 ^ …).
#[inline(always)]
fn point_2d(pixel: u64, index_reversed: u32, dh: u64) -> Vec2 {
    let (i, s1) = shuffled(pixel, index_reversed, dh);
    let x = laine_karras(i, s1).reverse_bits();
    let y = laine_karras(sobol_1_reversed(i), s1 ^ 0x5bd1_e995).reverse_bits();
    Vec2::new(to_unit(x), to_unit(y))
}

/// A 32-bit fixed-point fraction as an f32 in [0, 1).
#[inline]
fn to_unit(x: u32) -> f32 {
    (x as f32 * TO_UNIT).min(ONE_MINUS_EPSILON)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// [Burley20, Listing 3]: nested uniform (Owen) scrambling of a 32-bit fixed-point number.
    fn owen_scramble(x: u32, seed: u32) -> u32 {
        laine_karras(x.reverse_bits(), seed).reverse_bits()
    }

    #[test]
    fn lane_draws_equal_each_streams_own_draw() {
        // 37 streams (not a multiple of any vector width) over pixels and indices of every
        // size, at dimensions inside and past the table of dimension hashes: bit for bit.
        let streams: Vec<Sampler> = (0..37u32)
            .map(|k| Sampler::new(7, k * 31, k * k, k.wrapping_mul(0x9e37_79b9)))
            .collect();
        let mut out = Vec::new();
        for dim in [0, 1, 5, 63, 64, 200] {
            Sampler::points_2d(&streams, dim, &mut out);
            assert_eq!(out.len(), streams.len());
            for (s, &p) in streams.iter().zip(&out) {
                let mut own = s.clone();
                own.set_dimension(dim);
                let q = own.next_2d();
                assert_eq!(
                    (p.x.to_bits(), p.y.to_bits()),
                    (q.x.to_bits(), q.y.to_bits())
                );
            }
        }
    }

    #[test]
    fn draws_equal_burleys_shuffled_scrambled_sobol() {
        // The sampler's folded reversals against [Burley20]'s formulas written out: shuffle
        // the index, take the Sobol point, Owen-scramble each coordinate. Bit for bit.
        for (x, y, index) in [
            (0, 0, 0),
            (5, 9, 1),
            (100, 3, 63),
            (7, 7, 1000),
            (1, 2, u32::MAX),
        ] {
            let mut s = Sampler::new(3, x, y, index);
            for dim in 0..40u32 {
                let h = mix(s.pixel ^ mix(u64::from(dim) + 0x9e37_79b9));
                let (s0, s1) = (h as u32, (h >> 32) as u32);
                let i = owen_scramble(index, s0);
                let sobol_1 = sobol_1_reversed(i).reverse_bits();
                let (a, b) = if dim % 2 == 0 {
                    let p = s.next_2d();
                    (
                        p,
                        Vec2::new(
                            to_unit(owen_scramble(i.reverse_bits(), s1)),
                            to_unit(owen_scramble(sobol_1, s1 ^ 0x5bd1_e995)),
                        ),
                    )
                } else {
                    let u = s.next_1d();
                    (
                        Vec2::splat(u),
                        Vec2::splat(to_unit(owen_scramble(i.reverse_bits(), s1))),
                    )
                };
                assert_eq!(a, b, "pixel ({x}, {y}), sample {index}, dimension {dim}");
            }
        }
    }

    #[test]
    fn sobol_table_equals_the_bitwise_definition() {
        // the table against the direct loop over the index's bits, on 2¹⁶ indices spread over
        // the whole u32 range and on every index below 2¹⁶: equal bit for bit
        let direct = |mut i: u32| -> u32 {
            let (mut r, mut v) = (0u32, 1u32 << 31);
            while i != 0 {
                if i & 1 != 0 {
                    r ^= v;
                }
                i >>= 1;
                v ^= v >> 1;
            }
            r.reverse_bits()
        };
        for k in 0..1u32 << 16 {
            assert_eq!(sobol_1_reversed(k), direct(k), "index {k}");
            let i = k.wrapping_mul(0x9e37_79b9);
            assert_eq!(sobol_1_reversed(i), direct(i), "index {i}");
        }
    }

    #[test]
    fn dimension_table_equals_the_hash() {
        // inside the table and past its end: the same seeds as hashing each dimension
        for dim in 0..DIM_TABLE as u32 + 8 {
            assert_eq!(
                dim_hash(dim),
                mix(u64::from(dim) + 0x9e37_79b9),
                "dimension {dim}"
            );
        }
    }

    #[test]
    fn uniform_mean_and_variance_over_pixels() {
        // One sample from each of many pixels: independent scrambles, so plain Monte Carlo.
        let n = 100_000u32;
        let xs: Vec<f64> = (0..n)
            .map(|k| f64::from(Sampler::new(7, k % 317, k / 317, 0).next_1d()))
            .collect();
        let mean = xs.iter().sum::<f64>() / f64::from(n);
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / f64::from(n);
        // Standard error of the mean is sqrt(1/12 / n) ≈ 0.0009; allow 5σ.
        assert!((mean - 0.5).abs() < 0.0046, "mean {mean}");
        assert!((var - 1.0 / 12.0).abs() < 0.002, "var {var}");
    }

    #[test]
    fn power_of_two_prefix_is_a_0_m_2_net() {
        // 64 samples of one pixel, dimension pair 3: every elementary interval of area 1/64
        // (1×64, 2×32, …, 64×1 strata) holds exactly one point.
        let pts: Vec<Vec2> = (0..64)
            .map(|i| {
                let mut s = Sampler::new(3, 5, 9, i);
                for _ in 0..3 {
                    s.next_2d();
                }
                s.next_2d()
            })
            .collect();
        for k in 0..=6 {
            let (nx, ny) = (1usize << k, 64usize >> k);
            let mut cells = vec![0; 64];
            for p in &pts {
                let cx = (p.x * nx as f32) as usize;
                let cy = (p.y * ny as f32) as usize;
                cells[cy * nx + cx] += 1;
            }
            assert!(cells.iter().all(|&c| c == 1), "{nx}x{ny} strata: {cells:?}");
        }
        // And the 1-D dimensions are stratified too.
        let mut cells = [0; 64];
        for i in 0..64 {
            cells[(Sampler::new(3, 5, 9, i).next_1d() * 64.0) as usize] += 1;
        }
        assert!(cells.iter().all(|&c| c == 1));
    }

    #[test]
    fn streams_differ_by_pixel_and_index_and_repeat_by_key() {
        let a = Sampler::new(1, 0, 0, 0).next_2d();
        assert_eq!(a, Sampler::new(1, 0, 0, 0).next_2d());
        assert_ne!(a, Sampler::new(1, 1, 0, 0).next_2d());
        assert_ne!(a, Sampler::new(1, 0, 1, 0).next_2d());
        assert_ne!(a, Sampler::new(1, 0, 0, 1).next_2d());
        assert_ne!(a, Sampler::new(2, 0, 0, 0).next_2d());
    }

    /// The area of the unit square where x·nrm < c (the square clipped by the line, shoelace).
    fn coverage(nrm: Vec2, c: f32) -> f64 {
        let sq = [Vec2::ZERO, Vec2::X, Vec2::ONE, Vec2::Y];
        let mut poly = Vec::new();
        for i in 0..4 {
            let (a, b) = (sq[i], sq[(i + 1) % 4]);
            let (fa, fb) = (a.dot(nrm) - c, b.dot(nrm) - c);
            if fa < 0.0 {
                poly.push(a);
            }
            if (fa < 0.0) != (fb < 0.0) {
                poly.push(a + (b - a) * (fa / (fa - fb)));
            }
        }
        let mut area = 0.0f64;
        for i in 0..poly.len() {
            let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
            area += f64::from(a.x * b.y - b.x * a.y);
        }
        area.abs() / 2.0
    }

    #[test]
    fn edges_are_estimated_better_than_with_sobol_points() {
        // 4,000 random straight edges through a pixel, 64 points each: the mean squared error
        // of the covered fraction, multi-jittered against the sampler's Sobol pairs (measured:
        // about 1.2× lower; bench/film_edges.py), each pixel of a 4,000-pixel row its own pattern
        let mut u = crate::util::hash::seeded_uniform(0x2545_f491_4f6c_dd1d);
        let (mut mj, mut sobol) = (0.0f64, 0.0f64);
        for pixel in 0..4000u32 {
            let th = u() * std::f32::consts::TAU;
            let nrm = Vec2::new(th.cos(), th.sin());
            let c = (u() - 0.5) * 0.8 + 0.5 * (nrm.x + nrm.y);
            let exact = coverage(nrm, c);
            let frac = |pts: &mut dyn Iterator<Item = Vec2>| {
                pts.filter(|p| p.dot(nrm) < c).count() as f64 / 64.0
            };
            let pattern = Pattern::new(64, mix(u64::from(pixel) + 17));
            mj += (frac(&mut (0..64).map(|s| pattern.point(s))) - exact).powi(2);
            let mut sob = (0..64).map(|i| Sampler::new(9, pixel, 0, i).next_2d());
            sobol += (frac(&mut sob) - exact).powi(2);
        }
        eprintln!(
            "mean squared edge error: multi-jitter {:.3e}, Sobol {:.3e}",
            mj / 4e3,
            sobol / 4e3
        );
        assert!(
            mj < sobol / 1.1,
            "multi-jitter {mj:e} against Sobol {sobol:e}"
        );
        // and both are far better than independent points (1/6 · 1/64 ≈ 2.6e-3 at most)
        assert!(sobol / 4e3 < 4e-4);
    }
}
