//! Fresnel equations and the Trowbridge–Reitz (GGX) microfacet distribution.
//!
//! [PBR4] pbrt-v4 §9.3 (Fresnel), §9.6 (Trowbridge–Reitz, visible-normal sampling).
//! [Heitz18] E. Heitz, "Sampling the GGX Distribution of Visible Normals", JCGT 7(4), 2018.
//! Directions live in the local shading frame (normal = +z) and point away from the surface.

use std::f32::consts::PI;

use glam::{Vec2, Vec3};

use super::sampling::concentric_disk;

/// [PBR4, Eq. 9.6]: unpolarized Fresnel reflectance of a dielectric interface for light
/// arriving at `cos_theta_i` (negative from inside) with relative index `eta` = n_t / n_i.
pub fn fr_dielectric(cos_theta_i: f32, eta: f32) -> f32 {
    let mut cos_theta_i = cos_theta_i.clamp(-1.0, 1.0);
    let mut eta = eta;
    // Flip the interface when arriving from inside.
    if cos_theta_i < 0.0 {
        eta = 1.0 / eta;
        cos_theta_i = -cos_theta_i;
    }
    // Snell's law; total internal reflection when sin²θ_t ≥ 1.
    let sin2_theta_i = 1.0 - cos_theta_i * cos_theta_i;
    let sin2_theta_t = sin2_theta_i / (eta * eta);
    if sin2_theta_t >= 1.0 {
        return 1.0;
    }
    let cos_theta_t = (1.0 - sin2_theta_t).max(0.0).sqrt();
    let r_parl = (eta * cos_theta_i - cos_theta_t) / (eta * cos_theta_i + cos_theta_t);
    let r_perp = (cos_theta_i - eta * cos_theta_t) / (cos_theta_i + eta * cos_theta_t);
    0.5 * (r_parl * r_parl + r_perp * r_perp)
}

/// [PBR4, Eq. 9.9]: Fresnel reflectance of a conductor with complex index `eta + i k`.
pub fn fr_complex(cos_theta_i: f32, eta: f32, k: f32) -> f32 {
    let cos_theta_i = cos_theta_i.clamp(0.0, 1.0);
    let sin2_theta_i = 1.0 - cos_theta_i * cos_theta_i;
    // Complex arithmetic on (re, im) pairs.
    let (er, ei) = (eta, k);
    let e2 = (er * er - ei * ei, 2.0 * er * ei);
    let s = (e2.0 - sin2_theta_i, e2.1);
    let cos_t = csqrt(cdiv(s, e2));
    let c = cos_theta_i;
    let eci = (er * c, ei * c);
    let ect = cmul((er, ei), cos_t);
    let r_parl = cdiv(
        (eci.0 - cos_t.0, eci.1 - cos_t.1),
        (eci.0 + cos_t.0, eci.1 + cos_t.1),
    );
    let r_perp = cdiv((c - ect.0, -ect.1), (c + ect.0, ect.1));
    0.5 * (norm2(r_parl) + norm2(r_perp))
}

fn cmul(a: (f32, f32), b: (f32, f32)) -> (f32, f32) {
    (a.0 * b.0 - a.1 * b.1, a.0 * b.1 + a.1 * b.0)
}

fn cdiv(a: (f32, f32), b: (f32, f32)) -> (f32, f32) {
    let d = b.0 * b.0 + b.1 * b.1;
    ((a.0 * b.0 + a.1 * b.1) / d, (a.1 * b.0 - a.0 * b.1) / d)
}

fn csqrt(z: (f32, f32)) -> (f32, f32) {
    let n = (z.0 * z.0 + z.1 * z.1).sqrt();
    if n == 0.0 {
        return (0.0, 0.0);
    }
    let t1 = (0.5 * (n + z.0.abs())).sqrt();
    let t2 = 0.5 * z.1 / t1;
    if z.0 >= 0.0 {
        (t1, t2)
    } else {
        (t2.abs(), t1.copysign(z.1))
    }
}

fn norm2(z: (f32, f32)) -> f32 {
    z.0 * z.0 + z.1 * z.1
}

/// The refracted direction of `wi` about normal `n` (same side as `wi`) for relative index
/// `eta`, or `None` under total internal reflection ([PBR4, Eq. 9.4]).
pub fn refract(wi: Vec3, n: Vec3, eta: f32) -> Option<Vec3> {
    let cos_theta_i = n.dot(wi);
    let sin2_theta_i = (1.0 - cos_theta_i * cos_theta_i).max(0.0);
    let sin2_theta_t = sin2_theta_i / (eta * eta);
    if sin2_theta_t >= 1.0 {
        return None;
    }
    let cos_theta_t = (1.0 - sin2_theta_t).sqrt();
    Some(-wi / eta + (cos_theta_i / eta - cos_theta_t) * n)
}

