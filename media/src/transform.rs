//! Coordinate transforms Φ: virtual (Euclidean preimage) space → physical space.
//!
//! \[Etter\] "Developing an Algorithm for Visualizing Metamaterials" (../shared/paper).
//! \[Pendry06\] Pendry, Schurig & Smith, Controlling electromagnetic fields, Science 312 (2006).
//!
//! A [`Transform`] supplies Φ, Φ⁻¹, their Jacobians DΦ, DΦ⁻¹ and their second
//! derivatives; the physical metric it induces is the push-forward of the identity,
//! `g(x) = D(Φ⁻¹)ᵀ D(Φ⁻¹)` (docs/design.md §3; [Etter, Eq. 6–7] read with Φ the other way).
//!
//! Built-ins: the radial cloaks of [Etter, Eq. 32–35] ([`RadialCloak`], Pendry's
//! linear profile and a smooth one with r(0) = R1, r(R2) = R2, r′(R2) = 1), the
//! linear map of [Etter, Eq. 37] ([`Linear`]), an affine placement ([`Affine`]),
//! a nonlinear volume-preserving shear ([`SineShear`], for tests) and composition
//! ([`Compose`]).
//!
//! ```
//! use metarender_media::transform::{RadialCloak, Transform};
//! use glam::DVec3;
//! let cloak = RadialCloak::pendry(0.5, 1.0);
//! let x = cloak.forward(DVec3::new(0.5, 0.0, 0.0)); // virtual r′ = 0.5 → physical r = 0.75
//! assert!((x.x - 0.75).abs() < 1e-12);
//! assert!((cloak.inverse(x) - DVec3::new(0.5, 0.0, 0.0)).length() < 1e-12);
//! ```

use glam::{DMat3, DVec3};
use std::fmt::Debug;

/// Second derivatives of a map y(x): `h[i]` is the (symmetric) Hessian of the component yᵢ.
pub type Hessian = [DMat3; 3];

/// The zero Hessian (affine maps).
pub const ZERO_HESSIAN: Hessian = [DMat3::ZERO; 3];

/// A smooth bijection Φ from virtual to physical space with its derivatives.
pub trait Transform: Send + Sync + Debug {
    /// Φ(x′): a virtual point to its physical image.
    fn forward(&self, xv: DVec3) -> DVec3;
    /// Φ⁻¹(x): a physical point to its virtual preimage.
    fn inverse(&self, xp: DVec3) -> DVec3;
    /// DΦ at the virtual point x′ (columns are ∂Φ/∂x′ⱼ).
    fn jacobian(&self, xv: DVec3) -> DMat3;
    /// D(Φ⁻¹) at the physical point x.
    fn inverse_jacobian(&self, xp: DVec3) -> DMat3;
    /// D²Φ at the virtual point x′.
    fn hessian(&self, xv: DVec3) -> Hessian;
    /// D²(Φ⁻¹) at the physical point x.
    fn inverse_hessian(&self, xp: DVec3) -> Hessian;
    /// Φ(x′) and DΦ(x′) together (override when sharing work pays: the marcher needs both
    /// at every step).
    fn forward_jacobian(&self, xv: DVec3) -> (DVec3, DMat3) {
        (self.forward(xv), self.jacobian(xv))
    }
    /// Φ⁻¹(x), D(Φ⁻¹)(x) and D²(Φ⁻¹)(x) together (override when sharing work pays).
    fn inverse_all(&self, xp: DVec3) -> (DVec3, DMat3, Hessian) {
        (
            self.inverse(xp),
            self.inverse_jacobian(xp),
            self.inverse_hessian(xp),
        )
    }
    /// The built-in this transform is, if any: a medium dispatches its inner loops on it
    /// statically and takes its closed forms from it.
    fn builtin(&self) -> Option<Builtin> {
        None
    }
}

/// The built-in transforms, by value: a closed set for static dispatch (STYLE.md §2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Builtin {
    /// A radial cloak.
    Cloak(RadialCloak),
    /// A linear map.
    Linear(Linear),
}

