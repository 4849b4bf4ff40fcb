//! Materials: what a surface is made of, turned into a [`Bsdf`] at each hit.
//!
//! A material is its scattering (the closed set of kinds of the scene format,
//! `docs/scene-format.md`: diffuse, conductor/mirror, dielectric, thin dielectric, coated
//! diffuse — pbrt-v4's `coateddiffuse`, approximated by a rough dielectric coat over a
//! Lambertian base — and glossy, the diffuse-plus-microfacet layer MTL files describe), plus
//! what any of them may carry: emission, an alpha cut-out and a bump or normal map. Colours and
//! roughness may be textures ([`super::texture`]), read at the hit's [`TexCoord`].

use glam::Vec3;

use super::bsdf::{Bsdf, ConductorFresnel};
use super::bump::NormalMap;
use super::microfacet::{TrowbridgeReitz, fresnel_diffuse_reflectance, roughness_to_alpha};
use super::texture::{ColorTexture, ImageMap, ScalarTexture, TexCoord};
use crate::geometry::Ray;
use crate::geometry::cutout::hit_uniform;

/// Light a surface emits.
#[derive(Debug, Clone, PartialEq)]
pub struct Emission {
    /// Emitted radiance (the factor of `texture` when there is one).
    pub radiance: Vec3,
    /// Whether the back side emits too.
    pub two_sided: bool,
    /// An image the radiance is multiplied by (MTL's `map_Ke`).
    pub texture: Option<ImageMap>,
}

impl Emission {
    /// Uniform emission.
    pub fn uniform(radiance: Vec3, two_sided: bool) -> Emission {
        Emission {
            radiance,
            two_sided,
            texture: None,
        }
    }

    /// Radiance leaving towards `w` from a surface with normal `n`, at `tc`.
    pub fn l(&self, n: Vec3, w: Vec3, tc: &TexCoord) -> Vec3 {
        if !(self.two_sided || n.dot(w) > 0.0) {
            return Vec3::ZERO;
        }
        match &self.texture {
            Some(map) => self.radiance * map.lookup(tc).truncate(),
            None => self.radiance,
        }
    }
}

/// How a material scatters light.
#[derive(Debug, Clone, PartialEq)]
pub enum Scattering {
    /// Lambertian.
    Diffuse {
        /// Albedo.
        reflectance: ColorTexture,
    },
    /// A metal or mirror.
    Conductor {
        /// Its Fresnel reflectance.
        fresnel: ConductorFresnel,
        /// Microfacet α (0: specular).
        alpha: f32,
    },
    /// Smooth glass.
    Dielectric {
        /// Index of refraction.
        eta: f32,
        /// Fresnel reflection at the surface (else refraction only, but for total internal
        /// reflection).
        fresnel: bool,
    },
    /// A thin glass sheet: reflects by Fresnel (with the inter-reflections inside the sheet)
    /// and lets the rest through undeviated (pbrt-v4's `thindielectric`, §9.5.3).
    ThinDielectric {
        /// The sheet's index.
        eta: f32,
    },
    /// Diffuse under a rough clear coat.
    CoatedDiffuse {
        /// The base albedo.
        reflectance: ColorTexture,
        /// Coat α.
        alpha: f32,
        /// Coat index.
        eta: f32,
        /// 1 − (1 − F_dr(η))/η², precomputed.
        fdr_internal: f32,
    },
    /// A Lambertian base plus a Trowbridge–Reitz reflection lobe of its own colour (MTL's
    /// `Kd`, `Ks` and `Ns`, and the `Pr`/`Pm` extension); see [`Bsdf::Glossy`]. With
    /// `metallic` m, the lobes are those of the metallic–roughness model: diffuse
    /// `diffuse`·(1 − m) and lobe reflectance `specular`·(1 − m) + `diffuse`·m.
    Glossy {
        /// Diffuse albedo (the base colour).
        diffuse: ColorTexture,
        /// Reflectance of the glossy lobe (of the dielectric part, with `metallic`).
        specular: ColorTexture,
        /// Roughness r, the lobe's microfacet α = r².
        roughness: ScalarTexture,
        /// Metalness in [0, 1], if the material has one.
        metallic: Option<ScalarTexture>,
    },
    /// No scattering at all (a surface that only emits, or a light's own black surface).
    None,
}

/// A material of the scene.
#[derive(Debug, Clone, PartialEq)]
pub struct Material {
    /// How it scatters.
    pub scattering: Scattering,
    /// What it emits.
    pub emission: Option<Emission>,
    /// Its opacity, for alpha cut-outs (1: there; 0: a hole; between: a hit is kept with that
    /// probability).
    pub alpha: Option<ScalarTexture>,
    /// A bump or normal map that tilts the shading normal.
    pub normal_map: Option<NormalMap>,
    /// Where it is one of two other materials at each hit ([`chosen`]; its own scattering
    /// is then [`Scattering::None`], never read).
    pub mix: Option<Mix>,
}

/// pbrt-v4's `mix` material: one of two materials of the scene at each hit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mix {
    /// The two, by index (defined before the mix, so a chain of mixes ends).
    pub materials: [u32; 2],
    /// The probability of the second, in [0, 1].
    pub amount: f32,
    /// Whether either reads texture coordinates.
    pub textured: bool,
}

impl Mix {
    /// pbrt-v4's `MixMaterial::ChooseMaterial`: the second material with probability
    /// `amount`, by a uniform number hashed from the point `p`, the direction `wo` and the
    /// mix's own index `id`, so the same for every look-up of one hit.
    pub fn choose(&self, id: u32, p: Vec3, wo: Vec3) -> u32 {
        let [first, second] = self.materials;
        if self.amount <= 0.0 {
            return first;
        }
        if self.amount >= 1.0 {
            return second;
        }
        let u = hit_uniform(&Ray::new(p, wo), id, 0.0, 0.0);
        if self.amount < u { first } else { second }
    }
}

