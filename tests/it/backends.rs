//! Embree and obvhs against each other: the same hits on the same rays, the same images of the
//! shipped scenes, the same errors from a panicking custom primitive, and a check that the
//! comparison catches a back-end whose hits are wrong.

use std::sync::Arc;

use glam::{Affine3A, DVec3, Quat, Vec3};
use metarender::accel::{Accel, AccelKind, Accelerator, QueryError};
use metarender::geometry::{Aabb, BvhFlavor, Hit, Ray, Target};
use metarender::geometry::{SceneGeometry, Shape, Surface};
use metarender::scene::Purpose;
use metarender::world::World;

use crate::common::{Panicky, Rng, repo};

/// Two transformed Killeroos (one rotated and scaled unevenly), a sphere and a quad floor.
fn instanced_scene() -> SceneGeometry {
    let surface = |shape, name: &str| Surface {
        shape,
        material: Some(0),
        light: None,
        triangle_lights: None,
        name: name.into(),
    };
    let tilted = Affine3A::from_scale_rotation_translation(
        Vec3::new(0.5, 0.7, 0.4),
        Quat::from_axis_angle(Vec3::new(1.0, 2.0, 0.5).normalize(), 0.8),
        Vec3::new(-60.0, 10.0, 5.0),
    );
    let upright = Affine3A::from_scale_rotation_translation(
        Vec3::splat(0.3),
        Quat::from_rotation_z(2.0),
        Vec3::new(70.0, -20.0, 0.0),
    );
    SceneGeometry {
        meshes: vec![crate::common::killeroo_flat_mesh()],
        surfaces: vec![
            surface(Shape::mesh(0, tilted), "tilted killeroo"),
            surface(Shape::mesh(0, upright), "upright killeroo"),
            surface(
                Shape::Sphere {
                    center: Vec3::new(0.0, 40.0, 20.0),
                    radius: 25.0,
                },
                "sphere",
            ),
            surface(
                Shape::Quad {
                    corner: Vec3::new(-150.0, -150.0, -40.0),
                    edge1: Vec3::new(300.0, 0.0, 0.0),
                    edge2: Vec3::new(0.0, 300.0, 0.0),
                },
                "floor",
            ),
        ],
    }
}

/// `n` rays from random points on a sphere around `geometry` towards random points in its box.
fn random_rays(geometry: &SceneGeometry, n: usize, seed: u64) -> Vec<Ray> {
    let b = geometry.surfaces.iter().fold(Aabb::EMPTY, |b, s| {
        b.union(s.shape.bounds(&geometry.meshes))
    });
    let (lo, hi) = (b.min.as_dvec3(), b.max.as_dvec3());
    let (centre, radius) = ((lo + hi) / 2.0, (hi - lo).length());
    let mut rng = Rng(seed);
    (0..n)
        .map(|_| {
            let z = 2.0 * rng.next_f64() - 1.0;
            let phi = std::f64::consts::TAU * rng.next_f64();
            let r = (1.0 - z * z).sqrt();
            let o = centre + radius * DVec3::new(r * phi.cos(), r * phi.sin(), z);
            let target =
                lo + (hi - lo) * DVec3::new(rng.next_f64(), rng.next_f64(), rng.next_f64());
            // Unnormalized on purpose: t is in units of |dir| on both back-ends.
            Ray::new(o.as_vec3(), (0.01 * (target - o)).as_vec3())
        })
        .collect()
}

/// The world point that a triangle hit's barycentrics name; `None` for spheres and custom
/// primitives.
fn barycentric_point(geometry: &SceneGeometry, h: &Hit) -> Option<Vec3> {
    let Target::Surface(s) = h.target else {
        return None;
    };
    let shape = &geometry.surfaces[s as usize].shape;
    let (triangles, world_from_object) = match shape {
        Shape::Mesh {
            mesh,
            world_from_object,
            ..
        } => (geometry.meshes[*mesh].triangles.clone(), *world_from_object),
        Shape::Quad { .. } => (Arc::new(shape.quad_triangles()?), Affine3A::IDENTITY),
        Shape::Sphere { .. } => return None,
    };
    let [a, b, c] = triangles.triangle(h.prim);
    Some(world_from_object.transform_point3((1.0 - h.u - h.v) * a + h.u * b + h.v * c))
}

