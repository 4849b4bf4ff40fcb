//! Forward-mode automatic differentiation in three variables.
//!
//! [`Dual3`] carries a value and its gradient, [`HyperDual3`] a value, its
//! gradient and its (symmetric) Hessian. Both, and plain `f64`, implement
//! [`Scalar`], so one generic function yields the value, the gradient or the
//! Hessian depending on the type it is called with. The expression tape
//! ([`crate::Expr`]) runs on exactly this machinery; the media crate may use it
//! for Rust-written functions too.
//!
//! Each elementary function `f` is applied by the chain rule from `f(v)`,
//! `f'(v)` and `f''(v)` ([`Scalar::chain`]): for `u = f(a)`,
//! `∇u = f'·∇a` and `Hu = f'·Ha + f''·∇a ∇aᵀ`. Two-argument functions use
//! [`Scalar::chain2`] with the five partial derivatives.
//!
//! ```
//! use glam::DVec3;
//! use metarender_expr::dual::{HyperDual3, Scalar};
//!
//! // n(p) = sqrt(2 - |p|²), the Luneburg lens
//! fn n<T: Scalar>(x: T, y: T, z: T) -> T {
//!     (T::constant(2.0) - (x * x + y * y + z * z)).sqrt()
//! }
//! let p = DVec3::new(0.3, -0.2, 0.1);
//! let [x, y, z] = HyperDual3::variables(p);
//! let u = n(x, y, z);
//! let want = (2.0 - p.length_squared()).sqrt();
//! assert!((u.v - want).abs() < 1e-15);
//! assert!((u.g - (-p / want)).length() < 1e-15); // ∇n = -p / n
//! assert!((u.hessian().x_axis.x - (-1.0 / want - 0.09 / want.powi(3))).abs() < 1e-14);
//! ```
//!
//! Conventions at non-differentiable points: `abs` takes the derivative of
//! the branch for `v ≥ 0` at 0, `min`/`max` that of the first argument on a
//! tie. Derivatives of `sqrt` at 0, `ln` at 0 and so on are infinite or NaN,
//! as the maths says.

// the product and quotient rules use `+`, `-` and `*` inside `Mul` and `Div`
#![allow(clippy::suspicious_arithmetic_impl)]

use std::fmt::Debug;
use std::ops::{Add, Div, Mul, Neg, Sub};

use glam::{DMat3, DVec3};

