//! `metarender trace` against the analytic oracles of docs/design.md §4, through the binary and its
//! JSON (docs/design.md §5), with both algorithms where both apply, and on every back-end.

use glam::DVec3;
use metarender::accel::AccelKind;
use serde_json::Value;

use crate::common::{Dir, assert_error, metarender};

/// The parsed JSON of one trace.
struct Trace {
    json: Value,
}

impl Trace {
    fn final_position(&self) -> DVec3 {
        vec3(&self.json["final"]["position"])
    }
    fn final_direction(&self) -> DVec3 {
        vec3(&self.json["final"]["direction"])
    }
    fn status(&self) -> &str {
        self.json["final"]["status"].as_str().expect("status")
    }
    /// Position and direction of the first event of `kind`.
    fn event(&self, kind: &str) -> (DVec3, DVec3) {
        let (_, p, d) = self
            .events()
            .into_iter()
            .find(|e| e.0 == kind)
            .unwrap_or_else(|| panic!("no {kind} event"));
        (p, d)
    }
    fn events(&self) -> Vec<(String, DVec3, DVec3)> {
        self.json["events"]
            .as_array()
            .expect("events")
            .iter()
            .map(|e| {
                (
                    e["kind"].as_str().unwrap().to_owned(),
                    vec3(&e["position"]),
                    vec3(&e["direction"]),
                )
            })
            .collect()
    }
    fn path(&self) -> Vec<DVec3> {
        self.json["path"]
            .as_array()
            .expect("path")
            .iter()
            .map(vec3)
            .collect()
    }
}

fn vec3(v: &Value) -> DVec3 {
    let a = v.as_array().expect("[x, y, z]");
    assert_eq!(a.len(), 3);
    DVec3::new(
        a[0].as_f64().unwrap(),
        a[1].as_f64().unwrap(),
        a[2].as_f64().unwrap(),
    )
}

fn fmt(v: DVec3) -> String {
    format!("{:.17e},{:.17e},{:.17e}", v.x, v.y, v.z)
}

macro_rules! assert_close {
    ($got:expr, $want:expr, $eps:expr, $($ctx:tt)*) => {{
        let (got, want): (DVec3, DVec3) = ($got, $want);
        let diff = (got - want).length();
        assert!(diff <= $eps, "{}: got {got}, want {want}, |diff| {diff:e} > {:e}", format!($($ctx)*), $eps);
    }};
}

/// Traces one ray through a scene made of `objects` (TOML `[[objects]]` text) on every
/// back-end (`--accel`), checks that they agree, and returns the first one's trace.
///
/// The media are the same Rust code on both; only the f32 surface hits differ (~1e-7 of the
/// distance), so the back-ends' traces must name the same events and objects and end within
/// 1e-5 of each other.
fn trace(objects: &str, origin: DVec3, direction: DVec3) -> Trace {
    let runs = AccelKind::ALL.map(|kind| trace_on(kind, objects, origin, direction));
    let names = |t: &Trace| -> Vec<(String, String)> {
        t.events()
            .into_iter()
            .enumerate()
            .map(|(i, (kind, _, _))| (kind, t.json["events"][i]["object"].to_string()))
            .collect()
    };
    let (first, rest) = runs.split_first().expect("at least one back-end");
    for (kind, other) in AccelKind::ALL[1..].iter().zip(rest) {
        assert_eq!(names(first), names(other), "{kind}: events");
        assert_eq!(first.status(), other.status(), "{kind}: status");
        assert_close!(
            other.final_position(),
            first.final_position(),
            1e-5,
            "{kind}: end"
        );
        assert_close!(
            other.final_direction(),
            first.final_direction(),
            1e-5,
            "{kind}: direction"
        );
    }
    let [first, ..] = runs;
    first
}

