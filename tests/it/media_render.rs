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

/// A unit cube (±1), which every test scene may place as `file = "cube.obj"`.
const CUBE_OBJ: &str = "v -1 -1 -1\nv 1 -1 -1\nv 1 1 -1\nv -1 1 -1\nv -1 -1 1\nv 1 -1 1\nv 1 1 1\n\
                        v -1 1 1\nf 1 3 2\nf 1 4 3\nf 5 6 7\nf 5 7 8\nf 1 2 6\nf 1 6 5\n\
                        f 2 3 7\nf 2 7 6\nf 3 4 8\nf 3 8 7\nf 4 1 5\nf 4 5 8\n";

/// What the cloak of [`cloak`] hides besides [`HIDDEN_BALL`]: a smaller ball and a turned cube
/// side by side in its cavity (r < 0.5 about (0, 0.6, 0)). The cube's corners reach 0.42 from
/// the cloak's centre; the bounding balls of its triangles reach 0.52, into the shell.
const CAVITY_SURFACES: &str = r#"
[[objects]]
type = "sphere"
center = [-0.2, 0.6, 0.0]
radius = 0.2
material = "red"

[[objects]]
type = "mesh"
file = "cube.obj"
material = "white"
transform = [{ translate = [0.22, 0.65, 0.0] }, { rotate = [30.0, 1.0, 1.0, 0.0] }, { scale = 0.12 }]
"#;

/// A small ball in the cloak's shell (0.65 < r < 0.85): it bends or stops crossings.
const SHELL_BALL: &str = r#"
[[objects]]
type = "sphere"
center = [0.0, 1.35, 0.0]
radius = 0.1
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
    dir.write("cube.obj", CUBE_OBJ);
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
        // The ball, and a ball and a turned cube side by side in the cavity.
        for (hidden, method) in [HIDDEN_BALL, CAVITY_SURFACES]
            .into_iter()
            .flat_map(|h| [(h, "transformed-sdf"), (h, "geodesic")])
        {
            let cloak = cloak(&format!("method = \"{method}\""));
            // Both forms of `path`: the wavefront's shadow packets must leave to the lanes'
            // tracers the segments through the cloak, whose primitive would block them.
            for integrator in ["path-scalar", "path"] {
                let text = scene(&format!("{hidden}{cloak}")).replacen(
                    "[render]\n",
                    &format!("[render]\nintegrator = \"{integrator}\"\n"),
                    1,
                );
                let d = relative_difference(&empty, &render_on(kind, &text));
                // Different samples of this scene differ by ~10 % per pixel at 8 spp; the same
                // samples through a perfect cloak differ only by f32 rounding of the exit rays
                // (seen: 0, bit for bit: the same f32 rays go on past the cloak).
                assert!(
                    d < 1e-5,
                    "{kind}, {method}, {integrator}: cloaked image differs from the empty scene by {d:.2e}"
                );
            }
        }
    }
    // Without the cloak the ball is plainly there: the oracle can fail.
    let empty = render(&scene(""));
    let ball = render(&scene(HIDDEN_BALL));
    let d = relative_difference(&empty, &ball);
    assert!(d > 2e-2, "the bare ball changes the image by only {d:.2e}");
    let d = relative_difference(&empty, &render(&scene(CAVITY_SURFACES)));
    assert!(
        d > 1e-2,
        "the bare ball and cube change the image by only {d:.2e}"
    );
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

/// The camera of [`scene`].
fn camera() -> metarender::render::camera::Camera {
    let dir = Dir::new();
    let path = dir.write("s.toml", &scene(""));
    metarender::scene::load(&path, Purpose::Render)
        .unwrap_or_else(|e| panic!("{e}"))
        .camera
}

