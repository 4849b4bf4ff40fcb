//! A TOML scene built on an imported scene: `base = "scene.pbrt"` (or `.gltf`, `.glb`) at the
//! top of a scene file takes that file's camera, render settings, materials, lights and
//! objects, and the file adds its own — a metamaterial, lights, objects — and overrides what it
//! sets.
//!
//! The base is translated ([`super::import::translate`]); its `[render]` and `[camera]` keys that
//! the TOML file does not set are added to it as overrides are (so errors still point into the
//! TOML file where it wrote them, and those in a base's key name the base), and its tables are
//! appended after the file's (errors in them are located in the base, at the directive or
//! element each came from). An override
//! (`--set`) of a `materials`, `lights` or `objects` entry applies to the file's own entry
//! where there is one, else to the base's. The `base`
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
    // Overrides of `materials`, `lights` and `objects` entries may address the base's: the
    // file's own are read first without them.
    let tables = |o: &Override| matches!(o.key[0].as_str(), "materials" | "lights" | "objects");
    let plain: Vec<Override> = sets.iter().filter(|o| !tables(o)).cloned().collect();
    let first = overrides::resolve(path, &plain)?;
    let based = DeTable::parse(&first.text)
        .ok()
        .filter(|doc| doc.get_ref().get("base").is_some());
    let Some(doc) = based else {
        return Ok((overrides::resolve(path, sets)?, Vec::new()));
    };
    let base = doc
        .get_ref()
        .get("base")
        .unwrap_or_else(|| unreachable!("filtered"));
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
    let base_path = dir.join(&name);
    let t = import::translate(&base_path)?;
    // Each table override applies to the file's own entry where it has one, else to the
    // base's; one that fits neither is the file's error.
    let (mut own, mut theirs) = (Vec::new(), Vec::new());
    for o in sets.iter().filter(|o| tables(o)) {
        match overrides::resolve(path, std::slice::from_ref(o)) {
            Ok(_) => own.push(o.clone()),
            Err(mine) => {
                overrides::resolve_text(&base_path, t.toml.clone(), std::slice::from_ref(o))
                    .map_err(|_| mine)?;
                theirs.push(o.clone());
            }
        }
    }
    let base_tables = overrides::resolve_translated(&base_path, &t, &theirs)?;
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
        for (k, v, _) in keys.iter().filter(|(k, ..)| !has(table, k)) {
            let value =
                overrides::parse_value(v).map_err(|m| first.error(path, span.clone(), m))?;
            let o = Override::new(&format!("{table}.{k}"), &value, format!("base {name}"))
                .map_err(|e| first.error(path, span.clone(), e.to_string()))?;
            all.push(o);
        }
    }
    all.extend(plain);
    all.extend(own);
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
    // The base's tables, from the first one's header on (each begins with a line break), with
    // where each part came from: errors in them are located in the base, or name the override.
    let tables = base_tables
        .text
        .find("\n[[")
        .unwrap_or(base_tables.text.len());
    resolved.append(&base_tables, tables);
    Ok((resolved, t.warnings))
}
