//! BSDFs in the local shading frame (normal = +z): `f`, `sample_f` and `pdf`, pbrt's verbs.
//!
//! [PBR4] pbrt-v4 ch. 9. [Weidlich07] A. Weidlich, A. Wilkie, "Arbitrarily layered micro-facet
//! surfaces", GRAPHITE 2007 (the coated-diffuse approximation below is in its spirit: a
//! rough dielectric coat over a Lambertian base, with the base's internal inter-reflections
//! summed in closed form).
//!
//! Both directions point away from the surface. Radiance is transported (camera paths), so
//! refraction into a denser medium scales radiance by 1/η².

use std::f32::consts::FRAC_1_PI;

use glam::{Vec2, Vec3};

use super::microfacet::{PairTerms, TrowbridgeReitz, fr_complex, fr_dielectric, refract};
use super::sampling::{cosine_hemisphere, cosine_hemisphere_pdf};

/// How a conductor's Fresnel reflectance is given.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ConductorFresnel {
    /// A complex index of refraction per channel.
    Complex {
        /// Real part.
        eta: Vec3,
        /// Imaginary part (absorption).
        k: Vec3,
    },
    /// Reflectance that does not depend on angle (a tinted mirror).
    Constant(Vec3),
}

impl ConductorFresnel {
    fn eval(&self, cos_theta: f32) -> Vec3 {
        match *self {
            ConductorFresnel::Complex { eta, k } => Vec3::new(
                fr_complex(cos_theta, eta.x, k.x),
                fr_complex(cos_theta, eta.y, k.y),
                fr_complex(cos_theta, eta.z, k.z),
            ),
            ConductorFresnel::Constant(r) => r,
        }
    }
}

/// A BSDF at one shading point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Bsdf {
    /// Lambertian reflection.
    Diffuse {
        /// Albedo.
        reflectance: Vec3,
    },
    /// A conductor: a perfect mirror when `alpha` is zero, else Trowbridge–Reitz.
    Conductor {
        /// Fresnel reflectance.
        fresnel: ConductorFresnel,
        /// Microfacet width; 0 for a specular mirror.
        alpha: f32,
    },
    /// A smooth dielectric interface (glass) with relative index `eta` (inside / outside).
    Dielectric {
        /// Index of the inside (the side opposite the normal) relative to the outside.
        eta: f32,
        /// Whether the interface reflects by Fresnel; without, it refracts every ray but
        /// those beyond the critical angle (total internal reflection), as the media's
        /// interface law does ([Etter, Eq. 19–31], ray optics without the split).
        fresnel: bool,
    },
    /// A rough dielectric coat of index `eta` over a Lambertian base.
    CoatedDiffuse {
        /// The base's albedo.
        reflectance: Vec3,
        /// The coat's microfacet distribution.
        distrib: TrowbridgeReitz,
        /// The coat's index.
        eta: f32,
        /// The coat's internal diffuse reflectance, 1 − (1 − F_dr)/η².
        fdr_internal: f32,
    },
    /// A thin dielectric sheet of index `eta` (pbrt-v4 §9.5.3): Fresnel reflection R with the
    /// sheet's inter-reflections, R' = R + T²R/(1 − R²), and transmission 1 − R' straight
    /// through (wi = −wo).
    ThinDielectric {
        /// The sheet's index.
        eta: f32,
    },
    /// A Lambertian base plus a Trowbridge–Reitz reflection lobe:
    /// f = kd/π + ks D G / (4 cos θo cos θi), the energy-conserving reading of MTL's Phong
    /// model (`Kd`, `Ks`, `Ns`). `ks` is the lobe's reflectance at every angle (MTL has no
    /// Fresnel term); [`Bsdf::glossy`] scales both down where kd + ks would exceed 1.
    Glossy {
        /// Diffuse albedo.
        kd: Vec3,
        /// Glossy reflectance.
        ks: Vec3,
        /// The lobe's distribution.
        distrib: TrowbridgeReitz,
    },
}

/// A sampled direction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BsdfSample {
    /// The BSDF value for (wo, wi).
    pub f: Vec3,
    /// The sampled incident direction (local).
    pub wi: Vec3,
    /// Its pdf in solid angle (for a delta lobe, the discrete probability of the lobe).
    pub pdf: f32,
    /// Whether it came from a delta (specular) lobe.
    pub specular: bool,
}

