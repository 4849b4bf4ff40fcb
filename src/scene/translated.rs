//! A scene file of another format (pbrt-v4, glTF 2.0) translated into the TOML format: what
//! the importers ([`super::pbrt`], [`super::gltf`]) produce and [`super::import`] and
//! [`super::base`] read.
//!
//! Every table and `[render]`/`[camera]` key of the translation carries its [`Source`] — the
//! file and position of the pbrt directive, or the glTF element, it was made from — so that an
//! error the loader finds in it is located there, not in the generated text
//! ([`super::overrides::Resolved::error`]).

use std::fmt;
use std::ops::Range;
use std::path::PathBuf;

use glam::{DMat4, DVec3};

/// Where a table (or a part of one) of a translation came from.
#[derive(Debug, Clone, PartialEq)]
pub struct Source {
    /// The file of the imported format (a pbrt file it includes, where the table came from
    /// there).
    pub file: PathBuf,
    /// 1-based line and column in it, where the format has them (pbrt's directives).
    pub position: Option<(usize, usize)>,
    /// What was translated: `Material "diffuse"`, `materials[3] "name"`.
    pub what: String,
}

impl fmt::Display for Source {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file.display())?;
        if let Some((l, c)) = self.position {
            write!(f, ":{l}:{c}")?;
        }
        write!(f, ": {}", self.what)
    }
}

/// A `[[materials]]`, `[[lights]]` or `[[objects]]` table of a translation and where it came
/// from.
#[derive(Debug, Clone)]
pub struct Table {
    /// Its body, as TOML (without the `[[…]]` header).
    pub body: String,
    /// Where it came from.
    pub source: Source,
    /// Stretches of `body` that came from elsewhere (a pbrt texture's image inside a
    /// material), in order and disjoint.
    pub within: Vec<(Range<usize>, Source)>,
}

impl Table {
    /// The table `body` made from `source`.
    pub fn new(body: String, source: Source) -> Table {
        Table {
            body,
            source,
            within: Vec::new(),
        }
    }
}

/// A `[render]` or `[camera]` key of a translation: its name, its value as TOML, and where it
/// came from.
pub type Key = (String, String, Source);

/// A scene file translated: the TOML scene, its parts, and the located warnings.
#[derive(Debug)]
pub struct Translated {
    /// The scene, in the TOML format.
    pub toml: String,
    /// Its `[render]` keys.
    pub render: Vec<Key>,
    /// Its `[camera]` keys.
    pub camera: Vec<Key>,
    /// Its `[[materials]]`, `[[lights]]` and `[[objects]]` tables, as TOML: the end of `toml`.
    pub tables: String,
    /// Where each stretch of `toml` but its comment and table headers came from: ranges of
    /// `toml`, in order and disjoint, covering the keys' lines and `tables`.
    pub sources: Vec<(Range<usize>, Source)>,
    /// One line each: `FILE[:LINE:COL]: what … skipped|approximated`.
    pub warnings: Vec<String>,
}

impl Translated {
    /// The translation of `render`, `camera` and the `materials`, `lights` and `objects`
    /// tables, with a first comment line naming the importer (`header`).
    pub fn new(
        header: &str,
        render: Vec<Key>,
        camera: Vec<Key>,
        [materials, lights, objects]: [&[Table]; 3],
        warnings: Vec<String>,
    ) -> Translated {
        use std::fmt::Write as _;
        let mut toml = format!("# {header}\n");
        let mut sources = Vec::new();
        for (name, keys) in [("render", &render), ("camera", &camera)] {
            let _ = writeln!(toml, "[{name}]");
            for (k, v, source) in keys {
                let from = toml.len();
                let _ = writeln!(toml, "{k} = {v}");
                sources.push((from..toml.len(), source.clone()));
            }
        }
        let start = toml.len();
        for (key, list) in [
            ("materials", materials),
            ("lights", lights),
            ("objects", objects),
        ] {
            for t in list {
                // The header and the body, but for the stretches within it from elsewhere.
                let mut from = toml.len();
                let _ = write!(toml, "\n[[{key}]]\n");
                let body = toml.len();
                for (range, source) in &t.within {
                    sources.push((from..body + range.start, t.source.clone()));
                    sources.push((body + range.start..body + range.end, source.clone()));
                    from = body + range.end;
                }
                toml.push_str(&t.body);
                sources.push((from..toml.len(), t.source.clone()));
            }
        }
        sources.retain(|(r, _)| !r.is_empty());
        Translated {
            tables: toml[start..].to_owned(),
            toml,
            render,
            camera,
            sources,
            warnings,
        }
    }
}

/// A number as TOML (`f32`, as the scene format reads it).
pub fn num(x: f64) -> String {
    format!("{:?}", x as f32)
}

/// A vector as a TOML array.
pub fn vec3(v: DVec3) -> String {
    format!("[{}, {}, {}]", num(v.x), num(v.y), num(v.z))
}

/// A string as TOML.
pub fn string(s: &str) -> String {
    toml::Value::String(s.to_owned()).to_string()
}

/// A transform step `{ matrix = [...] }`, row-major with the last row 0 0 0 1.
pub fn matrix(m: DMat4) -> String {
    let r = m.transpose().to_cols_array();
    let cells: Vec<String> = r[..12].iter().map(|&x| num(x)).collect();
    format!("{{ matrix = [{}, 0.0, 0.0, 0.0, 1.0] }}", cells.join(", "))
}
