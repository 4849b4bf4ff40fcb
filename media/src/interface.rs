//! The generalized Snell's law and law of reflection at a metric discontinuity.
//!
//! \[Etter\] "Developing an Algorithm for Visualizing Metamaterials" (../shared/paper).
//! \[LP09\] Leonhardt & Philbin, Transformation optics and the geometry of light,
//!        Progress in Optics 53 (2009).
//!
//! Directions ω are ray directions (vectors); `p = G ω / ‖ω‖_G` is the covector.
//! [Etter, Eq. 21]: the tangential part of p is continuous across the interface,
//! so p_o = p_t + β n. Two solvers:
//! - [`refract`]: the closed form, p_oᵀ G_o⁻¹ p_o = 1, keeping the root whose ray
//!   direction G_o⁻¹ p_o points out of the interface (the larger β; docs/design.md §3);
//!   no real root → total internal reflection.
//! - [`refract_paper`]: the paper's construction [Etter, Eq. 24–31] (Cholesky
//!   G_o = LᵀL, γ′ = γ/|Lu|, δ′ = δ/|Lv|, rotation Q, spherical law of cosines,
//!   two candidates, keep the one with ω·n > 0).
//!
//! Reflection [Etter, Eq. 23] keeps the tangential covector and takes the other
//! root of the same metric's quadratic (eq. 23 as printed assumes ω_o points
//! toward the interface, as in eq. 20). Returned directions have ‖ω‖_G = 1 in
//! the metric of the side they travel in.
//!
//! ```
//! use metarender_media::interface::{refract, Interaction};
//! use glam::{DMat3, DVec3};
//! // from air into glass (n = 1.5) at 30° incidence: Snell's law
//! let (s, c) = 30f64.to_radians().sin_cos();
//! let w = DVec3::new(s, 0.0, c);
//! let glass = DMat3::from_diagonal(DVec3::splat(2.25));
//! let Interaction::Transmitted(t) = refract(&DMat3::IDENTITY, &glass, DVec3::Z, w).unwrap()
//! else { panic!() };
//! let t = t.normalize();
//! assert!((t.x - s / 1.5).abs() < 1e-12);
//! ```

use crate::error::{MediaError, Point, Result};
use glam::{DMat3, DVec3};

/// What happens at an interface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Interaction {
    /// The ray crosses; its new direction (G_o-unit).
    Transmitted(DVec3),
    /// Total internal reflection; the reflected direction (G_i-unit).
    Reflected(DVec3),
}

impl Interaction {
    /// The outgoing direction, whichever case.
    pub fn direction(&self) -> DVec3 {
        match *self {
            Interaction::Transmitted(d) | Interaction::Reflected(d) => d,
        }
    }
}

/// The lower Cholesky factor C of a symmetric positive definite G = C Cᵀ, or `None`.
pub fn cholesky(g: &DMat3) -> Option<DMat3> {
    let a = |i: usize, j: usize| crate::transform::at(g, i, j);
    let l00 = a(0, 0);
    if !(l00 > 0.0) {
        return None;
    }
    let l00 = l00.sqrt();
    let l10 = a(1, 0) / l00;
    let l20 = a(2, 0) / l00;
    let d1 = a(1, 1) - l10 * l10;
    if !(d1 > 0.0) {
        return None;
    }
    let l11 = d1.sqrt();
    let l21 = (a(2, 1) - l20 * l10) / l11;
    let d2 = a(2, 2) - l20 * l20 - l21 * l21;
    if !(d2 > 0.0) || !d2.is_finite() {
        return None;
    }
    let l22 = d2.sqrt();
    Some(DMat3::from_cols(
        DVec3::new(l00, l10, l20),
        DVec3::new(0.0, l11, l21),
        DVec3::new(0.0, 0.0, l22),
    ))
}

