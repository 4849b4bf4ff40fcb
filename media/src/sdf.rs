//! Signed distance functions for the domains Ω of media.
//!
//! [Etter, Eq. 8]: f < 0 inside Ω, f > 0 outside, and |f(x)| never exceeds the
//! distance to ∂Ω. Sphere, shell [Etter, Eq. 36], box and placed (similarity-
//! transformed) shapes are exact; the ellipsoid is a conservative bound with the
//! exact zero set; an expression SDF is trusted to be a distance estimator.
//!
//! A distance estimator may under-estimate by far (`1e-9*(r - 0.4)` is valid): one that does so
//! by a constant factor is rescaled by its Lipschitz constant ([`Sdf::rescaled`]), so that every
//! algorithm sees a distance; the sphere tracer falls back to a search on the sign of f when
//! its steps are too small to arrive ([`Sdf::sphere_trace`]); and the tolerances on ∂Ω are
//! distances to first order, |f|/‖∇f‖, not values of f.
//!
//! ```
//! use metarender_media::sdf::Sdf;
//! use glam::DVec3;
//! let shell = Sdf::Shell { inner: 0.5, outer: 1.0 };
//! assert_eq!(shell.eval(DVec3::new(0.75, 0.0, 0.0)), -0.25);
//! ```

use glam::{DMat3, DVec3};
use metarender_expr::Expr;

/// A signed distance function (negative inside).
#[derive(Debug, Clone)]
pub enum Sdf {
    /// The ball |x| ≤ radius.
    Sphere {
        /// Radius.
        radius: f64,
    },
    /// The shell inner ≤ |x| ≤ outer, f = max(|x| − R2, R1 − |x|) [Etter, Eq. 36].
    Shell {
        /// R1.
        inner: f64,
        /// R2.
        outer: f64,
    },
    /// The box |xᵢ| ≤ halfᵢ (exact Euclidean distance).
    Box {
        /// Half extents.
        half: DVec3,
    },
    /// The ellipsoid Σ (xᵢ/aᵢ)² ≤ 1: f = min(a)(|x/a| − 1), a conservative bound.
    Ellipsoid {
        /// Semi-axes.
        radii: DVec3,
    },
    /// `sdf` placed by x ↦ center + scale · rotation · x (distances scale by `scale`).
    Placed {
        /// The shape in its own frame.
        sdf: std::boxed::Box<Sdf>,
        /// Translation.
        center: DVec3,
        /// Rotation (orthonormal).
        rotation: DMat3,
        /// Uniform scale (> 0).
        scale: f64,
    },
    /// A user expression in x, y, z.
    Expr(Expr),
    /// `sdf` times `factor` (> 0), with the same zero set: an expression that under-estimates
    /// the distance by a constant factor, made a distance ([`Sdf::rescaled`]).
    Scaled {
        /// The estimator.
        sdf: std::boxed::Box<Sdf>,
        /// Its factor.
        factor: f64,
    },
}

/// Below this Lipschitz constant an expression's distance is rescaled ([`Sdf::rescaled`]): up to
/// a factor of 2 under the distance, sphere tracing takes at most twice the steps, and exact
/// distances (whose gradients have length 1 up to rounding) stay exactly as given.
const RESCALE_BELOW: f64 = 0.5;

/// Most sphere-tracing steps before [`Sdf::sphere_trace`] searches on the sign of f instead.
const SPHERE_TRACE_STEPS: usize = 100_000;

/// The points of the sign search of [`Sdf::sphere_trace`] along the rest of the ray: a part of Ω
/// thinner than 1/4096 of that is missed there.
const SIGN_SEARCH_POINTS: usize = 4096;

impl Sdf {
    /// f(x).
    pub fn eval(&self, x: DVec3) -> f64 {
        match self {
            Sdf::Sphere { radius } => x.length() - radius,
            Sdf::Shell { inner, outer } => {
                let r = x.length();
                (r - outer).max(inner - r)
            }
            Sdf::Box { half } => {
                let q = x.abs() - *half;
                q.max(DVec3::ZERO).length() + q.max_element().min(0.0)
            }
            Sdf::Ellipsoid { radii } => radii.min_element() * ((x / *radii).length() - 1.0),
            Sdf::Placed {
                sdf,
                center,
                rotation,
                scale,
            } => sdf.eval(rotation.transpose() * (x - *center) / *scale) * scale,
            Sdf::Expr(e) => e.eval(x),
            Sdf::Scaled { sdf, factor } => sdf.eval(x) * factor,
        }
    }

