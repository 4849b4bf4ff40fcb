//! `[[lights]]`: the section of each light `type` (point, spot, distant, beam, sphere and quad
//! lights, and the environment), and the lights they become.

use std::path::PathBuf;
use std::sync::Arc;

use glam::Vec3;
use serde::Deserialize;
use toml::Spanned;
use toml::de::DeValue;

use super::check::Rgb;
use super::error::SceneError;
use super::locator::Locator;
use super::{Loader, check, image};
use crate::geometry::Shape;
use crate::render::light::{EnvMap, Light};
use crate::render::sampling::Frame;

/// The known `type`s of `[[lights]]`.
pub const KINDS: &str = "point, spot, distant, beam, sphere, quad, environment, environment-map";

/// `type = "point"` light.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointLightSection {
    #[serde(rename = "type")]
    _kind: String,
    /// A name for messages.
    pub name: Option<String>,
    /// Where it is.
    pub position: Spanned<Vec3>,
    /// Radiant intensity (W/sr per channel).
    pub intensity: Spanned<Rgb>,
}

/// `type = "spot"` light.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpotLightSection {
    #[serde(rename = "type")]
    _kind: String,
    /// A name for messages.
    pub name: Option<String>,
    /// Where it is.
    pub position: Spanned<Vec3>,
    /// The point it shines at.
    pub look_at: Spanned<Vec3>,
    /// Radiant intensity on the axis.
    pub intensity: Spanned<Rgb>,
    /// Half angle of the cone, degrees [default: 30].
    #[serde(default = "default_cone")]
    pub cone_angle: Spanned<f32>,
    /// Width of the smooth falloff at the edge, degrees [default: 5].
    #[serde(default = "default_cone_delta")]
    pub cone_delta: Spanned<f32>,
}

fn default_cone() -> Spanned<f32> {
    Spanned::new(0..0, 30.0)
}

fn default_cone_delta() -> Spanned<f32> {
    Spanned::new(0..0, 5.0)
}

/// `type = "sphere"` light: a visible emitting sphere.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SphereLightSection {
    #[serde(rename = "type")]
    _kind: String,
    /// A name for messages.
    pub name: Option<String>,
    /// Centre.
    pub center: Spanned<Vec3>,
    /// Radius (> 0).
    pub radius: Spanned<f32>,
    /// Emitted radiance.
    pub radiance: Spanned<Rgb>,
}

/// `type = "quad"` light: a visible emitting parallelogram.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QuadLightSection {
    #[serde(rename = "type")]
    _kind: String,
    /// A name for messages.
    pub name: Option<String>,
    /// One corner.
    pub corner: Spanned<Vec3>,
    /// First edge from the corner.
    pub edge1: Spanned<Vec3>,
    /// Second edge; light leaves on the side of edge1 × edge2.
    pub edge2: Spanned<Vec3>,
    /// Emitted radiance.
    pub radiance: Spanned<Rgb>,
    /// Whether the back emits too [default: false].
    #[serde(default)]
    pub two_sided: bool,
}

/// `type = "distant"` light: the sun.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DistantLightSection {
    #[serde(rename = "type")]
    _kind: String,
    /// A name for messages.
    pub name: Option<String>,
    /// The direction the light travels in (non-zero).
    pub direction: Spanned<Vec3>,
    /// Irradiance on a surface facing the light.
    pub irradiance: Spanned<Rgb>,
}

/// `type = "beam"` light: a collimated beam of finite radius.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BeamLightSection {
    #[serde(rename = "type")]
    _kind: String,
    /// A name for messages.
    pub name: Option<String>,
    /// Centre of the emitting disk.
    pub position: Spanned<Vec3>,
    /// The direction the light travels in (non-zero).
    pub direction: Spanned<Vec3>,
    /// Radius of the beam (> 0).
    pub radius: Spanned<f32>,
    /// Total flux (W per channel); exactly one of `flux` and `irradiance`.
    pub flux: Option<Spanned<Rgb>>,
    /// Irradiance across the beam; exactly one of `flux` and `irradiance`.
    pub irradiance: Option<Spanned<Rgb>>,
}

/// `type = "environment"`: constant radiance from all directions.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnvironmentSection {
    #[serde(rename = "type")]
    _kind: String,
    /// A name for messages.
    pub name: Option<String>,
    /// Radiance.
    pub radiance: Spanned<Rgb>,
}

/// `type = "environment-map"`: an equirectangular EXR.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnvironmentMapSection {
    #[serde(rename = "type")]
    _kind: String,
    /// A name for messages.
    pub name: Option<String>,
    /// The EXR file, relative to the scene file.
    pub file: Spanned<PathBuf>,
    /// Multiplier [default: 1].
    pub scale: Option<Spanned<Rgb>>,
    /// The direction of the image's top row [default: +y].
    #[serde(default = "default_up")]
    pub up: Vec3,
}

fn default_up() -> Vec3 {
    Vec3::Y
}

