//! Light sources: `sample_li` (a direction towards the light, for next-event estimation),
//! `pdf_li` (the density of that strategy, for MIS) and the radiance rays see when they reach
//! an area light or escape to the environment.
//!
//! [PBR4] pbrt-v4 ch. 12 (point, spot, diffuse area, distant, uniform and image infinite
//! lights); the triangles of emissive meshes are diffuse area lights sampled by area as
//! pbrt-v4's `Triangle::Sample` (§6.5.4). The collimated [`Light::Beam`] has no pbrt counterpart: a distant light cut to a
//! disk, delta in position *and* direction, so only photons reach it (`crate::render::emission`).

use std::f32::consts::PI;
use std::sync::Arc;

use glam::{DVec3, Vec2, Vec3};

use super::sampling::{Distribution2D, Frame, uniform_sphere, uniform_triangle};
use super::sphere_light::{ConeLanes, ConeSample, cone_pdf, sample_cone, sphere_cone};
use super::texture::{ImageMap, TexCoord};

/// An equirectangular (latitude–longitude) environment image in linear RGB.
#[derive(Debug, Clone, PartialEq)]
pub struct EnvImage {
    /// Width in pixels (longitude).
    pub width: usize,
    /// Height in pixels (latitude, top row = the `up` pole).
    pub height: usize,
    /// Row-major pixels.
    pub pixels: Vec<Vec3>,
}

/// An environment map, importance sampled by luminance · sin θ.
#[derive(Debug, Clone, PartialEq)]
pub struct EnvMap {
    image: Arc<EnvImage>,
    distribution: Distribution2D,
    scale: Vec3,
    /// z = the image's pole.
    frame: Frame,
}

impl EnvMap {
    /// The map of `image` scaled by `scale`, its top row towards `up`.
    pub fn new(image: Arc<EnvImage>, scale: Vec3, up: Vec3) -> EnvMap {
        let (w, h) = (image.width, image.height);
        let func: Vec<f32> = (0..w * h)
            .map(|i| {
                let theta = PI * ((i / w) as f32 + 0.5) / h as f32;
                let p = image.pixels[i];
                (0.2126 * p.x + 0.7152 * p.y + 0.0722 * p.z).max(0.0) * theta.sin()
            })
            .collect();
        EnvMap {
            distribution: Distribution2D::new(&func, w, h),
            image,
            scale,
            frame: Frame::from_z(up.normalize()),
        }
    }

    fn uv(&self, w: Vec3) -> Vec2 {
        let d = self.frame.to_local(w);
        // atan2 keeps its digits near the poles, where acos(z) loses them.
        let theta = (d.x * d.x + d.y * d.y).sqrt().atan2(d.z);
        let phi = d.y.atan2(d.x).rem_euclid(2.0 * PI);
        Vec2::new(phi / (2.0 * PI), theta / PI)
    }

    fn lookup(&self, uv: Vec2) -> Vec3 {
        let x = ((uv.x * self.image.width as f32) as usize).min(self.image.width - 1);
        let y = ((uv.y * self.image.height as f32) as usize).min(self.image.height - 1);
        self.image.pixels[y * self.image.width + x] * self.scale
    }

    fn direction(&self, uv: Vec2) -> Vec3 {
        let (phi, theta) = (uv.x * 2.0 * PI, uv.y * PI);
        self.frame.from_local(Vec3::new(
            theta.sin() * phi.cos(),
            theta.sin() * phi.sin(),
            theta.cos(),
        ))
    }

    /// ∫ L(ω) dω over the sphere, per channel (the midpoint rule over the pixels).
    pub fn integral(&self) -> Vec3 {
        let (w, h) = (self.image.width, self.image.height);
        let d_omega = 2.0 * PI * PI / (w * h) as f32;
        let sum: Vec3 = (0..w * h)
            .map(|i| self.image.pixels[i] * (PI * ((i / w) as f32 + 0.5) / h as f32).sin())
            .sum();
        sum * d_omega * self.scale
    }

    /// [PBR4, Eq. 12.19]: the pdf in solid angle of a map pdf over the unit square.
    fn pdf_dir(&self, uv: Vec2, pdf_uv: f32) -> f32 {
        let sin_theta = (uv.y * PI).sin();
        if sin_theta <= 0.0 {
            0.0
        } else {
            pdf_uv / (2.0 * PI * PI * sin_theta)
        }
    }
}

