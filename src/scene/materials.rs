//! `[[materials]]`: the section of each material `type`, the named materials they become, the MTL
//! colours of meshes, and the defaults.

use glam::Vec3;
use serde::Deserialize;
use toml::Spanned;
use toml::de::DeValue;

use super::check::Rgb;
use super::error::SceneError;
use super::pbr_material::{TextureRef, unit};
use super::surface_maps::{self, SurfaceMaps};
use super::{Loader, check};
use crate::render::bsdf::ConductorFresnel;
use crate::render::material::{Emission, Material, Mix, Scattering};

/// The known `type`s of `[[materials]]`.
pub const KINDS: &str =
    "diffuse, conductor, mirror, dielectric, coated-diffuse, emissive, pbr, mix";

/// The materials of a scene being loaded: each with its name where the file gave one.
#[derive(Default)]
pub(super) struct Materials {
    pub list: Vec<Material>,
    names: Vec<Option<String>>,
    /// The grey diffuse of surfaces that name no material, once needed.
    default: Option<u32>,
    /// The black surface of light geometry, once needed.
    black: Option<u32>,
}

impl Materials {
    pub fn push(&mut self, m: Material, name: Option<String>) -> u32 {
        self.list.push(m);
        self.names.push(name);
        (self.list.len() - 1) as u32
    }

    /// The names given in the file, in order.
    pub fn names(&self) -> Vec<String> {
        self.names.iter().flatten().cloned().collect()
    }

    /// The grey diffuse of surfaces that name no material.
    pub fn default_diffuse(&mut self) -> u32 {
        match self.default {
            Some(i) => i,
            None => {
                let i = self.push(Material::diffuse(Vec3::splat(0.5)), None);
                *self.default.insert(i)
            }
        }
    }

    /// The black (non-reflecting) surface of a light's own geometry.
    pub fn light_surface(&mut self) -> u32 {
        match self.black {
            Some(i) => i,
            None => {
                let i = self.push(Scattering::None.into(), None);
                *self.black.insert(i)
            }
        }
    }

    /// The index of the material named `name`.
    pub fn find(&self, name: &str) -> Option<u32> {
        self.names
            .iter()
            .position(|n| n.as_deref() == Some(name))
            .map(|i| i as u32)
    }
}

/// `type = "diffuse"`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DiffuseSection {
    #[serde(rename = "type")]
    _kind: String,
    /// The name objects refer to.
    pub name: Spanned<String>,
    /// Albedo per channel, each in [0, 1] (× the texture, where there is one).
    pub reflectance: Spanned<Rgb>,
    /// Albedo image (sRGB unless its table says otherwise), scaled by `reflectance`.
    pub reflectance_texture: Option<Spanned<TextureRef>>,
}

/// `type = "conductor"`: a metal by complex index, or by angle-independent reflectance.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConductorSection {
    #[serde(rename = "type")]
    _kind: String,
    /// The name objects refer to.
    pub name: Spanned<String>,
    /// Real part of the index (with `k`).
    pub eta: Option<Spanned<Rgb>>,
    /// Imaginary part of the index (with `eta`).
    pub k: Option<Spanned<Rgb>>,
    /// Reflectance, instead of `eta` and `k`.
    pub reflectance: Option<Spanned<Rgb>>,
    /// pbrt roughness (α = √roughness); 0 is a perfect mirror.
    #[serde(default = "zero")]
    pub roughness: Spanned<f32>,
}

/// `type = "mirror"`: a perfect specular reflector.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MirrorSection {
    #[serde(rename = "type")]
    _kind: String,
    /// The name objects refer to.
    pub name: Spanned<String>,
    /// Reflectance [default: 1].
    pub reflectance: Option<Spanned<Rgb>>,
}