    /// ∇f(x) (not normalized), analytic.
    pub fn grad(&self, x: DVec3) -> DVec3 {
        match self {
            Sdf::Sphere { .. } => x.normalize_or(DVec3::X),
            Sdf::Shell { inner, outer } => {
                let r = x.length();
                let xh = x.normalize_or(DVec3::X);
                if r - outer >= inner - r { xh } else { -xh }
            }
            Sdf::Box { half } => {
                let q = x.abs() - *half;
                let s = x.signum();
                if q.max_element() > 0.0 {
                    (q.max(DVec3::ZERO) * s).normalize_or(DVec3::X)
                } else {
                    // inside: the nearest face's normal
                    let i = if q.x >= q.y && q.x >= q.z {
                        0
                    } else if q.y >= q.z {
                        1
                    } else {
                        2
                    };
                    let mut g = DVec3::ZERO;
                    g[i] = s[i];
                    g
                }
            }
            Sdf::Ellipsoid { radii } => {
                let u = x / *radii;
                let l = u.length().max(1e-300);
                u / (*radii * l) * radii.min_element()
            }
            Sdf::Placed {
                sdf,
                center,
                rotation,
                scale,
            } => *rotation * sdf.grad(rotation.transpose() * (x - *center) / *scale),
            Sdf::Expr(e) => e.eval_grad(x).1,
            Sdf::Scaled { sdf, factor } => sdf.grad(x) * *factor,
        }
    }

    /// This estimator divided by its Lipschitz constant L, estimated as the largest ‖∇f‖ at
    /// `samples`, when L is below [`RESCALE_BELOW`]. An L-Lipschitz f has |f(x)| ≤ L·dist(x, ∂Ω),
    /// so f/L is still a conservative estimator, and an estimator that is the distance times a
    /// constant k (`1e-9*(r - 0.4)`, L = k) becomes the distance: sphere tracing and marching
    /// then step as far as for the exact SDF, instead of crawling at their minimum steps. (Where
    /// the gradient is steeper than at every sample, f/L may over-step by that ratio; a sign
    /// change is still found, a part of Ω thinner than the over-step may be missed.)
    pub fn rescaled(self, samples: impl Iterator<Item = DVec3>) -> Sdf {
        let lipschitz = samples
            .map(|p| self.grad(p).length())
            .filter(|g| g.is_finite())
            .fold(0.0, f64::max);
        if lipschitz > 0.0 && lipschitz < RESCALE_BELOW {
            Sdf::Scaled {
                sdf: std::boxed::Box::new(self),
                factor: 1.0 / lipschitz,
            }
        } else {
            self
        }
    }

    /// Whether the domain is a user expression (rescaled or not).
    pub fn is_expr(&self) -> bool {
        match self {
            Sdf::Expr(_) => true,
            Sdf::Scaled { sdf, .. } => sdf.is_expr(),
            _ => false,
        }
    }

    /// A first-order estimate of the distance to ∂Ω from a point where the SDF has value `f` and
    /// gradient `grad`: |f|/‖∇f‖, or |f| where ‖∇f‖ ≥ 1 (so exactly |f| for an exact SDF),
    /// infinite where ∇f vanishes.
    pub fn first_order_distance(f: f64, grad: DVec3) -> f64 {
        f.abs() / grad.length().min(1.0)
    }

    /// The outward unit normal of the level set through x.
    pub fn normal(&self, x: DVec3) -> DVec3 {
        self.grad(x).normalize_or(DVec3::X)
    }

