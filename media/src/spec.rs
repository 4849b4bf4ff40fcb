//! Scene-file description of a medium object (DESIGN.md §5) and its validation.
//!
//! [`MediumSpec`] deserializes one `[[objects]]` table with `type = "medium"`
//! (unknown keys are errors); [`MediumSpec::build`] checks it and returns a
//! [`Medium`]. Errors name the key ([`SpecError::key`]) so the scene loader can
//! point at its line and column. The keys are documented in `docs/scene-format.md`.
//!
//! ```
//! use metarender_media::spec::MediumSpec;
//! let spec: MediumSpec = serde_json::from_str(
//!     r#"{"type": "medium", "medium": "pendry-cloak", "inner_radius": 1.0, "outer_radius": 0.5}"#,
//! ).unwrap();
//! let err = spec.build().unwrap_err();
//! assert_eq!(err.key, "inner_radius");
//! assert_eq!(err.to_string(), "inner_radius: must be less than outer_radius (1 ≥ 0.5)");
//! ```

use crate::expr_media::{ExprIndex, ExprMetric, ExprTransform};
use crate::geodesic::{GeodesicOptions, Integrator};
use crate::march::{JacobianNorm, MarchOptions};
use crate::medium::{InterfaceMode, Medium, Method};
use crate::metric::{
    ConstantMetric, Eaton, Isotropic, Luneburg, MaxwellFishEye, Metric, PushForward,
};
use crate::sdf::Sdf;
use crate::transform::{Linear, RadialCloak, Transform};
use glam::{DMat3, DVec3, EulerRot};
use metarender_expr::Expr;
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// The built-in and user-defined medium kinds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MediumKind {
    /// Pendry's linear cloak [Etter, Eq. 34].
    PendryCloak,
    /// The smooth cloak (r(0) = R1, r(R2) = R2, r′(R2) = 1).
    SmoothCloak,
    /// Φ⁻¹ = `matrix` inside a ball [Etter, Eq. 37].
    Linear,
    /// Luneburg lens.
    Luneburg,
    /// Eaton lens.
    Eaton,
    /// Maxwell's fish-eye.
    MaxwellFisheye,
    /// An index expression `n`.
    Index,
    /// Six metric components.
    Metric,
    /// Expressions for Φ, Φ⁻¹ and the SDF.
    Transform,
}

impl MediumKind {
    /// The scene-file name.
    pub fn as_str(self) -> &'static str {
        match self {
            MediumKind::PendryCloak => "pendry-cloak",
            MediumKind::SmoothCloak => "smooth-cloak",
            MediumKind::Linear => "linear",
            MediumKind::Luneburg => "luneburg",
            MediumKind::Eaton => "eaton",
            MediumKind::MaxwellFisheye => "maxwell-fisheye",
            MediumKind::Index => "index",
            MediumKind::Metric => "metric",
            MediumKind::Transform => "transform",
        }
    }
}

/// A metric component: a number or an expression in x, y, z.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Component {
    /// A constant.
    Number(f64),
    /// An expression.
    Expr(String),
}

/// A 3×3 matrix, as three rows or nine numbers (row-major).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum MatrixSpec {
    /// `[[a, b, c], [d, e, f], [g, h, i]]`.
    Rows([[f64; 3]; 3]),
    /// `[a, b, c, d, e, f, g, h, i]`.
    Flat([f64; 9]),
}

impl MatrixSpec {
    /// The matrix (rows as given).
    pub fn to_mat(&self) -> DMat3 {
        let r = match self {
            MatrixSpec::Rows(r) => *r,
            MatrixSpec::Flat(f) => [[f[0], f[1], f[2]], [f[3], f[4], f[5]], [f[6], f[7], f[8]]],
        };
        DMat3::from_cols_array_2d(&r).transpose()
    }
}

/// The geodesic integrator named in a scene file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum IntegratorKind {
    /// Fixed-step RK4.
    Rk4,
    /// Adaptive Dormand–Prince 5(4).
    Dopri5,
}

