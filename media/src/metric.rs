//! Riemannian metrics g(x) of media, their derivatives and Christoffel symbols.
//!
//! \[Etter\] "Developing an Algorithm for Visualizing Metamaterials" (../shared/paper).
//! \[LP09\] Leonhardt & Philbin, Transformation optics and the geometry of light (2009).
//!
//! A [`Metric`] gives g(x) and ∂ₖg(x); the geodesic acceleration −Γ^μ_αβ vᵅvᵝ
//! [Etter, Eq. 4–5] follows generically ([`geodesic_accel`]), with a fast path for
//! isotropic media g = n²I ([`Isotropic`]: Γ^μ_αβ = δ^μ_α ∂_β ln n + δ^μ_β ∂_α ln n
//! − δ_αβ ∂_μ ln n). Derivatives are analytic (built-ins) or forward-mode (user
//! expressions); never finite differences.
//!
//! Built-ins: [`Euclidean`], [`ConstantMetric`], the push-forward of I under any
//! transform ([`PushForward`], g = D(Φ⁻¹)ᵀD(Φ⁻¹), docs/design.md §3), and the lenses
//! [`Luneburg`], [`Eaton`], [`MaxwellFishEye`] as [`IndexField`]s.
//!
//! ```
//! use metarender_media::metric::{Isotropic, Luneburg, Metric};
//! use glam::DVec3;
//! let lens = Isotropic(Luneburg { radius: 1.0 });
//! let g = lens.g(DVec3::ZERO);
//! assert!((g.x_axis.x - 2.0).abs() < 1e-15); // n(0)² = 2
//! ```

use crate::error::{MediaError, Point, Result};
use crate::interface::{cholesky, cholesky_solve};
use crate::transform::Transform;
use glam::{DMat3, DVec3};
use std::fmt::Debug;

/// ∂g/∂xₖ for k = 0, 1, 2.
pub type MetricGrad = [DMat3; 3];

/// A Riemannian metric field g(x) (symmetric positive definite where rays go).
pub trait Metric: Send + Sync + Debug {
    /// g(x).
    fn g(&self, x: DVec3) -> DMat3;
    /// g(x) and its partial derivatives ∂ₖg(x).
    fn g_grad(&self, x: DVec3) -> (DMat3, MetricGrad);
    /// The geodesic acceleration −Γ^μ_αβ vᵅ vᵝ at x [Etter, Eq. 4, 17].
    ///
    /// # Errors
    /// g(x) not positive definite, or not finite.
    fn accel(&self, x: DVec3, v: DVec3) -> Result<DVec3> {
        let (g, dg) = self.g_grad(x);
        geodesic_accel(&g, &dg, x, v)
    }
    /// g(v, v) at x (the geodesic invariant).
    fn norm2(&self, x: DVec3, v: DVec3) -> f64 {
        v.dot(self.g(x) * v)
    }
    /// [`Metric::accel`] and [`Metric::norm2`] from one evaluation of the metric
    /// (the integrator monitors the invariant at no extra cost). Override together
    /// with `accel` when that has a fast path.
    ///
    /// # Errors
    /// As [`Metric::accel`].
    fn accel_norm2(&self, x: DVec3, v: DVec3) -> Result<(DVec3, f64)> {
        let (g, dg) = self.g_grad(x);
        Ok((geodesic_accel(&g, &dg, x, v)?, v.dot(g * v)))
    }
    /// The built-in this metric is, if any: a medium dispatches its inner loops on it
    /// statically and takes its closed forms from it.
    fn builtin(&self) -> Option<Builtin> {
        None
    }
}

impl<M: Metric + ?Sized> Metric for std::sync::Arc<M> {
    fn g(&self, x: DVec3) -> DMat3 {
        (**self).g(x)
    }
    fn g_grad(&self, x: DVec3) -> (DMat3, MetricGrad) {
        (**self).g_grad(x)
    }
    fn accel(&self, x: DVec3, v: DVec3) -> Result<DVec3> {
        (**self).accel(x, v)
    }
    fn norm2(&self, x: DVec3, v: DVec3) -> f64 {
        (**self).norm2(x, v)
    }
    fn accel_norm2(&self, x: DVec3, v: DVec3) -> Result<(DVec3, f64)> {
        (**self).accel_norm2(x, v)
    }
    fn builtin(&self) -> Option<Builtin> {
        (**self).builtin()
    }
}