/// Whether `h` is a triangle hit within float precision of an edge, where back-ends may
/// legitimately disagree about which side of it (or whether at all) the ray passes. f32
/// barycentrics of the Killeroo's small triangles seen from ~100 units away are good to
/// ~2e-4, hence the margin of 1e-3.
fn on_edge(geometry: &SceneGeometry, h: &Hit) -> bool {
    barycentric_point(geometry, h).is_some() && h.u.min(h.v).min(1.0 - h.u - h.v).abs() < 1e-3
}

/// What comparing two back-ends' answers on a set of rays found.
#[derive(Debug, Default)]
struct Agreement {
    /// Rays hitting something on both.
    hits: usize,
    /// Rays on which the back-ends differ only by an edge tie.
    ties: usize,
    /// The largest differences seen in t (relative), ng direction (1 − cos), ng length
    /// (relative) and the barycentric point (relative to the hit's distance).
    worst: [f32; 4],
}

/// The tolerances of [`compare`], in the order of [`Agreement::worst`].
const TOLERANCES: [(f32, &str); 4] = [
    (1e-5, "t"),
    (1e-5, "ng direction"),
    (1e-5, "ng length"),
    (1e-5, "barycentric point"),
];

/// Checks that `b` answers every ray of `geometry` as `a` does, edge ties aside: the same
/// target and primitive, `t`, `ng` and the point `u, v` name within [`TOLERANCES`] (f32
/// rounding of two different intersection routines: ~1e-6), and occlusion equal to
/// "there is a closest hit". A tie is a ray on which the back-ends differ and the nearer of
/// their hits lies on a triangle edge ([`on_edge`]); more than 0.2 % ties fail the check too.
fn compare(
    geometry: &SceneGeometry,
    a: &impl Accel,
    b: &impl Accel,
    rays: &[Ray],
) -> Result<Agreement, String> {
    let mut agreement = Agreement::default();
    for (i, ray) in rays.iter().enumerate() {
        let (x, y) = (a.intersect(ray).unwrap(), b.intersect(ray).unwrap());
        if a.occluded(ray).unwrap() != x.is_some() || b.occluded(ray).unwrap() != y.is_some() {
            return Err(format!("ray {i}: occlusion disagrees with {x:?} or {y:?}"));
        }
        match (x, y) {
            (None, None) => {}
            (Some(x), Some(y)) if x.target == y.target && x.prim == y.prim => {
                agreement.hits += 1;
                let (nx, ny) = (x.ng.length(), y.ng.length());
                let diffs = [
                    (x.t - y.t).abs() / x.t,
                    1.0 - x.ng.dot(y.ng) / (nx * ny),
                    (nx - ny).abs() / nx,
                    barycentric_point(geometry, &x)
                        .zip(barycentric_point(geometry, &y))
                        .map_or(0.0, |(p, q)| (p - q).length() / (x.t * ray.dir.length())),
                ];
                for (k, (d, (eps, what))) in diffs.iter().zip(TOLERANCES).enumerate() {
                    if d.is_nan() || *d > eps {
                        return Err(format!(
                            "ray {i}: {what} differs by {d:e} > {eps:e}: {x:?} vs {y:?}"
                        ));
                    }
                    agreement.worst[k] = agreement.worst[k].max(*d);
                }
            }
            (x, y) => {
                let nearer = [x, y]
                    .into_iter()
                    .flatten()
                    .min_by(|p, q| p.t.total_cmp(&q.t));
                if !nearer.is_some_and(|h| on_edge(geometry, &h)) {
                    return Err(format!("ray {i}: {x:?} vs {y:?}"));
                }
                agreement.ties += 1;
            }
        }
    }
    if agreement.ties * 500 > rays.len() {
        return Err(format!(
            "{} edge ties in {} rays",
            agreement.ties,
            rays.len()
        ));
    }
    Ok(agreement)
}

fn build(kind: AccelKind, geometry: &SceneGeometry) -> Accelerator {
    Accelerator::build(kind, geometry, None, BvhFlavor::Balanced).unwrap()
}