/// `type = "dielectric"`: smooth glass.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DielectricSection {
    #[serde(rename = "type")]
    _kind: String,
    /// The name objects refer to.
    pub name: Spanned<String>,
    /// Index of refraction [default: 1.5].
    #[serde(default = "default_eta")]
    pub eta: Spanned<f32>,
    /// Fresnel reflection at the surface [default: true]; `false` refracts every ray but
    /// those totally reflected, like a medium's interface.
    #[serde(default = "default_true")]
    pub fresnel: bool,
    /// A thin sheet of the glass [default: false]: Fresnel reflection with the
    /// inter-reflections inside the sheet, the rest let through undeviated (pbrt-v4's
    /// `thindielectric`; [`Scattering::ThinDielectric`]).
    #[serde(default)]
    pub thin: Option<Spanned<bool>>,
}

fn default_true() -> bool {
    true
}

/// `type = "coated-diffuse"`: pbrt-v4's `coateddiffuse`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CoatedDiffuseSection {
    #[serde(rename = "type")]
    _kind: String,
    /// The name objects refer to.
    pub name: Spanned<String>,
    /// Base albedo, each channel in [0, 1] (× the texture, where there is one).
    pub reflectance: Spanned<Rgb>,
    /// Base albedo image (sRGB unless its table says otherwise), scaled by `reflectance`.
    pub reflectance_texture: Option<Spanned<TextureRef>>,
    /// pbrt roughness of the coat (α = √roughness) [default: 0].
    #[serde(default = "zero")]
    pub roughness: Spanned<f32>,
    /// Coat index [default: 1.5].
    #[serde(default = "default_eta")]
    pub eta: Spanned<f32>,
}

/// `type = "emissive"`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EmissiveSection {
    #[serde(rename = "type")]
    _kind: String,
    /// The name objects refer to.
    pub name: Spanned<String>,
    /// Emitted radiance.
    pub radiance: Spanned<Rgb>,
    /// Whether the back side emits too [default: false].
    #[serde(default)]
    pub two_sided: bool,
}

/// `type = "mix"`: pbrt-v4's `mix`, one of two materials defined before it at each hit.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MixSection {
    #[serde(rename = "type")]
    _kind: String,
    /// The name objects refer to.
    pub name: Spanned<String>,
    /// The two materials' names.
    pub materials: Spanned<Vec<Spanned<String>>>,
    /// The probability of the second, in [0, 1] [default: 0.5].
    pub amount: Option<Spanned<f32>>,
}

fn zero() -> Spanned<f32> {
    Spanned::new(0..0, 0.0)
}

fn default_eta() -> Spanned<f32> {
    Spanned::new(0..0, 1.5)
}

