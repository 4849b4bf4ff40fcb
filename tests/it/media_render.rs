//! Metamaterials in rendered images: the image-level oracles of docs/design.md §4 (3 and 8).
//!
//! Each comparison renders two scenes with the same seed and sample count. A medium that is
//! invisible in ray optics sends every camera, light and BSDF ray on along its own straight line,
//! so both images see the same samples and agree far below their Monte Carlo noise; a medium
//! that bends light changes the image by far more than that noise.

use metarender::accel::AccelKind;
use metarender::render::film::Film;
use metarender::scene::Purpose;
use metarender::world::World;

use crate::common::Dir;

/// A room corner with a quad light, and `extra` objects (TOML).
fn scene(extra: &str) -> String {
    format!(
        r#"[render]
width = 40
height = 30
spp = 8
max_depth = 3
seed = 7

[camera]
eye = [0.0, 1.0, 6.0]
look_at = [0.0, 0.5, 0.0]
fov = 45.0

[[materials]]
name = "white"
type = "diffuse"
reflectance = 0.7

[[materials]]
name = "red"
type = "diffuse"
reflectance = [0.8, 0.1, 0.1]

[[materials]]
name = "lamp"
type = "emissive"
radiance = 20.0

[[objects]]
type = "quad"
corner = [-5.0, -1.0, -5.0]
edge1 = [0.0, 0.0, 10.0]
edge2 = [10.0, 0.0, 0.0]
material = "white"

[[objects]]
type = "quad"
corner = [-5.0, -1.0, -3.0]
edge1 = [10.0, 0.0, 0.0]
edge2 = [0.0, 8.0, 0.0]
material = "white"

[[objects]]
type = "quad"
corner = [-1.0, 4.0, -1.0]
edge1 = [2.0, 0.0, 0.0]
edge2 = [0.0, 0.0, 2.0]
material = "lamp"
{extra}"#
    )
}

const HIDDEN_BALL: &str = r#"
[[objects]]
type = "sphere"
center = [0.0, 0.6, 0.0]
radius = 0.45
material = "red"
"#;

fn cloak(extra_keys: &str) -> String {
    format!(
        "\n[[objects]]\ntype = \"medium\"\nname = \"cloak\"\nmedium = \"pendry-cloak\"\n\
         center = [0.0, 0.6, 0.0]\ninner_radius = 0.5\nouter_radius = 1.0\n{extra_keys}\n"
    )
}

/// Renders a scene on the default back-end.
fn render(text: &str) -> Film {
    render_on(AccelKind::default(), text)
}

/// Renders a scene on back-end `kind`.
fn render_on(kind: AccelKind, text: &str) -> Film {
    let dir = Dir::new();
    let path = dir.write("s.toml", text);
    let scene = metarender::scene::load(&path, Purpose::Render).unwrap_or_else(|e| panic!("{e}"));
    let world = World::build_with(scene, kind).unwrap_or_else(|e| panic!("{e}"));
    metarender::integrator::render(&world, 2).expect("render").0
}

/// Mean absolute difference between two images, relative to the first one's mean.
fn relative_difference(a: &Film, b: &Film) -> f64 {
    let (mut diff, mut sum) = (0.0f64, 0.0f64);
    for (p, q) in a.pixels.iter().zip(&b.pixels) {
        diff += f64::from((*p - *q).abs().element_sum());
        sum += f64::from(p.element_sum());
    }
    let d = diff / sum;
    eprintln!("relative image difference {d:.3e}");
    d
}

#[test]
fn a_pendry_cloak_hides_the_ball_inside_it() {
    for kind in AccelKind::ALL {
        let empty = render_on(kind, &scene(""));
        for method in ["transformed-sdf", "geodesic"] {
            let cloaked = render_on(
                kind,
                &scene(&format!(
                    "{HIDDEN_BALL}{}",
                    cloak(&format!("method = \"{method}\""))
                )),
            );
            let d = relative_difference(&empty, &cloaked);
            // Different samples of this scene differ by ~10 % per pixel at 8 spp; the same
            // samples through a perfect cloak differ only by f32 rounding of the exit rays
            // (seen: 1e-7).
            assert!(
                d < 1e-5,
                "{kind}, {method}: cloaked image differs from the empty scene by {d:.2e}"
            );
        }
    }
    // Without the cloak the ball is plainly there: the oracle can fail.
    let empty = render(&scene(""));
    let ball = render(&scene(HIDDEN_BALL));
    let d = relative_difference(&empty, &ball);
    assert!(d > 2e-2, "the bare ball changes the image by only {d:.2e}");
}

