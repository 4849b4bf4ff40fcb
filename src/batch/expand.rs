//! Expanding a manifest into jobs: one per job, sweep combination and frame, numbered in that
//! order (a sweep's first key varies slowest; frames innermost, so consecutive jobs differ
//! least and reuse the most).
//!
//! The expansion is lazy: an [`Expansion`] keeps, per manifest job, what its renders share (the
//! overrides of `--set` and `set`, each sweep value's override, the keyed tracks, the output
//! template read once), and makes a [`Job`] from its index when asked. Its memory is the
//! manifest's plus [`Outputs`]' few bytes per job, however many bytes of overrides each job
//! carries: a million frames of a job with 10 KB of `set` entries used to hold a copy of them
//! per frame (2.25 GB for 100,000 frames).

use std::collections::HashMap;
use std::hash::BuildHasher;
use std::path::{Path, PathBuf};

use toml::Value;

use super::keyframe::{Interpolation, Track};
use super::manifest::{JobSpec, Manifest, located};
use super::shard::Shard;
use crate::scene::error::SceneError;
use crate::scene::overrides::Override;

/// The most jobs one manifest may expand to. Every job's output is made once when the
/// manifest is expanded (to check that no two alias), so a typo such as `end = 1000000000000`
/// is refused here instead of running for hours.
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

/// A manifest's jobs, made one at a time from their index ([`Expansion::job`]).
#[derive(Debug, Clone)]
pub struct Expansion {
    /// The manifest's jobs, by the index of their first render.
    specs: Vec<Spec>,
    /// How many renders in all.
    count: usize,
}

/// What the renders of one manifest job share.
#[derive(Debug, Clone)]
struct Spec {
    /// The index of its first render.
    first: usize,
    name: String,
    scene: PathBuf,
    /// `--set`, then the job's `set`.
    fixed: Vec<Override>,
    /// The sweep's keys in order, each with its values.
    sweep: Vec<Swept>,
    /// The keyed values, in the order their keys first appear.
    tracks: Vec<Keyed>,
    interpolation: Interpolation,
    start: i64,
    /// Frames per sweep combination.
    frames: usize,
    /// The manifest's directory, which relative outputs are in.
    dir: PathBuf,
    /// The output template, read.
    template: Vec<Piece>,
}

/// A sweep's key and its values.
#[derive(Debug, Clone)]
struct Swept {
    key: String,
    values: Vec<SweptValue>,
}

/// One value of a sweep key.
#[derive(Debug, Clone)]
struct SweptValue {
    /// As TOML, for labels.
    shown: String,
    /// As the output template writes it.
    text: String,
    /// Its override.
    set: Override,
}

/// A keyed value: its key, split as an override's, and its track.
#[derive(Debug, Clone)]
struct Keyed {
    key: String,
    parts: Vec<String>,
    track: Track,
}

/// A piece of an output template.
#[derive(Debug, Clone)]
enum Piece {
    /// Text as written.
    Text(String),
    /// `{job}`, padded to this width.
    Job(usize),
    /// `{frame}`, padded to this width.
    Frame(usize),
    /// `{index}`, padded to this width.
    Index(usize),
    /// A sweep key, by its place in [`Spec::sweep`], padded to the width.
    Sweep(usize, usize),
}

