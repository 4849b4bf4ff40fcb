//! Tests: values against Rust closures, derivatives against analytic formulas
//! and (test-only) central differences, every error class with its column,
//! precedence, folding and the shape of the compiled tape.

use glam::{DMat3, DVec3};
use proptest::prelude::*;

use crate::dual::{Dual3, HyperDual3, Scalar};
use crate::tape::{Op, Output};
use crate::{Expr, ExprError};

/// Assert `|got - want| <= eps * max(1, |want|)`, printing both and the difference.
macro_rules! assert_close {
    ($got:expr, $want:expr, $eps:expr $(, $($ctx:tt)+)?) => {{
        let (got, want, eps): (f64, f64, f64) = ($got, $want, $eps);
        let tol = eps * want.abs().max(1.0);
        assert!(
            (got - want).abs() <= tol || (got.is_nan() && want.is_nan()),
            "got {got:e}, want {want:e}, diff {:e} > tol {tol:e}{}",
            (got - want).abs(),
            { let _s = String::new(); $( let _s = format!(" ({})", format!($($ctx)+)); )? _s }
        );
    }};
}

fn assert_vec_close(got: DVec3, want: DVec3, eps: f64, ctx: &str) {
    for i in 0..3 {
        assert_close!(got[i], want[i], eps, "{ctx}, component {i}");
    }
}

fn assert_mat_close(got: DMat3, want: DMat3, eps: f64, ctx: &str) {
    for c in 0..3 {
        for r in 0..3 {
            assert_close!(
                got.col(c)[r],
                want.col(c)[r],
                eps,
                "{ctx}, entry ({r}, {c})"
            );
        }
    }
}

/// xorshift64*: seeded, so failures reproduce.
struct Rng(u64);

impl Rng {
    fn next_f64(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }

    /// A point in the cube [-h, h]³.
    fn point(&mut self, h: f64) -> DVec3 {
        DVec3::new(self.next_f64(), self.next_f64(), self.next_f64()) * (2.0 * h) - h
    }
}

fn parse(src: &str) -> Expr {
    Expr::parse(src).unwrap_or_else(|e| panic!("`{src}` should parse: {e}"))
}

type F = fn(DVec3) -> f64;

