//! Expanding a manifest into jobs: one per job, sweep combination and frame, numbered in that
//! order (a sweep's first key varies slowest; frames innermost, so consecutive jobs differ
//! least and reuse the most).

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use toml::Value;

use super::keyframe::Track;
use super::manifest::{JobSpec, Manifest, located};
use crate::scene::error::SceneError;
use crate::scene::overrides::Override;

/// The most jobs one manifest may expand to. Expansion is eager (the jobs are numbered, their
/// outputs checked against each other, and shards drawn from the list), so a typo such as
/// `end = 1000000000000` is refused here instead of filling memory.
pub const MAX_JOBS: u64 = 1_000_000;

/// The widest zero padding of an output placeholder: a file name has at most 255 bytes.
const MAX_WIDTH: usize = 64;

/// One render of an expanded batch.
#[derive(Debug, Clone, PartialEq)]
pub struct Job {
    /// Its place in the expanded batch, from 0 (what shards split).
    pub index: usize,
    /// The manifest job's name.
    pub name: String,
    /// The frame.
    pub frame: i64,
    /// The scene file.
    pub scene: PathBuf,
    /// The overrides: the command line's, the job's `set`, the sweep's, the keyed values.
    pub overrides: Vec<Override>,
    /// The EXR to write (the PNG goes beside it).
    pub output: PathBuf,
}

/// Expands `manifest` (read from `path`, text `text`), with `global` overrides first in every
/// job. Relative paths are relative to the manifest's directory.
///
/// # Errors
/// [`SceneError`] located in the manifest: a bad override, key or template, or two jobs that
/// would write the same output.
pub fn expand(
    path: &Path,
    text: &str,
    manifest: &Manifest,
    global: &[Override],
) -> Result<Vec<Job>, SceneError> {
    let dir = path.parent().unwrap_or(Path::new(""));
    let err = |span, m: String| located(path, text, Some(span), m);
    let mut jobs: Vec<Job> = Vec::new();
    let mut outputs: HashMap<PathBuf, String> = HashMap::new();
    let mut names: HashMap<&str, ()> = HashMap::new();
    for spec in &manifest.jobs {
        let name = spec.name.get_ref();
        if names.insert(name, ()).is_some() {
            return Err(err(
                spec.name.span(),
                format!("a second job named {name:?}"),
            ));
        }
        let mut fixed = global.to_vec();
        for s in &spec.set {
            let o = Override::parse(s.get_ref()).map_err(|e| err(s.span(), e.message))?;
            fixed.push(Override {
                origin: format!("job {name:?} set {}", s.get_ref()),
                ..o
            });
        }
        let (start, end) = spec
            .frames
            .as_ref()
            .map_or((0, 0), |f| (f.start, *f.end.get_ref()));
        if end < start {
            let span = spec.frames.as_ref().map_or(0..0, |f| f.end.span());
            return Err(err(
                span,
                format!("frames: end {end} is before start {start}"),
            ));
        }
        let tracks = tracks(spec).map_err(|(span, m)| err(span, m))?;
        let combos = sweep(spec).map_err(|(span, m)| err(span, m))?;
        let frames = end.abs_diff(start).saturating_add(1);
        let renders = (combos.len() as u64).saturating_mul(frames);
        if renders.saturating_add(jobs.len() as u64) > MAX_JOBS {
            let span = spec.frames.as_ref().map_or(0..0, |f| f.end.span());
            return Err(err(
                span,
                format!(
                    "job {name:?} expands to {renders} renders ({frames} frames × {} sweep \
                     combinations), more than the {MAX_JOBS} a manifest may hold; split it",
                    combos.len()
                ),
            ));
        }
        for combo in combos {
            for frame in start..=end {
                let mut overrides = fixed.clone();
                for (key, value) in &combo {
                    let origin = format!("job {name:?} sweep {key}={value}");
                    overrides.push(Override::new(key, value, origin).map_err(|e| {
                        err(spec.sweep.as_ref().map_or(0..0, |s| s.span()), e.message)
                    })?);
                }
                let interpolation = spec.frames.as_ref().map(|f| f.interpolation);
                for (key, (track, span)) in &tracks {
                    let value = track.at(frame as f64, interpolation.unwrap_or_default());
                    let origin = format!("job {name:?} frame {frame} {key}={value}");
                    overrides.push(
                        Override::new(key, &value, origin)
                            .map_err(|e| err(span.clone(), e.message))?,
                    );
                }
                let index = jobs.len();
                let output = fill(spec, name, frame, index, &combo)
                    .map_err(|m| err(spec.output.span(), m))?;
                let output = dir.join(output);
                let label = format!(
                    "job {name:?} frame {frame}{}",
                    combo
                        .iter()
                        .map(|(k, v)| format!(" {k}={v}"))
                        .collect::<String>()
                );
                if let Some(other) = outputs.insert(alias_key(&output), label.clone()) {
                    return Err(err(
                        spec.output.span(),
                        format!(
                            "{label} and {other} both write {}: put {{frame}} or the sweep's keys in the template",
                            output.display()
                        ),
                    ));
                }
                jobs.push(Job {
                    index,
                    name: name.clone(),
                    frame,
                    scene: dir.join(&spec.scene),
                    overrides,
                    output,
                });
            }
        }
    }
    Ok(jobs)
}