impl Loader<'_> {
    /// Reads one `[[materials]]` table.
    pub(super) fn material(
        &mut self,
        kind: &str,
        value: &Spanned<DeValue<'_>>,
    ) -> Result<(), SceneError> {
        let loc = self.loc;
        // The scattering materials' alpha and displacement keys, read on their own.
        let (value, maps) = match kind {
            "diffuse" | "conductor" | "mirror" | "dielectric" | "coated-diffuse" => {
                let (rest, keys) = surface_maps::split(value);
                (rest, Some(loc.object::<SurfaceMaps>(&keys)?))
            }
            _ => (value.clone(), None),
        };
        let value = &value;
        let (name, m) = match kind {
            "diffuse" => {
                let s: DiffuseSection = loc.object(value)?;
                let r = check::rgb(loc, &s.reflectance, "reflectance", Some(1.0))?;
                let reflectance = self.albedo(r, s.reflectance_texture.as_ref())?;
                (s.name, Scattering::Diffuse { reflectance }.into())
            }
            "conductor" => {
                let s: ConductorSection = loc.object(value)?;
                let fresnel = match (&s.eta, &s.k, &s.reflectance) {
                    (Some(eta), Some(k), None) => ConductorFresnel::Complex {
                        eta: check::rgb(loc, eta, "eta", None)?.max(Vec3::splat(1e-3)),
                        k: check::rgb(loc, k, "k", None)?,
                    },
                    (None, None, Some(r)) => {
                        ConductorFresnel::Constant(check::rgb(loc, r, "reflectance", Some(1.0))?)
                    }
                    _ => {
                        return Err(loc.error(
                            value.span(),
                            format!(
                                "material {:?}: a conductor needs either `eta` and `k`, or `reflectance`",
                                s.name.get_ref()
                            ),
                        ));
                    }
                };
                let rough = check::roughness(loc, &s.roughness)?;
                let alpha = crate::render::microfacet::roughness_to_alpha(rough);
                (s.name, Scattering::Conductor { fresnel, alpha }.into())
            }
            "mirror" => {
                let s: MirrorSection = loc.object(value)?;
                let r = match &s.reflectance {
                    Some(r) => check::rgb(loc, r, "reflectance", Some(1.0))?,
                    None => Vec3::ONE,
                };
                (
                    s.name,
                    Scattering::Conductor {
                        fresnel: ConductorFresnel::Constant(r),
                        alpha: 0.0,
                    }
                    .into(),
                )
            }
            "dielectric" => {
                let s: DielectricSection = loc.object(value)?;
                let eta = check::positive(loc, &s.eta, "eta")?;
                let thin = s.thin.as_ref().filter(|t| *t.get_ref());
                let scattering = match (thin, s.fresnel) {
                    (None, fresnel) => Scattering::Dielectric { eta, fresnel },
                    (Some(_), true) => Scattering::ThinDielectric { eta },
                    (Some(t), false) => {
                        return Err(loc.error(
                            t.span(),
                            "thin: a thin sheet always reflects by Fresnel (fresnel = false \
                             is for a solid glass only)",
                        ));
                    }
                };
                (s.name, scattering.into())
            }
            "coated-diffuse" => {
                let s: CoatedDiffuseSection = loc.object(value)?;
                let r = check::rgb(loc, &s.reflectance, "reflectance", Some(1.0))?;
                let reflectance = self.albedo(r, s.reflectance_texture.as_ref())?;
                let rough = check::roughness(loc, &s.roughness)?;
                let eta = check::positive(loc, &s.eta, "eta")?;
                (s.name, Material::coated_diffuse(reflectance, rough, eta))
            }
            "emissive" => {
                let s: EmissiveSection = loc.object(value)?;
                let radiance = check::rgb(loc, &s.radiance, "radiance", None)?;
                (
                    s.name,
                    Material::emissive(Emission::uniform(radiance, s.two_sided)),
                )
            }
            "pbr" => {
                let s: super::pbr_material::PbrSection = loc.object(value)?;
                let m = self.pbr(&s)?;
                (s.name, m)
            }
            "mix" => {
                let s: MixSection = loc.object(value)?;
                let [a, b] = s.materials.get_ref().as_slice() else {
                    return Err(loc.error(s.materials.span(), "a mix takes two material names"));
                };
                let materials = [self.lookup(Some(a))?, self.lookup(Some(b))?];
                let textured = materials
                    .iter()
                    .any(|&i| self.materials.list[i as usize].is_textured());
                let mix = Mix {
                    materials,
                    amount: unit(loc, s.amount.as_ref(), "amount", 0.5)?,
                    textured,
                };
                (
                    s.name,
                    Material {
                        mix: Some(mix),
                        ..Scattering::None.into()
                    },
                )
            }
            other => {
                return Err(loc.error(
                    value.span(),
                    format!("unknown material type {other:?} (known: {KINDS})"),
                ));
            }
        };
        if name.get_ref().is_empty() {
            return Err(loc.error(name.span(), "material name must not be empty"));
        }
        if self.materials.find(name.get_ref()).is_some() {
            return Err(loc.error(
                name.span(),
                format!("material {:?} is defined twice", name.get_ref()),
            ));
        }
        let m = match &maps {
            Some(s) => self.surface_maps(m, s)?,
            None => m,
        };
        self.materials.push(m, Some(name.into_inner()));
        Ok(())
    }

    /// The material a surface names, or the default grey diffuse when it names none.
    pub(super) fn lookup(&mut self, name: Option<&Spanned<String>>) -> Result<u32, SceneError> {
        let Some(name) = name else {
            return Ok(self.materials.default_diffuse());
        };
        self.materials.find(name.get_ref()).ok_or_else(|| {
            let known = self.materials.names();
            self.loc.error(
                name.span(),
                format!(
                    "unknown material {:?} (known: {})",
                    name.get_ref(),
                    if known.is_empty() {
                        "none defined".to_string()
                    } else {
                        known.join(", ")
                    }
                ),
            )
        })
    }
}