/// Expressions and the same function in Rust; all defined on [-0.9, 0.9]³.
fn cases() -> Vec<(&'static str, F)> {
    vec![
        ("sqrt(2 - x^2 - y^2 - z^2)", |p| {
            (2.0 - p.x * p.x - p.y * p.y - p.z * p.z).sqrt()
        }),
        ("sqrt(2 - r^2)", |p| (2.0 - p.length_squared()).sqrt()),
        ("2 / (1 + r^2)", |p| 2.0 / (1.0 + p.length_squared())),
        ("sqrt(2/(r + 0.1) - 1)", |p| {
            (2.0 / (p.length() + 0.1) - 1.0).sqrt()
        }),
        ("1 + 0.2*x^2", |p| 1.0 + 0.2 * p.x * p.x),
        ("x*y*z - 3*x + 0.5", |p| p.x * p.y * p.z - 3.0 * p.x + 0.5),
        ("x^3 - 2*y^4 + z^5", |p| {
            p.x.powi(3) - 2.0 * p.y.powi(4) + p.z.powi(5)
        }),
        ("(x + 2)^-2", |p| (p.x + 2.0).powi(-2)),
        ("(x + 2)^1.5 + (y + 1)^0.5", |p| {
            (p.x + 2.0).powf(1.5) + (p.y + 1.0).sqrt()
        }),
        ("pow(x + 2, y)", |p| (p.x + 2.0).powf(p.y)),
        ("2^x + e^y", |p| 2f64.powf(p.x) + p.y.exp()),
        ("exp(-x^2 - y^2)", |p| (-p.x * p.x - p.y * p.y).exp()),
        ("ln(2 + x) + log(3 + y) - log10(4 + z)", |p| {
            (2.0 + p.x).ln() + (3.0 + p.y).ln() - (4.0 + p.z).log10()
        }),
        ("sin(x) * cos(y) + tan(z)", |p| {
            p.x.sin() * p.y.cos() + p.z.tan()
        }),
        ("asin(x) + acos(y) + atan(z)", |p| {
            p.x.asin() + p.y.acos() + p.z.atan()
        }),
        ("atan2(y, x + 2)", |p| p.y.atan2(p.x + 2.0)),
        ("atan2(y, x)", |p| p.y.atan2(p.x)),
        ("sinh(x) + cosh(y) * tanh(z)", |p| {
            p.x.sinh() + p.y.cosh() * p.z.tanh()
        }),
        ("abs(x - y) + abs(z)", |p| (p.x - p.y).abs() + p.z.abs()),
        ("min(x, y) + max(y, z) * 2", |p| {
            p.x.min(p.y) + p.y.max(p.z) * 2.0
        }),
        ("hypot(x, y) + hypot(z, 1)", |p| {
            p.x.hypot(p.y) + p.z.hypot(1.0)
        }),
        ("x / (y + 2) / (z + 3)", |p| p.x / (p.y + 2.0) / (p.z + 3.0)),
        ("1 / (x + 2)", |p| 1.0 / (p.x + 2.0)),
        ("3 / (x + 2) - 4 / (y - 2)", |p| {
            3.0 / (p.x + 2.0) - 4.0 / (p.y - 2.0)
        }),
        ("-x^2 + --y", |p| -(p.x * p.x) + p.y),
        ("pi * r + e", |p| {
            std::f64::consts::PI * p.length() + std::f64::consts::E
        }),
        ("r^4 - r^3 + r", |p| {
            let r = p.length();
            r.powi(4) - r.powi(3) + r
        }),
        ("(x - y) * (x + y) / (1 + z*z)", |p| {
            (p.x - p.y) * (p.x + p.y) / (1.0 + p.z * p.z)
        }),
        ("sqrt(x^2 + 1) * sin(3*y - z) / (2 + cos(x*z))", |p| {
            (p.x * p.x + 1.0).sqrt() * (3.0 * p.y - p.z).sin() / (2.0 + (p.x * p.z).cos())
        }),
        ("exp(sin(x)) ^ 2", |p| p.x.sin().exp().powi(2)),
        ("0.5*x + 1e-3*y - .25*z + 2.5e+1", |p| {
            0.5 * p.x + 1e-3 * p.y - 0.25 * p.z + 25.0
        }),
    ]
}

#[test]
fn values_match_rust_closures_on_random_points() {
    let mut rng = Rng(0x5EED_0001);
    for (src, f) in cases() {
        let e = parse(src);
        assert_eq!(e.source(), src);
        for _ in 0..300 {
            let p = rng.point(0.9);
            // a few ulps: the tape may reassociate nothing, but powi/powf differ
            assert_close!(e.eval(p), f(p), 1e-13, "`{src}` at {p}");
        }
    }
}

#[test]
fn value_is_the_same_in_all_three_modes() {
    let mut rng = Rng(0x5EED_0002);
    for (src, _) in cases() {
        let e = parse(src);
        for _ in 0..50 {
            let p = rng.point(0.9);
            let v = e.eval(p);
            assert_close!(e.eval_grad(p).0, v, 1e-15, "`{src}` grad mode at {p}");
            assert_close!(e.eval_hessian(p).0, v, 1e-15, "`{src}` hessian mode at {p}");
            let (_, g) = e.eval_grad(p);
            assert_vec_close(e.eval_hessian(p).1, g, 1e-14, src);
        }
    }
}

/// Central difference of `f` along axis `i` with step `h` (test-only oracle).
fn central<T>(f: impl Fn(DVec3) -> T, p: DVec3, i: usize, h: f64) -> (T, T) {
    let mut d = DVec3::ZERO;
    d[i] = h;
    (f(p + d), f(p - d))
}

