//! The closed forms of [`crate::exact`] against the general algorithms they stand in for:
//! the marcher and the integrator on the bare transforms and lenses, and whole crossings of
//! placed media built from scene specs ([`crate::medium::Medium::transport_clear`] against
//! [`crate::medium::Medium::transport`]). Like `oracles`, they sit above `exact`, `medium` and
//! `spec`, so that `exact` itself depends on `transform` and `metric` only.

use crate::exact::{fisheye, luneburg, transformation};
use crate::geodesic::{GeodesicOptions, GeodesicStatus, Stepper, integrate};
use crate::march::{MarchOptions, MarchStatus, march};
use crate::medium::Status;
use crate::metric::{IndexField, Isotropic, Luneburg, MaxwellFishEye};
use crate::sdf::Sdf;
use crate::test_util::uniform;
use crate::transform::{Builtin, Linear, RadialCloak, Transform};
use glam::DVec3;

/// A seeded random unit vector.
fn unit_vector(u: &mut impl FnMut() -> f64) -> DVec3 {
    loop {
        let v = DVec3::new(u(), u(), u());
        if v.length_squared() > 1e-4 && v.length_squared() <= 1.0 {
            return v.normalize();
        }
    }
}

/// A seeded random ray entering the ball of radius `r`: a point on the sphere, and a
/// direction into it.
fn entering(u: &mut impl FnMut() -> f64, r: f64) -> (DVec3, DVec3) {
    let x0 = unit_vector(u) * r;
    let mut d = unit_vector(u);
    if d.dot(x0) > 0.0 {
        d = -d;
    }
    (x0, d)
}

fn tight() -> GeodesicOptions {
    GeodesicOptions {
        integrator: Stepper::Dopri5 {
            rtol: 1e-13,
            atol: 1e-13,
            max_step: 0.05,
        },
        ..Default::default()
    }
}

#[test]
fn transformation_media_agree_with_the_marcher() {
    // 500 seeded random rays through the cloak and the eq. 37 linear medium: exit point
    // and direction within 1e-9 of the general marcher (which bisects to 1e-13)
    let mut u = uniform(11);
    let cloak = RadialCloak::pendry(0.5, 1.0);
    let smooth = RadialCloak::smooth(0.5, 1.0);
    let linear = Linear::etter_eq37();
    let shell = Sdf::Shell {
        inner: 0.5,
        outer: 1.0,
    };
    let ball = Sdf::Sphere { radius: 1.0 };
    let opts = MarchOptions::default();
    for _ in 0..500 {
        let (x0, d) = entering(&mut u, 1.0);
        for (b, sdf) in [
            (Builtin::Cloak(cloak), &shell),
            (Builtin::Cloak(smooth), &shell),
            (Builtin::Linear(linear), &ball),
        ] {
            let (xv, wv) = match &b {
                Builtin::Cloak(c) => (c.inverse(x0), c.inverse_jacobian(x0) * d),
                Builtin::Linear(l) => (l.inverse(x0), l.inverse_jacobian(x0) * d),
            };
            let reference = match &b {
                Builtin::Cloak(c) => march(c, sdf, xv, wv, &opts, &mut |_, _| None),
                Builtin::Linear(l) => march(l, sdf, xv, wv, &opts, &mut |_, _| None),
            }
            .unwrap();
            assert_eq!(reference.status, MarchStatus::Exit);
            let (x, w) = transformation(&b, 1.0, xv, wv).unwrap();
            assert_close!(x, reference.x, 1e-9);
            assert_close!(w, reference.direction, 1e-9);
        }
    }
}

#[test]
fn lenses_agree_with_the_integrator() {
    // 300 seeded random rays through each lens, from the rim and from inside: exit
    // point and unit direction within 1e-9 of DOPRI5 at tolerance 1e-13
    let mut u = uniform(12);
    let lune = Luneburg { radius: 1.5 };
    let fish = MaxwellFishEye { radius: 1.5 };
    let ball = Sdf::Sphere { radius: 1.5 };
    for i in 0..300 {
        let (mut x0, d) = entering(&mut u, 1.5);
        if i % 2 == 1 {
            x0 *= 0.3 + 0.6 * u().abs(); // a start inside the lens
        }
        let check = |exact: (DVec3, DVec3), reference: crate::geodesic::GeodesicResult| {
            assert_eq!(reference.status, GeodesicStatus::Exit);
            assert_close!(exact.0, reference.x, 1e-9);
            assert_close!(exact.1, reference.v, 1e-9);
        };
        let w = d / lune.n(x0);
        let reference =
            integrate(&Isotropic(lune), &ball, x0, w, &tight(), &mut |_, _| None).unwrap();
        check(luneburg(&lune, x0, w).unwrap(), reference);
        let w = d / fish.n(x0);
        let reference =
            integrate(&Isotropic(fish), &ball, x0, w, &tight(), &mut |_, _| None).unwrap();
        check(fisheye(&fish, x0, w).unwrap(), reference);
    }
}

