//! A scene of another format (pbrt-v4, glTF 2.0) translated into the TOML format: what the
//! importers ([`super::pbrt`], [`super::gltf`]) produce and [`super::import`] and
//! [`super::base`] read.

use glam::{DMat4, DVec3};

/// A scene file translated: the TOML scene, its parts, and the located warnings.
#[derive(Debug)]
pub struct Translated {
    /// The scene, in the TOML format.
    pub toml: String,
    /// Its `[render]` keys and their values, as TOML.
    pub render: Vec<(String, String)>,
    /// Its `[camera]` keys and their values, as TOML.
    pub camera: Vec<(String, String)>,
    /// Its `[[materials]]`, `[[lights]]` and `[[objects]]` tables, as TOML.
    pub tables: String,
    /// One line each: `FILE[:LINE:COL]: what … skipped|approximated`.
    pub warnings: Vec<String>,
}

impl Translated {
    /// The translation of `render`, `camera` and the bodies of the `materials`, `lights`
    /// and `objects` tables, with a first comment line naming the importer (`header`).
    pub fn new(
        header: &str,
        render: Vec<(String, String)>,
        camera: Vec<(String, String)>,
        [materials, lights, objects]: [&[String]; 3],
        warnings: Vec<String>,
    ) -> Translated {
        use std::fmt::Write as _;
        let mut tables = String::new();
        for (key, list) in [
            ("materials", materials),
            ("lights", lights),
            ("objects", objects),
        ] {
            for t in list {
                let _ = write!(tables, "\n[[{key}]]\n{t}");
            }
        }
        let mut toml = format!("# {header}\n");
        for (name, keys) in [("render", &render), ("camera", &camera)] {
            let _ = writeln!(toml, "[{name}]");
            for (k, v) in keys {
                let _ = writeln!(toml, "{k} = {v}");
            }
        }
        toml.push_str(&tables);
        Translated {
            toml,
            render,
            camera,
            tables,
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