/// Whether a Jacobian is numerically singular: |det J| ≤ 1e-14 ‖J‖_max³ (or not finite).
pub fn is_singular(j: &DMat3) -> bool {
    let scale = j.to_cols_array().iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let det = j.determinant();
    !(det.abs() > 1e-14 * scale * scale * scale) || !det.is_finite()
}

/// Entry (i, j) of a glam matrix (column-major storage).
#[inline]
pub(crate) fn at(m: &DMat3, i: usize, j: usize) -> f64 {
    m.col(j)[i]
}

/// The radial profile of a cloak: physical radius r = ρ(r′) of a virtual radius r′.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CloakProfile {
    /// Pendry's linear cloak [Etter, Eq. 34]: ρ(r′) = R1 + r′(R2 − R1)/R2.
    Pendry,
    /// A smooth cloak ρ(r′) = R1 + (R2 − R1)(r′/R2)ᵏ with k = R2/(R2 − R1), so that
    /// ρ(0) = R1, ρ(R2) = R2 and ρ′(R2) = 1 [Etter, fig. 5 caption]; the metric is
    /// then continuous (= I) across r = R2.
    Smooth,
}

/// A radial cloak Φ(x′) = ρ(|x′|) x′/|x′| mapping the ball r′ ≤ R2 onto the shell
/// R1 ≤ r ≤ R2 [Etter, Eq. 32–35].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RadialCloak {
    /// Inner (cavity) radius R1.
    pub r1: f64,
    /// Outer radius R2.
    pub r2: f64,
    /// The radial profile.
    pub profile: CloakProfile,
}

/// Smallest radius used in radial formulas (the origin is a removable or a true singularity).
const R_TINY: f64 = 1e-100;

/// Value, first and second derivative of a radial map y = s(r) x with s = ρ(r)/r,
/// given (ρ, ρ′, ρ″) at r = |x| [Etter, Eq. 33].
fn radial_eval(x: DVec3, (rho, d1, d2): (f64, f64, f64)) -> (DVec3, DMat3, Hessian) {
    let (y, j) = radial_jacobian(x, (rho, d1));
    let (r, xh) = radial_unit(x);
    let s = rho / r;
    let s1 = (d1 - s) / r;
    let s2 = (d2 - 2.0 * s1) / r;
    let mut h = ZERO_HESSIAN;
    for (i, hi) in h.iter_mut().enumerate() {
        let mut cols = [DVec3::ZERO; 3];
        for (k, col) in cols.iter_mut().enumerate() {
            let mut c = DVec3::ZERO;
            for jj in 0..3 {
                let dij = f64::from(u8::from(i == jj));
                let dik = f64::from(u8::from(i == k));
                let djk = f64::from(u8::from(jj == k));
                c[jj] = s1 * (xh[k] * dij + xh[jj] * dik)
                    + r * xh[i] * (s2 * xh[jj] * xh[k] + s1 * (djk - xh[jj] * xh[k]) / r);
            }
            *col = c;
        }
        *hi = DMat3::from_cols(cols[0], cols[1], cols[2]);
    }
    (y, j, h)
}

/// |x| (at least `R_TINY`) and x/|x| (x̂ = e₁ at the origin).
fn radial_unit(x: DVec3) -> (f64, DVec3) {
    let r = x.length();
    if r > R_TINY {
        (r, x / r)
    } else {
        (R_TINY, DVec3::X)
    }
}

/// Value and first derivative of a radial map y = s(r) x, s = ρ(r)/r, given (ρ, ρ′) at
/// r = |x| [Etter, Eq. 33]: what the marcher needs at each step (no Hessian).
fn radial_jacobian(x: DVec3, (rho, d1): (f64, f64)) -> (DVec3, DMat3) {
    let (r, xh) = radial_unit(x);
    let s = rho / r;
    // [Etter, Eq. 33]: DΦ = x ⊗ ∇α + α I with α = s; ∇α = s′ x̂
    let j = DMat3::from_diagonal(DVec3::splat(s)) + outer(xh, xh) * (d1 - s);
    (xh * rho, j)
}