/// A light source.
#[derive(Debug, Clone, PartialEq)]
pub enum Light {
    /// An isotropic point light of radiant intensity `intensity` (W/sr).
    Point {
        /// Position.
        position: Vec3,
        /// Radiant intensity.
        intensity: Vec3,
    },
    /// A spot light: intensity inside a cone, smoothly falling off at its edge.
    Spot {
        /// Position.
        position: Vec3,
        /// z = where it points.
        frame: Frame,
        /// Radiant intensity on the axis.
        intensity: Vec3,
        /// cos of the angle where falloff starts.
        cos_falloff_start: f32,
        /// cos of the cone's half angle.
        cos_falloff_end: f32,
    },
    /// A spherical area light (visible in the scene as a sphere).
    Sphere {
        /// Centre.
        center: Vec3,
        /// Radius.
        radius: f32,
        /// Emitted radiance.
        radiance: Vec3,
    },
    /// A parallelogram area light `corner + s·edge1 + t·edge2`, s, t ∈ [0, 1].
    Quad {
        /// One corner.
        corner: Vec3,
        /// First edge.
        edge1: Vec3,
        /// Second edge.
        edge2: Vec3,
        /// Unit normal edge1 × edge2: the emitting side.
        normal: Vec3,
        /// Emitted radiance.
        radiance: Vec3,
        /// Whether the back emits too.
        two_sided: bool,
    },
    /// One triangle of an emissive mesh, in world space (docs/design.md §3.7): the surface
    /// that shows it is the mesh's.
    Triangle {
        /// The corners, in the mesh's winding order.
        vertices: [Vec3; 3],
        /// Unit normal by winding, (v1 − v0) × (v2 − v0): the emitting side.
        normal: Vec3,
        /// Emitted radiance (the factor of `texture`, when there is one).
        radiance: Vec3,
        /// Whether the back emits too.
        two_sided: bool,
        /// The emission map over the triangle (MTL's `map_Ke`), if any.
        texture: Option<Box<TriangleTexture>>,
    },
    /// A distant light (the sun): irradiance `irradiance` on surfaces facing it, arriving
    /// along `direction` from infinitely far ([PBR4, §12.4]).
    Distant {
        /// Unit direction the light travels in.
        direction: Vec3,
        /// Irradiance on a surface perpendicular to `direction`.
        irradiance: Vec3,
    },
    /// A collimated beam: irradiance `irradiance` on the disk of `radius` about `position`
    /// perpendicular to `frame.n`, travelling along `frame.n` (flux = irradiance · π radius²).
    /// Delta in position and direction: next-event estimation and BSDF sampling never reach
    /// it; only photons carry its light.
    Beam {
        /// Centre of the emitting disk.
        position: Vec3,
        /// z = the direction the light travels in.
        frame: Frame,
        /// Radius of the disk.
        radius: f32,
        /// Irradiance across the beam.
        irradiance: Vec3,
    },
    /// Uniform radiance from every direction.
    Constant {
        /// Radiance.
        radiance: Vec3,
    },
    /// Radiance from an environment image.
    Map(Box<EnvMap>),
}

/// What [`Light::sample_lanes`] took over the lanes for one light: a sphere light's cones
/// (`cones_of` its centre and radius), or nothing. Kept from call to call so that its buffers
/// are allocated once.
#[derive(Debug, Default)]
pub struct LaneSamples {
    cones: ConeLanes,
    cones_of: Option<(Vec3, f32)>,
}

/// A direction sampled towards a light.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LightSample {
    /// Incident radiance along `wi` (before visibility).
    pub li: Vec3,
    /// Unit direction from the shading point to the light.
    pub wi: Vec3,
    /// Solid-angle pdf (1 for delta lights).
    pub pdf: f32,
    /// Distance to the sampled point (∞ for the environment).
    pub distance: f32,
}

impl Light {
    /// Whether the light is a delta distribution (point, spot, distant, beam): BSDF sampling
    /// cannot find it.
    pub fn is_delta(&self) -> bool {
        matches!(
            self,
            Light::Point { .. } | Light::Spot { .. } | Light::Distant { .. } | Light::Beam { .. }
        )
    }

