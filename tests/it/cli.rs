//! The `metarender` binary end to end: a first image, and bad input.

use crate::common::{Dir, assert_error, metarender};

const TRIANGLE_OBJ: &str = "v -1 -1 0\nv 1 -1 0\nv 0 1 0\nf 1 2 3\n";

/// A scene of one OBJ seen from +z under one point light.
fn scene(obj: &str) -> String {
    format!(
        r#"[render]
width = 32
height = 24
spp = 2

[camera]
eye = [0.0, 0.0, 3.0]
look_at = [0.0, 0.0, 0.0]
fov = 60.0

[[lights]]
type = "point"
position = [0.0, 0.0, 3.0]
intensity = [9.0, 9.0, 9.0]

[[objects]]
type = "mesh"
file = "{obj}"
"#
    )
}

fn read_exr(path: &std::path::Path) -> (usize, usize, Vec<[f32; 3]>) {
    use exr::prelude::*;
    let image = read_first_rgba_layer_from_file(
        path,
        |res, _| {
            (
                res.width(),
                res.height(),
                vec![[0.0f32; 3]; res.width() * res.height()],
            )
        },
        |(w, _, px), pos, (r, g, b, _a): (f32, f32, f32, f32)| {
            px[pos.y() * *w + pos.x()] = [r, g, b]
        },
    )
    .expect("read EXR back");
    image.layer_data.channel_data.pixels
}