/// What two outputs share when they are one pair on disk: the path with `.` and `..` resolved
/// as written (`out/b/../a/x.exr` is `out/a/x.exr`) and without the extension (`x.exr` and
/// `x.EXR` both write `x.png`).
fn alias_key(output: &Path) -> PathBuf {
    use std::path::Component;
    let mut key = PathBuf::new();
    for part in output.with_extension("").components() {
        match part {
            Component::CurDir => {}
            Component::ParentDir
                if matches!(key.components().next_back(), Some(Component::Normal(_))) =>
            {
                key.pop();
            }
            other => key.push(other),
        }
    }
    key
}

/// A keyed value's track and the span of its first key.
type Keyed = (Track, std::ops::Range<usize>);

/// A problem at a span of the manifest.
type Located = (std::ops::Range<usize>, String);

/// One sweep combination: (key, value) pairs.
type Combo = Vec<(String, Value)>;

/// The job's keyed values by key, in the order they first appear.
fn tracks(spec: &JobSpec) -> Result<Vec<(String, Keyed)>, Located> {
    let mut out: Vec<(String, Keyed)> = Vec::new();
    let Some(frames) = &spec.frames else {
        return Ok(out);
    };
    for key in &frames.keys {
        let span = key.span();
        let frame = match key.get_ref().get("frame") {
            Some(Value::Integer(f)) => *f as f64,
            Some(Value::Float(f)) => *f,
            _ => return Err((span, "a key needs a `frame` number".into())),
        };
        for (k, v) in key.get_ref().iter().filter(|(k, _)| *k != "frame") {
            let at = match out.iter().position(|(name, _)| name == k) {
                Some(i) => i,
                None => {
                    out.push((k.clone(), (Track::default(), span.clone())));
                    out.len() - 1
                }
            };
            out[at]
                .1
                .0
                .push(frame, v.clone())
                .map_err(|m| (span.clone(), format!("{k}: {m}")))?;
        }
    }
    Ok(out)
}

/// Every combination of the sweep's values, the first key varying slowest (one empty
/// combination without a sweep).
fn sweep(spec: &JobSpec) -> Result<Vec<Combo>, Located> {
    let mut combos: Vec<Combo> = vec![Vec::new()];
    let Some(sweep) = &spec.sweep else {
        return Ok(combos);
    };
    for (key, values) in sweep.get_ref() {
        let values = match values {
            Value::Array(a) if !a.is_empty() => a,
            _ => {
                return Err((
                    sweep.span(),
                    format!("sweep: {key} needs a non-empty list of values"),
                ));
            }
        };
        if (combos.len() as u64).saturating_mul(values.len() as u64) > MAX_JOBS {
            return Err((
                sweep.span(),
                format!("sweep: more than the {MAX_JOBS} combinations a manifest may hold"),
            ));
        }
        combos = combos
            .into_iter()
            .flat_map(|c| {
                values.iter().map(move |v| {
                    let mut c = c.clone();
                    c.push((key.clone(), v.clone()));
                    c
                })
            })
            .collect();
    }
    Ok(combos)
}