/// Expands `manifest` (read from `path`, text `text`), with `global` overrides first in every
/// job. Relative paths are relative to the manifest's directory. Every job's output is made
/// here once, so [`Expansion::job`] cannot fail.
///
/// # Errors
/// [`SceneError`] located in the manifest: a bad override, key or template, or two jobs that
/// would write the same output.
pub fn expand(
    path: &Path,
    text: &str,
    manifest: &Manifest,
    global: &[Override],
) -> Result<Expansion, SceneError> {
    let dir = path.parent().unwrap_or(Path::new(""));
    let err = |span, m: String| located(path, text, Some(span), m);
    let mut expansion = Expansion {
        specs: Vec::with_capacity(manifest.jobs.len()),
        count: 0,
    };
    let mut outputs = Outputs::default();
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
        let (sweep, combos) = sweep(spec).map_err(|(span, m)| err(span, m))?;
        let frames = end.abs_diff(start).saturating_add(1);
        let renders = combos.saturating_mul(frames);
        if renders.saturating_add(expansion.count as u64) > MAX_JOBS {
            let span = spec.frames.as_ref().map_or(0..0, |f| f.end.span());
            return Err(err(
                span,
                format!(
                    "job {name:?} expands to {renders} renders ({frames} frames × {combos} sweep \
                     combinations), more than the {MAX_JOBS} a manifest may hold; split it"
                ),
            ));
        }
        let template = template(spec, &sweep).map_err(|m| err(spec.output.span(), m))?;
        // Within the bound, so these fit.
        let (first, renders) = (expansion.count, renders as usize);
        expansion.specs.push(Spec {
            first,
            name: name.clone(),
            scene: dir.join(&spec.scene),
            fixed,
            sweep,
            tracks,
            interpolation: spec
                .frames
                .as_ref()
                .map(|f| f.interpolation)
                .unwrap_or_default(),
            start,
            frames: frames as usize,
            dir: dir.to_owned(),
            template,
        });
        expansion.count += renders;
        outputs.reserve(renders);
        for index in first..first + renders {
            let output = expansion.output(index);
            let key = alias_key(&output);
            let hash = outputs.hash(&key);
            let earlier = outputs.insert(hash, index, |i| alias_key(&expansion.output(i)) == key);
            if let Some(other) = earlier {
                return Err(err(
                    spec.output.span(),
                    format!(
                        "{} and {} both write {}: put {{frame}} or the sweep's keys in the template",
                        expansion.label(index),
                        expansion.label(other),
                        output.display()
                    ),
                ));
            }
        }
    }
    Ok(expansion)
}

impl Expansion {
    /// How many jobs.
    pub fn count(&self) -> usize {
        self.count
    }

    /// The job with index `index` (`None` past the last).
    pub fn job(&self, index: usize) -> Option<Job> {
        let (spec, combo, frame) = self.place(index)?;
        let mut overrides = spec.fixed.clone();
        overrides.extend(
            spec.sweep
                .iter()
                .zip(spec.digits(combo))
                .map(|(s, d)| s.values[d].set.clone()),
        );
        overrides.extend(spec.tracks.iter().map(|k| {
            let value = k.track.at(frame as f64, spec.interpolation);
            Override {
                key: k.parts.clone(),
                value: value.to_string(),
                origin: format!("job {:?} frame {frame} {}={value}", spec.name, k.key),
            }
        }));
        Some(Job {
            index,
            name: spec.name.clone(),
            frame,
            scene: spec.scene.clone(),
            overrides,
            output: spec.output(index, combo, frame),
        })
    }

    /// The jobs of `shard`, in order.
    pub fn shard(&self, shard: Shard) -> impl Iterator<Item = Job> + '_ {
        (shard.index..self.count)
            .step_by(shard.count)
            .filter_map(|i| self.job(i))
    }

    /// Every job's output (the EXR), in order, without making the jobs.
    pub fn outputs(&self) -> impl Iterator<Item = PathBuf> + '_ {
        (0..self.count).map(|i| self.output(i))
    }

    /// The scene files, each once, in the order the manifest first names them.
    pub fn scenes(&self) -> Vec<&Path> {
        let mut scenes: Vec<&Path> = Vec::new();
        for s in &self.specs {
            if !scenes.contains(&s.scene.as_path()) {
                scenes.push(&s.scene);
            }
        }
        scenes
    }

    /// The manifest job, sweep combination and frame of job `index`.
    fn place(&self, index: usize) -> Option<(&Spec, usize, i64)> {
        if index >= self.count {
            return None;
        }
        let spec = &self.specs[self.specs.partition_point(|s| s.first <= index) - 1];
        let local = index - spec.first;
        let frame = spec.start + (local % spec.frames) as i64;
        Some((spec, local / spec.frames, frame))
    }

    /// Job `index`'s output (an empty path past the last job).
    fn output(&self, index: usize) -> PathBuf {
        self.place(index)
            .map(|(spec, combo, frame)| spec.output(index, combo, frame))
            .unwrap_or_default()
    }

    /// How messages name job `index`: `job "a" frame 3 objects.b.radius=1.5`.
    fn label(&self, index: usize) -> String {
        let Some((spec, combo, frame)) = self.place(index) else {
            return String::new();
        };
        let swept: String = spec
            .sweep
            .iter()
            .zip(spec.digits(combo))
            .map(|(s, d)| format!(" {}={}", s.key, s.values[d].shown))
            .collect();
        format!("job {:?} frame {frame}{swept}", spec.name)
    }
}

