//! Long renders: checkpoints resumed after SIGKILL and SIGTERM at random moments give the bytes
//! of an uninterrupted render (`path` and `sppm`); checkpoints of other settings, edited inputs
//! or damaged files are refused; shares of the samples (`--passes I/N`) merge into the full
//! render; a time limit renders whole passes.
//!
//! The scene: a mesh (`tri.obj`, an input that can be edited) and a glass ball over a floor,
//! lit by a quad and a point light, 40×30 pixels; each pass is one sample (`--pass-spp 1`) so
//! that a render is many passes, each one checkpointed (`--checkpoint 0s`).

use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use crate::common::{Dir, Rng, assert_error, exr_channel, metarender};

/// The scene `s.toml` with `integrator` at `spp` samples (iterations), and its mesh.
fn scene(d: &Dir, integrator: &str, spp: u32) {
    d.write(
        "s.toml",
        &format!(
            "[render]\nwidth = 40\nheight = 30\nspp = {spp}\nintegrator = \"{integrator}\"\n\
             aovs = [\"albedo\", \"normal\", \"depth\"]\nseed = 7\n\
             [render.sppm]\nphotons = 4000\nradius = 0.05\n\n\
             [camera]\neye = [0, 1, 4]\nlook_at = [0, 0.3, 0]\n\n\
             [[materials]]\nname = \"glass\"\ntype = \"dielectric\"\neta = 1.5\n\n\
             [[lights]]\ntype = \"quad\"\ncorner = [-0.5, 2, -0.5]\nedge1 = [1, 0, 0]\n\
             edge2 = [0, 0, 1]\nradiance = 8\n\n\
             [[lights]]\ntype = \"point\"\nposition = [1, 1.5, 1]\nintensity = 2\n\n\
             [[objects]]\ntype = \"quad\"\ncorner = [-2, 0, -2]\nedge1 = [0, 0, 4]\n\
             edge2 = [4, 0, 0]\n\n\
             [[objects]]\ntype = \"sphere\"\ncenter = [0.3, 0.4, 0.5]\nradius = 0.4\n\
             material = \"glass\"\n\n\
             [[objects]]\ntype = \"mesh\"\nfile = \"tri.obj\"\n",
        ),
    );
    d.write("tri.obj", &tri(1.0));
}

/// A triangle whose top vertex is at height `top`.
fn tri(top: f64) -> String {
    format!("v -1.2 0 -0.5\nv -0.2 0 -0.5\nv -0.7 {top} -0.5\nf 1 2 3\n")
}

/// The bytes of `out.exr` and `out.png`.
fn pair(d: &Dir) -> (Vec<u8>, Vec<u8>) {
    let read = |n: &str| std::fs::read(d.path(n)).unwrap_or_else(|e| panic!("{n}: {e}"));
    (read("out.exr"), read("out.png"))
}

/// Runs `render s.toml -o out.exr` with `extra`, asserting success; returns stderr.
fn render_ok(d: &Dir, extra: &[&str]) -> String {
    let mut args = vec!["render", "s.toml", "-o", "out.exr", "--threads", "2"];
    args.extend_from_slice(extra);
    let out = metarender(&d.path(""), &args);
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "{args:?}: {stderr}");
    stderr
}

/// Starts a checkpointed render, one sample per pass.
fn spawn(d: &Dir, resume: bool) -> Child {
    let mut args = vec![
        "render",
        "s.toml",
        "-o",
        "out.exr",
        "--threads",
        "2",
        "--checkpoint",
        "0s",
        "--pass-spp",
        "1",
    ];
    if resume {
        args.push("--resume");
    }
    Command::new(env!("CARGO_BIN_EXE_metarender"))
        .current_dir(d.path(""))
        .args(args)
        .stderr(Stdio::piped())
        .spawn()
        .expect("run metarender")
}

/// The inode of `path`, if it exists: each checkpoint is a new file renamed into place.
fn inode(path: &Path) -> Option<u64> {
    use std::os::unix::fs::MetadataExt;
    std::fs::metadata(path).ok().map(|m| m.ino())
}

/// Waits until `child` writes a checkpoint `path` other than `old` (or exits); whether it did.
fn wait_for(path: &Path, old: Option<u64>, child: &mut Child) -> bool {
    let start = Instant::now();
    while start.elapsed() < Duration::from_secs(60) {
        if inode(path).is_some_and(|i| Some(i) != old) {
            return true;
        }
        if child.try_wait().unwrap().is_some() {
            return false;
        }
        std::thread::sleep(Duration::from_micros(300));
    }
    false
}