#[test]
fn derivatives_match_central_differences() {
    // h = 1e-5 gives truncation ~h²·f''' ≈ 1e-10 and rounding ~1e-16/h ≈ 1e-11;
    // a tolerance of 1e-6 (relative to max(1, |∂f|)) leaves a wide margin yet
    // catches any wrong derivative rule, whose error is O(1).
    const H: f64 = 1e-5;
    const TOL: f64 = 1e-6;
    let mut rng = Rng(0x5EED_0003);
    for (src, _) in cases() {
        let e = parse(src);
        for _ in 0..40 {
            let p = rng.point(0.8);
            // min, max, abs, atan2 have kinks; skip points within 2h of them
            let near_kink = (p.x - p.y).abs() < 1e-3
                || (p.y - p.z).abs() < 1e-3
                || p.z.abs() < 1e-3
                || p.x.hypot(p.y) < 1e-2;
            if near_kink {
                continue;
            }
            let (_, g, hess) = e.eval_hessian(p);
            for i in 0..3 {
                let (fp, fm) = central(|q| e.eval(q), p, i, H);
                assert_close!(g[i], (fp - fm) / (2.0 * H), TOL, "`{src}` ∂{i} at {p}");
                let ((_, gp), (_, gm)) = central(|q| e.eval_grad(q), p, i, H);
                let fd = (gp - gm) / (2.0 * H);
                for j in 0..3 {
                    assert_close!(hess.col(i)[j], fd[j], TOL, "`{src}` ∂{i}∂{j} at {p}");
                }
            }
        }
    }
}

#[test]
fn luneburg_gradient_and_hessian_are_analytic() {
    // n = sqrt(2 - |p|²): ∇n = -p/n, H = -(I/n + p pᵀ/n³)
    let mut rng = Rng(0x5EED_0004);
    for src in [
        "sqrt(2 - x^2 - y^2 - z^2)",
        "sqrt(2 - r^2)",
        "(2 - r*r)^0.5",
    ] {
        let e = parse(src);
        for _ in 0..200 {
            let p = rng.point(0.7);
            let n = (2.0 - p.length_squared()).sqrt();
            let (v, g, h) = e.eval_hessian(p);
            assert_close!(v, n, 1e-15, "{src}");
            assert_vec_close(g, -p / n, 1e-14, src);
            let want = DMat3::from_diagonal(DVec3::splat(-1.0 / n))
                - DMat3::from_cols(p * p.x, p * p.y, p * p.z) / (n * n * n);
            assert_mat_close(h, want, 1e-13, src);
            assert_eq!(h, h.transpose(), "{src}: Hessian is symmetric");
        }
    }
}