/// −Γ(v, v) from g and ∂g: with w = Σ_β v_β (∂_β g) v and z_m = vᵀ(∂_m g)v,
/// Γ^μ_αβ vᵅvᵝ = g^{μm}(w_m − z_m/2) [Etter, Eq. 5].
///
/// # Errors
/// g or ∂g not finite, g not positive definite (the error names `x`), or a non-finite result.
pub fn geodesic_accel(g: &DMat3, dg: &MetricGrad, x: DVec3, v: DVec3) -> Result<DVec3> {
    if !g.is_finite() || !dg.iter().all(DMat3::is_finite) {
        return Err(MediaError::NonFinite {
            what: "metric",
            point: Point(x),
        });
    }
    // one factorization both checks positive definiteness and solves for g^{μm}(…)
    let Some(l) = cholesky(g) else {
        return Err(MediaError::NotPositiveDefinite { point: Point(x) });
    };
    let w = (dg[0] * v) * v.x + (dg[1] * v) * v.y + (dg[2] * v) * v.z;
    let z = DVec3::new(v.dot(dg[0] * v), v.dot(dg[1] * v), v.dot(dg[2] * v));
    let a = -cholesky_solve(&l, w - z * 0.5);
    if !a.is_finite() {
        return Err(MediaError::NonFinite {
            what: "geodesic acceleration",
            point: Point(x),
        });
    }
    Ok(a)
}

/// The Christoffel symbols Γ^μ_αβ at x [Etter, Eq. 5]: `gamma[mu]` is the symmetric
/// matrix (α, β) ↦ Γ^μ_αβ.
///
/// # Errors
/// g(x) not positive definite.
pub fn christoffel(metric: &dyn Metric, x: DVec3) -> Result<[DMat3; 3]> {
    let (g, dg) = metric.g_grad(x);
    if cholesky(&g).is_none() {
        return Err(MediaError::NotPositiveDefinite { point: Point(x) });
    }
    let gi = g.inverse();
    let d = |k: usize, i: usize, j: usize| crate::transform::at(&dg[k], i, j);
    // lowered symbols Γ_mαβ = ½(∂_β g_mα + ∂_α g_mβ − ∂_m g_αβ)
    let mut low = [[[0.0; 3]; 3]; 3];
    for (m, lm) in low.iter_mut().enumerate() {
        for (a, lma) in lm.iter_mut().enumerate() {
            for (b, l) in lma.iter_mut().enumerate() {
                *l = 0.5 * (d(b, m, a) + d(a, m, b) - d(m, a, b));
            }
        }
    }
    let mut out = [DMat3::ZERO; 3];
    for (mu, o) in out.iter_mut().enumerate() {
        let mut cols = [DVec3::ZERO; 3];
        for (b, col) in cols.iter_mut().enumerate() {
            for a in 0..3 {
                col[a] = (0..3)
                    .map(|m| crate::transform::at(&gi, mu, m) * low[m][a][b])
                    .sum();
            }
        }
        *o = DMat3::from_cols(cols[0], cols[1], cols[2]);
    }
    Ok(out)
}

/// Flat space, g = I.
#[derive(Debug, Clone, Copy, Default)]
pub struct Euclidean;

impl Metric for Euclidean {
    fn g(&self, _: DVec3) -> DMat3 {
        DMat3::IDENTITY
    }
    fn g_grad(&self, _: DVec3) -> (DMat3, MetricGrad) {
        (DMat3::IDENTITY, [DMat3::ZERO; 3])
    }
    fn accel(&self, _: DVec3, _: DVec3) -> Result<DVec3> {
        Ok(DVec3::ZERO)
    }
    fn accel_norm2(&self, _: DVec3, v: DVec3) -> Result<(DVec3, f64)> {
        Ok((DVec3::ZERO, v.length_squared()))
    }
}