    /// Whether rays that escape the scene see it.
    pub fn is_infinite(&self) -> bool {
        matches!(self, Light::Constant { .. } | Light::Map(_))
    }

    /// Samples a direction from `p` towards the light.
    pub fn sample_li(&self, p: Vec3, u: Vec2) -> Option<LightSample> {
        match self {
            Light::Point {
                position,
                intensity,
            } => {
                let to = *position - p;
                let d2 = to.length_squared();
                (d2 > 0.0).then(|| LightSample {
                    li: *intensity / d2,
                    wi: to / d2.sqrt(),
                    pdf: 1.0,
                    distance: d2.sqrt(),
                })
            }
            Light::Spot {
                position,
                frame,
                intensity,
                cos_falloff_start,
                cos_falloff_end,
            } => {
                let to = *position - p;
                let d2 = to.length_squared();
                let wi = to / d2.sqrt();
                let cos = frame.n.dot(-wi);
                let falloff = smoothstep(*cos_falloff_end, *cos_falloff_start, cos);
                (d2 > 0.0 && falloff > 0.0).then(|| LightSample {
                    li: *intensity * falloff / d2,
                    wi,
                    pdf: 1.0,
                    distance: d2.sqrt(),
                })
            }
            Light::Sphere {
                center,
                radius,
                radiance,
            } => sphere_sample(
                *center,
                *radius,
                *radiance,
                sample_cone(*center, *radius, p, u),
                p,
                u,
            ),
            Light::Quad {
                corner,
                edge1,
                edge2,
                normal,
                radiance,
                two_sided,
            } => {
                let q = *corner + u.x * *edge1 + u.y * *edge2;
                flat_sample(
                    p,
                    q,
                    *normal,
                    quad_area(*edge1, *edge2),
                    *radiance,
                    *two_sided,
                )
            }
            Light::Triangle {
                vertices,
                normal,
                radiance,
                two_sided,
                texture,
            } => {
                let q = triangle_point(vertices, u);
                let radiance = &TriangleTexture::radiance(texture, *radiance, u);
                flat_sample(
                    p,
                    q,
                    *normal,
                    triangle_area(vertices),
                    *radiance,
                    *two_sided,
                )
            }
            Light::Distant {
                direction,
                irradiance,
            } => Some(LightSample {
                li: *irradiance,
                wi: -*direction,
                pdf: 1.0,
                distance: f32::INFINITY,
            }),
            // Delta in position and direction: no shading point samples it.
            Light::Beam { .. } => None,
            Light::Constant { radiance } => {
                let wi = uniform_sphere(u);
                Some(LightSample {
                    li: *radiance,
                    wi,
                    pdf: 1.0 / (4.0 * PI),
                    distance: f32::INFINITY,
                })
            }
            Light::Map(map) => {
                let (uv, pdf_uv) = map.distribution.sample(u);
                let pdf = map.pdf_dir(uv, pdf_uv);
                (pdf > 0.0).then(|| LightSample {
                    li: map.lookup(uv),
                    wi: map.direction(uv),
                    pdf,
                    distance: f32::INFINITY,
                })
            }
        }
    }

    /// Prepares the light samples from each of `points` with the numbers `u` of the same
    /// index, over the lanes at once, in `lanes`: a sphere light's cones ([`ConeLanes`]); the
    /// other lights, cheap or rare in the profile, have nothing to take over lanes. Then
    /// [`Light::lane_sample`] gives each lane's.
    pub fn sample_lanes(&self, points: &[Vec3], u: &[Vec2], lanes: &mut LaneSamples) {
        lanes.cones_of = None;
        if let Light::Sphere { center, radius, .. } = self {
            lanes.cones.sample(*center, *radius, points, u);
            lanes.cones_of = Some((*center, *radius));
        }
    }

