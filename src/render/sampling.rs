//! Warps from the unit square to directions, and piecewise-constant distributions.
//!
//! [PBR4] Pharr, Jakob, Humphreys, Physically Based Rendering, 4th ed. (pbrt-v4), ch. A.5.

use std::f32::consts::{FRAC_1_PI, PI};

use glam::{Vec2, Vec3};

/// An orthonormal frame around a unit normal; `to_local` and `from_local` change coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    /// First tangent.
    pub s: Vec3,
    /// Second tangent.
    pub t: Vec3,
    /// The normal (local +z).
    pub n: Vec3,
}

impl Frame {
    /// A frame with `n` as its z axis [Duff et al. 2017, "Building an orthonormal basis, revisited"].
    #[inline(always)]
    pub fn from_z(n: Vec3) -> Frame {
        debug_assert!(n.is_normalized(), "{n}");
        let (s, t) = n.any_orthonormal_pair();
        Frame { s, t, n }
    }

    /// World → local.
    pub fn to_local(&self, v: Vec3) -> Vec3 {
        Vec3::new(v.dot(self.s), v.dot(self.t), v.dot(self.n))
    }

    /// Local → world.
    #[inline(always)]
    pub fn from_local(&self, v: Vec3) -> Vec3 {
        v.x * self.s + v.y * self.t + v.z * self.n
    }
}

/// [PBR4, A.5.1]: a uniform point on the unit disk, concentric mapping.
pub fn concentric_disk(u: Vec2) -> Vec2 {
    let o = 2.0 * u - Vec2::ONE;
    if o == Vec2::ZERO {
        return Vec2::ZERO;
    }
    let (r, theta) = if o.x.abs() > o.y.abs() {
        (o.x, PI / 4.0 * (o.y / o.x))
    } else {
        (o.y, PI / 2.0 - PI / 4.0 * (o.x / o.y))
    };
    r * Vec2::new(theta.cos(), theta.sin())
}

/// A cosine-distributed direction about +z (Malley's method).
pub fn cosine_hemisphere(u: Vec2) -> Vec3 {
    let d = concentric_disk(u);
    Vec3::new(d.x, d.y, (1.0 - d.length_squared()).max(0.0).sqrt())
}

/// The pdf of [`cosine_hemisphere`] in solid angle.
pub fn cosine_hemisphere_pdf(cos_theta: f32) -> f32 {
    cos_theta.max(0.0) * FRAC_1_PI
}

/// A uniform direction on the unit sphere.
pub fn uniform_sphere(u: Vec2) -> Vec3 {
    let z = 1.0 - 2.0 * u.x;
    let r = (1.0 - z * z).max(0.0).sqrt();
    let (sin_phi, cos_phi) = sin_cos_2pi(u.y);
    Vec3::new(r * cos_phi, r * sin_phi, z)
}

/// A uniform direction in the cone about +z whose half-angle θ has `1 − cos θ = h`.
///
/// Given as `h`, not cos θ: a narrow cone (a small or distant sphere light, θ below 3·10⁻⁴
/// rad) has a cos θ that rounds to 1 in f32, where `h` keeps its digits; and
/// sin² = h′(2 − h′) for h′ = u·h has no cancellation, where 1 − cos² would.
#[inline(always)]
pub fn uniform_cone(u: Vec2, h: f32) -> Vec3 {
    let one_minus_cos = u.x * h;
    let cos_theta = 1.0 - one_minus_cos;
    let sin_theta = (one_minus_cos * (2.0 - one_minus_cos)).max(0.0).sqrt();
    let (sin_phi, cos_phi) = sin_cos_2pi(u.y);
    Vec3::new(sin_theta * cos_phi, sin_theta * sin_phi, cos_theta)
}

