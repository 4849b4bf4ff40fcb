//! The scene files of a batch, each read and parsed once, against which every job's overrides
//! are checked ([`Scenes::check`]).
//!
//! A million frames usually share one scene: `batch --dry-run` read and parsed it once per job
//! (more than 300 s for a million jobs). The texts are read first ([`SceneFiles`]), then parsed
//! into documents that borrow them ([`Scenes`]); jobs only look their scene up.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use toml::Spanned;
use toml::de::DeTable;

use crate::scene::error::SceneError;
use crate::scene::overrides::{Override, check_parsed};

/// The texts of a batch's scene files, each read once.
#[derive(Debug)]
pub struct SceneFiles {
    files: Vec<(PathBuf, Result<String, SceneError>)>,
}

/// A scene file as read: its text and document (`None` when it does not parse: the reader
/// reports that, at its position, when the job loads it).
type Parsed<'t> = (&'t str, Option<Spanned<DeTable<'t>>>);

/// The parsed scene files, by path.
#[derive(Debug)]
pub struct Scenes<'t> {
    docs: HashMap<&'t Path, Result<Parsed<'t>, &'t SceneError>>,
    /// How many texts were parsed.
    parsed: usize,
}

impl SceneFiles {
    /// Reads each of `paths` once (an unreadable one keeps its error).
    pub fn read<'p>(paths: impl IntoIterator<Item = &'p Path>) -> SceneFiles {
        let mut files: Vec<(PathBuf, Result<String, SceneError>)> = Vec::new();
        for path in paths {
            if files.iter().any(|(p, _)| p == path) {
                continue;
            }
            let text = crate::util::input::read_text(path).map_err(|e| SceneError {
                path: e.path,
                position: e.position,
                message: e.message,
            });
            files.push((path.to_owned(), text));
        }
        SceneFiles { files }
    }

    /// Parses each text once.
    pub fn parse(&self) -> Scenes<'_> {
        let mut parsed = 0;
        let docs = self
            .files
            .iter()
            .map(|(path, text)| {
                let doc = text.as_ref().map(|t| {
                    parsed += 1;
                    (t.as_str(), DeTable::parse(t).ok())
                });
                (path.as_path(), doc)
            })
            .collect();
        Scenes { docs, parsed }
    }
}

impl<'t> Scenes<'t> {
    /// Checks `overrides` against the scene `scene`, as [`crate::scene::overrides::resolve`]
    /// would, and returns its text.
    ///
    /// # Errors
    /// [`SceneError`] for a scene that could not be read (or was not among those read), or an
    /// override whose key does not fit it.
    pub fn check(&self, scene: &Path, overrides: &[Override]) -> Result<&'t str, SceneError> {
        match self.docs.get(scene) {
            Some(Ok((text, Some(doc)))) => {
                check_parsed(scene, text, doc.get_ref(), overrides).map(|()| *text)
            }
            Some(Ok((text, None))) => Ok(text),
            Some(Err(e)) => Err((*e).clone()),
            None => Err(SceneError {
                path: scene.to_owned(),
                position: None,
                message: "not among the batch's scene files".into(),
            }),
        }
    }

    /// How many scene texts were parsed (each file once).
    pub fn parsed(&self) -> usize {
        self.parsed
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_file_is_read_and_parsed_once_and_overrides_are_checked_as_resolve_does() {
        let dir = tempfile::tempdir().unwrap();
        let (a, b, gone) = (
            dir.path().join("a.toml"),
            dir.path().join("b.toml"),
            dir.path().join("gone.toml"),
        );
        std::fs::write(
            &a,
            "[render]\nspp = 4\n[[objects]]\nname = \"ball\"\nradius = 1\n",
        )
        .unwrap();
        std::fs::write(&b, "[render\n").unwrap();
        let files = SceneFiles::read([a.as_path(), b.as_path(), a.as_path(), gone.as_path()]);
        let scenes = files.parse();
        // a and b parsed, each once; gone unreadable.
        assert_eq!(scenes.parsed(), 2);
        let set = |s: &str| vec![Override::parse(s).unwrap()];
        for sets in [
            set("render.spp=9"),
            set("objects.ball.radius=2"),
            set("objects.bal.radius=2"),
            set("render.spp.x=1"),
            Vec::new(),
        ] {
            let want = crate::scene::overrides::resolve(&a, &sets).map(|r| r.text);
            let got = scenes.check(&a, &sets);
            match (got, want) {
                (Ok(text), Ok(_)) => assert_eq!(text, std::fs::read_to_string(&a).unwrap()),
                (Err(g), Err(w)) => assert_eq!(g.to_string(), w.to_string()),
                (g, w) => panic!("{sets:?}: {g:?} against resolve's {w:?}"),
            }
        }
        assert!(scenes.check(&a, &set("objects.bal.radius=2")).is_err());
        // A text that does not parse is left to the reader, as resolve leaves it.
        assert_eq!(scenes.check(&b, &set("render.spp=2")).unwrap(), "[render\n");
        let e = scenes.check(&gone, &[]).unwrap_err();
        assert_eq!(e.path, gone);
        assert!(scenes.check(Path::new("other.toml"), &[]).is_err());
    }
}