    /// Lane `i`'s light sample of the last [`Light::sample_lanes`] of this light, whose point
    /// and numbers were `p` and `u`: [`Light::sample_li`]`(p, u)`, bit for bit.
    #[inline]
    pub fn lane_sample(
        &self,
        lanes: &LaneSamples,
        i: usize,
        p: Vec3,
        u: Vec2,
    ) -> Option<LightSample> {
        match self {
            Light::Sphere {
                center,
                radius,
                radiance,
            } if lanes.cones_of == Some((*center, *radius)) => {
                let ls = sphere_sample(*center, *radius, *radiance, lanes.cones.get(i), p, u);
                debug_assert_eq!(ls, self.sample_li(p, u), "lane {i}");
                ls
            }
            _ => self.sample_li(p, u),
        }
    }

    /// The solid-angle pdf with which `sample_li(p, ·)` returns `wi`, given that the ray from
    /// `p` along `wi` reaches the light at `q` with normal `n` (ignored for infinite lights).
    pub fn pdf_li(&self, p: Vec3, wi: Vec3, q: Vec3, n: Vec3) -> f32 {
        match self {
            Light::Point { .. }
            | Light::Spot { .. }
            | Light::Distant { .. }
            | Light::Beam { .. } => 0.0,
            Light::Sphere { center, radius, .. } => match sphere_cone(*center, *radius, p) {
                Some(h) => cone_pdf(h),
                None => {
                    let dist2 = (q - p).as_dvec3().length_squared();
                    sphere_area_pdf(*radius, dist2, n.dot(-wi))
                }
            },
            Light::Quad {
                edge1,
                edge2,
                normal,
                two_sided,
                ..
            } => flat_pdf(p, wi, q, *normal, quad_area(*edge1, *edge2), *two_sided),
            Light::Triangle {
                vertices,
                normal,
                two_sided,
                ..
            } => flat_pdf(p, wi, q, *normal, triangle_area(vertices), *two_sided),
            Light::Constant { .. } => 1.0 / (4.0 * PI),
            Light::Map(map) => {
                let uv = map.uv(wi);
                map.pdf_dir(uv, map.distribution.pdf(uv))
            }
        }
    }

    /// The position of a point or spot light.
    pub fn delta_position(&self) -> Option<Vec3> {
        match self {
            Light::Point { position, .. } | Light::Spot { position, .. } => Some(*position),
            _ => None,
        }
    }

    /// The direction a distant light's light arrives from (towards the light).
    pub fn delta_direction(&self) -> Option<Vec3> {
        match self {
            Light::Distant { direction, .. } => Some(-*direction),
            _ => None,
        }
    }

    /// The solid-angle pdf with which `sample_li(p, ·)` returns `wi`, found by intersecting the
    /// *straight* ray from `p` along `wi` with the light itself (zero if it misses). This is the
    /// light strategy's pdf in the MIS weight of a BSDF-sampled ray that media carried to an
    /// emitter: both strategies sample the departure direction ω (docs/design.md §3).
    pub fn pdf_li_straight(&self, p: Vec3, wi: Vec3) -> f32 {
        match self {
            Light::Point { .. }
            | Light::Spot { .. }
            | Light::Distant { .. }
            | Light::Beam { .. } => 0.0,
            Light::Sphere { center, radius, .. } => {
                // Nearest t > 0 of |p + t wi − c| = r (wi unit), in f64 from the closest
                // approach f² = |oc − b wi|².
                let (oc, w) = ((p - *center).as_dvec3(), wi.as_dvec3());
                let b = oc.dot(w);
                let r = f64::from(*radius);
                let disc = r * r - (oc - b * w).length_squared();
                if disc < 0.0 {
                    return 0.0;
                }
                let sq = disc.sqrt();
                let t = if -b - sq > 0.0 { -b - sq } else { -b + sq };
                if t <= 0.0 {
                    return 0.0;
                }
                let q = oc + t * w;
                self.pdf_li(p, wi, (q + center.as_dvec3()).as_vec3(), (q / r).as_vec3())
            }
            Light::Quad {
                corner,
                edge1,
                edge2,
                normal,
                ..
            } => {
                // In f64: the normal equations multiply four lengths.
                let (w, n) = (wi.as_dvec3(), normal.as_dvec3());
                let denom = w.dot(n);
                if denom == 0.0 {
                    return 0.0;
                }
                let to = (*corner - p).as_dvec3();
                let t = to.dot(n) / denom;
                if t <= 0.0 {
                    return 0.0;
                }
                // Parallelogram coordinates of q: solve d = s·e1 + t·e2 by the normal equations.
                let d = t * w - to;
                let (e1, e2) = (edge1.as_dvec3(), edge2.as_dvec3());
                let (e11, e12, e22) = (e1.dot(e1), e1.dot(e2), e2.dot(e2));
                let (d1, d2) = (d.dot(e1), d.dot(e2));
                let det = e11 * e22 - e12 * e12;
                let (a, b) = ((d1 * e22 - d2 * e12) / det, (d2 * e11 - d1 * e12) / det);
                if !((0.0..=1.0).contains(&a) && (0.0..=1.0).contains(&b)) {
                    return 0.0;
                }
                let q = p.as_dvec3() + t * w;
                self.pdf_li(p, wi, q.as_vec3(), *normal)
            }
            Light::Triangle {
                vertices, normal, ..
            } => match intersect_triangle(vertices, p, wi) {
                Some(t) => self.pdf_li(p, wi, p + t * wi, *normal),
                None => 0.0,
            },
            Light::Constant { .. } | Light::Map(_) => self.pdf_li(p, wi, p, wi),
        }
    }