#[test]
fn elementary_derivatives_are_analytic() {
    // (expression, gradient, Hessian) written out by hand
    type G = fn(DVec3) -> DVec3;
    type Hm = fn(DVec3) -> DMat3;
    let table: Vec<(&str, G, Hm)> = vec![
        (
            "sin(x) * y * exp(z)",
            |p| {
                let ez = p.z.exp();
                DVec3::new(p.x.cos() * p.y * ez, p.x.sin() * ez, p.x.sin() * p.y * ez)
            },
            |p| {
                let (s, c, ez) = (p.x.sin(), p.x.cos(), p.z.exp());
                DMat3::from_cols(
                    DVec3::new(-s * p.y * ez, c * ez, c * p.y * ez),
                    DVec3::new(c * ez, 0.0, s * ez),
                    DVec3::new(c * p.y * ez, s * ez, s * p.y * ez),
                )
            },
        ),
        (
            "x^3 * y^2",
            |p| DVec3::new(3.0 * p.x * p.x * p.y * p.y, 2.0 * p.x.powi(3) * p.y, 0.0),
            |p| {
                let (x, y) = (p.x, p.y);
                DMat3::from_cols(
                    DVec3::new(6.0 * x * y * y, 6.0 * x * x * y, 0.0),
                    DVec3::new(6.0 * x * x * y, 2.0 * x.powi(3), 0.0),
                    DVec3::ZERO,
                )
            },
        ),
        (
            "atan2(y, x)",
            |p| {
                let r2 = p.x * p.x + p.y * p.y;
                DVec3::new(-p.y / r2, p.x / r2, 0.0)
            },
            |p| {
                let (x, y) = (p.x, p.y);
                let r4 = (x * x + y * y).powi(2);
                DMat3::from_cols(
                    DVec3::new(2.0 * x * y / r4, (y * y - x * x) / r4, 0.0),
                    DVec3::new((y * y - x * x) / r4, -2.0 * x * y / r4, 0.0),
                    DVec3::ZERO,
                )
            },
        ),
        (
            "hypot(x, z)",
            |p| {
                let h = p.x.hypot(p.z);
                DVec3::new(p.x / h, 0.0, p.z / h)
            },
            |p| {
                let h3 = p.x.hypot(p.z).powi(3);
                DMat3::from_cols(
                    DVec3::new(p.z * p.z / h3, 0.0, -p.x * p.z / h3),
                    DVec3::ZERO,
                    DVec3::new(-p.x * p.z / h3, 0.0, p.x * p.x / h3),
                )
            },
        ),
        (
            "pow(x + 2, y)",
            |p| {
                let (a, b) = (p.x + 2.0, p.y);
                DVec3::new(b * a.powf(b - 1.0), a.powf(b) * a.ln(), 0.0)
            },
            |p| {
                let (a, b) = (p.x + 2.0, p.y);
                let l = a.ln();
                let xy = a.powf(b - 1.0) * (1.0 + b * l);
                DMat3::from_cols(
                    DVec3::new(b * (b - 1.0) * a.powf(b - 2.0), xy, 0.0),
                    DVec3::new(xy, a.powf(b) * l * l, 0.0),
                    DVec3::ZERO,
                )
            },
        ),
        (
            "1 / (1 + r^2)",
            |p| -2.0 * p / (1.0 + p.length_squared()).powi(2),
            |p| {
                let d = 1.0 + p.length_squared();
                DMat3::from_diagonal(DVec3::splat(-2.0 / (d * d)))
                    + DMat3::from_cols(p * p.x, p * p.y, p * p.z) * (8.0 / (d * d * d))
            },
        ),
        (
            "ln(2 + x*y) + z^2",
            |p| {
                let d = 2.0 + p.x * p.y;
                DVec3::new(p.y / d, p.x / d, 2.0 * p.z)
            },
            |p| {
                let d = 2.0 + p.x * p.y;
                let xy = 1.0 / d - p.x * p.y / (d * d);
                DMat3::from_cols(
                    DVec3::new(-p.y * p.y / (d * d), xy, 0.0),
                    DVec3::new(xy, -p.x * p.x / (d * d), 0.0),
                    DVec3::new(0.0, 0.0, 2.0),
                )
            },
        ),
    ];
    let mut rng = Rng(0x5EED_0005);
    for (src, grad, hess) in table {
        let e = parse(src);
        for _ in 0..200 {
            let p = rng.point(0.9);
            if p.x.hypot(p.y) < 1e-3 || p.x.hypot(p.z) < 1e-3 {
                continue;
            }
            let (_, g) = e.eval_grad(p);
            assert_vec_close(g, grad(p), 1e-13, src);
            let (_, g2, h) = e.eval_hessian(p);
            assert_vec_close(g2, grad(p), 1e-13, src);
            assert_mat_close(h, hess(p), 1e-12, src);
        }
    }
}

#[test]
fn precedence_and_associativity() {
    let at = |src: &str, p: DVec3| parse(src).eval(p);
    let p = DVec3::new(3.0, 2.0, -1.0);
    let cases: &[(&str, f64)] = &[
        ("-x^2", -9.0), // ^ binds tighter than unary minus
        ("(-x)^2", 9.0),
        ("2^3^2", 512.0), // right-associative
        ("(2^3)^2", 64.0),
        ("2^-1", 0.5),               // signed exponent
        ("2^-y^2", 2f64.powf(-4.0)), // = 2^(-(y^2))
        ("2+3*4", 14.0),
        ("(2+3)*4", 20.0),
        ("2*3+4", 10.0),
        ("8/4/2", 1.0), // left-associative
        ("2-3-4", -5.0),
        ("2-(3-4)", 3.0),
        ("x*y^2", 12.0),
        ("-x*y", -6.0),
        ("x - -y", 5.0),
        ("+x", 3.0),
        ("--x", 3.0),
        ("-2^2", -4.0),
        ("x/y*z", -1.5),
        ("2*x^2/y", 9.0),
        ("1 - x^2 - y^2 - z^2", -13.0),
        ("pow(2, 3)", 8.0),
        ("pi", std::f64::consts::PI),
        ("e", std::f64::consts::E),
        ("r", 14f64.sqrt()),
        ("  x\t+\ny ", 5.0),
    ];
    for &(src, want) in cases {
        assert_close!(at(src, p), want, 1e-15, "`{src}`");
    }
}

#[track_caller]
fn assert_error(src: &str, column: usize, needle: &str) {
    match Expr::parse(src) {
        Ok(_) => panic!("`{src}` should not parse"),
        Err(e) => {
            assert_eq!(e.column, column, "`{src}`: column of {e:?}");
            assert!(
                e.message.contains(needle),
                "`{src}`: message {:?} should contain {needle:?}",
                e.message
            );
            // Display carries both
            assert_eq!(e.to_string(), format!("{} at column {column}", e.message));
        }
    }
}