/// A constant (anisotropic) metric G.
#[derive(Debug, Clone, Copy)]
pub struct ConstantMetric(pub DMat3);

impl ConstantMetric {
    /// The metric G, or `None` if G is not symmetric positive definite.
    pub fn new(g: DMat3) -> Option<Self> {
        let sym = (g - g.transpose())
            .to_cols_array()
            .iter()
            .all(|v| v.abs() <= 1e-12);
        (sym && cholesky(&g).is_some()).then_some(ConstantMetric(g))
    }
}

impl Metric for ConstantMetric {
    fn g(&self, _: DVec3) -> DMat3 {
        self.0
    }
    fn g_grad(&self, _: DVec3) -> (DMat3, MetricGrad) {
        (self.0, [DMat3::ZERO; 3])
    }
    fn accel(&self, _: DVec3, _: DVec3) -> Result<DVec3> {
        Ok(DVec3::ZERO)
    }
    fn accel_norm2(&self, _: DVec3, v: DVec3) -> Result<(DVec3, f64)> {
        Ok((DVec3::ZERO, v.dot(self.0 * v)))
    }
}

/// A scalar refractive index field n(x) with its gradient.
pub trait IndexField: Send + Sync + Debug {
    /// n(x).
    fn n(&self, x: DVec3) -> f64;
    /// n(x) and ∇n(x).
    fn n_grad(&self, x: DVec3) -> (f64, DVec3);
    /// The built-in lens this field is, if any (see [`Metric::builtin`]).
    fn builtin(&self) -> Option<Builtin> {
        None
    }
}

/// The built-in metrics, by value: a closed set for static dispatch (STYLE.md §2).
#[derive(Debug, Clone, Copy)]
pub enum Builtin {
    /// [`Luneburg`] as `Isotropic`.
    Luneburg(Luneburg),
    /// [`Eaton`] as `Isotropic`.
    Eaton(Eaton),
    /// [`MaxwellFishEye`] as `Isotropic`.
    MaxwellFishEye(MaxwellFishEye),
    /// The push-forward of a built-in transform.
    PushForward(crate::transform::Builtin),
}

/// The isotropic medium g = n(x)² I of an index field.
#[derive(Debug, Clone)]
pub struct Isotropic<F>(pub F);

impl<F: IndexField> Metric for Isotropic<F> {
    fn g(&self, x: DVec3) -> DMat3 {
        let n = self.0.n(x);
        DMat3::from_diagonal(DVec3::splat(n * n))
    }
    fn g_grad(&self, x: DVec3) -> (DMat3, MetricGrad) {
        let (n, dn) = self.0.n_grad(x);
        let d = |k: f64| DMat3::from_diagonal(DVec3::splat(2.0 * n * k));
        (
            DMat3::from_diagonal(DVec3::splat(n * n)),
            [d(dn.x), d(dn.y), d(dn.z)],
        )
    }
    fn accel(&self, x: DVec3, v: DVec3) -> Result<DVec3> {
        self.accel_norm2(x, v).map(|r| r.0)
    }
    fn accel_norm2(&self, x: DVec3, v: DVec3) -> Result<(DVec3, f64)> {
        let (n, dn) = self.0.n_grad(x);
        if !(n > 0.0) || !n.is_finite() {
            return Err(if n.is_finite() {
                MediaError::NotPositiveDefinite { point: Point(x) }
            } else {
                MediaError::NonFinite {
                    what: "refractive index",
                    point: Point(x),
                }
            });
        }
        // conformal metric: −Γ(v,v) = |v|² ∇ln n − 2 (v·∇ln n) v
        let dphi = dn / n;
        let a = dphi * v.length_squared() - v * (2.0 * v.dot(dphi));
        if !a.is_finite() {
            return Err(MediaError::NonFinite {
                what: "index gradient",
                point: Point(x),
            });
        }
        Ok((a, n * n * v.length_squared()))
    }
    fn norm2(&self, x: DVec3, v: DVec3) -> f64 {
        let n = self.0.n(x);
        n * n * v.length_squared()
    }
    fn builtin(&self) -> Option<Builtin> {
        self.0.builtin()
    }
}