impl Spec {
    /// The value index of each sweep key in combination `combo` (the first key varies
    /// slowest).
    fn digits(&self, mut combo: usize) -> Vec<usize> {
        let mut digits = vec![0; self.sweep.len()];
        for (d, s) in digits.iter_mut().zip(&self.sweep).rev() {
            *d = combo % s.values.len();
            combo /= s.values.len();
        }
        digits
    }

    /// The output of job `index`, combination `combo`, frame `frame`: the template filled in.
    fn output(&self, index: usize, combo: usize, frame: i64) -> PathBuf {
        let digits = self.digits(combo);
        let mut out = String::new();
        for piece in &self.template {
            let (text, width) = match piece {
                Piece::Text(t) => {
                    out.push_str(t);
                    continue;
                }
                Piece::Job(w) => (self.name.clone(), *w),
                Piece::Frame(w) => (frame.to_string(), *w),
                Piece::Index(w) => (index.to_string(), *w),
                Piece::Sweep(k, w) => (self.sweep[*k].values[digits[*k]].text.clone(), *w),
            };
            out.push_str(&zero_padded(&text, width));
        }
        self.dir.join(out)
    }
}

/// The outputs met so far, by the hash of their [`alias_key`]: the job that first wrote each.
/// A few bytes per job, where a map of paths would hold each job's path (and its label).
#[derive(Debug, Default)]
struct Outputs {
    hasher: std::hash::RandomState,
    /// The first job met with each hash.
    first: HashMap<u64, usize>,
    /// Later jobs whose hash an output that is not theirs has (rare: 64-bit collisions).
    more: Vec<(u64, usize)>,
}

impl Outputs {
    /// Room for `n` more jobs.
    fn reserve(&mut self, n: usize) {
        self.first.reserve(n);
    }

    /// The hash of alias key `key`.
    fn hash(&self, key: &Path) -> u64 {
        self.hasher.hash_one(key)
    }