/// A number the elementary functions can be applied to: `f64`, [`Dual3`] or
/// [`HyperDual3`].
///
/// Every elementary function has a default implementation through
/// [`Scalar::chain`]; `f64` overrides them with the plain library calls.
pub trait Scalar:
    Copy
    + Debug
    + PartialEq
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
{
    /// A constant (all derivatives zero).
    fn constant(c: f64) -> Self;

    /// The value (the derivative parts dropped).
    fn value(self) -> f64;

    /// `f(self)` given `f0 = f(v)`, `f1 = f'(v)`, `f2 = f''(v)` at `v = self.value()`.
    fn chain(self, f0: f64, f1: f64, f2: f64) -> Self;

    /// `f(a, b)` given its value `f0` and partial derivatives at
    /// `(a.value(), b.value())`: `fa = ∂f/∂a`, `fb`, `faa`, `fab`, `fbb`.
    #[allow(clippy::too_many_arguments)]
    fn chain2(a: Self, b: Self, f0: f64, fa: f64, fb: f64, faa: f64, fab: f64, fbb: f64) -> Self;

    /// `c - self`.
    #[inline]
    fn rsub(self, c: f64) -> Self {
        -self + c
    }

    /// `c / self`.
    #[inline]
    fn rdiv(self, c: f64) -> Self {
        self.recip() * c
    }

    /// `1 / self`.
    #[inline]
    fn recip(self) -> Self {
        let v = self.value();
        let r = 1.0 / v;
        self.chain(r, -r * r, 2.0 * r * r * r)
    }

    /// `self²` (one multiply for `f64`).
    #[inline]
    fn square(self) -> Self {
        let v = self.value();
        self.chain(v * v, 2.0 * v, 2.0)
    }

    /// `self^n` for an integer `n` (repeated multiplication, not `powf`).
    #[inline]
    fn powi(self, n: i32) -> Self {
        let v = self.value();
        let nf = f64::from(n);
        if n == 0 {
            return Self::constant(1.0);
        }
        if n >= 2 {
            // v^(n-2) · v · v keeps v = 0 finite
            let p2 = v.powi(n - 2);
            let p1 = p2 * v;
            self.chain(p1 * v, nf * p1, nf * (nf - 1.0) * p2)
        } else {
            self.chain(
                v.powi(n),
                nf * v.powi(n - 1),
                nf * (nf - 1.0) * v.powi(n - 2),
            )
        }
    }

    /// `self^c` for a constant real exponent `c`.
    #[inline]
    fn powf(self, c: f64) -> Self {
        let v = self.value();
        let p0 = v.powf(c);
        // divide down from v^c, except at v = 0 where that is 0/0
        let p1 = if v != 0.0 { p0 / v } else { v.powf(c - 1.0) };
        let p2 = if v != 0.0 { p1 / v } else { v.powf(c - 2.0) };
        self.chain(p0, c * p1, c * (c - 1.0) * p2)
    }

    /// `self^b` for a varying exponent, `exp(b ln self)`; derivatives need `self > 0`.
    #[inline]
    fn pow(self, b: Self) -> Self {
        let (a0, b0) = (self.value(), b.value());
        let p = a0.powf(b0);
        let ln_a = a0.ln();
        let pm1 = a0.powf(b0 - 1.0);
        let fa = b0 * pm1;
        let fb = p * ln_a;
        let faa = b0 * (b0 - 1.0) * a0.powf(b0 - 2.0);
        let fab = pm1 * (1.0 + b0 * ln_a);
        let fbb = fb * ln_a;
        Self::chain2(self, b, p, fa, fb, faa, fab, fbb)
    }

    /// Square root.
    #[inline]
    fn sqrt(self) -> Self {
        let v = self.value();
        let s = v.sqrt();
        // f' = ½/√v, as (½/v)·√v so the division overlaps the square root
        // (exact to an ulp; v = 0 keeps f' = +inf)
        let half_inv = 0.5 / v;
        let f1 = if v == 0.0 {
            f64::INFINITY
        } else {
            half_inv * s
        };
        self.chain(s, f1, -half_inv * f1)
    }

    /// `e^self`.
    #[inline]
    fn exp(self) -> Self {
        let e = self.value().exp();
        self.chain(e, e, e)
    }

    /// Natural logarithm.
    #[inline]
    fn ln(self) -> Self {
        let v = self.value();
        let r = 1.0 / v;
        self.chain(v.ln(), r, -r * r)
    }

    /// Base-10 logarithm.
    #[inline]
    fn log10(self) -> Self {
        let v = self.value();
        let r = 1.0 / (v * std::f64::consts::LN_10);
        self.chain(v.log10(), r, -r / v)
    }

    /// Sine.
    #[inline]
    fn sin(self) -> Self {
        let (s, c) = self.value().sin_cos();
        self.chain(s, c, -s)
    }

    /// Cosine.
    #[inline]
    fn cos(self) -> Self {
        let (s, c) = self.value().sin_cos();
        self.chain(c, -s, -c)
    }

    /// Tangent.
    #[inline]
    fn tan(self) -> Self {
        let t = self.value().tan();
        let d = 1.0 + t * t;
        self.chain(t, d, 2.0 * t * d)
    }

    /// Arcsine.
    #[inline]
    fn asin(self) -> Self {
        let v = self.value();
        let f1 = 1.0 / (1.0 - v * v).sqrt();
        self.chain(v.asin(), f1, v * f1 * f1 * f1)
    }

    /// Arccosine.
    #[inline]
    fn acos(self) -> Self {
        let v = self.value();
        let f1 = 1.0 / (1.0 - v * v).sqrt();
        self.chain(v.acos(), -f1, -v * f1 * f1 * f1)
    }

    /// Arctangent.
    #[inline]
    fn atan(self) -> Self {
        let v = self.value();
        let f1 = 1.0 / (1.0 + v * v);
        self.chain(v.atan(), f1, -2.0 * v * f1 * f1)
    }

    /// Hyperbolic sine.
    #[inline]
    fn sinh(self) -> Self {
        let v = self.value();
        let (sh, ch) = (v.sinh(), v.cosh());
        self.chain(sh, ch, sh)
    }

    /// Hyperbolic cosine.
    #[inline]
    fn cosh(self) -> Self {
        let v = self.value();
        let (sh, ch) = (v.sinh(), v.cosh());
        self.chain(ch, sh, ch)
    }

    /// Hyperbolic tangent.
    #[inline]
    fn tanh(self) -> Self {
        let t = self.value().tanh();
        let d = 1.0 - t * t;
        self.chain(t, d, -2.0 * t * d)
    }

    /// Absolute value (derivative +1 at 0).
    #[inline]
    fn abs(self) -> Self {
        if self.value() < 0.0 { -self } else { self }
    }

    /// The smaller of `self` and `b` (`self` on a tie).
    #[inline]
    fn min(self, b: Self) -> Self {
        if b.value() < self.value() { b } else { self }
    }

    /// The larger of `self` and `b` (`self` on a tie).
    #[inline]
    fn max(self, b: Self) -> Self {
        if b.value() > self.value() { b } else { self }
    }

    /// `atan2(self, x)`: the angle of the point (x, self), in (-π, π].
    #[inline]
    fn atan2(self, x: Self) -> Self {
        let (y0, x0) = (self.value(), x.value());
        let r2 = x0 * x0 + y0 * y0;
        let q = 1.0 / (r2 * r2);
        Self::chain2(
            self,
            x,
            y0.atan2(x0),
            x0 / r2,
            -y0 / r2,
            -2.0 * x0 * y0 * q,
            (y0 * y0 - x0 * x0) * q,
            2.0 * x0 * y0 * q,
        )
    }

    /// `sqrt(self² + b²)` without overflow.
    #[inline]
    fn hypot(self, b: Self) -> Self {
        let (a0, b0) = (self.value(), b.value());
        let h = a0.hypot(b0);
        let h3 = 1.0 / (h * h * h);
        Self::chain2(
            self,
            b,
            h,
            a0 / h,
            b0 / h,
            b0 * b0 * h3,
            -a0 * b0 * h3,
            a0 * a0 * h3,
        )
    }
}