/// Kills renders of the scene at seeded random moments — SIGKILL once a checkpoint is on disk,
/// SIGTERM at any moment after it (mid-pass) — resumes each until it finishes, and asserts
/// the pair equals the uninterrupted render's, byte for byte. Some runs of each kind must
/// have been interrupted before the end.
fn kill_and_resume(integrator: &str, spp: u32, seed: u64) {
    let d = Dir::new();
    scene(&d, integrator, spp);
    render_ok(&d, &[]);
    let reference = pair(&d);
    let ckpt = d.path("out.exr.checkpoint");
    let mut rng = Rng(seed);
    let (mut killed, mut termed) = (0, 0);
    for trial in 0..6 {
        std::fs::remove_file(d.path("out.exr")).unwrap();
        std::fs::remove_file(d.path("out.png")).unwrap();
        let mut resume = false;
        // Interrupt each run of the trial at a random moment until one finishes by itself.
        for attempt in 0.. {
            let mut child = spawn(&d, resume);
            if !wait_for(&ckpt, inode(&ckpt), &mut child) {
                // Finished before a new checkpoint was seen: only when resuming near the end.
                let status = child.wait().unwrap();
                assert!(status.success(), "trial {trial}: {status}");
                break;
            }
            let delay = (rng.next_f64() * 30.0) as u64;
            std::thread::sleep(Duration::from_millis(delay));
            let term = (trial + attempt) % 2 == 1;
            let pid = rustix::process::Pid::from_child(&child);
            let sig = if term {
                rustix::process::Signal::TERM
            } else {
                rustix::process::Signal::KILL
            };
            let _ = rustix::process::kill_process(pid, sig);
            let out = child.wait_with_output().unwrap();
            let stderr = String::from_utf8_lossy(&out.stderr);
            match out.status.code() {
                Some(0) => break,
                // SIGTERM: the pass under way ends, the checkpoint is written, exit 75.
                Some(75) => {
                    assert!(stderr.contains("interrupted by SIGTERM"), "{stderr}");
                    termed += 1;
                }
                None => killed += 1,
                other => panic!("trial {trial}: exit {other:?}: {stderr}"),
            }
            resume = true;
            assert!(attempt < 100, "no progress");
        }
        assert_eq!(pair(&d), reference, "{integrator} trial {trial}");
        assert!(!ckpt.exists(), "the checkpoint is removed at the end");
    }
    assert!(
        killed > 0 && termed > 0,
        "{integrator}: {killed} SIGKILLs, {termed} SIGTERMs landed mid-render"
    );
}

#[test]
fn path_resumes_to_the_same_bytes_after_kills() {
    kill_and_resume("path", 48, 1);
}

#[test]
fn sppm_resumes_to_the_same_bytes_after_kills() {
    kill_and_resume("sppm", 24, 2);
}

#[test]
fn the_pass_size_changes_no_byte() {
    let d = Dir::new();
    scene(&d, "path", 12);
    render_ok(&d, &["--pass-spp", "12"]);
    let one = pair(&d);
    for pass in ["1", "5"] {
        render_ok(&d, &["--pass-spp", pass]);
        assert_eq!(pair(&d), one, "--pass-spp {pass}");
    }
}

/// A checkpoint kept by a time limit: one pass of `--pass-spp 2`.
fn time_limited_checkpoint(d: &Dir) -> String {
    render_ok(
        d,
        &[
            "--time-limit",
            "0s",
            "--pass-spp",
            "2",
            "--checkpoint",
            "1h",
        ],
    )
}

#[test]
fn a_time_limit_renders_whole_passes_and_keeps_the_checkpoint() {
    let d = Dir::new();
    scene(&d, "path", 8);
    render_ok(&d, &[]);
    let full = pair(&d);
    let stderr = time_limited_checkpoint(&d);
    assert!(
        stderr.contains(
            "in 1 pass; the time limit 0s let 1 pass fit: the image is the mean of 2 of the 8"
        ),
        "{stderr}"
    );
    // The image is the mean of samples 0 and 1 (the library's render of those samples).
    let world = crate::common::world(&d.path("s.toml"));
    let mut control = metarender::integrator::accumulation::Control::all(&|_, _| {});
    control.samples = Some(0..2);
    control.pass_spp = Some(2);
    let (state, _, count) =
        metarender::integrator::render_passes(&world, 2, &mut control).expect("render");
    assert_eq!((count.passes, count.stop), (1, None));
    let want: Vec<f32> = state.film(0).pixels.iter().map(|p| p.x).collect();
    assert_eq!(exr_channel(&d.path("out.exr"), "R"), want);
    assert_ne!(pair(&d), full);
    // Resumed without a limit: the full render, byte for byte; then no checkpoint.
    let stderr = render_ok(&d, &["--resume", "--pass-spp", "2"]);
    assert!(stderr.contains("in 3 passes resumed at 2 spp"), "{stderr}");
    assert_eq!(pair(&d), full);
    assert!(!d.path("out.exr.checkpoint").exists());
    // A limit that all passes fit in changes nothing.
    let stderr = render_ok(&d, &["--time-limit", "1h", "--pass-spp", "2"]);
    assert!(stderr.contains("in 4 passes;"), "{stderr}");
    assert_eq!(pair(&d), full);
}