/// The output template filled in.
fn fill(
    spec: &JobSpec,
    name: &str,
    frame: i64,
    index: usize,
    combo: &[(String, Value)],
) -> Result<String, String> {
    let template = spec.output.get_ref();
    let mut out = String::new();
    let mut rest = template.as_str();
    while let Some(open) = rest.find('{') {
        out.push_str(&rest[..open]);
        let Some(close) = rest[open..].find('}') else {
            return Err(format!("output: unclosed {{ in {template:?}"));
        };
        let field = &rest[open + 1..open + close];
        let (key, width) = match field.split_once(':') {
            Some((k, w)) => {
                let w = w
                    .parse::<usize>()
                    .ok()
                    .filter(|&w| w <= MAX_WIDTH)
                    .ok_or_else(|| {
                        format!(
                            "output: {{{field}}}: the width must be a number from 0 to \
                             {MAX_WIDTH}, such as 04"
                        )
                    })?;
                (k, w)
            }
            None => (field, 0),
        };
        let text = match key {
            "job" => name.to_owned(),
            "frame" => frame.to_string(),
            "index" => index.to_string(),
            k => match combo.iter().find(|(c, _)| c == k) {
                Some((_, Value::String(s))) => s.clone(),
                Some((_, v)) => v.to_string().replace(['[', ']', ' '], "").replace(',', "_"),
                None => {
                    return Err(format!(
                        "output: unknown placeholder {{{k}}} (known: job, frame, index{})",
                        combo
                            .iter()
                            .map(|(c, _)| format!(", {c}"))
                            .collect::<String>()
                    ));
                }
            },
        };
        if text.contains('/') {
            return Err(format!("output: {{{key}}} is {text:?}, which has a /"));
        }
        out.push_str(&zero_padded(&text, width));
        rest = &rest[open + close + 1..];
    }
    out.push_str(rest);
    Ok(out)
}