impl Scalar for f64 {
    #[inline]
    fn constant(c: f64) -> Self {
        c
    }
    #[inline]
    fn value(self) -> f64 {
        self
    }
    #[inline]
    fn chain(self, f0: f64, _f1: f64, _f2: f64) -> Self {
        f0
    }
    #[inline]
    fn chain2(_a: Self, _b: Self, f0: f64, _: f64, _: f64, _: f64, _: f64, _: f64) -> Self {
        f0
    }
    #[inline]
    fn rsub(self, c: f64) -> Self {
        c - self
    }
    #[inline]
    fn rdiv(self, c: f64) -> Self {
        c / self
    }
    #[inline]
    fn recip(self) -> Self {
        1.0 / self
    }
    #[inline]
    fn square(self) -> Self {
        self * self
    }
    #[inline]
    fn powi(self, n: i32) -> Self {
        f64::powi(self, n)
    }
    #[inline]
    fn powf(self, c: f64) -> Self {
        f64::powf(self, c)
    }
    #[inline]
    fn pow(self, b: Self) -> Self {
        f64::powf(self, b)
    }
    #[inline]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline]
    fn exp(self) -> Self {
        f64::exp(self)
    }
    #[inline]
    fn ln(self) -> Self {
        f64::ln(self)
    }
    #[inline]
    fn log10(self) -> Self {
        f64::log10(self)
    }
    #[inline]
    fn sin(self) -> Self {
        f64::sin(self)
    }
    #[inline]
    fn cos(self) -> Self {
        f64::cos(self)
    }
    #[inline]
    fn tan(self) -> Self {
        f64::tan(self)
    }
    #[inline]
    fn asin(self) -> Self {
        f64::asin(self)
    }
    #[inline]
    fn acos(self) -> Self {
        f64::acos(self)
    }
    #[inline]
    fn atan(self) -> Self {
        f64::atan(self)
    }
    #[inline]
    fn sinh(self) -> Self {
        f64::sinh(self)
    }
    #[inline]
    fn cosh(self) -> Self {
        f64::cosh(self)
    }
    #[inline]
    fn tanh(self) -> Self {
        f64::tanh(self)
    }
    #[inline]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline]
    fn atan2(self, x: Self) -> Self {
        f64::atan2(self, x)
    }
    #[inline]
    fn hypot(self, b: Self) -> Self {
        f64::hypot(self, b)
    }
}

