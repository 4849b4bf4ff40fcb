//! The oracles of docs/design.md §4 through the scene spec and [`crate::trace::trace`],
//! with both methods where both apply; each check states its tolerance.

use crate::interface::{Interaction, refract};
use crate::medium::{EventKind, Medium, Method};
use crate::spec::MediumSpec;
use crate::test_util::named_point;
use crate::trace::{FinalStatus, TraceError, TraceResult, trace};
use crate::transform::Transform;
use glam::{DMat3, DVec3};
use serde_json::{Value, json};

fn build(v: Value) -> Medium {
    let spec: MediumSpec = serde_json::from_value(v).expect("spec parses");
    spec.build().expect("spec builds")
}

/// Traces and round-trips through the §5 JSON text, checking its shape.
fn run(media: &[Medium], o: DVec3, d: DVec3) -> TraceResult {
    let r = trace(media, o, d).expect("trace succeeds");
    let text = serde_json::to_string(&r).unwrap();
    let v: Value = serde_json::from_str(&text).unwrap();
    let obj = v.as_object().unwrap();
    assert_eq!(obj.len(), 3, "{text}");
    for e in v["events"].as_array().unwrap() {
        let kind = e["kind"].as_str().unwrap();
        assert!(["enter", "exit", "refract", "reflect", "hit", "escape"].contains(&kind));
        assert!(e["object"].is_string() || kind == "escape");
        let dir: Vec<f64> = serde_json::from_value(e["direction"].clone()).unwrap();
        let len = dir.iter().map(|c| c * c).sum::<f64>().sqrt();
        assert!((len - 1.0).abs() < 1e-12, "unit directions: {len}");
        assert_eq!(e["position"].as_array().unwrap().len(), 3);
    }
    let st = v["final"]["status"].as_str().unwrap();
    assert!(["escaped", "hit", "max_steps"].contains(&st));
    assert!(
        v["path"]
            .as_array()
            .unwrap()
            .iter()
            .all(|p| p.as_array().unwrap().len() == 3)
    );
    serde_json::from_str(&text).unwrap()
}

fn v3(a: [f64; 3]) -> DVec3 {
    DVec3::from_array(a)
}

fn final_pd(r: &TraceResult) -> (DVec3, DVec3) {
    (v3(r.final_state.position), v3(r.final_state.direction))
}

/// Distance from p to the line o + t d (d unit).
fn line_dist(p: DVec3, o: DVec3, d: DVec3) -> f64 {
    let q = p - o;
    (q - d * q.dot(d)).length()
}

const METHODS: [&str; 2] = ["transformed-sdf", "geodesic"];

#[test]
fn snell_through_trace() {
    // oracle 1 via a constant isotropic metric n = 1.5 (tolerance 1e-12)
    let m = build(
        json!({"type": "medium", "medium": "metric", "name": "glass", "radius": 1.0,
        "xx": 2.25, "xy": 0, "xz": 0, "yy": 2.25, "yz": 0, "zz": 2.25}),
    );
    for b in [0.0, 0.3, 0.7, 0.95] {
        let r = run(std::slice::from_ref(&m), DVec3::new(-3.0, b, 0.0), DVec3::X);
        let enter = &r.events[0];
        assert_eq!(enter.kind, EventKind::Enter);
        let p = v3(enter.position);
        let n = p.normalize();
        let sin_i = DVec3::X.cross(n).length();
        let sin_t = v3(enter.direction).cross(n).length();
        assert_close!(sin_t * 1.5, sin_i, 1e-12);
        // a sphere returns the ray by symmetry: it leaves at the mirror angle
        let exit = r.events.iter().find(|e| e.kind == EventKind::Exit).unwrap();
        let ne = v3(exit.position).normalize();
        assert_close!(v3(exit.direction).cross(ne).length(), sin_i, 1e-10);
        assert_eq!(r.final_state.status, FinalStatus::Escaped);
    }
}

#[test]
fn total_external_reflection_near_the_rim_of_eq37() {
    // [Etter, fig. 8]: eq. 37 inside a unit sphere reflects near the rim (no transmitted root);
    // the reflected direction equals the interface law's (1e-12)
    let m = build(json!({"medium": "linear", "radius": 1.0,
        "matrix": [[0.75, 0.0, 0.1], [0.1, 0.85, 0.0], [0.7, -0.1, 0.85]]}));
    let a = crate::transform::Linear::etter_eq37().a;
    assert_close!(m.metric.g(DVec3::ZERO), a.transpose() * a, 1e-15);
    let mut reflections = 0;
    for i in 0..200 {
        let ang = i as f64 / 200.0 * std::f64::consts::TAU;
        let o = DVec3::new(-3.0, 0.995 * ang.cos(), 0.995 * ang.sin());
        let r = run(std::slice::from_ref(&m), o, DVec3::X);
        if r.events[0].kind == EventKind::Reflect {
            reflections += 1;
            let p = v3(r.events[0].position);
            let n = p.normalize();
            let Interaction::Reflected(want) =
                refract(&DMat3::IDENTITY, &(a.transpose() * a), -n, DVec3::X).unwrap()
            else {
                panic!("law must reflect here")
            };
            assert_close!(v3(r.events[0].direction), want.normalize(), 1e-12);
            assert!(v3(r.events[0].direction).dot(n) > 0.0);
        }
    }
    assert!(reflections > 0, "eq. 37 shows reflection near the rim");
}

