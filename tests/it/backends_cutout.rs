//! Alpha cut-outs on both back-ends: a masked quad of two triangles in front of an opaque one,
//! placed as it is, instanced (two placements) and baked; a mask by triangle, a fractional
//! mask, and a mask that panics.

use std::sync::Arc;

use glam::{Affine3A, Quat, Vec3};
use metarender::accel::{Accel, AccelKind, Accelerator, Coherence, QueryError};
use metarender::geometry::build_list::Entry;
use metarender::geometry::{AlphaMask, BuildList, BvhFlavor, Ray, Target, hit_uniform};
use metarender::geometry::{Mesh, MeshMaterials, SceneGeometry, Shape, Surface, TriangleMesh};

/// Transparent on triangle 0, opaque on triangle 1.
#[derive(Debug)]
struct SecondTriangleOnly;

impl AlphaMask for SecondTriangleOnly {
    fn opaque(&self, prim: u32, _: f32, _: f32, _: &Ray) -> bool {
        prim == 1
    }
}

/// The same alpha everywhere, stochastic per hit.
#[derive(Debug)]
struct Alpha(f32);

impl AlphaMask for Alpha {
    fn opaque(&self, prim: u32, u: f32, v: f32, ray: &Ray) -> bool {
        hit_uniform(ray, prim, u, v) < self.0
    }
}

/// A mask that panics.
#[derive(Debug)]
struct Exploding;

impl AlphaMask for Exploding {
    fn opaque(&self, _: u32, _: f32, _: f32, _: &Ray) -> bool {
        panic!("alpha texture exploded")
    }
}

/// How the masked quad is placed.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Placing {
    /// Once, with the identity: its triangles go into the top level as they are.
    AsIs,
    /// Twice (the identity, and [`moved`]): an instanced mesh.
    Instanced,
    /// Once by [`moved`], baked into world space.
    Baked,
}

/// The second placement: a turn about z and a shift, so that object and world space differ.
fn moved() -> Affine3A {
    Affine3A::from_rotation_translation(Quat::from_rotation_z(0.6), Vec3::new(6.0, -3.0, 0.0))
}

/// The unit square in z = 0 as triangles 0 = (0,0)(1,0)(1,1), below the diagonal, and
/// 1 = (0,0)(1,1)(0,1), above it, cut out by `mask`; behind it (z = −1) a large opaque quad
/// (surface 0 the masked mesh, 1 the back quad, 2 the mesh's second placement if any).
fn scene(mask: Arc<dyn AlphaMask>, placing: Placing) -> SceneGeometry {
    let corners = [Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::Y];
    let triangles = TriangleMesh::new(&corners, vec![[0, 1, 2], [0, 2, 3]]).unwrap();
    let surface = |shape, name: &str| Surface {
        shape,
        material: Some(0),
        light: None,
        triangle_lights: None,
        name: name.into(),
    };
    let first = match placing {
        Placing::AsIs | Placing::Instanced => Affine3A::IDENTITY,
        Placing::Baked => moved(),
    };
    let mut surfaces = vec![
        surface(Shape::mesh(0, first), "masked"),
        surface(
            Shape::Quad {
                corner: Vec3::new(-20.0, -20.0, -1.0),
                edge1: Vec3::new(40.0, 0.0, 0.0),
                edge2: Vec3::new(0.0, 40.0, 0.0),
            },
            "back",
        ),
    ];
    if placing == Placing::Instanced {
        surfaces.push(surface(Shape::mesh(0, moved()), "masked, moved"));
    }
    let mut geometry = SceneGeometry {
        meshes: vec![Arc::new(Mesh {
            triangles: Arc::new(triangles),
            normals: Vec::new(),
            uvs: None,
            materials: MeshMaterials::Uniform(0),
            bvh: None,
            cutout: Some(mask),
        })],
        surfaces,
    };
    if placing == Placing::Baked {
        geometry.bake_single_placements();
    }
    geometry
}

