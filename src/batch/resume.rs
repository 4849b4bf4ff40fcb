//! Resuming: a job is finished when its pair is what the job would write now. The EXR
//! header's [`SETTINGS_KEY`] attribute holds the job's [`Stamp`]: its settings hash, the
//! SHA-256 of every file the render read, of the EXR's samples and of the PNG's bytes. A job
//! is skipped only when all of them match (`docs/batch.md`, "Resume").
//!
//! The pair is committed PNG first, EXR last (`crate::util::output`), so an EXR whose stamp
//! holds the digest of the PNG beside it was renamed into place after that PNG. A PNG left by
//! a later run killed between the two renames, a truncated file or a flipped byte anywhere in
//! the PNG or in the EXR's pixels makes a digest differ, and the job is rendered again.
//!
//! Inputs are recorded by the path the loader read, relative to the scene's directory when
//! the scene was named by a relative path: the paths in the scene are relative to it, so a
//! copied project, or one run from another directory, checks its own files. Under an absolute
//! scene path, the inputs are absolute and the directory is recorded too; when the scene has
//! moved since, an input that was inside its old directory might have been named either way,
//! and both files must match.

use std::path::{Path, PathBuf};

use crate::render::film::SETTINGS_KEY;
use crate::util::hash::FileDigests;

/// What a pair records of its making.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Stamp {
    /// The settings hash (`crate::scene::overrides::Resolved::hash`): the scene file's content.
    pub settings: String,
    /// The SHA-256 of the PNG file.
    pub png: String,
    /// The scene's directory, when it is absolute.
    pub scene_dir: Option<PathBuf>,
    /// Every other file read, sorted: its digest (`None` when it could not be read, which no
    /// file matches) and its path as recorded.
    pub inputs: Vec<(Option<String>, String)>,
}

/// Why a pair is not finished.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Stale {
    /// The EXR is missing or its header unreadable, or it has no stamp.
    Unreadable,
    /// Made with other settings.
    Settings,
    /// The PNG is missing or is not the one made with the EXR.
    Png,
    /// This input is missing or changed.
    Input(PathBuf),
    /// The EXR's samples cannot be decoded or are not those written.
    Pixels,
}

impl Stamp {
    /// The stamp of a render of `scene` with settings hash `settings`, which read `inputs`
    /// (`SceneDesc::inputs`; the scene file itself is covered by the settings hash) and wrote
    /// `png`.
    pub fn new(
        settings: &str,
        scene: &Path,
        inputs: &[PathBuf],
        png: &[u8],
        digests: &mut FileDigests,
    ) -> Stamp {
        let dir = scene_dir(scene);
        let absolute = dir.is_absolute();
        let mut recorded: Vec<(Option<String>, String)> = inputs
            .iter()
            .filter(|p| p.as_path() != scene)
            .map(|p| {
                let name = if absolute || p.is_absolute() {
                    Some(p.as_path())
                } else {
                    p.strip_prefix(dir).ok()
                };
                match name.and_then(line_safe) {
                    Some(name) => (digests.of(p), name.to_owned()),
                    // Not recordable: a digest that nothing matches.
                    None => (None, p.to_string_lossy().replace(['\n', '\r'], "?")),
                }
            })
            .collect();
        recorded.sort_by(|a, b| a.1.cmp(&b.1));
        recorded.dedup();
        Stamp {
            settings: settings.to_owned(),
            png: crate::util::hash::sha256(png),
            scene_dir: absolute.then(|| dir.to_owned()),
            inputs: recorded,
        }
    }

    /// The attribute's text, with `exr` the digest of the EXR's samples: the settings hash
    /// on the first line, then one `exr`, `png`, `scene-dir` or `input` line each.
    pub fn text(&self, exr: &str) -> String {
        let mut t = format!("{}\nexr {exr}\npng {}\n", self.settings, self.png);
        if let Some(d) = self.scene_dir.as_deref().and_then(line_safe) {
            t += &format!("scene-dir {d}\n");
        }
        for (digest, path) in &self.inputs {
            t += &format!("input {} {path}\n", digest.as_deref().unwrap_or("-"));
        }
        t
    }