/// The closed-form flat-space-in-disguise exit: refract at entry, straight virtual
/// line, exit where |Φ(x′)| = 1 (bisection to 1e-15), refract out.
fn disguise_closed_form(phi: &dyn Transform, o: DVec3, d: DVec3) -> (DVec3, DVec3) {
    let b = o.dot(d);
    let t = -b - (b * b - (o.length_squared() - 1.0)).sqrt();
    let xi = o + d * t;
    let g = |x: DVec3| {
        let j = phi.inverse_jacobian(x);
        j.transpose() * j
    };
    let w = refract(&DMat3::IDENTITY, &g(xi), -xi, d)
        .unwrap()
        .direction();
    let xv = phi.inverse(xi);
    let wv = phi.inverse_jacobian(xi) * w;
    let f = |s: f64| phi.forward(xv + wv * s).length() - 1.0;
    // march coarsely to the sign change, then bisect
    let mut s = 1e-6;
    while f(s + 1e-3) < 0.0 {
        s += 1e-3;
    }
    let (mut lo, mut hi) = (s, s + 1e-3);
    for _ in 0..200 {
        let m = 0.5 * (lo + hi);
        if f(m) > 0.0 { hi = m } else { lo = m }
    }
    let xe = phi.forward(xv + wv * lo);
    let we = phi.jacobian(xv + wv * lo) * wv;
    let out = refract(&g(xe), &DMat3::IDENTITY, xe.normalize(), we).unwrap();
    (xe, out.direction().normalize())
}

#[test]
fn flat_space_in_disguise_both_methods() {
    // oracle 2: a nonlinear Φ (sine shear, written as expressions; and the Rust
    // built-in); both algorithms return Φ of the straight line and agree (1e-7)
    let shear = crate::transform::SineShear { a: 0.3, k: 2.0 };
    let rays = [
        (DVec3::new(-3.0, 0.2, 0.1), DVec3::X),
        (
            DVec3::new(-2.0, -1.0, 0.5),
            DVec3::new(1.0, 0.4, -0.2).normalize(),
        ),
        (DVec3::new(0.3, -3.0, -0.4), DVec3::Y),
    ];
    for (o, d) in rays {
        let (want_x, want_d) = disguise_closed_form(&shear, o, d);
        let mut exits = Vec::new();
        for method in METHODS {
            let m = build(
                json!({"medium": "transform", "name": "shear", "radius": 1.0,
                "phi": ["x + 0.3*sin(2*y)", "y", "z"], "phi_inverse": ["x - 0.3*sin(2*y)", "y", "z"],
                "method": method, "tolerance": 1e-11}),
            );
            let r = run(std::slice::from_ref(&m), o, d);
            let (x, dir) = final_pd(&r);
            assert_close!(x, want_x, 1e-7);
            assert_close!(dir, want_d, 1e-7);
            // every path point inside maps by Φ⁻¹ onto one straight virtual line
            let inside: Vec<DVec3> = r
                .path
                .iter()
                .map(|p| v3(*p))
                .filter(|p| p.length() < 1.0 - 1e-9)
                .collect();
            if inside.len() >= 2 {
                let (a, b) = (
                    shear.inverse(v3(r.events[0].position)),
                    shear.inverse(want_x),
                );
                let dv = (b - a).normalize();
                for p in &inside {
                    assert!(line_dist(shear.inverse(*p), a, dv) < 1e-7);
                }
            }
            exits.push(x);
        }
        assert_close!(exits[0], exits[1], 1e-7);
    }
}

#[test]
fn smooth_cloak_flat_space_in_disguise() {
    // oracle 2 with a radial Φ that is smooth across R2 (no refraction): invisible (1e-7)
    for method in METHODS {
        let m = build(
            json!({"medium": "smooth-cloak", "inner_radius": 0.5, "outer_radius": 1.0,
            "method": method, "tolerance": 1e-11}),
        );
        for h in [0.1, 0.45, 0.8] {
            let o = DVec3::new(-3.0, h, 0.0);
            let r = run(std::slice::from_ref(&m), o, DVec3::X);
            let (x, d) = final_pd(&r);
            assert_close!(x, DVec3::new((1.0f64 - h * h).sqrt(), h, 0.0), 1e-7);
            assert_close!(d, DVec3::X, 1e-7);
        }
    }
}