impl Loader<'_> {
    /// Reads one `[[lights]]` table; sphere and quad lights also become surfaces (black, so
    /// they only emit), named `name`.
    pub(super) fn light(
        &mut self,
        kind: &str,
        value: &Spanned<DeValue<'_>>,
        name: String,
    ) -> Result<(), SceneError> {
        let loc = self.loc;
        let light = match kind {
            "point" => {
                let s: PointLightSection = loc.object(value)?;
                Light::Point {
                    position: check::point(loc, &s.position, "point light: position")?,
                    intensity: check::rgb(loc, &s.intensity, "intensity", None)?,
                }
            }
            "spot" => {
                let s: SpotLightSection = loc.object(value)?;
                let position = check::point(loc, &s.position, "spot light: position")?;
                let look_at = check::point(loc, &s.look_at, "spot light: look_at")?;
                let Some(dir) = check::unit(look_at - position) else {
                    return Err(loc.error(s.look_at.span(), "spot light: look_at equals position"));
                };
                let angle = *s.cone_angle.get_ref();
                if !(angle > 0.0 && angle <= 180.0) {
                    return Err(loc.error(
                        s.cone_angle.span(),
                        format!("cone_angle must be in (0, 180] degrees, not {angle}"),
                    ));
                }
                let delta = *s.cone_delta.get_ref();
                if !(0.0..=angle).contains(&delta) {
                    return Err(loc.error(
                        s.cone_delta.span(),
                        format!("cone_delta must be in [0, cone_angle], not {delta}"),
                    ));
                }
                Light::Spot {
                    position,
                    frame: Frame::from_z(dir),
                    intensity: check::rgb(loc, &s.intensity, "intensity", None)?,
                    cos_falloff_start: (angle - delta).to_radians().cos(),
                    cos_falloff_end: angle.to_radians().cos(),
                }
            }
            "distant" => {
                let s: DistantLightSection = loc.object(value)?;
                Light::Distant {
                    direction: direction(loc, &s.direction, "distant light")?,
                    irradiance: check::rgb(loc, &s.irradiance, "irradiance", None)?,
                }
            }
            "beam" => {
                let s: BeamLightSection = loc.object(value)?;
                let radius = check::length(loc, &s.radius, "beam radius")?;
                let area = std::f64::consts::PI * f64::from(radius) * f64::from(radius);
                let irradiance = match (&s.flux, &s.irradiance) {
                    (Some(f), None) => {
                        (check::rgb(loc, f, "flux", None)?.as_dvec3() / area).as_vec3()
                    }
                    (None, Some(e)) => check::rgb(loc, e, "irradiance", None)?,
                    _ => {
                        return Err(loc.error(
                            value.span(),
                            "beam light: give exactly one of flux and irradiance",
                        ));
                    }
                };
                Light::Beam {
                    position: check::point(loc, &s.position, "beam light: position")?,
                    frame: Frame::from_z(direction(loc, &s.direction, "beam light")?),
                    radius,
                    irradiance,
                }
            }
            "sphere" => {
                let s: SphereLightSection = loc.object(value)?;
                let center = check::point(loc, &s.center, "sphere light: center")?;
                let radius = check::length(loc, &s.radius, "sphere light radius")?;
                let radiance = check::rgb(loc, &s.radiance, "radiance", None)?;
                let light = self.lights.len();
                self.lights.push(Light::Sphere {
                    center,
                    radius,
                    radiance,
                });
                let material = self.materials.light_surface();
                let shape = Shape::Sphere { center, radius };
                self.add_surface(shape, Some(material), Some(light), name);
                return Ok(());
            }
            "quad" => {
                let s: QuadLightSection = loc.object(value)?;
                let sides = check::Parallelogram {
                    table: value.span(),
                    corner: &s.corner,
                    edge1: &s.edge1,
                    edge2: &s.edge2,
                };
                let normal = check::quad(loc, &sides, "quad light")?;
                let radiance = check::rgb(loc, &s.radiance, "radiance", None)?;
                let (corner, edge1, edge2) =
                    (*s.corner.get_ref(), *s.edge1.get_ref(), *s.edge2.get_ref());
                let light = self.lights.len();
                self.lights.push(Light::Quad {
                    corner,
                    edge1,
                    edge2,
                    normal,
                    radiance,
                    two_sided: s.two_sided,
                });
                let material = self.materials.light_surface();
                let shape = Shape::Quad {
                    corner,
                    edge1,
                    edge2,
                };
                self.add_surface(shape, Some(material), Some(light), name);
                return Ok(());
            }
            "environment" => {
                let s: EnvironmentSection = loc.object(value)?;
                Light::Constant {
                    radiance: check::rgb(loc, &s.radiance, "radiance", None)?,
                }
            }
            "environment-map" => {
                let s: EnvironmentMapSection = loc.object(value)?;
                let path = self.dir.join(s.file.get_ref());
                self.inputs.push(path.clone());
                let image = image::read_env(&path).map_err(|e| loc.error(s.file.span(), e))?;
                let scale = match &s.scale {
                    Some(v) => check::rgb(loc, v, "scale", None)?,
                    None => Vec3::ONE,
                };
                let Some(up) = check::unit(s.up) else {
                    return Err(loc.error(value.span(), "environment-map: up must not be zero"));
                };
                Light::Map(Box::new(EnvMap::new(Arc::new(image), scale, up)))
            }
            other => {
                return Err(loc.error(
                    value.span(),
                    format!("unknown light type {other:?} (known: {KINDS})"),
                ));
            }
        };
        self.lights.push(light);
        Ok(())
    }
}

/// A light's unit `direction` (any finite length).
///
/// # Errors
/// [`SceneError`] at the value when it is zero.
fn direction(loc: &Locator<'_>, v: &Spanned<Vec3>, what: &str) -> Result<Vec3, SceneError> {
    check::unit(*v.get_ref())
        .ok_or_else(|| loc.error(v.span(), format!("{what}: direction must not be zero")))
}