/// A ray of the test grid: `k` of 10,000 crosses the square's plane at parameter 1 at a point
/// of a 100 × 100 grid off the diagonal and the edges (x ≠ y by at least 0.003), slightly
/// tilted, each in its own direction. Returns the ray in the square's space and whether it
/// crosses triangle 1.
fn grid_ray(k: usize) -> (Ray, bool) {
    let (i, j) = ((k % 100) as f32, (k / 100) as f32);
    let p = Vec3::new((i + 0.3) / 100.0, (j + 0.6) / 100.0, 0.0);
    let a = k as f32 * 0.37;
    let dir = Vec3::new(0.05 * a.sin(), 0.05 * a.cos(), -1.0);
    (Ray::new(p - dir, dir), p.y > p.x)
}

/// The grid's rays placed by `m` (world space), with whether each crosses triangle 1.
fn grid(m: Affine3A) -> Vec<(Ray, bool)> {
    (0..10_000)
        .map(|k| {
            let (r, front) = grid_ray(k);
            let ray = Ray::new(m.transform_point3(r.origin), m.transform_vector3(r.dir));
            (ray, front)
        })
        .collect()
}

/// The placements whose rays a scene is checked with: the mesh's surfaces and their transforms.
fn placements(placing: Placing) -> Vec<(u32, Affine3A)> {
    match placing {
        Placing::AsIs => vec![(0, Affine3A::IDENTITY)],
        Placing::Instanced => vec![(0, Affine3A::IDENTITY), (2, moved())],
        Placing::Baked => vec![(0, moved())],
    }
}

fn build(kind: AccelKind, geometry: &SceneGeometry) -> Accelerator {
    Accelerator::build(kind, geometry, None, BvhFlavor::Balanced)
        .unwrap_or_else(|e| panic!("{kind}: {e}"))
}

const ALL: [Placing; 3] = [Placing::AsIs, Placing::Instanced, Placing::Baked];

#[test]
fn the_build_list_carries_the_mask_as_it_is_instanced_and_baked() {
    let mask: Arc<dyn AlphaMask> = Arc::new(SecondTriangleOnly);
    for placing in ALL {
        let list =
            BuildList::new(&scene(mask.clone(), placing), None, BvhFlavor::Balanced).unwrap();
        match (placing, &list.entries()[0]) {
            (Placing::AsIs | Placing::Baked, Entry::Triangles { cutout, .. }) => {
                assert!(cutout.as_ref() == Some(&mask), "{placing:?}")
            }
            (Placing::Instanced, Entry::Instance { mesh: 0, .. }) => {
                assert!(list.meshes()[0].cutout.as_ref() == Some(&mask))
            }
            (_, e) => panic!("{placing:?}: {e:?}"),
        }
        // The back quad is opaque.
        assert!(matches!(
            &list.entries()[1],
            Entry::Triangles { cutout: None, .. }
        ));
    }
}

#[test]
fn rays_through_a_transparent_triangle_hit_what_is_behind_on_both_backends() {
    let mask: Arc<dyn AlphaMask> = Arc::new(SecondTriangleOnly);
    for placing in ALL {
        let geometry = scene(mask.clone(), placing);
        let accels = AccelKind::ALL.map(|k| build(k, &geometry));
        let (mut front, mut back) = (0, 0);
        for (surface, m) in placements(placing) {
            for (ray, through_opaque) in grid(m) {
                let hits = accels
                    .each_ref()
                    .map(|a| a.intersect(&ray).unwrap().unwrap());
                for (a, h) in accels.iter().zip(&hits) {
                    let what = format!("{placing:?}, {}, {ray:?}: {h:?}", a.kind());
                    if through_opaque {
                        assert_eq!((h.target, h.prim), (Target::Surface(surface), 1), "{what}");
                        assert!((h.t - 1.0).abs() < 1e-5, "{what}");
                    } else {
                        assert_eq!(h.target, Target::Surface(1), "{what}");
                        assert!((h.t - 2.0).abs() < 1e-5, "{what}");
                    }
                    // A shadow ray that ends between the two quads sees the front one only
                    // where it is opaque; one that ends before the front quad sees nothing.
                    let shadow = ray.segment(0.0, 1.5);
                    assert_eq!(a.occluded(&shadow).unwrap(), through_opaque, "{what}");
                    assert_eq!(a.occluded_except(&shadow, 1).unwrap(), through_opaque);
                    assert!(!a.occluded(&ray.segment(0.0, 0.9)).unwrap(), "{what}");
                    assert!(a.occluded(&ray).unwrap(), "{what}");
                }
                assert_eq!(
                    (hits[0].target, hits[0].prim),
                    (hits[1].target, hits[1].prim)
                );
                assert!((hits[0].t - hits[1].t).abs() < 1e-5);
                if through_opaque {
                    front += 1;
                } else {
                    back += 1;
                }
            }
        }
        // Packets answer alike (Embree's 16-wide queries call the filter with their lanes,
        // together when coherent, lane by lane where the rays part when not).
        for a in &accels {
            for (surface, m) in placements(placing) {
                let rays: Vec<Ray> = grid(m).into_iter().map(|(r, _)| r).collect();
                for coherence in [Coherence::Coherent, Coherence::Incoherent] {
                    let mut out = vec![None; rays.len()];
                    a.intersect_packet(&rays, &mut out, coherence).unwrap();
                    for (r, h) in rays.iter().zip(&out) {
                        assert_eq!(
                            *h,
                            a.intersect(r).unwrap(),
                            "{}, surface {surface}, {coherence:?}",
                            a.kind()
                        );
                    }
                }
            }
        }
        eprintln!("{placing:?}: {front} rays hit the front quad, {back} the back one");
        assert!(front > 4_000 && back > 4_000, "{front} {back}");
    }
}

