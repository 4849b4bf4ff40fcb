//! Light leaving the lights: photons for photon mapping (`Light::sample_le`) and each light's
//! emitted power (`Light::power`), by which photons are shared out among the lights.
//!
//! [PBR4] pbrt-v4 §12.1–12.6 (`SampleLe`, `Phi`). Lights at infinity (distant, environment)
//! emit through the disk of the scene's bounding sphere perpendicular to the photon's
//! direction, as pbrt-v4 does.
//!
//! ```
//! use glam::{Vec2, Vec3};
//! use metarender::render::emission::SceneSphere;
//! use metarender::render::light::Light;
//! let sun = Light::Distant { direction: -Vec3::Y, irradiance: Vec3::ONE };
//! let world = SceneSphere { center: Vec3::ZERO, radius: 2.0 };
//! let p = sun.sample_le(Vec2::splat(0.3), Vec2::splat(0.7), &world).unwrap();
//! assert_eq!(p.dir, -Vec3::Y);
//! // Each photon carries the flux through the disk: E · π R².
//! assert!((p.beta.x - std::f32::consts::PI * 4.0).abs() < 1e-4);
//! ```

use std::f32::consts::PI;

use glam::{DVec3, Vec2, Vec3};

use super::light::{Light, TriangleTexture, quad_area, smoothstep, triangle_area, triangle_point};
use super::sampling::{Frame, concentric_disk, cosine_hemisphere, uniform_cone, uniform_sphere};

/// A sphere around everything in the scene.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SceneSphere {
    /// Centre.
    pub center: Vec3,
    /// Radius (> 0).
    pub radius: f32,
}

/// A photon leaving a light: a ray and the flux it carries (its weight Le·|cos θ| / pdf).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Photon {
    /// Where it starts.
    pub origin: Vec3,
    /// Unit direction of travel.
    pub dir: Vec3,
    /// Flux weight: the light's emitted radiance over the pdf of the position and direction.
    pub beta: Vec3,
}

/// A point on the disk of `radius` about `center` perpendicular to `frame.n`.
fn disk_point(frame: &Frame, center: Vec3, radius: f32, u: Vec2) -> Vec3 {
    let d = concentric_disk(u) * radius;
    center + d.x * frame.s + d.y * frame.t
}

/// A photon from a surface point `q` with normal `n` of an emitter of radiance `l` and `area`
/// (f64, as every area here: a square of lengths): cosine-distributed about `n`, weight
/// L · π · area ([PBR4, §12.5]).
fn area_photon(q: Vec3, n: Vec3, l: Vec3, area: f64, u: Vec2) -> Photon {
    let frame = Frame::from_z(n);
    Photon {
        origin: q,
        dir: frame.from_local(cosine_hemisphere(u)),
        beta: (l.as_dvec3() * (std::f64::consts::PI * area)).as_vec3(),
    }
}

/// π r², in f64.
fn disk_area(radius: f32) -> f64 {
    std::f64::consts::PI * f64::from(radius) * f64::from(radius)
}

impl Light {
    /// Samples a photon leaving the light: `u_pos` places it, `u_dir` aims it. `world` bounds
    /// the scene (lights at infinity emit through its disk). None when the light emits nothing
    /// that way.
    pub fn sample_le(&self, u_pos: Vec2, u_dir: Vec2, world: &SceneSphere) -> Option<Photon> {
        let photon = match self {
            Light::Point {
                position,
                intensity,
            } => Photon {
                origin: *position,
                dir: uniform_sphere(u_dir),
                beta: *intensity * 4.0 * PI,
            },
            Light::Spot {
                position,
                frame,
                intensity,
                cos_falloff_start,
                cos_falloff_end,
            } => {
                // Uniform in the cone, weighted by the falloff ([PBR4, §12.2.1]).
                let w = uniform_cone(u_dir, 1.0 - *cos_falloff_end);
                let falloff = smoothstep(*cos_falloff_end, *cos_falloff_start, w.z);
                Photon {
                    origin: *position,
                    dir: frame.from_local(w),
                    beta: *intensity * falloff * 2.0 * PI * (1.0 - cos_falloff_end),
                }
            }
            Light::Sphere {
                center,
                radius,
                radiance,
            } => {
                let n = uniform_sphere(u_pos);
                let area = 4.0 * disk_area(*radius);
                area_photon(*center + *radius * n, n, *radiance, area, u_dir)
            }
            Light::Quad {
                corner,
                edge1,
                edge2,
                normal,
                radiance,
                two_sided,
            } => {
                let q = *corner + u_pos.x * *edge1 + u_pos.y * *edge2;
                let area = quad_area(*edge1, *edge2);
                flat_photon(q, *normal, *radiance, area, *two_sided, u_dir)
            }
            Light::Triangle {
                vertices,
                normal,
                radiance,
                two_sided,
                texture,
            } => {
                let q = triangle_point(vertices, u_pos);
                let area = triangle_area(vertices);
                let radiance = TriangleTexture::radiance(texture, *radiance, u_pos);
                flat_photon(q, *normal, radiance, area, *two_sided, u_dir)
            }
            Light::Distant {
                direction,
                irradiance,
            } => infinite_photon(*direction, *irradiance, world, u_pos),
            Light::Beam {
                position,
                frame,
                radius,
                irradiance,
            } => Photon {
                origin: disk_point(frame, *position, *radius, u_pos),
                dir: frame.n,
                beta: (irradiance.as_dvec3() * disk_area(*radius)).as_vec3(),
            },
            Light::Constant { .. } | Light::Map(_) => {
                // A direction by the light's own sampling, then a point on the disk.
                let ls = self.sample_li(world.center, u_dir)?;
                infinite_photon(-ls.wi, ls.li / ls.pdf, world, u_pos)
            }
        };
        (photon.beta.max_element() > 0.0 && photon.beta.is_finite()).then_some(photon)
    }