    /// The first t in (t_min, t_max) where the ray o + t d (d unit) enters Ω, if any.
    pub fn intersect(&self, o: DVec3, d: DVec3, t_min: f64, t_max: f64) -> Option<f64> {
        let entering = |t: f64| self.grad(o + d * t).dot(d) < 0.0;
        let roots_sphere = |c: DVec3, r: f64| -> Option<(f64, f64)> {
            let oc = o - c;
            let b = oc.dot(d);
            let disc = b * b - (oc.length_squared() - r * r);
            (disc >= 0.0).then(|| {
                let s = disc.sqrt();
                (-b - s, -b + s)
            })
        };
        match self {
            Sdf::Sphere { radius } => {
                let (t0, _) = roots_sphere(DVec3::ZERO, *radius)?;
                (t0 > t_min && t0 < t_max).then_some(t0)
            }
            Sdf::Shell { inner, outer } => {
                let mut best: Option<f64> = None;
                let mut consider = |t: f64| {
                    if t > t_min && t < t_max && entering(t) && best.is_none_or(|b| t < b) {
                        best = Some(t);
                    }
                };
                if let Some((t0, _)) = roots_sphere(DVec3::ZERO, *outer) {
                    consider(t0);
                }
                if let Some((_, t1)) = roots_sphere(DVec3::ZERO, *inner) {
                    consider(t1);
                }
                best
            }
            Sdf::Box { half } => {
                let inv = d.recip();
                let a = (-*half - o) * inv;
                let b = (*half - o) * inv;
                let t0 = a.min(b).max_element();
                let t1 = a.max(b).min_element();
                (t0 <= t1 && t0 > t_min && t0 < t_max).then_some(t0)
            }
            Sdf::Ellipsoid { radii } => {
                // scale to the unit sphere; t is preserved for the scaled (non-unit) direction
                let (os, ds) = (o / *radii, d / *radii);
                let (a, b, c) = (ds.length_squared(), os.dot(ds), os.length_squared() - 1.0);
                let disc = b * b - a * c;
                if disc < 0.0 {
                    return None;
                }
                let t0 = (-b - disc.sqrt()) / a;
                (t0 > t_min && t0 < t_max).then_some(t0)
            }
            Sdf::Placed {
                sdf,
                center,
                rotation,
                scale,
            } => {
                let ol = rotation.transpose() * (o - *center) / *scale;
                let dl = rotation.transpose() * d;
                sdf.intersect(ol, dl, t_min / scale, t_max / scale)
                    .map(|t| t * scale)
            }
            Sdf::Expr(_) | Sdf::Scaled { .. } => self.sphere_trace(o, d, t_min, t_max),
        }
    }

    /// Sphere tracing [Etter, Eq. 8] from outside Ω to its first entry, for SDFs
    /// without a closed-form intersection. A distance that is not finite is reported as an
    /// entry at that point, so that the medium's transport fails there naming the point
    /// (never a crawl with minimum steps, nor a silent miss). A small f is an entry only where
    /// the distance estimate is small too (an estimator far under the distance is small far
    /// from ∂Ω); and when [`SPHERE_TRACE_STEPS`] steps do not arrive, the rest of the ray is
    /// searched for a change of sign ([`SIGN_SEARCH_POINTS`]).
    pub fn sphere_trace(&self, o: DVec3, d: DVec3, t_min: f64, t_max: f64) -> Option<f64> {
        let eps = 1e-10;
        let mut t = t_min.max(0.0);
        // step off the surface we may be sitting on
        if self.eval(o + d * t).abs() < 1e-8 {
            t += 1e-7;
        }
        let mut f_prev = self.eval(o + d * t);
        if !f_prev.is_finite() {
            return (t < t_max).then_some(t);
        }
        if f_prev < 0.0 {
            return None; // the origin is inside
        }
        for _ in 0..SPHERE_TRACE_STEPS {
            let step = f_prev.max(1e-6);
            let t_next = t + step;
            if t_next > t_max {
                return None;
            }
            let x = o + d * t_next;
            let f = self.eval(x);
            if !f.is_finite() {
                return Some(t_next);
            }
            if f < eps && (f <= 0.0 || Sdf::first_order_distance(f, self.grad(x)) < eps) {
                return Some(self.bisect_entry(o, d, t, t_next));
            }
            t = t_next;
            f_prev = f;
        }
        self.sign_search(o, d, t, t_max)
    }

    /// The entry in [t_out, t_in] (f(t_out) > 0), bisected on the sign of f to 1e-13: the first
    /// point found with f ≤ 0, or `t_in`.
    fn bisect_entry(&self, o: DVec3, d: DVec3, t_out: f64, t_in: f64) -> f64 {
        let (mut a, mut b) = (t_out, t_in);
        for _ in 0..100 {
            let m = 0.5 * (a + b);
            if self.eval(o + d * m) > 0.0 {
                a = m
            } else {
                b = m
            }
            if b - a < 1e-13 {
                break;
            }
        }
        b
    }