/// The material `id` of `materials` is at a hit at `p` seen from `wo`: itself, or for a mix
/// the one it chooses there (again, where that is a mix).
pub fn chosen(materials: &[Material], mut id: u32, p: Vec3, wo: Vec3) -> u32 {
    while let Some(m) = &materials[id as usize].mix {
        id = m.choose(id, p, wo);
    }
    id
}

impl From<Scattering> for Material {
    fn from(scattering: Scattering) -> Material {
        Material {
            scattering,
            emission: None,
            alpha: None,
            normal_map: None,
            mix: None,
        }
    }
}

impl Material {
    /// A Lambertian material of constant albedo.
    pub fn diffuse(reflectance: Vec3) -> Material {
        Scattering::Diffuse {
            reflectance: ColorTexture::Constant(reflectance),
        }
        .into()
    }

    /// A surface that emits `e` and reflects nothing.
    pub fn emissive(e: Emission) -> Material {
        Material {
            emission: Some(e),
            ..Scattering::None.into()
        }
    }

    /// A coated diffuse material with pbrt's roughness convention (α = √roughness), clamped
    /// to α ≥ 0.01 so the coat stays a (very sharp) microfacet lobe.
    pub fn coated_diffuse(reflectance: ColorTexture, roughness: f32, eta: f32) -> Material {
        Scattering::CoatedDiffuse {
            reflectance,
            alpha: roughness_to_alpha(roughness).max(0.01),
            eta,
            fdr_internal: 1.0 - (1.0 - fresnel_diffuse_reflectance(eta)) / (eta * eta),
        }
        .into()
    }

    /// The BSDF at `tc`, or `None` for a surface that reflects nothing.
    pub fn bsdf(&self, tc: &TexCoord) -> Option<Bsdf> {
        match &self.scattering {
            Scattering::Diffuse { reflectance } => {
                let reflectance = reflectance.eval(tc);
                (reflectance != Vec3::ZERO).then_some(Bsdf::Diffuse { reflectance })
            }
            &Scattering::Conductor { fresnel, alpha } => Some(Bsdf::Conductor { fresnel, alpha }),
            &Scattering::Dielectric { eta, fresnel } => Some(Bsdf::Dielectric { eta, fresnel }),
            &Scattering::ThinDielectric { eta } => Some(Bsdf::ThinDielectric { eta }),
            Scattering::CoatedDiffuse {
                reflectance,
                alpha,
                eta,
                fdr_internal,
            } => Some(Bsdf::CoatedDiffuse {
                reflectance: reflectance.eval(tc),
                distrib: TrowbridgeReitz { alpha: *alpha },
                eta: *eta,
                fdr_internal: *fdr_internal,
            }),
            Scattering::Glossy {
                diffuse,
                specular,
                roughness,
                metallic,
            } => {
                let (base, spec) = (diffuse.eval(tc), specular.eval(tc));
                let (kd, ks) = match metallic {
                    Some(m) => {
                        let m = m.eval(tc).clamp(0.0, 1.0);
                        (base * (1.0 - m), spec * (1.0 - m) + base * m)
                    }
                    None => (base, spec),
                };
                Bsdf::glossy(kd, ks, roughness.eval(tc).powi(2))
            }
            Scattering::None => None,
        }
    }

    /// What the surface emits, if anything.
    pub fn emission(&self) -> Option<&Emission> {
        self.emission.as_ref()
    }

    /// Whether the two sides differ (an interface between inside and outside): then shading
    /// keeps the outward normal instead of facing it towards the viewer.
    pub fn has_interior(&self) -> bool {
        matches!(self.scattering, Scattering::Dielectric { .. })
    }

    /// The images it reads.
    pub fn images(&self) -> Vec<&ImageMap> {
        fn color(c: &ColorTexture) -> Option<&ImageMap> {
            match c {
                ColorTexture::Image { map, .. } => Some(map),
                ColorTexture::Constant(_) => None,
            }
        }
        fn scalar(c: &ScalarTexture) -> Option<&ImageMap> {
            match c {
                ScalarTexture::Image { map, .. } => Some(map),
                ScalarTexture::Cutoff { texture, .. } => scalar(texture),
                ScalarTexture::Constant(_) => None,
            }
        }
        let mut out = Vec::new();
        match &self.scattering {
            Scattering::Diffuse { reflectance } | Scattering::CoatedDiffuse { reflectance, .. } => {
                out.extend(color(reflectance));
            }
            Scattering::Glossy {
                diffuse,
                specular,
                roughness,
                metallic,
            } => {
                out.extend(color(diffuse));
                out.extend(color(specular));
                out.extend(scalar(roughness));
                out.extend(metallic.as_ref().and_then(scalar));
            }
            _ => {}
        }
        out.extend(self.emission.as_ref().and_then(|e| e.texture.as_ref()));
        out.extend(self.alpha.as_ref().and_then(scalar));
        match &self.normal_map {
            Some(NormalMap::Bump { height, .. }) => out.extend(scalar(height)),
            Some(NormalMap::Normal { map, .. }) => out.push(map),
            None => {}
        }
        out
    }

    /// Whether any of its properties reads texture coordinates (then its meshes keep theirs).
    pub fn is_textured(&self) -> bool {
        self.mix.is_some_and(|m| m.textured) || !self.images().is_empty()
    }
}
