//! The cone a sphere light subtends from a point outside it, and directions sampled uniformly
//! in it ([PBR4] §6.2.4, pbrt-v4's `Sphere::Sample` from a reference point): at one point
//! ([`sample_cone`]) or over many lanes at once ([`ConeLanes`]), by the same function.
//!
//! The cone's 1 − cos θmax and the distance to the sphere are f64: a small or distant sphere
//! subtends a cone narrower than f32's 1 − cos can hold (`Light::Sphere`'s tests).
//!
//! [PBR4] Pharr, Jakob, Humphreys, Physically Based Rendering, 4th ed. (pbrt-v4).

use glam::{DVec3, Vec2, Vec3};

use super::lanes::over_lanes;
use super::sampling::{Frame, uniform_cone};

/// Whether the point `to` away from the centre of a sphere of `radius` is outside it (by a
/// relative margin of 10⁻⁴ in d², so that points on its surface count as inside), and
/// 1 − cos θmax of the cone the sphere subtends from there in f64, sin²θmax / (1 + cos θmax)
/// without the cancellation of 1 − cos θmax (meaningless from inside). Branch-free, for
/// [`ConeLanes`].
#[inline(always)]
fn cone_of(to: DVec3, radius: f32) -> (bool, f64) {
    let d2 = to.length_squared();
    let r2 = f64::from(radius) * f64::from(radius);
    let sin2 = r2 / d2;
    (d2 > r2 * 1.0001, sin2 / (1.0 + (1.0 - sin2).sqrt()))
}

/// 1 − cos θmax of the cone the sphere of `center` and `radius` subtends from `p`; `None` from
/// inside or on the sphere, which is sampled by area instead.
pub fn sphere_cone(center: Vec3, radius: f32, p: Vec3) -> Option<f64> {
    let (outside, h) = cone_of((center - p).as_dvec3(), radius);
    outside.then_some(h)
}

/// The solid-angle pdf of the cone of [`sphere_cone`] `h`: 1 / (2π h).
#[inline(always)]
pub fn cone_pdf(h: f64) -> f32 {
    (1.0 / (2.0 * std::f64::consts::PI * h)) as f32
}

/// A direction `wi` sampled uniformly in the cone a sphere subtends from a point, its
/// solid-angle `pdf` and the `distance` to the sphere along it, when the point is `outside`
/// the sphere (else the numbers mean nothing, and the sphere is sampled by area).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConeSample {
    /// Whether the point is outside the sphere.
    pub outside: bool,
    /// Unit direction from the point into the cone.
    pub wi: Vec3,
    /// Solid-angle pdf, 1 / (2π (1 − cos θmax)); infinite for a cone too narrow for f64.
    pub pdf: f32,
    /// Distance along `wi` to the near side of the sphere.
    pub distance: f32,
}

/// The cone sample of the sphere of `center` and `radius` from `p` with the numbers `u`:
/// θ by `u.x` in the cone's 1 − cos θ, the azimuth by `u.y` ([`uniform_cone`]).
#[inline(always)]
pub fn sample_cone(center: Vec3, radius: f32, p: Vec3, u: Vec2) -> ConeSample {
    let to = (center - p).as_dvec3();
    let (outside, h) = cone_of(to, radius);
    // Inside, the frame's axis is any unit vector: the lane's numbers are unused.
    let axis = if outside {
        to.normalize().as_vec3()
    } else {
        Vec3::Z
    };
    let wi = Frame::from_z(axis).from_local(uniform_cone(u, h as f32));
    // Distance to the sphere along wi (the near root), from the closest approach
    // f² = |to − b wi|², which has no cancellation.
    let w = wi.as_dvec3();
    let b = w.dot(to);
    let r = f64::from(radius);
    let disc = (r * r - (to - b * w).length_squared()).max(0.0);
    ConeSample {
        outside,
        wi,
        pdf: cone_pdf(h),
        distance: (b - disc.sqrt()) as f32,
    }
}

/// The cone samples of one sphere from many points, a column per field (structure of arrays,
/// which the lane loop stores to): [`ConeLanes::sample`] fills them, [`ConeLanes::get`] reads
/// one lane's. Kept from call to call so that its buffers are allocated once.
#[derive(Debug, Default)]
pub struct ConeLanes {
    outside: Vec<bool>,
    wi: [Vec<f32>; 3],
    pdf: Vec<f32>,
    distance: Vec<f32>,
}

