//! The Embree wrapper against known answers and a brute-force reference.

use std::sync::Arc;

use glam::{Affine3A, DVec3, Vec3};
use metarender::accel::embree::{BuildQuality, Device, SceneBuilder, SceneFlags};
use metarender::accel::{Accel, AccelKind, Accelerator, QueryError};
use metarender::geometry::shape::intersect_sphere;
use metarender::geometry::{Aabb, BvhFlavor, CustomHit, CustomPrimitives, Ray, Target};
use metarender::geometry::{SceneGeometry, Shape, Surface, TriangleMesh};

use crate::common::{Panicky, Rng};

fn triangle() -> Arc<TriangleMesh> {
    let v = [Vec3::ZERO, Vec3::X, Vec3::Y];
    Arc::new(TriangleMesh::new(&v, vec![[0, 1, 2]]).unwrap())
}

#[test]
fn device_is_embree_4() {
    let v = Device::new().unwrap().version();
    assert!((40000..50000).contains(&v), "version {v}");
}

#[test]
fn triangle_hit_where_expected() {
    let device = Device::new().unwrap();
    let mut b = SceneBuilder::new(
        &device,
        BuildQuality::High,
        SceneFlags {
            robust: true,
            ..SceneFlags::default()
        },
    )
    .unwrap();
    let id = b.add_triangles(triangle(), u32::MAX).unwrap();
    let scene = b.commit().unwrap();
    let hit = scene
        .intersect(&Ray::new(Vec3::new(0.25, 0.5, 2.0), -Vec3::Z))
        .unwrap()
        .unwrap();
    assert!((hit.t - 2.0).abs() < 1e-6, "t = {}", hit.t);
    assert_eq!((hit.geom, hit.prim, hit.inst), (id, 0, None));
    // Embree's barycentrics: p = (1-u-v) v0 + u v1 + v v2.
    assert!((hit.u - 0.25).abs() < 1e-6 && (hit.v - 0.5).abs() < 1e-6);
    assert!(hit.ng.normalize().abs_diff_eq(Vec3::Z, 1e-6));
    // Outside the triangle, behind the origin, and beyond t_max: no hit.
    assert!(
        scene
            .intersect(&Ray::new(Vec3::new(0.75, 0.75, 2.0), -Vec3::Z))
            .unwrap()
            .is_none()
    );
    assert!(
        scene
            .intersect(&Ray::new(Vec3::new(0.25, 0.5, 2.0), Vec3::Z))
            .unwrap()
            .is_none()
    );
    let short = Ray::new(Vec3::new(0.25, 0.5, 2.0), -Vec3::Z).segment(0.0, 1.9);
    assert!(!scene.occluded(&short).unwrap());
    assert!(scene.occluded(&short.segment(0.0, 2.1)).unwrap());
}

#[test]
fn masks_select_geometry() {
    let device = Device::new().unwrap();
    let mut b = SceneBuilder::new(&device, BuildQuality::Medium, SceneFlags::default()).unwrap();
    b.add_triangles(triangle(), 0b10).unwrap();
    let scene = b.commit().unwrap();
    let ray = Ray::new(Vec3::new(0.25, 0.25, 1.0), -Vec3::Z);
    assert!(scene.intersect_masked(&ray, 0b10).unwrap().is_some());
    assert!(scene.intersect_masked(&ray, 0b01).unwrap().is_none());
}

/// Analytic spheres as custom primitives.
struct Spheres(Vec<(Vec3, f32)>);

impl CustomPrimitives for Spheres {
    fn count(&self) -> u32 {
        self.0.len() as u32
    }
    fn bounds(&self, prim: u32) -> Aabb {
        let (c, r) = self.0[prim as usize];
        Aabb {
            min: c - Vec3::splat(r),
            max: c + Vec3::splat(r),
        }
    }
    fn intersect(&self, prim: u32, ray: &Ray) -> Option<CustomHit> {
        let (c, r) = self.0[prim as usize];
        intersect_sphere(c, r, ray).map(|(t, ng)| CustomHit { t, ng })
    }
}

#[test]
fn user_sphere_hit_where_expected() {
    let device = Device::new().unwrap();
    let mut b = SceneBuilder::new(&device, BuildQuality::Medium, SceneFlags::default()).unwrap();
    let spheres = Spheres(vec![
        (Vec3::new(0.0, 0.0, -5.0), 1.0),
        (Vec3::new(3.0, 0.0, -5.0), 0.5),
    ]);
    let id = b.add_user(Arc::new(spheres), u32::MAX).unwrap();
    let scene = b.commit().unwrap();
    let hit = scene
        .intersect(&Ray::new(Vec3::ZERO, -Vec3::Z))
        .unwrap()
        .unwrap();
    assert!((hit.t - 4.0).abs() < 1e-5, "t = {}", hit.t);
    assert_eq!((hit.geom, hit.prim), (id, 0));
    assert!(hit.ng.normalize().abs_diff_eq(Vec3::Z, 1e-5));
    // Grazing the second sphere at height 0.3 from its centre: t = 5 − √(0.25 − 0.09).
    let hit = scene
        .intersect(&Ray::new(Vec3::new(3.0, 0.3, 0.0), -Vec3::Z))
        .unwrap()
        .unwrap();
    assert!(
        (hit.t - (5.0 - 0.16f32.sqrt())).abs() < 1e-5,
        "t = {}",
        hit.t
    );
    assert_eq!(hit.prim, 1);
    // From inside, the far wall: t = 1.
    let inside = scene
        .intersect(&Ray::new(Vec3::new(0.0, 0.0, -5.0), Vec3::X))
        .unwrap()
        .unwrap();
    assert!((inside.t - 1.0).abs() < 1e-5);
    assert!(scene.occluded(&Ray::new(Vec3::ZERO, -Vec3::Z)).unwrap());
    assert!(!scene.occluded(&Ray::new(Vec3::ZERO, Vec3::Z)).unwrap());
}