#[test]
fn pendry_cloak_is_invisible() {
    // oracle 3: exit on the incident line, same direction (1e-9 marching, 1e-7 DOPRI5);
    // closest approach r_min = R1 + h(R2 − R1)/R2
    let (r1, r2) = (0.5, 1.0);
    for method in METHODS {
        let m = build(
            json!({"medium": "pendry-cloak", "name": "cloak", "inner_radius": r1,
            "outer_radius": r2, "method": method, "tolerance": 1e-11, "max_step": 0.01,
            "center": [0.5, -0.25, 2.0]}),
        );
        let c = DVec3::new(0.5, -0.25, 2.0);
        let tol = if method == "geodesic" { 1e-7 } else { 1e-9 };
        for h in [0.05, 0.3, 0.6, 0.9] {
            let d = DVec3::new(1.0, 0.2, -0.1).normalize();
            let up = d.any_orthonormal_vector();
            let o = c - d * 3.0 + up * h;
            let r = run(std::slice::from_ref(&m), o, d);
            let (x, dir) = final_pd(&r);
            assert_eq!(r.final_state.status, FinalStatus::Escaped);
            assert!(
                line_dist(x, o, d) < tol,
                "{method} h={h}: off the line by {}",
                line_dist(x, o, d)
            );
            assert_close!(dir, d, tol);
            assert_close!((x - c).length(), r2, 1e-9);
            let rmin = r
                .path
                .iter()
                .map(|p| (v3(*p) - c).length())
                .fold(f64::INFINITY, f64::min);
            let want = r1 + h * (r2 - r1) / r2;
            assert!(rmin >= want - 1e-7, "{method} h={h}: r_min {rmin} < {want}");
            assert!(rmin <= want + 2e-3, "{method} h={h}: r_min {rmin} ≫ {want}");
        }
    }
    // the paper's fig. 7 behaviour (no refraction at ∂Ω) is visibly not invisible
    let m = build(
        json!({"medium": "pendry-cloak", "inner_radius": r1, "outer_radius": r2,
        "interface": "none"}),
    );
    let r = run(
        std::slice::from_ref(&m),
        DVec3::new(-3.0, 0.5, 0.0),
        DVec3::X,
    );
    let (_, dir) = final_pd(&r);
    assert!(
        (dir - DVec3::X).length() > 1e-2,
        "interface = none must bend: {dir}"
    );
}

#[test]
fn luneburg_focus_builtin_and_expression() {
    // oracle 4: leaves at (1, 0, 0) + center going −x₀ (1e-7)
    let c = DVec3::new(1.0, 2.0, 3.0);
    for m in [
        build(
            json!({"medium": "luneburg", "radius": 1.0, "center": [1, 2, 3], "tolerance": 1e-11}),
        ),
        build(
            json!({"medium": "index", "radius": 1.0, "center": [1, 2, 3], "tolerance": 1e-11,
            "n": "sqrt(2 - x^2 - y^2 - z^2)"}),
        ),
        build(
            json!({"medium": "luneburg", "radius": 1.0, "center": [1, 2, 3],
            "integrator": "rk4", "step": 1e-3}),
        ),
    ] {
        for b in [0.1, 0.5, 0.9] {
            let r = run(
                std::slice::from_ref(&m),
                c + DVec3::new(-3.0, 0.0, b),
                DVec3::X,
            );
            let x0 = DVec3::new(-(1.0f64 - b * b).sqrt(), 0.0, b);
            let (x, d) = final_pd(&r);
            assert_close!(x, c + DVec3::X, 1e-7);
            assert_close!(d, -x0, 1e-7);
        }
    }
}

#[test]
fn eaton_reversal_through_trace() {
    // oracle 5 (1e-7)
    let m = build(json!({"medium": "eaton", "radius": 1.0, "tolerance": 1e-11}));
    for b in [0.2, 0.6, 0.9] {
        let r = run(std::slice::from_ref(&m), DVec3::new(-3.0, b, 0.0), DVec3::X);
        let (x, d) = final_pd(&r);
        assert_close!(x, DVec3::new(-(1.0f64 - b * b).sqrt(), -b, 0.0), 1e-7);
        assert_close!(d, -DVec3::X, 1e-7);
    }
}

#[test]
fn fisheye_antipode_through_trace() {
    // oracle 6: entering at Q leaves at −Q (1e-7)
    let m = build(json!({"medium": "maxwell-fisheye", "radius": 1.0, "tolerance": 1e-11}));
    for (o, d) in [
        (DVec3::new(-3.0, 0.3, 0.1), DVec3::X),
        (
            DVec3::new(2.0, 2.0, -1.0),
            DVec3::new(-1.0, -0.8, 0.5).normalize(),
        ),
    ] {
        let r = run(std::slice::from_ref(&m), o, d);
        let q = v3(r.events[0].position);
        assert_close!(final_pd(&r).0, -q, 1e-7);
    }
}

