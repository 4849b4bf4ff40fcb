//! Metamaterial volumes as a back-end's custom primitives: entry through the back-end,
//! transport with chord queries against the scene's surfaces.

use std::sync::Arc;

use glam::{Affine3A, DVec3, Vec3};
use metarender::accel::{Accel, AccelKind, Accelerator};
use metarender::geometry::{Aabb, BvhFlavor, Ray, Target};
use metarender::geometry::{Mesh, MeshMaterials, SceneGeometry, Shape, Surface, TriangleMesh};
use metarender::transport::Volumes;
use metarender::transport::crossing::{self, Stop};
use metarender_media::medium::{Medium, Status};
use metarender_media::spec::MediumSpec;

fn medium(json: &str) -> Medium {
    serde_json::from_str::<MediumSpec>(json)
        .unwrap()
        .build()
        .unwrap()
}

/// A square of side `2·half` in the plane x = `x`, facing ±x.
fn square_x(x: f32, half: f32) -> Arc<TriangleMesh> {
    let v = [
        Vec3::new(x, -half, -half),
        Vec3::new(x, half, -half),
        Vec3::new(x, half, half),
        Vec3::new(x, -half, half),
    ];
    Arc::new(TriangleMesh::new(&v, vec![[0, 1, 2], [0, 2, 3]]).unwrap())
}

/// The back-end `kind` over `surfaces` (each a mesh placed once) with `media` as its custom
/// primitives.
fn scene_with(
    kind: AccelKind,
    media: Vec<Medium>,
    surfaces: &[Arc<TriangleMesh>],
) -> (Accelerator, Arc<[Medium]>) {
    let geometry = SceneGeometry {
        meshes: surfaces
            .iter()
            .map(|m| {
                Arc::new(Mesh {
                    triangles: m.clone(),
                    normals: Vec::new(),
                    uvs: None,
                    materials: MeshMaterials::Uniform(0),
                    bvh: None,
                    cutout: None,
                })
            })
            .collect(),
        surfaces: (0..surfaces.len())
            .map(|i| Surface {
                shape: Shape::mesh(i, Affine3A::IDENTITY),
                material: None,
                light: None,
                triangle_lights: None,
                name: format!("square {i}"),
            })
            .collect(),
    };
    let media: Arc<[Medium]> = media.into();
    let volumes = Arc::new(Volumes {
        media: media.clone(),
    });
    let accel = Accelerator::build(kind, &geometry, Some(volumes), BvhFlavor::Balanced).unwrap();
    (accel, media)
}

/// A box around everything: every chord inside a medium is queried (the general path).
const EVERYWHERE: &[Aabb] = &[Aabb {
    min: Vec3::NEG_INFINITY,
    max: Vec3::INFINITY,
}];

/// [`scene_with`] on every back-end.
fn scenes(media: Vec<Medium>, surfaces: &[Arc<TriangleMesh>]) -> Vec<(Accelerator, Arc<[Medium]>)> {
    AccelKind::ALL
        .map(|kind| scene_with(kind, media.clone(), surfaces))
        .into()
}

