//! One transport for `render` and `trace` (docs/design.md §7): on seeded rays through every
//! shipped scene, the renderer's [`Tracer`] and the same tracer listening with an [`EventLog`]
//! take the same steps, the log's final state is where the renderer's ray ended, and
//! `metarender trace --as-rendered` prints exactly that log.

use std::path::{Path, PathBuf};

use glam::{DVec3, Vec2};
use metarender::geometry::Ray;
use metarender::scene::{Purpose, SceneDesc};
use metarender::transport::{Arrival, EventLog, Reach, Tracer};
use metarender::world::World;
use metarender_media::medium::Medium;
use metarender_media::trace::{FinalStatus, TraceResult};

use crate::common::{Rng, metarender, repo};

/// Every scene in `scenes/`.
fn shipped_scenes() -> Vec<PathBuf> {
    let mut scenes: Vec<PathBuf> = std::fs::read_dir(repo().join("scenes"))
        .expect("scenes/")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    scenes.sort();
    assert!(scenes.len() >= 9, "{scenes:?}");
    scenes
}

/// The scene as `render` prepares it.
fn as_rendered(path: &Path) -> SceneDesc {
    let mut scene =
        metarender::scene::load(path, Purpose::Render).unwrap_or_else(|e| panic!("{e}"));
    scene.prepare_for_rendering();
    scene
}

/// Seeded rays (origin, unit direction): camera rays through random film points, rays from
/// around each medium aimed into its ball, and rays that start inside a medium's bounding ball.
fn rays(scene: &SceneDesc, seed: u64) -> Vec<(DVec3, DVec3)> {
    let mut rng = Rng(seed);
    let mut u = move || rng.next_f64();
    let mut out = Vec::new();
    for _ in 0..160 {
        let film = Vec2::new(u() as f32, u() as f32);
        let r = scene.camera.ray_lens(film, Vec2::splat(0.5));
        out.push((r.origin.as_dvec3(), r.dir.as_dvec3().normalize()));
    }
    let mut unit = move || DVec3::new(u() - 0.5, u() - 0.5, u() - 0.5).normalize_or(DVec3::X);
    for m in scene.media.iter() {
        let (c, r) = m.bounding_ball();
        for _ in 0..40 {
            let o = c + unit() * 3.0 * r;
            let aim = c + unit() * 0.9 * r;
            out.push((o, (aim - o).normalize()));
        }
        for _ in 0..10 {
            // From inside the ball: in a lens's domain or a cloak's shell.
            out.push((c + unit() * 0.7 * r, unit()));
            // And from a cloak's sealed cavity, just inside its inner sphere, going out.
            let u = unit();
            let (mut lo, mut hi) = (0.0, r);
            if !m.contains(c) {
                for _ in 0..50 {
                    let s = 0.5 * (lo + hi);
                    if m.contains(c + u * s) {
                        hi = s
                    } else {
                        lo = s
                    }
                }
                out.push((c + u * 0.99 * lo, u));
            }
        }
    }
    out
}

/// Where an arrival ended, as the log tells it: its status, and its position or direction.
fn assert_same_end(a: &Arrival, log: &TraceResult, what: &str) {
    let end = &log.final_state;
    let p = DVec3::from_array(end.position);
    let d = DVec3::from_array(end.direction);
    match a.reach {
        Reach::Surface(si) => {
            assert_eq!(end.status, FinalStatus::Hit, "{what}");
            let off = (p - si.p.as_dvec3()).length();
            assert!(
                off <= 1e-4 * (1.0 + p.length()),
                "{what}: hit {p} against {}",
                si.p
            );
        }
        Reach::Escaped => {
            assert_eq!(end.status, FinalStatus::Escaped, "{what}");
            let dir = a.ray.dir.normalize().as_dvec3();
            assert!(
                (d - dir).length() < 1e-6,
                "{what}: escaped going {d} against {dir}"
            );
        }
        Reach::Absorbed => assert!(
            matches!(end.status, FinalStatus::MaxSteps | FinalStatus::Trapped),
            "{what}: absorbed, logged {:?}",
            end.status
        ),
        Reach::Target => panic!("{what}: no target was asked for"),
    }
}