#[test]
fn linear_map_law_through_trace() {
    // oracle 7: Φ = M = I + u nᵀ (n = x̂) on the slab 0 ≤ x ≤ 1: the entering direction
    // is the direction of M d (1e-12), with both methods
    let u = DVec3::new(0.4, -0.3, 0.2);
    let k = 1.0 + u.x;
    let phi = [
        format!("x + {}*x", u.x),
        format!("y + {}*x", u.y),
        format!("z + {}*x", u.z),
    ];
    let inv = [
        format!("x - {}*x/{k}", u.x),
        format!("y - {}*x/{k}", u.y),
        format!("z - {}*x/{k}", u.z),
    ];
    let m_mat = DMat3::IDENTITY + crate::transform::outer(u, DVec3::X);
    for method in METHODS {
        let m = build(
            json!({"medium": "transform", "radius": 2.0, "phi": phi, "phi_inverse": inv,
            "sdf": "max(max(abs(x - 0.5) - 0.5, abs(y) - 1.5), abs(z) - 1.5)", "method": method}),
        );
        for d in [
            DVec3::X,
            DVec3::new(1.0, 0.5, -0.3),
            DVec3::new(0.4, -0.8, 0.2),
        ] {
            let d = d.normalize();
            let o = DVec3::new(0.0, 0.1, 0.05) - d * 2.0 / d.x;
            let r = run(std::slice::from_ref(&m), o, d);
            let e = &r.events[0];
            assert_eq!(e.kind, EventKind::Enter);
            assert_close!(e.position[0], 0.0, 1e-9);
            assert_close!(v3(e.direction), (m_mat * d).normalize(), 1e-12);
        }
    }
}

#[test]
fn reversibility_and_identity_metric() {
    // oracle 8: tracing back from the exit returns to the entry (1e-7); g = I is no medium
    let media = [
        json!({"medium": "luneburg", "tolerance": 1e-11}),
        json!({"medium": "pendry-cloak", "inner_radius": 0.5, "outer_radius": 1.0, "tolerance": 1e-11}),
        json!({"medium": "pendry-cloak", "inner_radius": 0.5, "outer_radius": 1.0, "method": "geodesic", "tolerance": 1e-11}),
        json!({"medium": "linear", "matrix": [0.75, 0.0, 0.1, 0.1, 0.85, 0.0, 0.7, -0.1, 0.85]}),
        json!({"medium": "linear", "matrix": [0.75, 0.0, 0.1, 0.1, 0.85, 0.0, 0.7, -0.1, 0.85], "method": "geodesic", "tolerance": 1e-11}),
        json!({"medium": "index", "n": "1.2 + 0.3*x*y - 0.2*z^2", "tolerance": 1e-11}),
    ];
    for spec in media {
        let m = build(spec.clone());
        let o = DVec3::new(-3.0, 0.35, -0.2);
        let d = DVec3::new(1.0, 0.1, 0.05).normalize();
        let fwd = run(std::slice::from_ref(&m), o, d);
        let (x, dir) = final_pd(&fwd);
        let back = run(std::slice::from_ref(&m), x + dir * 2.0, -dir);
        let entry = v3(fwd.events[0].position);
        let last_exit = back
            .events
            .iter()
            .rev()
            .find(|e| e.kind == EventKind::Exit || e.kind == EventKind::Reflect)
            .unwrap();
        assert!(
            (v3(last_exit.position) - entry).length() < 1e-7,
            "{spec}: {:?} vs {entry}",
            last_exit.position
        );
        assert_close!(final_pd(&back).1, -d, 1e-7);
    }
    let id =
        build(json!({"medium": "metric", "xx": "1", "xy": 0, "xz": 0, "yy": 1, "yz": 0, "zz": 1}));
    let r = run(
        std::slice::from_ref(&id),
        DVec3::new(-3.0, 0.4, 0.1),
        DVec3::X,
    );
    let (x, d) = final_pd(&r);
    assert_close!(d, DVec3::X, 1e-12);
    assert!(line_dist(x, DVec3::new(-3.0, 0.4, 0.1), DVec3::X) < 1e-12);
}

#[test]
fn geometry_callback_ends_in_hit() {
    // a triangle-like plane x = 0.2 inside the cloak: the chord callback reports it
    let mut m = build(
        json!({"medium": "pendry-cloak", "inner_radius": 0.5, "outer_radius": 1.0, "method": "geodesic"}),
    );
    let entry = DVec3::new(-(1.0f64 - 0.81).sqrt(), 0.9, 0.0);
    let mut plane = |c: &crate::medium::Chord| {
        ((c.start.x - 0.2) * (c.end.x - 0.2) <= 0.0)
            .then(|| (0.2 - c.start.x) / (c.end.x - c.start.x))
    };
    // the render path records no events: nothing is allocated for them
    let t = m.transport(entry, DVec3::X, &mut plane).unwrap();
    assert_eq!(t.status, crate::medium::Status::Hit);
    assert_eq!(t.events.capacity(), 0);
    m.record_events = true;
    let mut calls = 0;
    let t = m
        .transport(entry, DVec3::X, &mut |c| {
            calls += 1;
            plane(c)
        })
        .unwrap();
    assert_eq!(t.status, crate::medium::Status::Hit);
    assert_close!(t.position.x, 0.2, 1e-12);
    assert!(calls > 1);
    let kinds: Vec<EventKind> = t.events.iter().map(|e| e.kind).collect();
    assert_eq!(kinds, [EventKind::Enter, EventKind::Hit]);
    assert!(m.method == Method::Geodesic);
}