#[test]
fn checkpoints_of_other_settings_or_inputs_or_damaged_are_refused() {
    let d = Dir::new();
    scene(&d, "path", 8);
    time_limited_checkpoint(&d);
    let ckpt = d.path("out.exr.checkpoint");
    let run = |extra: &[&str]| {
        let mut args = vec!["render", "s.toml", "-o", "out.exr"];
        args.extend_from_slice(extra);
        metarender(&d.path(""), &args)
    };
    let name = "out.exr.checkpoint";
    // Not overwritten without --resume.
    assert_error(&run(&[]), &[name, "add --resume to go on from it"]);
    assert_error(
        &run(&["--resume", "--spp", "16"]),
        &[name, "cannot resume", "made with other settings"],
    );
    d.write("tri.obj", &tri(0.9));
    assert_error(
        &run(&["--resume"]),
        &[name, "the input tri.obj changed since it was written"],
    );
    d.write("tri.obj", &tri(1.0));
    let good = std::fs::read(&ckpt).unwrap();
    std::fs::write(&ckpt, &good[..good.len() / 2]).unwrap();
    assert_error(&run(&["--resume"]), &[&format!("{name}: truncated")]);
    let mut bad = good.clone();
    let k = bad.len() - 100;
    bad[k] ^= 4;
    std::fs::write(&ckpt, &bad).unwrap();
    assert_error(
        &run(&["--resume"]),
        &[&format!("{name}: damaged: the pixels' checksum differs")],
    );
    // The intact one still resumes.
    std::fs::write(&ckpt, &good).unwrap();
    render_ok(&d, &["--resume"]);
}

/// The largest |a − b| / max(|b|, `floor`) over two channels.
fn max_rel(a: &[f32], b: &[f32], floor: f32) -> f32 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs() / y.abs().max(floor))
        .fold(0.0, f32::max)
}

#[test]
fn merged_shares_equal_the_full_render() {
    let d = Dir::new();
    scene(&d, "path", 10);
    render_ok(&d, &[]);
    std::fs::rename(d.path("out.exr"), d.path("full.exr")).unwrap();
    std::fs::rename(d.path("out.png"), d.path("full.png")).unwrap();
    for i in 0..3 {
        let stderr = render_ok(&d, &["--passes", &format!("{i}/3")]);
        assert!(stderr.contains(&format!("wrote share {i}/3")), "{stderr}");
    }
    assert!(!d.path("out.exr").exists());
    let share = |i: u32| format!("out.exr.share-{i}-of-3");
    let merge = |shares: &[String]| {
        let mut args = vec!["merge".to_string()];
        args.extend_from_slice(shares);
        args.extend(["-o".into(), "merged.exr".into()]);
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        metarender(&d.path(""), &args)
    };
    // In any order.
    let out = merge(&[share(2), share(0), share(1)]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // Radiance: summed in f64, so equal to f32 rounding (at most 2^-23 relative, one ulp);
    // the AOVs are f32 sums of 10 terms, so 10 · 2^-24 relative.
    let (full, merged) = (d.path("full.exr"), d.path("merged.exr"));
    for (c, tol) in [
        ("R", 1.2e-7),
        ("G", 1.2e-7),
        ("B", 1.2e-7),
        ("albedo.R", 6e-7),
        ("Z", 6e-7),
    ] {
        let (a, b) = (exr_channel(&merged, c), exr_channel(&full, c));
        let err = max_rel(&a, &b, 1e-6);
        assert!(err <= tol, "{c}: {err}");
    }
    let png = |p: &str| std::fs::read(d.path(p)).unwrap();
    assert_eq!(png("merged.png").len(), png("full.png").len());
    // Refused: a gap, an overlap, another frame's share.
    assert_error(&merge(&[share(0), share(2)]), &["samples 3..6 are missing"]);
    render_ok(&d, &["--passes", "0/2"]);
    assert_error(
        &merge(&[share(0), share(1), share(2), "out.exr.share-0-of-2".into()]),
        &["overlap"],
    );
    render_ok(&d, &["--passes", "1/2", "--set", "render.seed=8"]);
    assert_error(
        &merge(&["out.exr.share-0-of-2".into(), "out.exr.share-1-of-2".into()]),
        &[
            "out.exr.share-1-of-2: not a share of the frame",
            "other settings",
        ],
    );
}

#[test]
fn sppm_refuses_passes() {
    let d = Dir::new();
    scene(&d, "sppm", 4);
    let out = metarender(&d.path(""), &["render", "s.toml", "--passes", "0/2"]);
    assert_error(&out, &["--passes cannot split an sppm render"]);
}