/// What the paper's figure 7 shows, checked on `image` against the `empty` scene: the cloak
/// without refraction bends the view (the image changes by more than 1e-2), the room is seen
/// through it (where the view rays meet the cloak, at least a third of the empty scene's light:
/// the bent rays reach the lit floor and wall), and the hidden ball is not (the room and its
/// lamp are white, so where the red ball showed, red would exceed green by 0.7 of the ball's
/// light: the red-to-green ratio of the cloak's pixels stays within 1e-3 of 1).
fn shows_the_papers_cloak(empty: &Film, image: &Film) -> Result<(), String> {
    let d = relative_difference(empty, image);
    if d <= 1e-2 {
        return Err(format!("the image changed by only {d:.2e}"));
    }
    let cam = camera();
    let centre = glam::Vec3::new(0.0, 0.6, 0.0);
    let (mut seen, mut room, mut red, mut green) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for y in 0..image.height {
        for x in 0..image.width {
            let c = glam::Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
            let r = cam.ray(c / glam::Vec2::new(image.width as f32, image.height as f32));
            let d = r.dir.normalize();
            let v = centre - r.origin;
            // view rays that enter the cloak's outer sphere (radius 1) well inside its rim
            if (v - d * v.dot(d)).length() < 0.9 {
                let p = image.get(x, y);
                seen += f64::from(p.element_sum());
                room += f64::from(empty.get(x, y).element_sum());
                (red, green) = (red + f64::from(p.x), green + f64::from(p.y));
            }
        }
    }
    if seen.is_nan() || seen <= room / 3.0 {
        return Err(format!(
            "the cloak's pixels hold {seen:.3} of the room's {room:.3}"
        ));
    }
    let ratio = red / green;
    if ratio.is_nan() || (ratio - 1.0).abs() >= 1e-3 {
        return Err(format!("red/green = {ratio:.4} in the cloak's pixels"));
    }
    Ok(())
}