    /// Reads [`Stamp::text`] back, with the EXR's digest.
    fn parse(text: &str) -> Option<(Stamp, String)> {
        let mut lines = text.lines();
        let settings = lines.next()?.to_owned();
        let exr = lines.next()?.strip_prefix("exr ")?.to_owned();
        let png = lines.next()?.strip_prefix("png ")?.to_owned();
        let mut stamp = Stamp {
            settings,
            png,
            scene_dir: None,
            inputs: Vec::new(),
        };
        for line in lines {
            if let Some(d) = line.strip_prefix("scene-dir ") {
                stamp.scene_dir = Some(PathBuf::from(d));
            } else {
                let (digest, path) = line.strip_prefix("input ")?.split_once(' ')?;
                let digest = (digest != "-").then(|| digest.to_owned());
                stamp.inputs.push((digest, path.to_owned()));
            }
        }
        Some((stamp, exr))
    }

    /// The files that recorded input `path` may be now, for a job whose scene is `scene`.
    fn candidates(&self, path: &str, scene: &Path) -> Vec<PathBuf> {
        let (path, dir) = (Path::new(path), scene_dir(scene));
        match &self.scene_dir {
            _ if path.is_relative() => vec![dir.join(path)],
            Some(old) if old.as_path() != dir => match path.strip_prefix(old) {
                Ok(inside) => vec![path.to_owned(), dir.join(inside)],
                Err(_) => vec![path.to_owned()],
            },
            _ => vec![path.to_owned()],
        }
    }
}

/// Whether the pair `exr` (and its PNG beside it) is what the job of scene `scene` with
/// settings hash `settings` would write now: `Err` says why not. Cheap checks first; the EXR's
/// samples are decoded last.
///
/// # Errors
/// The first difference found.
pub fn check(
    exr: &Path,
    settings: &str,
    scene: &Path,
    digests: &mut FileDigests,
) -> Result<(), Stale> {
    let (stamp, pixels) = read_stamp(exr).ok_or(Stale::Unreadable)?;
    if stamp.settings != settings {
        return Err(Stale::Settings);
    }
    let png = std::fs::read(exr.with_extension("png")).map_err(|_| Stale::Png)?;
    if crate::util::hash::sha256(&png) != stamp.png {
        return Err(Stale::Png);
    }
    for (digest, path) in &stamp.inputs {
        for file in stamp.candidates(path, scene) {
            if digest.is_none() || digests.of(&file) != *digest {
                return Err(Stale::Input(file));
            }
        }
    }
    if exr_samples_digest(exr).as_deref() != Some(pixels.as_str()) {
        return Err(Stale::Pixels);
    }
    Ok(())
}

/// The stamp in `exr`'s header and the digest of samples it records.
fn read_stamp(exr: &Path) -> Option<(Stamp, String)> {
    let meta = exr::meta::MetaData::read_from_file(exr, false).ok()?;
    let key = exr::meta::attribute::Text::from(SETTINGS_KEY);
    let text = meta
        .headers
        .iter()
        .find_map(|h| match h.own_attributes.other.get(&key) {
            Some(exr::meta::attribute::AttributeValue::Text(t)) => Some(t.to_string()),
            _ => None,
        })?;
    Stamp::parse(&text)
}

/// The [`crate::render::film::samples_digest`] of the samples decoded from `exr` (one layer).
fn exr_samples_digest(exr: &Path) -> Option<String> {
    use exr::prelude::*;
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .all_layers()
        .all_attributes()
        .from_file(exr)
        .ok()?;
    let [layer] = image.layer_data.as_slice() else {
        return None;
    };
    let (w, h) = (layer.size.0, layer.size.1);
    Some(crate::render::film::samples_digest(
        (w, h),
        layer
            .channel_data
            .list
            .iter()
            .map(|c| (&c.name, &c.sample_data)),
    ))
}

/// The directory against which the scene's paths are read (the loader's rule).
fn scene_dir(scene: &Path) -> &Path {
    scene.parent().unwrap_or(Path::new("."))
}