/// A value and its gradient with respect to (x, y, z).
///
/// Stored as four lanes `[v, ∂/∂x, ∂/∂y, ∂/∂z]`, aligned, and every operation
/// is written lane-wise, so the compiler moves a `Dual3` as two 16-byte
/// vectors. (With `v: f64, g: DVec3` fields the stores came out as
/// 8 + 16 + 8 bytes and the tape's 16-byte loads missed store-to-load
/// forwarding: `eval_grad` ran several times slower.)
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[repr(C, align(16))]
pub struct Dual3 {
    d: [f64; 4],
}

impl Dual3 {
    /// The value `v` with gradient `g`.
    #[inline]
    pub const fn new(v: f64, g: DVec3) -> Self {
        Self {
            d: [v, g.x, g.y, g.z],
        }
    }

    /// The gradient (∂/∂x, ∂/∂y, ∂/∂z).
    #[inline]
    pub fn grad(self) -> DVec3 {
        DVec3::new(self.d[1], self.d[2], self.d[3])
    }

    #[inline]
    fn lanes(self) -> [f64; 4] {
        self.d
    }

    #[inline]
    fn from_lanes(d: [f64; 4]) -> Self {
        Self { d }
    }

    /// Coordinate variable `i` (0 = x, 1 = y, 2 = z) with value `v`: unit gradient along axis `i`.
    ///
    /// # Panics
    /// If `i > 2`.
    #[inline]
    pub fn variable(v: f64, i: usize) -> Self {
        assert!(i < 3, "variable index {i} out of range 0..3");
        // built in registers, not by a store into one lane (see the type's docs)
        let unit = |k: usize| if i == k { 1.0 } else { 0.0 };
        Self {
            d: [v, unit(0), unit(1), unit(2)],
        }
    }

    /// The three coordinate variables at `p`: x, y, z with unit gradients.
    #[inline]
    pub fn variables(p: DVec3) -> [Self; 3] {
        [0, 1, 2].map(|i| Self::variable(p[i], i))
    }
}

impl Scalar for Dual3 {
    #[inline]
    fn constant(c: f64) -> Self {
        Self::new(c, DVec3::ZERO)
    }
    #[inline]
    fn value(self) -> f64 {
        self.d[0]
    }
    // Written lane-wise over [v, gx, gy, gz] so the compiler keeps the four
    // lanes in two vector registers; mixing scalar and vector stores of one
    // tape register defeats store-to-load forwarding and costs ~3x.
    #[inline]
    fn chain(self, f0: f64, f1: f64, _f2: f64) -> Self {
        let m = [0.0, f1, f1, f1];
        let c = [f0, 0.0, 0.0, 0.0];
        let a = self.lanes();
        Self::from_lanes(std::array::from_fn(|i| a[i] * m[i] + c[i]))
    }
    #[inline]
    fn chain2(a: Self, b: Self, f0: f64, fa: f64, fb: f64, _: f64, _: f64, _: f64) -> Self {
        let (ma, mb) = ([0.0, fa, fa, fa], [0.0, fb, fb, fb]);
        let c = [f0, 0.0, 0.0, 0.0];
        let (a, b) = (a.lanes(), b.lanes());
        Self::from_lanes(std::array::from_fn(|i| a[i] * ma[i] + b[i] * mb[i] + c[i]))
    }
    #[inline]
    fn rsub(self, c: f64) -> Self {
        Self::from_lanes(lanes_map2([c, 0.0, 0.0, 0.0], self.lanes(), |a, b| a - b))
    }
    #[inline]
    fn rdiv(self, c: f64) -> Self {
        let q = c / self.d[0];
        self.chain(q, -q / self.d[0], 0.0)
    }
}

/// The symmetric outer product `a bᵀ + b aᵀ` as an upper triangle.
#[inline]
fn sym(a: DVec3, b: DVec3) -> [f64; 6] {
    [
        2.0 * a.x * b.x,
        a.x * b.y + a.y * b.x,
        a.x * b.z + a.z * b.x,
        2.0 * a.y * b.y,
        a.y * b.z + a.z * b.y,
        2.0 * a.z * b.z,
    ]
}

/// The outer product `a aᵀ` as an upper triangle.
#[inline]
fn outer(a: DVec3) -> [f64; 6] {
    [
        a.x * a.x,
        a.x * a.y,
        a.x * a.z,
        a.y * a.y,
        a.y * a.z,
        a.z * a.z,
    ]
}