#[test]
fn lights_in_a_cloaks_cavity_are_hidden() {
    // A sphere light and a point light inside the cavity: no ray from outside reaches them, so
    // the room is lit as without them. (A shadow ray aimed at the sphere light is crossed by
    // the cloak on its own line, past the light: it must not count as reaching it. The point
    // light's shadow rays look for a target inside the cloak's ball, and take the general path.)
    let empty = render(&scene(""));
    let lamps = "\n[[lights]]\ntype = \"sphere\"\ncenter = [0.0, 0.6, 0.0]\nradius = 0.2\n\
                 radiance = 50.0\n\n[[lights]]\ntype = \"point\"\nposition = [0.1, 0.7, 0.0]\n\
                 intensity = 20.0\n";
    let hidden = render(&scene(&format!("{lamps}{}", cloak(""))));
    let d = relative_difference(&empty, &hidden);
    assert!(d < 1e-5, "lights in the cavity change the image by {d:.2e}");
    // Without the cloak they light the room.
    let d = relative_difference(&empty, &render(&scene(lamps)));
    assert!(d > 1e-1, "the bare lamps change the image by only {d:.2e}");
}

#[test]
fn the_papers_cloak_without_refraction_is_visible() {
    // interface = "none" skips the refraction at the outer boundary (the paper's figure 7).
    let empty = render(&scene(""));
    let visible = render(&scene(&format!(
        "{HIDDEN_BALL}{}",
        cloak("interface = \"none\"")
    )));
    let d = relative_difference(&empty, &visible);
    assert!(
        d > 1e-2,
        "the paper's cloak changes the image by only {d:.2e}"
    );
}

#[test]
fn a_euclidean_metric_renders_as_no_medium() {
    let empty = render(&scene(""));
    let flat = render(&scene(
        "\n[[objects]]\ntype = \"medium\"\nmedium = \"metric\"\ncenter = [0.5, 0.3, 0.5]\n\
         radius = 1.2\nxx = 1\nxy = 0\nxz = 0\nyy = 1\nyz = 0\nzz = 1\n",
    ));
    let d = relative_difference(&empty, &flat);
    assert!(d < 1e-5, "g = I changes the image by {d:.2e}");
}

#[test]
fn point_lights_and_surfaces_inside_euclidean_media_render_as_without_them() {
    // A point light inside one g = I ball and near another, and the floor cutting through a
    // third: the transported rays are the straight ones, so nothing may change.
    let light = "\n[[lights]]\ntype = \"point\"\nposition = [1.5, 1.0, 1.0]\nintensity = 4.0\n";
    let flat = |c: &str, r: f32| {
        format!(
            "\n[[objects]]\ntype = \"medium\"\nmedium = \"metric\"\ncenter = {c}\nradius = {r}\n\
             xx = 1\nxy = 0\nxz = 0\nyy = 1\nyz = 0\nzz = 1\n"
        )
    };
    let media = format!(
        "{light}{}{}{}",
        flat("[1.5, 1.0, 1.0]", 0.5),
        flat("[-1.0, 1.0, 1.0]", 0.6),
        flat("[0.0, -1.0, 1.5]", 0.8)
    );
    for kind in AccelKind::ALL {
        let empty = render_on(kind, &scene(light));
        let d = relative_difference(&empty, &render_on(kind, &scene(&media)));
        assert!(
            d < 1e-5,
            "{kind}: g = I media around a light and the floor change the image by {d:.2e}"
        );
    }
}

#[test]
fn a_glass_like_index_ball_bends_the_view() {
    // The same ball as a constant-index medium refracts the room behind it.
    let empty = render(&scene(""));
    let lens = render(&scene(
        "\n[[objects]]\ntype = \"medium\"\nmedium = \"index\"\nn = \"1.5\"\n\
         center = [0.0, 0.6, 0.0]\nradius = 0.8\n",
    ));
    let d = relative_difference(&empty, &lens);
    assert!(
        d > 1e-2,
        "an n = 1.5 ball changes the image by only {d:.2e}"
    );
}

#[test]
fn a_medium_that_cannot_render_is_refused_before_rendering_at_its_key() {
    // g_xx = 1 − 2y is not positive definite above y = 0.5, inside the ball: the load-time
    // sampling of the medium finds it, so nothing is rendered.
    let dir = crate::common::Dir::new();
    dir.write(
        "s.toml",
        &scene(
            "\n[[objects]]\ntype = \"medium\"\nname = \"bad\"\nmedium = \"metric\"\n\
             center = [0.0, 0.6, 0.0]\nradius = 0.8\nxx = \"1 - 2*y\"\nxy = 0\nxz = 0\n\
             yy = 1\nyz = 0\nzz = 1\n",
        ),
    );
    let out = crate::common::metarender(&dir.path(""), &["render", "s.toml", "-o", "o.exr"]);
    crate::common::assert_error(
        &out,
        &[
            "s.toml:",
            ": medium: xx: the metric is not positive definite at (",
        ],
    );
    assert_eq!(dir.files(), ["s.toml"], "nothing written");
}