#[test]
fn errors_name_keys_and_points() {
    let bad = |v: Value| -> String {
        match serde_json::from_value::<MediumSpec>(v) {
            Err(e) => e.to_string(),
            Ok(s) => s.build().unwrap_err().to_string(),
        }
    };
    assert!(bad(json!({"medium": "luneberg"})).contains("unknown variant `luneberg`"));
    assert!(bad(json!({"medium": "luneburg", "raduis": 1})).contains("unknown field `raduis`"));
    assert_eq!(
        bad(json!({"medium": "luneburg", "radius": -1})),
        "radius: must be positive (got -1)"
    );
    assert_eq!(
        bad(json!({"medium": "luneburg", "method": "transformed-sdf"})),
        "method: transformed-sdf needs a transform; medium luneburg has only a metric (use \"geodesic\")"
    );
    assert!(
        bad(json!({"medium": "luneburg", "inner_radius": 1}))
            .starts_with("unknown field `inner_radius`, expected one of `type`, `medium`, `name`")
    );
    assert_eq!(
        bad(json!({"medium": "luneburg", "integrator": "rk4", "tolerance": 1e-3})),
        "tolerance: only used with integrator = \"dopri5\""
    );
    assert!(bad(json!({"medium": "index", "n": "sqrt(2 - x^^2)"})).starts_with("n: "));
    assert!(
        bad(
            json!({"medium": "transform", "phi": ["x", "y", "z"], "phi_inverse": ["2*x", "y", "z"]})
        )
        .starts_with("phi_inverse: is not the inverse of phi at")
    );
    // a metric that stops being positive definite inside the ball (xx = 3r² − 1 is positive
    // at r = 1 and negative for r < 0.577): refused when built, at the first sample point
    let bad_metric = json!({"medium": "metric", "name": "bad", "xx": "3*r^2 - 1", "xy": 0,
        "xz": 0, "yy": 1, "yz": 0, "zz": 1, "center": [0, 0, 10]});
    assert!(
        bad(bad_metric.clone())
            .starts_with("xx: the metric is not positive definite at (-0.323333"),
        "{}",
        bad(bad_metric)
    );
    // at run time (a medium built without the spec's sampling) the point and the key are named
    let p = |s: &str| metarender_expr::Expr::parse(s).unwrap();
    let mut m = Medium::new(
        "metric",
        crate::sdf::Sdf::Sphere { radius: 1.0 },
        1.0,
        std::sync::Arc::new(crate::expr_media::ExprMetric::new(
            ["3*r^2 - 1", "0", "0", "1", "0", "1"].map(p),
        )),
        None,
        Method::Geodesic,
    );
    m.name = "bad".into();
    m.center = DVec3::new(0.0, 0.0, 10.0);
    let e = trace(
        std::slice::from_ref(&m),
        DVec3::new(0.0, 0.0, 7.0),
        DVec3::Z,
    )
    .unwrap_err();
    let s = e.to_string();
    assert!(
        s.starts_with("medium \"bad\": xx: metric is not positive definite at (0, 0, 9.4"),
        "{s}"
    );
    let e = trace(
        std::slice::from_ref(&m),
        DVec3::new(0.0, 0.0, 10.0),
        DVec3::X,
    )
    .unwrap_err();
    assert_eq!(e.to_string(), "trace: origin is inside medium \"bad\"");
}

/// Φ⁻¹(x) = (x³, y, z): D(Φ⁻¹) is singular on the plane x = 0.
#[derive(Debug)]
struct Cube;

impl Transform for Cube {
    fn forward(&self, xv: DVec3) -> DVec3 {
        DVec3::new(xv.x.cbrt(), xv.y, xv.z)
    }
    fn inverse(&self, xp: DVec3) -> DVec3 {
        DVec3::new(xp.x.powi(3), xp.y, xp.z)
    }
    fn jacobian(&self, xv: DVec3) -> DMat3 {
        DMat3::from_diagonal(DVec3::new(xv.x.cbrt().powi(-2) / 3.0, 1.0, 1.0))
    }
    fn inverse_jacobian(&self, xp: DVec3) -> DMat3 {
        DMat3::from_diagonal(DVec3::new(3.0 * xp.x * xp.x, 1.0, 1.0))
    }
    fn hessian(&self, _: DVec3) -> crate::transform::Hessian {
        crate::transform::ZERO_HESSIAN
    }
    fn inverse_hessian(&self, xp: DVec3) -> crate::transform::Hessian {
        let mut h = crate::transform::ZERO_HESSIAN;
        h[0].x_axis.x = 6.0 * xp.x;
        h
    }
}

#[test]
fn singular_jacobian_names_the_point() {
    use std::sync::Arc;
    for method in [Method::TransformedSdf, Method::Geodesic] {
        let mut m = Medium::new(
            "cube",
            crate::sdf::Sdf::Sphere { radius: 1.0 },
            1.0,
            Arc::new(crate::metric::PushForward(Cube)),
            Some(Arc::new(Cube)),
            method,
        );
        m.center = DVec3::new(0.0, 0.0, 5.0);
        // enters at (0, 0, 4), on the singular plane
        let e = trace(
            std::slice::from_ref(&m),
            DVec3::new(0.0, 0.0, 2.0),
            DVec3::Z,
        )
        .unwrap_err();
        assert_eq!(
            e.to_string(),
            "medium \"cube\": transform Jacobian is singular at (0, 0, 4)"
        );
    }
}