/// Solves L Lᵀ x = b for the Cholesky factor L of [`cholesky`] (forward, then back
/// substitution): G⁻¹ b without forming G⁻¹.
pub fn cholesky_solve(l: &DMat3, b: DVec3) -> DVec3 {
    let a = |i: usize, j: usize| crate::transform::at(l, i, j);
    // L y = b
    let y0 = b.x / a(0, 0);
    let y1 = (b.y - a(1, 0) * y0) / a(1, 1);
    let y2 = (b.z - a(2, 0) * y0 - a(2, 1) * y1) / a(2, 2);
    // Lᵀ x = y
    let x2 = y2 / a(2, 2);
    let x1 = (y1 - a(2, 1) * x2) / a(1, 1);
    let x0 = (y0 - a(1, 0) * x1 - a(2, 0) * x2) / a(0, 0);
    DVec3::new(x0, x1, x2)
}

/// G⁻¹ after checking that G is positive definite (error names `at`).
pub fn checked_inverse(g: &DMat3, at: DVec3) -> Result<DMat3> {
    // The metric outside every medium: nothing to factor (the same result, exactly).
    if *g == DMat3::IDENTITY {
        return Ok(DMat3::IDENTITY);
    }
    if cholesky(g).is_none() {
        return Err(MediaError::NotPositiveDefinite { point: Point(at) });
    }
    Ok(g.inverse())
}

/// The covector p = G ω / ‖ω‖_G of a ray direction.
pub fn covector(g: &DMat3, omega: DVec3) -> DVec3 {
    let gw = *g * omega;
    gw / omega.dot(gw).sqrt()
}

/// Roots β of (p_t + β n)ᵀ H (p_t + β n) = 1 as (smaller, larger), or `None`.
fn beta_roots(h: &DMat3, n: DVec3, p_t: DVec3) -> Option<(f64, f64)> {
    let hn = *h * n;
    let a = n.dot(hn);
    let b = hn.dot(p_t);
    let c = p_t.dot(*h * p_t) - 1.0;
    let disc = b * b - a * c;
    if disc < 0.0 {
        return None;
    }
    let s = disc.sqrt();
    Some(((-b - s) / a, (-b + s) / a))
}

/// Refraction from metric `g_i` into `g_o` across a surface with unit normal `n`
/// pointing into the `o` side, closed-form covector solution (see the module doc).
///
/// # Errors
/// A metric that is not positive definite, or a zero direction.
pub fn refract(g_i: &DMat3, g_o: &DMat3, n: DVec3, omega_i: DVec3) -> Result<Interaction> {
    debug_assert!(n.is_normalized());
    if omega_i.length_squared() == 0.0 {
        return Err(MediaError::ZeroDirection);
    }
    let here = DVec3::ZERO;
    if *g_i != DMat3::IDENTITY && cholesky(g_i).is_none() {
        return Err(MediaError::NotPositiveDefinite { point: Point(here) });
    }
    let h_o = checked_inverse(g_o, here)?;
    let p_i = covector(g_i, omega_i);
    // [Etter, Eq. 21]: the tangential part of p is continuous across the interface
    let p_t = p_i - n * p_i.dot(n);
    match beta_roots(&h_o, n, p_t) {
        // the ray direction H p points out of the interface for the larger root
        Some((_, beta)) => Ok(Interaction::Transmitted(h_o * (p_t + n * beta))),
        // handle total internal reflection
        None => Ok(Interaction::Reflected(reflect(g_i, n, omega_i)?)),
    }
}

/// Reflection in metric `g` off a surface with unit normal `n` (pointing away from
/// the side the ray travels in) [Etter, Eq. 23]: same tangential covector, the other
/// root of the quadratic.
///
/// # Errors
/// A metric that is not positive definite, or a zero direction.
pub fn reflect(g: &DMat3, n: DVec3, omega_i: DVec3) -> Result<DVec3> {
    if omega_i.length_squared() == 0.0 {
        return Err(MediaError::ZeroDirection);
    }
    let h = checked_inverse(g, DVec3::ZERO)?;
    let p_i = covector(g, omega_i);
    let p_t = p_i - n * p_i.dot(n);
    // invariant: p_i itself solves the quadratic, so the roots are real (clamp rounding)
    let hn = h * n;
    let a = n.dot(hn);
    let b = hn.dot(p_t);
    let c = p_t.dot(h * p_t) - 1.0;
    let s = (b * b - a * c).max(0.0).sqrt();
    let beta = (-b - s) / a;
    Ok(h * (p_t + n * beta))
}