/// The outer product a bᵀ.
#[inline]
pub fn outer(a: DVec3, b: DVec3) -> DMat3 {
    DMat3::from_cols(a * b.x, a * b.y, a * b.z)
}

impl RadialCloak {
    /// Pendry's linear cloak with cavity radius `r1` and outer radius `r2`.
    pub fn pendry(r1: f64, r2: f64) -> Self {
        RadialCloak {
            r1,
            r2,
            profile: CloakProfile::Pendry,
        }
    }

    /// The smooth cloak (metric continuous at R2) with radii `r1` < `r2`.
    pub fn smooth(r1: f64, r2: f64) -> Self {
        RadialCloak {
            r1,
            r2,
            profile: CloakProfile::Smooth,
        }
    }

    /// ρ(r′), ρ′(r′), ρ″(r′): physical radius of the virtual radius r′.
    pub fn rho(&self, rv: f64) -> (f64, f64, f64) {
        let (r1, r2) = (self.r1, self.r2);
        match self.profile {
            CloakProfile::Pendry => (r1 + rv * (r2 - r1) / r2, (r2 - r1) / r2, 0.0),
            CloakProfile::Smooth => {
                let k = r2 / (r2 - r1);
                let t = rv / r2;
                (
                    r1 + (r2 - r1) * t.powf(k),
                    t.powf(k - 1.0),
                    (k - 1.0) / r2 * t.powf(k - 2.0),
                )
            }
        }
    }

    /// q(r), q′(r), q″(r): virtual radius of the physical radius r (q = ρ⁻¹).
    pub fn rho_inverse(&self, r: f64) -> (f64, f64, f64) {
        let (r1, r2) = (self.r1, self.r2);
        match self.profile {
            // [Etter, Eq. 34] (its α⁻¹ is printed with 1/(R2 − R1) for R2/(R2 − R1); equal for R2 = 1)
            CloakProfile::Pendry => ((r - r1) * r2 / (r2 - r1), r2 / (r2 - r1), 0.0),
            CloakProfile::Smooth => {
                let k = r2 / (r2 - r1);
                let t = (r - r1) / (r2 - r1);
                // odd extension below R1 keeps q finite for probes inside the cavity
                let q = r2 * t.signum() * t.abs().powf(1.0 / k);
                let (_, d1, d2) = self.rho(q.abs());
                let q1 = 1.0 / d1;
                (q, q1, -d2 * q1 * q1 * q1)
            }
        }
    }
}

impl Transform for RadialCloak {
    fn forward(&self, xv: DVec3) -> DVec3 {
        radial_unit(xv).1 * self.rho(xv.length()).0
    }
    fn inverse(&self, xp: DVec3) -> DVec3 {
        radial_unit(xp).1 * self.rho_inverse(xp.length()).0
    }
    fn jacobian(&self, xv: DVec3) -> DMat3 {
        self.forward_jacobian(xv).1
    }
    fn forward_jacobian(&self, xv: DVec3) -> (DVec3, DMat3) {
        let (rho, d1, _) = self.rho(xv.length());
        radial_jacobian(xv, (rho, d1))
    }
    fn inverse_jacobian(&self, xp: DVec3) -> DMat3 {
        let (q, q1, _) = self.rho_inverse(xp.length());
        radial_jacobian(xp, (q, q1)).1
    }
    fn hessian(&self, xv: DVec3) -> Hessian {
        radial_eval(xv, self.rho(xv.length())).2
    }
    fn inverse_hessian(&self, xp: DVec3) -> Hessian {
        radial_eval(xp, self.rho_inverse(xp.length())).2
    }
    fn inverse_all(&self, xp: DVec3) -> (DVec3, DMat3, Hessian) {
        radial_eval(xp, self.rho_inverse(xp.length()))
    }
    fn builtin(&self) -> Option<Builtin> {
        Some(Builtin::Cloak(*self))
    }
}