/// One `[[objects]]` table with `type = "medium"` (DESIGN.md §5).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MediumSpec {
    /// `type`: must be `"medium"` when present.
    #[serde(rename = "type", default, skip_serializing_if = "Option::is_none")]
    pub object_type: Option<String>,
    /// `name` (defaults to the medium kind).
    #[serde(default)]
    pub name: Option<String>,
    /// `medium`: the kind.
    pub medium: Option<MediumKind>,
    /// `center` (world position; expressions see coordinates relative to it).
    #[serde(default)]
    pub center: Option<[f64; 3]>,
    /// `rotate`: Euler angles in degrees about x, then y, then z.
    #[serde(default)]
    pub rotate: Option<[f64; 3]>,
    /// `scale`: uniform scale (> 0).
    #[serde(default)]
    pub scale: Option<f64>,
    /// `radius` of the ball Ω (lenses, linear, index, metric; the bound for transform).
    #[serde(default)]
    pub radius: Option<f64>,
    /// `inner_radius` R1 (cloaks).
    #[serde(default)]
    pub inner_radius: Option<f64>,
    /// `outer_radius` R2 (cloaks).
    #[serde(default)]
    pub outer_radius: Option<f64>,
    /// `matrix`: Φ⁻¹ of the linear medium, row-major.
    #[serde(default)]
    pub matrix: Option<MatrixSpec>,
    /// `n`: index expression.
    #[serde(default)]
    pub n: Option<String>,
    /// Metric component xx.
    #[serde(default)]
    pub xx: Option<Component>,
    /// Metric component xy.
    #[serde(default)]
    pub xy: Option<Component>,
    /// Metric component xz.
    #[serde(default)]
    pub xz: Option<Component>,
    /// Metric component yy.
    #[serde(default)]
    pub yy: Option<Component>,
    /// Metric component yz.
    #[serde(default)]
    pub yz: Option<Component>,
    /// Metric component zz.
    #[serde(default)]
    pub zz: Option<Component>,
    /// `phi`: Φ (virtual → physical) as three expressions.
    #[serde(default)]
    pub phi: Option<[String; 3]>,
    /// `phi_inverse`: Φ⁻¹ as three expressions.
    #[serde(default)]
    pub phi_inverse: Option<[String; 3]>,
    /// `sdf`: the domain's signed distance (negative inside; defaults to the ball of `radius`).
    #[serde(default)]
    pub sdf: Option<String>,
    /// `method`.
    #[serde(default)]
    pub method: Option<Method>,
    /// `interface`.
    #[serde(default)]
    pub interface: Option<InterfaceMode>,
    /// `integrator` (geodesic method).
    #[serde(default)]
    pub integrator: Option<IntegratorKind>,
    /// `tolerance`: DOPRI5 relative tolerance (and absolute unless `atol`); for
    /// marching, the width of the exit bisection (relative to the medium's size).
    #[serde(default)]
    pub tolerance: Option<f64>,
    /// `atol`: DOPRI5 absolute tolerance.
    #[serde(default)]
    pub atol: Option<f64>,
    /// `step`: the RK4 step.
    #[serde(default)]
    pub step: Option<f64>,
    /// `max_step`: largest chord (DOPRI5) or virtual step (marching).
    #[serde(default)]
    pub max_step: Option<f64>,
    /// `min_step`: smallest marching step.
    #[serde(default)]
    pub min_step: Option<f64>,
    /// `max_steps`: step budget.
    #[serde(default)]
    pub max_steps: Option<usize>,
    /// `max_drift`: allowed relative drift of g(v, v) (geodesic method).
    #[serde(default)]
    pub max_drift: Option<f64>,
    /// `norm`: `frobenius`, `l1-linf` or `spectral` (marching).
    #[serde(default)]
    pub norm: Option<NormKind>,
    /// `second_order`: the [Etter, Eq. 16] bound (marching).
    #[serde(default)]
    pub second_order: Option<bool>,
}

/// The Jacobian norm named in a scene file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum NormKind {
    /// Frobenius.
    Frobenius,
    /// √(‖·‖₁‖·‖∞).
    L1Linf,
    /// Operator 2-norm.
    Spectral,
}