    /// Radiance an escaping ray along `w` receives from an infinite light (zero otherwise).
    pub fn le(&self, w: Vec3) -> Vec3 {
        match self {
            Light::Constant { radiance } => *radiance,
            Light::Map(map) => map.lookup(map.uv(w)),
            _ => Vec3::ZERO,
        }
    }

    /// Radiance leaving the area light's point with normal `n` towards `w`.
    pub fn l(&self, n: Vec3, w: Vec3) -> Vec3 {
        match self {
            Light::Sphere { radiance, .. } => *radiance,
            Light::Quad {
                radiance,
                two_sided,
                ..
            } => {
                if *two_sided || n.dot(w) > 0.0 {
                    *radiance
                } else {
                    Vec3::ZERO
                }
            }
            // The triangle's own side, which its samples leave from: a mesh's hit normal
            // follows its vertex normals, which may face the other way.
            Light::Triangle {
                normal,
                radiance,
                two_sided,
                ..
            } => {
                if *two_sided || normal.dot(w) > 0.0 {
                    *radiance
                } else {
                    Vec3::ZERO
                }
            }
            _ => Vec3::ZERO,
        }
    }
}

/// The image an emissive triangle's radiance is multiplied by, with its corners' texture
/// coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct TriangleTexture {
    /// The image.
    pub map: ImageMap,
    /// The texture coordinates of the triangle's corners.
    pub uvs: [Vec2; 3],
}

impl TriangleTexture {
    /// `radiance` × the texture at the point [`uniform_triangle`] maps `u` to (the finest
    /// level), or `radiance` without a texture.
    pub fn radiance(texture: &Option<Box<TriangleTexture>>, radiance: Vec3, u: Vec2) -> Vec3 {
        match texture {
            Some(t) => {
                let b = uniform_triangle(u);
                let uv = b.x * t.uvs[0] + b.y * t.uvs[1] + b.z * t.uvs[2];
                radiance * t.map.lookup(&TexCoord { uv, footprint: 0.0 }).truncate()
            }
            None => radiance,
        }
    }

    /// The texture's mean over the triangle, approximately: its filtered value at the
    /// centroid over a footprint as wide as the triangle in texture space.
    pub fn mean(&self) -> Vec3 {
        let [a, b, c] = self.uvs;
        let uv = (a + b + c) / 3.0;
        let area = 0.5 * (b - a).perp_dot(c - a).abs();
        self.map
            .lookup(&TexCoord {
                uv,
                footprint: (2.0 * area).sqrt(),
            })
            .truncate()
    }
}