/// The linear map of [Etter, Eq. 37], given by Φ⁻¹(x) = A x (so g = AᵀA).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Linear {
    /// A = D(Φ⁻¹).
    pub a: DMat3,
    /// A⁻¹ = DΦ.
    pub a_inv: DMat3,
}

impl Linear {
    /// The map with Φ⁻¹ = `a`; `None` if `a` is singular (|det| ≤ 1e-12 ‖a‖³).
    pub fn from_inverse(a: DMat3) -> Option<Self> {
        let scale = a.to_cols_array().iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let det = a.determinant();
        if !det.is_finite() || det.abs() <= 1e-12 * scale.powi(3) || scale == 0.0 {
            return None;
        }
        Some(Linear {
            a,
            a_inv: a.inverse(),
        })
    }

    /// The matrix of [Etter, Eq. 37].
    pub fn etter_eq37() -> Self {
        let a = DMat3::from_cols_array(&[0.75, 0.1, 0.7, 0.0, 0.85, -0.1, 0.1, 0.0, 0.85]);
        // invariant: the printed matrix has det ≈ 0.54, far from singular
        Self::from_inverse(a).expect("eq. 37 matrix is invertible")
    }
}

impl Transform for Linear {
    fn builtin(&self) -> Option<Builtin> {
        Some(Builtin::Linear(*self))
    }
    fn forward(&self, xv: DVec3) -> DVec3 {
        self.a_inv * xv
    }
    fn inverse(&self, xp: DVec3) -> DVec3 {
        self.a * xp
    }
    fn jacobian(&self, _: DVec3) -> DMat3 {
        self.a_inv
    }
    fn inverse_jacobian(&self, _: DVec3) -> DMat3 {
        self.a
    }
    fn hessian(&self, _: DVec3) -> Hessian {
        ZERO_HESSIAN
    }
    fn inverse_hessian(&self, _: DVec3) -> Hessian {
        ZERO_HESSIAN
    }
}

/// An affine placement Φ(x′) = M x′ + t (translate, rotate, scale).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Affine {
    /// The linear part M.
    pub m: DMat3,
    /// M⁻¹.
    pub m_inv: DMat3,
    /// The translation t.
    pub t: DVec3,
}

impl Affine {
    /// Translation by `t`, then rotation `rot` and uniform `scale`: x ↦ t + scale · rot · x.
    /// `None` if the linear part is singular.
    pub fn similarity(t: DVec3, rot: DMat3, scale: f64) -> Option<Self> {
        Self::new(rot * scale, t)
    }

    /// x ↦ M x + t; `None` if `m` is singular.
    pub fn new(m: DMat3, t: DVec3) -> Option<Self> {
        let l = Linear::from_inverse(m)?;
        Some(Affine {
            m,
            m_inv: l.a_inv,
            t,
        })
    }

    /// A pure translation.
    pub fn translation(t: DVec3) -> Self {
        Affine {
            m: DMat3::IDENTITY,
            m_inv: DMat3::IDENTITY,
            t,
        }
    }
}

impl Transform for Affine {
    fn forward(&self, xv: DVec3) -> DVec3 {
        self.m * xv + self.t
    }
    fn inverse(&self, xp: DVec3) -> DVec3 {
        self.m_inv * (xp - self.t)
    }
    fn jacobian(&self, _: DVec3) -> DMat3 {
        self.m
    }
    fn inverse_jacobian(&self, _: DVec3) -> DMat3 {
        self.m_inv
    }
    fn hessian(&self, _: DVec3) -> Hessian {
        ZERO_HESSIAN
    }
    fn inverse_hessian(&self, _: DVec3) -> Hessian {
        ZERO_HESSIAN
    }
}

/// A nonlinear, volume-preserving shear Φ(x′) = (x′ + a sin(k y′), y′, z′) with the
/// exact inverse Φ⁻¹(x) = (x − a sin(k y), y, z): flat space in disguise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SineShear {
    /// Amplitude a.
    pub a: f64,
    /// Wave number k.
    pub k: f64,
}