fn same_hemisphere(a: Vec3, b: Vec3) -> bool {
    a.z * b.z > 0.0
}

fn reflect(wo: Vec3, n: Vec3) -> Vec3 {
    -wo + 2.0 * wo.dot(n) * n
}

impl Bsdf {
    /// The glossy BSDF of diffuse albedo `kd`, lobe reflectance `ks` and microfacet `alpha`
    /// (clamped to [0.01, 1]), both scaled by 1 / max(kd + ks) where that sum exceeds 1 in some
    /// channel; `None` when both are black.
    pub fn glossy(kd: Vec3, ks: Vec3, alpha: f32) -> Option<Bsdf> {
        let total = (kd + ks).max_element();
        if total <= 0.0 || !total.is_finite() {
            return None;
        }
        let norm = total.max(1.0);
        Some(Bsdf::Glossy {
            kd: kd / norm,
            ks: ks / norm,
            distrib: TrowbridgeReitz {
                alpha: alpha.clamp(0.01, 1.0),
            },
        })
    }

    /// Whether every lobe is a delta distribution (then `f` and `pdf` are zero and only
    /// `sample_f` gives directions).
    pub fn is_specular(&self) -> bool {
        match self {
            Bsdf::Diffuse { .. } | Bsdf::CoatedDiffuse { .. } | Bsdf::Glossy { .. } => false,
            Bsdf::Conductor { alpha, .. } => *alpha == 0.0,
            Bsdf::Dielectric { .. } | Bsdf::ThinDielectric { .. } => true,
        }
    }

    /// The albedo a denoiser should see.
    pub fn albedo(&self) -> Vec3 {
        match self {
            Bsdf::Diffuse { reflectance } | Bsdf::CoatedDiffuse { reflectance, .. } => *reflectance,
            Bsdf::Conductor { fresnel, .. } => fresnel.eval(1.0),
            Bsdf::Dielectric { .. } | Bsdf::ThinDielectric { .. } => Vec3::ONE,
            Bsdf::Glossy { kd, ks, .. } => *kd + *ks,
        }
    }

    /// The BSDF value for the pair of directions.
    pub fn f(&self, wo: Vec3, wi: Vec3) -> Vec3 {
        self.f_pdf(wo, wi).0
    }

    /// The BSDF value and the pdf with which `sample_f` returns `wi` (zero for delta lobes),
    /// evaluated together: what both need of a lobe (the half vector, the distribution's D
    /// and Λ(wo), the coat's Fresnel reflectance at `wo`) is computed once. [`Bsdf::f`] and
    /// [`Bsdf::pdf`] are its two halves (inlined, each keeps only its own arithmetic).
    #[inline(always)]
    pub fn f_pdf(&self, wo: Vec3, wi: Vec3) -> (Vec3, f32) {
        const NONE: (Vec3, f32) = (Vec3::ZERO, 0.0);
        match *self {
            Bsdf::Diffuse { reflectance } => {
                if same_hemisphere(wo, wi) {
                    (reflectance * FRAC_1_PI, cosine_hemisphere_pdf(wi.z.abs()))
                } else {
                    NONE
                }
            }
            Bsdf::Conductor { fresnel, alpha } => {
                if alpha == 0.0 || !same_hemisphere(wo, wi) {
                    return NONE;
                }
                let Some(wm) = half_vector(wo, wi) else {
                    return NONE;
                };
                let t = TrowbridgeReitz { alpha }.pair(wo, wi, wm);
                (
                    fresnel.eval(wo.dot(wm).abs()) * t.d * t.g() / (4.0 * wo.z.abs() * wi.z.abs()),
                    t.reflection_pdf(wo, wm),
                )
            }
            Bsdf::Dielectric { .. } | Bsdf::ThinDielectric { .. } => NONE,
            Bsdf::Glossy { kd, ks, distrib } => {
                if !same_hemisphere(wo, wi) {
                    return NONE;
                }
                let (spec_f, spec_pdf) = half_vector(wo, wi).map_or((0.0, 0.0), |wm| {
                    let t = distrib.pair(wo, wi, wm);
                    (
                        t.d * t.g() / (4.0 * wo.z.abs() * wi.z.abs()),
                        t.reflection_pdf(wo, wm),
                    )
                });
                let p_spec = Self::glossy_probability(kd, ks);
                (
                    kd * FRAC_1_PI + ks * spec_f,
                    p_spec * spec_pdf + (1.0 - p_spec) * cosine_hemisphere_pdf(wi.z.abs()),
                )
            }
            Bsdf::CoatedDiffuse {
                reflectance,
                distrib,
                eta,
                fdr_internal,
            } => {
                let has_f = same_hemisphere(wo, wi) && wo.z >= 0.0;
                let has_pdf = !(wo.z <= 0.0 || wi.z <= 0.0);
                if !has_f && !has_pdf {
                    return NONE;
                }
                // Either needs wo.z > 0, so |wo.z| = wo.z.
                let fr_o = fr_dielectric(wo.z, eta);
                let coat = half_vector(wo, wi).map(|wm| (wm, distrib.pair(wo, wi, wm)));
                let f = if has_f {
                    coat_specular(eta, wo, wi, coat)
                        + coat_diffuse(reflectance, eta, fdr_internal, fr_o, wi)
                } else {
                    Vec3::ZERO
                };
                let pdf = if has_pdf {
                    let p_spec = Self::coat_probability(reflectance, fr_o);
                    let spec = coat.map_or(0.0, |(wm, t)| t.reflection_pdf(wo, wm));
                    p_spec * spec + (1.0 - p_spec) * cosine_hemisphere_pdf(wi.z)
                } else {
                    0.0
                };
                (f, pdf)
            }
        }
    }