#[test]
fn pendry_cloak_random_rays() {
    // oracle 3 over 400 seeded random rays per method: exit on the incident line with
    // the incident direction (marching 1e-9; DOPRI5 at the default tolerance 1e-6)
    let mut seed = 99u64;
    let mut rnd = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut worst = [0.0f64; 2];
    let mut min_h = [f64::INFINITY; 2];
    for (k, method) in METHODS.iter().enumerate() {
        let m = build(
            json!({"medium": "pendry-cloak", "inner_radius": 0.5, "outer_radius": 1.0,
            "method": method}),
        );
        for _ in 0..400 {
            let d = DVec3::new(rnd() - 0.5, rnd() - 0.5, rnd() - 0.5).normalize();
            let u = d.any_orthonormal_vector();
            let w = d.cross(u);
            let (h, phi) = (rnd().sqrt(), rnd() * std::f64::consts::TAU);
            let o = -d * 3.0 + (u * phi.cos() + w * phi.sin()) * h;
            let r = run(std::slice::from_ref(&m), o, d);
            assert_eq!(
                r.final_state.status,
                FinalStatus::Escaped,
                "{method} h = {h}"
            );
            let (x, dir) = final_pd(&r);
            let err = line_dist(x, o, d).max((dir - d).length());
            if err > worst[k] {
                worst[k] = err;
                min_h[k] = h;
            }
        }
    }
    eprintln!(
        "worst error: marching {:.2e} (h = {:.3}), geodesic {:.2e} (h = {:.3})",
        worst[0], min_h[0], worst[1], min_h[1]
    );
    assert!(worst[0] < 1e-9);
    assert!(worst[1] < 1e-6);
}

#[test]
fn centre_rays_terminate() {
    // A ray aimed exactly at the cloak's or the Eaton lens's centre, where the metric is
    // singular, must end: on the closed-form path, or with a reported status or an error that
    // names a point at the singularity, never a hang nor a wrong exit. The closed forms
    // (docs/design.md §4.3, §4.5): the cloak is invisible, so the ray leaves at (1, 0, 0) going
    // +x; the Eaton lens turns the ray from height b back through (−√(1 − b²), −b, 0), going −x,
    // which at b = 0 is (−1, 0, 0). The marcher crosses the cloak's singular point (the
    // sign-change rule, docs/design.md §3.3) and must follow the closed form to 1e-9;
    // the geodesic methods may stop at the singularity, within 1e-6 of it (R1 = 0.5 for the
    // cloak's inner sphere, the centre for the lens), or follow the closed form to 1e-6.
    let cloak = json!({"medium": "pendry-cloak", "inner_radius": 0.5, "outer_radius": 1.0});
    let mut geodesic = cloak.clone();
    geodesic["method"] = json!("geodesic");
    geodesic["max_steps"] = json!(20000);
    let cases = [
        (cloak, DVec3::X, DVec3::X, None, 1e-9),
        (geodesic, DVec3::X, DVec3::X, Some(0.5), 1e-6),
        (
            json!({"medium": "eaton", "max_steps": 20000}),
            -DVec3::X,
            -DVec3::X,
            Some(0.0),
            1e-6,
        ),
    ];
    for (spec, exit, dir, singular, tol) in cases {
        let m = build(spec.clone());
        match trace(
            std::slice::from_ref(&m),
            DVec3::new(-3.0, 0.0, 0.0),
            DVec3::X,
        ) {
            Ok(r) if r.final_state.status == FinalStatus::Escaped => {
                let (x, d) = final_pd(&r);
                assert!(
                    (x - exit).length() < tol && (d - dir).length() < tol,
                    "{spec}: left at {x} going {d}"
                );
            }
            Ok(r) => {
                // a step budget that ran out is a reported end, allowed only where the metric
                // is singular
                assert!(
                    r.final_state.status == FinalStatus::MaxSteps && singular.is_some(),
                    "{spec}: {:?} at {:?}",
                    r.final_state.status,
                    r.final_state.position
                );
            }
            Err(e) => {
                let Some(r) = singular else {
                    panic!("{spec}: {e}")
                };
                let p = named_point(&e.to_string());
                assert!((p.length() - r).abs() < 1e-6, "{spec}: {e}");
            }
        }
    }
}

#[test]
fn media_are_send_and_sync() {
    fn check<T: Send + Sync>() {}
    check::<Medium>();
    check::<MediumSpec>();
}