#[test]
fn ten_thousand_random_rays_hit_the_same_on_both_backends() {
    let geometry = instanced_scene();
    let rays = random_rays(&geometry, 10_000, 7);
    let [embree, obvhs] = AccelKind::ALL.map(|k| build(k, &geometry));
    let agreement = compare(&geometry, &embree, &obvhs, &rays).unwrap_or_else(|e| panic!("{e}"));
    eprintln!("{agreement:?}");
    assert!(
        agreement.hits > 5_000,
        "only {} of 10,000 rays hit: the test would prove little",
        agreement.hits
    );
    // Every kind of surface was hit, on both Killeroos.
    for s in 0..4 {
        assert!(
            rays.iter()
                .any(|r| obvhs.intersect(r).unwrap().map(|h| h.target) == Some(Target::Surface(s))),
            "surface {s} is never hit"
        );
    }
    // Surface-only queries see the same without custom primitives.
    for r in rays.iter().step_by(10) {
        assert_eq!(obvhs.intersect_surfaces(r), obvhs.intersect(r));
    }
}

/// Makes a hit (or its absence) wrong.
type Perturbation = fn(&mut Option<Hit>);

/// A back-end whose every 50th hit is made wrong by `perturb`.
struct Perturbed<'a> {
    accel: &'a Accelerator,
    perturb: Perturbation,
}

/// Whether `ray` is one of the perturbed ones (a hash of its origin picks one in 50).
fn picked(ray: &Ray) -> bool {
    ray.origin.x.to_bits().wrapping_mul(2_654_435_761) % 50 == 0
}

impl Accel for Perturbed<'_> {
    fn intersect(&self, ray: &Ray) -> Result<Option<Hit>, QueryError> {
        let mut h = self.accel.intersect(ray)?;
        if picked(ray) {
            (self.perturb)(&mut h);
        }
        Ok(h)
    }

    fn occluded(&self, ray: &Ray) -> Result<bool, QueryError> {
        Ok(self.intersect(ray)?.is_some())
    }

    fn intersect_surfaces(&self, ray: &Ray) -> Result<Option<Hit>, QueryError> {
        self.intersect(ray)
    }
}

#[test]
fn a_shadow_ray_may_leave_out_the_light_it_aims_at() {
    // The scene's sphere as an area light. Segments from outside towards random points of it,
    // stopping 1 % short of the sphere, cannot meet it: occluded_except must answer as
    // occluded. A segment straight through the sphere and nothing else: occluded sees the
    // sphere, occluded_except (Embree: the light's own mask bit) does not.
    let mut geometry = instanced_scene();
    geometry.surfaces[2].light = Some(0);
    let (center, radius) = (Vec3::new(0.0, 40.0, 20.0), 25.0);
    for kind in AccelKind::ALL {
        let accel = build(kind, &geometry);
        let mut rng = Rng(7);
        let (mut blocked, n) = (0, 2000);
        for ray in random_rays(&geometry, n, 11) {
            let d = (center - ray.origin).normalize();
            let target = center
                + radius * 0.5 * Vec3::new(rng.next_f64() as f32, rng.next_f64() as f32, 0.5);
            let w = (target - ray.origin).normalize();
            // The near root of the sphere along w, 1 % short.
            let oc = ray.origin - center;
            let b = oc.dot(w);
            let t_near = -b - (b * b - oc.length_squared() + radius * radius).sqrt();
            assert!(
                t_near > 0.0 && d.dot(w) > 0.0,
                "the target lies on the sphere"
            );
            let segment = Ray::new(ray.origin, w).segment(0.0, 0.99 * t_near);
            let all = accel.occluded(&segment).unwrap();
            assert_eq!(accel.occluded_except(&segment, 2).unwrap(), all, "{kind}");
            blocked += usize::from(all);
        }
        assert!(
            blocked > 0 && blocked < n,
            "{kind}: {blocked} of {n} blocked"
        );
    }
    let accel = build(AccelKind::Embree, &geometry);
    let through = Ray::new(Vec3::new(0.0, 40.0, 200.0), Vec3::NEG_Z).segment(0.0, 200.0);
    assert!(accel.occluded(&through).unwrap());
    assert!(!accel.occluded_except(&through, 2).unwrap());
    // Only the light is left out: the floor (surface 3) still blocks a segment through it.
    let down = Ray::new(Vec3::new(0.0, 40.0, 200.0), Vec3::NEG_Z).segment(0.0, 400.0);
    assert!(accel.occluded_except(&down, 2).unwrap());
}