    /// The power the light emits into the scene bounded by `world` ([PBR4] `Light::Phi`), in
    /// f64: areas are squares of lengths, which f32 cannot hold for every finite length.
    pub fn power(&self, world: &SceneSphere) -> DVec3 {
        use std::f64::consts::PI;
        let disk = disk_area(world.radius);
        match self {
            Light::Point { intensity, .. } => intensity.as_dvec3() * 4.0 * PI,
            Light::Spot {
                intensity,
                cos_falloff_start,
                cos_falloff_end,
                ..
            } => {
                let mean_cos = 0.5 * f64::from(cos_falloff_start + cos_falloff_end);
                intensity.as_dvec3() * 2.0 * PI * (1.0 - mean_cos)
            }
            Light::Sphere {
                radius, radiance, ..
            } => radiance.as_dvec3() * PI * 4.0 * disk_area(*radius),
            Light::Quad {
                edge1,
                edge2,
                radiance,
                two_sided,
                ..
            } => flat_power(*radiance, quad_area(*edge1, *edge2), *two_sided),
            Light::Triangle {
                vertices,
                radiance,
                two_sided,
                texture,
                ..
            } => {
                let mean = texture.as_ref().map_or(Vec3::ONE, |t| t.mean());
                flat_power(*radiance * mean, triangle_area(vertices), *two_sided)
            }
            Light::Distant { irradiance, .. } => irradiance.as_dvec3() * disk,
            Light::Beam {
                radius, irradiance, ..
            } => irradiance.as_dvec3() * disk_area(*radius),
            Light::Constant { radiance } => radiance.as_dvec3() * 4.0 * PI * disk,
            Light::Map(map) => map.integral().as_dvec3() * disk,
        }
    }
}

/// A photon from the point `q` of a flat emitter (quad or triangle) of unit `normal` and
/// `area`: from the front, or from either side with probability ½ when it is two-sided.
fn flat_photon(q: Vec3, normal: Vec3, l: Vec3, area: f64, two_sided: bool, u_dir: Vec2) -> Photon {
    if two_sided {
        // Either side with probability ½: u_dir.x picks it and is reused.
        let (n, ux) = if u_dir.x < 0.5 {
            (normal, 2.0 * u_dir.x)
        } else {
            (-normal, 2.0 * u_dir.x - 1.0)
        };
        area_photon(q, n, l, 2.0 * area, Vec2::new(ux, u_dir.y))
    } else {
        area_photon(q, normal, l, area, u_dir)
    }
}

/// The power of a flat emitter of radiance `l` and `area`: π A L per emitting side.
fn flat_power(l: Vec3, area: f64, two_sided: bool) -> DVec3 {
    let sides = if two_sided { 2.0 } else { 1.0 };
    l.as_dvec3() * std::f64::consts::PI * area * sides
}

/// A photon of a light at infinity travelling along `dir` with radiance or irradiance `e` per
/// unit of direction pdf: it crosses the disk of the scene's sphere perpendicular to `dir`,
/// starting on the far side, and carries e · π R².
fn infinite_photon(dir: Vec3, e: Vec3, world: &SceneSphere, u: Vec2) -> Photon {
    let frame = Frame::from_z(dir);
    let c = world.center - dir * world.radius;
    Photon {
        origin: disk_point(&frame, c, world.radius, u),
        dir,
        beta: (e.as_dvec3() * disk_area(world.radius)).as_vec3(),
    }
}