/// A light sample at the point `q` of a flat emitter (quad or triangle) of unit `normal` and
/// `area`, sampled uniformly by area, seen from `p`: the area pdf 1/area converted to solid
/// angle, dist² / (|cos θ| area) ([PBR4, §6.5.4, §12.5.1]).
///
/// Areas and squared distances are f64: their f32 overflows past lengths of 1.8·10¹⁹ and
/// loses digits below 10⁻¹⁹, while the solid-angle pdf, their ratio, does not depend on the
/// scene's scale.
fn flat_sample(
    p: Vec3,
    q: Vec3,
    normal: Vec3,
    area: f64,
    radiance: Vec3,
    two_sided: bool,
) -> Option<LightSample> {
    let (wi, dist2) = direction_to(p, q)?;
    let cos = normal.dot(-wi);
    if cos <= 0.0 && !two_sided {
        return None;
    }
    let pdf = (dist2 / (f64::from(cos.abs()) * area)) as f32;
    (pdf.is_finite() && pdf > 0.0).then(|| LightSample {
        li: radiance,
        wi,
        pdf,
        distance: dist2.sqrt() as f32,
    })
}

/// The solid-angle pdf of [`flat_sample`] for the ray from `p` along `wi` that reaches the
/// emitter at `q`.
fn flat_pdf(p: Vec3, wi: Vec3, q: Vec3, normal: Vec3, area: f64, two_sided: bool) -> f32 {
    let cos = normal.dot(-wi);
    if cos <= 0.0 && !two_sided {
        return 0.0;
    }
    let dist2 = (q - p).as_dvec3().length_squared();
    (dist2 / (f64::from(cos.abs()) * area)) as f32
}

/// The unit direction from `p` to `q` and the squared distance (f64), unless they coincide.
fn direction_to(p: Vec3, q: Vec3) -> Option<(Vec3, f64)> {
    let v = (q - p).as_dvec3();
    let dist2 = v.length_squared();
    (dist2 > 0.0).then(|| ((v / dist2.sqrt()).as_vec3(), dist2))
}

/// Light sample of the sphere light of `center`, `radius` and `radiance` from `p` with the
/// numbers `u`, given its [`ConeSample`] `cone` (from `p` with `u`): the cone's direction when
/// `p` is outside the sphere ([PBR4, §6.2.4]), else a point of the sphere sampled uniformly by
/// area.
#[inline(always)]
fn sphere_sample(
    center: Vec3,
    radius: f32,
    radiance: Vec3,
    cone: ConeSample,
    p: Vec3,
    u: Vec2,
) -> Option<LightSample> {
    if cone.outside {
        return cone.pdf.is_finite().then_some(LightSample {
            li: radiance,
            wi: cone.wi,
            pdf: cone.pdf,
            distance: cone.distance,
        });
    }
    // Inside (or on) the sphere: sample its surface uniformly by area.
    let n = uniform_sphere(u);
    let q = center + radius * n;
    let (wi, dist2) = direction_to(p, q)?;
    let pdf = sphere_area_pdf(radius, dist2, n.dot(-wi));
    (pdf.is_finite() && pdf > 0.0).then_some(LightSample {
        li: radiance,
        wi,
        pdf,
        distance: dist2.sqrt() as f32,
    })
}

/// The solid-angle pdf of a point sampled uniformly by area on the sphere of `radius`, at
/// squared distance `dist2` and cosine `cos` to its normal: dist² / (|cos| 4π r²).
fn sphere_area_pdf(radius: f32, dist2: f64, cos: f32) -> f32 {
    let r = f64::from(radius);
    (dist2 / (f64::from(cos.abs()) * 4.0 * std::f64::consts::PI * r * r)) as f32
}

/// The area of the parallelogram of `edge1` and `edge2`, in f64.
pub(super) fn quad_area(edge1: Vec3, edge2: Vec3) -> f64 {
    edge1.as_dvec3().cross(edge2.as_dvec3()).length()
}

/// The area of the triangle of corners `v`, in f64.
pub(super) fn triangle_area(v: &[Vec3; 3]) -> f64 {
    let [a, b, c] = v.map(Vec3::as_dvec3);
    0.5 * (b - a).cross(c - a).length()
}

/// The point of the triangle of corners `v` that [`uniform_triangle`] maps `u` to.
pub(super) fn triangle_point(v: &[Vec3; 3], u: Vec2) -> Vec3 {
    let b = uniform_triangle(u);
    b.x * v[0] + b.y * v[1] + b.z * v[2]
}