/// The Luneburg lens n = √(2 − (r/R)²) for r ≤ R: focuses a parallel beam on the far pole.
#[derive(Debug, Clone, Copy)]
pub struct Luneburg {
    /// Lens radius R.
    pub radius: f64,
}

impl IndexField for Luneburg {
    fn builtin(&self) -> Option<Builtin> {
        Some(Builtin::Luneburg(*self))
    }
    fn n(&self, x: DVec3) -> f64 {
        (2.0 - x.length_squared() / (self.radius * self.radius)).sqrt()
    }
    fn n_grad(&self, x: DVec3) -> (f64, DVec3) {
        let r2 = self.radius * self.radius;
        let n = (2.0 - x.length_squared() / r2).sqrt();
        (n, -x / (r2 * n))
    }
}

/// The Eaton lens n = √(2R/r − 1) for r ≤ R: a retro-reflector (n → ∞ at the centre).
#[derive(Debug, Clone, Copy)]
pub struct Eaton {
    /// Lens radius R.
    pub radius: f64,
}

impl IndexField for Eaton {
    fn builtin(&self) -> Option<Builtin> {
        Some(Builtin::Eaton(*self))
    }
    fn n(&self, x: DVec3) -> f64 {
        (2.0 * self.radius / x.length() - 1.0).sqrt()
    }
    fn n_grad(&self, x: DVec3) -> (f64, DVec3) {
        let r = x.length();
        let n = (2.0 * self.radius / r - 1.0).sqrt();
        (n, -x * (self.radius / (r * r * r * n)))
    }
}

/// Maxwell's fish-eye n = 2/(1 + (r/R)²) for r ≤ R: images a boundary point on its antipode.
#[derive(Debug, Clone, Copy)]
pub struct MaxwellFishEye {
    /// Lens radius R.
    pub radius: f64,
}

impl IndexField for MaxwellFishEye {
    fn builtin(&self) -> Option<Builtin> {
        Some(Builtin::MaxwellFishEye(*self))
    }
    fn n(&self, x: DVec3) -> f64 {
        2.0 / (1.0 + x.length_squared() / (self.radius * self.radius))
    }
    fn n_grad(&self, x: DVec3) -> (f64, DVec3) {
        let r2 = self.radius * self.radius;
        let d = 1.0 + x.length_squared() / r2;
        (2.0 / d, -x * (4.0 / (r2 * d * d)))
    }
}

/// The push-forward of the Euclidean metric under a transform Φ (virtual → physical):
/// g(x) = D(Φ⁻¹)ᵀ D(Φ⁻¹), ∂ₖg = (∂ₖJ)ᵀJ + Jᵀ∂ₖJ with J = D(Φ⁻¹) (docs/design.md §3).
#[derive(Debug, Clone)]
pub struct PushForward<T>(pub T);

/// ∂J/∂xₖ from the Hessians of J's components: (∂ₖJ)ᵢⱼ = (∇²Φ⁻¹ᵢ)ⱼₖ.
fn d_jacobian(h: &crate::transform::Hessian, k: usize) -> DMat3 {
    DMat3::from_cols(h[0].col(k), h[1].col(k), h[2].col(k)).transpose()
}