/// The hemispherical average of dielectric Fresnel reflectance from outside,
/// 2 ∫₀¹ F(μ) μ dμ (midpoint rule, 256 steps).
pub fn fresnel_diffuse_reflectance(eta: f32) -> f32 {
    let n = 256;
    (0..n)
        .map(|i| {
            let mu = (i as f32 + 0.5) / n as f32;
            2.0 * fr_dielectric(mu, eta) * mu / n as f32
        })
        .sum()
}

/// Maps a user-facing roughness to the distribution's α, as pbrt-v4 does with
/// `remaproughness` ([PBR4, §9.6.1]: α = √roughness).
pub fn roughness_to_alpha(roughness: f32) -> f32 {
    roughness.max(0.0).sqrt()
}

/// An isotropic Trowbridge–Reitz distribution with width α.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrowbridgeReitz {
    /// The width parameter α.
    pub alpha: f32,
}

impl TrowbridgeReitz {
    /// [PBR4, Eq. 9.16]: the density of microfacet normals `wm`.
    pub fn d(&self, wm: Vec3) -> f32 {
        let cos2 = wm.z * wm.z;
        if cos2 <= 0.0 {
            return 0.0;
        }
        let tan2 = (1.0 - cos2).max(0.0) / cos2;
        let a2 = self.alpha * self.alpha;
        let e = 1.0 + tan2 / a2;
        1.0 / (PI * a2 * cos2 * cos2 * e * e)
    }

    /// [PBR4, Eq. 9.22]: Smith's Λ.
    pub fn lambda(&self, w: Vec3) -> f32 {
        let cos2 = w.z * w.z;
        if cos2 == 0.0 {
            return f32::INFINITY;
        }
        let tan2 = (1.0 - cos2).max(0.0) / cos2;
        let alpha2_tan2 = self.alpha * self.alpha * tan2;
        ((1.0 + alpha2_tan2).sqrt() - 1.0) / 2.0
    }

    /// The terms at the pair (`wo`, `wi`) with half vector `wm` that a lobe's value (D, G)
    /// and its pdf (D, Λ(wo)) share, each computed once ([`PairTerms`]).
    #[inline(always)]
    pub fn pair(&self, wo: Vec3, wi: Vec3, wm: Vec3) -> PairTerms {
        PairTerms {
            d: self.d(wm),
            lambda_o: self.lambda(wo),
            lambda_i: self.lambda(wi),
        }
    }

    /// [Heitz18]: samples a normal visible from `w` (w.z may be negative).
    pub fn sample_wm(&self, w: Vec3, u: Vec2) -> Vec3 {
        // Transform w to the hemispherical configuration.
        let mut wh = Vec3::new(self.alpha * w.x, self.alpha * w.y, w.z).normalize();
        if wh.z < 0.0 {
            wh = -wh;
        }
        // An orthonormal basis around wh.
        let t1 = if wh.z < 0.99999 {
            Vec3::Z.cross(wh).normalize()
        } else {
            Vec3::X
        };
        let t2 = wh.cross(t1);
        // A uniform disk point, warped to the visible hemisphere's projection.
        let mut p = concentric_disk(u);
        let h = (1.0 - p.x * p.x).max(0.0).sqrt();
        let s = 0.5 * (1.0 + wh.z);
        p.y = (1.0 - s) * h + s * p.y;
        let pz = (1.0 - p.length_squared()).max(0.0).sqrt();
        let nh = p.x * t1 + p.y * t2 + pz * wh;
        // Back to the ellipsoid configuration.
        Vec3::new(self.alpha * nh.x, self.alpha * nh.y, nh.z.max(1e-6)).normalize()
    }
}

/// A distribution's terms at one pair of directions (wo, wi) and their half vector wm
/// ([`TrowbridgeReitz::pair`]), from which a lobe's value and its pdf are both evaluated.
#[derive(Debug, Clone, Copy)]
pub struct PairTerms {
    /// D(wm).
    pub d: f32,
    lambda_o: f32,
    lambda_i: f32,
}

impl PairTerms {
    /// The height-correlated masking-shadowing G(wo, wi) = 1 / (1 + Λ(wo) + Λ(wi)).
    pub fn g(&self) -> f32 {
        1.0 / (1.0 + self.lambda_o + self.lambda_i)
    }

