//! Expressions in x, y, z for user-defined metamaterials, compiled to a tape
//! and evaluated with forward-mode automatic derivatives.
//!
//! Scene files describe media by formulas (an index `n`, six metric
//! components, or a transform Φ, Φ⁻¹ and an SDF). [`Expr::parse`] compiles
//! one formula; [`Expr::eval`], [`Expr::eval_grad`] and [`Expr::eval_hessian`]
//! give its value, gradient and Hessian, exact to rounding (no finite
//! differences): the same tape runs over `f64`, [`dual::Dual3`] or
//! [`dual::HyperDual3`].
//!
//! ```
//! use glam::DVec3;
//! use metarender_expr::Expr;
//!
//! let n = Expr::parse("sqrt(2 - x^2 - y^2 - z^2)")?; // the Luneburg lens
//! let p = DVec3::new(0.5, 0.0, 0.0);
//! let (v, grad) = n.eval_grad(p);
//! assert!((v - 1.75f64.sqrt()).abs() < 1e-15);
//! assert!((grad - (-p / v)).length() < 1e-15);
//! # Ok::<(), metarender_expr::ExprError>(())
//! ```
//!
//! # Language
//! - Numbers `1`, `2.5`, `.5`, `1e-3`; variables `x`, `y`, `z` (relative to the
//!   medium's centre); `r` = `sqrt(x^2 + y^2 + z^2)`; constants `pi`, `e`.
//! - `+ - * /`, `^` (right-associative; binds tighter than unary minus, so
//!   `-x^2 = -(x^2)` and `2^3^2 = 2^9`), unary `-` and `+`, parentheses.
//! - Functions: `sqrt exp ln log` (natural) `log10 sin cos tan asin acos atan
//!   sinh cosh tanh abs` of one argument; `atan2(y, x)`, `min(a, b)`,
//!   `max(a, b)`, `pow(a, b)` (= `a^b`), `hypot(a, b)` of two.
//! - `r` is cheap: `x²+y²+z²` is computed once however often `r` appears, and
//!   even powers of `r` skip the square root (`r^2` is smooth at the origin;
//!   `r` itself has no derivative there and gives NaN).
//!
//! Errors ([`ExprError`]) carry the 1-based character column: unknown names
//! (the message lists the known ones), wrong argument counts, unbalanced
//! parentheses, trailing input, empty input, bad numbers and characters.
//!
//! # Compilation
//! The parser builds a hash-consed DAG (shared subexpressions are computed
//! once), folds constants and simplifies while it reads (`x^2` becomes one
//! multiply, other integer powers `powi`, `x^0.5` `sqrt`; nothing that could
//! change a value, so `x*0` stays). The compiler then orders the operations by
//! depth, so independent ones sit together and overlap in the CPU, allocates
//! registers with reuse, and emits a flat tape of `Copy` instructions with
//! constants as immediates and x, y, z as direct operands. Evaluation is one
//! `match` per instruction over a stack register file: no allocation, no
//! hashing, no dynamic dispatch, no tree walking. `docs/benchmarks.md` gives the
//! cost against hand-written Rust.

//! # Why not a parsing crate
//! `exmex` (the obvious candidate: parsing plus symbolic `partial`) was
//! considered and not used. Its `FlatEx` orders variables alphabetically by
//! those that *appear* (so `y + z` takes `[y, z]`), evaluates through operator
//! function pointers returning `Result`, and derives each partial as a separate
//! expression: a gradient is four evaluations and a Hessian ten, sharing no
//! work; its errors carry no column; and its evaluator is generic over float
//! types, not over our dual numbers. The grammar here is small (about 300
//! lines, with column-exact errors), and owning it lets the parser emit the
//! tape directly, so the whole pipeline is one crate with no dependencies
//! beyond `glam` and `thiserror`.

#![deny(unsafe_code)]

mod compile;
pub mod dual;
mod parse;
mod tape;

#[cfg(test)]
mod tests;

use glam::{DMat3, DVec3};

use crate::dual::{Dual3, HyperDual3, Scalar};
use crate::tape::{Output, Tape};

/// A parse or compile error, with the 1-based character column in the source.
///
/// Displays as `"{message} at column {column}"`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{message} at column {column}")]
pub struct ExprError {
    /// 1-based character (not byte) column in the source where the problem is.
    pub column: usize,
    /// What went wrong, lower case, e.g. "unknown name `q` (known: x, y, …)".
    pub message: String,
}

/// A compiled expression in x, y, z.
///
/// Cheap to evaluate from many threads at once (`Send + Sync`, evaluation
/// takes `&self` and allocates nothing).
#[derive(Debug, Clone, PartialEq)]
pub struct Expr {
    source: String,
    tape: Tape,
}

impl Expr {
    /// Parse and compile an expression in the variables x, y, z.
    ///
    /// # Errors
    /// An [`ExprError`] with the column of the first problem: an unknown name,
    /// a wrong number of arguments, unbalanced parentheses, input after a
    /// complete expression, an empty expression, a malformed number or an
    /// unexpected character.
    pub fn parse(src: &str) -> Result<Expr, ExprError> {
        let (builder, root) = parse::parse(src)?;
        let tape = builder
            .finish(root)
            .map_err(|message| ExprError { column: 1, message })?;
        Ok(Expr {
            source: src.to_string(),
            tape,
        })
    }

    /// The value at `p`.
    #[inline]
    pub fn eval(&self, p: DVec3) -> f64 {
        self.tape.run(|i| p[i])
    }

    /// The value and gradient at `p`.
    #[inline]
    pub fn eval_grad(&self, p: DVec3) -> (f64, DVec3) {
        let u = self.tape.run(|i| Dual3::variable(p[i], i));
        (u.value(), u.grad())
    }

    /// The value, gradient and Hessian (symmetric) at `p`.
    #[inline]
    pub fn eval_hessian(&self, p: DVec3) -> (f64, DVec3, DMat3) {
        let u = self.tape.run(|i| HyperDual3::variable(p[i], i));
        (u.v, u.g, u.hessian())
    }

    /// Evaluate at `(x, y, z)` over any [`dual::Scalar`], for callers that
    /// seed their own derivative directions.
    #[inline]
    pub fn eval_scalar<T: dual::Scalar>(&self, x: T, y: T, z: T) -> T {
        let xyz = [x, y, z];
        self.tape.run(|i| xyz[i])
    }

    /// The source text, as given to [`Expr::parse`].
    pub fn source(&self) -> &str {
        &self.source
    }

    /// True when the expression does not depend on x, y, z (after constant folding).
    ///
    /// Folding never changes a value, so `x*0` is *not* constant (it is NaN
    /// where `x` is infinite).
    pub fn is_constant(&self) -> bool {
        matches!(self.tape.out, Output::Const(_))
    }

    /// The value when [`Expr::is_constant`], else `None`.
    pub fn constant_value(&self) -> Option<f64> {
        match self.tape.out {
            Output::Const(c) => Some(c),
            Output::Reg(_) => None,
        }
    }

    /// The number of tape instructions, counting one load per variable used
    /// (0 for a constant).
    pub fn tape_len(&self) -> usize {
        self.tape.insts.len()
    }
}