    /// The sample of a non-delta lobe that chose `wi` for `wo`: its value and this BSDF's pdf
    /// of it, or `None` when it leaves the hemisphere of `wo` or has no density.
    #[inline(always)]
    fn glossy_sample(&self, wo: Vec3, wi: Vec3) -> Option<BsdfSample> {
        if !same_hemisphere(wo, wi) {
            return None;
        }
        let (f, pdf) = self.f_pdf(wo, wi);
        (pdf > 0.0).then_some(BsdfSample {
            f,
            wi,
            pdf,
            specular: false,
        })
    }

    /// The probability of sampling the lobe of [`Bsdf::Glossy`]: its share of the largest
    /// channels, at least 0.1 of each while both lobes are there.
    fn glossy_probability(kd: Vec3, ks: Vec3) -> f32 {
        let (d, s) = (kd.max_element(), ks.max_element());
        match (d > 0.0, s > 0.0) {
            (_, false) => 0.0,
            (false, true) => 1.0,
            (true, true) => (s / (s + d)).clamp(0.1, 0.9),
        }
    }

    /// The probability of choosing the specular coat in [`Bsdf::CoatedDiffuse`], from the
    /// coat's Fresnel reflectance `fs` at |cos θo|.
    fn coat_probability(reflectance: Vec3, fs: f32) -> f32 {
        let fd = (1.0 - fs) * reflectance.max_element();
        (fs / (fs + fd).max(1e-6)).clamp(0.1, 1.0)
    }

