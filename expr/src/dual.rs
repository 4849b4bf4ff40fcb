//! Forward-mode dual numbers (skeleton).

use glam::DVec3;

/// Value and gradient in three variables.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Dual3 {
    /// The value.
    pub v: f64,
    /// The gradient.
    pub g: DVec3,
}

/// Value, gradient and symmetric Hessian in three variables.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct HyperDual3 {
    /// The value.
    pub v: f64,
    /// The gradient.
    pub g: DVec3,
    /// The Hessian's upper triangle: xx, xy, xz, yy, yz, zz.
    pub h: [f64; 6],
}