#[test]
fn the_papers_cloak_without_refraction_is_visible() {
    // interface = "none" skips the refraction at the outer boundary (the paper's figure 7).
    let empty = render(&scene(""));
    let visible = render(&scene(&format!(
        "{HIDDEN_BALL}{}",
        cloak("interface = \"none\"")
    )));
    shows_the_papers_cloak(&empty, &visible).unwrap_or_else(|e| panic!("paper's cloak: {e}"));
    // Negative controls: an opaque black ball in the cloak's place changes the image as much
    // (the old check, "changed by 1 %", let it pass), but hides the room; the bare red ball
    // shows itself.
    let black = "\n[[materials]]\nname = \"black\"\ntype = \"diffuse\"\nreflectance = 0.0\n\n\
                 [[objects]]\ntype = \"sphere\"\ncenter = [0.0, 0.6, 0.0]\nradius = 1.0\n\
                 material = \"black\"\n";
    for (name, extra) in [("black ball", black), ("bare ball", HIDDEN_BALL)] {
        let e = shows_the_papers_cloak(&empty, &render(&scene(extra)));
        eprintln!("{name}: {e:?}");
        assert!(e.is_err(), "the {name} passes for the paper's cloak");
    }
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

/// Where `world`'s tracer takes the ray `o + s d` (on its f32 rounding, as a renderer's ray,
/// and on the exact f64 line, as `metarender trace`): a surface point, or `None` (escaped or
/// absorbed), with whether it was absorbed.
fn arrivals(world: &World, o: glam::DVec3, d: glam::DVec3) -> [(Option<glam::Vec3>, bool); 2] {
    use metarender::transport::Reach;
    let at = |a: metarender::transport::Arrival| match a.reach {
        Reach::Surface(si) => (Some(si.p), false),
        Reach::Absorbed => (None, true),
        _ => (None, false),
    };
    let ray = metarender::geometry::Ray::new(o.as_vec3(), d.as_vec3());
    [
        at(world
            .tracer()
            .trace(&ray, f32::INFINITY, None)
            .expect("trace")),
        at(world.tracer().trace_line(o, d).expect("trace_line")),
    ]
}

/// The world of [`scene`] with `extra`.
fn world_of(extra: &str) -> World {
    let dir = Dir::new();
    dir.write("cube.obj", CUBE_OBJ);
    crate::common::world(&dir.write("s.toml", &scene(extra)))
}

#[test]
fn rays_from_the_cloaks_outer_sphere_go_on_as_through_empty_space() {
    // Issue 21, class 4: a ray starting on the outer sphere, or within ~1e-9 of it, crossed the
    // shell unbent but as if outside it, straight into the cavity and the hidden ball; one from
    // just inside was carried without the entry law (bent, as the paper's cloak). The analytic
    // path (docs/design.md §3.3, §4.3): a ray entering the cloak leaves on its own line, so it
    // reaches what the same ray reaches in the empty room. Seeded rays from within ±1e-9·R of
    // the outer sphere (R = 1, centre (0, 0.6, 0)), aimed into the ball, and rays through the
    // centre. The cavity also holds the ball and cube of [`CAVITY_SURFACES`], so that the cloak
    // is crossed by the shortcut that holds whatever the cavity holds (docs/design.md §3.6).
    let empty = world_of("");
    let cloaked = world_of(&format!("{HIDDEN_BALL}{CAVITY_SURFACES}{}", cloak("")));
    let c = glam::DVec3::new(0.0, 0.6, 0.0);
    let mut rng = crate::common::Rng(21);
    let mut u = move || rng.next_f64();
    let mut unit = move || {
        let (z, phi) = (2.0 * u() - 1.0, std::f64::consts::TAU * u());
        let s = (1.0 - z * z).sqrt();
        (glam::DVec3::new(s * phi.cos(), s * phi.sin(), z), u())
    };
    let mut rays = Vec::new();
    for k in 0..600 {
        let (n, t) = unit();
        let (aim, a) = unit();
        let delta = [0.0, -1e-9, 1e-9][k % 3] * (2.0 * t - 1.0).abs().max(0.1);
        let o = c + n * (1.0 + delta);
        rays.push((o, (c + aim * 0.9 * a.cbrt() - o).normalize()));
    }
    for d in [
        glam::DVec3::X,
        glam::DVec3::new(0.3, -0.2, -1.0).normalize(),
    ] {
        rays.push((c - d * 3.0, d)); // through the centre
        rays.push((c - d, d)); // from the outer sphere through the centre
    }
    let (mut leaks, mut hidden) = (0, 0);
    for (o, d) in rays {
        let want = arrivals(&empty, o, d);
        for (k, (got, want)) in arrivals(&cloaked, o, d).into_iter().zip(want).enumerate() {
            let what = ["f32 ray", "f64 line"][k];
            let ok = match (got, want) {
                // 1e-4: the straight ray goes on a spawn offset past the exit (3e-5 relative)
                ((Some(p), _), (Some(q), _)) => (p - q).length() < 1e-4 * (1.0 + q.length()),
                _ => got == want,
            };
            if !ok {
                leaks += 1;
                if leaks < 10 {
                    eprintln!("{what} from {o} along {d}: {got:?}, empty room {want:?}");
                }
            }
            // (what the cavity holds, within r < 0.5, which the empty room lacks)
            hidden += usize::from(got.0.is_some_and(|p| (p.as_dvec3() - c).length() < 0.5));
        }
    }
    assert_eq!(
        (leaks, hidden),
        (0, 0),
        "rays unlike the empty room's, rays on the ball"
    );
    // The cavity is sealed (docs/design.md §3.3): a ray from within ±1e-9·R1 of the inner
    // sphere (R1 = 0.5) going out into the shell is trapped, never let out into the room.
    let mut escaped = 0;
    for k in 0..200 {
        let (n, t) = unit();
        let (dir, _) = unit();
        let dir = if dir.dot(n) < 0.0 { -dir } else { dir };
        let o = c + n * 0.5 * (1.0 + [0.0, -1e-9, 1e-9][k % 3] * t);
        for (k, (got, absorbed)) in arrivals(&cloaked, o, dir).into_iter().enumerate() {
            if !absorbed {
                escaped += 1;
                if escaped < 10 {
                    eprintln!(
                        "{} from {o} along {dir} left the cavity: {got:?}",
                        ["f32 ray", "f64 line"][k]
                    );
                }
            }
        }
    }
    assert_eq!(escaped, 0, "rays out of the cavity");
}

/// Pixels of `film` that are black in every channel.
fn black_pixels(film: &Film) -> usize {
    film.pixels
        .iter()
        .filter(|p| **p == glam::Vec3::ZERO)
        .count()
}

#[test]
fn a_camera_on_the_cloaks_outer_sphere_sees_the_room() {
    // Issue 21, class 4: a camera exactly on the outer sphere saw 75 of 768 pixels black (its
    // rays "entered" at the inner sphere, from the cavity, and were trapped). Negative control:
    // the camera 1e-3 outside, where every ray enters at the outer sphere. The cloak and its
    // ball are at (0, 0.5, 0), so that the eye (0, 0.5, 1) is on the sphere in f32 too.
    let text = |z: &str| {
        scene(&format!("{HIDDEN_BALL}{}", cloak("")))
            .replace("center = [0.0, 0.6, 0.0]", "center = [0.0, 0.5, 0.0]")
            .replace("eye = [0.0, 1.0, 6.0]", &format!("eye = [0.0, 0.5, {z}]"))
            .replace("look_at = [0.0, 0.5, 0.0]", "look_at = [0.0, 0.3, -3.0]")
    };
    let on = render(&text("1.0"));
    let outside = render(&text("1.001"));
    let (b_on, b_out) = (black_pixels(&on), black_pixels(&outside));
    eprintln!("black pixels: {b_on} on the sphere, {b_out} just outside");
    assert!(
        b_on <= b_out,
        "{b_on} black pixels on the sphere, {b_out} outside"
    );
    // and it sees what the camera outside sees, up to the parallax of 1e-3
    let d = relative_difference(&outside, &on);
    assert!(d < 2e-2, "on and outside differ by {d:.2e}");
}

/// Seeded rays entering the ball of radius `r` about `c` from outside: a point on its sphere,
/// and a direction into it.
fn entering_rays(c: glam::DVec3, r: f64, n: usize, seed: u64) -> Vec<(glam::DVec3, glam::DVec3)> {
    let mut rng = crate::common::Rng(seed);
    let mut unit = move || loop {
        let v = glam::DVec3::new(rng.next_f64(), rng.next_f64(), rng.next_f64()) * 2.0 - 1.0;
        if v.length_squared() > 1e-4 && v.length_squared() <= 1.0 {
            return v.normalize();
        }
    };
    (0..n)
        .map(|_| {
            let x = unit();
            let d = unit();
            (c + x * r, if d.dot(x) > 0.0 { -d } else { d })
        })
        .collect()
}

/// The general marcher's geometry callback over `world`: every chord a query of its surfaces.
fn chords(world: &World) -> impl FnMut(&metarender_media::medium::Chord) -> Option<f64> + '_ {
    use metarender::accel::Accel;
    move |ch| {
        let span = (ch.end - ch.start).as_vec3();
        let ray = metarender::geometry::Ray::new(ch.start.as_vec3(), span).segment(0.0, 1.0);
        let hit = world.accel.intersect_surfaces(&ray).expect("chord query");
        hit.map(|h| f64::from(h.t))
    }
}