/// A unit vector orthogonal to the unit vector `n`.
fn any_orthonormal(n: DVec3) -> DVec3 {
    let a = if n.x.abs() < 0.9 { DVec3::X } else { DVec3::Y };
    (a - n * a.dot(n)).normalize()
}

/// The two candidates of [Etter, Eq. 31] for a G-unit ω with given u-, v-covector
/// components γ, δ, or `None` when eq. 28/30 have no real solution.
fn paper_candidates(g: &DMat3, u: DVec3, v: DVec3, gamma: f64, delta: f64) -> Option<[DVec3; 2]> {
    // [Etter, Eq. 26]: G = LᵀL with L upper triangular (the transpose of the lower factor)
    let l = cholesky(g)?.transpose();
    let (lu, lv) = (l * u, l * v);
    // [Etter, Eq. 27]: normalize Lu and Lv; γ′ = γ/|Lu|, δ′ = δ/|Lv|
    let (ut, vt) = (lu.normalize(), lv.normalize());
    let gamma_p = gamma / lu.length();
    let delta_p = delta / lv.length();
    // [Etter, Eq. 28]: cos θ = γ′
    if gamma_p.abs() > 1.0 {
        return None;
    }
    let cos_theta = gamma_p;
    let sin_theta = (1.0 - cos_theta * cos_theta).max(0.0).sqrt();
    // [Etter, Eq. 29]: cos ψ_uv = ũ·ṽ
    let cos_psi_uv = ut.dot(vt);
    let sin_psi_uv = (1.0 - cos_psi_uv * cos_psi_uv).max(0.0).sqrt();
    // Q maps ũ to z and ṽ into the xz-plane; (e_x, e_y, e_z) are the preimages of x, y, z
    let e_z = ut;
    let e_x = (vt - ut * cos_psi_uv) / sin_psi_uv;
    let e_y = e_z.cross(e_x);
    // [Etter, Eq. 30]: the spherical law of cosines gives the azimuth φ
    let (cos_phi, sin_phi) = if sin_theta < 1e-15 {
        (1.0, 0.0) // θ = 0: the azimuth is irrelevant
    } else {
        let c = (delta_p - gamma_p * cos_psi_uv) / (sin_theta * sin_psi_uv);
        if c.abs() > 1.0 + 1e-12 {
            return None;
        }
        let c = c.clamp(-1.0, 1.0);
        (c, (1.0 - c * c).sqrt())
    };
    // [Etter, Eq. 31]: QLω = (sin θ cos φ, ± sin θ sin φ, cos θ); undo Q, then L
    let l_inv = l.inverse();
    let w = |sign: f64| {
        l_inv * (e_x * (sin_theta * cos_phi) + e_y * (sign * sin_theta * sin_phi) + e_z * cos_theta)
    };
    Some([w(1.0), w(-1.0)])
}

/// A tangent basis (u, v) with u along the tangential part of ω (or arbitrary at normal incidence).
fn tangent_basis(n: DVec3, omega: DVec3) -> (DVec3, DVec3) {
    let w_t = omega - n * omega.dot(n);
    let u = if w_t.length() > 1e-12 * omega.length() {
        w_t.normalize()
    } else {
        any_orthonormal(n)
    };
    (u, n.cross(u))
}