/// `Σ cᵢ·mᵢ` over upper triangles.
#[inline]
fn lin<const N: usize>(terms: [(f64, [f64; 6]); N]) -> [f64; 6] {
    let mut out = [0.0; 6];
    for (c, m) in terms {
        for k in 0..6 {
            out[k] += c * m[k];
        }
    }
    out
}

/// A value, its gradient and its Hessian with respect to (x, y, z).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct HyperDual3 {
    /// The value.
    pub v: f64,
    /// The gradient (∂/∂x, ∂/∂y, ∂/∂z).
    pub g: DVec3,
    /// The Hessian's upper triangle: ∂²/∂x², ∂²/∂x∂y, ∂²/∂x∂z, ∂²/∂y², ∂²/∂y∂z, ∂²/∂z².
    pub h: [f64; 6],
}

impl HyperDual3 {
    /// The value `v` with gradient `g` and Hessian upper triangle `h`.
    #[inline]
    pub const fn new(v: f64, g: DVec3, h: [f64; 6]) -> Self {
        Self { v, g, h }
    }

    /// Coordinate variable `i` (0 = x, 1 = y, 2 = z) with value `v`: unit
    /// gradient along axis `i`, zero Hessian.
    ///
    /// # Panics
    /// If `i > 2`.
    #[inline]
    pub fn variable(v: f64, i: usize) -> Self {
        assert!(i < 3, "variable index {i} out of range 0..3");
        // built in registers, not by a store into one lane (see `Dual3`)
        let unit = |k: usize| if i == k { 1.0 } else { 0.0 };
        Self::new(v, DVec3::new(unit(0), unit(1), unit(2)), [0.0; 6])
    }

    /// The three coordinate variables at `p`: x, y, z with unit gradients, zero Hessians.
    #[inline]
    pub fn variables(p: DVec3) -> [Self; 3] {
        [0, 1, 2].map(|i| Self::variable(p[i], i))
    }

    /// The full symmetric Hessian matrix.
    #[inline]
    pub fn hessian(&self) -> DMat3 {
        let [xx, xy, xz, yy, yz, zz] = self.h;
        DMat3::from_cols(
            DVec3::new(xx, xy, xz),
            DVec3::new(xy, yy, yz),
            DVec3::new(xz, yz, zz),
        )
    }
}

impl Scalar for HyperDual3 {
    #[inline]
    fn constant(c: f64) -> Self {
        Self::new(c, DVec3::ZERO, [0.0; 6])
    }
    #[inline]
    fn value(self) -> f64 {
        self.v
    }
    #[inline]
    fn chain(self, f0: f64, f1: f64, f2: f64) -> Self {
        Self::new(f0, self.g * f1, lin([(f1, self.h), (f2, outer(self.g))]))
    }
    #[inline]
    fn chain2(a: Self, b: Self, f0: f64, fa: f64, fb: f64, faa: f64, fab: f64, fbb: f64) -> Self {
        Self::new(
            f0,
            a.g * fa + b.g * fb,
            lin([
                (fa, a.h),
                (fb, b.h),
                (faa, outer(a.g)),
                (fab, sym(a.g, b.g)),
                (fbb, outer(b.g)),
            ]),
        )
    }
}

