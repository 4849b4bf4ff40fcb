//! The batch manifest (TOML, documented in `docs/batch.md`): a list of `[[job]]` tables.
//!
//! ```toml
//! [[job]]
//! name = "orbit"                          # the {job} of the output template
//! scene = "scenes/cloak.toml"             # relative to the manifest
//! output = "out/{job}/{frame:04}.exr"     # relative to the manifest
//! set = ["render.spp=4"]                  # overrides, as --set
//! [job.frames]                            # frames start..=end, keyed values interpolated
//! start = 0
//! end = 23
//! interpolation = "catmull-rom"           # or "linear" (the default)
//! keys = [{ frame = 0, "camera.eye" = [0, 1, 6] }, { frame = 23, "camera.eye" = [6, 1, 0] }]
//! [job.sweep]                             # every combination of these values
//! "objects.cloak.outer_radius" = [1.0, 1.5]
//! ```

use std::ops::Range;
use std::path::{Path, PathBuf};

use serde::Deserialize;
use toml::Spanned;

use super::keyframe::Interpolation;
use crate::scene::error::{SceneError, line_col};

/// A manifest as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// The jobs, in order.
    #[serde(rename = "job")]
    pub jobs: Vec<JobSpec>,
}

/// One `[[job]]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JobSpec {
    /// The job's name (`{job}` in the output template); unique in the manifest.
    pub name: Spanned<String>,
    /// The scene file, relative to the manifest.
    pub scene: PathBuf,
    /// The output template: `{job}`, `{frame}`, `{frame:04}` (zero-padded), `{index}` and the
    /// sweep's keys (`{objects.cloak.outer_radius}`).
    pub output: Spanned<String>,
    /// Overrides as `KEY=VALUE`, applied to every frame.
    #[serde(default)]
    pub set: Vec<Spanned<String>>,
    /// The frames and their keyed values [default: one frame, 0].
    pub frames: Option<Frames>,
    /// Keys with lists of values: one job per combination.
    pub sweep: Option<Spanned<toml::Table>>,
}

/// `[job.frames]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Frames {
    /// The first frame [default: 0].
    #[serde(default)]
    pub start: i64,
    /// The last frame (included).
    pub end: Spanned<i64>,
    /// How keyed numbers are interpolated.
    #[serde(default)]
    pub interpolation: Interpolation,
    /// Keys: each a table with a `frame` and values by dotted key.
    #[serde(default)]
    pub keys: Vec<Spanned<toml::Table>>,
}

impl Manifest {
    /// Reads and parses the manifest at `path`.
    ///
    /// # Errors
    /// [`SceneError`] located in the manifest.
    pub fn read(path: &Path) -> Result<(Manifest, String), SceneError> {
        let text = crate::util::input::read_text(path).map_err(|e| SceneError {
            path: e.path,
            position: e.position,
            message: e.message,
        })?;
        let m = toml::from_str::<Manifest>(&text).map_err(|e| {
            located(
                path,
                &text,
                e.span(),
                e.message().trim_end().replace('\n', "; "),
            )
        })?;
        // A `nan` or `inf` anywhere (a key's frame, a keyed, swept or set value) is refused
        // here, at its line, rather than in some job's scene or as a NaN camera.
        if let Some(span) = toml::de::DeTable::parse(&text)
            .ok()
            .and_then(|doc| crate::scene::file::non_finite(doc.get_ref().values(), false))
        {
            return Err(located(path, &text, Some(span), "not a finite number"));
        }
        Ok((m, text))
    }
}