    /// Records job `index`, whose alias key has hash `hash`; returns the earlier job with the
    /// same key, which `same` recognises from its index.
    fn insert(&mut self, hash: u64, index: usize, same: impl Fn(usize) -> bool) -> Option<usize> {
        let first = *self.first.entry(hash).or_insert(index);
        if first == index {
            return None;
        }
        let mut earlier = std::iter::once(first).chain(
            self.more
                .iter()
                .filter(|(h, _)| *h == hash)
                .map(|(_, i)| *i),
        );
        let found = earlier.find(|&i| same(i));
        if found.is_none() {
            self.more.push((hash, index));
        }
        found
    }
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

/// A problem at a span of the manifest.
type Located = (std::ops::Range<usize>, String);

/// The job's keyed values by key, in the order they first appear.
fn tracks(spec: &JobSpec) -> Result<Vec<Keyed>, Located> {
    let mut out: Vec<(String, (Track, std::ops::Range<usize>))> = Vec::new();
    let Some(frames) = &spec.frames else {
        return Ok(Vec::new());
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
    // A key is checked once here: every frame's override of it has the same parts.
    out.into_iter()
        .map(|(key, (track, span))| {
            let parts = Override::new(&key, &Value::Integer(0), String::new())
                .map_err(|e| (span, e.message))?
                .key;
            Ok(Keyed { key, parts, track })
        })
        .collect()
}

/// The sweep's keys with their values and overrides, and how many combinations they make
/// (one, the empty one, without a sweep).
fn sweep(spec: &JobSpec) -> Result<(Vec<Swept>, u64), Located> {
    let mut out = Vec::new();
    let mut combos: u64 = 1;
    let Some(sweep) = &spec.sweep else {
        return Ok((out, combos));
    };
    let name = spec.name.get_ref();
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
        combos = combos.saturating_mul(values.len() as u64);
        if combos > MAX_JOBS {
            return Err((
                sweep.span(),
                format!("sweep: more than the {MAX_JOBS} combinations a manifest may hold"),
            ));
        }
        let values = values
            .iter()
            .map(|v| {
                let origin = format!("job {name:?} sweep {key}={v}");
                Ok(SweptValue {
                    shown: v.to_string(),
                    text: match v {
                        Value::String(s) => s.clone(),
                        v => v.to_string().replace(['[', ']', ' '], "").replace(',', "_"),
                    },
                    set: Override::new(key, v, origin).map_err(|e| (sweep.span(), e.message))?,
                })
            })
            .collect::<Result<_, Located>>()?;
        out.push(Swept {
            key: key.clone(),
            values,
        });
    }
    Ok((out, combos))
}

/// The job's output template, read: its placeholders known, their widths within bounds, and
/// no value that fills one holding a `/`.
fn template(spec: &JobSpec, sweep: &[Swept]) -> Result<Vec<Piece>, String> {
    let template = spec.output.get_ref();
    let mut pieces = Vec::new();
    let mut rest = template.as_str();
    let slash = |key: &str, text: &str| {
        if text.contains('/') {
            Err(format!("output: {{{key}}} is {text:?}, which has a /"))
        } else {
            Ok(())
        }
    };
    while let Some(open) = rest.find('{') {
        pieces.push(Piece::Text(rest[..open].to_owned()));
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
        pieces.push(match key {
            "job" => {
                slash(key, spec.name.get_ref())?;
                Piece::Job(width)
            }
            "frame" => Piece::Frame(width),
            "index" => Piece::Index(width),
            k => match sweep.iter().position(|s| s.key == k) {
                Some(at) => {
                    for v in &sweep[at].values {
                        slash(k, &v.text)?;
                    }
                    Piece::Sweep(at, width)
                }
                None => {
                    return Err(format!(
                        "output: unknown placeholder {{{k}}} (known: job, frame, index{})",
                        sweep
                            .iter()
                            .map(|s| format!(", {}", s.key))
                            .collect::<String>()
                    ));
                }
            },
        });
        rest = &rest[open + close + 1..];
    }
    pieces.push(Piece::Text(rest.to_owned()));
    Ok(pieces)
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
        let expansion = expand(path, text, &manifest, &[]).map_err(|e| e.to_string())?;
        Ok(expansion.shard(Shard::ALL).collect())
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
        let jobs: Vec<Job> = expand(Path::new("/m/anim.toml"), text, &manifest, &global)
            .unwrap()
            .shard(Shard::ALL)
            .collect();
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
    fn shards_take_the_jobs_whose_index_they_hold_and_outputs_match_the_jobs() {
        let text = "[[job]]\nname = \"a\"\nscene = \"s.toml\"\noutput = \"{render.seed}-{frame}.exr\"\n\
            [job.frames]\nstart = 3\nend = 9\n[job.sweep]\n\"render.seed\" = [1, 2, 3]\n\
            [[job]]\nname = \"b\"\nscene = \"t.toml\"\noutput = \"b{frame}.exr\"\n\
            [job.frames]\nend = 4\n";
        let manifest: Manifest = toml::from_str(text).unwrap();
        let all = expand(Path::new("/m/anim.toml"), text, &manifest, &[]).unwrap();
        assert_eq!(all.count(), 3 * 7 + 5);
        let jobs: Vec<Job> = all.shard(Shard::ALL).collect();
        assert_eq!(
            all.outputs().collect::<Vec<_>>(),
            jobs.iter().map(|j| j.output.clone()).collect::<Vec<_>>()
        );
        assert_eq!(all.job(all.count()), None);
        assert_eq!(
            all.scenes(),
            [Path::new("/m/s.toml"), Path::new("/m/t.toml")]
        );
        for count in [1, 2, 5, 25, 26, 40] {
            for index in 0..count {
                let shard = Shard { index, count };
                let want: Vec<&Job> = jobs.iter().filter(|j| shard.contains(j.index)).collect();
                let got: Vec<Job> = all.shard(shard).collect();
                assert_eq!(got.iter().collect::<Vec<_>>(), want, "{shard}");
            }
        }
    }

    #[test]
    fn outputs_whose_hashes_collide_are_told_apart_by_their_paths() {
        // Every key has hash 0 here: jobs 0 and 1 differ, 2 repeats 1, 3 repeats 0.
        let paths = ["a", "b", "b", "a"];
        let same = |i: usize, j: usize| paths[i] == paths[j];
        let mut outputs = Outputs::default();
        assert_eq!(outputs.insert(0, 0, |i| same(i, 0)), None);
        assert_eq!(outputs.insert(0, 1, |i| same(i, 1)), None);
        assert_eq!(outputs.insert(0, 2, |i| same(i, 2)), Some(1));
        assert_eq!(outputs.insert(0, 3, |i| same(i, 3)), Some(0));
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
