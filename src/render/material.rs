//! Materials: what a surface is made of, turned into a [`Bsdf`] at each hit.
//!
//! The closed set of kinds of the scene format (`docs/scene-format.md`): diffuse,
//! conductor/mirror, dielectric, coated diffuse (pbrt-v4's `coateddiffuse`, approximated by a
//! rough dielectric coat over a Lambertian base), and emissive.

use glam::Vec3;

use super::bsdf::{Bsdf, ConductorFresnel};
use super::microfacet::{TrowbridgeReitz, fresnel_diffuse_reflectance, roughness_to_alpha};

/// Light a surface emits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Emission {
    /// Emitted radiance.
    pub radiance: Vec3,
    /// Whether the back side emits too.
    pub two_sided: bool,
}

impl Emission {
    /// Radiance leaving towards `w` from a surface with normal `n`.
    pub fn l(&self, n: Vec3, w: Vec3) -> Vec3 {
        if self.two_sided || n.dot(w) > 0.0 {
            self.radiance
        } else {
            Vec3::ZERO
        }
    }
}

/// A material of the scene.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Material {
    /// Lambertian.
    Diffuse {
        /// Albedo.
        reflectance: Vec3,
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
    /// Diffuse under a rough clear coat.
    CoatedDiffuse {
        /// The base albedo.
        reflectance: Vec3,
        /// Coat α.
        alpha: f32,
        /// Coat index.
        eta: f32,
        /// 1 − (1 − F_dr(η))/η², precomputed.
        fdr_internal: f32,
    },
    /// Emits light and reflects none.
    Emissive(Emission),
}

impl Material {
    /// A coated diffuse material with pbrt's roughness convention (α = √roughness), clamped
    /// to α ≥ 0.01 so the coat stays a (very sharp) microfacet lobe.
    pub fn coated_diffuse(reflectance: Vec3, roughness: f32, eta: f32) -> Material {
        Material::CoatedDiffuse {
            reflectance,
            alpha: roughness_to_alpha(roughness).max(0.01),
            eta,
            fdr_internal: 1.0 - (1.0 - fresnel_diffuse_reflectance(eta)) / (eta * eta),
        }
    }

    /// The BSDF, or `None` for a surface that reflects nothing.
    pub fn bsdf(&self) -> Option<Bsdf> {
        match *self {
            Material::Diffuse { reflectance } => {
                (reflectance != Vec3::ZERO).then_some(Bsdf::Diffuse { reflectance })
            }
            Material::Conductor { fresnel, alpha } => Some(Bsdf::Conductor { fresnel, alpha }),
            Material::Dielectric { eta, fresnel } => Some(Bsdf::Dielectric { eta, fresnel }),
            Material::CoatedDiffuse {
                reflectance,
                alpha,
                eta,
                fdr_internal,
            } => Some(Bsdf::CoatedDiffuse {
                reflectance,
                distrib: TrowbridgeReitz { alpha },
                eta,
                fdr_internal,
            }),
            Material::Emissive(_) => None,
        }
    }

    /// What the surface emits, if anything.
    pub fn emission(&self) -> Option<Emission> {
        match self {
            Material::Emissive(e) => Some(*e),
            _ => None,
        }
    }

    /// Whether the two sides differ (an interface between inside and outside): then shading
    /// keeps the outward normal instead of facing it towards the viewer.
    pub fn has_interior(&self) -> bool {
        matches!(self, Material::Dielectric { .. })
    }
}