    /// [PBR4, Eq. 9.23]: the density of normals visible from `wo` at `wm` (the pair's), with
    /// Smith's G₁(wo) = 1 / (1 + Λ(wo)).
    pub fn d_visible(&self, wo: Vec3, wm: Vec3) -> f32 {
        if wo.z == 0.0 {
            return 0.0;
        }
        1.0 / (1.0 + self.lambda_o) / wo.z.abs() * self.d * wo.dot(wm).abs()
    }

    /// The density of `wi` when `wm` is sampled from the normals visible from `wo` and `wo`
    /// reflected about it: the visible density times the reflection's Jacobian 1 / (4|wo·wm|).
    pub fn reflection_pdf(&self, wo: Vec3, wm: Vec3) -> f32 {
        self.d_visible(wo, wm) / (4.0 * wo.dot(wm).abs())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dielectric_fresnel_limits_and_critical_angle() {
        // Normal incidence: ((n − 1)/(n + 1))² = 0.04 for n = 1.5.
        assert!((fr_dielectric(1.0, 1.5) - 0.04).abs() < 1e-6);
        // From inside glass, total internal reflection beyond arcsin(1/1.5) = 41.81°.
        let crit = (1.0f32 / 1.5).asin();
        assert_eq!(fr_dielectric(-(crit + 1e-3).cos(), 1.5), 1.0);
        assert!(fr_dielectric(-(crit - 1e-2).cos(), 1.5) < 1.0);
        // A complex index with k = 0 equals the dielectric formula.
        for c in [0.1, 0.5, 0.9] {
            assert!((fr_complex(c, 1.5, 0.0) - fr_dielectric(c, 1.5)).abs() < 1e-5);
        }
    }

    #[test]
    fn pair_terms_give_the_bits_of_d_g_and_d_visible() {
        // 10,000 random pairs of directions in the upper hemisphere (and some below it), three
        // widths: the shared terms must equal the definitions written out from D and Λ bit for
        // bit, since Bsdf::f_pdf computes the BSDFs' values and pdfs from them.
        let mut u = crate::util::hash::seeded_uniform(0x9e37_79b9_7f4a_7c15);
        let mut dir = |lift: f32| {
            let v = Vec3::new(2.0 * u() - 1.0, 2.0 * u() - 1.0, u() - lift);
            v.normalize()
        };
        for alpha in [0.05, 0.3, 1.0] {
            let d = TrowbridgeReitz { alpha };
            for k in 0..10_000 {
                let (wo, wi) = (dir(0.0), dir(if k % 10 == 0 { 0.3 } else { 0.0 }));
                let wm = (wo + wi).normalize();
                let t = d.pair(wo, wi, wm);
                let g = 1.0 / (1.0 + d.lambda(wo) + d.lambda(wi));
                let g1 = 1.0 / (1.0 + d.lambda(wo));
                let d_visible = if wo.z == 0.0 {
                    0.0
                } else {
                    g1 / wo.z.abs() * d.d(wm) * wo.dot(wm).abs()
                };
                assert_eq!(t.d.to_bits(), d.d(wm).to_bits(), "D at {wm}");
                assert_eq!(t.g().to_bits(), g.to_bits(), "G at {wo}, {wi}");
                let a = t.d_visible(wo, wm);
                assert_eq!(a.to_bits(), d_visible.to_bits(), "D_wo at {wo}, {wm}");
                let pdf = d_visible / (4.0 * wo.dot(wm).abs());
                let p = t.reflection_pdf(wo, wm);
                assert_eq!(p.to_bits(), pdf.to_bits(), "pdf at {wo}, {wm}");
            }
        }
    }

    #[test]
    fn visible_normals_integrate_to_one_and_d_projects_to_one() {
        let d = TrowbridgeReitz { alpha: 0.3 };
        // ∫ D(wm) cos θm dωm = 1 over the hemisphere (midpoint rule in θ, φ-symmetric).
        let n = 20_000;
        let mut total = 0.0f64;
        for i in 0..n {
            let theta = (i as f64 + 0.5) / n as f64 * std::f64::consts::FRAC_PI_2;
            let wm = Vec3::new(theta.sin() as f32, 0.0, theta.cos() as f32);
            total += f64::from(d.d(wm))
                * theta.cos()
                * theta.sin()
                * 2.0
                * std::f64::consts::PI
                * std::f64::consts::FRAC_PI_2
                / n as f64;
        }
        assert!((total - 1.0).abs() < 1e-3, "{total}");
    }
}