impl SineShear {
    fn jac(&self, y: f64, sign: f64) -> DMat3 {
        let mut m = DMat3::IDENTITY;
        m.y_axis.x = sign * self.a * self.k * (self.k * y).cos();
        m
    }
    fn hess(&self, y: f64, sign: f64) -> Hessian {
        let mut h = ZERO_HESSIAN;
        h[0].y_axis.y = -sign * self.a * self.k * self.k * (self.k * y).sin();
        h
    }
}

impl Transform for SineShear {
    fn forward(&self, xv: DVec3) -> DVec3 {
        DVec3::new(xv.x + self.a * (self.k * xv.y).sin(), xv.y, xv.z)
    }
    fn inverse(&self, xp: DVec3) -> DVec3 {
        DVec3::new(xp.x - self.a * (self.k * xp.y).sin(), xp.y, xp.z)
    }
    fn jacobian(&self, xv: DVec3) -> DMat3 {
        self.jac(xv.y, 1.0)
    }
    fn inverse_jacobian(&self, xp: DVec3) -> DMat3 {
        self.jac(xp.y, -1.0)
    }
    fn hessian(&self, xv: DVec3) -> Hessian {
        self.hess(xv.y, 1.0)
    }
    fn inverse_hessian(&self, xp: DVec3) -> Hessian {
        self.hess(xp.y, -1.0)
    }
}

/// Second derivatives of a composition A∘B at x, from B's Jacobian and Hessian at x
/// and A's at B(x): ∇²(A∘B)ᵢ = J_Bᵀ ∇²Aᵢ J_B + Σₐ (J_A)ᵢₐ ∇²Bₐ.
pub fn compose_hessian(ja: &DMat3, ha: &Hessian, jb: &DMat3, hb: &Hessian) -> Hessian {
    let mut h = ZERO_HESSIAN;
    for (i, hi) in h.iter_mut().enumerate() {
        let mut m = jb.transpose() * ha[i] * *jb;
        for (a, hba) in hb.iter().enumerate() {
            m += *hba * at(ja, i, a);
        }
        *hi = m;
    }
    h
}

/// The composition Φ = outer ∘ inner (apply `inner` first).
#[derive(Debug)]
pub struct Compose<A, B> {
    /// Applied second.
    pub outer: A,
    /// Applied first.
    pub inner: B,
}

impl<A: Transform, B: Transform> Transform for Compose<A, B> {
    fn forward(&self, xv: DVec3) -> DVec3 {
        self.outer.forward(self.inner.forward(xv))
    }
    fn inverse(&self, xp: DVec3) -> DVec3 {
        self.inner.inverse(self.outer.inverse(xp))
    }
    fn jacobian(&self, xv: DVec3) -> DMat3 {
        self.outer.jacobian(self.inner.forward(xv)) * self.inner.jacobian(xv)
    }
    fn inverse_jacobian(&self, xp: DVec3) -> DMat3 {
        self.inner.inverse_jacobian(self.outer.inverse(xp)) * self.outer.inverse_jacobian(xp)
    }
    fn hessian(&self, xv: DVec3) -> Hessian {
        let mid = self.inner.forward(xv);
        compose_hessian(
            &self.outer.jacobian(mid),
            &self.outer.hessian(mid),
            &self.inner.jacobian(xv),
            &self.inner.hessian(xv),
        )
    }
    fn inverse_hessian(&self, xp: DVec3) -> Hessian {
        let mid = self.outer.inverse(xp);
        compose_hessian(
            &self.inner.inverse_jacobian(mid),
            &self.inner.inverse_hessian(mid),
            &self.outer.inverse_jacobian(xp),
            &self.outer.inverse_hessian(xp),
        )
    }
}