#[test]
fn a_fractional_mask_lets_its_fraction_through_deterministically_on_both_backends() {
    let mask: Arc<dyn AlphaMask> = Arc::new(Alpha(0.3));
    for placing in [Placing::AsIs, Placing::Instanced] {
        let geometry = scene(mask.clone(), placing);
        for kind in AccelKind::ALL {
            let accel = build(kind, &geometry);
            let rays = grid(Affine3A::IDENTITY);
            let mut front = 0;
            for (ray, _) in &rays {
                let h = accel.intersect(ray).unwrap().unwrap();
                let hit_front = h.target == Target::Surface(0);
                assert_eq!(
                    Some(h),
                    accel.intersect(ray).unwrap(),
                    "the same answer twice"
                );
                // The shadow ray along the camera ray agrees with it.
                let shadow = ray.segment(0.0, 1.5);
                assert_eq!(
                    accel.occluded(&shadow).unwrap(),
                    hit_front,
                    "{kind} {ray:?}"
                );
                front += usize::from(hit_front);
            }
            let fraction = front as f64 / rays.len() as f64;
            eprintln!("{placing:?}, {kind}: {fraction} of the rays hit the front quad");
            assert!(
                (fraction - 0.3).abs() < 0.02,
                "{placing:?}, {kind}: {fraction}"
            );
        }
    }
}

#[test]
fn a_panicking_mask_is_a_query_error_on_both_backends() {
    let mask: Arc<dyn AlphaMask> = Arc::new(Exploding);
    for placing in ALL {
        let geometry = scene(mask.clone(), placing);
        for kind in AccelKind::ALL {
            let accel = build(kind, &geometry);
            let (surface_ray, m) = (grid_ray(4321).0, placements(placing)[0].1);
            let ray = Ray::new(
                m.transform_point3(surface_ray.origin),
                m.transform_vector3(surface_ray.dir),
            );
            let expected = Err(QueryError::CallbackPanicked(
                "alpha texture exploded".into(),
            ));
            assert_eq!(accel.intersect(&ray), expected, "{placing:?}, {kind}");
            // Only the masked quad lies on the shadow segment: an occlusion query that met
            // the back quad first could stop without asking the mask.
            assert_eq!(
                accel.occluded(&ray.segment(0.0, 1.5)).map(|_| None),
                expected,
                "{placing:?}, {kind}"
            );
            assert_eq!(
                accel.intersect_surfaces(&ray),
                expected,
                "{placing:?}, {kind}"
            );
            // A ray that meets no masked triangle is answered as usual.
            let past = Ray::new(Vec3::new(-10.0, -10.0, 1.0), Vec3::NEG_Z);
            assert_eq!(
                accel.intersect(&past).unwrap().map(|h| h.target),
                Some(Target::Surface(1))
            );
        }
    }
}