/// A validation error naming the offending key.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{key}: {message}")]
pub struct SpecError {
    /// The key (e.g. `inner_radius`, `phi[1]`).
    pub key: String,
    /// What is wrong.
    pub message: String,
}

fn err<T>(key: &str, message: impl Into<String>) -> Result<T, SpecError> {
    Err(SpecError {
        key: key.to_string(),
        message: message.into(),
    })
}

fn positive(key: &str, v: Option<f64>, default: Option<f64>) -> Result<f64, SpecError> {
    match v.or(default) {
        None => err(key, "required"),
        Some(x) if x.is_finite() && x > 0.0 => Ok(x),
        Some(x) => err(key, format!("must be positive (got {x})")),
    }
}

fn parse(key: &str, src: &str) -> Result<Expr, SpecError> {
    Expr::parse(src).map_err(|e| SpecError {
        key: key.to_string(),
        message: format!("{e}"),
    })
}

impl MediumSpec {
    /// The keys that are present.
    fn present(&self) -> Vec<&'static str> {
        let mut k = Vec::new();
        macro_rules! p {
            ($($f:ident),*) => { $( if self.$f.is_some() { k.push(stringify!($f)); } )* };
        }
        p!(
            radius,
            inner_radius,
            outer_radius,
            matrix,
            n,
            xx,
            xy,
            xz,
            yy,
            yz,
            zz,
            phi,
            phi_inverse,
            sdf
        );
        p!(
            integrator,
            tolerance,
            atol,
            step,
            max_step,
            min_step,
            max_steps,
            norm,
            second_order
        );
        k
    }

    /// Ω: the `sdf` expression if given (it must have points inside the ball of
    /// `radius`), else that ball.
    fn domain(&self, r: f64) -> Result<Sdf, SpecError> {
        let Some(src) = &self.sdf else {
            return Ok(Sdf::Sphere { radius: r });
        };
        let d = Sdf::Expr(parse("sdf", src)?);
        if sample_points(r).all(|p| !(d.eval(p) < 0.0)) {
            return err(
                "sdf",
                "the domain contains no sample point inside the ball of `radius`",
            );
        }
        Ok(d)
    }

    /// Validates the table and builds the medium.
    ///
    /// # Errors
    /// A missing or invalid key, a key the medium does not use, a method the medium
    /// does not support, or an expression that does not parse (with its column).
    pub fn build(&self) -> Result<Medium, SpecError> {
        if let Some(t) = self.object_type.as_ref().filter(|t| *t != "medium") {
            return err("type", format!("expected \"medium\", got \"{t}\""));
        }
        let Some(kind) = self.medium else {
            return err(
                "medium",
                "required (one of pendry-cloak, smooth-cloak, linear, luneburg, eaton, maxwell-fisheye, index, metric, transform)",
            );
        };
        let ks = kind.as_str();
        // keys each kind uses (besides placement, method, interface and options)
        let shape: &[&str] = match kind {
            MediumKind::PendryCloak | MediumKind::SmoothCloak => &["inner_radius", "outer_radius"],
            MediumKind::Linear => &["radius", "matrix"],
            MediumKind::Luneburg | MediumKind::Eaton | MediumKind::MaxwellFisheye => &["radius"],
            MediumKind::Index => &["radius", "n", "sdf"],
            MediumKind::Metric => &["radius", "xx", "xy", "xz", "yy", "yz", "zz", "sdf"],
            MediumKind::Transform => &["radius", "phi", "phi_inverse", "sdf"],
        };
        let has_transform = matches!(
            kind,
            MediumKind::PendryCloak
                | MediumKind::SmoothCloak
                | MediumKind::Linear
                | MediumKind::Transform
        );
        let method = self.method.unwrap_or(if has_transform {
            Method::TransformedSdf
        } else {
            Method::Geodesic
        });
        if method == Method::TransformedSdf && !has_transform {
            return err(
                "method",
                format!(
                    "transformed-sdf needs a transform; medium {ks} has only a metric (use \"geodesic\")"
                ),
            );
        }
        let geodesic_keys = ["integrator", "atol", "step", "max_drift"];
        let march_keys = ["min_step", "norm", "second_order"];
        for key in self.present() {
            let used = shape.contains(&key)
                || ["max_step", "max_steps", "tolerance"].contains(&key)
                || (method == Method::Geodesic && geodesic_keys.contains(&key))
                || (method == Method::TransformedSdf && march_keys.contains(&key));
            if !used {
                let why = if geodesic_keys.contains(&key) || march_keys.contains(&key) {
                    format!(
                        "not used with method = \"{}\"",
                        match method {
                            Method::Geodesic => "geodesic",
                            Method::TransformedSdf => "transformed-sdf",
                        }
                    )
                } else {
                    format!("not used by medium {ks}")
                };
                return err(key, why);
            }
        }

        // domain, metric and transform in local coordinates
        let (domain, bound, metric, transform): Parts = match kind {
            MediumKind::PendryCloak | MediumKind::SmoothCloak => {
                let r1 = positive("inner_radius", self.inner_radius, None)?;
                let r2 = positive("outer_radius", self.outer_radius, None)?;
                if r1 >= r2 {
                    return err(
                        "inner_radius",
                        format!("must be less than outer_radius ({r1} ≥ {r2})"),
                    );
                }
                let c = if kind == MediumKind::PendryCloak {
                    RadialCloak::pendry(r1, r2)
                } else {
                    RadialCloak::smooth(r1, r2)
                };
                (
                    Sdf::Shell {
                        inner: r1,
                        outer: r2,
                    },
                    r2,
                    Arc::new(PushForward(c)),
                    Some(Arc::new(c)),
                )
            }
            MediumKind::Linear => {
                let r = positive("radius", self.radius, Some(1.0))?;
                let Some(m) = &self.matrix else {
                    return err("matrix", "required (Φ⁻¹ as 3 rows of 3 numbers)");
                };
                let a = m.to_mat();
                if !a.is_finite() {
                    return err("matrix", "entries must be finite");
                }
                let Some(l) = Linear::from_inverse(a) else {
                    return err("matrix", format!("is singular (det = {})", a.determinant()));
                };
                (
                    Sdf::Sphere { radius: r },
                    r,
                    Arc::new(PushForward(l)),
                    Some(Arc::new(l)),
                )
            }
            MediumKind::Luneburg | MediumKind::Eaton | MediumKind::MaxwellFisheye => {
                let r = positive("radius", self.radius, Some(1.0))?;
                let m: Arc<dyn Metric> = match kind {
                    MediumKind::Luneburg => Arc::new(Isotropic(Luneburg { radius: r })),
                    MediumKind::Eaton => Arc::new(Isotropic(Eaton { radius: r })),
                    _ => Arc::new(Isotropic(MaxwellFishEye { radius: r })),
                };
                (Sdf::Sphere { radius: r }, r, m, None)
            }
            MediumKind::Index => {
                let r = positive("radius", self.radius, Some(1.0))?;
                let Some(n) = &self.n else {
                    return err("n", "required (an expression in x, y, z)");
                };
                let e = parse("n", n)?;
                (self.domain(r)?, r, Arc::new(Isotropic(ExprIndex(e))), None)
            }
            MediumKind::Metric => {
                let r = positive("radius", self.radius, Some(1.0))?;
                let names = ["xx", "xy", "xz", "yy", "yz", "zz"];
                let comps = [&self.xx, &self.xy, &self.xz, &self.yy, &self.yz, &self.zz];
                let mut nums = [0.0; 6];
                let mut all_numbers = true;
                for (i, c) in comps.iter().enumerate() {
                    match c {
                        None => return err(names[i], "required (a number or an expression)"),
                        Some(Component::Number(v)) => nums[i] = *v,
                        Some(Component::Expr(_)) => all_numbers = false,
                    }
                }
                let m: Arc<dyn Metric> = if all_numbers {
                    let g = DMat3::from_cols(
                        DVec3::new(nums[0], nums[1], nums[2]),
                        DVec3::new(nums[1], nums[3], nums[4]),
                        DVec3::new(nums[2], nums[4], nums[5]),
                    );
                    match ConstantMetric::new(g) {
                        Some(c) => Arc::new(c),
                        None => return err("xx", "the constant metric is not positive definite"),
                    }
                } else {
                    let mut exprs = Vec::with_capacity(6);
                    for (i, c) in comps.iter().enumerate() {
                        let src = match c {
                            Some(Component::Expr(s)) => s.clone(),
                            Some(Component::Number(v)) => format!("{v:e}"),
                            None => unreachable!("checked above"),
                        };
                        exprs.push(parse(names[i], &src)?);
                    }
                    // invariant: exactly six were pushed
                    let c: [Expr; 6] = exprs.try_into().expect("six components");
                    Arc::new(ExprMetric::new(c))
                };
                (self.domain(r)?, r, m, None)
            }
            MediumKind::Transform => {
                let r = positive("radius", self.radius, Some(1.0))?;
                let (Some(phi), Some(inv)) = (&self.phi, &self.phi_inverse) else {
                    let k = if self.phi.is_none() {
                        "phi"
                    } else {
                        "phi_inverse"
                    };
                    return err(k, "required (three expressions in x, y, z)");
                };
                let p3 = |key: &str, s: &[String; 3]| -> Result<[Expr; 3], SpecError> {
                    Ok([
                        parse(&format!("{key}[0]"), &s[0])?,
                        parse(&format!("{key}[1]"), &s[1])?,
                        parse(&format!("{key}[2]"), &s[2])?,
                    ])
                };
                let t = ExprTransform {
                    phi: p3("phi", phi)?,
                    phi_inverse: p3("phi_inverse", inv)?,
                };
                let domain = self.domain(r)?;
                check_inverse(&t, &domain, r)?;
                let t = Arc::new(t);
                (
                    domain,
                    r,
                    Arc::new(PushForward(t.clone())),
                    Some(t as Arc<dyn Transform>),
                )
            }
        };

        // size for default steps
        let size = bound;
        let integrator = match self.integrator.unwrap_or(IntegratorKind::Dopri5) {
            IntegratorKind::Rk4 => Integrator::Rk4 {
                step: positive("step", self.step, Some(size * 1e-3))?,
            },
            IntegratorKind::Dopri5 => {
                if self.step.is_some() {
                    return err("step", "only used with integrator = \"rk4\"");
                }
                let rtol = positive("tolerance", self.tolerance, Some(1e-9))?;
                Integrator::Dopri5 {
                    rtol,
                    atol: positive("atol", self.atol, Some(rtol * size))?,
                    max_step: positive("max_step", self.max_step, Some(size * 0.25))?,
                }
            }
        };
        if self.integrator == Some(IntegratorKind::Rk4) {
            for (k, v) in [("tolerance", self.tolerance), ("atol", self.atol)] {
                if v.is_some() {
                    return err(k, "only used with integrator = \"dopri5\"");
                }
            }
        }
        let max_steps = match self.max_steps {
            Some(0) => return err("max_steps", "must be positive"),
            Some(n) => n,
            None => 1_000_000,
        };
        let geodesic = GeodesicOptions {
            integrator,
            max_steps,
            boundary_tol: 1e-12 * size,
            record_path: false,
            max_drift: positive("max_drift", self.max_drift, Some(1e-3))?,
        };
        let march = MarchOptions {
            norm: match self.norm.unwrap_or(NormKind::Frobenius) {
                NormKind::Frobenius => JacobianNorm::Frobenius,
                NormKind::L1Linf => JacobianNorm::L1Linf,
                NormKind::Spectral => JacobianNorm::Spectral,
            },
            second_order: self.second_order.unwrap_or(false),
            min_step: positive("min_step", self.min_step, Some(size * 1e-4))?,
            max_step: positive("max_step", self.max_step, Some(size * 0.1))?,
            tolerance: positive("tolerance", self.tolerance, Some(1e-13))? * size,
            max_steps,
            record_path: false,
            chord_tolerance: 1e-3 * size,
        };

        let mut m = Medium::new(ks, domain, bound, metric, transform, method);
        if let Some(name) = &self.name {
            m.name = name.clone();
        }
        if let Some(c) = self.center {
            if !DVec3::from_array(c).is_finite() {
                return err("center", "must be finite");
            }
            m.center = DVec3::from_array(c);
        }
        if let Some([ax, ay, az]) = self.rotate {
            m.rotation = DMat3::from_euler(
                EulerRot::ZYX,
                az.to_radians(),
                ay.to_radians(),
                ax.to_radians(),
            );
        }
        m.scale = positive("scale", self.scale, Some(1.0))?;
        m.interface = self.interface.unwrap_or(InterfaceMode::Physical);
        m.geodesic = geodesic;
        m.march = march;
        Ok(m)
    }
}

