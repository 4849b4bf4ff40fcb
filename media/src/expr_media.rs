//! User-defined media from expressions: an index n(x, y, z), a metric (six
//! components) or a transform (Φ, Φ⁻¹); derivatives by forward-mode dual numbers
//! (`metarender_expr`'s `eval_grad` / `eval_hessian`), never finite differences.
//!
//! \[Etter\] "Developing an Algorithm for Visualizing Metamaterials" (../shared/paper):
//! the paper's claim is a *general-purpose* algorithm — any metric a user can write
//! down ([Etter, Eq. 2–5, 17]) or any transform with a distance estimator
//! ([Etter, Eq. 8–14]).
//!
//! ```
//! use metarender_media::expr_media::ExprIndex;
//! use metarender_media::metric::IndexField;
//! use metarender_expr::Expr;
//! let n = ExprIndex(Expr::parse("sqrt(2 - x^2 - y^2 - z^2)").unwrap());
//! assert!((n.n(glam::DVec3::ZERO) - 2f64.sqrt()).abs() < 1e-15);
//! ```

use crate::error::{MediaError, Point, Result};
use crate::metric::{IndexField, Metric, MetricGrad, geodesic_accel};
use crate::transform::{Hessian, Transform};
use glam::{DMat3, DVec3};
use metarender_expr::Expr;

/// A refractive index n(x, y, z) given as an expression.
#[derive(Debug, Clone)]
pub struct ExprIndex(pub Expr);

impl IndexField for ExprIndex {
    fn n(&self, x: DVec3) -> f64 {
        self.0.eval(x)
    }
    fn n_grad(&self, x: DVec3) -> (f64, DVec3) {
        self.0.eval_grad(x)
    }
}

/// A metric given by six expressions `xx, xy, xz, yy, yz, zz`.
///
/// Constant components are folded and components with the same source are
/// evaluated once per point (`xx = yy = zz = "2 - r^2"` costs one gradient); a
/// conformal metric m(x) I (equal diagonal expressions, zero off-diagonals) takes
/// the isotropic fast path with n² = m.
#[derive(Debug, Clone)]
pub struct ExprMetric {
    /// The distinct non-constant expressions.
    exprs: Vec<Expr>,
    /// Per component (xx, xy, xz, yy, yz, zz): a constant or an index into `exprs`.
    slots: [Slot; 6],
    /// `Some(i)` when g = exprs[i] · I.
    conformal: Option<usize>,
}

#[derive(Debug, Clone, Copy)]
enum Slot {
    Const(f64),
    Expr(usize),
}

impl ExprMetric {
    /// The metric of components in the order xx, xy, xz, yy, yz, zz.
    pub fn new(c: [Expr; 6]) -> Self {
        let mut exprs: Vec<Expr> = Vec::new();
        let slots = c.map(|e| {
            if e.is_constant() {
                Slot::Const(e.eval(DVec3::ZERO))
            } else if let Some(i) = exprs.iter().position(|u| u.source() == e.source()) {
                Slot::Expr(i)
            } else {
                exprs.push(e);
                Slot::Expr(exprs.len() - 1)
            }
        });
        let zero = |s: Slot| matches!(s, Slot::Const(c) if c == 0.0);
        let conformal = match slots {
            [Slot::Expr(a), xy, xz, Slot::Expr(b), yz, Slot::Expr(c)]
                if a == b && b == c && zero(xy) && zero(xz) && zero(yz) =>
            {
                Some(a)
            }
            _ => None,
        };
        ExprMetric {
            exprs,
            slots,
            conformal,
        }
    }
}

/// The symmetric matrix of six components (xx, xy, xz, yy, yz, zz).
fn sym(c: [f64; 6]) -> DMat3 {
    DMat3::from_cols(
        DVec3::new(c[0], c[1], c[2]),
        DVec3::new(c[1], c[3], c[4]),
        DVec3::new(c[2], c[4], c[5]),
    )
}

impl Metric for ExprMetric {
    fn g(&self, x: DVec3) -> DMat3 {
        let mut vals = [0.0; 6];
        for (i, e) in self.exprs.iter().enumerate().take(6) {
            vals[i] = e.eval(x);
        }
        sym(self.slots.map(|s| match s {
            Slot::Const(c) => c,
            Slot::Expr(i) => vals[i],
        }))
    }
    fn g_grad(&self, x: DVec3) -> (DMat3, MetricGrad) {
        let mut val = [0.0; 6];
        let mut grad = [DVec3::ZERO; 6];
        for (i, e) in self.exprs.iter().enumerate() {
            (val[i], grad[i]) = e.eval_grad(x);
        }
        let mut v = [0.0; 6];
        let mut d = [DVec3::ZERO; 6];
        for (c, s) in self.slots.iter().enumerate() {
            match *s {
                Slot::Const(k) => v[c] = k,
                Slot::Expr(i) => {
                    v[c] = val[i];
                    d[c] = grad[i];
                }
            }
        }
        let dg = |k: usize| sym([d[0][k], d[1][k], d[2][k], d[3][k], d[4][k], d[5][k]]);
        (sym(v), [dg(0), dg(1), dg(2)])
    }
    fn accel(&self, x: DVec3, v: DVec3) -> Result<DVec3> {
        self.accel_norm2(x, v).map(|r| r.0)
    }
    fn accel_norm2(&self, x: DVec3, v: DVec3) -> Result<(DVec3, f64)> {
        let Some(i) = self.conformal else {
            let (g, dg) = self.g_grad(x);
            return Ok((geodesic_accel(&g, &dg, x, v)?, v.dot(g * v)));
        };
        // g = m I = n² I: ∇ln n = ∇m / 2m, then the conformal formula of `metric`
        let (m, dm) = self.exprs[i].eval_grad(x);
        if !m.is_finite() {
            return Err(MediaError::NonFinite {
                what: "metric",
                point: Point(x),
            });
        }
        if !(m > 0.0) {
            return Err(MediaError::NotPositiveDefinite { point: Point(x) });
        }
        let dphi = dm / (2.0 * m);
        let a = dphi * v.length_squared() - v * (2.0 * v.dot(dphi));
        if !a.is_finite() {
            return Err(MediaError::NonFinite {
                what: "metric gradient",
                point: Point(x),
            });
        }
        Ok((a, m * v.length_squared()))
    }
}