impl<T: Transform + ?Sized> Transform for std::sync::Arc<T> {
    fn forward(&self, xv: DVec3) -> DVec3 {
        (**self).forward(xv)
    }
    fn inverse(&self, xp: DVec3) -> DVec3 {
        (**self).inverse(xp)
    }
    fn jacobian(&self, xv: DVec3) -> DMat3 {
        (**self).jacobian(xv)
    }
    fn inverse_jacobian(&self, xp: DVec3) -> DMat3 {
        (**self).inverse_jacobian(xp)
    }
    fn hessian(&self, xv: DVec3) -> Hessian {
        (**self).hessian(xv)
    }
    fn inverse_hessian(&self, xp: DVec3) -> Hessian {
        (**self).inverse_hessian(xp)
    }
    fn inverse_all(&self, xp: DVec3) -> (DVec3, DMat3, Hessian) {
        (**self).inverse_all(xp)
    }
    fn forward_jacobian(&self, xv: DVec3) -> (DVec3, DMat3) {
        (**self).forward_jacobian(xv)
    }
    fn builtin(&self) -> Option<Builtin> {
        (**self).builtin()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Central-difference Jacobian, used only to check the analytic derivatives.
    fn fd_jac(f: impl Fn(DVec3) -> DVec3, x: DVec3) -> DMat3 {
        let e = 1e-6;
        let c = |d: DVec3| (f(x + d) - f(x - d)) / (2.0 * e);
        DMat3::from_cols(c(DVec3::X * e), c(DVec3::Y * e), c(DVec3::Z * e))
    }

    fn check(t: &dyn Transform, xv: DVec3) {
        let xp = t.forward(xv);
        assert_close!(t.inverse(xp), xv, 1e-10);
        assert_close!(t.jacobian(xv), fd_jac(|p| t.forward(p), xv), 1e-6);
        assert_close!(t.inverse_jacobian(xp), fd_jac(|p| t.inverse(p), xp), 1e-6);
        assert_close!(
            t.jacobian(xv) * t.inverse_jacobian(xp),
            DMat3::IDENTITY,
            1e-10
        );
        let h = t.hessian(xv);
        let hi = t.inverse_hessian(xp);
        for i in 0..3 {
            let fd = fd_jac(|p| t.jacobian(p).row(i), xv);
            assert_close!(h[i], fd, 1e-5);
            let fdi = fd_jac(|p| t.inverse_jacobian(p).row(i), xp);
            assert_close!(hi[i], fdi, 1e-5);
        }
    }

    #[test]
    fn derivatives_match_finite_differences() {
        let pts = [
            DVec3::new(0.3, -0.2, 0.4),
            DVec3::new(-0.6, 0.1, 0.05),
            DVec3::new(0.1, 0.7, -0.3),
        ];
        let cloak = RadialCloak::pendry(0.5, 1.0);
        let smooth = RadialCloak::smooth(0.5, 1.0);
        let smooth3 = RadialCloak::smooth(0.3, 1.2);
        let lin = Linear::etter_eq37();
        let shear = SineShear { a: 0.3, k: 2.0 };
        let rot = DMat3::from_axis_angle(DVec3::new(1.0, 2.0, 3.0).normalize(), 0.7);
        let aff = Affine::similarity(DVec3::new(1.0, -2.0, 0.5), rot, 1.7).unwrap();
        let comp = Compose {
            outer: shear,
            inner: smooth,
        };
        let comp2 = Compose {
            outer: aff,
            inner: comp,
        };
        for p in pts {
            check(&cloak, p);
            check(&smooth, p);
            check(&smooth3, p);
            check(&lin, p);
            check(&shear, p);
            check(&aff, p);
            check(&comp2, p);
        }
    }

    #[test]
    fn cloak_maps_ball_onto_shell() {
        for c in [RadialCloak::pendry(0.5, 1.0), RadialCloak::smooth(0.5, 1.0)] {
            assert_close!(c.forward(DVec3::new(1e-12, 0.0, 0.0)).length(), 0.5, 1e-9);
            assert_close!(c.forward(DVec3::new(0.0, 1.0, 0.0)), DVec3::Y, 1e-14);
        }
        // smooth: ρ′(R2) = 1 so DΦ = I on the boundary
        let s = RadialCloak::smooth(0.5, 1.0);
        assert_close!(
            s.jacobian(DVec3::new(0.0, 0.0, 1.0)),
            DMat3::IDENTITY,
            1e-12
        );
    }
}