#[test]
fn the_comparison_catches_a_backend_with_wrong_hits() {
    // The same comparison as above, with one back-end wrong on 2 % of the rays in one way at a
    // time: each must be caught. (Unperturbed, the comparison passes: the test above.)
    let geometry = instanced_scene();
    let rays = random_rays(&geometry, 10_000, 7);
    let [embree, obvhs] = AccelKind::ALL.map(|k| build(k, &geometry));
    let perturbations: [(&str, Perturbation); 7] = [
        ("t 0.01 % too far", |h| {
            if let Some(h) = h {
                h.t *= 1.0001;
            }
        }),
        ("the neighbouring triangle", |h| {
            if let Some(h) = h {
                h.prim ^= 1;
            }
        }),
        ("u and v swapped", |h| {
            if let Some(h) = h {
                (h.u, h.v) = (h.v, h.u);
            }
        }),
        ("winding reversed", |h| {
            if let Some(h) = h {
                h.ng = -h.ng;
            }
        }),
        ("normal not transformed", |h| {
            if let Some(h) = h.as_mut().filter(|h| h.target == Target::Surface(0)) {
                h.ng = Vec3::new(h.ng.y, h.ng.z, h.ng.x);
            }
        }),
        ("the other instance", |h| {
            if let Some(h) = h {
                h.target = match h.target {
                    Target::Surface(0) => Target::Surface(1),
                    t => t,
                };
            }
        }),
        ("missed", |h| *h = None),
    ];
    for (what, perturb) in perturbations {
        let wrong = Perturbed {
            accel: &obvhs,
            perturb,
        };
        assert!(
            compare(&geometry, &embree, &wrong, &rays).is_err(),
            "a back-end with hits {what} passed the comparison"
        );
    }
}

#[test]
fn a_panicking_custom_primitive_is_the_same_error_on_both_backends() {
    let geometry = SceneGeometry::default();
    let ray = Ray::new(Vec3::new(0.0, 0.0, 5.0), -Vec3::Z);
    let exploded = Err(QueryError::CallbackPanicked("intersect exploded".into()));
    for kind in AccelKind::ALL {
        let custom = Arc::new(Panicky { in_bounds: false });
        let accel = Accelerator::build(kind, &geometry, Some(custom), BvhFlavor::Balanced).unwrap();
        assert_eq!(accel.intersect(&ray), exploded, "{kind}");
        assert_eq!(accel.occluded(&ray).map(|_| None), exploded, "{kind}");
        // The next query reports its own panic, and surface-only queries never call it.
        assert_eq!(accel.intersect(&ray), exploded, "{kind}");
        assert_eq!(accel.intersect_surfaces(&ray), Ok(None), "{kind}");

        let custom = Arc::new(Panicky { in_bounds: true });
        let err = Accelerator::build(kind, &geometry, Some(custom), BvhFlavor::Balanced)
            .err()
            .expect("a bounds panic must fail the build");
        assert!(err.to_string().contains("bounds exploded"), "{kind}: {err}");
    }
}

#[test]
fn every_flavour_builds_and_answers_alike() {
    let geometry = instanced_scene();
    let rays = random_rays(&geometry, 1_000, 11);
    let reference = build(AccelKind::Embree, &geometry);
    for flavor in BvhFlavor::ALL {
        let obvhs = Accelerator::build(AccelKind::Obvhs, &geometry, None, flavor).unwrap();
        compare(&geometry, &reference, &obvhs, &rays).unwrap_or_else(|e| panic!("{flavor:?}: {e}"));
    }
}

/// The Killeroo cage as surface 0, placed as it is, and, when `twice`, placed a second time far
/// out of reach of [`random_rays`] (the mesh then goes through an instance on every back-end).
fn killeroo_as_is(twice: bool) -> SceneGeometry {
    let surface = |transform, name: &str| Surface {
        shape: Shape::mesh(0, transform),
        material: Some(0),
        light: None,
        triangle_lights: None,
        name: name.into(),
    };
    let mut surfaces = vec![surface(Affine3A::IDENTITY, "killeroo")];
    if twice {
        surfaces.push(surface(
            Affine3A::from_translation(Vec3::new(1e5, 0.0, 0.0)),
            "far killeroo",
        ));
    }
    SceneGeometry {
        meshes: vec![crate::common::killeroo_flat_mesh()],
        surfaces,
    }
}