#[test]
fn instances_are_placed_and_reported() {
    let device = Device::new().unwrap();
    let mut child =
        SceneBuilder::new(&device, BuildQuality::Medium, SceneFlags::default()).unwrap();
    child.add_triangles(triangle(), u32::MAX).unwrap();
    let child = child.commit().unwrap();
    let mut top = SceneBuilder::new(&device, BuildQuality::Medium, SceneFlags::default()).unwrap();
    let a = top
        .add_instance(
            &child,
            Affine3A::from_translation(Vec3::new(10.0, 0.0, 0.0)),
            u32::MAX,
        )
        .unwrap();
    let b = top
        .add_instance(&child, Affine3A::from_scale(Vec3::splat(2.0)), u32::MAX)
        .unwrap();
    let scene = top.commit().unwrap();
    let hit = scene
        .intersect(&Ray::new(Vec3::new(10.25, 0.25, 1.0), -Vec3::Z))
        .unwrap()
        .unwrap();
    assert_eq!(hit.inst, Some(a));
    assert!((hit.t - 1.0).abs() < 1e-6);
    // (1.5, 0.2) lies only in the scaled copy.
    let hit = scene
        .intersect(&Ray::new(Vec3::new(1.5, 0.2, 1.0), -Vec3::Z))
        .unwrap()
        .unwrap();
    assert_eq!(hit.inst, Some(b));
    assert_eq!(hit.geom, 0);
}

#[test]
fn callback_panics_become_errors() {
    let device = Device::new().unwrap();
    let mut b = SceneBuilder::new(&device, BuildQuality::Medium, SceneFlags::default()).unwrap();
    b.add_user(Arc::new(Panicky { in_bounds: false }), u32::MAX)
        .unwrap();
    let scene = b.commit().unwrap();
    let ray = Ray::new(Vec3::new(0.0, 0.0, 5.0), -Vec3::Z);
    assert_eq!(
        scene.intersect(&ray),
        Err(QueryError::CallbackPanicked("intersect exploded".into()))
    );
    assert_eq!(
        scene.occluded(&ray),
        Err(QueryError::CallbackPanicked("intersect exploded".into()))
    );
    // The panic left no state behind: the next query reports its own panic the same way, and
    // other scenes on the device still answer.
    assert!(matches!(
        scene.intersect(&ray),
        Err(QueryError::CallbackPanicked(_))
    ));
    let mut ok = SceneBuilder::new(&device, BuildQuality::Medium, SceneFlags::default()).unwrap();
    ok.add_triangles(triangle(), u32::MAX).unwrap();
    let ok = ok.commit().unwrap();
    assert!(
        ok.intersect(&Ray::new(Vec3::new(0.25, 0.25, 1.0), -Vec3::Z))
            .unwrap()
            .is_some()
    );

    let mut b = SceneBuilder::new(&device, BuildQuality::Medium, SceneFlags::default()).unwrap();
    b.add_user(Arc::new(Panicky { in_bounds: true }), u32::MAX)
        .unwrap();
    let err = b.commit().err().expect("bounds panic must fail the commit");
    assert!(err.to_string().contains("bounds exploded"), "{err}");
}

/// Möller–Trumbore in double precision: the closest (t, triangle) over all triangles.
fn brute_force(mesh: &TriangleMesh, o: DVec3, d: DVec3) -> Option<(f64, u32)> {
    let mut best: Option<(f64, u32)> = None;
    for t in 0..mesh.triangle_count() as u32 {
        let [a, b, c] = mesh.triangle(t).map(|p| p.as_dvec3());
        let (e1, e2) = (b - a, c - a);
        let p = d.cross(e2);
        let det = e1.dot(p);
        if det.abs() < 1e-30 {
            continue;
        }
        let inv = 1.0 / det;
        let s = o - a;
        let u = s.dot(p) * inv;
        if !(0.0..=1.0).contains(&u) {
            continue;
        }
        let q = s.cross(e1);
        let v = d.dot(q) * inv;
        if v < 0.0 || u + v > 1.0 {
            continue;
        }
        let dist = e2.dot(q) * inv;
        if dist > 0.0 && best.is_none_or(|(b, _)| dist < b) {
            best = Some((dist, t));
        }
    }
    best
}

