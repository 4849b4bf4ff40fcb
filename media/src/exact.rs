//! Closed-form crossings of the built-in media, for rays that meet no surface inside Ω.
//!
//! \[Etter\] "Developing an Algorithm for Visualizing Metamaterials" (../shared/paper).
//! \[Lun64\] R. K. Luneburg, Mathematical Theory of Optics (1964), §28–29 (the lens
//!         n² = 2 − r²: rays are ellipses centred on the lens centre).
//! \[BW99\] Born & Wolf, Principles of Optics, 7th ed. (1999), §4.2.2 (Maxwell's fish-eye
//!         n = n₀/(1 + r²/R²): rays are circles, and every ray through a point P passes
//!         through its conjugate point P* = −R²P/|P|²).
//!
//! Each function takes the state just inside ∂Ω after the entry law (local coordinates,
//! `w` the medium's velocity) and returns the state where the path reaches ∂Ω again,
//! exactly what [`crate::march`] or [`crate::geodesic`] would return up to their
//! tolerances: the general algorithms stay the reference, and `None` (a degenerate case)
//! sends the caller back to them. The renderer uses these when no surface overlaps the
//! medium; `metarender trace` always runs the general algorithms.
//!
//! ```
//! use metarender_media::exact::luneburg;
//! use metarender_media::metric::Luneburg;
//! use glam::DVec3;
//! let b = 0.5f64;
//! let x0 = DVec3::new(-(1.0 - b * b).sqrt(), b, 0.0);
//! let (x, w) = luneburg(&Luneburg { radius: 1.0 }, x0, DVec3::X).unwrap();
//! assert!((x - DVec3::X).length() < 1e-12); // the focus
//! assert!((w.normalize() + x0).length() < 1e-12); // leaving along −x₀ (docs/design.md §4.4)
//! ```

use glam::{DMat3, DVec2, DVec3};

use crate::metric::{IndexField, Luneburg, MaxwellFishEye};
use crate::transform::{Builtin, Transform};

/// The larger root s of |p + s q| = r, if the line meets the sphere.
fn far_root(p: DVec3, q: DVec3, r: f64) -> Option<f64> {
    let (a, b, c) = (q.length_squared(), p.dot(q), p.length_squared() - r * r);
    let disc = b * b - a * c;
    (disc >= 0.0 && a > 0.0).then(|| (-b + disc.sqrt()) / a)
}

/// The virtual-space exit of a transformation medium whose virtual domain Φ⁻¹(Ω) is the
/// ellipsoid |M x′| ≤ r (the cloak: the ball r′ ≤ R2, M = I; `linear`: Φ⁻¹(ball) with
/// M = A⁻¹): the virtual ray x′₀ + s ω̂′ is straight [Etter, Eq. 13], so the exit is a
/// line–ellipsoid intersection. Returns the physical exit point Φ(x′_o) and direction
/// DΦ(x′_o) ω̂′ [Etter, Eq. 14], as [`crate::march::march`] does.
///
/// `builtin` is the transform, `r` the radius of the domain (the cloak's R2, the linear
/// medium's ball); `xv`, `wv` the virtual start and direction ([Etter, Eq. 13]).
pub fn transformation(builtin: &Builtin, r: f64, xv: DVec3, wv: DVec3) -> Option<(DVec3, DVec3)> {
    let wv = wv.try_normalize()?;
    let m = match builtin {
        Builtin::Cloak(_) => DMat3::IDENTITY,
        Builtin::Linear(l) => l.a_inv,
    };
    let s = far_root(m * xv, m * wv, r)?;
    if !(s > 0.0) {
        return None;
    }
    let (x, j) = match builtin {
        Builtin::Cloak(c) => c.forward_jacobian(xv + wv * s),
        Builtin::Linear(l) => l.forward_jacobian(xv + wv * s),
    };
    Some((x, j * wv))
}

/// The crossing of a medium that rays outside it cannot see: a transformation medium whose Φ
/// is continuous and the identity on ∂Ω (both radial cloaks: ρ(R2) = R2), under the physical
/// interface law (or under none where the metric is I on ∂Ω, as the smooth cloak's is).
/// Refraction in gives ω′ = ω exactly (the tangential covector is continuous and DΦ is the
/// identity on the tangent plane of ∂Ω), so the virtual ray [Etter, Eq. 13] is the incoming
/// line itself; it leaves the virtual ball r′ ≤ r where that line does, where Φ and the exit
/// law [Etter, Eq. 14, 21] map it back onto itself (docs/design.md §3: the cloak is perfectly
/// invisible in ray optics).
///
/// Returns the exit point of the line x + s d (x on the sphere of radius `r`, d pointing in);
/// `None` when the line does not go on into the ball (it misses it or only touches it).
pub fn see_through(r: f64, x: DVec3, d: DVec3) -> Option<DVec3> {
    let s = far_root(x, d, r)?;
    (s > 0.0).then(|| x + d * s)
}