/// Domain, bounding radius, metric and transform of a medium.
type Parts = (Sdf, f64, Arc<dyn Metric>, Option<Arc<dyn Transform>>);

/// A 7×7×7 grid over the cube of half-width 0.97 r.
fn sample_points(r: f64) -> impl Iterator<Item = DVec3> {
    (0..343).map(move |n| {
        let (i, j, k) = (n % 7, (n / 7) % 7, n / 49);
        (DVec3::new(i as f64, j as f64, k as f64) / 3.0 - 1.0) * r * 0.97
    })
}

/// Checks Φ(Φ⁻¹(x)) = x and a nonsingular D(Φ⁻¹) at sample points of Ω.
fn check_inverse(t: &ExprTransform, domain: &Sdf, r: f64) -> Result<(), SpecError> {
    for p in sample_points(r).filter(|p| domain.eval(*p) < 0.0) {
        let back = t.forward(t.inverse(p));
        if !((back - p).length() <= 1e-8 * r) {
            return err(
                "phi_inverse",
                format!(
                    "is not the inverse of phi at ({}, {}, {}): phi(phi_inverse(x)) = ({}, {}, {})",
                    p.x, p.y, p.z, back.x, back.y, back.z
                ),
            );
        }
        if crate::transform::is_singular(&t.inverse_jacobian(p)) {
            return err(
                "phi_inverse",
                format!("Jacobian is singular at ({}, {}, {})", p.x, p.y, p.z),
            );
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Deserialize)]
    struct Scene {
        objects: Vec<MediumSpec>,
    }

    #[test]
    fn scene_toml_objects() {
        // the way the CLI reads a scene: TOML integers are accepted where floats are expected
        let scene: Scene = toml::from_str(
            r#"
            [[objects]]
            type = "medium"
            name = "cloak"
            medium = "pendry-cloak"
            center = [0, 1, 0]
            inner_radius = 0.5
            outer_radius = 1
            method = "geodesic"
            integrator = "rk4"
            step = 0.002

            [[objects]]
            type = "medium"
            medium = "metric"
            xx = "2 - r^2"
            xy = 0
            xz = 0
            yy = "2 - r^2"
            yz = 0
            zz = "2 - r^2"
            radius = 1
            center = [5, 0, 0]

            [[objects]]
            type = "medium"
            medium = "linear"
            matrix = [[0.75, 0, 0.1], [0.1, 0.85, 0], [0.7, -0.1, 0.85]]
            interface = "none"
            "#,
        )
        .unwrap();
        let media: Vec<Medium> = scene.objects.iter().map(|s| s.build().unwrap()).collect();
        assert_eq!(media[0].name, "cloak");
        assert_eq!(media[0].center, DVec3::Y);
        assert_eq!(media[1].name, "metric");
        assert_eq!(media[2].interface, InterfaceMode::None);
        assert_eq!(
            media[2].transform.as_ref().unwrap().inverse(DVec3::X),
            DVec3::new(0.75, 0.1, 0.7)
        );
        // unknown keys and kinds are deserialization errors (the CLI adds line:column)
        let e = toml::from_str::<Scene>("[[objects]]\nmedium = \"luneburg\"\nradiu = 1\n")
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("unknown field `radiu`"), "{e}");
        let e = toml::from_str::<Scene>("[[objects]]\nmedium = \"luneberg\"\n")
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("unknown variant `luneberg`"), "{e}");
        // a wrong type key
        let s: MediumSpec = toml::from_str("type = \"mesh\"\nmedium = \"eaton\"").unwrap();
        assert_eq!(
            s.build().unwrap_err().to_string(),
            "type: expected \"medium\", got \"mesh\""
        );
    }
}
