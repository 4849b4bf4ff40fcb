//! A TOML scene built on an imported scene: `base = "scene.pbrt"` (or `.gltf`, `.glb`) at the
//! top of a scene file takes that file's camera, render settings, materials, lights and
//! objects, and the file adds its own — a metamaterial, lights, objects — and overrides what it
//! sets.
//!
//! The base is translated ([`super::import::translate`]); its `[render]` and `[camera]` keys that
//! the TOML file does not set are added to it as overrides are (so errors still point into the
//! TOML file where it wrote them), and its tables are appended after the file's. The `base`
//! entry itself is blanked (same length, so every position in the file stays where it is).

use std::path::Path;

use toml::de::DeTable;

use super::error::SceneError;
use super::import;
use super::overrides::{self, Override, Resolved};

/// Reads the scene file `path` with `overrides` applied; with a `base`, builds it on that
/// imported file and returns the import's warnings too.
///
/// # Errors
/// As [`overrides::resolve`]; a `base` that is not a string naming a `.pbrt`, `.gltf` or
/// `.glb` file; what importing the base fails with.
pub fn resolve(path: &Path, sets: &[Override]) -> Result<(Resolved, Vec<String>), SceneError> {
    let first = overrides::resolve(path, sets)?;
    let Ok(doc) = DeTable::parse(&first.text) else {
        return Ok((first, Vec::new()));
    };
    let Some(base) = doc.get_ref().get("base") else {
        return Ok((first, Vec::new()));
    };
    let span = base.span();
    let name = match base.get_ref().as_str() {
        Some(n) if import::format(Path::new(n)).is_some() => n.to_owned(),
        _ => {
            return Err(first.error(
                path,
                span,
                "base: expected the name of a pbrt-v4 or glTF 2.0 file (`base = \"scene.pbrt\"`, `\"scene.gltf\"`, `\"scene.glb\"`)",
            ));
        }
    };
    let dir = path.parent().unwrap_or(Path::new("."));
    let t = import::translate(&dir.join(&name))?;
    let has = |table: &str, key: &str| {
        doc.get_ref()
            .get(table)
            .and_then(|t| t.get_ref().as_table())
            .is_some_and(|t| t.get(key).is_some())
            || sets
                .iter()
                .any(|o| o.key.len() == 2 && o.key[0] == table && o.key[1] == key)
    };
    let mut all = Vec::new();
    for (table, keys) in [("render", &t.render), ("camera", &t.camera)] {
        for (k, v) in keys.iter().filter(|(k, _)| !has(table, k)) {
            let value =
                overrides::parse_value(v).map_err(|m| first.error(path, span.clone(), m))?;
            let o = Override::new(&format!("{table}.{k}"), &value, format!("base {name}"))
                .map_err(|e| first.error(path, span.clone(), e.to_string()))?;
            all.push(o);
        }
    }
    all.extend(sets.iter().cloned());
    let mut resolved = overrides::resolve(path, &all)?;
    // Blank the `base = "…"` entry: from its line's start to the end of its value.
    let doc = DeTable::parse(&resolved.text).map_err(|e| first.error(path, 0..0, e.message()))?;
    let span = doc
        .get_ref()
        .get("base")
        .map(toml::Spanned::span)
        .unwrap_or(0..0);
    let start = resolved.text[..span.start].rfind('\n').map_or(0, |i| i + 1);
    let blank: String = resolved.text[start..span.end]
        .chars()
        .map(|c| {
            if c == '\n' {
                "\n".to_owned()
            } else {
                " ".repeat(c.len_utf8())
            }
        })
        .collect();
    resolved.text.replace_range(start..span.end, &blank);
    resolved.text.push('\n');
    resolved.text.push_str(&t.tables);
    Ok((resolved, t.warnings))
}