/// A transform given by expressions for Φ (virtual → physical) and Φ⁻¹.
#[derive(Debug, Clone)]
pub struct ExprTransform {
    /// Φ's components.
    pub phi: [Expr; 3],
    /// Φ⁻¹'s components.
    pub phi_inverse: [Expr; 3],
}

fn value(e: &[Expr; 3], p: DVec3) -> DVec3 {
    DVec3::new(e[0].eval(p), e[1].eval(p), e[2].eval(p))
}

fn jac(e: &[Expr; 3], p: DVec3) -> DMat3 {
    // rows are the components' gradients
    DMat3::from_cols(
        e[0].eval_grad(p).1,
        e[1].eval_grad(p).1,
        e[2].eval_grad(p).1,
    )
    .transpose()
}

fn all(e: &[Expr; 3], p: DVec3) -> (DVec3, DMat3, Hessian) {
    let h = e.each_ref().map(|c| c.eval_hessian(p));
    (
        DVec3::new(h[0].0, h[1].0, h[2].0),
        DMat3::from_cols(h[0].1, h[1].1, h[2].1).transpose(),
        [h[0].2, h[1].2, h[2].2],
    )
}

impl Transform for ExprTransform {
    fn forward(&self, xv: DVec3) -> DVec3 {
        value(&self.phi, xv)
    }
    fn inverse(&self, xp: DVec3) -> DVec3 {
        value(&self.phi_inverse, xp)
    }
    fn jacobian(&self, xv: DVec3) -> DMat3 {
        jac(&self.phi, xv)
    }
    fn inverse_jacobian(&self, xp: DVec3) -> DMat3 {
        jac(&self.phi_inverse, xp)
    }
    fn hessian(&self, xv: DVec3) -> Hessian {
        all(&self.phi, xv).2
    }
    fn inverse_hessian(&self, xp: DVec3) -> Hessian {
        all(&self.phi_inverse, xp).2
    }
    fn inverse_all(&self, xp: DVec3) -> (DVec3, DMat3, Hessian) {
        all(&self.phi_inverse, xp)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metric::{Isotropic, Luneburg, PushForward};
    use crate::transform::SineShear;

    #[test]
    fn expression_media_equal_builtins() {
        let x = DVec3::new(0.3, -0.2, 0.5);
        let v = DVec3::new(0.1, 0.9, -0.4);
        let e = Isotropic(ExprIndex(Expr::parse("sqrt(2 - x^2 - y^2 - z^2)").unwrap()));
        let b = Isotropic(Luneburg { radius: 1.0 });
        assert_close!(e.accel(x, v).unwrap(), b.accel(x, v).unwrap(), 1e-14);
        let p = |s: &str| Expr::parse(s).unwrap();
        let t = ExprTransform {
            phi: [p("x + 0.3*sin(2*y)"), p("y"), p("z")],
            phi_inverse: [p("x - 0.3*sin(2*y)"), p("y"), p("z")],
        };
        let s = SineShear { a: 0.3, k: 2.0 };
        assert_close!(
            PushForward(t.clone()).accel(x, v).unwrap(),
            PushForward(s).accel(x, v).unwrap(),
            1e-13
        );
        assert_close!(t.jacobian(x), s.jacobian(x), 1e-14);
        let m = ExprMetric::new(["2 - r^2", "0", "0", "2 - r^2", "0", "2 - r^2"].map(p));
        assert_eq!(m.exprs.len(), 1);
        assert_eq!(m.conformal, Some(0));
        let (a, n2) = m.accel_norm2(x, v).unwrap();
        assert_close!(n2, m.norm2(x, v), 1e-14);
        assert_close!(
            a,
            crate::metric::geodesic_accel(&m.g_grad(x).0, &m.g_grad(x).1, x, v).unwrap(),
            1e-13
        );
        let aniso = ExprMetric::new(["1 + x^2", "0.1*y", "0", "2", "0", "1 + z^2"].map(p));
        assert_eq!(aniso.conformal, None);
        assert_eq!(aniso.exprs.len(), 3);
        assert_close!(m.accel(x, v).unwrap(), b.accel(x, v).unwrap(), 1e-13);
    }
}