/// (sin 2πu, cos 2πu), for the azimuth φ = 2πu of a sampled direction, to 1.1·10⁻⁷ (absolute)
/// over [0, 1): the unit test measures it against f64.
///
/// Written out so that a loop over lanes vectorizes through it: LLVM has no vector form of
/// libm's `sincosf`, which a lane loop would call lane by lane (docs/benchmarks.md, "Light
/// sampling over lanes"). The reduction is in u itself, and exact: u − q/4 with q = round(4u)
/// loses no bit (Sterbenz), where libm reduces 2πu, already rounded once; the remainder's
/// |2π(u − q/4)| ≤ π/4 goes to the minimax polynomials of Cephes' `sinf` and `cosf`
/// (S. L. Moshier, Cephes Math Library), and the quadrant q swaps and negates them.
#[inline(always)]
pub fn sin_cos_2pi(u: f32) -> (f32, f32) {
    let q = (4.0 * u).round();
    let x = (u - 0.25 * q) * (2.0 * PI);
    let z = x * x;
    let sin = x + x * z * (-1.666_665_5e-1 + z * (8.332_161e-3 + z * -1.951_529_6e-4));
    let cos = 1.0 - 0.5 * z + z * z * (4.166_664_6e-2 + z * (-1.388_731_6e-3 + z * 2.443_315_7e-5));
    let quadrant = q as i32;
    let (sin, cos) = if quadrant & 1 == 0 {
        (sin, cos)
    } else {
        (cos, -sin)
    };
    if quadrant & 2 == 0 {
        (sin, cos)
    } else {
        (-sin, -cos)
    }
}

/// [PBR4, §6.5.4] (`SampleUniformTriangle`): barycentric coordinates (b0, b1, b2) of a
/// point uniform by area on a triangle, mapping the square without rejection (Heitz 2019).
pub fn uniform_triangle(u: Vec2) -> Vec3 {
    let (b0, b1) = if u.x < u.y {
        let b0 = u.x / 2.0;
        (b0, u.y - b0)
    } else {
        let b1 = u.y / 2.0;
        (u.x - b1, b1)
    };
    Vec3::new(b0, b1, 1.0 - b0 - b1)
}

/// Veach's power heuristic (β = 2) for one sample of each of two strategies.
pub fn power_heuristic(pdf_f: f32, pdf_g: f32) -> f32 {
    let (f, g) = (pdf_f * pdf_f, pdf_g * pdf_g);
    if f.is_infinite() {
        1.0
    } else if f + g == 0.0 {
        0.0
    } else {
        f / (f + g)
    }
}

/// A piecewise-constant distribution on [0, 1) ([PBR4, A.4.2]).
#[derive(Debug, Clone, PartialEq)]
pub struct Distribution1D {
    func: Vec<f32>,
    cdf: Vec<f32>,
    integral: f32,
}

impl Distribution1D {
    /// The distribution proportional to `func` (non-negative); uniform if `func` is all zero.
    pub fn new(func: Vec<f32>) -> Distribution1D {
        let n = func.len().max(1);
        let mut cdf = vec![0.0f32; n + 1];
        let mut acc = 0.0f64;
        for (i, f) in func.iter().enumerate() {
            acc += f64::from(f.abs()) / n as f64;
            cdf[i + 1] = acc as f32;
        }
        let integral = acc as f32;
        if integral == 0.0 {
            for (i, c) in cdf.iter_mut().enumerate() {
                *c = i as f32 / n as f32;
            }
        } else {
            for c in &mut cdf {
                *c /= integral;
            }
        }
        Distribution1D {
            func: if func.is_empty() { vec![0.0] } else { func },
            cdf,
            integral,
        }
    }

    /// The number of pieces.
    pub fn count(&self) -> usize {
        self.func.len()
    }

    /// The integral of the function over [0, 1).
    pub fn integral(&self) -> f32 {
        self.integral
    }

    /// Samples x in [0, 1): returns x, its pdf and its piece.
    pub fn sample(&self, u: f32) -> (f32, f32, usize) {
        // The last cdf entry ≤ u.
        let i = self.cdf.partition_point(|&c| c <= u).saturating_sub(1);
        let i = i.min(self.count() - 1);
        let width = self.cdf[i + 1] - self.cdf[i];
        let du = if width > 0.0 {
            (u - self.cdf[i]) / width
        } else {
            0.5
        };
        let pdf = self.pdf_piece(i);
        (
            ((i as f32 + du) / self.count() as f32).min(1.0 - f32::EPSILON),
            pdf,
            i,
        )
    }

    /// The density of piece `i`.
    pub fn pdf_piece(&self, i: usize) -> f32 {
        if self.integral > 0.0 {
            self.func[i].abs() / self.integral
        } else {
            1.0
        }
    }
}