#[test]
fn trace_reaches_what_the_renderer_reaches_in_every_shipped_scene() {
    let (mut crossings, mut hits, mut absorbed, mut total) = (0, 0, 0, 0);
    for path in shipped_scenes() {
        let scene = as_rendered(&path);
        let rays = rays(&scene, 0x5eed ^ total as u64);
        let mut recording = as_rendered(&path);
        recording.media = recording.media.iter().map(Medium::recording).collect();
        let plain = World::build(scene).unwrap_or_else(|e| panic!("{e}"));
        let logged = World::build(recording).unwrap_or_else(|e| panic!("{e}"));
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        for (k, &(o, d)) in rays.iter().enumerate() {
            let what = format!("{name} ray {k} from {o} going {d}");
            // The renderer's entry: an f32 ray.
            let ray = Ray::new(o.as_vec3(), d.as_vec3());
            let a = plain
                .tracer()
                .trace(&ray, f32::INFINITY, None)
                .unwrap_or_else(|e| panic!("{what}: {e}"));
            let (o, d) = (ray.origin.as_dvec3(), ray.dir.as_dvec3().normalize());
            let log = EventLog::new(&logged.scene.geometry.surfaces, o, d);
            let mut tr =
                Tracer::recording(&logged.accel, &logged.media, &logged.scene.geometry, log);
            let b = tr
                .trace(&ray, f32::INFINITY, None)
                .unwrap_or_else(|e| panic!("{what}: {e}"));
            // Listening changes nothing: the same arrival, bit for bit.
            assert_eq!(a, b, "{what}");
            let log = tr.into_recorder().result();
            assert_same_end(&a, &log, &what);
            crossings += usize::from(a.bent);
            hits += usize::from(matches!(a.reach, Reach::Surface(_)));
            absorbed += usize::from(a.reach == Reach::Absorbed);
            total += 1;
        }
    }
    // The rays exercise every kind of ending and many crossings.
    assert!(
        crossings > 300 && hits > 500 && absorbed > 10,
        "{crossings} crossings, {hits} hits, {absorbed} absorbed of {total}"
    );
}

#[test]
fn the_trace_command_prints_the_renderers_journey() {
    for path in shipped_scenes() {
        let mut scene =
            metarender::scene::load(&path, Purpose::Trace).unwrap_or_else(|e| panic!("{e}"));
        scene.prepare_for_rendering();
        let rays = rays(&scene, 7);
        scene.media = scene.media.iter().map(Medium::recording).collect();
        let world = World::build(scene).unwrap_or_else(|e| panic!("{e}"));
        // A camera ray, and (in scenes with media) one aimed into the first medium.
        for &(o, d) in [rays[0], rays[rays.len() - 1]].iter() {
            // (`trace` normalizes the direction it is given.)
            let unit = d.normalize();
            let log = EventLog::new(&world.scene.geometry.surfaces, o, unit);
            let mut tr = Tracer::recording(&world.accel, &world.media, &world.scene.geometry, log);
            tr.trace_line(o, unit).expect("trace");
            let want = serde_json::to_string(&tr.into_recorder().result()).expect("json");
            let v = |x: DVec3| format!("{:?},{:?},{:?}", x.x, x.y, x.z);
            let out = metarender(
                &repo(),
                &[
                    "trace",
                    path.to_str().unwrap(),
                    "--origin",
                    &v(o),
                    "--direction",
                    &v(d),
                    "--as-rendered",
                ],
            );
            assert!(
                out.status.success(),
                "{}",
                String::from_utf8_lossy(&out.stderr)
            );
            // As text: serde_json's default float parsing is not exact to the last bit.
            let got = String::from_utf8_lossy(&out.stdout);
            assert_eq!(
                got.trim_end(),
                want,
                "{} from {o} going {d}",
                path.display()
            );
        }
    }
}