/// `path` as text that fits on one line of the stamp, if it can.
fn line_safe(path: &Path) -> Option<&str> {
    path.to_str().filter(|s| !s.contains(['\n', '\r']))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::film::{Film, ToneMap};

    /// A 5×3 film with distinct pixels, and its PNG's bytes.
    fn film() -> (Film, Vec<u8>) {
        let mut film = Film::new(5, 3);
        for (i, p) in film.pixels.iter_mut().enumerate() {
            *p = glam::Vec3::new(i as f32 / 15.0, 0.25, 1.0 - i as f32 / 15.0);
        }
        let mut png = Vec::new();
        film.encode_png(&mut png, ToneMap::Clamp, 0.0, "h").unwrap();
        (film, png)
    }

    /// Writes the pair `dir/out.exr`, `dir/out.png` of `film` with `stamp`, whose EXR digest
    /// `text` may replace.
    fn write_pair(dir: &Path, film: &Film, png: &[u8], text: impl FnOnce(&str) -> String) {
        let exr = std::fs::File::create(dir.join("out.exr")).unwrap();
        film.encode_exr(std::io::BufWriter::new(exr), text).unwrap();
        std::fs::write(dir.join("out.png"), png).unwrap();
    }

    #[test]
    fn a_stamp_records_each_input_once_relative_to_the_scene_and_reads_back() {
        // Paths as the loader forms them from a relative scene path (tests run in the
        // package's directory): the scene's directory joined to the paths it names.
        let scene = Path::new("src/batch/s.toml");
        let p = PathBuf::from;
        let inputs = [
            scene.to_owned(),
            p("src/batch/mod.rs"),
            p("/no/such/file.mtl"),
            p("src/batch/../lib.rs"),
            p("src/batch/mod.rs"),
        ];
        let mut digests = FileDigests::default();
        let stamp = Stamp::new("h", scene, &inputs, b"png", &mut digests);
        let sha = |f: &str| Some(crate::util::hash::sha256(&std::fs::read(f).unwrap()));
        assert_eq!(stamp.png, crate::util::hash::sha256(b"png"));
        assert_eq!(stamp.scene_dir, None);
        assert_eq!(
            stamp.inputs,
            [
                (sha("src/lib.rs"), "../lib.rs".to_owned()),
                (None, "/no/such/file.mtl".to_owned()),
                (sha("src/batch/mod.rs"), "mod.rs".to_owned()),
            ]
        );
        let text = stamp.text("e");
        assert!(text.starts_with("h\nexr e\npng "), "{text}");
        assert_eq!(Stamp::parse(&text), Some((stamp, "e".to_owned())));
        // Under an absolute scene path: absolute inputs, and the scene's directory.
        let here = std::env::current_dir().unwrap();
        let stamp = Stamp::new(
            "h",
            &here.join("src/s.toml"),
            &[here.join("src/lib.rs")],
            b"",
            &mut digests,
        );
        assert_eq!(stamp.scene_dir, Some(here.join("src")));
        let lib = here.join("src/lib.rs").display().to_string();
        assert_eq!(stamp.inputs, [(sha("src/lib.rs"), lib)]);
        assert_eq!(
            Stamp::parse(&stamp.text("e")),
            Some((stamp, "e".to_owned()))
        );
        // The format of before (the settings hash alone) is not a stamp, nor is a bad line.
        assert_eq!(Stamp::parse("h"), None);
        assert_eq!(Stamp::parse("h\nexr e\npng p\nwhat"), None);
    }

    #[test]
    fn inputs_are_looked_for_where_the_job_reads_them_now() {
        let stamp = |dir: Option<&str>| Stamp {
            settings: String::new(),
            png: String::new(),
            scene_dir: dir.map(PathBuf::from),
            inputs: Vec::new(),
        };
        let p = PathBuf::from;
        // Relative to the scene's directory, wherever it is now.
        assert_eq!(
            stamp(None).candidates("m/a.obj", Path::new("b/s.toml")),
            [p("b/m/a.obj")]
        );
        assert_eq!(
            stamp(None).candidates("a.obj", Path::new("s.toml")),
            [p("a.obj")]
        );
        assert_eq!(
            stamp(None).candidates("/x/a.obj", Path::new("s.toml")),
            [p("/x/a.obj")]
        );
        // Absolute under an absolute scene path: as read while the scene stays, both ways
        // once it has moved, and as read when outside its old directory.
        let old = stamp(Some("/p"));
        assert_eq!(
            old.candidates("/p/a.obj", Path::new("/p/s.toml")),
            [p("/p/a.obj")]
        );
        assert_eq!(
            old.candidates("/p/m/a.obj", Path::new("/q/s.toml")),
            [p("/p/m/a.obj"), p("/q/m/a.obj")]
        );
        assert_eq!(
            old.candidates("/x/a.obj", Path::new("/q/s.toml")),
            [p("/x/a.obj")]
        );
    }

    #[test]
    fn a_pair_is_finished_only_when_every_digest_matches() {
        let d = tempfile::tempdir().unwrap();
        let scene = d.path().join("s.toml");
        let mesh = d.path().join("m.obj");
        std::fs::write(&mesh, "v 0 0 0\n").unwrap();
        let (film, png) = film();
        let inputs = [scene.clone(), mesh.clone()];
        let stamp = Stamp::new("h", &scene, &inputs, &png, &mut FileDigests::default());
        write_pair(d.path(), &film, &png, |e| stamp.text(e));
        let exr = d.path().join("out.exr");
        let check = |settings: &str| check(&exr, settings, &scene, &mut FileDigests::default());
        assert_eq!(check("h"), Ok(()));
        assert_eq!(check("other"), Err(Stale::Settings));
        // A PNG of other bytes (one flipped bit), then missing.
        let mut flipped = png.clone();
        flipped[png.len() / 2] ^= 1;
        std::fs::write(d.path().join("out.png"), &flipped).unwrap();
        assert_eq!(check("h"), Err(Stale::Png));
        std::fs::remove_file(d.path().join("out.png")).unwrap();
        assert_eq!(check("h"), Err(Stale::Png));
        std::fs::write(d.path().join("out.png"), &png).unwrap();
        assert_eq!(check("h"), Ok(()));
        // An edited input, then the same bytes again.
        std::fs::write(&mesh, "v 0 0 1\n").unwrap();
        assert_eq!(check("h"), Err(Stale::Input(mesh.clone())));
        std::fs::write(&mesh, "v 0 0 0\n").unwrap();
        assert_eq!(check("h"), Ok(()));
        // Samples that are not those recorded: another film under the same stamp.
        let mut other = film.clone();
        other.pixels[7].x += 1.0 / 64.0;
        write_pair(d.path(), &other, &png, |_| stamp.text(&record_of(&film)));
        assert_eq!(check("h"), Err(Stale::Pixels));
        // No EXR, or one of before (the settings hash alone).
        write_pair(d.path(), &film, &png, |_| "h".to_owned());
        assert_eq!(check("h"), Err(Stale::Unreadable));
        std::fs::remove_file(&exr).unwrap();
        assert_eq!(check("h"), Err(Stale::Unreadable));
    }

    /// The samples digest `film`'s EXR records.
    fn record_of(film: &Film) -> String {
        let mut digest = String::new();
        film.encode_exr(std::io::Cursor::new(Vec::new()), |e| {
            digest = e.to_owned();
            String::new()
        })
        .unwrap();
        digest
    }

    #[test]
    fn the_samples_digest_is_of_every_sample_and_channel() {
        let (film, _) = film();
        let base = record_of(&film);
        assert_eq!(base.len(), 64);
        assert_eq!(record_of(&film), base, "the same film, the same digest");
        // One sample by one ulp, in each channel, or one channel more: another digest.
        for c in 0..3 {
            let mut f = film.clone();
            f.pixels[14][c] = f32::from_bits(f.pixels[14][c].to_bits() + 1);
            assert_ne!(record_of(&f), base, "channel {c}");
        }
        let mut f = film.clone();
        f.depth = Some(vec![0.0; 15]);
        assert_ne!(record_of(&f), base, "a depth channel");
    }
}
