//! Scene-file description of a medium object (docs/design.md §5) and its validation.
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

use crate::error::Point;
use crate::expr_media::{ExprIndex, ExprMetric, ExprTransform};
use crate::geodesic::{GeodesicOptions, Stepper};
use crate::interface::cholesky;
use crate::march::{JacobianNorm, MarchOptions};
use crate::medium::{InterfaceMode, Medium, Method};
use crate::metric::{
    ConstantMetric, Eaton, Isotropic, Luneburg, MaxwellFishEye, Metric, PushForward,
};
use crate::sdf::Sdf;
use crate::transform::{CloakProfile, Linear, RadialCloak, Transform};
use glam::{DMat3, DVec3, EulerRot};
use metarender_expr::Expr;
use serde::Deserialize;
use std::sync::Arc;

/// A metric component: a number or an expression in x, y, z.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(untagged)]
pub enum Component {
    /// A constant.
    Number(f64),
    /// An expression.
    Expr(String),
}

/// A 3×3 matrix, as three rows or nine numbers (row-major).
#[derive(Debug, Clone, PartialEq, Deserialize)]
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
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum StepperKind {
    /// Fixed-step RK4.
    Rk4,
    /// Adaptive Dormand–Prince 5(4).
    Dopri5,
}

/// One `[[objects]]` table with `type = "medium"` (docs/design.md §5), tagged by its `medium` kind.
///
/// Each kind is a struct of exactly the keys it takes, so an unknown key is a deserialization
/// error that lists the kind's keys, and an unknown kind lists the known ones.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(tag = "medium", rename_all = "kebab-case")]
pub enum MediumSpec {
    /// Pendry's linear cloak [Etter, Eq. 34].
    PendryCloak(CloakSpec),
    /// The smooth cloak (r(0) = R1, r(R2) = R2, r′(R2) = 1).
    SmoothCloak(CloakSpec),
    /// Φ⁻¹ = `matrix` inside a ball [Etter, Eq. 37].
    Linear(LinearSpec),
    /// Luneburg lens.
    Luneburg(LensSpec),
    /// Eaton lens.
    Eaton(LensSpec),
    /// Maxwell's fish-eye.
    MaxwellFisheye(LensSpec),
    /// An index expression `n`.
    Index(IndexSpec),
    /// Six metric components.
    Metric(MetricSpec),
    /// Expressions for Φ, Φ⁻¹ and the SDF.
    Transform(TransformSpec),
}