#[test]
fn a_cloak_is_crossed_on_the_rays_line_whatever_its_cavity_holds() {
    // docs/design.md §3.6: no ray from outside reaches the cavity r < R1, so surfaces there
    // cannot bend or stop a crossing; only a surface in the shell can. With a ball and a cube in
    // the cavity, the cloak is still invisible to the media index and crossed in closed form
    // (one step, `unbent`); 500 seeded rays entering it leave where the general marcher, querying
    // the scene's surfaces on every chord, leaves them: on their own line, in their own
    // direction, within 1e-9. A ball in the shell makes the cloak visible, and the marcher's
    // chords hit it: the test can tell a surface that matters from one that does not.
    use metarender::transport::crossing;
    use metarender_media::medium::Status;
    let c = glam::DVec3::new(0.0, 0.6, 0.0);
    let hidden = world_of(&format!("{CAVITY_SURFACES}{HIDDEN_BALL}{}", cloak("")));
    assert!(
        hidden.media.invisible(0),
        "the cavity's surfaces made the cloak visible: {:?}",
        hidden.media.surfaces_near(0)
    );
    assert!(hidden.media.surfaces_near(0).is_empty());
    let m = &hidden.media.media()[0];
    let mut chord = chords(&hidden);
    for (entry, d) in entering_rays(c, 1.0, 500, 31) {
        let (clear, stop) =
            crossing::enter(&hidden.accel, m, &[], (entry, d), None).expect("crossing");
        assert_eq!(
            (clear.status, clear.unbent, clear.steps),
            (Status::Exited, true, 1)
        );
        assert_eq!(stop, None);
        let general = m.transport(entry, d, &mut chord).expect("general crossing");
        assert_eq!(general.status, Status::Exited, "from {entry} along {d}");
        assert!(general.steps > 1);
        let off_line = (general.position - entry).cross(d).length();
        assert!(off_line < 1e-9, "{off_line:e} off the line");
        assert!((general.position - clear.position).length() < 1e-9);
        assert!((general.direction - d).length() < 1e-9);
    }
    // Negative control: a ball in the shell counts, and stops some of the same crossings.
    let shell = world_of(&format!("{CAVITY_SURFACES}{SHELL_BALL}{}", cloak("")));
    assert!(
        !shell.media.invisible(0),
        "a ball in the shell left the cloak invisible"
    );
    assert_eq!(shell.media.surfaces_near(0).len(), 1);
    let m = &shell.media.media()[0];
    let mut chord = chords(&shell);
    let stopped = entering_rays(c, 1.0, 500, 31)
        .into_iter()
        .filter(|&(entry, d)| {
            m.transport(entry, d, &mut chord).expect("crossing").status == Status::Hit
        })
        .count();
    assert!(
        stopped > 5,
        "only {stopped} of 500 crossings met the ball in the shell"
    );
}

