//! Expression tape against hand-written Rust, side by side in one run.
//!
//! `cargo bench -p metarender-expr --bench expr`. Each case evaluates the same
//! 1024 seeded points in [-0.52, 0.52]³ many times and reports the best of
//! several rounds, in ns per evaluation, native and expression rounds
//! interleaved. Most rows feed independent points (throughput); the
//! "dependent chain" row makes each input depend on the previous gradient, as
//! the stages of a geodesic integrator do (latency).

use std::hint::black_box;
use std::time::Instant;

use glam::{DMat3, DVec3};
use metarender_expr::Expr;

const POINTS: usize = 1024;
const ROUNDS: usize = 7;
const REPS: usize = 2000;

fn points() -> Vec<DVec3> {
    // xorshift64*, seeded: the same points every run
    let mut s: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut next = || {
        s ^= s >> 12;
        s ^= s << 25;
        s ^= s >> 27;
        (s.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..POINTS)
        .map(|_| DVec3::new(next(), next(), next()) * 1.04 - 0.52)
        .collect()
}

/// ns per call of `f` over `pts`, one round.
fn round<R>(pts: &[DVec3], f: &mut impl FnMut(DVec3) -> R) -> f64 {
    let t = Instant::now();
    for _ in 0..REPS {
        for &p in pts {
            black_box(f(black_box(p)));
        }
    }
    t.elapsed().as_nanos() as f64 / (REPS * pts.len()) as f64
}

/// Best-of-`ROUNDS` ns per call of `native` and of `expr`, rounds interleaved
/// so load from other processes hits both alike.
fn pair<R, S>(
    pts: &[DVec3],
    mut native: impl FnMut(DVec3) -> R,
    mut expr: impl FnMut(DVec3) -> S,
) -> (f64, f64) {
    let (mut a, mut b) = (f64::INFINITY, f64::INFINITY);
    for _ in 0..ROUNDS {
        a = a.min(round(pts, &mut native));
        b = b.min(round(pts, &mut expr));
    }
    (a, b)
}

/// ns per call when each call's input depends on the previous gradient, as in
/// an integrator (latency, not throughput), best of `ROUNDS`, interleaved.
fn chained(
    pts: &[DVec3],
    mut native: impl FnMut(DVec3) -> (f64, DVec3),
    mut expr: impl FnMut(DVec3) -> (f64, DVec3),
) -> (f64, f64) {
    let one = |f: &mut dyn FnMut(DVec3) -> (f64, DVec3)| {
        let mut carry = DVec3::ZERO;
        let t = Instant::now();
        for _ in 0..REPS {
            for &p in pts {
                // the next point moves by ~1e-12 along the last gradient
                let (v, g) = f(p + carry);
                carry = g * 1e-12 + DVec3::splat(v * 1e-15);
            }
        }
        black_box(carry);
        t.elapsed().as_nanos() as f64 / (REPS * pts.len()) as f64
    };
    let (mut a, mut b) = (f64::INFINITY, f64::INFINITY);
    for _ in 0..ROUNDS {
        a = a.min(one(&mut native));
        b = b.min(one(&mut expr));
    }
    (a, b)
}

fn native_value(p: DVec3) -> f64 {
    (2.0 - p.length_squared()).sqrt()
}

fn native_grad(p: DVec3) -> (f64, DVec3) {
    // ∇n = -p / n
    let n = (2.0 - p.length_squared()).sqrt();
    (n, -p / n)
}

fn native_hessian(p: DVec3) -> (f64, DVec3, DMat3) {
    // H = -(I/n + p pᵀ/n³)
    let n = (2.0 - p.length_squared()).sqrt();
    let inv = 1.0 / n;
    let h = DMat3::from_diagonal(DVec3::splat(-inv))
        - DMat3::from_cols(p * p.x, p * p.y, p * p.z) * (inv * inv * inv);
    (n, -p * inv, h)
}

fn row(name: &str, (native, expr): (f64, f64)) {
    println!(
        "{name:<34} {native:>8.2} {expr:>8.2} {:>7.2}",
        expr / native
    );
}

fn main() {
    let pts = points();
    let src = "sqrt(2 - x^2 - y^2 - z^2)";
    let e = Expr::parse(src).expect("benchmark expression parses");
    let er = Expr::parse("sqrt(2 - r^2)").expect("benchmark expression parses");
    println!("expression: {src} ({} tape instructions)", e.tape_len());
    println!(
        "{:<34} {:>8} {:>8} {:>7}",
        "case (ns/eval)", "native", "expr", "ratio"
    );
    row("eval", pair(&pts, native_value, |p| e.eval(p)));
    row("eval_grad", pair(&pts, native_grad, |p| e.eval_grad(p)));
    row(
        "eval_grad, written sqrt(2 - r^2)",
        pair(&pts, native_grad, |p| er.eval_grad(p)),
    );
    row(
        "eval_grad, dependent chain",
        chained(&pts, native_grad, |p| e.eval_grad(p)),
    );
    row(
        "eval_hessian",
        pair(&pts, native_hessian, |p| e.eval_hessian(p)),
    );
}
