//! Issue 8's classes, one regression test or more each: outputs, signals, inputs, stdio,
//! limits, silently wrong results, messages (docs/reliability.md lists them).

use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::Instant;

use crate::common::{Dir, assert_error, metarender};

const TRIANGLE_OBJ: &str = "v -1 -1 0\nv 1 -1 0\nv 0 1 0\nf 1 2 3\n";

/// A scene of `[render]` settings `render`, a camera, a point light, `extra` tables and one
/// triangle mesh `tri.obj` (written into `dir`).
fn scene(dir: &Dir, render: &str, extra: &str) -> String {
    dir.write("tri.obj", TRIANGLE_OBJ);
    let text = format!(
        "[render]\n{render}\n\n[camera]\neye = [0.0, 0.0, 3.0]\nlook_at = [0.0, 0.0, 0.0]\n\
         fov = 60.0\n\n[[lights]]\ntype = \"point\"\nposition = [0.0, 0.0, 3.0]\n\
         intensity = [9.0, 9.0, 9.0]\n\n[[objects]]\ntype = \"mesh\"\nfile = \"tri.obj\"\n{extra}"
    );
    dir.write("s.toml", &text);
    text
}

const SMALL: &str = "width = 32\nheight = 24\nspp = 2";

fn run(dir: &Dir, args: &[&str]) -> Output {
    metarender(dir.path("").as_path(), args)
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

fn assert_ok(out: &Output) {
    assert_eq!(out.status.code(), Some(0), "stderr:\n{}", stderr(out));
}

/// Exit status 1 (`validate` found a problem) and one located line.
fn assert_invalid(out: &Output, needles: &[&str]) {
    let err = stderr(out);
    assert_eq!(out.status.code(), Some(1), "stderr:\n{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    for n in needles {
        assert!(err.contains(n), "missing {n:?} in:\n{err}");
    }
}

fn no_temp_files(dir: &Dir) {
    let temps: Vec<String> = dir
        .files()
        .into_iter()
        .filter(|f| f.ends_with(".tmp"))
        .collect();
    assert!(temps.is_empty(), "temporary files left: {temps:?}");
}

/// Width and height of an EXR and of a PNG.
fn exr_size(p: &Path) -> (usize, usize) {
    let meta = exr::meta::MetaData::read_from_file(p, false).expect("read EXR header");
    let size = meta.headers[0].layer_size;
    (size.width(), size.height())
}

fn png_size(p: &Path) -> (usize, usize) {
    let bytes = std::fs::read(p).expect("read PNG");
    // The IHDR chunk: width and height, big-endian, at bytes 16..24.
    let be = |i: usize| u32::from_be_bytes(bytes[i..i + 4].try_into().unwrap()) as usize;
    (be(16), be(20))
}

// ---- 1, 2: outputs that are inputs; what an extension means --------------------------------

#[test]
fn output_that_is_an_input_is_refused() {
    let dir = Dir::new();
    let text = scene(&dir, SMALL, "");
    // The preview of -o img.exr would be the scene file.
    dir.write("img.png", &text);
    let out = run(&dir, &["render", "img.png", "-o", "img.exr"]);
    assert_error(
        &out,
        &[
            "img.png: is the input img.png",
            "inputs are never overwritten",
        ],
    );
    assert_eq!(std::fs::read_to_string(dir.path("img.png")).unwrap(), text);
    // A mesh reached through a symlink, and through a hard link.
    std::os::unix::fs::symlink(dir.path("tri.obj"), dir.path("sym.exr")).unwrap();
    assert_error(
        &run(&dir, &["render", "s.toml", "-o", "sym.exr"]),
        &["is the input"],
    );
    std::fs::hard_link(dir.path("tri.obj"), dir.path("hard.png")).unwrap();
    assert_error(
        &run(&dir, &["render", "s.toml", "-o", "hard.exr"]),
        &["is the input"],
    );
    assert_eq!(
        std::fs::read_to_string(dir.path("tri.obj")).unwrap(),
        TRIANGLE_OBJ
    );
}

#[test]
fn output_must_end_in_exr() {
    let dir = Dir::new();
    scene(&dir, SMALL, "");
    for o in ["out.png", "s.toml", "out"] {
        let out = run(&dir, &["render", "s.toml", "-o", o]);
        assert_error(&out, &[o, "the output must end in .exr", "writes"]);
    }
    assert_eq!(dir.files(), ["s.toml", "tri.obj"]);
    assert_ok(&run(&dir, &["render", "s.toml", "-o", "out.EXR"]));
    assert_eq!(dir.files(), ["out.EXR", "out.png", "s.toml", "tri.obj"]);
}

// ---- 3, 4: the pair is one unit; signals; stale temporary files ----------------------------

#[test]
fn concurrent_renders_never_mix_a_pair() {
    let dir = Dir::new();
    scene(&dir, "width = 96\nheight = 64\nspp = 1", "");
    let other = std::fs::read_to_string(dir.path("s.toml"))
        .unwrap()
        .replace("width = 96\nheight = 64", "width = 64\nheight = 96");
    dir.write("t.toml", &other);
    for _ in 0..4 {
        let spawn = |scene: &str| {
            Command::new(env!("CARGO_BIN_EXE_metarender"))
                .current_dir(dir.path(""))
                .args(["render", scene, "-o", "o.exr"])
                .stderr(Stdio::null())
                .spawn()
                .unwrap()
        };
        let (mut a, mut b) = (spawn("s.toml"), spawn("t.toml"));
        assert!(a.wait().unwrap().success() && b.wait().unwrap().success());
        assert_eq!(exr_size(&dir.path("o.exr")), png_size(&dir.path("o.png")));
        no_temp_files(&dir);
    }
}

/// Starts a render of a scene that takes about a second, to be interrupted.
fn slow_render(dir: &Dir) -> std::process::Child {
    Command::new(env!("CARGO_BIN_EXE_metarender"))
        .current_dir(dir.path(""))
        .args(["render", "slow.toml", "-o", "o.exr", "--threads", "1"])
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// Every signal whose default would end the process (a closed ssh session's SIGHUP, a file
/// size limit's SIGXFSZ, …), with its exit status 128 + its number.
const SIGNALS: [(&str, i32); 6] = [
    ("INT", 130),
    ("TERM", 143),
    ("HUP", 129),
    ("QUIT", 131),
    ("USR1", 138),
    ("XFSZ", 153),
];

fn kill(signal: &str, child: &std::process::Child) {
    let status = Command::new("kill")
        .args([&format!("-{signal}"), &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
}

/// The EXR and PNG of `o.exr` in `dir`.
fn the_pair(dir: &Dir) -> (Vec<u8>, Vec<u8>) {
    (
        std::fs::read(dir.path("o.exr")).unwrap(),
        std::fs::read(dir.path("o.png")).unwrap(),
    )
}

#[test]
fn signals_clean_up_and_keep_the_previous_pair() {
    use std::io::BufRead;
    let dir = Dir::new();
    let text = scene(&dir, "width = 640\nheight = 480\nspp = 4", "");
    dir.write("slow.toml", &text);
    assert_ok(&run(&dir, &["render", "slow.toml", "-o", "o.exr"]));
    let old = the_pair(&dir);
    // Mid-render, for certain: a render of hours, signalled once it has printed the thread
    // warning (which comes after the handlers are installed and before the render).
    dir.write("endless.toml", &text.replace("spp = 4", "spp = 100000"));
    for (signal, want) in SIGNALS {
        let mut child = Command::new(env!("CARGO_BIN_EXE_metarender"))
            .current_dir(dir.path(""))
            .args([
                "render",
                "endless.toml",
                "-o",
                "o.exr",
                "--threads",
                "100000",
            ])
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let mut err = std::io::BufReader::new(child.stderr.take().unwrap());
        let mut line = String::new();
        err.read_line(&mut line).unwrap();
        assert!(
            line.starts_with("warning: 100000 threads asked for"),
            "{line}"
        );
        kill(signal, &child);
        let mut rest = String::new();
        std::io::Read::read_to_string(&mut err, &mut rest).unwrap();
        let status = child.wait().unwrap();
        assert_eq!(status.code(), Some(want), "SIG{signal}: {rest}");
        assert_eq!(rest.trim(), format!("error: interrupted by SIG{signal}"));
        no_temp_files(&dir);
        assert!(the_pair(&dir) == old, "the pair changed after SIG{signal}");
    }
    // Moments spread over a whole run, the writing at the end included: whether each signal
    // comes before or after the commit, no temporary file is left and the pair is a whole one
    // (the images are the same each run, from a fixed seed, so it equals the old one). The run's
    // length only spreads the moments; nothing is asserted about time.
    let start = Instant::now();
    assert_ok(&run(
        &dir,
        &["render", "slow.toml", "-o", "o.exr", "--threads", "1"],
    ));
    let full = start.elapsed();
    let mut rng = crate::common::Rng(8);
    for (i, (signal, want)) in SIGNALS.iter().enumerate() {
        let child = slow_render(&dir);
        let frac = (i as f64 + rng.next_f64()) / 6.0;
        std::thread::sleep(full.mul_f64(frac * 1.1));
        kill(signal, &child);
        let out = child.wait_with_output().unwrap();
        let code = out.status.code();
        assert!(
            code == Some(*want) || code == Some(0),
            "{code:?}: {}",
            stderr(&out)
        );
        if code == Some(*want) {
            assert_eq!(
                stderr(&out).trim(),
                format!("error: interrupted by SIG{signal}")
            );
        }
        no_temp_files(&dir);
        assert!(the_pair(&dir) == old, "the pair changed after SIG{signal}");
    }
}

#[test]
fn stale_temporary_files_are_swept() {
    let dir = Dir::new();
    scene(&dir, SMALL, "");
    dir.write(".metarender-99999999-3.tmp", "dead process");
    dir.write(".metarender-aB3xY9.tmp", "old naming, old file");
    let fresh = format!(".metarender-{}-0.tmp", std::process::id());
    dir.write(&fresh, "a live process");
    let status = Command::new("touch")
        .args(["-d", "3 hours ago", ".metarender-aB3xY9.tmp"])
        .current_dir(dir.path(""))
        .status()
        .unwrap();
    assert!(status.success());
    assert_ok(&run(&dir, &["render", "s.toml", "-o", "o.exr"]));
    assert_eq!(
        dir.files(),
        [fresh.as_str(), "o.exr", "o.png", "s.toml", "tri.obj"]
    );
}

/// A tmpfs of `kb` KiB at `at`, unmounted on drop; `None` when mounting is not allowed.
struct Tmpfs(std::path::PathBuf);

impl Tmpfs {
    fn mount(at: &Path, kb: u32) -> Option<Tmpfs> {
        std::fs::create_dir_all(at).ok()?;
        let ok = Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={kb}k"), "tmpfs"])
            .arg(at)
            .stderr(Stdio::null())
            .status()
            .is_ok_and(|s| s.success());
        ok.then(|| Tmpfs(at.to_owned()))
    }
}

impl Drop for Tmpfs {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
    }
}

#[test]
fn full_disk_keeps_the_previous_pair() {
    let dir = Dir::new();
    scene(&dir, SMALL, "");
    let Some(fs) = Tmpfs::mount(&dir.path("disk"), 200) else {
        // The in-process test output::tests::failed_commit_keeps_the_old_pair covers it.
        assert!(
            std::env::var_os("CI").is_none(),
            "CI runs as root and must mount a tmpfs"
        );
        eprintln!("cannot mount a tmpfs: skipped");
        return;
    };
    let disk = fs.0.clone();
    assert_ok(&run(&dir, &["render", "s.toml", "-o", "disk/o.exr"]));
    let old = (
        std::fs::read(disk.join("o.exr")).unwrap(),
        std::fs::read(disk.join("o.png")).unwrap(),
    );
    // Fill the disk: the write stops when it is full.
    assert!(std::fs::write(disk.join("filler"), vec![0u8; 400 * 1024]).is_err());
    let out = run(&dir, &["render", "s.toml", "-o", "disk/o.exr"]);
    assert_error(&out, &["disk/o.", "No space left on device"]);
    assert_eq!(std::fs::read(disk.join("o.exr")).unwrap(), old.0);
    assert_eq!(std::fs::read(disk.join("o.png")).unwrap(), old.1);
    let mut left: Vec<_> = std::fs::read_dir(&disk)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    left.sort();
    assert_eq!(left, ["filler", "o.exr", "o.png"]);
}

// ---- 5: the output is checked before rendering ---------------------------------------------

#[test]
fn unwritable_output_fails_before_rendering() {
    let dir = Dir::new();
    // The scene's mesh is missing: had the scene been read (let alone rendered) before the
    // output was checked, the error would be the mesh's.
    scene(&dir, "width = 4000\nheight = 4000\nspp = 1024", "");
    std::fs::remove_file(dir.path("tri.obj")).unwrap();
    let out = run(&dir, &["render", "s.toml", "-o", "/nonexistent/out.exr"]);
    assert_error(
        &out,
        &["/nonexistent/out.exr: directory /nonexistent does not exist"],
    );
    let out = run(&dir, &["render", "s.toml", "-o", "."]);
    assert_error(
        &out,
        &[".: is a directory: give the EXR file's name, e.g. -o ./out.exr"],
    );
    assert_eq!(dir.files(), ["s.toml"]);
}

// ---- 6: non-regular input files -------------------------------------------------------------

#[test]
fn devices_fifos_and_directories_are_refused() {
    let dir = Dir::new();
    scene(&dir, SMALL, "");
    let out = run(&dir, &["validate", "/dev/zero"]);
    assert_invalid(
        &out,
        &["/dev/zero: is a character device, not a regular file"],
    );
    let out = run(&dir, &["render", ".", "-o", "x.exr"]);
    assert_error(&out, &[".: is a directory, not a regular file"]);
    // An OBJ whose MTL is /dev/zero once aborted the process.
    dir.write("tri.obj", &format!("mtllib /dev/zero\n{TRIANGLE_OBJ}"));
    let out = run(&dir, &["render", "s.toml", "-o", "x.exr"]);
    assert_error(
        &out,
        &[
            "s.toml:",
            "/dev/zero: is a character device, not a regular file",
        ],
    );
    // A FIFO would block forever.
    assert!(
        Command::new("mkfifo")
            .arg(dir.path("fifo.obj"))
            .status()
            .unwrap()
            .success()
    );
    let text = std::fs::read_to_string(dir.path("s.toml"))
        .unwrap()
        .replace("tri.obj", "fifo.obj");
    dir.write("s.toml", &text);
    let out = run(&dir, &["validate", "s.toml"]);
    assert_invalid(&out, &["fifo.obj: is a FIFO, not a regular file"]);
}

// ---- 7: stdout and stderr that cannot be written --------------------------------------------

fn dev_full() -> std::fs::File {
    std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .unwrap()
}

#[test]
fn trace_into_a_full_disk_or_a_closed_pipe() {
    let dir = Dir::new();
    scene(&dir, SMALL, "");
    let trace = [
        "trace",
        "s.toml",
        "--origin",
        "0,0,3",
        "--direction",
        "0,0,-1",
    ];
    let cmd = || {
        let mut c = Command::new(env!("CARGO_BIN_EXE_metarender"));
        c.current_dir(dir.path("")).args(trace);
        c
    };
    let out = cmd().stdout(dev_full()).output().unwrap();
    assert_error(
        &out,
        &["cannot write to standard output: No space left on device"],
    );
    // The reader is gone before anything is written: a quiet success, as in ripgrep.
    let mut child = cmd()
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    assert_eq!(stderr(&out), "");
}

#[test]
fn stderr_on_a_full_disk_changes_nothing() {
    let dir = Dir::new();
    scene(&dir, SMALL, "");
    let status = |args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_metarender"))
            .current_dir(dir.path(""))
            .args(args)
            .stderr(dev_full())
            .status()
            .unwrap()
            .code()
    };
    assert_eq!(status(&["validate", "s.toml"]), Some(0));
    assert_eq!(status(&["render", "s.toml", "-o", "o.exr"]), Some(0));
    assert_eq!(status(&["render", "none.toml"]), Some(2));
    assert_eq!(status(&["render", "--bogus"]), Some(2));
}

// ---- 8, 9: memory and threads ---------------------------------------------------------------

#[test]
fn a_render_that_cannot_fit_is_refused_with_the_estimate() {
    let dir = Dir::new();
    scene(&dir, "width = 100000\nheight = 100000\nspp = 1", "");
    let out = run(&dir, &["validate", "s.toml"]);
    assert_invalid(
        &out,
        &[
            "s.toml:2:9: render: needs about",
            "for the 100000×100000 image",
            "available",
        ],
    );
    // Refused from the estimate: allocating the 10¹⁰-pixel film would abort the process (no
    // such message, no exit status 2) and rendering it would never end.
    let out = run(&dir, &["render", "s.toml", "-o", "o.exr"]);
    assert_error(&out, &["s.toml:2:9: render: needs about", "TB of memory"]);
    // The limit can be set; validate reports the same estimate it checks.
    scene(&dir, SMALL, "");
    let out = run(&dir, &["validate", "s.toml"]);
    assert_ok(&out);
    assert!(
        stderr(&out).contains("a render needs about"),
        "{}",
        stderr(&out)
    );
    let out = Command::new(env!("CARGO_BIN_EXE_metarender"))
        .current_dir(dir.path(""))
        .args(["render", "s.toml", "-o", "o.exr"])
        .env("METARENDER_MEMORY_LIMIT", "64K")
        .output()
        .unwrap();
    assert_error(
        &out,
        &["more than the 65.5 kB available", "METARENDER_MEMORY_LIMIT"],
    );
    assert_eq!(dir.files(), ["s.toml", "tri.obj"]);
}

/// The estimate counts the running sums a render keeps across passes (docs/design.md §5.5):
/// 24 B per pixel for `path`'s radiance, 32 more with AOVs, and 96 for `sppm`'s per-pixel
/// statistics. Before they were counted, `sppm` and `path` had the same estimate.
#[test]
fn the_memory_estimate_counts_the_running_sums() {
    let dir = Dir::new();
    let estimate = |render: &str| -> f64 {
        scene(
            &dir,
            &format!("width = 10000\nheight = 10000\nspp = 1\n{render}"),
            "",
        );
        let out = Command::new(env!("CARGO_BIN_EXE_metarender"))
            .current_dir(dir.path(""))
            .args(["validate", "s.toml"])
            .env("METARENDER_MEMORY_LIMIT", "1T")
            .output()
            .unwrap();
        assert_ok(&out);
        let err = stderr(&out);
        let at = err.find("needs about ").expect(&err) + "needs about ".len();
        let gb = err[at..]
            .split_once(" GB")
            .and_then(|(n, _)| n.parse().ok());
        gb.unwrap_or_else(|| panic!("no GB figure in {err}"))
    };
    let path = estimate("");
    let sppm = estimate("integrator = \"sppm\"");
    let aovs = estimate("aovs = [\"albedo\"]");
    // 10⁸ pixels; the figures are printed to 0.1 GB.
    let close = |got: f64, want: f64| (got - want).abs() <= 0.15;
    assert!(close(sppm - path, 7.2), "sppm {sppm} GB, path {path} GB");
    // Albedo: 32 B of sums and 12 B of film and EXR per channel, three channels.
    assert!(close(aovs - path, 6.8), "albedo {aovs} GB, path {path} GB");
}

#[test]
fn too_many_threads_are_clamped_with_a_warning() {
    let dir = Dir::new();
    scene(&dir, SMALL, "");
    let out = run(
        &dir,
        &["render", "s.toml", "-o", "o.exr", "--threads", "10000"],
    );
    assert_ok(&out);
    // Clamped to 4 per core of what this process may use (the child inherits its affinity).
    let cores = std::thread::available_parallelism().unwrap().get();
    let err = stderr(&out);
    let want = format!(
        "warning: 10000 threads asked for, more than 4 per core ({cores} cores): using {}\n",
        4 * cores
    );
    assert!(err.starts_with(&want), "{err}");
}

// ---- 14, 15, 16: values that were silently wrong --------------------------------------------

#[test]
fn numbers_beyond_f32_are_refused_with_a_location() {
    let dir = Dir::new();
    let cases = [
        (
            "[[objects]]\ntype = \"sphere\"\ncenter = [0, 1e39, 0]\nradius = 1.0\n",
            "21:14",
        ),
        (
            "[[lights]]\ntype = \"point\"\nposition = [2, 1e39, 3]\nintensity = 1.0\n",
            "21:16",
        ),
        (
            "[[objects]]\ntype = \"sphere\"\ncenter = [0, 0, 0]\nradius = 1e308\n",
            "22:10",
        ),
    ];
    for (extra, at) in cases {
        scene(&dir, SMALL, extra);
        let out = run(&dir, &["validate", "s.toml"]);
        assert_invalid(
            &out,
            &[
                &format!("s.toml:{at}: "),
                "not a finite number in 32-bit floating point",
            ],
        );
    }
    scene(&dir, &format!("{SMALL}\nexposure = 1e39"), "");
    let out = run(&dir, &["validate", "s.toml"]);
    assert_invalid(
        &out,
        &["s.toml:5:12: 1e39 is not a finite number in 32-bit floating point"],
    );
}

#[test]
fn mtl_values_are_checked_at_their_line() {
    let dir = Dir::new();
    scene(&dir, SMALL, "");
    dir.write("m.mtl", "newmtl red\nKd nan 2 -1\n");
    dir.write(
        "tri.obj",
        &format!("mtllib m.mtl\nusemtl red\n{TRIANGLE_OBJ}"),
    );
    let out = run(&dir, &["render", "s.toml", "-o", "o.exr"]);
    assert_error(
        &out,
        &["m.mtl:2: material value `nan` is not a finite number"],
    );
}

/// A scene with camera `camera` (TOML lines), `rest` (lights, materials, objects) and nothing
/// else, rendered at 32×24 pixels and 4 samples a pixel into `o.exr`.
fn render_bare(dir: &Dir, camera: &str, rest: &str) -> Output {
    dir.write(
        "bare.toml",
        &format!("[render]\nwidth = 32\nheight = 24\nspp = 4\n\n[camera]\n{camera}\n{rest}"),
    );
    run(dir, &["render", "bare.toml", "-o", "o.exr"])
}

/// Class 16 (issue 8): radiance near f32::MAX is summed in f64, and a sample that overflows is
/// dropped and counted. The EXR encoder writes any non-finite value as 0, so finiteness of the
/// file proves nothing: the pixel values and the summary's count are checked instead.
#[test]
fn huge_radiance_writes_only_finite_pixels() {
    let dir = Dir::new();
    // An emitter of radiance 3e38 fills the view: every sample is 3e38 (finite), and the sum of
    // a pixel's four samples, 1.2e39, overflows f32 but not f64. Each pixel is 3e38 exactly.
    let out = render_bare(
        &dir,
        "eye = [0.0, 0.0, 1.0]\nlook_at = [0.0, 0.0, 0.0]\nfov = 10.0",
        "[[materials]]\ntype = \"emissive\"\nname = \"hot\"\nradiance = 3e38\n\n\
         [[objects]]\ntype = \"quad\"\ncorner = [-1, -1, 0]\nedge1 = [2, 0, 0]\n\
         edge2 = [0, 2, 0]\nmaterial = \"hot\"\n",
    );
    assert_ok(&out);
    assert!(!stderr(&out).contains("dropped"), "{}", stderr(&out));
    for c in ["R", "G", "B"] {
        let values = crate::common::exr_channel(&dir.path("o.exr"), c);
        assert_eq!(values.len(), 32 * 24);
        let wrong = values.iter().filter(|&&v| v != 3e38f32).count();
        assert_eq!(
            wrong,
            0,
            "{c}: {wrong} pixels are not 3e38: {:?}",
            &values[..4]
        );
    }
    // A point light of intensity 3e38 at 0.1 above a diffuse triangle: the irradiance
    // I·cos/d² ≥ 3e38 · 40 overflows f32 on every point the narrow view sees, so every one of
    // the 32 × 24 × 4 = 3,072 samples is infinite, dropped (black) and counted.
    dir.write("tri.obj", TRIANGLE_OBJ);
    let out = render_bare(
        &dir,
        "eye = [0.0, 0.0, 3.0]\nlook_at = [0.0, 0.0, 0.0]\nfov = 1.5",
        "[[lights]]\ntype = \"point\"\nposition = [0.0, 0.0, 0.1]\nintensity = 3e38\n\n\
         [[objects]]\ntype = \"mesh\"\nfile = \"tri.obj\"\n",
    );
    assert_ok(&out);
    assert!(
        stderr(&out).contains("; dropped 3072 non-finite samples (counted as black)"),
        "{}",
        stderr(&out)
    );
    for c in ["R", "G", "B"] {
        let values = crate::common::exr_channel(&dir.path("o.exr"), c);
        assert!(values.iter().all(|&v| v == 0.0), "{c}: {:?}", &values[..4]);
    }
}

/// docs/reliability.md: a missing MTL file loses only the colours. The mesh that names one is
/// the mesh without it (the same pixels in every channel, depth and normals included) in the
/// default grey (albedo 0.5), with one warning; a control with the MTL present is red.
#[test]
fn a_missing_mtl_loses_only_the_colours() {
    let dir = Dir::new();
    dir.write(
        "s.toml",
        "[render]\nwidth = 16\nheight = 12\nspp = 2\naovs = [\"albedo\", \"normal\", \"depth\"]\n\n\
         [camera]\neye = [0.0, 0.0, 3.0]\nlook_at = [0.0, 0.0, 0.0]\nfov = 60.0\n\n\
         [[lights]]\ntype = \"point\"\nposition = [0.0, 0.0, 3.0]\nintensity = 9.0\n\n\
         [[objects]]\ntype = \"mesh\"\nfile = \"tri.obj\"\n",
    );
    dir.write("red.mtl", "newmtl red\nKd 1 0 0\n");
    let channels = [
        "R", "G", "B", "albedo.R", "albedo.G", "albedo.B", "normal.X", "normal.Y", "normal.Z", "Z",
    ];
    let render = |mtllib: &str| {
        dir.write("tri.obj", &format!("{mtllib}{TRIANGLE_OBJ}"));
        let out = run(&dir, &["render", "s.toml", "-o", "o.exr"]);
        assert_ok(&out);
        let image: Vec<Vec<f32>> = channels
            .iter()
            .map(|c| crate::common::exr_channel(&dir.path("o.exr"), c))
            .collect();
        (image, stderr(&out))
    };
    let (plain, _) = render("");
    let (missing, err) = render("mtllib gone.mtl\nusemtl red\n");
    let (red, _) = render("mtllib red.mtl\nusemtl red\n");
    let warning = err.lines().next().unwrap_or_default();
    assert!(
        warning.contains("tri.obj: mtllib \"gone.mtl\": ")
            && warning.ends_with("gone.mtl not found; its materials are grey"),
        "{err}"
    );
    for (c, (a, b)) in channels.iter().zip(plain.iter().zip(&missing)) {
        assert!(a == b, "{c} differs without the MTL");
    }
    // Where the triangle is seen: grey without the MTL, red with it (a pixel the edge crosses
    // holds the share k/n of its samples that hit: 0.5·k/n against k/n).
    let mut whole = 0;
    for i in 0..plain[9].len() {
        let albedo = |img: &[Vec<f32>]| [img[3][i], img[4][i], img[5][i]];
        let [g, _, _] = albedo(&missing);
        assert_eq!(albedo(&missing), [g; 3], "pixel {i}");
        assert_eq!(albedo(&red), [2.0 * g, 0.0, 0.0], "pixel {i}");
        whole += usize::from(g == 0.5);
    }
    assert!(whole > 10, "{whole} pixels wholly on the triangle");
}

/// docs/reliability.md: no read is longer than the file's size when it was opened. A /proc
/// file is a regular file whose size reads 0 while it has content (the control below): capped,
/// a scene read from it is empty, and a mesh read from it has no triangles, rather than lines
/// such as `Name:` that a read to the end would find.
#[test]
fn reads_stop_at_the_size_the_file_had_when_opened() {
    let status = Path::new("/proc/self/status");
    let meta = std::fs::metadata(status).unwrap();
    assert!(meta.is_file() && meta.len() == 0, "{meta:?}");
    assert!(std::fs::read(status).unwrap().starts_with(b"Name:"));
    assert_eq!(metarender::util::input::read_bytes(status).unwrap(), b"");
    assert_eq!(metarender::util::input::read_text(status).unwrap(), "");
    let e = metarender_meshio::load_obj(status).unwrap_err().to_string();
    assert_eq!(e, "/proc/self/status: no triangles");
}

// ---- 17: messages -----------------------------------------------------------------------------

#[test]
fn messages_are_one_short_located_line() {
    let dir = Dir::new();
    // A determinant in a readable form.
    scene(&dir, SMALL, "transform = [{ scale = [1e-30, 1, 1] }]\n");
    let out = run(&dir, &["validate", "s.toml"]);
    assert_invalid(&out, &["s.toml:19:13: ", "(determinant 1e-30)"]);
    // OBJ: texture coordinates and normals have their own nouns; vertex colours a line.
    for (obj, want) in [
        (
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/5 3/1\n",
            "tri.obj:5: face refers to texture coordinate 5, but the file has only 1 texture coordinate",
        ),
        (
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//2\n",
            "tri.obj:5: face refers to normal 2, but the file has only 1 normal",
        ),
        (
            "v 0 0 0\nv 1 0 0 1 2\nv 0 1 0\nf 1 2 3\n",
            "tri.obj:2: `v` takes 3 coordinates, 4 with a weight or 6 with a colour, found 5",
        ),
    ] {
        scene(&dir, SMALL, "");
        dir.write("tri.obj", obj);
        assert_invalid(&run(&dir, &["validate", "s.toml"]), &[want]);
    }
    // A 5 MB string is not echoed.
    scene(
        &dir,
        &format!("{SMALL}\nintegrator = \"{}\"", "p".repeat(5_000_000)),
        "",
    );
    let out = run(&dir, &["validate", "s.toml"]);
    assert_invalid(
        &out,
        &[
            "s.toml:5:14: unknown integrator \"pppp",
            "…\" (known: path, direct, sppm, path-scalar)",
        ],
    );
    assert!(out.stderr.len() < 300, "{} bytes", out.stderr.len());
    // One byte that is not UTF-8, in a comment.
    let mut bytes = std::fs::read(dir.path("s.toml")).unwrap();
    scene(&dir, SMALL, "");
    bytes.clear();
    bytes.extend_from_slice(b"[render]\nwidth = 32\n# caf\xe9\n");
    std::fs::write(dir.path("s.toml"), &bytes).unwrap();
    assert_invalid(
        &run(&dir, &["validate", "s.toml"]),
        &["s.toml:3:6: not valid UTF-8 (byte 0xe9)"],
    );
}

#[test]
fn command_line_errors_are_one_line_with_the_real_range() {
    let dir = Dir::new();
    scene(&dir, SMALL, "");
    let out = run(&dir, &["render", "s.toml", "--spp", "0"]);
    assert_error(
        &out,
        &[
            "invalid value '0' for '--spp <SPP>': must be a whole number from 1 to 4294967295 (as render.spp) (see --help)",
        ],
    );
    let out = run(&dir, &["render", "s.toml", "--max-depth", "1000000"]);
    assert_error(
        &out,
        &["must be a whole number from 0 to 1000 (as render.max_depth)"],
    );
    let out = run(&dir, &["render", "s.toml", "--bogus"]);
    assert_error(
        &out,
        &[
            "unexpected argument '--bogus' found",
            "(usage: metarender render",
        ],
    );
    let out = run(&dir, &[]);
    assert_error(&out, &["a subcommand is needed"]);
    let out = run(&dir, &["--help"]);
    assert_ok(&out);
    assert!(String::from_utf8_lossy(&out.stdout).contains("Usage: metarender"));
}

/// `n` Luneburg lenses of radius 0.004 on a lattice of spacing 0.01 in the plane z = 0.5,
/// in front of the triangle; with `overlap`, the last one is moved onto its neighbour.
fn many_media(n: usize, overlap: bool) -> String {
    let side = (n as f64).sqrt().ceil() as usize;
    let mut text = String::new();
    for i in 0..n {
        let (x, y) = ((i % side) as f64, (i / side) as f64);
        let x = if overlap && i == n - 1 { x - 0.5 } else { x };
        let (x, y) = (
            0.01 * (x - side as f64 / 2.0),
            0.01 * (y - side as f64 / 2.0),
        );
        text += &format!(
            "\n[[objects]]\ntype = \"medium\"\nname = \"lens {i}\"\nmedium = \"luneburg\"\n\
             radius = 0.004\ncenter = [{x}, {y}, 0.5]\n"
        );
    }
    text
}

/// Class 10: many media load and render (the overlap check is a grid of balls, not all pairs), and a
/// late overlap is still found and located. How the load time grows with the count (it was
/// quadratic: 3.2 s against 0.08 s for 20,000 and 2,000 media) is measured by
/// `benches/ingest-timing.sh` (docs/benchmarks.md), not asserted here.
#[test]
fn many_media_load_render_and_a_late_overlap_is_found() {
    let dir = Dir::new();
    scene(&dir, SMALL, &many_media(20_000, false));
    let out = run(&dir, &["render", "s.toml", "-o", "m.exr", "--spp", "1"]);
    assert_ok(&out);
    scene(&dir, SMALL, &many_media(20_000, true));
    let out = run(&dir, &["validate", "s.toml"]);
    // The moved lens is the last table: 7 lines each, after the 14-line base scene.
    assert_invalid(&out, &["overlaps medium", "\"lens 19999\"", "s.toml:"]);
}