#[test]
fn critical_angle_through_trace() {
    // oracle 1, TIR: a bar of n = 1.2 (an `index` medium with a box `sdf`); a ray entering
    // the face x = −3 at θ_i meets the face y = 1 at 90° − θ_t, which reflects totally iff
    // θ_i < asin(√(n² − 1)); tested 1e-6 rad either side, both media forms
    let n = 1.2f64;
    let crit = (n * n - 1.0).sqrt().asin();
    let sdf = "max(max(abs(x) - 3, abs(y) - 1), abs(z) - 1)";
    for m in [
        build(json!({"medium": "index", "name": "bar", "n": "1.2", "sdf": sdf, "radius": 3.5})),
        build(
            json!({"medium": "metric", "name": "bar", "xx": 1.44, "xy": 0, "xz": 0, "yy": 1.44,
            "yz": 0, "zz": 1.44, "sdf": sdf, "radius": 3.5}),
        ),
    ] {
        for (th, tir) in [(crit - 1e-6, true), (crit + 1e-6, false)] {
            let d = DVec3::new(th.cos(), th.sin(), 0.0);
            let o = DVec3::new(-3.0, -0.9, 0.0) - d;
            let r = run(std::slice::from_ref(&m), o, d);
            let second = &r.events[1];
            assert_close!(second.position[1], 1.0, 1e-9);
            if tir {
                assert_eq!(
                    second.kind,
                    EventKind::Reflect,
                    "θ = crit − 1e-6 must reflect"
                );
                assert!(second.direction[1] < 0.0);
            } else {
                assert_eq!(second.kind, EventKind::Exit, "θ = crit + 1e-6 must leave");
                // almost grazing: sin of the exit angle from the normal ≈ 1
                assert!(second.direction[0] > 0.999);
            }
        }
    }
}

#[test]
fn placement_rotate_scale() {
    // a placed medium equals the unplaced one seen through the placement (1e-9)
    let rot = DMat3::from_euler(
        glam::EulerRot::ZYX,
        40f64.to_radians(),
        -25f64.to_radians(),
        10f64.to_radians(),
    );
    let (c, s) = (DVec3::new(1.0, -2.0, 0.5), 2.0);
    let to_world = |p: DVec3| c + rot * p * s;
    for kind in [
        json!({"medium": "linear", "matrix": [0.75, 0.0, 0.1, 0.1, 0.85, 0.0, 0.7, -0.1, 0.85]}),
        json!({"medium": "luneburg", "tolerance": 1e-11}),
        json!({"medium": "pendry-cloak", "inner_radius": 0.5, "outer_radius": 1.0, "method": "geodesic", "tolerance": 1e-11}),
    ] {
        let base = build(kind.clone());
        let mut placed = kind.clone();
        placed["center"] = json!(c.to_array());
        placed["rotate"] = json!([10.0, -25.0, 40.0]);
        placed["scale"] = json!(s);
        let placed = build(placed);
        let (o, d) = (
            DVec3::new(-3.0, 0.3, 0.2),
            DVec3::new(1.0, 0.05, -0.1).normalize(),
        );
        let a = run(std::slice::from_ref(&base), o, d);
        let b = run(std::slice::from_ref(&placed), to_world(o), rot * d);
        let (pa, da) = final_pd(&a);
        let (pb, db) = final_pd(&b);
        assert_close!(pb, to_world(pa), 1e-9);
        assert_close!(db, rot * da, 1e-9);
    }
}

#[test]
fn marching_options_agree() {
    // every norm and the second-order bound give the same exit (1e-10) for eq. 37 and the cloak
    for kind in [
        json!({"medium": "linear", "matrix": [0.75, 0.0, 0.1, 0.1, 0.85, 0.0, 0.7, -0.1, 0.85]}),
        json!({"medium": "pendry-cloak", "inner_radius": 0.5, "outer_radius": 1.0}),
    ] {
        let mut exits = Vec::new();
        for (norm, second) in [
            ("frobenius", false),
            ("l1-linf", false),
            ("spectral", false),
            ("frobenius", true),
        ] {
            let mut k = kind.clone();
            k["norm"] = json!(norm);
            k["second_order"] = json!(second);
            let r = run(&[build(k)], DVec3::new(-3.0, 0.4, 0.3), DVec3::X);
            exits.push(final_pd(&r));
        }
        for e in &exits[1..] {
            assert_close!(e.0, exits[0].0, 1e-10);
            assert_close!(e.1, exits[0].1, 1e-10);
        }
    }
}

/// A medium built without the spec's load-time sampling, so that run-time checks are reached.
fn unchecked(
    kind: &str,
    domain: &str,
    metric: std::sync::Arc<dyn crate::metric::Metric>,
) -> Medium {
    let sdf = crate::sdf::Sdf::Expr(metarender_expr::Expr::parse(domain).unwrap());
    let mut m = Medium::new(kind, sdf, 1.0, metric, None, Method::Geodesic);
    m.name = "m".into();
    m
}

fn index(n: &str) -> std::sync::Arc<dyn crate::metric::Metric> {
    let e = metarender_expr::Expr::parse(n).unwrap();
    std::sync::Arc::new(crate::metric::Isotropic(crate::expr_media::ExprIndex(e)))
}

/// The message of the error tracing `o + t d` through `m` ends with.
fn trace_error(m: &Medium, o: DVec3, d: DVec3) -> String {
    trace(std::slice::from_ref(m), o, d)
        .unwrap_err()
        .to_string()
}