#[test]
fn a_mesh_placed_as_it_is_hits_as_through_an_instance() {
    let (flat, twice) = (killeroo_as_is(false), killeroo_as_is(true));
    // Rays from around the near Killeroo, cut off after 10 times their distance to their aim
    // (≤ 15 box diagonals, ~3,000 units): the far copy, 1e5 away, is out of reach.
    let rays: Vec<Ray> = random_rays(&flat, 5_000, 13)
        .into_iter()
        .map(|r| r.segment(0.0, 1_000.0))
        .collect();
    let [flat_embree, flat_obvhs] = AccelKind::ALL.map(|k| build(k, &flat));
    let [twice_embree, twice_obvhs] = AccelKind::ALL.map(|k| build(k, &twice));
    for (what, a, b) in [
        ("embree: flat vs instanced", &flat_embree, &twice_embree),
        ("obvhs: flat vs instanced", &flat_obvhs, &twice_obvhs),
        ("flat: embree vs obvhs", &flat_embree, &flat_obvhs),
        ("instanced: embree vs obvhs", &twice_embree, &twice_obvhs),
    ] {
        let agreement = compare(&flat, a, b, &rays).unwrap_or_else(|e| panic!("{what}: {e}"));
        eprintln!("{what}: {agreement:?}");
        assert!(
            agreement.hits > 1_000,
            "{what}: only {} of 5,000 rays hit",
            agreement.hits
        );
    }
    // Surface-only queries of a flat mesh beside custom primitives never call them (these
    // panic) and see what the scene without them sees, bit for bit.
    for kind in AccelKind::ALL {
        let custom = Arc::new(Panicky { in_bounds: false });
        let beside = Accelerator::build(kind, &flat, Some(custom), BvhFlavor::Balanced).unwrap();
        let alone = build(kind, &flat);
        for r in &rays {
            assert_eq!(beside.intersect_surfaces(r), alone.intersect(r), "{kind}");
        }
    }
}

/// Mean absolute difference of two images, relative to the first one's mean.
fn relative_difference(a: &[Vec3], b: &[Vec3]) -> f64 {
    let (mut diff, mut sum) = (0.0f64, 0.0f64);
    for (p, q) in a.iter().zip(b) {
        diff += f64::from((*p - *q).abs().element_sum());
        sum += f64::from(p.element_sum());
    }
    diff / sum
}

/// Renders `scene` (a shipped scene file) small with back-end `kind` and `seed`.
fn render_small(scene: &str, kind: AccelKind, seed: u64) -> Vec<Vec3> {
    let mut desc = metarender::scene::load(&repo().join(scene), Purpose::Render).unwrap();
    let s = &mut desc.settings;
    (s.width, s.height, s.spp, s.seed) = (48, 48, 4, seed);
    let world = World::build_with(desc, kind).unwrap();
    let film = metarender::integrator::render(&world, 2).unwrap().0;
    film.pixels
}

#[test]
fn shipped_scenes_render_alike_on_both_backends() {
    // The same seed draws the same samples on both back-ends, and the integrator rebuilds the
    // hit point and normals of a triangle hit from its barycentrics and the mesh, so the
    // images differ only by the f32 rounding of hits (measured: ~1e-8) and where an edge tie
    // sends one path elsewhere. Ties are < 0.01 % of rays (the random-ray test); at 48×48
    // pixels, 4 spp and up to 5 rays per path that is a handful of the 9,216 paths, each
    // moving one pixel by ~1/4 of its value: ~5e-4 of the image. Bound: 2e-3 (measured:
    // 1.0e-9 to 6.1e-8, no tie moved a path). Another seed (independent samples) differs by the
    // Monte Carlo noise at 4 spp (measured: 0.29 to 0.41): it must exceed the bound 20-fold,
    // so that the bound can fail.
    const BOUND: f64 = 2e-3;
    for scene in [
        "scenes/killeroo.toml",
        "scenes/killeroo-sphere.toml",
        "scenes/killeroo-cloak.toml",
        "scenes/killeroo-linear.toml",
    ] {
        let [embree, obvhs] = AccelKind::ALL.map(|k| render_small(scene, k, 1));
        let reseeded = render_small(scene, AccelKind::Embree, 2);
        let same = relative_difference(&embree, &obvhs);
        let noise = relative_difference(&embree, &reseeded);
        eprintln!("{scene}: embree vs obvhs {same:.2e}, another seed {noise:.2e}");
        assert!(
            same < BOUND,
            "{scene}: the back-ends' images differ by {same:.2e}"
        );
        assert!(
            noise > 20.0 * BOUND,
            "{scene}: another seed differs by only {noise:.2e}: the bound proves little"
        );
    }
}