#[test]
fn physical_cloaks_leave_rays_on_their_own_line() {
    // 500 seeded random rays through each placed cloak: under the physical law the general
    // crossing (refraction in, the marcher, refraction out) leaves on the incoming line in
    // the incoming direction within 1e-9, where `transport_clear` says it does (`unbent`).
    // Under `interface = "none"` Pendry's cloak bends them (the paper's fig. 7) and is not
    // taken as invisible; the smooth cloak, whose metric is I on ∂Ω, still is
    let mut u = uniform(14);
    for kind in ["pendry-cloak", "smooth-cloak"] {
        for interface in ["physical", "none"] {
            let json = format!(
                r#"{{"type": "medium", "medium": "{kind}", "inner_radius": 1.0,
                    "outer_radius": 2.0, "interface": "{interface}",
                    "center": [1, -2, 3], "rotate": [10, 20, 30], "scale": 1.5}}"#
            );
            let spec: crate::spec::MediumSpec = serde_json::from_str(&json).unwrap();
            let m = spec.build().unwrap();
            let invisible = interface == "physical" || kind == "smooth-cloak";
            assert_eq!(
                m.see_through_radius().is_some(),
                invisible,
                "{kind}, {interface}"
            );
            let mut bent = 0;
            for _ in 0..500 {
                // from outside, towards a point of the outer sphere
                let (x0, d) = entering(&mut u, 2.0);
                let d = m.rotation * d;
                let o = m.to_world(x0) - d;
                let t = m.intersect(o, d, 0.0, f64::INFINITY).unwrap();
                let entry = o + d * t;
                let reference = m.transport(entry, d, &mut |_| None).unwrap();
                let clear = m.transport_clear(entry, d).unwrap();
                assert_eq!(clear.status, Status::Exited);
                assert_eq!(reference.status, Status::Exited);
                assert_eq!(clear.unbent, invisible);
                let off_line = (reference.position - o).cross(d).length();
                if invisible {
                    assert!(off_line < 1e-9, "{kind}: {off_line:e} off the line");
                    assert_close!(reference.direction, d, 1e-9);
                    assert_close!(clear.position, reference.position, 1e-9);
                    assert_close!(clear.direction, d, 1e-12);
                } else {
                    let turned = (reference.direction - d).length();
                    bent += usize::from(off_line > 1e-3 || turned > 1e-3);
                }
            }
            assert!(invisible || bent > 450, "{kind}: only {bent} of 500 bent");
        }
    }
}

#[test]
fn clear_transport_agrees_with_the_general_one() {
    // Whole crossings of placed media (centre, rotation, scale, both interface laws, the
    // eq. 37 medium's reflections): `transport_clear` against `transport` with an empty
    // scene, 200 seeded random entering rays each; position and direction within 1e-9
    // (the geodesic reference at tolerance 1e-13)
    let mut u = uniform(13);
    let kinds = [
        r#""medium": "pendry-cloak", "inner_radius": 1.0, "outer_radius": 2.0"#,
        r#""medium": "smooth-cloak", "inner_radius": 1.0, "outer_radius": 2.0"#,
        r#""medium": "linear", "radius": 2.0, "matrix": [[0.75, 0.0, 0.1], [0.1, 0.85, 0.0], [0.7, -0.1, 0.85]]"#,
        r#""medium": "luneburg", "radius": 2.0, "tolerance": 1e-13, "max_step": 0.05"#,
        r#""medium": "maxwell-fisheye", "radius": 2.0, "tolerance": 1e-13, "max_step": 0.05"#,
    ];
    for kind in kinds {
        for interface in ["physical", "none"] {
            let json = format!(
                r#"{{"type": "medium", {kind}, "interface": "{interface}",
                    "center": [1, -2, 3], "rotate": [10, 20, 30], "scale": 1.5}}"#
            );
            let spec: crate::spec::MediumSpec = serde_json::from_str(&json).unwrap();
            let m = spec.build().unwrap();
            for _ in 0..200 {
                let (x0, d) = entering(&mut u, 3.0);
                let (o, d) = (m.center + x0 * 2.0, d);
                let Some(t) = m.intersect(o, d, 0.0, f64::INFINITY) else {
                    continue;
                };
                let entry = o + d * t;
                let reference = m.transport(entry, d, &mut |_| None).unwrap();
                let clear = m.transport_clear(entry, d).unwrap();
                assert_eq!(clear.status, reference.status, "{kind}, {interface}");
                assert_close!(clear.position, reference.position, 1e-9);
                assert_close!(clear.direction, reference.direction, 1e-9);
            }
        }
    }
}