#[test]
fn every_error_class_reports_its_column() {
    // unknown identifier, listing the known names
    assert_error("x + foo", 5, "unknown name `foo`");
    assert_error("x + foo", 5, "known: x, y, z, r, pi, e, sqrt");
    assert_error("X", 1, "unknown name `X`");
    // columns count characters, not bytes
    assert_error("é + é + q", 1, "unknown name `é`");
    assert_error("1 + 2 + é", 9, "unknown name `é`");
    // wrong arity
    assert_error("atan2(y)", 1, "`atan2` takes 2 arguments, found 1");
    assert_error("x + sin(x, y)", 5, "`sin` takes 1 argument, found 2");
    assert_error("min(1, 2, 3)", 1, "takes 2 arguments, found 3");
    assert_error("sqrt", 1, "`sqrt` is a function");
    assert_error("2 * x(3)", 6, "`x` is not a function");
    // unbalanced parentheses
    assert_error("(x + 1", 1, "unclosed parenthesis");
    assert_error("2 * (x + (y - 1)", 5, "unclosed parenthesis");
    assert_error("sin(x", 4, "unclosed parenthesis");
    assert_error("x + 1)", 6, "unmatched `)`");
    assert_error("(x))", 4, "unmatched `)`");
    assert_error("()", 2, "empty parentheses");
    // trailing input
    assert_error("x y", 3, "after a complete expression");
    assert_error("2 x", 3, "after a complete expression");
    assert_error("sin(x) 3", 8, "after a complete expression");
    // empty
    assert_error("", 1, "empty expression");
    assert_error("   ", 1, "empty expression");
    // missing operands
    assert_error("x +", 4, "found end of input");
    assert_error("x * * y", 5, "found `*`");
    assert_error("x ** 2", 4, "write powers as x^2");
    assert_error("sin(,x)", 5, "found `,`");
    assert_error("atan2(y x)", 9, "expected `)` or an operator, found `x`");
    // bad numbers and characters
    assert_error("1.2.3 + x", 1, "invalid number `1.2.3`");
    assert_error("x + 2e", 5, "invalid number `2e`");
    assert_error("x + 1e+", 5, "invalid number `1e+`");
    assert_error("x # y", 3, "unexpected character `#`");
    assert_error("x = 1", 3, "unexpected character `=`");
}

#[test]
fn nesting_is_bounded_not_a_stack_overflow() {
    let deep = format!("{}x{}", "(".repeat(10_000), ")".repeat(10_000));
    assert_error(&deep, 201, "nested too deeply");
    let signs = format!("{}x", "-".repeat(10_000));
    assert_error(&signs, 201, "nested too deeply");
    // moderate nesting is fine
    let ok = format!("{}x{}", "(".repeat(150), ")".repeat(150));
    assert_eq!(parse(&ok).eval(DVec3::new(0.25, 0.0, 0.0)), 0.25);
}

#[test]
fn constants_fold() {
    for (src, want) in [
        ("2*pi", std::f64::consts::TAU),
        ("sin(1) + e^2", 1f64.sin() + 2f64.exp()),
        ("sqrt(16) - 2^3^2 / 4", 4.0 - 128.0),
        ("atan2(1, 1) * 4", std::f64::consts::PI),
        ("min(3, hypot(3, 4))", 3.0),
    ] {
        let e = parse(src);
        assert!(e.is_constant(), "`{src}` folds");
        assert_eq!(e.tape_len(), 0, "`{src}` has no tape");
        assert_close!(e.constant_value().unwrap(), want, 1e-15, "`{src}`");
        let (v, g, h) = e.eval_hessian(DVec3::new(0.3, 0.2, 0.1));
        assert_close!(v, want, 1e-15, "`{src}`");
        assert_eq!(g, DVec3::ZERO);
        assert_eq!(h, DMat3::ZERO);
    }
    // value-changing rewrites are not done: x*0 is NaN at x = inf, x - x too
    for src in ["x*0", "x - x", "y/y"] {
        assert!(!parse(src).is_constant(), "`{src}` is left alone");
        assert!(parse(src).eval(DVec3::splat(f64::INFINITY)).is_nan());
    }
    assert!(!parse("x").is_constant());
    assert_eq!(parse("x").tape_len(), 1, "a bare variable is one load");
    assert_eq!(
        parse("z").eval_grad(DVec3::new(1.0, 2.0, 3.0)),
        (3.0, DVec3::Z)
    );
    // constants fold inside larger expressions: one instruction, an immediate
    let e = parse("x * (2 + 3) * sqrt(4)");
    assert_eq!(ops("x * (2 + 3) * sqrt(4)").len(), 2);
    assert_eq!(e.eval(DVec3::X), 10.0);
}

