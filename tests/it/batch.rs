//! `metarender batch` and `--set`: resume after SIGKILL, shards, overrides and keyframes
//! against hand-written scenes, failure isolation.

use std::path::Path;
use std::process::{Command, Stdio};

use metarender::batch::shard::Shard;
use proptest::prelude::*;

use crate::common::{Dir, Rng, assert_error, metarender};

/// A small scene: a red ball on a floor under a point light, rendered by direct lighting.
fn scene(eye: &str, radius: &str) -> String {
    format!(
        "[render]\nwidth = 24\nheight = 16\nspp = 1\nintegrator = \"direct\"\n\n\
         [camera]\neye = {eye}\nlook_at = [0, 0.5, 0]\n\n\
         [[materials]]\nname = \"red\"\ntype = \"diffuse\"\nreflectance = [0.8, 0.2, 0.2]\n\n\
         [[lights]]\ntype = \"point\"\nposition = [2, 4, 3]\nintensity = 30\n\n\
         [[objects]]\ntype = \"quad\"\nname = \"floor\"\ncorner = [-5, 0, -5]\n\
         edge1 = [0, 0, 10]\nedge2 = [10, 0, 0]\n\n\
         [[objects]]\ntype = \"sphere\"\nname = \"ball\"\ncenter = [0, 0.5, 0]\n\
         radius = {radius}\nmaterial = \"red\"\n"
    )
}

/// The files under `dir` (recursively), relative, sorted, with their bytes.
fn tree(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_owned()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).expect("read dir") {
            let p = e.expect("entry").path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let rel = p.strip_prefix(dir).expect("inside").display().to_string();
                out.push((rel, std::fs::read(&p).expect("read output")));
            }
        }
    }
    out.sort();
    out
}

/// The log's lines as JSON.
fn log_lines(path: &Path) -> Vec<serde_json::Value> {
    std::fs::read_to_string(path)
        .expect("log")
        .lines()
        .map(|l| serde_json::from_str(l).expect("a JSON line"))
        .collect()
}

/// An animation of `frames` frames: the eye moves along x, the ball's radius along a sweep.
fn animation(frames: u32) -> String {
    format!(
        "[[job]]\nname = \"anim\"\nscene = \"s.toml\"\noutput = \"out/{{job}}/r{{objects.ball.radius}}-{{frame:03}}.exr\"\n\
         [job.frames]\nstart = 0\nend = {}\ninterpolation = \"catmull-rom\"\n\
         keys = [{{ frame = 0, \"camera.eye\" = [-2.0, 1.0, 4.0] }}, \
         {{ frame = {}, \"camera.eye\" = [2.0, 1.5, 4.0] }}]\n\
         [job.sweep]\n\"objects.ball.radius\" = [0.4, 0.6]\n",
        frames - 1,
        frames - 1
    )
}