/// `text` padded with zeros to `width` characters, after its sign as `{:04}` pads a number
/// (`-3` is `-003`, not `00-3`).
fn zero_padded(text: &str, width: usize) -> String {
    match text.strip_prefix('-') {
        Some(digits) if digits.starts_with(|c: char| c.is_ascii_digit()) => {
            format!("-{digits:0>w$}", w = width.saturating_sub(1))
        }
        _ => format!("{text:0>width$}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The jobs of manifest `text`, or its error as text.
    fn jobs(text: &str) -> Result<Vec<Job>, String> {
        let path = Path::new("/m/anim.toml");
        let manifest: Manifest = toml::from_str(text).map_err(|e| e.to_string())?;
        expand(path, text, &manifest, &[]).map_err(|e| e.to_string())
    }

    fn job(output: &str, frames: &str) -> String {
        format!("[[job]]\nname = \"a\"\nscene = \"s.toml\"\noutput = \"{output}\"\n{frames}")
    }

    #[test]
    fn templates_pad_within_bounds_and_refuse_wider() {
        let ok = jobs(&job("{frame:64}.exr", "")).unwrap();
        assert_eq!(
            ok[0].output,
            Path::new(&format!("/m/{}0.exr", "0".repeat(63)))
        );
        for wide in [
            "{frame:65}",
            "{frame:99999}",
            "{frame:99999999999999999999}",
        ] {
            let e = jobs(&job(&format!("{wide}.exr"), "")).unwrap_err();
            assert!(
                e.contains("anim.toml:4:") && e.contains("from 0 to 64"),
                "{e}"
            );
        }
    }

    #[test]
    fn outputs_that_are_one_pair_on_disk_are_refused() {
        let two = |a: &str, b: &str| {
            format!(
                "{}{}",
                job(a, ""),
                job(b, "").replace("name = \"a\"", "name = \"b\"")
            )
        };
        for (a, b) in [
            ("x.exr", "x.EXR"),
            ("out/a/x.exr", "out/b/../a/x.exr"),
            ("./x.exr", "x.exr"),
        ] {
            let e = jobs(&two(a, b)).unwrap_err();
            assert!(e.contains("both write"), "{a} {b}: {e}");
        }
        assert_eq!(jobs(&two("out/a/x.exr", "out/b/x.exr")).unwrap().len(), 2);
    }

    #[test]
    fn huge_frame_ranges_and_sweeps_are_refused_before_expansion() {
        let frames = |end: &str| format!("[job.frames]\nstart = 0\nend = {end}\n");
        assert_eq!(
            jobs(&job("{frame}.exr", &frames("999999"))).unwrap().len(),
            1_000_000
        );
        for end in ["1000000", "1000000000000", "9223372036854775807"] {
            let e = jobs(&job("{frame}.exr", &frames(end))).unwrap_err();
            assert!(
                e.contains("anim.toml:7:") && e.contains("more than the 1000000"),
                "{e}"
            );
        }
        // 1,001 × 1,001 combinations: one past the bound would be 1,000,001 renders.
        let values = format!(
            "[{}]",
            (1..=1001)
                .map(|i| i.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        );
        let sweep = format!("[job.sweep]\n\"render.spp\" = {values}\n\"render.seed\" = {values}\n");
        let e = jobs(&job("{frame}_{render.spp}_{render.seed}.exr", &sweep)).unwrap_err();
        assert!(e.contains("more than the 1000000 combinations"), "{e}");
    }

    /// (name, frame, output, overrides as `KEY=VALUE`) of each job, in order.
    fn summary(jobs: &[Job]) -> Vec<(String, i64, String, Vec<String>)> {
        jobs.iter()
            .enumerate()
            .map(|(i, j)| {
                assert_eq!(j.index, i);
                (
                    j.name.clone(),
                    j.frame,
                    j.output.display().to_string(),
                    j.overrides
                        .iter()
                        .map(|o| format!("{}={}", o.key(), o.value))
                        .collect(),
                )
            })
            .collect()
    }

    #[test]
    fn jobs_are_numbered_by_job_then_sweep_then_frame_with_overrides_in_order() {
        let text = "[[job]]\nname = \"a\"\nscene = \"s.toml\"\n\
            output = \"out/{job}-{objects.b.radius}-{render.integrator}-{frame:03}-{index}.exr\"\n\
            set = [\"render.spp=4\"]\n\
            [job.frames]\nstart = -1\nend = 0\n\
            keys = [{ frame = -1, \"camera.fov\" = 30 }, { frame = 0, \"camera.fov\" = 40 }]\n\
            [job.sweep]\n\"objects.b.radius\" = [1.5, 2.0]\n\"render.integrator\" = [\"path\", \"direct\"]\n\
            [[job]]\nname = \"b\"\nscene = \"../t.toml\"\noutput = \"{job}.exr\"\n";
        let manifest: Manifest = toml::from_str(text).unwrap();
        let global = [Override::parse("render.width=8").unwrap()];
        let jobs = expand(Path::new("/m/anim.toml"), text, &manifest, &global).unwrap();
        let got = summary(&jobs);
        // The first sweep key varies slowest, frames fastest; a frame's output is padded
        // after its sign; --set first, then the job's set, the sweep's values, the keys.
        let mut want = Vec::new();
        let mut index = 0;
        for radius in ["1.5", "2.0"] {
            for integrator in ["path", "direct"] {
                for (frame, fov) in [(-1, 30), (0, 40)] {
                    want.push((
                        "a".to_string(),
                        frame,
                        format!("/m/out/a-{radius}-{integrator}-{frame:03}-{index}.exr"),
                        vec![
                            "render.width=8".to_string(),
                            "render.spp=4".to_string(),
                            format!("objects.b.radius={radius}"),
                            format!("render.integrator=\"{integrator}\""),
                            format!("camera.fov={fov}"),
                        ],
                    ));
                    index += 1;
                }
            }
        }
        want.push((
            "b".to_string(),
            0,
            "/m/b.exr".to_string(),
            vec!["render.width=8".to_string()],
        ));
        assert_eq!(got, want);
        assert_eq!(jobs[0].output, Path::new("/m/out/a-1.5-path--01-0.exr"));
        assert_eq!(jobs[8].scene, Path::new("/m/../t.toml"));
        // Where each override came from, as messages name it.
        let origins: Vec<&str> = jobs[0]
            .overrides
            .iter()
            .map(|o| o.origin.as_str())
            .collect();
        assert_eq!(
            origins,
            [
                "--set render.width=8",
                "job \"a\" set render.spp=4",
                "job \"a\" sweep objects.b.radius=1.5",
                "job \"a\" sweep render.integrator=\"path\"",
                "job \"a\" frame -1 camera.fov=30",
            ]
        );
    }

    #[test]
    fn keyed_values_are_interpolated_and_held_outside_the_keys() {
        let frames = "[job.frames]\nstart = 0\nend = 6\n\
            keys = [{ frame = 2, \"camera.fov\" = 20.0, \"render.spp\" = 2 }, \
            { frame = 4, \"camera.fov\" = 40.0, \"render.spp\" = 5 }]\n";
        let got = jobs(&job("{frame}.exr", frames)).unwrap();
        let values: Vec<Vec<String>> = got
            .iter()
            .map(|j| j.overrides.iter().map(|o| o.value.clone()).collect())
            .collect();
        // Linear (the default) between frames 2 and 4; held before and after; an integer
        // track stays integer (3.5 rounds to 4 or stays 3: either is an integer).
        let fov: Vec<f64> = values.iter().map(|v| v[0].parse().unwrap()).collect();
        assert_eq!(fov, [20.0, 20.0, 20.0, 30.0, 40.0, 40.0, 40.0]);
        let spp: Vec<&str> = values.iter().map(|v| v[1].as_str()).collect();
        assert_eq!(&spp[..3], ["2", "2", "2"]);
        assert_eq!(&spp[4..], ["5", "5", "5"]);
        assert!(spp[3].parse::<i64>().is_ok(), "{}", spp[3]);
    }

    #[test]
    fn manifest_errors_are_located_at_their_line() {
        let two_named_a = format!("{}{}", job("a.exr", ""), job("b.exr", ""));
        let cases = [
            (two_named_a, "anim.toml:6:8: a second job named \"a\""),
            (
                job("{frame}.exr", "[job.frames]\nstart = 3\nend = 1\n"),
                "anim.toml:7:7: frames: end 1 is before start 3",
            ),
            (
                job("{frme}.exr", ""),
                "anim.toml:4:10: output: unknown placeholder {frme} (known: job, frame, index)",
            ),
            (
                job("{frame.exr", ""),
                "anim.toml:4:10: output: unclosed { in \"{frame.exr\"",
            ),
            (
                job("{job}.exr", "set = [\"render.spp\"]\n"),
                "anim.toml:5:8: expected KEY=VALUE, e.g. render.spp=64",
            ),
            (
                job("{job}.exr", "[job.sweep]\n\"render.spp\" = []\n"),
                "anim.toml:5:1: sweep: render.spp needs a non-empty list of values",
            ),
            (
                job(
                    "{job}.exr",
                    "[job.frames]\nend = 2\nkeys = [{ \"camera.fov\" = 3 }]\n",
                ),
                "anim.toml:7:9: a key needs a `frame` number",
            ),
            (
                job("{job}.exr", "[job.frames]\nend = 2\n"),
                "anim.toml:4:10: job \"a\" frame 1 and job \"a\" frame 0 both write /m/a.exr",
            ),
        ];
        for (text, want) in cases {
            let e = jobs(&text).unwrap_err();
            assert!(
                e.starts_with(&format!("/m/{want}")),
                "{text}\n{e}\nwant {want}"
            );
        }
    }

    #[test]
    fn sweep_values_fill_the_template_without_brackets_or_slashes() {
        let sweep = "[job.sweep]\n\"camera.eye\" = [[1, 2, 3]]\n\"objects.b.file\" = [\"x.obj\"]\n";
        let got = jobs(&job("{camera.eye}-{objects.b.file}-{frame:3}.exr", sweep)).unwrap();
        assert_eq!(got[0].output, Path::new("/m/1_2_3-x.obj-000.exr"));
        let sweep = "[job.sweep]\n\"objects.b.file\" = [\"d/x.obj\"]\n";
        let e = jobs(&job("{objects.b.file}.exr", sweep)).unwrap_err();
        assert!(
            e.ends_with("output: {objects.b.file} is \"d/x.obj\", which has a /"),
            "{e}"
        );
        assert_eq!(zero_padded("-3", 4), "-003");
        assert_eq!(zero_padded("44.0", 6), "0044.0");
        assert_eq!(zero_padded("-x", 4), "00-x");
        assert_eq!(zero_padded("12345", 3), "12345");
    }
}