#[test]
fn luneburg_entry_comes_from_embree_and_focuses_on_the_pole() {
    for (scene, media) in scenes(
        vec![medium(r#"{"medium": "luneburg", "radius": 1.0}"#)],
        &[],
    ) {
        for b in [0.2f64, 0.6] {
            let ray = Ray::new(Vec3::new(-3.0, b as f32, 0.0), Vec3::X);
            let hit = scene
                .intersect(&ray)
                .unwrap()
                .expect("the ray meets the lens");
            assert_eq!(hit.target, Target::Custom);
            let x0 = DVec3::new(-(1.0 - b * b).sqrt(), b, 0.0);
            let entry = ray.at(hit.t).as_dvec3();
            assert!((entry - x0).length() < 1e-5, "entry {entry} vs {x0}");
            // Continue from the exact entry point (f32 hits are only good to ~1e-7 relative).
            let (t, surface) =
                crossing::enter(&scene, &media[hit.prim as usize], &[], (x0, DVec3::X), None)
                    .unwrap();
            assert_eq!(t.status, Status::Exited);
            assert!(surface.is_none());
            assert!(
                (t.position - DVec3::X).length() < 1e-6,
                "exit {}",
                t.position
            );
            assert!(
                (t.direction + x0).length() < 1e-6,
                "direction {}",
                t.direction
            );
        }
    }
}

#[test]
fn geometry_inside_a_medium_is_hit_along_the_curved_path() {
    // A screen at x = 0.5 inside a Luneburg lens of radius 1: the bent ray hits it.
    for (scene, media) in scenes(
        vec![medium(r#"{"medium": "luneburg", "radius": 1.0}"#)],
        &[square_x(0.5, 0.4)],
    ) {
        let b = 0.5f64;
        let x0 = DVec3::new(-(1.0 - b * b).sqrt(), b, 0.0);
        let (t, surface) =
            crossing::enter(&scene, &media[0], EVERYWHERE, (x0, DVec3::X), None).unwrap();
        assert_eq!(t.status, Status::Hit);
        let Some(Stop::Surface(_, hit, 0)) = surface else {
            panic!("the screen's hit, not {surface:?}")
        };
        assert!((t.position.x - 0.5).abs() < 1e-5, "hit at {}", t.position);
        // The closed form (docs/design.md §3.5, §4.4): from the rim (n = 1) the path is the
        // ellipse x(τ) = x₀ cos τ + x̂ sin τ, whose x = −√(1 − b²) cos τ + sin τ rises through
        // 0.5 once on (0, π/2): √(2 − b²) sin(τ − φ) = 0.5 with φ = atan2(√(1 − b²), 1). The
        // hit is at y = b cos τ (0.22621). The hit lies on the straight chord of the step that
        // crosses the screen, off the curved path by the chord's sagitta: 1e-3 (seen: 1.5e-4;
        // the straight line, y = b, is off by 0.27).
        let c = (1.0 - b * b).sqrt();
        let tau = c.atan2(1.0) + (0.5 / (2.0 - b * b).sqrt()).asin();
        let want = DVec3::new(0.5, b * tau.cos(), 0.0);
        assert!((want.x - (tau.sin() - c * tau.cos())).abs() < 1e-15);
        assert!(
            (t.position - want).length() < 1e-3,
            "hit at {}, closed form {want}",
            t.position
        );
        assert!(hit.prim < 2, "one of the screen's two triangles");
    }
}

#[test]
fn pendry_cloak_hides_what_is_inside_and_shows_what_is_behind() {
    for method in ["transformed-sdf", "geodesic"] {
        let cloak = medium(&format!(
            r#"{{"medium": "pendry-cloak", "inner_radius": 0.5, "outer_radius": 1.0, "method": "{method}"}}"#
        ));
        // A square hidden in the cavity, and a wall behind the cloak.
        let hidden = square_x(0.0, 0.3);
        let wall = square_x(5.0, 10.0);
        for (scene, media) in scenes(vec![cloak], &[hidden, wall]) {
            let ray = Ray::new(Vec3::new(-3.0, 0.2, 0.1), Vec3::X);
            let hit = scene.intersect(&ray).unwrap().unwrap();
            assert_eq!(
                hit.target,
                Target::Custom,
                "{method}: the cloak is met first"
            );
            let entry = DVec3::new(-(1.0f64 - 0.05).sqrt(), 0.2, 0.1);
            let (t, surface) =
                crossing::enter(&scene, &media[0], EVERYWHERE, (entry, DVec3::X), None).unwrap();
            assert_eq!(
                t.status,
                Status::Exited,
                "{method}: the hidden square is never reached"
            );
            assert!(surface.is_none());
            // Leaving on the incident line, the ray meets the wall where it would without the cloak.
            let out =
                Ray::new(t.position.as_vec3(), t.direction.as_vec3()).segment(1e-4, f32::INFINITY);
            let wall_hit = scene.intersect_surfaces(&out).unwrap().unwrap();
            let p = out.at(wall_hit.t);
            assert!(
                (p - Vec3::new(5.0, 0.2, 0.1)).length() < 1e-5,
                "{method}: wall hit at {p}"
            );
        }
    }
}

#[test]
fn a_ray_leaving_a_surface_inside_the_cloak_follows_the_cloaks_path_out() {
    // Pendry cloak R1 = 0.5, R2 = 1: the ray at height b = 0.4 along +x is Φ of the virtual line
    // through x′ = (−0.3, 0.4, 0), where r′ = 0.5, Φ(x′) = 1.5 x′ = (−0.45, 0.6, 0) and the
    // tangent DΦ e_x = α e_x + x′ ∂α/∂x = (1.14, 0.48, 0) (α = R1/r′ + ½ = 1.5, ∂α/∂x = 1.2).
    // Started there, it must leave where the whole ray leaves: (√0.84, 0.4, 0), going +x.
    for method in ["transformed-sdf", "geodesic"] {
        for (scene, media) in scenes(
            vec![medium(&format!(
                r#"{{"medium": "pendry-cloak", "inner_radius": 0.5, "outer_radius": 1.0, "method": "{method}"}}"#
            ))],
            &[],
        ) {
            let start = DVec3::new(-0.45, 0.6, 0.0);
            assert!(media[0].contains(start));
            let (t, _) = crossing::leave(
                &scene,
                &media[0],
                &[],
                (start, DVec3::new(1.14, 0.48, 0.0)),
                None,
            )
            .unwrap();
            assert_eq!(t.status, Status::Exited);
            let want = DVec3::new(0.84f64.sqrt(), 0.4, 0.0);
            assert!(
                (t.position - want).length() < 1e-6,
                "{method}: exit {}",
                t.position
            );
            assert!(
                (t.direction - DVec3::X).length() < 1e-6,
                "{method}: direction {}",
                t.direction
            );
        }
    }
}
