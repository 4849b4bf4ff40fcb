//! [`resolve`]: a texture path as a material file writes it, to the file it names.

use std::path::{Component, Path, PathBuf};

/// The file a material file's texture path `written` names, or `None` if no file matches.
///
/// `written` is cleaned as MTL files need: surrounding whitespace and one pair of surrounding
/// quotes (`"` or `'`) dropped, `\` separators turned into `/`, leading `./` dropped. A
/// relative path is taken relative to `base_dir` (the material file's directory); an absolute
/// one is kept. If no file exists at the cleaned path, each component is looked up in its
/// directory ignoring case (the first match in sorted order of names), as files written on
/// case-insensitive systems need.
pub fn resolve(base_dir: &Path, written: &str) -> Option<PathBuf> {
    let cleaned = clean(written)?;
    let relative = Path::new(&cleaned);
    let exact = base_dir.join(relative);
    if exact.is_file() {
        return Some(exact);
    }
    let mut found = if relative.is_absolute() {
        PathBuf::new()
    } else {
        base_dir.to_owned()
    };
    for component in relative.components() {
        match component {
            Component::Normal(name) => {
                let candidate = found.join(name);
                found = if candidate.exists() {
                    candidate
                } else {
                    found.join(case_insensitive(&found, name.to_str()?)?)
                };
            }
            other => found.push(other.as_os_str()),
        }
    }
    found.is_file().then_some(found)
}

/// `written` without quotes, with `/` separators and without leading `./`; `None` if that
/// leaves nothing.
fn clean(written: &str) -> Option<String> {
    let mut text = written.trim();
    for quote in ['"', '\''] {
        if text.len() >= 2 && text.starts_with(quote) && text.ends_with(quote) {
            text = text[1..text.len() - 1].trim();
            break;
        }
    }
    let mut text = text.replace('\\', "/");
    while let Some(rest) = text.strip_prefix("./") {
        text = rest.to_owned();
    }
    (!text.is_empty()).then_some(text)
}

/// The first entry of `dir` (in sorted order) whose name equals `name` ignoring case.
fn case_insensitive(dir: &Path, name: &str) -> Option<std::ffi::OsString> {
    let dir = if dir.as_os_str().is_empty() {
        Path::new(".")
    } else {
        dir
    };
    let wanted = name.to_lowercase();
    let mut names: Vec<_> = std::fs::read_dir(dir)
        .ok()?
        .filter_map(|e| e.ok().map(|e| e.file_name()))
        .collect();
    names.sort();
    names
        .into_iter()
        .find(|n| n.to_str().is_some_and(|n| n.to_lowercase() == wanted))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cleans_written_paths() {
        assert_eq!(
            clean(r#" "tex\brick.png" "#).as_deref(),
            Some("tex/brick.png")
        );
        assert_eq!(clean(r".\tex\a.png").as_deref(), Some("tex/a.png"));
        assert_eq!(clean("././a.png").as_deref(), Some("a.png"));
        assert_eq!(clean("'a b.png'").as_deref(), Some("a b.png"));
        assert_eq!(clean("\"\""), None);
        assert_eq!(clean("   "), None);
    }

    #[test]
    fn finds_files_by_backslash_and_wrong_case() {
        let dir = tempfile::tempdir().unwrap();
        let base = dir.path();
        std::fs::create_dir_all(base.join("Maps/Wood")).unwrap();
        std::fs::write(base.join("Maps/Wood/Oak_Diffuse.PNG"), b"x").unwrap();
        std::fs::write(base.join("top.png"), b"x").unwrap();
        let want = base.join("Maps/Wood/Oak_Diffuse.PNG");
        assert_eq!(
            resolve(base, r"maps\wood\oak_diffuse.png"),
            Some(want.clone())
        );
        assert_eq!(
            resolve(base, r#""./MAPS\Wood/OAK_diffuse.png""#),
            Some(want.clone())
        );
        assert_eq!(
            resolve(base, r".\Maps\Wood\Oak_Diffuse.PNG"),
            Some(want.clone())
        );
        assert_eq!(resolve(base, "top.png"), Some(base.join("top.png")));
        // Absolute paths are kept, and also searched case-insensitively.
        let absolute = want.to_str().unwrap().replace("Oak_Diffuse", "oak_diffuse");
        assert_eq!(
            resolve(Path::new("/nonexistent"), &absolute),
            Some(want.clone())
        );
        assert_eq!(resolve(base, "maps/wood/pine.png"), None);
        assert_eq!(
            resolve(base, "maps/wood"),
            None,
            "a directory is not a texture"
        );
        assert_eq!(resolve(base, ""), None);
        // ".." is kept as written.
        assert_eq!(
            resolve(&base.join("Maps/Wood"), "../../TOP.png"),
            Some(base.join("Maps/Wood/../../top.png"))
        );
    }

    /// Two names equal ignoring case: the first in sorted order wins.
    #[test]
    fn first_sorted_match_wins() {
        let dir = tempfile::tempdir().unwrap();
        let base = dir.path();
        std::fs::write(base.join("a.PNG"), b"x").unwrap();
        std::fs::write(base.join("a.Png"), b"x").unwrap();
        assert_eq!(resolve(base, "A.png"), Some(base.join("a.PNG")));
    }
}
