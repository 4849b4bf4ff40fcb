//! Expressions in x, y, z for user-defined metamaterials (API skeleton: the
//! compiler and tape evaluator are being written; signatures are final).

pub mod dual;

use glam::{DMat3, DVec3};

/// A parse or compile error, with the 1-based character column in the source.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{message} at column {column}")]
pub struct ExprError {
    /// 1-based character column in the source where the problem starts.
    pub column: usize,
    /// What went wrong, lower case.
    pub message: String,
}

/// A compiled expression in x, y, z.
#[derive(Debug, Clone)]
pub struct Expr {
    source: String,
}

impl Expr {
    /// Parse and compile an expression in the variables x, y, z.
    ///
    /// # Errors
    /// Returns an [`ExprError`] with the column of the problem.
    pub fn parse(src: &str) -> Result<Expr, ExprError> {
        Err(ExprError {
            column: 1,
            message: format!("expression compiler not written yet: {src}"),
        })
    }
    /// The value at `p`.
    pub fn eval(&self, _p: DVec3) -> f64 {
        0.0
    }
    /// The value and gradient at `p`.
    pub fn eval_grad(&self, _p: DVec3) -> (f64, DVec3) {
        (0.0, DVec3::ZERO)
    }
    /// The value, gradient and Hessian at `p`.
    pub fn eval_hessian(&self, _p: DVec3) -> (f64, DVec3, DMat3) {
        (0.0, DVec3::ZERO, DMat3::ZERO)
    }
    /// The source text.
    pub fn source(&self) -> &str {
        &self.source
    }
    /// True when the expression does not depend on x, y, z.
    pub fn is_constant(&self) -> bool {
        true
    }
}
