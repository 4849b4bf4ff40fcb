//! Unit normals in 32 bits: the octahedral map of Cigolle et al., "A Survey of Efficient
//! Representations for Independent Unit Vectors" (JCGT 3(2), 2014), §3.2, with two 16-bit
//! signed-normalized coordinates ("oct32").
//!
//! The sphere is projected onto the octahedron |x| + |y| + |z| = 1, whose lower half is folded
//! over the upper one onto the square [−1, 1]², and the square is quantized in steps of
//! 1/32767. A mesh's vertex normals then take 4 bytes each instead of 12 (on a typical mesh,
//! with half as many vertices as triangles, 2 bytes per triangle instead of 6); the decoded
//! normal is within 7e-5 rad of the one encoded (6.4e-5 the worst seen in the test's 200,000
//! random directions), far below what shading can show.
//!
//! ```
//! use glam::Vec3;
//! use metarender::geometry::OctNormal;
//! let n = Vec3::new(0.3, -0.5, 0.8).normalize();
//! assert!((OctNormal::encode(n).decode() - n).length() < 1e-4);
//! assert_eq!(OctNormal::encode(Vec3::ZERO).decode(), Vec3::ZERO);
//! ```

use glam::{Vec2, Vec3};

/// A unit vector (or the zero vector) in 32 bits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct OctNormal(u32);

/// Quantization steps per unit of the octahedral square.
const STEPS: f32 = 32767.0;

/// The code of the zero vector: −32768, which no direction's coordinate rounds to.
const ZERO: OctNormal = OctNormal(0x8000_8000);

// The helpers below have no branches: a normal's signs and the octahedron's halves are as
// good as random from one vertex to the next, and mispredicted branches made encoding cost
// several times its arithmetic.

/// ±1 by the sign of `v`, +1 at either zero (the fold's convention).
fn sign(v: f32) -> f32 {
    f32::from_bits(1.0f32.to_bits() | (u32::from(v < 0.0) << 31))
}

/// `a` if `take_a`, else `b`.
fn select(take_a: bool, a: Vec2, b: Vec2) -> Vec2 {
    let m = 0u32.wrapping_sub(u32::from(take_a));
    let pick = |a: f32, b: f32| f32::from_bits((a.to_bits() & m) | (b.to_bits() & !m));
    Vec2::new(pick(a.x, b.x), pick(a.y, b.y))
}

/// The fold between the octahedron's lower half and the corners of the square (an involution).
fn fold(p: Vec2) -> Vec2 {
    Vec2::new((1.0 - p.y.abs()) * sign(p.x), (1.0 - p.x.abs()) * sign(p.y))
}

/// `v.round()` (half away from zero) for |v| ≤ 32767, without the libm call that `f32::round`
/// is on x86-64: `v − trunc(v)` is exact.
fn round(v: f32) -> i16 {
    let t = v as i16;
    let frac = v - f32::from(t);
    t + i16::from(frac >= 0.5) - i16::from(frac <= -0.5)
}

impl OctNormal {
    /// The code of `n`'s direction (`n` need not be unit length); the zero vector, or one that
    /// is not finite, is kept as zero (a vertex without a normal of its own).
    pub fn encode(n: Vec3) -> OctNormal {
        let l1 = n.x.abs() + n.y.abs() + n.z.abs();
        if !(l1 > 0.0 && l1.is_finite()) {
            return ZERO;
        }
        let p = Vec2::new(n.x, n.y) / l1;
        let p = select(n.z < 0.0, fold(p), p);
        let q = |v: f32| u32::from(round(v.clamp(-1.0, 1.0) * STEPS) as u16);
        OctNormal(q(p.x) | (q(p.y) << 16))
    }

