//! Cost per geodesic step of media written as expressions against the same media
//! written in Rust, side by side in one run.
//!
//! `cargo run --release -p metarender-media --example expr_vs_rust`

use glam::{DMat3, DVec3};
use metarender_expr::Expr;
use metarender_media::expr_media::{ExprIndex, ExprMetric, ExprTransform};
use metarender_media::geodesic::{GeodesicOptions, Stepper, integrate};
use metarender_media::metric::{Isotropic, Luneburg, Metric, MetricGrad, PushForward};
use metarender_media::sdf::Sdf;
use metarender_media::transform::SineShear;
use std::hint::black_box;
use std::time::Instant;

/// g = (2 − r²) I written in Rust through the general (non-isotropic) metric path,
/// the fair counterpart of six metric expressions.
#[derive(Debug)]
struct RustLuneburgMetric;

impl Metric for RustLuneburgMetric {
    fn g(&self, x: DVec3) -> DMat3 {
        DMat3::from_diagonal(DVec3::splat(2.0 - x.length_squared()))
    }
    fn g_grad(&self, x: DVec3) -> (DMat3, MetricGrad) {
        let d = |k: f64| DMat3::from_diagonal(DVec3::splat(-2.0 * k));
        (self.g(x), [d(x.x), d(x.y), d(x.z)])
    }
}

/// An anisotropic metric written in Rust, the counterpart of the six expressions
/// `1 + 0.5*x^2`, `0.2*y*z`, `0.1*x`, `1.5 + 0.3*z^2`, `0`, `1 + 0.25*(x^2 + y^2)`.
#[derive(Debug)]
struct RustAnisotropic;

impl Metric for RustAnisotropic {
    fn g(&self, x: DVec3) -> DMat3 {
        self.g_grad(x).0
    }
    fn g_grad(&self, p: DVec3) -> (DMat3, MetricGrad) {
        let (x, y, z) = (p.x, p.y, p.z);
        let s = |xx: f64, xy: f64, xz: f64, yy: f64, yz: f64, zz: f64| {
            DMat3::from_cols(
                DVec3::new(xx, xy, xz),
                DVec3::new(xy, yy, yz),
                DVec3::new(xz, yz, zz),
            )
        };
        let g = s(
            1.0 + 0.5 * x * x,
            0.2 * y * z,
            0.1 * x,
            1.5 + 0.3 * z * z,
            0.0,
            1.0 + 0.25 * (x * x + y * y),
        );
        let dx = s(x, 0.0, 0.1, 0.0, 0.0, 0.5 * x);
        let dy = s(0.0, 0.2 * z, 0.0, 0.0, 0.0, 0.5 * y);
        let dz = s(0.0, 0.2 * y, 0.0, 0.6 * z, 0.0, 0.0);
        (g, [dx, dy, dz])
    }
}

/// Nanoseconds per accepted step over a fan of rays, one run.
fn ns_per_step(metric: &dyn Metric, integrator: Stepper) -> (f64, usize) {
    let sphere = Sdf::Sphere { radius: 1.0 };
    let opts = GeodesicOptions {
        integrator,
        max_steps: 1_000_000,
        boundary_tol: 1e-12,
        record_path: false,
        max_drift: f64::INFINITY,
    };
    let t0 = Instant::now();
    let mut steps = 0;
    for i in 0..16 {
        let b = (i as f64 + 0.5) / 16.0 * 0.9;
        let x0 = DVec3::new(-(1.0f64 - b * b).sqrt(), b, 0.0);
        let r =
            integrate(metric, &sphere, x0, DVec3::X, &opts, &mut |_, _| None).expect("integrates");
        steps += r.steps;
        black_box(r.x);
    }
    (t0.elapsed().as_nanos() as f64 / steps as f64, steps)
}

/// Many short interleaved runs (so machine load hits both alike): the minimum time
/// of each and the median of the paired ratios (robust to load bursts).
fn compare(e: &dyn Metric, r: &dyn Metric, i: Stepper) -> (f64, f64, f64) {
    let (mut be, mut br) = (f64::INFINITY, f64::INFINITY);
    let mut ratios = Vec::new();
    for _ in 0..151 {
        let (te, _) = ns_per_step(e, i);
        let (tr, _) = ns_per_step(r, i);
        be = be.min(te);
        br = br.min(tr);
        ratios.push(te / tr);
    }
    ratios.sort_by(f64::total_cmp);
    (be, br, ratios[ratios.len() / 2])
}