#[test]
fn a_nan_distance_is_an_error_at_run_time() {
    // Regression: NaN for x < 0 made sphere tracing crawl with 1e-6 steps and then miss the
    // medium, so rays passed straight through its NaN half. A NaN distance must fail at once.
    // (That it fails at once, not after a crawl, is what the named points say: the first
    // evaluation of the NaN half; the time it takes is a benchmark's business.)
    let m = unchecked("index", "r - 0.8 + 0*sqrt(x)", index("1.5"));
    // from the NaN side: the error names where sphere tracing starts, 1e-3 · radius before the
    // bounding ball, x = −√(1 − 0.3²) − 1e-3
    let e = trace_error(&m, DVec3::new(-3.0, 0.3, 0.0), DVec3::X);
    assert!(
        e.starts_with("medium \"m\": sdf: sdf is not finite at ("),
        "{e}"
    );
    assert_close!(
        named_point(&e),
        DVec3::new(-(0.91f64.sqrt()) - 1e-3, 0.3, 0.0),
        1e-6 // messages print six significant digits
    );
    // from the finite side: the geodesic enters at x = √(0.8² − 0.3²) and fails at x ≤ 0
    let e = trace_error(&m, DVec3::new(3.0, 0.3, 0.0), -DVec3::X);
    assert!(
        e.starts_with("medium \"m\": sdf: sdf is not finite at ("),
        "{e}"
    );
    assert!(named_point(&e).x <= 0.0 && named_point(&e).x > -0.8, "{e}");
    // marching: the same SDF around an identity transform
    let mut t = unchecked("transform", "r - 0.8 + 0*sqrt(x)", index("1"));
    let id = std::sync::Arc::new(crate::transform::Linear::from_inverse(DMat3::IDENTITY).unwrap());
    t.metric = std::sync::Arc::new(crate::metric::PushForward(id.clone()));
    t.transform = Some(id);
    t.method = Method::TransformedSdf;
    let e = trace_error(&t, DVec3::new(3.0, 0.3, 0.0), -DVec3::X);
    assert!(
        e.starts_with("medium \"m\": sdf: sdf is not finite at ("),
        "{e}"
    );
    assert!(named_point(&e).x <= 0.0, "{e}");
}

#[test]
fn a_value_that_is_not_finite_is_reported_as_such_with_its_key() {
    // NaN for x < 0; the ray enters at x = √(1 − 0.3²) where everything is finite
    let n = unchecked("index", "r - 1", index("1 + 0*sqrt(x)"));
    let p = |s: &str| metarender_expr::Expr::parse(s).unwrap();
    let g = crate::expr_media::ExprMetric::new(["1 + 0*sqrt(x)", "0.1", "0", "1", "0", "1"].map(p));
    let g = unchecked("metric", "r - 1", std::sync::Arc::new(g));
    for (m, want) in [
        (&n, "medium \"m\": n: refractive index is not finite at ("),
        (&g, "medium \"m\": xx: metric is not finite at ("),
    ] {
        let e = trace(
            std::slice::from_ref(m),
            DVec3::new(3.0, 0.3, 0.0),
            -DVec3::X,
        )
        .unwrap_err();
        let s = e.to_string();
        assert!(
            s.starts_with(want) && !s.contains("positive definite"),
            "{s}"
        );
        let TraceError::Medium { cause, .. } = e else {
            panic!("{s}")
        };
        assert_eq!(cause.key(), Some(want.split(": ").nth(1).unwrap()));
        assert!(cause.point().unwrap().x <= 0.0, "{s}");
    }
}

#[test]
fn a_ray_in_the_cloaks_cavity_is_trapped() {
    // Regression: `max_steps` after one step from trace, "transform Jacobian is singular" from
    // a render whose entry point was rounded off the inner sphere.
    for kind in ["pendry-cloak", "smooth-cloak"] {
        for method in ["transformed-sdf", "geodesic"] {
            let m = build(
                json!({"medium": kind, "inner_radius": 0.5, "outer_radius": 1.0,
                "method": method, "name": "c"}),
            );
            let r = trace(
                std::slice::from_ref(&m),
                DVec3::new(0.1, 0.0, 0.0),
                DVec3::new(1.0, 0.3, 0.0),
            )
            .unwrap();
            assert_eq!(
                r.final_state.status,
                FinalStatus::Trapped,
                "{kind} {method}"
            );
            assert!(r.events.is_empty());
            assert_close!(
                DVec3::from_array(r.final_state.position).length(),
                0.5,
                1e-12
            );
            let json = serde_json::to_value(&r).unwrap();
            assert_eq!(json["final"]["status"], "trapped");
            // the renderer's entry points carry f32 rounding (relative 6e-8) on either side
            for s in [1.0 - 3e-7, 1.0, 1.0 + 3e-7] {
                let d = DVec3::new(0.6, 0.8, 0.0);
                // (`transport_clear`: the see-through crossing must not free it)
                for t in [
                    m.transport(d * 0.5 * s, d, &mut |_| None).unwrap(),
                    m.transport_clear(d * 0.5 * s, d).unwrap(),
                ] {
                    assert_eq!(
                        t.status,
                        crate::medium::Status::Trapped,
                        "{kind} {method} {s}"
                    );
                    assert!(t.events.is_empty() && !t.unbent);
                }
            }
        }
    }
}