/// An error in the manifest `path` (text `text`) at `span`.
pub fn located(
    path: &Path,
    text: &str,
    span: Option<Range<usize>>,
    message: impl Into<String>,
) -> SceneError {
    SceneError {
        path: path.to_owned(),
        position: span.map(|s| line_col(text, s.start)),
        message: message.into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn non_finite_numbers_are_refused_at_their_line() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("m.toml");
        let job = "[[job]]\nname = \"a\"\nscene = \"s.toml\"\noutput = \"{frame}.exr\"\n";
        for (tail, line) in [
            (
                "[job.frames]\nstart = 0\nend = 2\n[[job.frames.keys]]\nframe = nan\n",
                9,
            ),
            (
                "[job.frames]\nstart = 0\nend = 2\n[[job.frames.keys]]\nframe = 0\n\"camera.fov\" = inf\n",
                10,
            ),
            ("[job.sweep]\n\"render.exposure\" = [1.0, -inf]\n", 6),
        ] {
            std::fs::write(&path, format!("{job}{tail}")).unwrap();
            let e = Manifest::read(&path).unwrap_err().to_string();
            assert!(
                e.contains(&format!("m.toml:{line}:")) && e.ends_with("not a finite number"),
                "{e}"
            );
        }
        std::fs::write(&path, format!("{job}[job.frames]\nstart = 0\nend = 2\n")).unwrap();
        assert!(Manifest::read(&path).is_ok());
    }

    /// The error of reading manifest `text`, as printed.
    fn error(text: &str) -> String {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("m.toml");
        std::fs::write(&path, text).unwrap();
        let e = Manifest::read(&path).unwrap_err();
        assert_eq!(e.path, path);
        let at = e
            .position
            .map(|(l, c)| format!("{l}:{c}: "))
            .unwrap_or_default();
        format!("{at}{}", e.message)
    }

    #[test]
    fn unknown_keys_wrong_types_and_missing_fields_are_located() {
        let job = "[[job]]\nname = \"a\"\nscene = \"s.toml\"\noutput = \"{frame}.exr\"\n";
        for (text, want) in [
            (
                format!("{job}frame = 3\n"),
                "5:1: unknown field `frame`, expected one of `name`, `scene`, `output`, `set`, `frames`, `sweep`",
            ),
            (
                format!("{job}[job.frames]\nstart = 0\nend = 2\nstep = 2\n"),
                "8:1: unknown field `step`, expected one of `start`, `end`, `interpolation`, `keys`",
            ),
            (
                format!("{job}[job.frames]\nend = 2\ninterpolation = \"cubic\"\n"),
                "7:17: unknown variant `cubic`, expected `linear` or `catmull-rom`",
            ),
            (
                format!("{job}set = \"render.spp=4\"\n"),
                "5:7: invalid type: string \"render.spp=4\", expected a sequence",
            ),
            (
                "[[job]]\nname = \"a\"\nscene = \"s.toml\"\n".to_string(),
                "1:1: missing field `output`",
            ),
            (
                "[render]\nspp = 1\n".to_string(),
                "1:2: unknown field `render`, expected `job`",
            ),
            ("[[job]\n".to_string(), "1:7: "),
        ] {
            let e = error(&text);
            assert!(e.starts_with(want), "{text}\n{e}\nwant {want}");
        }
    }

    #[test]
    fn a_manifest_reads_as_written() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("m.toml");
        let text = "[[job]]\nname = \"orbit\"\nscene = \"s.toml\"\noutput = \"{frame}.exr\"\n\
            set = [\"render.spp=4\"]\n[job.frames]\nend = 3\ninterpolation = \"catmull-rom\"\n\
            keys = [{ frame = 0, \"camera.fov\" = 30 }]\n\
            [job.sweep]\n\"render.seed\" = [1, 2]\n";
        std::fs::write(&path, text).unwrap();
        let (m, read) = Manifest::read(&path).unwrap();
        assert_eq!(read, text);
        let [job] = &m.jobs[..] else { panic!("{m:?}") };
        assert_eq!(job.name.get_ref(), "orbit");
        // Spans are byte ranges of the text: the name's value on line 2.
        assert_eq!(&text[job.name.span()], "\"orbit\"");
        assert_eq!(job.scene, Path::new("s.toml"));
        assert_eq!(job.set[0].get_ref(), "render.spp=4");
        let f = job.frames.as_ref().unwrap();
        assert_eq!((f.start, *f.end.get_ref()), (0, 3));
        assert_eq!(f.interpolation, Interpolation::CatmullRom);
        assert_eq!(f.keys.len(), 1);
        let sweep = job.sweep.as_ref().unwrap().get_ref();
        assert_eq!(
            sweep["render.seed"],
            toml::Value::Array(vec![1.into(), 2.into()])
        );
    }
}
