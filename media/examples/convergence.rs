//! Exit-point error against step count (RK4) and tolerance (DOPRI5), with metric
//! evaluations per ray, for the Pendry cloak (geodesic method; the exact answer is
//! the incident line, which the transformed-SDF method reproduces) and the
//! Luneburg lens (exact exit (1, 0, 0)).
//!
//! `cargo run --release -p metarender-media --example convergence`

use glam::DVec3;
use metarender_media::geodesic::Stepper;
use metarender_media::medium::{Medium, Status};
use metarender_media::spec::MediumSpec;

struct Case {
    name: &'static str,
    medium: Medium,
    /// (origin, direction, exact exit point)
    rays: Vec<(DVec3, DVec3, DVec3)>,
}

fn spec(json: &str) -> Medium {
    let s: MediumSpec = serde_json::from_str(json).expect("valid spec");
    s.build().expect("valid medium")
}

fn cases() -> Vec<Case> {
    let heights = [0.2, 0.5, 0.8];
    let cloak = spec(
        r#"{"medium": "pendry-cloak", "inner_radius": 0.5, "outer_radius": 1.0, "method": "geodesic"}"#,
    );
    let lune = spec(r#"{"medium": "luneburg", "radius": 1.0}"#);
    let line = |h: f64| {
        let x = (1.0f64 - h * h).sqrt();
        (DVec3::new(-x, h, 0.0), DVec3::X, DVec3::new(x, h, 0.0))
    };
    let focus = |h: f64| {
        let x = (1.0f64 - h * h).sqrt();
        (DVec3::new(-x, h, 0.0), DVec3::X, DVec3::X)
    };
    vec![
        Case {
            name: "pendry-cloak (R1 = 0.5, R2 = 1), h = 0.2, 0.5, 0.8",
            medium: cloak,
            rays: heights.iter().map(|&h| line(h)).collect(),
        },
        Case {
            name: "luneburg (R = 1), b = 0.2, 0.5, 0.8",
            medium: lune,
            rays: heights.iter().map(|&h| focus(h)).collect(),
        },
    ]
}

/// Max exit error over the rays and mean evaluations and steps per ray.
fn measure(m: &Medium, rays: &[(DVec3, DVec3, DVec3)]) -> (f64, f64, f64) {
    let (mut err, mut evals, mut steps) = (0.0f64, 0.0, 0.0);
    for (o, d, want) in rays {
        let t = m.transport(*o, *d, &mut |_| None).expect("transport");
        let e = if t.status == Status::Exited {
            (t.position - *want).length()
        } else {
            f64::INFINITY
        };
        err = err.max(e);
        evals += t.evals as f64;
        steps += t.steps as f64;
    }
    let n = rays.len() as f64;
    (err, evals / n, steps / n)
}

fn main() {
    for case in cases() {
        println!("## {}\n", case.name);
        println!("RK4 (fixed step h in the affine parameter)\n");
        println!("| h | steps/ray | evals/ray | max exit error | observed order |");
        println!("|---|---|---|---|---|");
        let mut prev: Option<(f64, f64)> = None;
        for k in 0..8 {
            let h = 0.1 / 2f64.powi(k);
            let mut m = case.medium.clone();
            m.geodesic.integrator = Stepper::Rk4 { step: h };
            m.geodesic.max_drift = f64::INFINITY; // measure inaccurate runs too
            m.record_path = false;
            let (err, evals, steps) = measure(&m, &case.rays);
            let order = prev
                .map(|(ph, pe)| format!("{:.2}", (pe / err).ln() / (ph / h).ln()))
                .unwrap_or_default();
            println!("| {h:.3e} | {steps:.0} | {evals:.0} | {err:.2e} | {order} |");
            prev = Some((h, err));
        }
        println!("\nDOPRI5 (rtol = atol = tol)\n");
        println!("| tol | steps/ray | evals/ray | max exit error |");
        println!("|---|---|---|---|");
        for k in 3..=12 {
            let tol = 10f64.powi(-k);
            let mut m = case.medium.clone();
            m.geodesic.integrator = Stepper::Dopri5 {
                rtol: tol,
                atol: tol,
                max_step: 0.25,
            };
            m.geodesic.max_drift = f64::INFINITY;
            m.record_path = false;
            let (err, evals, steps) = measure(&m, &case.rays);
            println!("| 1e-{k} | {steps:.0} | {evals:.0} | {err:.2e} |");
        }
        // the transformed-SDF answer for the cloak, for reference
        if case.name.starts_with("pendry") {
            let mut m = case.medium.clone();
            m.method = metarender_media::medium::Method::TransformedSdf;
            let (err, _, steps) = measure(&m, &case.rays);
            println!(
                "\ntransformed-SDF marching (exact line): {steps:.0} steps/ray, max exit error {err:.2e}"
            );
        }
        println!();
    }
}