    /// Samples wi given wo and two uniform numbers (`uc` picks the lobe, `u` the direction).
    pub fn sample_f(&self, wo: Vec3, uc: f32, u: Vec2) -> Option<BsdfSample> {
        match *self {
            Bsdf::Diffuse { .. } => {
                let mut wi = cosine_hemisphere(u);
                if wo.z < 0.0 {
                    wi.z = -wi.z;
                }
                let pdf = cosine_hemisphere_pdf(wi.z.abs());
                (pdf > 0.0).then(|| BsdfSample {
                    f: self.f(wo, wi),
                    wi,
                    pdf,
                    specular: false,
                })
            }
            Bsdf::Conductor { fresnel, alpha } => {
                if alpha == 0.0 {
                    // A perfect mirror.
                    let wi = Vec3::new(-wo.x, -wo.y, wo.z);
                    let cos = wi.z.abs();
                    return (cos > 0.0).then(|| BsdfSample {
                        f: fresnel.eval(cos) / cos,
                        wi,
                        pdf: 1.0,
                        specular: true,
                    });
                }
                let d = TrowbridgeReitz { alpha };
                let flip = if wo.z < 0.0 { -1.0 } else { 1.0 };
                let wm = d.sample_wm(wo * flip, u) * flip;
                let wi = reflect(wo, wm);
                self.glossy_sample(wo, wi)
            }
            Bsdf::Dielectric { eta, fresnel } => {
                // Choose reflection or transmission by the Fresnel reflectance (or, without
                // Fresnel, reflect only what total internal reflection sends back).
                let r = fr_dielectric(wo.z, eta);
                let r = if fresnel || r >= 1.0 { r } else { 0.0 };
                let t = 1.0 - r;
                if uc < r / (r + t) {
                    let wi = Vec3::new(-wo.x, -wo.y, wo.z);
                    return Some(BsdfSample {
                        f: Vec3::splat(r / wi.z.abs()),
                        wi,
                        pdf: r / (r + t),
                        specular: true,
                    });
                }
                // Refract: eta' is the index of the side wi enters relative to wo's side.
                let (n, etap) = if wo.z > 0.0 {
                    (Vec3::Z, eta)
                } else {
                    (-Vec3::Z, 1.0 / eta)
                };
                let wi = refract(wo, n, etap)?;
                Some(BsdfSample {
                    f: Vec3::splat(t / wi.z.abs() / (etap * etap)),
                    wi,
                    pdf: t / (r + t),
                    specular: true,
                })
            }
            Bsdf::ThinDielectric { eta } => {
                let (r, t) = thin_reflectance(wo.z.abs(), eta);
                let wi = if uc < r {
                    Vec3::new(-wo.x, -wo.y, wo.z)
                } else {
                    -wo
                };
                let (f, pdf) = if uc < r { (r, r) } else { (t, t) };
                let cos = wi.z.abs();
                (cos > 0.0 && pdf > 0.0).then(|| BsdfSample {
                    f: Vec3::splat(f / cos),
                    wi,
                    pdf,
                    specular: true,
                })
            }
            Bsdf::Glossy { kd, ks, distrib } => {
                let flip = if wo.z < 0.0 { -1.0 } else { 1.0 };
                let wi = if uc < Self::glossy_probability(kd, ks) {
                    reflect(wo, distrib.sample_wm(wo * flip, u) * flip)
                } else {
                    cosine_hemisphere(u) * Vec3::new(1.0, 1.0, flip)
                };
                self.glossy_sample(wo, wi)
            }
            Bsdf::CoatedDiffuse {
                reflectance,
                distrib,
                eta,
                ..
            } => {
                if wo.z <= 0.0 {
                    return None;
                }
                let p_spec = Self::coat_probability(reflectance, fr_dielectric(wo.z, eta));
                let wi = if uc < p_spec {
                    reflect(wo, distrib.sample_wm(wo, u))
                } else {
                    cosine_hemisphere(u)
                };
                self.glossy_sample(wo, wi)
            }
        }
    }

    /// The pdf with which `sample_f` returns `wi` (zero for delta lobes).
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        self.f_pdf(wo, wi).1
    }
}

/// The normalized half vector of a reflection pair, oriented to +z, if defined.
fn half_vector(wo: Vec3, wi: Vec3) -> Option<Vec3> {
    let wm = wo + wi;
    if wm.length_squared() == 0.0 || wo.z == 0.0 || wi.z == 0.0 {
        return None;
    }
    let wm = wm.normalize();
    Some(if wm.z < 0.0 { -wm } else { wm })
}

/// Reflectance and transmittance of a thin dielectric sheet at incident cosine `cos`: one
/// interface's Fresnel R, then the sheet's R + T²R/(1 − R²) (pbrt-v4 §9.5.3).
fn thin_reflectance(cos: f32, eta: f32) -> (f32, f32) {
    let r = fr_dielectric(cos, eta);
    if r >= 1.0 {
        return (1.0, 0.0);
    }
    let t = 1.0 - r;
    let r = r + t * t * r / (1.0 - r * r);
    (r, 1.0 - r)
}

/// The coat's microfacet reflection: D F G / (4 cos θo cos θi), from the half vector and the
/// distribution's terms there (`None`: no half vector, no reflection).
fn coat_specular(eta: f32, wo: Vec3, wi: Vec3, coat: Option<(Vec3, PairTerms)>) -> Vec3 {
    let Some((wm, t)) = coat else {
        return Vec3::ZERO;
    };
    Vec3::splat(fr_dielectric(wo.dot(wm), eta) * t.d * t.g() / (4.0 * wo.z * wi.z))
}