/// (description, expression medium, Rust medium)
type Pair = (&'static str, Box<dyn Metric>, Box<dyn Metric>);

fn main() {
    let p = |s: &str| Expr::parse(s).expect("valid expression");
    let pairs: Vec<Pair> = vec![
        (
            "index: n = sqrt(2 - x^2 - y^2 - z^2) vs built-in luneburg",
            Box::new(Isotropic(ExprIndex(p("sqrt(2 - x^2 - y^2 - z^2)")))),
            Box::new(Isotropic(Luneburg { radius: 1.0 })),
        ),
        (
            "metric: xx = yy = zz = 2 - r^2, off-diagonals 0 vs built-in luneburg",
            Box::new(ExprMetric::new(
                ["2 - r^2", "0", "0", "2 - r^2", "0", "2 - r^2"].map(p),
            )),
            Box::new(Isotropic(Luneburg { radius: 1.0 })),
        ),
        (
            "metric: g = (2 - r^2) I as a general metric (1 + 2 + 3 expressions) vs the same in Rust",
            Box::new(ExprMetric::new(
                [
                    "2 - r^2",
                    "0",
                    "0",
                    "2 - x^2 - y^2 - z^2",
                    "0",
                    "2 - (x^2 + y^2 + z^2)",
                ]
                .map(p),
            )),
            Box::new(RustLuneburgMetric),
        ),
        (
            "metric: six distinct anisotropic expressions vs the same in Rust",
            Box::new(ExprMetric::new(
                [
                    "1 + 0.5*x^2",
                    "0.2*y*z",
                    "0.1*x",
                    "1.5 + 0.3*z^2",
                    "0",
                    "1 + 0.25*(x^2 + y^2)",
                ]
                .map(p),
            )),
            Box::new(RustAnisotropic),
        ),
        (
            "transform: phi = (x + 0.3 sin 2y, y, z) vs built-in SineShear",
            Box::new(PushForward(ExprTransform {
                phi: [p("x + 0.3*sin(2*y)"), p("y"), p("z")],
                phi_inverse: [p("x - 0.3*sin(2*y)"), p("y"), p("z")],
            })),
            Box::new(PushForward(SineShear { a: 0.3, k: 2.0 })),
        ),
    ];
    // the raw cost of one gradient evaluation, for reference
    let e = p("sqrt(2 - x^2 - y^2 - z^2)");
    let lune = Luneburg { radius: 1.0 };
    let pts: Vec<DVec3> = (0..1000)
        .map(|i| DVec3::new(i as f64 * 7e-4, 0.3 - i as f64 * 2e-4, 0.1))
        .collect();
    let time = |f: &dyn Fn(DVec3) -> f64| {
        let mut best = f64::INFINITY;
        for _ in 0..20 {
            let t0 = Instant::now();
            let mut acc = 0.0;
            for _ in 0..100 {
                for q in &pts {
                    acc += f(black_box(*q));
                }
            }
            black_box(acc);
            best = best.min(t0.elapsed().as_nanos() as f64 / 1e5);
        }
        best
    };
    use metarender_media::metric::IndexField;
    let te = time(&|q| {
        let (v, g) = e.eval_grad(q);
        v + g.x
    });
    let tr = time(&|q| {
        let (v, g) = lune.n_grad(q);
        v + g.x
    });
    println!("n and ∇n of the Luneburg index: expression {te:.1} ns, Rust {tr:.1} ns per call\n");
    let rk4 = Stepper::Rk4 { step: 2e-3 };
    let dp = Stepper::Dopri5 {
        rtol: 1e-10,
        atol: 1e-10,
        max_step: 0.25,
    };
    println!(
        "| medium | RK4 expr ns/step | RK4 Rust ns/step | ratio of minima | median paired ratio | DOPRI5 expr ns/step | DOPRI5 Rust ns/step | ratio of minima | median paired ratio |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    for (name, e, r) in &pairs {
        let (te, tr, qr) = compare(e.as_ref(), r.as_ref(), rk4);
        let (de, dr, qd) = compare(e.as_ref(), r.as_ref(), dp);
        println!(
            "| {name} | {te:.0} | {tr:.0} | {:.2}× | {qr:.2}× | {de:.0} | {dr:.0} | {:.2}× | {qd:.2}× |",
            te / tr,
            de / dr
        );
    }
}