/// The compiled operations of `src`, without variable loads (only a bare variable has one).
fn ops(src: &str) -> Vec<Op> {
    parse(src)
        .tape
        .insts
        .iter()
        .map(|i| i.op)
        .filter(|op| !matches!(op, Op::Var(_)))
        .collect()
}

#[test]
fn integer_powers_compile_to_multiplies() {
    assert_eq!(ops("x^2"), vec![Op::Square(0)]);
    assert_eq!(ops("x*x"), vec![Op::Square(0)]);
    assert_eq!(ops("pow(y, 2)"), vec![Op::Square(1)]);
    assert_eq!(ops("z^3"), vec![Op::PowI(2, 3)]);
    assert_eq!(ops("x^-1"), vec![Op::Recip(0)]);
    assert_eq!(ops("x^0.5"), vec![Op::Sqrt(0)]);
    assert_eq!(ops("x^1"), vec![]);
    assert!(parse("x^0").is_constant());
    assert_eq!(ops("x^1.5"), vec![Op::PowC(0, 1.5)]);
    assert_eq!(ops("e^x"), vec![Op::Exp(0)]);
    // the Luneburg index: (((2 - x²) - y²) - z²), squares fused, then one sqrt
    let lun = ops("sqrt(2 - x^2 - y^2 - z^2)");
    assert_eq!(
        lun,
        vec![
            Op::CSubSq(2.0, 0),
            Op::SubSq(3, 1),
            Op::SubSq(3, 2),
            Op::Sqrt(3)
        ]
    );
    assert!(
        lun.iter()
            .all(|op| !matches!(op, Op::Pow(..) | Op::PowC(..) | Op::PowI(..)))
    );
    // the constant 2 is an immediate, not a register
    assert!(!lun.iter().any(|op| matches!(op, Op::Const(_))));
    // a square used twice is fused into both users (a multiply is cheaper
    // than a register round trip), and each result is the same as unfused
    assert_eq!(ops("x^2 + y - x^2"), vec![Op::AddSq(1, 0), Op::SubSq(3, 0)]);
    assert_eq!(
        parse("x^2 + y - x^2").eval(DVec3::new(0.1, 0.3, 0.0)),
        (0.3 + 0.1 * 0.1) - 0.1 * 0.1
    );
    // values agree with powi at negative bases too
    let e = parse("x^3 + x^2 + x^-2");
    let x = -1.7f64;
    assert_close!(
        e.eval(DVec3::new(x, 0.0, 0.0)),
        x.powi(3) + x * x + x.powi(-2),
        1e-15
    );
}

#[test]
fn r_is_shared_and_even_powers_skip_the_root() {
    // r^2 is x²+y²+z²: three squares and two adds, no sqrt, smooth at 0
    let e = parse("r^2");
    assert_eq!(
        ops("r^2"),
        vec![Op::Square(0), Op::AddSq(3, 1), Op::AddSq(3, 2)]
    );
    assert_eq!(e.tape_len(), 3, "variables are operands, not loads");
    assert!(!ops("r^2").iter().any(|op| matches!(op, Op::Sqrt(_))));
    let (v, g, h) = e.eval_hessian(DVec3::ZERO);
    assert_eq!((v, g), (0.0, DVec3::ZERO));
    assert_mat_close(h, DMat3::from_diagonal(DVec3::splat(2.0)), 1e-15, "r^2");
    // r used three times costs one sqrt
    let sqrts = ops("r + r*r + sin(r)")
        .iter()
        .filter(|op| matches!(op, Op::Sqrt(_)))
        .count();
    assert_eq!(sqrts, 1);
    assert_eq!(ops("r^4").len(), 4); // (x²+y²+z²)², not sqrt then powi
    // r has no derivative at the origin: NaN, as documented
    assert!(parse("r").eval_grad(DVec3::ZERO).1.x.is_nan());
    // and common subexpressions are shared in general
    assert_eq!(ops("sin(x*y) + sin(y*x)").len(), 3);
}