#[test]
fn renders_exr_and_png_that_read_back() {
    let dir = Dir::new();
    dir.write("tri.obj", TRIANGLE_OBJ);
    dir.write("s.toml", &scene("tri.obj"));
    let out = metarender(
        dir.path("").as_path(),
        &["render", "s.toml", "-o", "img.exr"],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(dir.files(), ["img.exr", "img.png", "s.toml", "tri.obj"]);

    let (w, h, px) = read_exr(&dir.path("img.exr"));
    assert_eq!((w, h), (32, 24));
    assert!(px.iter().flatten().all(|c| c.is_finite() && *c >= 0.0));
    // The triangle faces the light at distance 3 straight on: L = ρ/π · I/d² with ρ = 0.5.
    let centre = px[12 * 32 + 16];
    let want = 0.5 / std::f32::consts::PI * 9.0 / 9.0;
    assert!(
        (centre[1] - want).abs() < 1e-3 * want.max(1.0),
        "centre {centre:?}, want {want}"
    );
    assert_eq!(px[0], [0.0; 3], "corner sees the black background");

    let png = std::fs::read(dir.path("img.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");

    // OpenEXR's own tool must accept the file. CI installs it; elsewhere it may be missing.
    match std::process::Command::new("exrheader")
        .arg(dir.path("img.exr"))
        .output()
    {
        Ok(o) => {
            assert!(
                o.status.success(),
                "exrheader: {}",
                String::from_utf8_lossy(&o.stderr)
            );
            let text = String::from_utf8_lossy(&o.stdout);
            assert!(text.contains("(0 0) - (31 23)"), "{text}");
        }
        Err(e) if std::env::var_os("CI").is_some() => panic!("exrheader is required in CI: {e}"),
        Err(_) => eprintln!("exrheader not installed: skipped the OpenEXR check"),
    }
}

/// Runs a render expected to fail and checks that nothing was written.
fn render_fails(dir: &Dir, needles: &[&str]) {
    let before = dir.files();
    let out = metarender(
        dir.path("").as_path(),
        &["render", "s.toml", "-o", "img.exr"],
    );
    assert_error(&out, needles);
    assert_eq!(
        dir.files(),
        before,
        "a failed render must leave no file behind"
    );
}

#[test]
fn missing_obj_is_named() {
    let dir = Dir::new();
    dir.write("s.toml", &scene("nothere.obj"));
    render_fails(&dir, &["s.toml:", "nothere.obj", "No such file"]);
}

#[test]
fn malformed_face_names_file_and_line() {
    let dir = Dir::new();
    dir.write("bad.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 q\n");
    dir.write("s.toml", &scene("bad.obj"));
    render_fails(&dir, &["bad.obj:4: malformed face"]);
}

#[test]
fn face_index_out_of_range_names_file_and_line() {
    let dir = Dir::new();
    dir.write("bad.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 9\n");
    dir.write("s.toml", &scene("bad.obj"));
    render_fails(
        &dir,
        &["bad.obj:5: face refers to vertex 9, but the file has only 3 vertices"],
    );
}

#[test]
fn nan_vertex_names_file_and_line() {
    let dir = Dir::new();
    dir.write("bad.obj", "v 0 0 0\nv 1 0 0\nv 0 nan 0\nf 1 2 3\n");
    dir.write("s.toml", &scene("bad.obj"));
    render_fails(
        &dir,
        &["bad.obj:3: vertex value `nan` is not a finite number"],
    );
}

#[test]
fn unwritable_output_is_named_and_leaves_nothing() {
    let dir = Dir::new();
    dir.write("tri.obj", TRIANGLE_OBJ);
    dir.write("s.toml", &scene("tri.obj"));
    let out = metarender(
        dir.path("").as_path(),
        &["render", "s.toml", "-o", "no/such/dir/img.exr"],
    );
    assert_error(
        &out,
        &["no/such/dir/img.exr: directory no/such/dir does not exist"],
    );
    assert_eq!(dir.files(), ["s.toml", "tri.obj"]);
}

#[test]
fn missing_and_malformed_scene_files() {
    let dir = Dir::new();
    let out = metarender(dir.path("").as_path(), &["render", "none.toml"]);
    assert_error(&out, &["none.toml", "No such file"]);
    dir.write("s.toml", "[render]\nwidth = \"wide\"\n");
    render_fails(&dir, &["s.toml:2:9:", "invalid type"]);
    dir.write("s.toml", "[render]\nwdth = 3\n");
    render_fails(&dir, &["s.toml:2:1:", "unknown field `wdth`"]);
}

/// `RAYON_NUM_THREADS` is bounded as `--threads` is (four per core), with a warning; 100,000
/// threads used to be spawned and the render hung.
#[test]
fn rayon_num_threads_is_bounded_like_threads() {
    let dir = Dir::new();
    dir.write("tri.obj", TRIANGLE_OBJ);
    dir.write("s.toml", &scene("tri.obj"));
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_metarender"))
        .current_dir(dir.path(""))
        .args(["render", "s.toml", "-o", "img.exr"])
        .env("RAYON_NUM_THREADS", "100000")
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("run metarender");
    // A guard against the hang, not a speed limit: the render takes well under a second.
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(120);
    while child.try_wait().expect("wait").is_none() {
        if std::time::Instant::now() > deadline {
            child.kill().expect("kill");
            panic!("metarender with RAYON_NUM_THREADS=100000 did not finish");
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    let out = child.wait_with_output().expect("output");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    let cores = std::thread::available_parallelism().map_or(1, std::num::NonZero::get);
    assert!(
        stderr.contains(&format!(
            "warning: 100000 threads asked for, more than 4 per core ({cores} cores): using {} (RAYON_NUM_THREADS)",
            4 * cores
        )),
        "{stderr}"
    );
    assert!(dir.path("img.exr").exists());
}

/// A missing argument is named: clap lists it on the line below its message.
#[test]
fn a_missing_argument_is_named() {
    let dir = Dir::new();
    let out = metarender(dir.path("").as_path(), &["render"]);
    assert_error(
        &out,
        &[
            "the following required arguments were not provided: <SCENE>",
            "usage: metarender render",
        ],
    );
}

/// Help that cannot be written is an error with its reason, not a silent exit status.
#[test]
fn help_to_a_full_device_is_an_error_with_a_message() {
    let full = std::fs::File::create("/dev/full").expect("/dev/full");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_metarender"))
        .arg("--help")
        .stdout(full)
        .output()
        .expect("run metarender");
    assert_error(
        &out,
        &["cannot write to standard output", "No space left on device"],
    );
}

/// Every file the program writes gets the input check of `-o`, before any work: a batch log
/// onto its manifest or scene, a bench report or plot onto the scene, or into a directory
/// that does not exist (found before the benchmark, not after it).
#[test]
fn every_written_file_is_checked_against_the_inputs_first() {
    let dir = Dir::new();
    dir.write("tri.obj", TRIANGLE_OBJ);
    dir.write("s.toml", &scene("tri.obj"));
    let manifest = "[[job]]\nname = \"a\"\nscene = \"s.toml\"\noutput = \"o/{frame}.exr\"\n";
    dir.write("m.toml", manifest);
    let cwd = dir.path("");
    for (args, needles) in [
        (
            &["batch", "m.toml", "--log", "m.toml"][..],
            &["m.toml: is the input m.toml: choose another --log"][..],
        ),
        (
            &["batch", "m.toml", "--log", "s.toml"],
            &["choose another --log"],
        ),
        (
            &["bench", "s.toml", "--plot", "s.toml"],
            &["s.toml: is the input s.toml: choose another --plot"],
        ),
        (
            &["bench", "s.toml", "--json", "s.toml"],
            &["choose another --json"],
        ),
        (
            &["bench", "s.toml", "--json", "nodir/x.json"],
            &["nodir/x.json: directory nodir does not exist"],
        ),
    ] {
        let out = metarender(cwd.as_path(), args);
        assert_error(&out, needles);
        // Nothing was written or measured: the inputs are as they were.
        assert_eq!(
            std::fs::read_to_string(dir.path("m.toml")).unwrap(),
            manifest
        );
        assert_eq!(
            std::fs::read_to_string(dir.path("s.toml")).unwrap(),
            scene("tri.obj")
        );
        assert!(
            String::from_utf8_lossy(&out.stdout).is_empty() || args[0] == "bench",
            "{args:?}"
        );
    }
}

/// Subdivision is estimated before it is done: 15 levels of one triangle (1.07 billion
/// triangles) are refused at the `subdivide` key under a 1 GiB limit, at once, instead of
/// growing past gigabytes first.
#[test]
fn subdivision_beyond_the_memory_is_refused_before_refining() {
    let dir = Dir::new();
    dir.write("tri.obj", TRIANGLE_OBJ);
    dir.write("s.toml", &format!("{}subdivide = 15\n", scene("tri.obj")));
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_metarender"))
        .current_dir(dir.path(""))
        .args(["validate", "s.toml"])
        .env("METARENDER_MEMORY_LIMIT", "1G")
        .output()
        .expect("run metarender");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("s.toml:19:13: subdivide: tri.obj: ")
            && stderr.contains("15 levels make 1073741824 triangles from 1, about 214.7 GB of memory, more than the 1.1 GB available"),
        "{stderr}"
    );
    // Within the limit, the same mesh subdivides.
    dir.write("s.toml", &format!("{}subdivide = 3\n", scene("tri.obj")));
    let out = metarender(dir.path("").as_path(), &["validate", "s.toml"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stderr).contains("(64 triangles"));
}

/// Without `-o` the output is the scene's name with `.exr` (and the `.png` beside it) in the
/// current directory, not beside the scene; the same pixels as naming it.
#[test]
fn without_o_the_output_is_the_scene_name_in_the_current_directory() {
    let dir = Dir::new();
    std::fs::create_dir(dir.path("scenes")).unwrap();
    dir.write("scenes/tri.obj", TRIANGLE_OBJ);
    dir.write("scenes/my.shot.toml", &scene("tri.obj"));
    let out = metarender(dir.path("").as_path(), &["render", "scenes/my.shot.toml"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(dir.files(), ["my.shot.exr", "my.shot.png", "scenes"]);
    let out = metarender(
        dir.path("").as_path(),
        &["render", "scenes/my.shot.toml", "-o", "named.exr"],
    );
    assert!(out.status.success());
    assert_eq!(
        read_exr(&dir.path("my.shot.exr")),
        read_exr(&dir.path("named.exr"))
    );
    assert_eq!(
        std::fs::read(dir.path("my.shot.png")).unwrap(),
        std::fs::read(dir.path("named.png")).unwrap()
    );
}

/// A manifest of two jobs over the triangle scene `s.toml`: `a` a sweep of two seeds over
/// frames 0..=1 (four renders), `b` one render.
const MANIFEST: &str = "[[job]]\nname = \"a\"\nscene = \"s.toml\"\n\
    output = \"out/{job}/{render.seed}-{frame:02}.exr\"\nset = [\"render.width=8\", \"render.height=6\"]\n\
    [job.frames]\nstart = 0\nend = 1\n\
    keys = [{ frame = 0, \"camera.fov\" = 50 }, { frame = 1, \"camera.fov\" = 60 }]\n\
    [job.sweep]\n\"render.seed\" = [1, 2]\n\n\
    [[job]]\nname = \"b\"\nscene = \"s.toml\"\noutput = \"out/b.exr\"\nset = [\"render.width=8\"]\n";

/// A directory holding the triangle scene and `MANIFEST` as `m.toml`.
fn batch_dir() -> Dir {
    let dir = Dir::new();
    dir.write("tri.obj", TRIANGLE_OBJ);
    dir.write("s.toml", &scene("tri.obj"));
    dir.write("m.toml", MANIFEST);
    dir
}

fn stdout_lines(out: &std::process::Output) -> Vec<String> {
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(str::to_owned)
        .collect()
}

/// `--dry-run` lists each job (index, job, frame, output, done/todo, overrides, tab-separated)
/// and writes nothing, not even the output directories; after a batch it lists them done.
#[test]
fn dry_run_lists_the_jobs_and_writes_nothing() {
    let dir = batch_dir();
    let root = dir.path("");
    let out = metarender(&root, &["batch", "m.toml", "--dry-run"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // Outputs as the manifest names them, relative to its directory (here the current one).
    let job = |i: usize, name: &str, frame: u32, output: &str, state: &str, sets: &[&str]| {
        let mut fields = vec![
            i.to_string(),
            name.to_string(),
            frame.to_string(),
            output.to_string(),
            state.to_string(),
        ];
        fields.extend(sets.iter().map(|s| s.to_string()));
        fields.join("\t")
    };
    let want = |state: &str| {
        let a = ["render.width=8", "render.height=6"];
        let mut lines = Vec::new();
        for (i, (seed, frame, fov)) in [(1, 0, 50), (1, 1, 60), (2, 0, 50), (2, 1, 60)]
            .into_iter()
            .enumerate()
        {
            let (seed_set, fov_set) = (format!("render.seed={seed}"), format!("camera.fov={fov}"));
            let sets = [a[0], a[1], seed_set.as_str(), fov_set.as_str()];
            let output = format!("out/a/{seed}-{frame:02}.exr");
            lines.push(job(i, "a", frame, &output, state, &sets));
        }
        lines.push(job(4, "b", 0, "out/b.exr", state, &["render.width=8"]));
        lines
    };
    assert_eq!(stdout_lines(&out), want("todo"));
    assert_eq!(dir.files(), ["m.toml", "s.toml", "tri.obj"]);
    let out = metarender(&root, &["batch", "m.toml"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = metarender(&root, &["batch", "m.toml", "--dry-run"]);
    assert_eq!(stdout_lines(&out), want("done"));
}

/// Errors in the manifest are one located line at the manifest's line and column, before
/// anything renders: nothing is written.
#[test]
fn manifest_errors_and_duplicate_outputs_are_located_before_any_render() {
    let dir = batch_dir();
    for (from, to, want) in [
        (
            "output = \"out/b.exr\"",
            "output = \"out/a/1-00.exr\"",
            "m.toml:16:10: job \"b\" frame 0 and job \"a\" frame 0 render.seed=1 both write",
        ),
        (
            "output = \"out/b.exr\"",
            "output = \"out/a/../a/1-00.EXR\"",
            "m.toml:16:10: job \"b\" frame 0 and job \"a\" frame 0 render.seed=1 both write",
        ),
        (
            "[job.sweep]",
            "[job.swep]",
            "m.toml:10:6: unknown field `swep`",
        ),
        (
            "end = 1",
            "end = -1",
            "m.toml:8:7: frames: end -1 is before start 0",
        ),
        (
            "\"render.height=6\"]",
            "\"render.height=6\", \"width=\"]",
            "m.toml:5:45: \"\" is not a TOML value",
        ),
        (
            "name = \"b\"",
            "name = \"a\"",
            "m.toml:14:8: a second job named \"a\"",
        ),
    ] {
        assert!(MANIFEST.contains(from), "{from}");
        dir.write("m.toml", &MANIFEST.replacen(from, to, 1));
        for args in [&["batch", "m.toml"][..], &["batch", "m.toml", "--dry-run"]] {
            let out = metarender(&dir.path(""), args);
            assert_error(&out, &[&format!("error: {want}")]);
            assert!(out.stdout.is_empty());
        }
        assert_eq!(dir.files(), ["m.toml", "s.toml", "tri.obj"], "{to}");
    }
}

/// docs/reliability.md: a kill between the commit's two renames (the PNG first, then the EXR)
/// leaves a new PNG beside the old EXR, and `batch` renders that job again: the old EXR does
/// not carry the job's settings hash. That state is built on disk rather than by timing a
/// kill: the EXR of other (older) settings beside the job's PNG; and the other way round, a
/// PNG that does not match the job's EXR.
#[test]
fn batch_renders_again_a_pair_left_half_committed() {
    let dir = batch_dir();
    let root = dir.path("");
    let out = metarender(&root, &["batch", "m.toml"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let finished = |name: &str| std::fs::read(dir.path(&format!("out/{name}"))).unwrap();
    let (exr, png) = (finished("b.exr"), finished("b.png"));
    // Another render of b's scene with other settings: its pair is "the new one".
    let out = metarender(
        &root,
        &[
            "render",
            "s.toml",
            "-o",
            "other.exr",
            "--set",
            "render.width=9",
        ],
    );
    assert!(out.status.success());
    let statuses = |dir: &Dir| -> Vec<String> {
        let out = metarender(&dir.path(""), &["batch", "m.toml", "--progress", "json"]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        stdout_lines(&out)
            .iter()
            .map(|l| serde_json::from_str::<serde_json::Value>(l).unwrap())
            .filter(|e| e["event"] == "end")
            .map(|e| e["status"].as_str().unwrap().to_owned())
            .collect()
    };
    let rendered_again = ["skipped", "skipped", "skipped", "skipped", "rendered"];
    for (exr_from, png_from) in [("other.exr", "out/b.png"), ("out/b.exr", "other.png")] {
        let (e, p) = (
            std::fs::read(dir.path(exr_from)).unwrap(),
            std::fs::read(dir.path(png_from)).unwrap(),
        );
        std::fs::write(dir.path("out/b.exr"), e).unwrap();
        std::fs::write(dir.path("out/b.png"), p).unwrap();
        assert_eq!(
            statuses(&dir),
            rendered_again,
            "EXR {exr_from}, PNG {png_from}"
        );
        // The pair is the job's again, byte for byte.
        assert!(finished("b.exr") == exr && finished("b.png") == png);
    }
    // A control: an untouched finished batch renders nothing.
    assert_eq!(statuses(&dir), ["skipped"; 5]);
}