/// A piecewise-constant distribution on [0, 1)², rows by `v`, columns by `u` ([PBR4, A.5.6]).
#[derive(Debug, Clone, PartialEq)]
pub struct Distribution2D {
    rows: Vec<Distribution1D>,
    marginal: Distribution1D,
}

impl Distribution2D {
    /// The distribution proportional to `func` (`width` × `height`, row-major).
    pub fn new(func: &[f32], width: usize, height: usize) -> Distribution2D {
        let rows: Vec<Distribution1D> = (0..height)
            .map(|y| Distribution1D::new(func[y * width..(y + 1) * width].to_vec()))
            .collect();
        let marginal = Distribution1D::new(rows.iter().map(Distribution1D::integral).collect());
        Distribution2D { rows, marginal }
    }

    /// Samples (u, v) and returns it with its pdf over the unit square.
    pub fn sample(&self, u: Vec2) -> (Vec2, f32) {
        let (v, pdf_v, row) = self.marginal.sample(u.y);
        let (x, pdf_u, _) = self.rows[row].sample(u.x);
        (Vec2::new(x, v), pdf_u * pdf_v)
    }

    /// The pdf of (u, v) over the unit square.
    pub fn pdf(&self, p: Vec2) -> f32 {
        let row = ((p.y * self.rows.len() as f32) as usize).min(self.rows.len() - 1);
        let r = &self.rows[row];
        let col = ((p.x * r.count() as f32) as usize).min(r.count() - 1);
        if self.marginal.integral() == 0.0 {
            return 1.0;
        }
        r.func[col].abs() / self.marginal.integral()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distribution_2d_pdf_matches_sampling_and_integrates_to_one() {
        let (w, h) = (8, 4);
        let func: Vec<f32> = (0..w * h)
            .map(|i| (i % 5) as f32 + 0.5 * (i / w) as f32)
            .collect();
        let d = Distribution2D::new(&func, w, h);
        let mut total = 0.0;
        for y in 0..h {
            for x in 0..w {
                let p = Vec2::new((x as f32 + 0.5) / w as f32, (y as f32 + 0.5) / h as f32);
                total += d.pdf(p) / (w * h) as f32;
            }
        }
        assert!((total - 1.0).abs() < 1e-5, "{total}");
        for k in 0..100 {
            let u = Vec2::new((k as f32 * 0.618_034) % 1.0, (k as f32 * 0.414_213) % 1.0);
            let (p, pdf) = d.sample(u);
            assert!((pdf - d.pdf(p)).abs() < 1e-4 * pdf.max(1.0), "{p} {pdf}");
        }
    }

    #[test]
    fn sin_cos_2pi_is_within_1_2e_7_of_f64_over_the_unit_interval() {
        // Every 2⁻²⁰ of [0, 1) and the quadrants' edges on both sides: within 1.2·10⁻⁷ of
        // the f64 functions, and at least as close as libm's f32 sin and cos of 2πu.
        let edges = (0..=4).flat_map(|q| {
            let e = q as f32 / 4.0;
            [e.next_down(), e, e.next_up()]
        });
        let grid = (0..1 << 20).map(|i| i as f32 / (1 << 20) as f32);
        let (mut worst, mut libm) = (0.0f64, 0.0f64);
        for u in grid.chain(edges).filter(|u| (0.0..1.0).contains(u)) {
            let (s, c) = sin_cos_2pi(u);
            let a = std::f64::consts::TAU * f64::from(u);
            let err = |x: f32, y: f64| (f64::from(x) - y).abs();
            worst = worst.max(err(s, a.sin())).max(err(c, a.cos()));
            let phi = 2.0 * PI * u;
            libm = libm
                .max(err(phi.sin(), a.sin()))
                .max(err(phi.cos(), a.cos()));
        }
        assert!(worst < 1.2e-7, "worst {worst:e}");
        assert!(worst <= libm, "worst {worst:e}, libm's {libm:e}");
    }

    #[test]
    fn cosine_hemisphere_is_unit_and_upper() {
        for k in 0..64 {
            let u = Vec2::new((k % 8) as f32 / 8.0 + 0.01, (k / 8) as f32 / 8.0 + 0.01);
            let d = cosine_hemisphere(u);
            assert!((d.length() - 1.0).abs() < 1e-5 && d.z >= 0.0);
        }
    }
}