    /// The first entry into Ω in (t0, t1] found at [`SIGN_SEARCH_POINTS`] evenly spaced points
    /// (a value that is not finite counts as one, as in [`Sdf::sphere_trace`]), bisected.
    fn sign_search(&self, o: DVec3, d: DVec3, t0: f64, t1: f64) -> Option<f64> {
        if !t1.is_finite() {
            return None;
        }
        let dt = (t1 - t0) / SIGN_SEARCH_POINTS as f64;
        let mut a = t0;
        for i in 1..=SIGN_SEARCH_POINTS {
            let b = t0 + dt * i as f64;
            let f = self.eval(o + d * b);
            if !f.is_finite() {
                return Some(b);
            }
            if f <= 0.0 {
                return Some(self.bisect_entry(o, d, a, b));
            }
            a = b;
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_distances() {
        let p = DVec3::new(2.0, 0.0, 0.0);
        assert_close!(Sdf::Sphere { radius: 1.0 }.eval(p), 1.0, 1e-15);
        let shell = Sdf::Shell {
            inner: 0.5,
            outer: 1.0,
        };
        assert_close!(shell.eval(DVec3::new(0.2, 0.0, 0.0)), 0.3, 1e-15);
        assert_close!(shell.grad(DVec3::new(0.2, 0.0, 0.0)), -DVec3::X, 1e-15);
        let b = Sdf::Box {
            half: DVec3::new(1.0, 2.0, 3.0),
        };
        assert_close!(b.eval(DVec3::new(2.0, 3.0, 0.0)), 2f64.sqrt(), 1e-15);
        assert_close!(b.eval(DVec3::new(0.5, 0.0, 0.0)), -0.5, 1e-15);
        let e = Sdf::Ellipsoid {
            radii: DVec3::new(2.0, 1.0, 1.0),
        };
        assert_close!(e.eval(DVec3::new(3.0, 0.0, 0.0)), 0.5, 1e-15); // true distance 1 ≥ 0.5
        let placed = Sdf::Placed {
            sdf: std::boxed::Box::new(Sdf::Sphere { radius: 1.0 }),
            center: DVec3::new(5.0, 0.0, 0.0),
            rotation: DMat3::from_rotation_z(0.3),
            scale: 2.0,
        };
        assert_close!(placed.eval(DVec3::new(9.0, 0.0, 0.0)), 2.0, 1e-14);
    }

    #[test]
    fn ray_entry() {
        let o = DVec3::new(-3.0, 0.3, 0.0);
        let shapes = [
            Sdf::Sphere { radius: 1.0 },
            Sdf::Shell {
                inner: 0.5,
                outer: 1.0,
            },
            Sdf::Box {
                half: DVec3::splat(1.0),
            },
            Sdf::Ellipsoid {
                radii: DVec3::new(1.5, 1.0, 0.7),
            },
        ];
        for s in &shapes {
            let t = s.intersect(o, DVec3::X, 0.0, 1e9).unwrap();
            assert_close!(s.eval(o + DVec3::X * t), 0.0, 1e-12);
            let ts = s.sphere_trace(o, DVec3::X, 0.0, 1e9).unwrap();
            assert_close!(ts, t, 1e-9);
        }
        // from inside the cavity the shell is entered through the inner sphere
        let shell = &shapes[1];
        let t = shell.intersect(DVec3::ZERO, DVec3::X, 0.0, 1e9).unwrap();
        assert_close!(t, 0.5, 1e-15);
    }

    #[test]
    fn sphere_tracing_an_sdf_far_under_the_distance_finds_the_entry() {
        // Regression: `1e-9*(r - 0.4)` is a valid estimator, but its steps are the minimum
        // (1e-6): the budget ran out and the ball was missed; and where f < 1e-10 (r < 0.5) an
        // "entry" was reported far outside the ball. Now the small f is no entry unless the
        // distance estimate |f|/‖∇f‖ is small too, and a sign search finishes the ray.
        let under = Sdf::Expr(Expr::parse("1e-9*(r - 0.4)").unwrap());
        let exact = Sdf::Sphere { radius: 0.4 };
        let o = DVec3::new(-3.0, 0.2, 0.0);
        let t = under
            .sphere_trace(o, DVec3::X, 0.0, 10.0)
            .expect("an entry");
        let want = exact.intersect(o, DVec3::X, 0.0, 10.0).unwrap();
        assert_close!(t, want, 1e-9);
        // a ray passing at 0.41 from the centre, starting where f < 1e-10: no entry
        let o = DVec3::new(-0.3, 0.41, 0.0);
        assert_eq!(under.sphere_trace(o, DVec3::X, 0.0, 10.0), None);
        // rescaled by its Lipschitz constant, the estimator is the distance and is traced as
        // the exact SDF is
        let samples = (0..64).map(|i| DVec3::new(f64::from(i) / 64.0 - 0.5, 0.1, 0.2));
        let scaled = under.rescaled(samples);
        assert!(matches!(scaled, Sdf::Scaled { .. }));
        assert_close!(scaled.eval(DVec3::new(0.9, 0.0, 0.0)), 0.5, 1e-12);
        let o = DVec3::new(-3.0, 0.2, 0.0);
        assert_close!(
            scaled.intersect(o, DVec3::X, 0.0, 10.0).unwrap(),
            want,
            1e-9
        );
    }
}