/// The Killeroo as the one surface of a scene.
fn killeroo() -> SceneGeometry {
    SceneGeometry {
        meshes: vec![crate::common::killeroo_flat_mesh()],
        surfaces: vec![Surface {
            shape: Shape::mesh(0, Affine3A::IDENTITY),
            material: None,
            light: None,
            triangle_lights: None,
            name: "killeroo".into(),
        }],
    }
}

#[test]
fn closest_hits_match_brute_force_on_the_killeroo() {
    for kind in AccelKind::ALL {
        closest_hits_match_brute_force(kind);
    }
}

/// 10,000 random rays into the Killeroo through back-end `kind`, against double precision.
fn closest_hits_match_brute_force(kind: AccelKind) {
    let geometry = killeroo();
    let mesh = geometry.meshes[0].triangles.clone();
    let scene = Accelerator::build(kind, &geometry, None, BvhFlavor::Balanced).unwrap();
    let bounds = geometry.surfaces[0].shape.bounds(&geometry.meshes);
    let (lo, hi) = (bounds.min.as_dvec3(), bounds.max.as_dvec3());
    let (centre, radius) = ((lo + hi) / 2.0, (hi - lo).length());

    let mut rng = Rng(42);
    let (mut rays, mut hits, mut ambiguous) = (0, 0, 0);
    while rays < 10_000 {
        // From a random point on a sphere around the mesh towards a random point in its box.
        let z = 2.0 * rng.next_f64() - 1.0;
        let phi = std::f64::consts::TAU * rng.next_f64();
        let r = (1.0 - z * z).sqrt();
        let o = centre + radius * DVec3::new(r * phi.cos(), r * phi.sin(), z);
        let target = lo + (hi - lo) * DVec3::new(rng.next_f64(), rng.next_f64(), rng.next_f64());
        let d = (target - o).normalize();
        let (o, d) = (o.as_vec3().as_dvec3(), d.as_vec3().as_dvec3());
        rays += 1;
        let got = scene
            .intersect(&Ray::new(o.as_vec3(), d.as_vec3()))
            .unwrap();
        let want = brute_force(&mesh, o, d);
        match (got, want) {
            (None, None) => {}
            (Some(g), Some((t, prim))) => {
                hits += 1;
                assert_eq!(g.target, Target::Surface(0), "{kind}");
                let rel = (f64::from(g.t) - t).abs() / t;
                assert!(
                    rel < 1e-4,
                    "{kind} ray {rays}: t {} vs {t} (rel {rel:e})",
                    g.t
                );
                if g.prim != prim {
                    // Only a tie (a shared edge or vertex) may pick another triangle.
                    let other = brute_force_single(&mesh, o, d, g.prim);
                    assert!(
                        other.is_some_and(|t2| (t2 - t).abs() / t < 1e-4),
                        "{kind} ray {rays}: primitive {} vs {prim}",
                        g.prim
                    );
                    ambiguous += 1;
                }
            }
            (g, w) => {
                // A ray through an edge may be caught by one side only in float: allow it only
                // if the brute-force hit lies within float precision of a triangle edge.
                let near_edge = w.map(|(_, p)| grazes_edge(&mesh, o, d, p)).unwrap_or(true)
                    && g.map(|h| grazes_edge(&mesh, o, d, h.prim)).unwrap_or(true);
                assert!(near_edge, "{kind} ray {rays}: {g:?} vs brute force {w:?}");
                ambiguous += 1;
            }
        }
    }
    assert!(
        hits > 3_000,
        "{kind}: only {hits} of {rays} rays hit: the test would prove little"
    );
    assert!(
        ambiguous < 20,
        "{kind}: {ambiguous} edge cases out of {rays}"
    );
}

/// The intersection distance with triangle `t` alone, with a small tolerance on the edges.
fn brute_force_single(mesh: &TriangleMesh, o: DVec3, d: DVec3, t: u32) -> Option<f64> {
    let [a, b, c] = mesh.triangle(t).map(|p| p.as_dvec3());
    let n = (b - a).cross(c - a);
    let dist = (a - o).dot(n) / d.dot(n);
    let p = o + dist * d;
    let inside = [(a, b), (b, c), (c, a)]
        .iter()
        .all(|&(e0, e1)| (e1 - e0).cross(p - e0).dot(n) >= -1e-6 * n.length_squared());
    (inside && dist > 0.0).then_some(dist)
}

/// Whether the ray passes within float precision of an edge of triangle `t`.
fn grazes_edge(mesh: &TriangleMesh, o: DVec3, d: DVec3, t: u32) -> bool {
    let [a, b, c] = mesh.triangle(t).map(|p| p.as_dvec3());
    let n = (b - a).cross(c - a);
    let dist = (a - o).dot(n) / d.dot(n);
    let p = o + dist * d;
    [(a, b), (b, c), (c, a)].iter().any(|&(e0, e1)| {
        let e = e1 - e0;
        let off = (p - e0).cross(e).length() / e.length();
        off < 1e-4 * (1.0 + p.abs().max_element())
    })
}