/// The Luneburg lens n² = 2 − |x|²/R² ([`Luneburg`]). With dx/dσ = p, dp/dσ = ½∇n² = −x/R²
/// (the ray equations of the Hamiltonian ½(|p|² − n²), \[Lun64, §28\]) the path is the
/// ellipse x(τ) = x₀ cos τ + R p₀ sin τ, τ = σ/R, p₀ = n(x₀) ŵ. It meets |x| = R where
/// |x(τ)|² − R² = a cos 2τ + c sin 2τ = 0 with a = (|x₀|² − R²n₀²)/2, c = R x₀·p₀ (using
/// |x₀|² + R²n₀² = 2R²); the exit is the first upward zero, 2τ = −atan2(a, c) mod 2π. From
/// the rim (a = 0, c < 0) that is τ = π/2: x = R ŵ, the far pole (docs/design.md §4.4).
///
/// Returns the exit point and the velocity there, scaled to the same g(v, v) as `w`.
pub fn luneburg(lens: &Luneburg, x0: DVec3, w: DVec3) -> Option<(DVec3, DVec3)> {
    let r = lens.radius;
    let n0 = lens.n(x0);
    let p0 = w.try_normalize()? * n0;
    let a = 0.5 * (x0.length_squared() - r * r * n0 * n0);
    let c = r * x0.dot(p0);
    let tau = 0.5 * (-a.atan2(c)).rem_euclid(std::f64::consts::TAU);
    if !(tau > 0.0) {
        return None;
    }
    let (sin, cos) = tau.sin_cos();
    let x = x0 * cos + p0 * (r * sin);
    let v = p0 * (r * cos) - x0 * sin;
    Some((x, same_speed(lens, x0, w, x, v)?))
}

/// Maxwell's fish-eye n = 2/(1 + |x|²/R²) ([`MaxwellFishEye`]). The path from x₀ is the
/// circle through x₀ and its conjugate point x₀* = −R²x₀/|x₀|², tangent to ŵ at x₀, in the
/// plane of x₀ and ŵ \[BW99, §4.2.2\]. Such a circle cuts the sphere |x| = R in two antipodal
/// points E = ±R ĉ^⊥ (ĉ the circle's centre direction; the radical line of the two circles
/// passes through the origin); the exit is the one where the path crosses outwards. From
/// the rim it is −x₀, leaving along 2(ŵ·x̂₀)x̂₀ − ŵ (docs/design.md §4.6).
///
/// Returns the exit point and the velocity there, scaled to the same g(v, v) as `w`;
/// `None` for a path through the centre (a straight line, left to the integrator) or along
/// the rim.
pub fn fisheye(lens: &MaxwellFishEye, x0: DVec3, w: DVec3) -> Option<(DVec3, DVec3)> {
    let r = lens.radius;
    let wh = w.try_normalize()?;
    let p = x0.length();
    let e1 = x0.try_normalize()?;
    let perp = wh - e1 * wh.dot(e1);
    if perp.length() < 1e-9 {
        return None;
    }
    let e2 = perp.normalize();
    // in the plane's coordinates: x₀ = (p, 0), ŵ = (w1, w2) with w2 > 0
    let (w1, w2) = (wh.dot(e1), wh.dot(e2));
    // the centre lies on the bisector of x₀ and x₀* = (−R²/p, 0), and x₀ − c ⊥ ŵ
    let cx = 0.5 * (p - r * r / p);
    let c = DVec2::new(cx, -(cx - p) * w1 / w2);
    let cl = c.length();
    if !(cl > 1e-12 * r) {
        return None;
    }
    // the sense of travel around the circle, and the tangent there
    let sense = (DVec2::new(p, 0.0) - c)
        .perp_dot(DVec2::new(w1, w2))
        .signum();
    let tangent = |e: DVec2| ((e - c).perp() * sense).normalize();
    let e = DVec2::new(-c.y, c.x) * (r / cl);
    let e = if tangent(e).dot(e) > 0.0 { e } else { -e };
    let t = tangent(e);
    let x = e1 * e.x + e2 * e.y;
    let v = e1 * t.x + e2 * t.y;
    Some((x, same_speed(lens, x0, w, x, v)?))
}

/// `v` rescaled so that g(v, v) at `x` equals g(w, w) at `x0` (the geodesic invariant, as the
/// integrator's velocity keeps it) for the isotropic metric n²I.
fn same_speed(lens: &dyn IndexField, x0: DVec3, w: DVec3, x: DVec3, v: DVec3) -> Option<DVec3> {
    let v = v.try_normalize()? * (lens.n(x0) * w.length() / lens.n(x));
    v.is_finite().then_some(v)
}