#[test]
fn registers_are_reused() {
    // a long sum needs a handful of registers, not one per term
    let src = (0..500)
        .map(|i| format!("{}*x^2", i + 1))
        .collect::<Vec<_>>()
        .join(" + ");
    let e = parse(&src);
    assert!(e.tape.n_regs <= 6, "{} registers", e.tape.n_regs);
    let want: f64 = (1..=500).map(|k| k as f64 * 0.25).sum();
    assert_close!(e.eval(DVec3::new(0.5, 0.0, 0.0)), want, 1e-14);
    // a wide balanced tree needs more but stays on the stack
    let mut s = String::from("x");
    for _ in 0..6 {
        s = format!("sin({s}) * cos({s} + y)");
    }
    let e = parse(&s);
    assert!(e.tape.n_regs <= crate::tape::MAX_STACK_REGS);
    assert!(matches!(e.tape.out, Output::Reg(_)));
    let p = DVec3::new(0.3, 0.7, 0.0);
    let mut want = p.x;
    for _ in 0..6 {
        want = want.sin() * (want + p.y).cos();
    }
    assert_close!(e.eval(p), want, 1e-14);
}

#[test]
fn heap_fallback_for_huge_register_files_gives_the_same_answer() {
    // hash-consing keeps every sin(k*x) live until the final products: > 64 registers
    let n = 80;
    let terms: Vec<String> = (1..=n).map(|k| format!("sin({k}*x + y)")).collect();
    let src = format!(
        "({}) * ({})",
        terms.join(" + "),
        terms.iter().rev().cloned().collect::<Vec<_>>().join(" * ")
    );
    let e = parse(&src);
    assert!(
        e.tape.n_regs > crate::tape::MAX_STACK_REGS,
        "{} registers",
        e.tape.n_regs
    );
    let p = DVec3::new(0.01, 0.2, 0.0);
    let s: Vec<f64> = (1..=n).map(|k| (k as f64 * p.x + p.y).sin()).collect();
    let want = s.iter().sum::<f64>() * s.iter().rev().product::<f64>();
    assert_close!(e.eval(p), want, 1e-12, "{} registers", e.tape.n_regs);
    let (_, g) = e.eval_grad(p);
    let (fp, fm) = central(|q| e.eval(q), p, 0, 1e-6);
    assert_close!(g.x, (fp - fm) / 2e-6, 1e-5);
}

#[test]
fn scalar_generic_code_matches_the_tape() {
    fn maxwell<T: Scalar>(x: T, y: T, z: T) -> T {
        (x * x + y * y + z * z + 1.0).rdiv(2.0)
    }
    let e = parse("2 / (1 + r^2)");
    let mut rng = Rng(0x5EED_0006);
    for _ in 0..100 {
        let p = rng.point(1.0);
        assert_close!(maxwell(p.x, p.y, p.z), e.eval(p), 1e-15);
        let [x, y, z] = Dual3::variables(p);
        let d = maxwell(x, y, z);
        assert_close!(d.value(), e.eval(p), 1e-15);
        assert_vec_close(d.grad(), e.eval_grad(p).1, 1e-15, "Dual3");
        let [x, y, z] = HyperDual3::variables(p);
        let hd = maxwell(x, y, z);
        assert_mat_close(hd.hessian(), e.eval_hessian(p).2, 1e-14, "HyperDual3");
        // eval_scalar with custom seeds: directional derivative along (1, 1, 0)
        let u = e.eval_scalar(
            Dual3::new(p.x, DVec3::X),
            Dual3::new(p.y, DVec3::X),
            Dual3::new(p.z, DVec3::ZERO),
        );
        let (_, g) = e.eval_grad(p);
        assert_close!(u.grad().x, g.x + g.y, 1e-14);
    }
}