/// Traces one ray through a scene made of `objects` with back-end `kind`.
fn trace_on(kind: AccelKind, objects: &str, origin: DVec3, direction: DVec3) -> Trace {
    let dir = Dir::new();
    dir.write("s.toml", objects);
    let (o, d) = (fmt(origin), fmt(direction));
    let out = metarender(
        &dir.path(""),
        &[
            "trace",
            "s.toml",
            "--origin",
            &o,
            "--direction",
            &d,
            "--accel",
            kind.as_str(),
        ],
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{kind}: trace failed: {stderr}");
    let json: Value = serde_json::from_slice(&out.stdout).expect("stdout is one JSON object");
    let t = Trace { json };
    for (kind, _, d) in t.events() {
        assert!(
            ["enter", "exit", "refract", "reflect", "hit", "escape"].contains(&kind.as_str()),
            "{kind}"
        );
        assert!(
            (d.length() - 1.0).abs() < 1e-12,
            "directions are unit length: {d}"
        );
    }
    assert!((t.final_direction().length() - 1.0).abs() < 1e-12);
    t
}

fn medium(kind: &str, keys: &str) -> String {
    format!("[[objects]]\ntype = \"medium\"\nname = \"m\"\nmedium = \"{kind}\"\n{keys}\n")
}

const METHODS: [&str; 2] = ["transformed-sdf", "geodesic"];

#[test]
fn pendry_cloak_exits_on_the_incident_line_with_the_r_min_law() {
    let (r1, r2) = (0.5, 1.0);
    // A cloak that no surface meets is crossed by its closed form, on the ray's own line, with
    // no interior path (docs/design.md §7). A small ball in the shell, off the rays' plane,
    // makes the tracer run the cloak's general algorithm, whose path samples r_min.
    let witness = "[[objects]]\ntype = \"sphere\"\nname = \"witness\"\n\
                   center = [0.0, 0.0, 0.75]\nradius = 0.01\n";
    for method in METHODS {
        let scene = medium(
            "pendry-cloak",
            &format!("inner_radius = {r1}\nouter_radius = {r2}\nmethod = \"{method}\""),
        ) + witness;
        for h in [0.05, 0.3, 0.6, 0.95] {
            let t = trace(&scene, DVec3::new(-3.0, h, 0.0), DVec3::X);
            assert_eq!(t.status(), "escaped");
            let (p, d) = (t.final_position(), t.final_direction());
            assert_close!(d, DVec3::X, 1e-6, "{method} h={h} exit direction");
            assert!(
                (p.y - h).abs() < 1e-6 && p.z.abs() < 1e-6,
                "{method} h={h}: exit {p} off the line"
            );
            // Closest approach r_min = R1 + h (R2 − R1) / R2 [docs/design.md §4.3], sampled by the path.
            let r_min = t
                .path()
                .iter()
                .map(|p| p.length())
                .fold(f64::INFINITY, f64::min);
            let want = r1 + h * (r2 - r1) / r2;
            assert!(
                r_min >= want - 1e-6,
                "{method} h={h}: r_min {r_min} below {want}"
            );
            assert!(
                r_min - want < 2e-3,
                "{method} h={h}: r_min {r_min} vs {want}"
            );
        }
    }
}

#[test]
fn luneburg_focuses_on_the_far_pole() {
    let scene = medium("luneburg", "radius = 1.0");
    for b in [0.1, 0.4, 0.7, 0.9] {
        let t = trace(&scene, DVec3::new(-3.0, b, 0.0), DVec3::X);
        let x0 = DVec3::new(-(1.0f64 - b * b).sqrt(), b, 0.0);
        let (p, d) = t.event("exit");
        assert_close!(p, DVec3::X, 1e-6, "b={b} exit point");
        assert_close!(d, -x0, 1e-6, "b={b} exit direction");
    }
}

#[test]
fn eaton_lens_turns_every_ray_back() {
    let scene = medium("eaton", "radius = 1.0");
    for b in [0.2, 0.5, 0.8] {
        let t = trace(&scene, DVec3::new(-3.0, b, 0.0), DVec3::X);
        let x = -(1.0f64 - b * b).sqrt();
        assert_eq!(t.status(), "escaped");
        let (p, d) = t.event("exit");
        assert_close!(p, DVec3::new(x, -b, 0.0), 1e-6, "b={b} exit point");
        assert_close!(d, -DVec3::X, 1e-6, "b={b} exit direction");
    }
}

#[test]
fn maxwell_fisheye_images_entry_to_antipode() {
    let scene = medium("maxwell-fisheye", "radius = 1.0");
    for (o, d) in [
        (DVec3::new(-3.0, 0.3, 0.0), DVec3::X),
        (DVec3::new(-2.0, -1.0, 0.5), DVec3::new(1.0, 0.6, -0.2)),
    ] {
        let t = trace(&scene, o, d);
        let (enter, exit) = (t.event("enter").0, t.event("exit").0);
        assert_close!(exit, -enter, 1e-6, "antipode of {enter}");
    }
}

#[test]
fn constant_index_obeys_snell_and_its_critical_angle() {
    // n = 1.5: sin θt = sin θi / 1.5 at the entry, and the exit angle equals the entry angle.
    let glass = medium("index", "n = \"1.5\"\nradius = 1.0");
    for b in [0.2, 0.6, 0.9] {
        let t = trace(&glass, DVec3::new(-3.0, b, 0.0), DVec3::X);
        let (p, d) = t.event("enter");
        let n_in = -p.normalize();
        let sin_t = d.cross(n_in).length();
        assert!(
            (sin_t - b / 1.5).abs() < 1e-9,
            "b={b}: sin θt {sin_t} vs {}",
            b / 1.5
        );
        let (q, e) = t.event("exit");
        assert!(
            (e.cross(q.normalize()).length() - b).abs() < 1e-6,
            "b={b}: exit angle"
        );
    }
    // n = 0.5 < 1: external reflection beyond the critical angle arcsin(0.5) = 30°.
    let thin = medium("index", "n = \"0.5\"\nradius = 1.0");
    let enters = trace(&thin, DVec3::new(-3.0, 0.45, 0.0), DVec3::X);
    assert_eq!(
        enters.events()[0].0,
        "enter",
        "sin θi = 0.45 < 0.5 refracts"
    );
    let reflects = trace(&thin, DVec3::new(-3.0, 0.55, 0.0), DVec3::X);
    let (kind, p, d) = reflects.events()[0].clone();
    assert_eq!(kind, "reflect", "sin θi = 0.55 > 0.5 reflects");
    // The mirror direction about the normal at p.
    let n = p.normalize();
    assert_close!(
        d,
        DVec3::X - 2.0 * DVec3::X.dot(n) * n,
        1e-9,
        "mirror direction"
    );
}

#[test]
fn flat_space_in_disguise_both_methods_follow_phi_of_a_line() {
    let keys = "radius = 1.0\nphi = [\"x + 0.3*sin(2*y)\", \"y\", \"z\"]\n\
                phi_inverse = [\"x - 0.3*sin(2*y)\", \"y\", \"z\"]";
    let phi_inv = |p: DVec3| DVec3::new(p.x - 0.3 * (2.0 * p.y).sin(), p.y, p.z);
    let (o, d) = (DVec3::new(-3.0, 0.2, 0.1), DVec3::new(1.0, 0.15, -0.05));
    let runs = trace_both("transform", keys, o, d);
    for (m, t) in METHODS.iter().zip(&runs) {
        // Inside Ω the path is Φ of a straight virtual line: Φ⁻¹ of its points are collinear.
        let (a, b) = (phi_inv(t.event("enter").0), phi_inv(t.event("exit").0));
        let axis = (b - a).normalize();
        for p in t.path().iter().filter(|p| p.length() < 1.0 - 1e-9) {
            let v = phi_inv(*p) - a;
            let off = (v - v.dot(axis) * axis).length();
            assert!(off < 1e-6, "{m}: Φ⁻¹({p}) is {off:e} off the virtual line");
        }
    }
    assert_methods_agree(&runs, "the sine shear");
}

/// One trace per method of a `kind` medium with `keys`.
fn trace_both(kind: &str, keys: &str, o: DVec3, d: DVec3) -> Vec<Trace> {
    METHODS
        .iter()
        .map(|m| trace(&medium(kind, &format!("{keys}\nmethod = \"{m}\"")), o, d))
        .collect()
}

/// The two algorithms' traces end at the same point going the same way (1e-6).
fn assert_methods_agree(runs: &[Trace], what: &str) {
    let [a, b] = runs else {
        panic!("one trace per method")
    };
    assert_close!(
        a.final_position(),
        b.final_position(),
        1e-6,
        "{what}: exit point"
    );
    assert_close!(
        a.final_direction(),
        b.final_direction(),
        1e-6,
        "{what}: exit direction"
    );
}

#[test]
fn anisotropic_linear_map_methods_agree() {
    // The paper's eq. 37 sphere: Φ⁻¹ = A, g = AᵀA inside.
    let keys = "radius = 1.0\nmatrix = [[0.75, 0.0, 0.1], [0.1, 0.85, 0.0], [0.7, -0.1, 0.85]]";
    for (o, d) in [
        (DVec3::new(-3.0, 0.1, 0.2), DVec3::X),
        (DVec3::new(0.3, -3.0, -0.2), DVec3::new(0.1, 1.0, 0.05)),
    ] {
        let runs = trace_both("linear", keys, o, d);
        assert_methods_agree(&runs, &format!("eq. 37 from {o}"));
        // Inside a constant metric the ray is straight: g = AᵀA has no Christoffel symbols.
        let (entry, inside) = runs[1].event("enter");
        let exit = runs[1].event("exit").0;
        assert_close!(
            (exit - entry).normalize(),
            inside,
            1e-6,
            "straight chord from {o}"
        );
    }
}

#[test]
fn tracing_back_from_the_exit_returns_to_the_origin() {
    for scene in [
        medium("luneburg", "radius = 1.0"),
        medium(
            "pendry-cloak",
            "inner_radius = 0.5\nouter_radius = 1.0\nmethod = \"geodesic\"",
        ),
        medium(
            "linear",
            "radius = 1.0\nmatrix = [[0.75, 0.0, 0.1], [0.1, 0.85, 0.0], [0.7, -0.1, 0.85]]",
        ),
    ] {
        let (o, d) = (DVec3::new(-3.0, 0.35, 0.1), DVec3::X);
        let fwd = trace(&scene, o, d);
        let start = fwd.final_position() + 2.0 * fwd.final_direction();
        let back = trace(&scene, start, -fwd.final_direction());
        // The returning ray travels along the original one, backwards, through the origin.
        assert_close!(back.final_direction(), -d, 1e-6, "reversed direction");
        let v = o - back.final_position();
        let off = (v - v.dot(d) * d).length();
        assert!(
            off < 1e-6,
            "returning ray misses the origin by {off:e}\n{scene}"
        );
    }
}

#[test]
fn a_ray_from_inside_the_cloaks_cavity_stays_there() {
    // The inner sphere r = R1 is the image of the one virtual point x′ = 0: the cavity is sealed.
    for method in METHODS {
        let scene = medium(
            "pendry-cloak",
            &format!("inner_radius = 0.5\nouter_radius = 1.0\nmethod = \"{method}\""),
        );
        let t = trace(&scene, DVec3::new(0.1, 0.0, 0.0), DVec3::new(1.0, 0.3, 0.0));
        assert_eq!(t.status(), "trapped", "{method}");
        assert!(
            t.final_position().length() <= 0.5 + 1e-9,
            "{method}: left the cavity"
        );
    }
}

#[test]
fn surfaces_behind_and_inside_a_lens_are_hit_through_embree() {
    // Behind a Luneburg lens the ray leaves the far pole (1, 0, 0) going −x₀ and meets a screen
    // at x = 1.5 at y = −b · 0.5 / √(1 − b²).
    let lens = medium("luneburg", "radius = 1.0");
    let screen = "[[objects]]\ntype = \"quad\"\nname = \"screen\"\ncorner = [1.5, -5.0, -5.0]\n\
                  edge1 = [0.0, 10.0, 0.0]\nedge2 = [0.0, 0.0, 10.0]\n";
    for b in [0.3f64, 0.6] {
        let t = trace(
            &format!("{lens}\n{screen}"),
            DVec3::new(-3.0, b, 0.0),
            DVec3::X,
        );
        assert_eq!(t.status(), "hit");
        let ev = t.events();
        let last = ev.last().expect("events");
        assert_eq!(last.0, "hit");
        assert_eq!(t.json["events"][ev.len() - 1]["object"], "screen");
        let want = DVec3::new(1.5, -b * 0.5 / (1.0 - b * b).sqrt(), 0.0);
        assert_close!(t.final_position(), want, 1e-5, "b={b} screen hit");
    }
    // A ball inside the lens is hit on the curved path, and named.
    let ball = "[[objects]]\ntype = \"sphere\"\nname = \"pearl\"\ncenter = [0.3, 0.0, 0.0]\nradius = 0.2\n";
    let t = trace(
        &format!("{lens}\n{ball}"),
        DVec3::new(-3.0, 0.3, 0.0),
        DVec3::X,
    );
    assert_eq!(t.status(), "hit");
    let n = t.events().len();
    assert_eq!(t.json["events"][n - 1]["object"], "pearl");
    assert!(
        ((t.final_position() - DVec3::new(0.3, 0.0, 0.0)).length() - 0.2).abs() < 1e-5,
        "the hit lies on the pearl: {}",
        t.final_position()
    );
    // Without the lens the same ray passes the pearl (height 0.3 > 0.2) and escapes.
    assert_eq!(
        trace(ball, DVec3::new(-3.0, 0.3, 0.0), DVec3::X).status(),
        "escaped"
    );
}

#[test]
fn non_positive_definite_metric_names_the_point() {
    let dir = Dir::new();
    dir.write(
        "s.toml",
        &medium(
            "metric",
            "radius = 1.0\nxx = \"1 - 2*y\"\nxy = 0\nxz = 0\nyy = 1\nyz = 0\nzz = 1",
        ),
    );
    // g_xx = 1 − 2y < 0 above y = 0.5: the load-time sampling finds it, before any ray.
    let out = metarender(
        &dir.path(""),
        &[
            "trace",
            "s.toml",
            "--origin",
            "-3,0.8,0",
            "--direction",
            "1,0,0",
        ],
    );
    assert_error(
        &out,
        &[
            "s.toml:6:6: medium: xx: the metric is not positive definite at (",
            "xx, xy, xz, yy, yz, zz = [-0.",
        ],
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(
        stderr.matches("positive definite").count(),
        1,
        "said once: {stderr}"
    );
}

#[test]
fn medium_key_errors_are_located() {
    let dir = Dir::new();
    dir.write(
        "s.toml",
        &medium("pendry-cloak", "inner_radius = 2.0\nouter_radius = 1.0"),
    );
    let out = metarender(
        &dir.path(""),
        &[
            "trace",
            "s.toml",
            "--origin",
            "-3,0,0",
            "--direction",
            "1,0,0",
        ],
    );
    assert_error(
        &out,
        &[
            "s.toml:5:16:",
            "inner_radius: must be less than outer_radius",
        ],
    );
    dir.write("s.toml", &medium("index", "n = \"sqr(2)\""));
    let out = metarender(
        &dir.path(""),
        &[
            "trace",
            "s.toml",
            "--origin",
            "-3,0,0",
            "--direction",
            "1,0,0",
        ],
    );
    assert_error(&out, &["s.toml:5:5:", "n: "]);
    dir.write("s.toml", &medium("luneberg", ""));
    let out = metarender(
        &dir.path(""),
        &[
            "trace",
            "s.toml",
            "--origin",
            "-3,0,0",
            "--direction",
            "1,0,0",
        ],
    );
    assert_error(&out, &["s.toml:4:10:", "luneberg"]);
}