/// The base seen through the coat: light enters with 1 − F(θi), bounces between the base
/// (albedo ρ) and the coat's underside (diffuse reflectance F_int) — a geometric series,
/// 1/(1 − ρ F_int) — and leaves with 1 − F(θo), compressed into the outer hemisphere by 1/η².
/// For ρ = 1 the outgoing energy is exactly 1 − F(θi).
/// `fr_o` is the coat's Fresnel reflectance at wo, F(θo).
fn coat_diffuse(rho: Vec3, eta: f32, fdr_internal: f32, fr_o: f32, wi: Vec3) -> Vec3 {
    let t = (1.0 - fr_dielectric(wi.z, eta)) * (1.0 - fr_o);
    rho * (t * FRAC_1_PI / (eta * eta)) / (Vec3::ONE - rho * fdr_internal)
}

#[cfg(test)]
mod tests {
    use super::super::microfacet::fresnel_diffuse_reflectance;
    use super::super::sampler::Sampler;
    use super::*;

    /// The directional albedo ∫ f cos / pdf by sampling, and its standard error.
    fn albedo(b: &Bsdf, wo: Vec3, n: u32) -> (Vec3, f32) {
        let (mut sum, mut sum2) = (Vec3::ZERO, 0.0f64);
        for i in 0..n {
            let mut s = Sampler::new(11, 0, 0, i);
            let (uc, u) = (s.next_1d(), s.next_2d());
            if let Some(bs) = b.sample_f(wo, uc, u) {
                let w = bs.f * bs.wi.z.abs() / bs.pdf;
                sum += w;
                sum2 += f64::from(w.x) * f64::from(w.x);
            }
        }
        let mean = sum / n as f32;
        let var = (sum2 / f64::from(n) - f64::from(mean.x).powi(2)).max(0.0);
        (mean, (var / f64::from(n)).sqrt() as f32)
    }

    fn coated(rho: f32, roughness: f32) -> Bsdf {
        let eta = 1.5;
        Bsdf::CoatedDiffuse {
            reflectance: Vec3::splat(rho),
            distrib: TrowbridgeReitz {
                alpha: super::super::microfacet::roughness_to_alpha(roughness),
            },
            eta,
            fdr_internal: 1.0 - (1.0 - fresnel_diffuse_reflectance(eta)) / (eta * eta),
        }
    }

    /// The Fresnel reflectance of unpolarised light at incidence `theta` from index `n1` into
    /// `n2`, from the amplitude coefficients r_s and r_p (1 past the critical angle).
    fn fresnel_unpolarised(theta: f32, n1: f32, n2: f32) -> f32 {
        let (ci, si) = (f64::from(theta).cos(), f64::from(theta).sin());
        let (n1, n2) = (f64::from(n1), f64::from(n2));
        let st = n1 / n2 * si;
        if st >= 1.0 {
            return 1.0;
        }
        let ct = (1.0 - st * st).sqrt();
        let rs = (n1 * ci - n2 * ct) / (n1 * ci + n2 * ct);
        let rp = (n2 * ci - n1 * ct) / (n2 * ci + n1 * ct);
        ((rs * rs + rp * rp) / 2.0) as f32
    }

    /// ∫ f(wo, wi) |cos θi| dωi over the hemisphere of wo, by the midpoint rule in (θ, φ): the
    /// directional albedo from `f` alone, independent of the sampling.
    fn albedo_by_quadrature(b: &Bsdf, wo: Vec3) -> Vec3 {
        let (nt, np) = (256, 512);
        let (dt, dp) = (
            std::f64::consts::FRAC_PI_2 / f64::from(nt),
            std::f64::consts::TAU / f64::from(np),
        );
        let mut sum = glam::DVec3::ZERO;
        for i in 0..nt {
            let t = (f64::from(i) + 0.5) * dt;
            for j in 0..np {
                let p = (f64::from(j) + 0.5) * dp;
                let wi = glam::DVec3::new(t.sin() * p.cos(), t.sin() * p.sin(), t.cos());
                let wi = wi.as_vec3() * wo.z.signum();
                sum += b.f(wo, wi).as_dvec3() * t.cos() * t.sin() * dt * dp;
            }
        }
        sum.as_vec3()
    }