/// The parameter t > 0 at which the ray from `p` along `w` meets the triangle of corners `v`
/// (Möller–Trumbore), if it does.
/// In f64, where the determinant, a product of two lengths, neither overflows nor underflows.
fn intersect_triangle(v: &[Vec3; 3], p: Vec3, w: Vec3) -> Option<f32> {
    let [v0, v1, v2]: [DVec3; 3] = v.map(Vec3::as_dvec3);
    let (e1, e2, w) = (v1 - v0, v2 - v0, w.as_dvec3());
    let pv = w.cross(e2);
    let det = e1.dot(pv);
    if det == 0.0 {
        return None;
    }
    let s = p.as_dvec3() - v0;
    let b1 = s.dot(pv) / det;
    let qv = s.cross(e1);
    let b2 = w.dot(qv) / det;
    let t = e2.dot(qv) / det;
    (b1 >= 0.0 && b2 >= 0.0 && b1 + b2 <= 1.0 && t > 0.0).then_some(t as f32)
}

/// Hermite smoothstep of `x` between `a` and `b` (the spot light's falloff).
pub(super) fn smoothstep(a: f32, b: f32, x: f32) -> f32 {
    if a == b {
        return if x < a { 0.0 } else { 1.0 };
    }
    let t = ((x - a) / (b - a)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn env_map_sampling_pdf_matches_pdf_li_and_integrates_to_one() {
        let (w, h) = (16, 8);
        let pixels = (0..w * h)
            .map(|i| Vec3::splat(1.0 + (i % 7) as f32))
            .collect();
        let map = Light::Map(Box::new(EnvMap::new(
            Arc::new(EnvImage {
                width: w,
                height: h,
                pixels,
            }),
            Vec3::ONE,
            Vec3::Z,
        )));
        // E[1/pdf] over samples = 4π.
        let n = 20_000;
        let mut acc = 0.0f64;
        for i in 0..n {
            let u = Vec2::new(
                ((0.5 + f64::from(i) * 0.754_877_666) % 1.0) as f32,
                ((0.5 + f64::from(i) * 0.569_840_29) % 1.0) as f32,
            );
            let s = map.sample_li(Vec3::ZERO, u).unwrap();
            let p = map.pdf_li(Vec3::ZERO, s.wi, Vec3::ZERO, Vec3::ZERO);
            assert!((p - s.pdf).abs() < 2e-3 * s.pdf, "{p} vs {}", s.pdf);
            acc += 1.0 / f64::from(s.pdf);
        }
        let est = acc / f64::from(n);
        assert!(
            (est / (4.0 * std::f64::consts::PI) - 1.0).abs() < 0.02,
            "{est}"
        );
    }

    #[test]
    fn lane_samples_are_each_lanes_sample_li_bit_for_bit() {
        let sphere = Light::Sphere {
            center: Vec3::new(0.0, 3.0, 0.0),
            radius: 0.7,
            radiance: Vec3::splat(2.0),
        };
        let quad = Light::Quad {
            corner: Vec3::new(-0.5, 2.0, -0.3),
            edge1: Vec3::X,
            edge2: Vec3::Z,
            normal: Vec3::NEG_Y,
            radiance: Vec3::ONE,
            two_sided: false,
        };
        // 23 lanes: most outside the sphere, every fourth inside it (sampled by area).
        let points: Vec<Vec3> = (0..23)
            .map(|i| match i % 4 {
                0 => Vec3::new(0.1, 3.2, -0.1),
                _ => Vec3::new(i as f32 * 0.3 - 3.0, -0.5, 0.2 * i as f32),
            })
            .collect();
        let u: Vec<Vec2> = (0..23)
            .map(|i| Vec2::new((i as f32 * 0.754_878) % 1.0, (i as f32 * 0.569_840) % 1.0))
            .collect();
        let key = |s: Option<LightSample>| {
            s.map(|s| {
                let [li, wi] = [s.li, s.wi].map(|v| v.to_array().map(f32::to_bits));
                (li, wi, s.pdf.to_bits(), s.distance.to_bits())
            })
        };
        let mut lanes = LaneSamples::default();
        for light in [&sphere, &quad] {
            light.sample_lanes(&points, &u, &mut lanes);
            for (i, (&p, &u)) in points.iter().zip(&u).enumerate() {
                let (lane, own) = (light.lane_sample(&lanes, i, p, u), light.sample_li(p, u));
                assert_eq!(key(lane), key(own), "{light:?} lane {i}");
                assert!(
                    own.is_some() || light == &quad,
                    "the sphere's lane {i} has a sample"
                );
            }
        }
        // The lanes of another light are not the sphere's: it samples each lane itself.
        let mut other = LaneSamples::default();
        let moved = Light::Sphere {
            center: Vec3::new(1.0, 3.0, 0.0),
            radius: 0.7,
            radiance: Vec3::ONE,
        };
        moved.sample_lanes(&points, &u, &mut other);
        let (p, u0) = (points[1], u[1]);
        assert_eq!(
            key(sphere.lane_sample(&other, 1, p, u0)),
            key(sphere.sample_li(p, u0))
        );
    }

    /// At every scale the loader allows (its coordinates up to 2⁴⁰, and small ones): the
    /// normal equations of the quad multiply four lengths, which overflowed f32 for edges of
    /// 10¹⁰ and underflowed for 10⁻¹⁵, so the pdf read 0 where the light was.
    #[test]
    fn straight_line_pdf_matches_the_sampled_pdf_and_is_zero_off_the_light() {
        for scale in [1.0, 1e10, 1e-15] {
            let lights = [
                Light::Sphere {
                    center: Vec3::new(0.0, 3.0, 0.0) * scale,
                    radius: 0.7 * scale,
                    radiance: Vec3::ONE,
                },
                Light::Quad {
                    corner: Vec3::new(-0.5, 2.0, -0.3) * scale,
                    edge1: Vec3::new(1.0, 0.0, 0.2) * scale,
                    edge2: Vec3::new(0.3, 0.4, 0.8) * scale,
                    normal: Vec3::new(1.0, 0.0, 0.2)
                        .cross(Vec3::new(0.3, 0.4, 0.8))
                        .normalize(),
                    radiance: Vec3::ONE,
                    two_sided: true,
                },
            ];
            let p = Vec3::new(0.1, -0.2, 0.05) * scale;
            for light in &lights {
                for i in 0..200 {
                    let u = Vec2::new(
                        ((0.5 + i as f64 * 0.754_877_666) % 1.0) as f32,
                        ((0.5 + i as f64 * 0.569_840_29) % 1.0) as f32,
                    );
                    let s = light.sample_li(p, u).unwrap();
                    let straight = light.pdf_li_straight(p, s.wi);
                    assert!(
                        (straight - s.pdf).abs() < 1e-3 * s.pdf,
                        "{light:?}: {straight} vs {}",
                        s.pdf
                    );
                }
                // Away from the light, and straight behind the shading point: zero.
                assert_eq!(light.pdf_li_straight(p, Vec3::new(0.0, -1.0, 0.0)), 0.0);
                assert_eq!(light.pdf_li_straight(p, Vec3::X), 0.0);
            }
        }
    }

    /// A sphere light subtending 10⁻⁴ rad: its cone is sampled with the pdf 1 / (2π (1 − cos
    /// θmax)) = 1 / (π sin²θmax (1 + O(sin²))), which f32's cos θmax = 1 made infinite; every
    /// sample lies on the sphere.
    #[test]
    fn a_narrow_sphere_light_cone_has_a_finite_pdf_and_its_samples_hit_the_sphere() {
        let light = Light::Sphere {
            center: Vec3::new(0.0, 0.0, 100.0),
            radius: 0.01,
            radiance: Vec3::ONE,
        };
        let want = 1.0 / (std::f64::consts::PI * 1e-8);
        for i in 0..100 {
            let u = Vec2::new(((0.5 + i as f64 * 0.754_877_666) % 1.0) as f32, 0.3);
            let s = light.sample_li(Vec3::ZERO, u).unwrap();
            assert!((f64::from(s.pdf) / want - 1.0).abs() < 1e-6, "{}", s.pdf);
            let q = s.wi * s.distance;
            let r = (q - Vec3::new(0.0, 0.0, 100.0)).length();
            assert!(
                (r / 0.01 - 1.0).abs() < 1e-2,
                "sample {q} is {r} from the centre"
            );
        }
    }
}