/// Kills are placed by the batch's own progress events, not by the clock: after the k-th
/// event line (a job started, a tenth of an image rendered, a job committed), k drawn at
/// random among the events of an uninterrupted run, the batch gets SIGKILL.
#[test]
fn batch_killed_at_random_moments_resumes_to_identical_outputs() {
    let clean = Dir::new();
    clean.write("s.toml", &scene("[0, 1, 4]", "0.5"));
    clean.write("m.toml", &animation(12));
    let out = metarender(
        clean.path("").as_path(),
        &["batch", "m.toml", "--progress", "json"],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let events = String::from_utf8_lossy(&out.stdout).lines().count();
    assert!(
        events > 48,
        "a start, an end and progress per job: {events}"
    );
    let want = tree(&clean.path("out"));
    assert_eq!(want.len(), 48, "24 jobs, an EXR and a PNG each");

    let killed = Dir::new();
    killed.write("s.toml", &scene("[0, 1, 4]", "0.5"));
    killed.write("m.toml", &animation(12));
    let mut rng = Rng(10);
    for _ in 0..6 {
        let mut child = Command::new(env!("CARGO_BIN_EXE_metarender"))
            .current_dir(killed.path(""))
            .args(["batch", "m.toml", "--progress", "json"])
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .expect("start batch");
        let k = 1 + (rng.next_f64() * (events - 1) as f64) as usize;
        let stdout = child.stdout.take().expect("piped stdout");
        // A resumed run has fewer events (skipped jobs report only their end): it may finish
        // before the k-th.
        let _ = std::io::BufRead::lines(std::io::BufReader::new(stdout))
            .take(k)
            .count();
        child.kill().expect("SIGKILL"); // Child::kill sends SIGKILL
        child.wait().expect("reap");
    }
    let out = metarender(
        killed.path("").as_path(),
        &["batch", "m.toml", "--log", "log.jsonl"],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let got = tree(&killed.path("out"));
    let names = |t: &[(String, Vec<u8>)]| t.iter().map(|(n, _)| n.clone()).collect::<Vec<_>>();
    assert_eq!(names(&got), names(&want), "no stray or missing file");
    for ((name, a), (_, b)) in got.iter().zip(&want) {
        assert!(a == b, "{name} differs from the uninterrupted run");
    }
    // The last run rendered what the kills left undone and skipped the rest.
    let log = log_lines(&killed.path("log.jsonl"));
    assert_eq!(log.len(), 24);
    assert!(log.iter().all(|l| l["status"] != "failed"), "{log:?}");
}

#[test]
fn finished_outputs_are_skipped_and_changed_settings_render_again() {
    let d = Dir::new();
    d.write("s.toml", &scene("[0, 1, 4]", "0.5"));
    d.write("m.toml", &animation(2));
    let run = |extra: &[&str]| {
        let mut args = vec!["batch", "m.toml", "--log", "log.jsonl"];
        args.extend_from_slice(extra);
        let out = metarender(d.path("").as_path(), &args);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    };
    run(&[]);
    run(&[]);
    run(&["--set", "render.spp=2"]);
    let status: Vec<String> = log_lines(&d.path("log.jsonl"))
        .iter()
        .map(|l| l["status"].as_str().unwrap_or_default().to_owned())
        .collect();
    assert_eq!(status[..4], ["rendered"; 4]);
    assert_eq!(status[4..8], ["skipped"; 4]);
    assert_eq!(status[8..], ["rendered"; 4]);
    // `exrheader` (OpenEXR's own tool) shows the hash. CI installs it; elsewhere it may be
    // missing, and the skip is said.
    match Command::new("exrheader")
        .arg(d.path("out/anim/r0.4-000.exr"))
        .output()
    {
        Ok(out) => {
            let text = String::from_utf8_lossy(&out.stdout);
            assert!(out.status.success(), "exrheader: {text}");
            assert!(text.contains("metarenderSettings (type string)"), "{text}");
        }
        Err(e) if std::env::var_os("CI").is_some() => panic!("exrheader is required in CI: {e}"),
        Err(_) => eprintln!("exrheader not installed: skipped the OpenEXR header check"),
    }
}

/// An octahedron, subdivided twice by the scene (128 triangles, smooth normals).
const OCTAHEDRON: &str = "v 1 0 0\nv -1 0 0\nv 0 1 0\nv 0 -1 0\nv 0 0 1\nv 0 0 -1\n\
    f 1 3 5\nf 3 2 5\nf 2 4 5\nf 4 1 5\nf 3 1 6\nf 2 3 6\nf 4 2 6\nf 1 4 6\n";

/// [`scene`] with the octahedron of [`OCTAHEDRON`] placed once, beside the ball, by a
/// rotation, a scale per axis and a translation: the mesh a render moves into world space.
fn scene_with_mesh(eye: &str, radius: &str) -> String {
    scene(eye, radius)
        + "\n[[objects]]\ntype = \"mesh\"\nname = \"gem\"\nfile = \"gem.obj\"\nsubdivide = 2\n\
           material = \"red\"\ntransform = [{ translate = [0.9, 0.45, 0.3] }, \
           { rotate = [37.0, 1.0, 2.0, 3.0] }, { scale = [0.31, 0.43, 0.27] }]\n"
}

/// Writes and runs `m.toml`: three frames of `s.toml` with two overrides and the camera's eye
/// keyed from (-1, 1, 3) at frame 0 to (1, 2, 5) at frame 2 (linear: frame 1 is the midpoint).
fn batch_keyed_frames(d: &Dir) {
    d.write(
        "m.toml",
        "[[job]]\nname = \"k\"\nscene = \"s.toml\"\noutput = \"{frame}.exr\"\n\
         set = [\"objects.ball.radius=0.7\", \"materials.red.reflectance=[0.1, 0.9, 0.1]\"]\n\
         [job.frames]\nend = 2\n\
         keys = [{ frame = 0, \"camera.eye\" = [-1.0, 1.0, 3.0] }, \
         { frame = 2, \"camera.eye\" = [1.0, 2.0, 5.0] }]\n",
    );
    let out = metarender(d.path("").as_path(), &["batch", "m.toml"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The promise of docs/batch.md: a batch job and a `render` of the same settings write the
/// same bytes (tolerance: none), EXR (pixels and header) and PNG alike, whether the scene's
/// mesh is held by the batch's cache or by the render alone. The frames are keyframed
/// (linear, so frame 1's eye is the keys' midpoint, exact in binary), each with a moved camera
/// over the kept back-end, and the scene places an OBJ by a transform other than the
/// identity (ce52833 moved it into world space for a render but not for a batch, so every
/// frame differed in its last bits).
#[test]
fn batch_frames_equal_separate_renders_byte_for_byte() {
    let d = Dir::new();
    d.write("gem.obj", OCTAHEDRON);
    d.write("s.toml", &scene_with_mesh("[0.0, 1.0, 4.0]", "0.5"));
    batch_keyed_frames(&d);
    let eyes = ["[-1.0, 1.0, 3.0]", "[0.0, 1.5, 4.0]", "[1.0, 2.0, 5.0]"];
    for (frame, eye) in eyes.iter().enumerate() {
        let eye = format!("camera.eye={eye}");
        let output = format!("render-{frame}.exr");
        let args = [
            "render",
            "s.toml",
            "-o",
            &output,
            "--set",
            "objects.ball.radius=0.7",
            "--set",
            "materials.red.reflectance=[0.1, 0.9, 0.1]",
            "--set",
            &eye,
        ];
        let out = metarender(d.path("").as_path(), &args);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        for ext in ["exr", "png"] {
            let a = std::fs::read(d.path(&format!("{frame}.{ext}"))).expect("batch frame");
            let b = std::fs::read(d.path(&format!("render-{frame}.{ext}"))).expect("render");
            assert!(
                a == b,
                "frame {frame}: {frame}.{ext} differs from render-{frame}.{ext}"
            );
        }
    }
    // The frames differ (the camera moved), and the mesh is in them: the same frame without
    // it is another image.
    let frame = |name: &str| std::fs::read(d.path(name)).expect("frame");
    assert!(frame("0.exr") != frame("1.exr") && frame("1.exr") != frame("2.exr"));
    d.write("plain.toml", &scene("[0.0, 1.5, 4.0]", "0.7"));
    let out = metarender(
        d.path("").as_path(),
        &[
            "render",
            "plain.toml",
            "-o",
            "plain.exr",
            "--set",
            "materials.red.reflectance=[0.1, 0.9, 0.1]",
        ],
    );
    assert!(out.status.success());
    assert!(exr_pixels(&d.path("plain.exr")) != exr_pixels(&d.path("1.exr")));
}

#[test]
fn overrides_and_keyframes_render_the_hand_written_scene() {
    let d = Dir::new();
    d.write("gem.obj", OCTAHEDRON);
    d.write("s.toml", &scene_with_mesh("[0.0, 1.0, 4.0]", "0.5"));
    batch_keyed_frames(&d);
    d.write(
        "hand.toml",
        &scene_with_mesh("[0.0, 1.5, 4.0]", "0.7").replace("[0.8, 0.2, 0.2]", "[0.1, 0.9, 0.1]"),
    );
    let out = metarender(
        d.path("").as_path(),
        &["render", "hand.toml", "-o", "hand.exr"],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // The same values give the same settings hash, so the files are equal byte for byte
    // (tolerance: none), the EXR's pixels and header as well as the PNG.
    for ext in ["exr", "png"] {
        let a = std::fs::read(d.path(&format!("1.{ext}"))).expect("frame 1");
        let b = std::fs::read(d.path(&format!("hand.{ext}"))).expect("hand-written");
        assert!(a == b, "1.{ext} differs from hand.{ext}");
    }
    let a = std::fs::read(d.path("0.exr")).expect("frame 0");
    assert!(a != std::fs::read(d.path("hand.exr")).expect("hand"));
}

/// Every channel's samples of the EXR at `path`, layer by layer.
fn exr_pixels(path: &Path) -> Vec<Vec<f32>> {
    let image = exr::prelude::read_all_flat_layers_from_file(path).expect("read EXR");
    image
        .layer_data
        .iter()
        .flat_map(|l| &l.channel_data.list)
        .map(|c| c.sample_data.values_as_f32().collect())
        .collect()
}

#[test]
fn a_job_with_a_bad_scene_fails_alone_with_a_located_error() {
    let d = Dir::new();
    d.write("s.toml", &scene("[0, 1, 4]", "0.5"));
    d.write("bad.toml", &scene("[0, 1, 4]", "\"big\""));
    d.write(
        "m.toml",
        "[[job]]\nname = \"bad\"\nscene = \"bad.toml\"\noutput = \"bad.exr\"\n\
         [[job]]\nname = \"good\"\nscene = \"s.toml\"\noutput = \"good.exr\"\n",
    );
    let out = metarender(
        d.path("").as_path(),
        &["batch", "m.toml", "--log", "log.jsonl"],
    );
    assert_eq!(
        out.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let log = log_lines(&d.path("log.jsonl"));
    assert_eq!(log.len(), 2);
    assert_eq!(log[0]["status"], "failed");
    let error = log[0]["error"].as_str().expect("an error");
    assert!(
        error.contains("bad.toml:32:10: invalid type: string \"big\""),
        "{error}"
    );
    assert_eq!(log[1]["status"], "rendered");
    assert!(log[1]["samples_per_second"].as_f64().expect("a rate") > 0.0);
    assert!(d.path("good.exr").exists() && d.path("good.png").exists());
    assert!(!d.path("bad.exr").exists());
    // --fail-fast stops there.
    std::fs::remove_file(d.path("good.exr")).expect("remove");
    let out = metarender(d.path("").as_path(), &["batch", "m.toml", "--fail-fast"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(!d.path("good.exr").exists());
}

#[test]
fn set_errors_name_the_argument() {
    let d = Dir::new();
    d.write("s.toml", &scene("[0, 1, 4]", "0.5"));
    let cwd = d.path("");
    let out = metarender(&cwd, &["render", "s.toml", "--set", "objects.bal.radius=1"]);
    assert_error(
        &out,
        &["s.toml: --set objects.bal.radius=1: no object named \"bal\" (known: floor, ball)"],
    );
    let out = metarender(
        &cwd,
        &["validate", "s.toml", "--set", "objects.ball.radius=-1"],
    );
    assert_eq!(out.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("--set objects.ball.radius=-1: sphere radius"),
        "{stderr}"
    );
    let out = metarender(&cwd, &["render", "s.toml", "--set", "camera.eye=3"]);
    assert_error(&out, &["--set camera.eye=3: invalid type: integer `3`"]);
    // An error elsewhere keeps its line and column in the file.
    let out = metarender(
        &cwd,
        &[
            "render",
            "s.toml",
            "--set",
            "render.spp=2",
            "--set",
            "camera.fox=1",
        ],
    );
    assert_error(&out, &["--set camera.fox=1: unknown field `fox`"]);
    assert_eq!(d.files(), ["s.toml"]);
}

#[test]
fn progress_json_is_one_event_per_line() {
    let d = Dir::new();
    d.write("s.toml", &scene("[0, 1, 4]", "0.5"));
    d.write("m.toml", &animation(2));
    let out = metarender(
        d.path("").as_path(),
        &["batch", "m.toml", "--progress", "json"],
    );
    assert!(out.status.success());
    let events: Vec<serde_json::Value> = String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).expect("NDJSON"))
        .collect();
    let kinds: Vec<&str> = events.iter().filter_map(|e| e["event"].as_str()).collect();
    assert_eq!(kinds.first(), Some(&"start"));
    assert_eq!(kinds.last(), Some(&"batch"));
    assert_eq!(kinds.iter().filter(|k| **k == "end").count(), 4);
    assert!(kinds.contains(&"progress"));
    assert_eq!(events.last().expect("summary")["rendered"], 4);
}

/// A reader of the events that goes away (`--progress json | head -c1`) does not end the
/// batch: every job is rendered, with one warning, and the exit status is 0.
#[test]
fn a_closed_progress_pipe_does_not_end_the_work() {
    let d = Dir::new();
    d.write("s.toml", &scene("[0, 1, 4]", "0.5"));
    d.write("m.toml", &animation(2));
    let mut child = Command::new(env!("CARGO_BIN_EXE_metarender"))
        .current_dir(d.path(""))
        .args(["batch", "m.toml", "--progress", "json"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run metarender");
    // The read end closes before the first event is written.
    drop(child.stdout.take());
    let out = child.wait_with_output().expect("wait");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert_eq!(
        stderr
            .matches("the reader of the progress events went away")
            .count(),
        1,
        "{stderr}"
    );
    let exrs = tree(&d.path("out"))
        .into_iter()
        .filter(|(name, _)| name.ends_with(".exr"))
        .count();
    assert_eq!(exrs, 4, "{stderr}");
}

proptest! {
    #[test]
    fn shards_cover_every_job_exactly_once(count in 1usize..64, jobs in 0usize..2000) {
        let mut seen = vec![0u32; jobs];
        for index in 0..count {
            let shard = Shard { index, count };
            for (j, n) in seen.iter_mut().enumerate() {
                if shard.contains(j) {
                    *n += 1;
                }
            }
        }
        prop_assert!(seen.iter().all(|&n| n == 1));
        // And the shards' sizes differ by at most one job.
        let sizes: Vec<usize> = (0..count)
            .map(|index| (0..jobs).filter(|&j| Shard { index, count }.contains(j)).count())
            .collect();
        let (lo, hi) = (sizes.iter().min().copied().unwrap_or(0), sizes.iter().max().copied().unwrap_or(0));
        prop_assert!(hi - lo <= 1);
    }
}

/// A batch's later job whose override changes a mesh material's alpha gets that cut-out: the
/// cache's mesh made for an earlier job (the same materials, by index) is not reused with the
/// old one. The gem under `materials.red.alpha=0` is a hole in the batch as in a render.
#[test]
fn a_batch_job_that_changes_a_mesh_materials_alpha_gets_its_cut_out() {
    let d = Dir::new();
    d.write("gem.obj", OCTAHEDRON);
    d.write("s.toml", &scene_with_mesh("[0.0, 1.0, 4.0]", "0.5"));
    d.write(
        "m.toml",
        "[[job]]\nname = \"a\"\nscene = \"s.toml\"\noutput = \"a.exr\"\n\n\
         [[job]]\nname = \"b\"\nscene = \"s.toml\"\noutput = \"b.exr\"\n\
         set = [\"materials.red.alpha=0.0\"]\n",
    );
    let out = metarender(d.path("").as_path(), &["batch", "m.toml"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let args = [
        "render",
        "s.toml",
        "-o",
        "r.exr",
        "--set",
        "materials.red.alpha=0.0",
    ];
    let out = metarender(d.path("").as_path(), &args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let file = |name: &str| std::fs::read(d.path(name)).expect(name);
    assert!(
        file("b.exr") == file("r.exr"),
        "the batch's job b differs from its render"
    );
    assert!(
        file("a.exr") != file("b.exr"),
        "the cut-out changed nothing"
    );
}
