//! `[[lights]]`: point, spot, distant, beam, sphere and quad lights, and the environment.

use std::sync::Arc;

use glam::Vec3;
use toml::Spanned;
use toml::de::DeValue;

use super::error::SceneError;
use super::file;
use super::locator::Locator;
use super::{Loader, check, image};
use crate::geometry::Shape;
use crate::render::light::{EnvMap, Light};
use crate::render::sampling::Frame;

/// The known `type`s of `[[lights]]`.
pub const KINDS: &str = "point, spot, distant, beam, sphere, quad, environment, environment-map";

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
                let s: file::PointLightSection = loc.object(value)?;
                Light::Point {
                    position: s.position,
                    intensity: check::rgb(loc, &s.intensity, "intensity", None)?,
                }
            }
            "spot" => {
                let s: file::SpotLightSection = loc.object(value)?;
                let dir = *s.look_at.get_ref() - s.position;
                let Some(dir) = dir.try_normalize() else {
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
                    position: s.position,
                    frame: Frame::from_z(dir),
                    intensity: check::rgb(loc, &s.intensity, "intensity", None)?,
                    cos_falloff_start: (angle - delta).to_radians().cos(),
                    cos_falloff_end: angle.to_radians().cos(),
                }
            }
            "distant" => {
                let s: file::DistantLightSection = loc.object(value)?;
                Light::Distant {
                    direction: direction(loc, &s.direction, "distant light")?,
                    irradiance: check::rgb(loc, &s.irradiance, "irradiance", None)?,
                }
            }
            "beam" => {
                let s: file::BeamLightSection = loc.object(value)?;
                let radius = check::positive(loc, &s.radius, "beam radius")?;
                let area = std::f32::consts::PI * radius * radius;
                let irradiance = match (&s.flux, &s.irradiance) {
                    (Some(f), None) => check::rgb(loc, f, "flux", None)? / area,
                    (None, Some(e)) => check::rgb(loc, e, "irradiance", None)?,
                    _ => {
                        return Err(loc.error(
                            value.span(),
                            "beam light: give exactly one of flux and irradiance",
                        ));
                    }
                };
                Light::Beam {
                    position: s.position,
                    frame: Frame::from_z(direction(loc, &s.direction, "beam light")?),
                    radius,
                    irradiance,
                }
            }
            "sphere" => {
                let s: file::SphereLightSection = loc.object(value)?;
                let radius = check::positive(loc, &s.radius, "sphere light radius")?;
                let radiance = check::rgb(loc, &s.radiance, "radiance", None)?;
                let light = self.lights.len();
                self.lights.push(Light::Sphere {
                    center: s.center,
                    radius,
                    radiance,
                });
                let material = self.materials.light_surface();
                let shape = Shape::Sphere {
                    center: s.center,
                    radius,
                };
                self.add_surface(shape, Some(material), Some(light), name);
                return Ok(());
            }
            "quad" => {
                let s: file::QuadLightSection = loc.object(value)?;
                let edges = (s.corner, s.edge1, s.edge2);
                check::quad(loc, value.span(), edges, "quad light")?;
                let radiance = check::rgb(loc, &s.radiance, "radiance", None)?;
                let light = self.lights.len();
                self.lights.push(Light::Quad {
                    corner: s.corner,
                    edge1: s.edge1,
                    edge2: s.edge2,
                    normal: s.edge1.cross(s.edge2).normalize(),
                    radiance,
                    two_sided: s.two_sided,
                });
                let material = self.materials.light_surface();
                let shape = Shape::Quad {
                    corner: s.corner,
                    edge1: s.edge1,
                    edge2: s.edge2,
                };
                self.add_surface(shape, Some(material), Some(light), name);
                return Ok(());
            }
            "environment" => {
                let s: file::EnvironmentSection = loc.object(value)?;
                Light::Constant {
                    radiance: check::rgb(loc, &s.radiance, "radiance", None)?,
                }
            }
            "environment-map" => {
                let s: file::EnvironmentMapSection = loc.object(value)?;
                let path = self.dir.join(s.file.get_ref());
                self.inputs.push(path.clone());
                let image = image::read_env_exr(&path)
                    .map_err(|e| loc.error(s.file.span(), format!("{}: {e}", path.display())))?;
                let scale = match &s.scale {
                    Some(v) => check::rgb(loc, v, "scale", None)?,
                    None => Vec3::ONE,
                };
                let Some(up) = s.up.try_normalize() else {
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

/// A light's unit `direction`.
///
/// # Errors
/// [`SceneError`] at the value when it is zero.
fn direction(loc: &Locator<'_>, v: &Spanned<Vec3>, what: &str) -> Result<Vec3, SceneError> {
    v.get_ref()
        .try_normalize()
        .ok_or_else(|| loc.error(v.span(), format!("{what}: direction must not be zero")))
}