    #[test]
    fn glass_conserves_energy_and_reflects_totally_beyond_the_critical_angle() {
        let glass = Bsdf::Dielectric {
            eta: 1.5,
            fresnel: true,
        };
        // From outside: the weights f·cos/pdf are exactly 1 for reflection and 1/η² for
        // transmission (radiance compression), so E[w] = R + T/η².
        for theta in [0.0f32, 0.5, 1.0, 1.4] {
            let wo = Vec3::new(theta.sin(), 0.0, theta.cos());
            let r = fr_dielectric(wo.z, 1.5);
            let (a, se) = albedo(&glass, wo, 4096);
            let want = r + (1.0 - r) / 2.25;
            assert!(
                (a.x - want).abs() < 5.0 * se + 1e-4,
                "θ={theta}: {a} vs {want} ± {se}"
            );
        }
        // Energy from the sampled lobes themselves: the reflected flux R = f·cos of the mirror
        // sample, the transmitted flux T = f·cos·η'² of the refracted one (η' the ratio of
        // the indices, undoing the radiance compression). R is the textbook Fresnel
        // reflectance and R + T = 1, from outside and from inside below the critical angle.
        let crit = (1.0f32 / 1.5).asin();
        for (theta, outside) in [
            (0.0f32, true),
            (0.5, true),
            (1.0, true),
            (1.4, true),
            (0.0, false),
            (0.4, false),
            (crit - 0.02, false),
        ] {
            let wo = if outside {
                Vec3::new(theta.sin(), 0.0, theta.cos())
            } else {
                Vec3::new(theta.sin(), 0.0, -theta.cos())
            };
            let reflect = glass.sample_f(wo, 0.0, Vec2::splat(0.5)).unwrap();
            let refract = glass.sample_f(wo, 0.9999, Vec2::splat(0.5)).unwrap();
            assert_eq!(
                reflect.wi.z.signum(),
                wo.z.signum(),
                "θ={theta}: not reflected"
            );
            assert_eq!(
                refract.wi.z.signum(),
                -wo.z.signum(),
                "θ={theta}: not refracted"
            );
            let etap: f32 = if outside { 1.5 } else { 1.0 / 1.5 };
            let r = reflect.f.x * reflect.wi.z.abs();
            let t = refract.f.x * refract.wi.z.abs() * etap * etap;
            let (n1, n2) = if outside { (1.0, 1.5) } else { (1.5, 1.0) };
            let want = fresnel_unpolarised(theta, n1, n2);
            assert!(
                (r - want).abs() < 1e-5,
                "θ={theta}: R = {r}, Fresnel {want}"
            );
            assert!((r + t - 1.0).abs() < 1e-5, "θ={theta}: R + T = {r} + {t}");
            // The lobes are picked in proportion to their flux.
            assert!((reflect.pdf - want).abs() < 1e-5 && (refract.pdf - (1.0 - want)).abs() < 1e-5);
        }
        // From inside, past the critical angle arcsin(1/1.5): all light is reflected.
        for theta in [crit + 0.01, crit + 0.3] {
            let wo = Vec3::new(theta.sin(), 0.0, -theta.cos());
            for i in 0..64 {
                let bs = glass
                    .sample_f(wo, i as f32 / 64.0, Vec2::splat(0.5))
                    .unwrap();
                assert!(bs.wi.z < 0.0, "θ={theta}: transmitted");
                assert!((bs.f.x * bs.wi.z.abs() / bs.pdf - 1.0).abs() < 1e-6);
            }
        }
        // Just inside the critical angle some light leaves, refracted to near grazing.
        let wo = Vec3::new((crit - 0.01).sin(), 0.0, -(crit - 0.01).cos());
        let out = (0..64)
            .filter_map(|i| glass.sample_f(wo, i as f32 / 64.0, Vec2::splat(0.5)))
            .find(|bs| bs.wi.z > 0.0)
            .expect("some transmission below the critical angle");
        assert!(out.wi.z < 0.3, "{}", out.wi);
        // Snell: sin θt = η sin θi.
        let sin_t = (1.0 - out.wi.z * out.wi.z).sqrt();
        assert!((sin_t - 1.5 * (crit - 0.01).sin()).abs() < 1e-4);
    }