impl ConeLanes {
    /// [`sample_cone`] of the sphere of `center` and `radius` from each of `points` with the
    /// numbers `u` of the same index, over the lanes at once ([`over_lanes!`]): 7.1–7.3× the
    /// scalar samples with AVX-512 (`cargo bench --bench lanes`; docs/benchmarks.md, "Light
    /// sampling over lanes").
    pub fn sample(&mut self, center: Vec3, radius: f32, points: &[Vec3], u: &[Vec2]) {
        let n = points.len().min(u.len());
        for column in [&mut self.pdf, &mut self.distance]
            .into_iter()
            .chain(&mut self.wi)
        {
            column.resize(n, 0.0);
        }
        self.outside.resize(n, false);
        cone_lanes(center, radius, &points[..n], &u[..n], self);
    }

    /// Lane `i`'s sample of the last [`ConeLanes::sample`].
    #[inline(always)]
    pub fn get(&self, i: usize) -> ConeSample {
        let [x, y, z] = &self.wi;
        ConeSample {
            outside: self.outside[i],
            wi: Vec3::new(x[i], y[i], z[i]),
            pdf: self.pdf[i],
            distance: self.distance[i],
        }
    }
}

over_lanes! {
    /// [`ConeLanes::sample`]'s loop, into `out`'s columns (each as long as `points`).
    fn cone_lanes(center: Vec3, radius: f32, points: &[Vec3], u: &[Vec2], out: &mut ConeLanes) {
        let n = points.len();
        let [x, y, z] = &mut out.wi;
        let (u, x, y, z) = (&u[..n], &mut x[..n], &mut y[..n], &mut z[..n]);
        let (outside, pdf) = (&mut out.outside[..n], &mut out.pdf[..n]);
        let distance = &mut out.distance[..n];
        for i in 0..n {
            let s = sample_cone(center, radius, points[i], u[i]);
            outside[i] = s.outside;
            (x[i], y[i], z[i]) = (s.wi.x, s.wi.y, s.wi.z);
            (pdf[i], distance[i]) = (s.pdf, s.distance);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_lanes_give_each_points_own_sample_bit_for_bit() {
        // Points outside, on and inside the sphere, far and near; 61 lanes (past any vector
        // width's multiple, so the loop's remainder runs too).
        let (center, radius) = (Vec3::new(1.0, -2.0, 3.0), 0.75);
        let points: Vec<Vec3> = (0..61)
            .map(|i| {
                let d = Vec3::new((i as f32 * 0.37).sin(), (i as f32 * 0.53).cos(), 0.3);
                center + d.normalize() * radius * [0.2, 1.0, 1.5, 40.0, 3e4][i % 5]
            })
            .collect();
        let u: Vec<Vec2> = (0..61)
            .map(|i| Vec2::new((i as f32 * 0.618_034) % 1.0, (i as f32 * 0.414_214) % 1.0))
            .collect();
        let mut lanes = ConeLanes::default();
        lanes.sample(center, radius, &points, &u);
        let bits = |s: ConeSample| {
            (
                s.outside,
                s.wi.to_array().map(f32::to_bits),
                s.pdf.to_bits(),
                s.distance.to_bits(),
            )
        };
        let mut outside = 0;
        for (i, (&p, &u)) in points.iter().zip(&u).enumerate() {
            let one = sample_cone(center, radius, p, u);
            assert_eq!(bits(lanes.get(i)), bits(one), "lane {i}");
            if one.outside {
                outside += 1;
                // The sample reaches the sphere at `distance`, to the f32 rounding of a
                // direction and a distance as long as the point's from the centre.
                let q = p.as_dvec3() + f64::from(one.distance) * one.wi.as_dvec3();
                let off = (q.distance(center.as_dvec3()) - f64::from(radius)).abs();
                let tolerance = 2e-6 * f64::from(p.distance(center)) + 1e-4;
                assert!(off < tolerance, "lane {i}: {off:e} off the sphere");
            }
        }
        assert_eq!(
            outside, 36,
            "the points on and inside the sphere are inside"
        );
    }
}