#[test]
fn shadow_rays_through_an_invisible_cloak_are_occlusion_queries() {
    // docs/design.md §3.6: a straight shadow segment through a cloak whose shell no surface
    // meets is tested as the segment without the cloak's ball: occlusion queries on the pieces
    // outside it, no transport. Seeded segments between points of the room around the cloak,
    // most crossing its ball: `may_meet_media` is false and `unoccluded` answers what the
    // transported ray reaches (the general path: clear when it escapes straight, blocked when
    // it meets a surface) and what the same segment answers in the room without the cloak and
    // what it hides, with at most two queries. Segments that start or end inside the ball (in
    // the cavity) are left to the transport.
    use metarender::geometry::Ray;
    use metarender::transport::Reach;
    let c = glam::Vec3::new(0.0, 0.6, 0.0);
    let hidden = world_of(&format!("{CAVITY_SURFACES}{HIDDEN_BALL}{}", cloak("")));
    let empty = world_of("");
    let mut rng = crate::common::Rng(47);
    let mut u = move || rng.next_f64() as f32;
    let (mut through, mut blocked, mut cavity) = (0, 0, 0);
    for _ in 0..3000 {
        let mut point = || c + glam::Vec3::new(u() - 0.5, u() - 0.5, u() - 0.5) * 5.0;
        let (p, q) = (point(), point());
        let seg = Ray::new(p, q - p).segment(0.0, 1.0);
        let ends_inside = |x: glam::Vec3| x.distance(c) < 1.001;
        let mut tr = hidden.tracer();
        if ends_inside(p) || ends_inside(q) {
            cavity += 1;
            assert!(tr.may_meet_media(&seg), "{seg:?} ends in the cloak's ball");
            continue;
        }
        let a = hidden.tracer().trace(&seg, 1.0, None).expect("trace");
        let want = match a.reach {
            Reach::Escaped => true,
            Reach::Surface(_) => false,
            r => panic!("{r:?} for {seg:?}"),
        };
        assert!(!a.bent);
        let crosses = hidden.media.segment_may_meet(&seg);
        if hidden
            .media
            .invisible_spans(&seg)
            .is_some_and(|s| !s.as_slice().is_empty())
        {
            through += 1;
        }
        assert!(!tr.may_meet_media(&seg), "{seg:?} is transported");
        let spans = tr
            .shadow_spans(&seg)
            .expect("the spans of a straight segment");
        let got = tr.unoccluded(&seg, &spans, None).expect("occlusion");
        assert_eq!(got, want, "{seg:?}: through the cloak {crosses}");
        assert!(tr.rays <= 2, "{} queries", tr.rays);
        let mut bare = empty.tracer();
        let no_spans = bare.shadow_spans(&seg).expect("no media");
        assert!(no_spans.as_slice().is_empty());
        let bare = bare.unoccluded(&seg, &no_spans, None).expect("occlusion");
        assert_eq!(got, bare, "{seg:?}: unlike the empty room");
        blocked += usize::from(!got);
    }
    eprintln!("{through} segments through the cloak, {blocked} blocked, {cavity} from inside");
    assert!(
        through > 500 && blocked > 300 && cavity > 100,
        "{through}, {blocked}, {cavity}"
    );
}