/// Refraction by the paper's construction [Etter, Eq. 24–31]; same contract as [`refract`].
///
/// # Errors
/// A metric that is not positive definite, or a zero direction.
pub fn refract_paper(g_i: &DMat3, g_o: &DMat3, n: DVec3, omega_i: DVec3) -> Result<Interaction> {
    if omega_i.length_squared() == 0.0 {
        return Err(MediaError::ZeroDirection);
    }
    if cholesky(g_i).is_none() || cholesky(g_o).is_none() {
        return Err(MediaError::NotPositiveDefinite {
            point: Point(DVec3::ZERO),
        });
    }
    let (u, v) = tangent_basis(n, omega_i);
    // [Etter, Eq. 24–25]: γ = uᵀG_iω_i/‖ω_i‖, δ = vᵀG_iω_i/‖ω_i‖
    let p_i = covector(g_i, omega_i);
    let (gamma, delta) = (p_i.dot(u), p_i.dot(v));
    // take the candidate with positive dot product with the outgoing normal
    let out = paper_candidates(g_o, u, v, gamma, delta)
        .and_then(|c| c.into_iter().find(|w| w.dot(n) > 0.0));
    match out {
        Some(w) => Ok(Interaction::Transmitted(w)),
        // neither points out: total internal reflection, [Etter, Eq. 23] in G_i
        None => {
            let back = paper_candidates(g_i, u, v, gamma, delta)
                .and_then(|c| c.into_iter().find(|w| w.dot(n) < 0.0));
            // invariant: ω_i/‖ω_i‖ is one solution with ω·n > 0, so the other exists;
            // fall back to the closed form if rounding lost it
            match back {
                Some(w) => Ok(Interaction::Reflected(w)),
                None => Ok(Interaction::Reflected(reflect(g_i, n, omega_i)?)),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn iso(n: f64) -> DMat3 {
        DMat3::from_diagonal(DVec3::splat(n * n))
    }

    #[test]
    fn snell_reduction_and_critical_angle() {
        // oracle 1: g = n²I both sides → n_i sin θ_i = n_o sin θ_t (tolerance 1e-12)
        let (ni, no) = (1.5f64, 1.0f64);
        let crit = (no / ni).asin();
        for k in 0..200 {
            let th = (k as f64 + 0.5) / 200.0 * std::f64::consts::FRAC_PI_2;
            let w = DVec3::new(th.sin(), 0.0, th.cos());
            for f in [refract, refract_paper] {
                let r = f(&iso(ni), &iso(no), DVec3::Z, w).unwrap();
                if th < crit - 1e-9 {
                    let Interaction::Transmitted(t) = r else {
                        panic!("expected transmission at {th}")
                    };
                    assert_close!(t.length() * no, 1.0, 1e-12); // G-unit
                    let t = t.normalize();
                    assert_close!(no * t.x, ni * th.sin(), 1e-12);
                    assert!(t.z > 0.0);
                } else if th > crit + 1e-9 {
                    let Interaction::Reflected(rr) = r else {
                        panic!("expected TIR at {th}")
                    };
                    assert_close!(rr.normalize(), DVec3::new(th.sin(), 0.0, -th.cos()), 1e-12);
                }
            }
        }
    }

    #[test]
    fn linear_map_law() {
        // oracle 7: Φ = M = I + u nᵀ beyond the plane n·x = 0 sends d to M d (1e-12)
        let mut rnd = crate::test_util::uniform(12345);
        for _ in 0..2000 {
            let n = DVec3::new(rnd(), rnd(), rnd()).normalize();
            let u = DVec3::new(rnd(), rnd(), rnd()) * 0.9;
            if 1.0 + u.dot(n) < 0.1 {
                continue;
            }
            let m = DMat3::IDENTITY + crate::transform::outer(u, n);
            let mi = m.inverse();
            let g = mi.transpose() * mi;
            let mut d = DVec3::new(rnd(), rnd(), rnd()).normalize();
            if d.dot(n) < 0.0 {
                d = -d;
            }
            if d.dot(n) < 1e-3 {
                continue;
            }
            for f in [refract, refract_paper] {
                let Interaction::Transmitted(t) = f(&DMat3::IDENTITY, &g, n, d).unwrap() else {
                    panic!("linear law never reflects")
                };
                assert_close!(t, m * d, 1e-9);
            }
        }
    }

    /// A random symmetric positive definite matrix with condition number ≤ ~100.
    fn spd(a: [f64; 9], lam: [f64; 3]) -> DMat3 {
        let m = DMat3::from_cols_array(&a) + DMat3::IDENTITY * 0.05;
        let q = {
            // Gram–Schmidt on the columns (fallback to I if degenerate)
            let c0 = m.x_axis.normalize_or(DVec3::X);
            let c1 = (m.y_axis - c0 * c0.dot(m.y_axis)).normalize_or(c0.any_orthonormal_vector());
            DMat3::from_cols(c0, c1, c0.cross(c1))
        };
        q * DMat3::from_diagonal(DVec3::from_array(lam)) * q.transpose()
    }

    fn arb_spd() -> impl Strategy<Value = DMat3> {
        (
            prop::array::uniform9(-1.0f64..1.0),
            prop::array::uniform3(0.1f64..10.0),
        )
            .prop_map(|(a, l)| spd(a, l))
    }

    fn arb_unit() -> impl Strategy<Value = DVec3> {
        prop::array::uniform3(-1.0f64..1.0)
            .prop_filter("nonzero", |a| DVec3::from_array(*a).length() > 0.1)
            .prop_map(|a| DVec3::from_array(a).normalize())
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(4000))]
        #[test]
        fn interface_law_properties(g_i in arb_spd(), g_o in arb_spd(), n in arb_unit(), w in arb_unit()) {
            // the ray must cross toward +n: flip it onto that side
            let w = if w.dot(n) < 0.0 { -w } else { w };
            prop_assume!(w.dot(n) > 1e-3);
            let p_i = covector(&g_i, w);
            let (u, v) = tangent_basis(n, w);
            let a = refract(&g_i, &g_o, n, w).unwrap();
            let b = refract_paper(&g_i, &g_o, n, w).unwrap();
            let (d, g) = match a {
                Interaction::Transmitted(d) => {
                    prop_assert!(matches!(b, Interaction::Transmitted(_)), "paper: {b:?} closed: {a:?}");
                    prop_assert!(d.dot(n) > 0.0, "transmitted must leave on the far side");
                    (d, g_o)
                }
                Interaction::Reflected(d) => {
                    prop_assert!(matches!(b, Interaction::Reflected(_)), "paper: {b:?} closed: {a:?}");
                    prop_assert!(d.dot(n) < 0.0, "reflected must return to the near side");
                    (d, g_i)
                }
            };
            // the two solvers agree (1e-8 relative)
            let diff = (d - b.direction()).length() / d.length();
            prop_assert!(diff < 1e-8, "closed {d} paper {} diff {diff:e}", b.direction());
            // G-unit and the tangential covector is conserved (1e-9)
            prop_assert!((d.dot(g * d) - 1.0).abs() < 1e-9);
            let p_o = covector(&g, d);
            prop_assert!((p_o.dot(u) - p_i.dot(u)).abs() < 1e-9 * (1.0 + p_i.length()));
            prop_assert!((p_o.dot(v) - p_i.dot(v)).abs() < 1e-9 * (1.0 + p_i.length()));
        }
    }

    #[test]
    fn reflection_isotropic_is_mirror() {
        let w = DVec3::new(0.6, 0.0, 0.8);
        let r = reflect(&iso(1.3), DVec3::Z, w).unwrap();
        assert_close!(r.normalize(), DVec3::new(0.6, 0.0, -0.8), 1e-14);
        assert_close!(r.length() * 1.3, 1.0, 1e-14);
    }

    #[test]
    fn not_positive_definite_is_an_error() {
        let bad = DMat3::from_diagonal(DVec3::new(1.0, -1.0, 1.0));
        assert!(refract(&DMat3::IDENTITY, &bad, DVec3::Z, DVec3::Z).is_err());
        assert!(refract_paper(&DMat3::IDENTITY, &bad, DVec3::Z, DVec3::Z).is_err());
    }
}