/// Declares the spec struct of one kind: the keys every medium takes (placement, method,
/// interface, geodesic options), the marching options if the kind has a transform (`march`),
/// then the kind's own keys. serde's `flatten` does not combine with `deny_unknown_fields`, so
/// the shared keys are repeated by this macro rather than embedded.
macro_rules! medium_spec {
    ($(#[$doc:meta])* $spec:ident, march { $($(#[$fdoc:meta])* $field:ident: $ty:ty),* $(,)? }) => {
        medium_spec!(@struct $(#[$doc])* $spec {
            /// `min_step`: smallest marching step.
            min_step: Option<f64>,
            /// `norm`: `frobenius`, `l1-linf` or `spectral` (marching).
            norm: Option<NormKind>,
            /// `second_order`: the [Etter, Eq. 16] bound (marching).
            second_order: Option<bool>,
            $($(#[$fdoc])* $field: $ty),*
        } |s| MarchKeys { min_step: s.min_step, norm: s.norm, second_order: s.second_order });
    };
    ($(#[$doc:meta])* $spec:ident { $($(#[$fdoc:meta])* $field:ident: $ty:ty),* $(,)? }) => {
        medium_spec!(@struct $(#[$doc])* $spec { $($(#[$fdoc])* $field: $ty),* }
            |_s| MarchKeys::default());
    };
    (@struct $(#[$doc:meta])* $spec:ident { $($(#[$fdoc:meta])* $field:ident: $ty:ty),* }
        |$s:ident| $march:expr) => {
        $(#[$doc])*
        #[derive(Debug, Clone, PartialEq, Default, Deserialize)]
        #[serde(deny_unknown_fields)]
        pub struct $spec {
            /// `type`: must be `"medium"` when present.
            #[serde(rename = "type", default)]
            pub object_type: Option<String>,
            /// `medium`: the kind, when the struct is read on its own by
            /// [`MediumSpec::deserialize_kind`] (the tagged enum consumes it).
            #[serde(rename = "medium", default)]
            pub kind: Option<String>,
            /// `name` (defaults to the medium kind).
            #[serde(default)]
            pub name: Option<String>,
            /// `center` (world position; expressions see coordinates relative to it).
            #[serde(default)]
            pub center: Option<[f64; 3]>,
            /// `rotate`: Euler angles in degrees about x, then y, then z.
            #[serde(default)]
            pub rotate: Option<[f64; 3]>,
            /// `scale`: uniform scale (> 0).
            #[serde(default)]
            pub scale: Option<f64>,
            /// `method`.
            #[serde(default)]
            pub method: Option<Method>,
            /// `interface`.
            #[serde(default)]
            pub interface: Option<InterfaceMode>,
            /// `max_steps`: step budget.
            #[serde(default)]
            pub max_steps: Option<usize>,
            /// `max_step`: largest chord (DOPRI5) or virtual step (marching).
            #[serde(default)]
            pub max_step: Option<f64>,
            /// `tolerance`: DOPRI5 relative tolerance (and absolute unless `atol`); for
            /// marching, the width of the exit bisection (relative to the medium's size).
            #[serde(default)]
            pub tolerance: Option<f64>,
            /// `integrator` (geodesic method).
            #[serde(default)]
            pub integrator: Option<StepperKind>,
            /// `atol`: DOPRI5 absolute tolerance.
            #[serde(default)]
            pub atol: Option<f64>,
            /// `step`: the RK4 step.
            #[serde(default)]
            pub step: Option<f64>,
            /// `max_drift`: allowed relative drift of g(v, v) (geodesic method).
            #[serde(default)]
            pub max_drift: Option<f64>,
            $($(#[$fdoc])* #[serde(default)] pub $field: $ty,)*
        }

        impl $spec {
            /// The keys shared by all kinds.
            fn common(&self) -> Common<'_> {
                let $s = self;
                Common {
                    object_type: self.object_type.as_deref(),
                    name: self.name.as_deref(),
                    center: self.center,
                    rotate: self.rotate,
                    scale: self.scale,
                    method: self.method,
                    interface: self.interface,
                    max_steps: self.max_steps,
                    max_step: self.max_step,
                    tolerance: self.tolerance,
                    integrator: self.integrator,
                    atol: self.atol,
                    step: self.step,
                    max_drift: self.max_drift,
                    march: $march,
                }
            }
        }
    };
}

medium_spec!(
    /// `pendry-cloak` and `smooth-cloak`.
    CloakSpec, march {
        /// `inner_radius` R1.
        inner_radius: Option<f64>,
        /// `outer_radius` R2.
        outer_radius: Option<f64>,
    }
);
medium_spec!(
    /// `linear`: Φ⁻¹ = `matrix` inside the ball of `radius` [Etter, Eq. 37].
    LinearSpec, march {
        /// `radius` of the ball Ω.
        radius: Option<f64>,
        /// `matrix`: Φ⁻¹, row-major.
        matrix: Option<MatrixSpec>,
    }
);
medium_spec!(
    /// `luneburg`, `eaton` and `maxwell-fisheye`.
    LensSpec {
        /// `radius` of the lens.
        radius: Option<f64>,
    }
);
medium_spec!(
    /// `index`: g = n² I.
    IndexSpec {
        /// `radius` of the ball Ω (the bound when `sdf` is given).
        radius: Option<f64>,
        /// `n`: index expression.
        n: Option<String>,
        /// `sdf`: the domain's signed distance (negative inside).
        sdf: Option<String>,
    }
);
medium_spec!(
    /// `metric`: six components of g.
    MetricSpec {
        /// `radius` of the ball Ω (the bound when `sdf` is given).
        radius: Option<f64>,
        /// Metric component xx.
        xx: Option<Component>,
        /// Metric component xy.
        xy: Option<Component>,
        /// Metric component xz.
        xz: Option<Component>,
        /// Metric component yy.
        yy: Option<Component>,
        /// Metric component yz.
        yz: Option<Component>,
        /// Metric component zz.
        zz: Option<Component>,
        /// `sdf`: the domain's signed distance (negative inside).
        sdf: Option<String>,
    }
);
medium_spec!(
    /// `transform`: expressions for Φ, Φ⁻¹ and the SDF.
    TransformSpec, march {
        /// `radius` of the ball Ω (the bound when `sdf` is given).
        radius: Option<f64>,
        /// `phi`: Φ (virtual → physical) as three expressions.
        phi: Option<[String; 3]>,
        /// `phi_inverse`: Φ⁻¹ as three expressions.
        phi_inverse: Option<[String; 3]>,
        /// `sdf`: the domain's signed distance (negative inside; defaults to the ball).
        sdf: Option<String>,
    }
);

/// The keys every kind takes, borrowed from its spec.
struct Common<'a> {
    object_type: Option<&'a str>,
    name: Option<&'a str>,
    center: Option<[f64; 3]>,
    rotate: Option<[f64; 3]>,
    scale: Option<f64>,
    method: Option<Method>,
    interface: Option<InterfaceMode>,
    max_steps: Option<usize>,
    max_step: Option<f64>,
    tolerance: Option<f64>,
    integrator: Option<StepperKind>,
    atol: Option<f64>,
    step: Option<f64>,
    max_drift: Option<f64>,
    march: MarchKeys,
}

/// The marching options (only kinds with a transform have them).
#[derive(Debug, Clone, Copy, Default)]
struct MarchKeys {
    min_step: Option<f64>,
    norm: Option<NormKind>,
    second_order: Option<bool>,
}
/// The Jacobian norm named in a scene file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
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

/// The thinnest cloak shell, as a fraction of its outer radius.
const MIN_SHELL: f64 = 1e-6;

/// The refractive indices an `index` medium may take anywhere: far beyond any material, and
/// far inside the range where g = n² and g² are normal f64 numbers.
const INDEX_RANGE: (f64, f64) = (1e-6, 1e6);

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

/// The scene-file names of the kinds, in the order of [`MediumSpec`]'s variants.
pub const KINDS: [&str; 9] = [
    "pendry-cloak",
    "smooth-cloak",
    "linear",
    "luneburg",
    "eaton",
    "maxwell-fisheye",
    "index",
    "metric",
    "transform",
];

impl MediumSpec {
    /// Reads the table of a medium of kind `kind` (the value of its `medium` key) straight into
    /// that kind's struct. Unlike the tagged enum, which buffers the table before it knows the
    /// kind, this keeps the deserializer's own positions: a scene loader can point at the key.
    ///
    /// # Errors
    /// An unknown kind (listing [`KINDS`]), an unknown key or a wrong type.
    pub fn deserialize_kind<'de, D: serde::Deserializer<'de>>(
        kind: &str,
        d: D,
    ) -> Result<MediumSpec, D::Error> {
        Ok(match kind {
            "pendry-cloak" => MediumSpec::PendryCloak(CloakSpec::deserialize(d)?),
            "smooth-cloak" => MediumSpec::SmoothCloak(CloakSpec::deserialize(d)?),
            "linear" => MediumSpec::Linear(LinearSpec::deserialize(d)?),
            "luneburg" => MediumSpec::Luneburg(LensSpec::deserialize(d)?),
            "eaton" => MediumSpec::Eaton(LensSpec::deserialize(d)?),
            "maxwell-fisheye" => MediumSpec::MaxwellFisheye(LensSpec::deserialize(d)?),
            "index" => MediumSpec::Index(IndexSpec::deserialize(d)?),
            "metric" => MediumSpec::Metric(MetricSpec::deserialize(d)?),
            "transform" => MediumSpec::Transform(TransformSpec::deserialize(d)?),
            other => return Err(serde::de::Error::unknown_variant(other, &KINDS)),
        })
    }

    /// The scene-file name of the kind (the value of `medium`).
    pub fn kind(&self) -> &'static str {
        match self {
            MediumSpec::PendryCloak(_) => "pendry-cloak",
            MediumSpec::SmoothCloak(_) => "smooth-cloak",
            MediumSpec::Linear(_) => "linear",
            MediumSpec::Luneburg(_) => "luneburg",
            MediumSpec::Eaton(_) => "eaton",
            MediumSpec::MaxwellFisheye(_) => "maxwell-fisheye",
            MediumSpec::Index(_) => "index",
            MediumSpec::Metric(_) => "metric",
            MediumSpec::Transform(_) => "transform",
        }
    }

    /// Validates the table and builds the medium.
    ///
    /// # Errors
    /// A missing or invalid key, an option of the method not chosen, a method the medium
    /// does not support, or an expression that does not parse (with its column).
    pub fn build(&self) -> Result<Medium, SpecError> {
        let kind = self.kind();
        match self {
            MediumSpec::PendryCloak(s) => s.common().build(kind, || s.parts(CloakProfile::Pendry)),
            MediumSpec::SmoothCloak(s) => s.common().build(kind, || s.parts(CloakProfile::Smooth)),
            MediumSpec::Linear(s) => s.common().build(kind, || s.parts()),
            MediumSpec::Luneburg(s) => s.common().build(kind, || {
                s.parts(|radius| Arc::new(Isotropic(Luneburg { radius })))
            }),
            MediumSpec::Eaton(s) => s.common().build(kind, || {
                s.parts(|radius| Arc::new(Isotropic(Eaton { radius })))
            }),
            MediumSpec::MaxwellFisheye(s) => s.common().build(kind, || {
                s.parts(|radius| Arc::new(Isotropic(MaxwellFishEye { radius })))
            }),
            MediumSpec::Index(s) => s.common().build(kind, || s.parts()),
            MediumSpec::Metric(s) => s.common().build(kind, || s.parts()),
            MediumSpec::Transform(s) => s.common().build(kind, || s.parts()),
        }
    }
}

/// Domain, bounding radius, metric and transform of a medium, in local coordinates.
struct Parts {
    domain: Sdf,
    bound: f64,
    metric: Arc<dyn Metric>,
    transform: Option<Arc<dyn Transform>>,
}

impl CloakSpec {
    fn parts(&self, profile: CloakProfile) -> Result<Parts, SpecError> {
        let r1 = positive("inner_radius", self.inner_radius, None)?;
        let r2 = positive("outer_radius", self.outer_radius, None)?;
        if r1 >= r2 {
            return err(
                "inner_radius",
                format!("must be less than outer_radius ({r1} ≥ {r2})"),
            );
        }
        // The map R1 + r (R2 − R1)/R2 and its Jacobian divide by the shell's thickness: a shell
        // a few ulps thick validates but stops the render.
        if (r2 - r1) < MIN_SHELL * r2 {
            return err(
                "inner_radius",
                format!(
                    "leaves a shell {:e} thick, less than {MIN_SHELL:e} of outer_radius ({r2})",
                    r2 - r1
                ),
            );
        }
        let c = RadialCloak { r1, r2, profile };
        Ok(Parts {
            domain: Sdf::Shell {
                inner: r1,
                outer: r2,
            },
            bound: r2,
            metric: Arc::new(PushForward(c)),
            transform: Some(Arc::new(c)),
        })
    }
}

impl LinearSpec {
    fn parts(&self) -> Result<Parts, SpecError> {
        let r = positive("radius", self.radius, Some(1.0))?;
        let Some(m) = &self.matrix else {
            return err("matrix", "required (Φ⁻¹ as 3 rows of 3 numbers)");
        };
        let a = m.to_mat();
        if !a.is_finite() {
            return err("matrix", "entries must be finite");
        }
        let Some(l) = Linear::from_inverse(a) else {
            return err(
                "matrix",
                format!("is singular (det = {:.3e})", a.determinant()),
            );
        };
        Ok(Parts {
            domain: Sdf::Sphere { radius: r },
            bound: r,
            metric: Arc::new(PushForward(l)),
            transform: Some(Arc::new(l)),
        })
    }
}

impl LensSpec {
    fn parts(&self, lens: impl FnOnce(f64) -> Arc<dyn Metric>) -> Result<Parts, SpecError> {
        let r = positive("radius", self.radius, Some(1.0))?;
        Ok(Parts {
            domain: Sdf::Sphere { radius: r },
            bound: r,
            metric: lens(r),
            transform: None,
        })
    }
}

impl IndexSpec {
    fn parts(&self) -> Result<Parts, SpecError> {
        let r = positive("radius", self.radius, Some(1.0))?;
        let Some(n) = &self.n else {
            return err("n", "required (an expression in x, y, z)");
        };
        let e = parse("n", n)?;
        let domain = domain(self.sdf.as_deref(), r)?;
        sample(&domain, r, |p, random| {
            let n = finite("n", &e, p, random)?;
            if !(n > 0.0) {
                return err("n", format!("must be positive (n = {n} at {})", Point(p)));
            }
            // The metric is g = n² I, and the tracer squares g again: n = 1e200 or 1e-200
            // passes as a number but overflows or vanishes as a metric.
            if !(INDEX_RANGE.0..=INDEX_RANGE.1).contains(&n) {
                return err(
                    "n",
                    format!(
                        "must lie in [{:e}, {:e}] (n = {n:e} at {}), where g = n² and its \
                         square stay well inside f64's range",
                        INDEX_RANGE.0,
                        INDEX_RANGE.1,
                        Point(p)
                    ),
                );
            }
            Ok(())
        })?;
        Ok(Parts {
            domain,
            bound: r,
            metric: Arc::new(Isotropic(ExprIndex(e))),
            transform: None,
        })
    }
}

impl MetricSpec {
    fn parts(&self) -> Result<Parts, SpecError> {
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
        let domain = domain(self.sdf.as_deref(), r)?;
        let metric: Arc<dyn Metric> = if all_numbers {
            if let Some(i) = nums.iter().position(|v| !v.is_finite()) {
                return err(names[i], format!("not finite ({})", nums[i]));
            }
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
            sample(&domain, r, |p, random| {
                let mut v = [0.0; 6];
                for (i, e) in c.iter().enumerate() {
                    v[i] = finite(names[i], e, p, random)?;
                }
                let g = DMat3::from_cols(
                    DVec3::new(v[0], v[1], v[2]),
                    DVec3::new(v[1], v[3], v[4]),
                    DVec3::new(v[2], v[4], v[5]),
                );
                if cholesky(&g).is_none() {
                    return err(
                        "xx",
                        format!(
                            "the metric is not positive definite at {} (xx, xy, xz, yy, yz, zz = [{}])",
                            Point(p),
                            v.map(crate::error::short).join(", ")
                        ),
                    );
                }
                Ok(())
            })?;
            Arc::new(ExprMetric::new(c))
        };
        Ok(Parts {
            domain,
            bound: r,
            metric,
            transform: None,
        })
    }
}

impl TransformSpec {
    fn parts(&self) -> Result<Parts, SpecError> {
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
        let domain = domain(self.sdf.as_deref(), r)?;
        check_inverse(&t, &domain, r)?;
        let t = Arc::new(t);
        Ok(Parts {
            domain,
            bound: r,
            metric: Arc::new(PushForward(t.clone())),
            transform: Some(t as Arc<dyn Transform>),
        })
    }
}

/// Ω: the `sdf` expression if given (it must have points inside the ball of `radius`), else
/// that ball.
fn domain(sdf: Option<&str>, r: f64) -> Result<Sdf, SpecError> {
    let Some(src) = sdf else {
        return Ok(Sdf::Sphere { radius: r });
    };
    let e = parse("sdf", src)?;
    // the whole bounding ball, where rays look for Ω (values only: a distance may have a
    // kink, e.g. on a cylinder's axis)
    check_points(r)
        .filter(|(p, _)| p.length() <= r)
        .try_for_each(|(p, _)| finite("sdf", &e, p, false).map(drop))?;
    let d = Sdf::Expr(e);
    if sample_points(r).all(|p| !(d.eval(p) < 0.0)) {
        return err(
            "sdf",
            "the domain contains no sample point inside the ball of `radius`",
        );
    }
    // an estimator far under the distance, as a distance (the random points are where
    // derivatives are taken, see `check_points`)
    Ok(d.rescaled(random_points(r).filter(|p| p.length() <= r)))
}

impl Common<'_> {
    /// Checks the shared keys and places the medium built from `parts`.
    fn build(
        self,
        kind: &'static str,
        parts: impl FnOnce() -> Result<Parts, SpecError>,
    ) -> Result<Medium, SpecError> {
        if let Some(t) = self.object_type.filter(|t| *t != "medium") {
            return err("type", format!("expected \"medium\", got \"{t}\""));
        }
        let Parts {
            domain,
            bound,
            metric,
            transform,
        } = parts()?;
        let method = self.method.unwrap_or(if transform.is_some() {
            Method::TransformedSdf
        } else {
            Method::Geodesic
        });
        if method == Method::TransformedSdf && transform.is_none() {
            return err(
                "method",
                format!(
                    "transformed-sdf needs a transform; medium {kind} has only a metric (use \"geodesic\")"
                ),
            );
        }
        // the options of the other method
        let (other, unused): (&str, [(&str, bool); 4]) = match method {
            Method::Geodesic => (
                "geodesic",
                [
                    ("min_step", self.march.min_step.is_some()),
                    ("norm", self.march.norm.is_some()),
                    ("second_order", self.march.second_order.is_some()),
                    ("", false),
                ],
            ),
            Method::TransformedSdf => (
                "transformed-sdf",
                [
                    ("integrator", self.integrator.is_some()),
                    ("atol", self.atol.is_some()),
                    ("step", self.step.is_some()),
                    ("max_drift", self.max_drift.is_some()),
                ],
            ),
        };
        if let Some((key, _)) = unused.iter().find(|(_, present)| *present) {
            return err(key, format!("not used with method = \"{other}\""));
        }

        // size for default steps
        let size = bound;
        let integrator = match self.integrator.unwrap_or(StepperKind::Dopri5) {
            StepperKind::Rk4 => {
                for (k, v) in [("tolerance", self.tolerance), ("atol", self.atol)] {
                    if v.is_some() {
                        return err(k, "only used with integrator = \"dopri5\"");
                    }
                }
                Stepper::Rk4 {
                    step: positive("step", self.step, Some(size * 1e-3))?,
                }
            }
            StepperKind::Dopri5 => {
                if self.step.is_some() {
                    return err("step", "only used with integrator = \"rk4\"");
                }
                let rtol = positive("tolerance", self.tolerance, Some(1e-9))?;
                Stepper::Dopri5 {
                    rtol,
                    atol: positive("atol", self.atol, Some(rtol * size))?,
                    max_step: positive("max_step", self.max_step, Some(size * 0.25))?,
                }
            }
        };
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
            norm: match self.march.norm.unwrap_or(NormKind::Frobenius) {
                NormKind::Frobenius => JacobianNorm::Frobenius,
                NormKind::L1Linf => JacobianNorm::L1Linf,
                NormKind::Spectral => JacobianNorm::Spectral,
            },
            second_order: self.march.second_order.unwrap_or(false),
            min_step: positive("min_step", self.march.min_step, Some(size * 1e-4))?,
            max_step: positive("max_step", self.max_step, Some(size * 0.1))?,
            tolerance: positive("tolerance", self.tolerance, Some(1e-13))? * size,
            max_steps,
            record_path: false,
            chord_tolerance: 1e-3 * size,
        };

        let mut m = Medium::new(kind, domain, bound, metric, transform, method);
        if let Some(name) = self.name {
            m.name = name.to_string();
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

/// A 7×7×7 grid over the cube of half-width 0.97 r.
fn sample_points(r: f64) -> impl Iterator<Item = DVec3> {
    (0..343).map(move |n| {
        let (i, j, k) = (n % 7, (n / 7) % 7, n / 49);
        (DVec3::new(i as f64, j as f64, k as f64) / 3.0 - 1.0) * r * 0.97
    })
}

/// 256 seeded random points in the cube of half-width r (SplitMix64 with a fixed seed, so a
/// scene is refused the same way every time).
fn random_points(r: f64) -> impl Iterator<Item = DVec3> {
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    let mut unit = move || {
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    (0..256).map(move |_| DVec3::new(unit(), unit(), unit()) * r)
}

/// The points where a medium's expressions are checked: the grid of [`sample_points`], then
/// [`random_points`] (flagged `true`). Values are checked everywhere; derivatives only at the
/// random points, which miss the sets of measure zero where a derivative may legitimately
/// fail (`r` at the origin, `hypot(x, y)` on the z axis) and no ray goes.
fn check_points(r: f64) -> impl Iterator<Item = (DVec3, bool)> {
    sample_points(r)
        .map(|p| (p, false))
        .chain(random_points(r).map(|p| (p, true)))
}

/// Runs `check` at the [`check_points`] inside Ω, stopping at the first failure.
fn sample(
    domain: &Sdf,
    r: f64,
    check: impl FnMut(DVec3, bool) -> Result<(), SpecError>,
) -> Result<(), SpecError> {
    let mut check = check;
    check_points(r)
        .filter(|(p, _)| domain.eval(*p) < 0.0)
        .try_for_each(|(p, random)| check(p, random))
}

/// The value of the expression of `key` at `p`, failing unless it (and, if `derivatives`,
/// its gradient and Hessian) is finite.
fn finite(key: &str, e: &Expr, p: DVec3, derivatives: bool) -> Result<f64, SpecError> {
    let (v, ok) = if derivatives {
        let (v, g, h) = e.eval_hessian(p);
        (v, v.is_finite() && g.is_finite() && h.is_finite())
    } else {
        let v = e.eval(p);
        (v, v.is_finite())
    };
    if ok {
        return Ok(v);
    }
    let what = if v.is_finite() {
        "its derivative"
    } else {
        "value"
    };
    err(
        key,
        format!("not finite at {} ({what}; value {v})", Point(p)),
    )
}

/// Checks that Φ⁻¹ and Φ are finite, Φ(Φ⁻¹(x)) = x and D(Φ⁻¹) is nonsingular at the
/// [`check_points`] of Ω.
fn check_inverse(t: &ExprTransform, domain: &Sdf, r: f64) -> Result<(), SpecError> {
    sample(domain, r, |p, random| {
        let mut xv = DVec3::ZERO;
        for (i, e) in t.phi_inverse.iter().enumerate() {
            xv[i] = finite(&format!("phi_inverse[{i}]"), e, p, random)?;
        }
        for (i, e) in t.phi.iter().enumerate() {
            finite(&format!("phi[{i}]"), e, xv, random)?;
        }
        let back = t.forward(xv);
        if !((back - p).length() <= 1e-8 * r) {
            return err(
                "phi_inverse",
                format!(
                    "is not the inverse of phi at {}: phi(phi_inverse(x)) = {}",
                    Point(p),
                    Point(back)
                ),
            );
        }
        if crate::transform::is_singular(&t.inverse_jacobian(p)) {
            return err(
                "phi_inverse",
                format!("Jacobian is singular at {}", Point(p)),
            );
        }
        Ok(())
    })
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
        // a key of another kind is unknown to this one, and the message lists this kind's keys
        let e = toml::from_str::<Scene>("[[objects]]\nmedium = \"luneburg\"\ninner_radius = 1\n")
            .err()
            .unwrap()
            .to_string();
        assert!(
            e.contains("unknown field `inner_radius`, expected one of `type`, `medium`, `name`")
                && e.ends_with("`max_drift`, `radius`\n"),
            "{e}"
        );
        // marching options belong to the kinds with a transform only
        let e = toml::from_str::<Scene>("[[objects]]\nmedium = \"eaton\"\nnorm = \"spectral\"\n")
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("unknown field `norm`"), "{e}");
        let e = toml::from_str::<Scene>("[[objects]]\nmedium = \"luneberg\"\n")
            .err()
            .unwrap()
            .to_string();
        assert!(
            e.contains(
                "unknown variant `luneberg`, expected one of `pendry-cloak`, `smooth-cloak`, \
                 `linear`, `luneburg`, `eaton`, `maxwell-fisheye`, `index`, `metric`, `transform`"
            ),
            "{e}"
        );
        let e = toml::from_str::<Scene>("[[objects]]\nradius = 1\n")
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("missing field `medium`"), "{e}");
        // an option of the other method names the key
        let s: MediumSpec = toml::from_str(
            "medium = \"pendry-cloak\"\ninner_radius = 0.5\nouter_radius = 1\nstep = 0.1",
        )
        .unwrap();
        assert_eq!(
            s.build().unwrap_err().to_string(),
            "step: not used with method = \"transformed-sdf\""
        );
        // a wrong type key
        let s: MediumSpec = toml::from_str("type = \"mesh\"\nmedium = \"eaton\"").unwrap();
        assert_eq!(
            s.build().unwrap_err().to_string(),
            "type: expected \"medium\", got \"mesh\""
        );
    }
}

#[cfg(test)]
mod sampling_tests {
    use super::*;
    use crate::test_util::named_point as point;
    use serde_json::json;

    /// The build error of a spec given as JSON.
    fn refused(v: serde_json::Value) -> SpecError {
        serde_json::from_value::<MediumSpec>(v)
            .unwrap()
            .build()
            .unwrap_err()
    }

    #[test]
    fn an_index_that_is_not_finite_or_not_positive_is_refused() {
        // (case, the message's start); the first grid point inside the unit ball is (0, 0, −0.97)
        for (n, want) in [
            ("1/0", "not finite at (0, 0, -0.97) (value; value inf)"),
            ("sqrt(-1)", "not finite at (0, 0, -0.97) (value; value NaN)"),
            ("-1.5", "must be positive (n = -1.5 at (0, 0, -0.97))"),
            ("0", "must be positive (n = 0 at (0, 0, -0.97))"),
            ("1e999", "not finite at (0, 0, -0.97) (value; value inf)"),
        ] {
            let e = refused(json!({"medium": "index", "n": n}));
            assert_eq!(e.key, "n", "{n}");
            assert!(e.message.starts_with(want), "{n}: {}", e.message);
        }
        // exp(1000 x) leaves [1e-6, 1e6] for |x| > ln(1e6)/1000 = 0.0138, long before it
        // underflows (x < −0.7451) or overflows (x > 0.7098); the grid meets a small value first
        let e = refused(json!({"medium": "index", "n": "exp(1000*x)"}));
        assert_eq!(e.key, "n");
        assert!(
            e.message.starts_with("must lie in [1e-6, 1e6] (n = 3.785"),
            "{e}"
        );
        assert!(point(&e.message).x < -0.0138, "{e}");
        let e = refused(json!({"medium": "index", "n": "1 + exp(1000*x)"}));
        assert!(e.message.starts_with("must lie in [1e-6, 1e6]"), "{e}");
        assert!(point(&e.message).x > 0.0138, "{e}");
        // Finite indices whose metric leaves the range (issue 21, class 22), and the edges.
        for n in ["1e200", "1e-200", "2e6", "1e-7"] {
            let e = refused(json!({"medium": "index", "n": n}));
            assert!(e.message.starts_with("must lie in [1e-6, 1e6]"), "{n}: {e}");
        }
        for n in ["1e6", "1e-6", "1.5"] {
            let ok: Result<MediumSpec, _> =
                serde_json::from_value(json!({"medium": "index", "n": n}));
            assert!(ok.is_ok_and(|m| m.build().is_ok()), "{n}");
        }
    }

    #[test]
    fn a_cloak_shell_of_a_few_ulps_is_refused() {
        for kind in ["pendry-cloak", "smooth-cloak"] {
            let e = refused(
                json!({"medium": kind, "inner_radius": 0.9999999999999999, "outer_radius": 1}),
            );
            assert_eq!(e.key, "inner_radius");
            assert!(
                e.message
                    .starts_with("leaves a shell 1.1102230246251565e-16 thick"),
                "{e}"
            );
            let ok: MediumSpec = serde_json::from_value(
                json!({"medium": kind, "inner_radius": 0.999, "outer_radius": 1}),
            )
            .unwrap();
            assert!(ok.build().is_ok());
        }
    }

    #[test]
    fn a_metric_that_is_not_finite_or_not_positive_definite_is_refused() {
        let metric = |xx: &str, xy: &str, yy: &str| json!({"medium": "metric", "xx": xx, "xy": xy, "xz": "0", "yy": yy, "yz": "0", "zz": "1"});
        // NaN in the half x < 0: named at the component's key
        let e = refused(metric("1", "0", "1 + sqrt(x)"));
        assert_eq!(e.key, "yy");
        assert!(
            e.message.contains("value NaN") && point(&e.message).x < 0.0,
            "{e}"
        );
        // not positive definite for x > 0.5 only
        let e = refused(metric("1 - 2*x", "0", "1"));
        assert_eq!(e.key, "xx");
        assert!(
            e.message.starts_with("the metric is not positive definite"),
            "{e}"
        );
        assert!(point(&e.message).x > 0.5, "{e}");
        // the constant metric xx = 1, xy = 2, yy = 1 (eigenvalues 3 and −1) written as strings;
        // zz has no default (all six components are required)
        let e = refused(metric("1", "2", "1"));
        assert_eq!(e.key, "xx");
        assert!(
            e.message.starts_with("the metric is not positive definite"),
            "{e}"
        );
        let e = refused(json!({"medium": "metric", "xx": "1", "xy": "2", "yy": "1"}));
        assert_eq!(e.to_string(), "xz: required (a number or an expression)");
        // the same as numbers goes through the constant metric
        let e = refused(
            json!({"medium": "metric", "xx": 1, "xy": 2, "xz": 0, "yy": 1, "yz": 0, "zz": 1}),
        );
        assert_eq!(
            e.to_string(),
            "xx: the constant metric is not positive definite"
        );
    }

    #[test]
    fn an_sdf_that_is_not_finite_is_refused() {
        for sdf in ["sqrt(x) - 0.5", "r - 0.8 + 0*sqrt(x)"] {
            let e = refused(json!({"medium": "index", "n": "1.5", "sdf": sdf}));
            assert_eq!(e.key, "sdf");
            assert!(e.message.contains("value NaN"), "{sdf}: {e}");
            assert!(point(&e.message).x < 0.0, "{sdf}: {e}");
        }
        // a distance with a kink on a line (a cylinder's axis) is accepted
        let ok: MediumSpec = serde_json::from_value(json!({"medium": "index", "n": "1.5",
            "sdf": "max(hypot(x, y) - 0.5, abs(z) - 0.5)"}))
        .unwrap();
        ok.build().unwrap();
    }

    #[test]
    fn a_transform_that_is_not_finite_is_refused() {
        let e = refused(json!({"medium": "transform", "phi": ["x", "y", "z"],
            "phi_inverse": ["x", "y + 0*ln(z)", "z"]}));
        assert_eq!(e.key, "phi_inverse[1]");
        assert!(point(&e.message).z <= 0.0, "{e}");
        let e = refused(
            json!({"medium": "transform", "phi": ["x", "y", "z + 0*sqrt(x)"],
            "phi_inverse": ["x", "y", "z"]}),
        );
        assert_eq!(e.key, "phi[2]");
    }

    #[test]
    fn sampling_checks_a_fixed_number_of_points() {
        // the spec's checks must not slow down loading: their cost is a fixed number of points
        // per medium (the 7³ grid and 256 random points), whatever the medium's size; the time
        // they take is a benchmark's business, not a test's
        for r in [1e-3, 1.0, 1e3] {
            assert_eq!(check_points(r).count(), 343 + 256);
            assert_eq!(check_points(r).filter(|(_, random)| *random).count(), 256);
        }
        let spec: MediumSpec = serde_json::from_value(json!({"medium": "transform",
            "phi": ["x + 0.3*sin(2*y)", "y", "z"], "phi_inverse": ["x - 0.3*sin(2*y)", "y", "z"],
            "sdf": "r - 1"}))
        .unwrap();
        let m = spec.build().unwrap();
        assert!(m.contains(DVec3::new(0.9, 0.0, 0.0)) && !m.contains(DVec3::new(1.1, 0.0, 0.0)));
    }

    #[test]
    fn an_sdf_far_under_the_distance_is_rescaled_to_it() {
        // `1e-9*(r - 0.4)` is a valid estimator (|f| ≤ distance): its Lipschitz constant 1e-9 is
        // divided out, so the domain's values are the distances of `r - 0.4` (to rounding)
        let build = |sdf: &str| {
            serde_json::from_value::<MediumSpec>(json!({"medium": "index", "n": "1.5",
                "radius": 1.0, "sdf": sdf}))
            .unwrap()
            .build()
            .unwrap()
        };
        let (under, exact) = (build("1e-9*(r - 0.4)"), build("r - 0.4"));
        assert!(matches!(under.domain, Sdf::Scaled { .. }));
        assert!(
            matches!(exact.domain, Sdf::Expr(_)),
            "an exact SDF is kept as given"
        );
        for p in [
            DVec3::ZERO,
            DVec3::new(0.3, 0.2, -0.1),
            DVec3::new(0.9, 0.0, 0.0),
        ] {
            let (u, e) = (under.domain.eval(p), exact.domain.eval(p));
            assert!((u - e).abs() <= 1e-12, "at {p}: {u} vs {e}");
        }
        // an estimator within a factor 2 of the distance is left alone
        assert!(matches!(build("0.6*(r - 0.4)").domain, Sdf::Expr(_)));
    }
}