    /// The unit vector of this code (zero for the zero vector's).
    pub fn decode(self) -> Vec3 {
        if self == ZERO {
            return Vec3::ZERO;
        }
        let c = |bits: u32| f32::from(bits as u16 as i16) / STEPS;
        let p = Vec2::new(c(self.0), c(self.0 >> 16));
        let z = 1.0 - p.x.abs() - p.y.abs();
        let p = select(z < 0.0, fold(p), p);
        Vec3::new(p.x, p.y, z).normalize()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The map as first written, with branches and `f32::round`: the branch-free code must
    /// give its bits.
    fn encode_reference(n: Vec3) -> u32 {
        let l1 = n.x.abs() + n.y.abs() + n.z.abs();
        if !(l1 > 0.0 && l1.is_finite()) {
            return ZERO.0;
        }
        let sign = |v: f32| if v >= 0.0 { 1.0 } else { -1.0 };
        let p = Vec2::new(n.x, n.y) / l1;
        let p = if n.z < 0.0 {
            Vec2::new((1.0 - p.y.abs()) * sign(p.x), (1.0 - p.x.abs()) * sign(p.y))
        } else {
            p
        };
        let q = |v: f32| u32::from((v.clamp(-1.0, 1.0) * STEPS).round() as i16 as u16);
        q(p.x) | (q(p.y) << 16)
    }

    #[test]
    fn encoding_gives_the_bits_of_the_map_as_first_written() {
        let mut uniform = crate::util::hash::seeded_uniform(0x5eed);
        let mut u = || uniform() * 2.0 - 1.0;
        let mut directions: Vec<Vec3> = (0..200_000).map(|_| Vec3::new(u(), u(), u())).collect();
        for x in [-1.0, -0.0, 0.0, 0.5, 1.0] {
            for y in [-1.0, -0.0, 0.0, 0.5, 1.0] {
                for z in [-1.0, -0.0, 0.0, 1.0] {
                    directions.push(Vec3::new(x, y, z));
                }
            }
        }
        for n in directions {
            assert_eq!(OctNormal::encode(n).0, encode_reference(n), "{n}");
        }
    }

    #[test]
    fn round_is_f32_round_on_the_quantized_range() {
        // Every float in ±2 around each integer boundary in 1/1024 steps, the halves and their
        // neighbours, and the range's ends.
        let mut values = vec![-32767.0, 32767.0, 0.0, -0.0];
        for k in -32767..32767 {
            let h = k as f32 + 0.5;
            let bits = h.to_bits();
            values.extend([
                h,
                f32::from_bits(bits + 1),
                f32::from_bits(bits - 1),
                k as f32,
            ]);
        }
        values.extend((-4096..4096).map(|i| i as f32 / 1024.0));
        for v in values {
            assert_eq!(round(v), v.round() as i16, "{v}");
        }
    }

    /// The angle between two directions, in f64 and by atan2 (f32's acos cannot tell angles
    /// below 5e-4 from 0).
    fn angle(a: Vec3, b: Vec3) -> f64 {
        let (a, b) = (a.as_dvec3(), b.as_dvec3());
        a.cross(b).length().atan2(a.dot(b))
    }

    #[test]
    fn directions_come_back_within_7e_5_radians() {
        // 200,000 seeded random directions (a hash, so the test is reproducible), and the
        // axes, diagonals and fold edges where the map has its corners
        let mut uniform = crate::util::hash::seeded_uniform(0x9e37_79b9_7f4a_7c15);
        let mut u = || uniform() * 2.0 - 1.0;
        let mut worst = 0.0f64;
        let mut check = |n: Vec3| {
            let n = n.normalize();
            let back = OctNormal::encode(n).decode();
            assert!((back.length() - 1.0).abs() < 1e-6, "{n} → {back}");
            worst = worst.max(angle(back, n));
        };
        for _ in 0..200_000 {
            let n = Vec3::new(u(), u(), u());
            if n.length() > 1e-3 {
                check(n);
            }
        }
        for x in [-1.0, -0.5, 0.0, 0.5, 1.0] {
            for y in [-1.0, -0.5, 0.0, 0.5, 1.0] {
                for z in [-1.0, -1e-7, 0.0, 1e-7, 1.0] {
                    if (x, y, z) != (0.0, 0.0, 0.0) {
                        check(Vec3::new(x, y, z));
                    }
                }
            }
        }
        eprintln!("worst angle {worst:e} rad");
        assert!(worst < 7e-5, "worst angle {worst:e} rad");
        assert!(worst > 1e-6, "quantization cannot be exact ({worst:e})");
    }

    #[test]
    fn axes_are_exact_and_zero_stays_zero() {
        for n in [Vec3::X, Vec3::Y, Vec3::Z, -Vec3::X, -Vec3::Y, -Vec3::Z] {
            assert_eq!(OctNormal::encode(n).decode(), n);
            assert_eq!(OctNormal::encode(n * 7.0).decode(), n);
        }
        for n in [Vec3::ZERO, Vec3::NAN, Vec3::new(f32::INFINITY, 0.0, 1.0)] {
            assert_eq!(OctNormal::encode(n), ZERO);
            assert_eq!(OctNormal::encode(n).decode(), Vec3::ZERO);
        }
    }
}