impl<T: Transform> Metric for PushForward<T> {
    fn g(&self, x: DVec3) -> DMat3 {
        let j = self.0.inverse_jacobian(x);
        j.transpose() * j
    }
    fn g_grad(&self, x: DVec3) -> (DMat3, MetricGrad) {
        let (_, j, h) = self.0.inverse_all(x);
        let jt = j.transpose();
        let dg = [0, 1, 2].map(|k| {
            let dj = d_jacobian(&h, k);
            dj.transpose() * j + jt * dj
        });
        (jt * j, dg)
    }
    fn accel(&self, x: DVec3, v: DVec3) -> Result<DVec3> {
        self.accel_norm2(x, v).map(|r| r.0)
    }
    fn accel_norm2(&self, x: DVec3, v: DVec3) -> Result<(DVec3, f64)> {
        let (_, j, h) = self.0.inverse_all(x);
        if crate::transform::is_singular(&j) {
            return Err(MediaError::SingularJacobian { point: Point(x) });
        }
        // assemble ∂g from the Hessians of Φ⁻¹ and use the general formula
        let jt = j.transpose();
        let dg = [0, 1, 2].map(|k| {
            let dj = d_jacobian(&h, k);
            dj.transpose() * j + jt * dj
        });
        let g = jt * j;
        Ok((geodesic_accel(&g, &dg, x, v)?, v.dot(g * v)))
    }
    fn builtin(&self) -> Option<Builtin> {
        self.0.builtin().map(Builtin::PushForward)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::transform::{Linear, RadialCloak, SineShear};

    /// Central differences of g, used only to check analytic derivatives.
    fn fd_dg(m: &dyn Metric, x: DVec3) -> MetricGrad {
        let e = 1e-6;
        [DVec3::X, DVec3::Y, DVec3::Z].map(|d| (m.g(x + d * e) - m.g(x - d * e)) * (0.5 / e))
    }

    #[test]
    fn metric_derivatives_and_christoffel() {
        let metrics: Vec<Box<dyn Metric>> = vec![
            Box::new(Isotropic(Luneburg { radius: 1.0 })),
            Box::new(Isotropic(Eaton { radius: 1.0 })),
            Box::new(Isotropic(MaxwellFishEye { radius: 1.3 })),
            Box::new(PushForward(RadialCloak::pendry(0.5, 1.0))),
            Box::new(PushForward(RadialCloak::smooth(0.5, 1.0))),
            Box::new(PushForward(SineShear { a: 0.3, k: 2.0 })),
            Box::new(PushForward(Linear::etter_eq37())),
        ];
        let x = DVec3::new(0.3, 0.45, -0.4);
        let v = DVec3::new(0.2, -0.7, 0.5);
        for m in &metrics {
            let (g, dg) = m.g_grad(x);
            assert_close!(g, m.g(x), 1e-14);
            let fd = fd_dg(m.as_ref(), x);
            for k in 0..3 {
                assert_close!(dg[k], fd[k], 1e-6);
            }
            // the fast accel paths equal −Γ(v,v) from eq. 5
            let gam = christoffel(m.as_ref(), x).unwrap();
            let want = -DVec3::new(v.dot(gam[0] * v), v.dot(gam[1] * v), v.dot(gam[2] * v));
            assert_close!(m.accel(x, v).unwrap(), want, 1e-12);
            let (a, n2) = m.accel_norm2(x, v).unwrap();
            assert_close!(a, want, 1e-12);
            assert_close!(n2, m.norm2(x, v), 1e-14);
        }
    }

    #[test]
    fn pushforward_is_jinv_t_jinv() {
        // g(x) = J⁻ᵀJ⁻¹ with J = DΦ at the virtual point (docs/design.md §3)
        let c = RadialCloak::pendry(0.5, 1.0);
        let xv = DVec3::new(0.2, 0.3, -0.1);
        let j = c.jacobian(xv);
        let ji = j.inverse();
        assert_close!(PushForward(c).g(c.forward(xv)), ji.transpose() * ji, 1e-12);
    }

    #[test]
    fn not_positive_definite_names_the_point() {
        let e = Isotropic(Luneburg { radius: 1.0 });
        let p = DVec3::new(2.0, 0.0, 0.0); // n = NaN beyond √2
        let err = e.accel(p, DVec3::X).unwrap_err();
        assert!(err.to_string().contains("(2, 0, 0)"), "{err}");
    }
}