impl Add for Dual3 {
    type Output = Self;
    #[inline]
    fn add(self, b: Self) -> Self {
        Self::from_lanes(lanes_map2(self.lanes(), b.lanes(), |a, b| a + b))
    }
}
impl Sub for Dual3 {
    type Output = Self;
    #[inline]
    fn sub(self, b: Self) -> Self {
        Self::from_lanes(lanes_map2(self.lanes(), b.lanes(), |a, b| a - b))
    }
}
impl Mul for Dual3 {
    type Output = Self;
    #[inline]
    fn mul(self, b: Self) -> Self {
        // (ab)' = a' b + b' a, lane-wise: [a b, a_g b + b_g a]
        let av = [0.0, self.d[0], self.d[0], self.d[0]];
        let (a, b4) = (self.lanes(), b.lanes());
        Self::from_lanes(std::array::from_fn(|i| a[i] * b.d[0] + b4[i] * av[i]))
    }
}
impl Div for Dual3 {
    type Output = Self;
    #[inline]
    fn div(self, b: Self) -> Self {
        // (a/b)' = (a' - q b') / b, lane-wise (the value lane gives a / b)
        let q = self.d[0] / b.d[0];
        let qs = [0.0, q, q, q];
        let (a, b4) = (self.lanes(), b.lanes());
        Self::from_lanes(std::array::from_fn(|i| (a[i] - b4[i] * qs[i]) / b.d[0]))
    }
}
impl Neg for Dual3 {
    type Output = Self;
    #[inline]
    fn neg(self) -> Self {
        Self::from_lanes(self.lanes().map(|a| -a))
    }
}
impl Add<f64> for Dual3 {
    type Output = Self;
    #[inline]
    fn add(self, c: f64) -> Self {
        Self::from_lanes(lanes_map2(self.lanes(), [c, 0.0, 0.0, 0.0], |a, b| a + b))
    }
}
impl Sub<f64> for Dual3 {
    type Output = Self;
    #[inline]
    fn sub(self, c: f64) -> Self {
        Self::from_lanes(lanes_map2(self.lanes(), [c, 0.0, 0.0, 0.0], |a, b| a - b))
    }
}
impl Mul<f64> for Dual3 {
    type Output = Self;
    #[inline]
    fn mul(self, c: f64) -> Self {
        Self::from_lanes(self.lanes().map(|a| a * c))
    }
}
impl Div<f64> for Dual3 {
    type Output = Self;
    #[inline]
    fn div(self, c: f64) -> Self {
        Self::from_lanes(self.lanes().map(|a| a / c))
    }
}

/// `f(a[i], b[i])` for each of four lanes.
#[inline]
fn lanes_map2(a: [f64; 4], b: [f64; 4], f: impl Fn(f64, f64) -> f64) -> [f64; 4] {
    std::array::from_fn(|i| f(a[i], b[i]))
}

impl Add for HyperDual3 {
    type Output = Self;
    #[inline]
    fn add(self, b: Self) -> Self {
        Self::new(self.v + b.v, self.g + b.g, lin([(1.0, self.h), (1.0, b.h)]))
    }
}
impl Sub for HyperDual3 {
    type Output = Self;
    #[inline]
    fn sub(self, b: Self) -> Self {
        Self::new(
            self.v - b.v,
            self.g - b.g,
            lin([(1.0, self.h), (-1.0, b.h)]),
        )
    }
}
impl Mul for HyperDual3 {
    type Output = Self;
    #[inline]
    fn mul(self, b: Self) -> Self {
        // (ab)'' = a'' b + a b'' + a' b'ᵀ + b' a'ᵀ
        Self::new(
            self.v * b.v,
            self.g * b.v + b.g * self.v,
            lin([(b.v, self.h), (self.v, b.h), (1.0, sym(self.g, b.g))]),
        )
    }
}
impl Div for HyperDual3 {
    type Output = Self;
    #[inline]
    fn div(self, b: Self) -> Self {
        // a = q b, so q' = (a' - q b') / b and q'' = (a'' - q b'' - q' b'ᵀ - b' q'ᵀ) / b
        let r = 1.0 / b.v;
        let q = self.v * r;
        let g = (self.g - b.g * q) * r;
        Self::new(q, g, lin([(r, self.h), (-q * r, b.h), (-r, sym(g, b.g))]))
    }
}
impl Neg for HyperDual3 {
    type Output = Self;
    #[inline]
    fn neg(self) -> Self {
        Self::new(-self.v, -self.g, self.h.map(|h| -h))
    }
}
impl Add<f64> for HyperDual3 {
    type Output = Self;
    #[inline]
    fn add(self, c: f64) -> Self {
        Self::new(self.v + c, self.g, self.h)
    }
}
impl Sub<f64> for HyperDual3 {
    type Output = Self;
    #[inline]
    fn sub(self, c: f64) -> Self {
        Self::new(self.v - c, self.g, self.h)
    }
}
impl Mul<f64> for HyperDual3 {
    type Output = Self;
    #[inline]
    fn mul(self, c: f64) -> Self {
        Self::new(self.v * c, self.g * c, self.h.map(|h| h * c))
    }
}
impl Div<f64> for HyperDual3 {
    type Output = Self;
    #[inline]
    fn div(self, c: f64) -> Self {
        Self::new(self.v / c, self.g / c, self.h.map(|h| h / c))
    }
}
