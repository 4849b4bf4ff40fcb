//! `batch` at its job bound (issue 21, class 17): a manifest's expansion holds a few bytes per
//! job, not a copy of each job's overrides, and `--dry-run` reads and parses each scene file
//! once, not once per job.

use std::io::Read;
use std::process::{Command, Stdio};
use std::time::Duration;

use crate::common::Dir;

/// Jobs in the manifest below, and the bytes of the `set` entry each of them carries.
const JOBS: usize = 200_000;
const SET_BYTES: usize = 1000;

/// The bound on the dry run's peak resident memory: the process itself (about 20 MB) and
/// 128 bytes per job. Each job holding its own overrides needs twice `SET_BYTES` per job
/// (the value and the origin naming it), 400 MB here.
const PEAK_BYTES: u64 = (40 << 20) + 128 * JOBS as u64;

/// The peak resident memory (`VmHWM`) of process `pid` so far, in bytes, while it runs.
fn peak_rss(pid: u32) -> Option<u64> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb << 10)
}

/// A manifest of `JOBS` frames of a moving camera, each with a `set` entry of `SET_BYTES`
/// bytes, on `s.toml`; and a second job on the same scene whose override names no object.
fn manifest() -> String {
    let note = "n".repeat(SET_BYTES);
    format!(
        "[[job]]\nname = \"a\"\nscene = \"s.toml\"\noutput = \"out/{{frame:06}}.exr\"\n\
         set = [\"render.spp=1\", \"objects.ball.note=\\\"{note}\\\"\"]\n\
         [job.frames]\nstart = 0\nend = {}\n\
         keys = [{{ frame = 0, \"camera.fov\" = 30.0 }}, {{ frame = {}, \"camera.fov\" = 50.0 }}]\n\
         [[job]]\nname = \"b\"\nscene = \"s.toml\"\noutput = \"out/b{{frame}}.exr\"\n\
         set = [\"objects.nosuch.radius=1\"]\n\
         [job.frames]\nstart = 0\nend = 99\n",
        JOBS - 101,
        JOBS - 101
    )
}

/// A dry run over 200,000 jobs (one shard of a hundred listed) stays below [`PEAK_BYTES`]
/// (polled from `/proc`; the child is killed once past it), lists its shard's jobs with
/// each job's overrides checked, and parses the one scene file once.
#[test]
fn a_dry_run_of_200k_jobs_holds_a_few_bytes_per_job_and_parses_the_scene_once() {
    let dir = Dir::new();
    dir.write(
        "s.toml",
        "[render]\nwidth = 8\nheight = 6\nspp = 1\n[camera]\neye = [0, 0, 3]\n\
         look_at = [0, 0, 0]\n[[objects]]\ntype = \"sphere\"\nname = \"ball\"\n\
         center = [0, 0, 0]\nradius = 0.5\n",
    );
    dir.write("m.toml", &manifest());
    let mut child = Command::new(env!("CARGO_BIN_EXE_metarender"))
        .current_dir(dir.path(""))
        .args(["batch", "m.toml", "--dry-run", "--shard", "7/100"])
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run metarender");
    let drain = |mut r: Box<dyn Read + Send>| {
        std::thread::spawn(move || {
            let mut s = String::new();
            let _ = r.read_to_string(&mut s);
            s
        })
    };
    let stdout = drain(Box::new(child.stdout.take().expect("stdout")));
    let stderr = drain(Box::new(child.stderr.take().expect("stderr")));
    // VmHWM only rises: the last reading before the exit is the peak but for the last
    // moments.
    let mut peak = 0;
    while child.try_wait().expect("wait").is_none() {
        peak = peak.max(peak_rss(child.id()).unwrap_or(0));
        if peak > PEAK_BYTES {
            let _ = child.kill();
            break;
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    let status = child.wait().expect("wait");
    let (stdout, stderr) = (
        stdout.join().expect("stdout"),
        stderr.join().expect("stderr"),
    );
    assert!(
        peak <= PEAK_BYTES,
        "the dry run of {JOBS} jobs reached {} MB resident, more than {} MB",
        peak >> 20,
        PEAK_BYTES >> 20
    );
    assert!(peak > 0, "VmHWM was never read");
    assert!(status.success(), "{status:?}\n{stderr}");
    // Shard 7/100: the jobs whose index is 7 modulo 100, in order.
    let lines: Vec<Vec<&str>> = stdout.lines().map(|l| l.split('\t').collect()).collect();
    assert_eq!(lines.len(), JOBS / 100);
    for (k, line) in lines.iter().enumerate() {
        let index = 7 + 100 * k;
        assert_eq!(line[0], index.to_string());
        if index < JOBS - 100 {
            let fov = 30.0 + 20.0 * index as f64 / (JOBS - 101) as f64;
            assert_eq!(
                &line[1..5],
                [
                    "a",
                    &index.to_string(),
                    &format!("out/{index:06}.exr"),
                    "todo"
                ]
            );
            let got: f64 = line[7]
                .strip_prefix("camera.fov=")
                .expect("the keyed fov")
                .parse()
                .unwrap();
            assert!((got - fov).abs() < 1e-9, "{got} {fov}");
        } else {
            // The second job's override is checked against the scene, job by job.
            assert_eq!(line[1], "b");
            assert!(
                line[4].starts_with("error: ") && line[4].contains("no object named \"nosuch\""),
                "{}",
                line[4]
            );
        }
    }
    assert!(
        stderr.trim_end().ends_with(&format!(
            "batch: {} of {JOBS} jobs in shard 7/100 (scene files parsed: 1)",
            JOBS / 100
        )),
        "{stderr}"
    );
}