#[test]
fn dual_division_and_reciprocal_agree() {
    let mut rng = Rng(0x5EED_0007);
    for _ in 0..100 {
        let p = rng.point(1.0) + DVec3::splat(2.0);
        let [x, y, z] = HyperDual3::variables(p);
        let a = (x * y + z) / (y * z);
        let b = (x * y + z) * (y * z).recip();
        assert_close!(a.v, b.v, 1e-15);
        assert_vec_close(a.g, b.g, 1e-14, "gradient");
        assert_mat_close(a.hessian(), b.hessian(), 1e-13, "hessian");
    }
}

#[test]
fn expr_is_send_sync_clone_debug() {
    fn check<T: Send + Sync + Clone + std::fmt::Debug + 'static>() {}
    check::<Expr>();
    check::<ExprError>();
    let e = parse("x + 1");
    let c = e.clone();
    assert_eq!(e, c);
    assert!(format!("{e:?}").contains("x + 1"));
}

proptest! {
    #[test]
    fn proptest_values_and_gradients(x in -0.8f64..0.8, y in -0.8f64..0.8, z in -0.8f64..0.8) {
        // |p|² ≤ 1.92 < 2, so the square root is real
        let p = DVec3::new(x, y, z);
        let e = parse("sqrt(2 - x^2 - y^2 - z^2) * sin(3*x - y) + exp(z) / (2 + cos(y))");
        let want = (2.0 - p.length_squared()).sqrt() * (3.0 * x - y).sin() + z.exp() / (2.0 + y.cos());
        let (v, g) = e.eval_grad(p);
        prop_assert!((v - want).abs() <= 1e-13 * want.abs().max(1.0), "value {} vs {}", v, want);
        for i in 0..3 {
            let (fp, fm) = central(|q| e.eval(q), p, i, 1e-5);
            let fd = (fp - fm) / 2e-5;
            prop_assert!((g[i] - fd).abs() <= 1e-6 * fd.abs().max(1.0), "∂{} {} vs {}", i, g[i], fd);
        }
    }

    #[test]
    fn proptest_hessian_is_symmetric_and_matches_gradient_differences(
        x in -0.9f64..0.9, y in -0.9f64..0.9, z in -0.9f64..0.9
    ) {
        let p = DVec3::new(x, y, z);
        let e = parse("x^3*y - atan(x*z) + hypot(y, 1 + z^2) / (1 + r^2)");
        let (_, _, h) = e.eval_hessian(p);
        for i in 0..3 {
            let ((_, gp), (_, gm)) = central(|q| e.eval_grad(q), p, i, 1e-5);
            let fd = (gp - gm) / 2e-5;
            for j in 0..3 {
                prop_assert!((h.col(i)[j] - fd[j]).abs() <= 1e-6 * fd[j].abs().max(1.0));
                prop_assert!((h.col(i)[j] - h.col(j)[i]).abs() <= 1e-14 * h.col(i)[j].abs().max(1.0));
            }
        }
    }

    #[test]
    fn proptest_parse_never_panics(s in "[xyzr0-9.+*/^(), -]{0,40}") {
        // errors are fine; panics are not, and every error column is in range
        if let Err(ExprError { column, .. }) = Expr::parse(&s) {
            prop_assert!(column >= 1 && column <= s.chars().count() + 1);
        }
    }
}

#[test]
fn independent_operations_are_scheduled_first() {
    // sin, cos, exp do not depend on each other; they come before the chain
    let o = ops("sin(x) * cos(y) + exp(z)");
    assert!(
        matches!(
            o[..],
            [Op::Sin(0), Op::Cos(1), Op::Exp(2), Op::Mul(..), Op::Add(..)]
        ),
        "{o:?}"
    );
}

#[test]
fn dual_powi_edge_exponents() {
    // x^0 = 1 with zero derivatives even at 0; x^1 = x; x^-2 at 2
    let [x, _, _] = HyperDual3::variables(DVec3::ZERO);
    assert_eq!(x.powi(0), HyperDual3::constant(1.0));
    let [x, _, _] = Dual3::variables(DVec3::new(2.0, 0.0, 0.0));
    assert_eq!(x.powi(1), x);
    let u = x.powi(-2);
    assert_close!(u.value(), 0.25, 1e-16);
    assert_close!(u.grad().x, -0.25, 1e-16);
    let [x, _, _] = HyperDual3::variables(DVec3::new(2.0, 0.0, 0.0));
    assert_close!(x.powi(-2).h[0], 6.0 / 16.0, 1e-16);
}