    #[test]
    fn a_thin_sheet_reflects_and_transmits_all_light_undeviated() {
        let sheet = Bsdf::ThinDielectric { eta: 1.5 };
        for theta in [0.0f32, 0.6, 1.3] {
            let wo = Vec3::new(theta.sin(), 0.0, theta.cos());
            let (r, t) = thin_reflectance(wo.z, 1.5);
            assert!((r + t - 1.0).abs() < 1e-6);
            // One interface's R plus the sheet's inter-reflections: at normal incidence
            // R = 0.04, R' = 2R/(1 + R) = 0.0769.
            if theta == 0.0 {
                assert!((r - 0.08 / 1.04).abs() < 1e-5, "{r}");
            }
            let (a, se) = albedo(&sheet, wo, 4096);
            assert!((a.x - 1.0).abs() < 1e-5 + 5.0 * se, "θ={theta}: {a}");
            let through = sheet.sample_f(wo, 0.999, Vec2::splat(0.5)).unwrap();
            assert_eq!(through.wi, -wo);
        }
    }

    #[test]
    fn glossy_lobes_are_scaled_to_conserve_energy() {
        let Some(Bsdf::Glossy { kd, ks, .. }) = Bsdf::glossy(Vec3::ONE, Vec3::splat(0.5), 0.3)
        else {
            panic!()
        };
        assert!(((kd + ks).max_element() - 1.0).abs() < 1e-6);
        assert_eq!(Bsdf::glossy(Vec3::ZERO, Vec3::ZERO, 0.3), None);
        // A white diffuse base plus a white lobe, scaled to sum 1: albedo ≤ 1 at every angle
        // (the lobe loses only its shadowing–masking share).
        let b = Bsdf::glossy(Vec3::splat(0.5), Vec3::splat(0.5), 0.1).unwrap();
        for theta in [0.1f32, 0.8, 1.3] {
            let wo = Vec3::new(theta.sin(), 0.0, theta.cos());
            let (a, se) = albedo(&b, wo, 8192);
            assert!(a.x > 0.8 && a.x < 1.0 + 5.0 * se, "θ={theta}: {a} ± {se}");
        }
    }

    #[test]
    fn sampling_matches_pdf_and_albedo_stays_below_one() {
        let cases = [
            Bsdf::Diffuse {
                reflectance: Vec3::splat(0.8),
            },
            Bsdf::Conductor {
                fresnel: ConductorFresnel::Constant(Vec3::ONE),
                alpha: 0.3,
            },
            coated(1.0, 0.025),
            coated(1.0, 0.15),
            coated(0.5, 0.5),
            Bsdf::glossy(Vec3::splat(0.6), Vec3::splat(0.4), 0.2).unwrap(),
            Bsdf::glossy(Vec3::splat(0.9), Vec3::splat(0.9), 0.05).unwrap(),
            Bsdf::glossy(Vec3::ZERO, Vec3::ONE, 0.5).unwrap(),
        ];
        for b in &cases {
            for theta in [0.1f32, 0.7, 1.2] {
                let wo = Vec3::new(theta.sin(), 0.0, theta.cos());
                let (a, se) = albedo(b, wo, 8192);
                // A diffuse surface's albedo is its reflectance at every angle, both by
                // sampling (every weight is ρ; 2e-4 allows for the f32 sum of 8192 of them)
                // and by integrating f·cos.
                if let Bsdf::Diffuse { reflectance } = b {
                    assert!(
                        (a - *reflectance).abs().max_element() < 2e-4,
                        "θ={theta}: {a}"
                    );
                    let q = albedo_by_quadrature(b, wo);
                    assert!(
                        (q - *reflectance).abs().max_element() < 1e-4,
                        "θ={theta}: {q}"
                    );
                }
                assert!(
                    a.x < 1.0 + 5.0 * se + 1e-3,
                    "{b:?} θ={theta}: albedo {a} ± {se}"
                );
                // sample_f's pdf is the pdf() of the same pair.
                let mut s = Sampler::new(5, 1, 1, 0);
                for _ in 0..32 {
                    let (uc, u) = (s.next_1d(), s.next_2d());
                    if let Some(bs) = b.sample_f(wo, uc, u) {
                        let p = b.pdf(wo, bs.wi);
                        assert!((bs.pdf - p).abs() <= 1e-3 * p.max(1.0), "{b:?}");
                    }
                }
            }
        }
        // The white coated base returns 1 − F(θ) from the base plus the coat's reflection:
        // close to 1 at normal incidence for a smooth-ish coat.
        let (a, se) = albedo(&coated(1.0, 0.025), Vec3::Z, 16384);
        assert!((a.x - 1.0).abs() < 0.03 + 5.0 * se, "{a}");
    }
}
