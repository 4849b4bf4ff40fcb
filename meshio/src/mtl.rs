//! Wavefront MTL material libraries, read as carefully as OBJ files: regular files only,
//! memory-mapped, every value checked finite and in range, errors with the MTL file's line.
//!
//! The renderer maps OBJ `usemtl` names to scene materials by name and falls back to these
//! colours. Colours (`Ka`, `Kd`, `Ks`, `Tf`) must lie in [0, 1] and emission (`Ke`) be ≥ 0;
//! a colour with one value is grey (`Kd 0.5` = `Kd 0.5 0.5 0.5`). `Ns` ≥ 0, `Ni` > 0,
//! `d` and `Tr` in [0, 1] (`Tr` = 1 − `d`), `illum` an integer 0–10. Texture maps keep their
//! argument text as written. Unknown statements are ignored. When a name is defined twice, the
//! later definition wins (as in `tobj`).
//!
//! ```
//! use metarender_meshio::parse_mtl;
//! let lib = parse_mtl("m.mtl".as_ref(), b"newmtl red\nKd 0.8 0.1 0.1\nd 0.5\n").unwrap();
//! assert_eq!(lib[0].diffuse, Some([0.8, 0.1, 0.1]));
//! assert_eq!(lib[0].dissolve, Some(0.5));
//! let e = parse_mtl("m.mtl".as_ref(), b"newmtl red\nKd 1.5 0 0\n").unwrap_err();
//! assert_eq!(e.to_string(), "m.mtl:2: `Kd` value 1.5 is outside [0, 1]");
//! ```

use std::path::Path;

use crate::error::{Element, MeshError, Problem};
use crate::lex::{self, Lines};
use crate::obj::number;
use crate::source::Source;

/// One `newmtl` definition.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Material {
    /// The name after `newmtl`.
    pub name: String,
    /// The 1-based line of its `newmtl`, to point at it later.
    pub line: u64,
    /// `Ka`.
    pub ambient: Option<[f32; 3]>,
    /// `Kd`.
    pub diffuse: Option<[f32; 3]>,
    /// `Ks`.
    pub specular: Option<[f32; 3]>,
    /// `Ke`.
    pub emission: Option<[f32; 3]>,
    /// `Tf`.
    pub transmission: Option<[f32; 3]>,
    /// `Ns`.
    pub shininess: Option<f32>,
    /// `Ni`.
    pub index_of_refraction: Option<f32>,
    /// `d`, or 1 − `Tr`.
    pub dissolve: Option<f32>,
    /// `illum`.
    pub illumination: Option<u8>,
    /// `map_Kd`, as written.
    pub diffuse_texture: Option<String>,
    /// `map_bump`, `bump` or `norm`, as written.
    pub bump_texture: Option<String>,
}

/// Reads the MTL file at `path` (a regular file, memory-mapped).
///
/// # Errors
/// [`MeshError`] for a file that cannot be mapped or is not a regular file, and for the first
/// malformed or out-of-range line, with its number.
pub fn load_mtl(path: &Path) -> Result<Vec<Material>, MeshError> {
    let source = Source::open(path)?;
    parse_mtl(path, source.bytes())
}

/// Parses MTL text; `path` only names the file in errors. Materials come in file order; a
/// name defined again replaces the earlier definition in place.
///
/// # Errors
/// [`MeshError::Line`] for the first malformed or out-of-range line.
pub fn parse_mtl(path: &Path, bytes: &[u8]) -> Result<Vec<Material>, MeshError> {
    let mut materials: Vec<Material> = Vec::new();
    let mut current = None;
    for line in Lines::new(bytes, 1) {
        statement(&mut materials, &mut current, &line.text, line.number).map_err(|problem| {
            MeshError::Line {
                path: path.to_owned(),
                line: line.number,
                problem,
            }
        })?;
    }
    Ok(materials)
}

/// The allowed ranges, in words and as bounds (inclusive unless said).
const UNIT: (&str, f32, f32) = ("[0, 1]", 0.0, 1.0);
const NON_NEGATIVE: (&str, f32, f32) = ("[0, ∞)", 0.0, f32::INFINITY);

/// Applies one statement; `current` is the index of the material being defined.
fn statement(
    materials: &mut Vec<Material>,
    current: &mut Option<usize>,
    text: &[u8],
    line: u64,
) -> Result<(), Problem> {
    let Some((key, rest)) = lex::keyword(text) else {
        return Ok(());
    };
    if key == b"newmtl" {
        if rest.is_empty() {
            return Err(Problem::MissingName { keyword: "newmtl" });
        }
        let name = lex::show(rest);
        let fresh = Material {
            name,
            line,
            ..Material::default()
        };
        match materials.iter().position(|m| m.name == fresh.name) {
            Some(i) => {
                materials[i] = fresh;
                *current = Some(i);
            }
            None => {
                *current = Some(materials.len());
                materials.push(fresh);
            }
        }
        return Ok(());
    }
    let keyword: &'static str = match key {
        b"Ka" => "Ka",
        b"Kd" => "Kd",
        b"Ks" => "Ks",
        b"Ke" => "Ke",
        b"Tf" => "Tf",
        b"Ns" => "Ns",
        b"Ni" => "Ni",
        b"d" => "d",
        b"Tr" => "Tr",
        b"illum" => "illum",
        b"map_Kd" => "map_Kd",
        b"map_bump" | b"map_Bump" | b"bump" | b"norm" => "bump",
        _ => return Ok(()),
    };
    let Some(m) = current.and_then(|i| materials.get_mut(i)) else {
        return Err(Problem::NoCurrentMaterial {
            keyword: lex::show(key),
        });
    };
    match keyword {
        "Ka" => m.ambient = Some(colour(keyword, rest, UNIT)?),
        "Kd" => m.diffuse = Some(colour(keyword, rest, UNIT)?),
        "Ks" => m.specular = Some(colour(keyword, rest, UNIT)?),
        "Ke" => m.emission = Some(colour(keyword, rest, NON_NEGATIVE)?),
        "Tf" => m.transmission = Some(colour(keyword, rest, UNIT)?),
        "Ns" => m.shininess = Some(scalar(keyword, rest, NON_NEGATIVE)?),
        "Ni" => {
            let ior = scalar(keyword, rest, NON_NEGATIVE)?;
            if ior == 0.0 {
                return Err(out_of_range(keyword, ior, "(0, ∞)"));
            }
            m.index_of_refraction = Some(ior);
        }
        "d" => m.dissolve = Some(scalar(keyword, rest, UNIT)?),
        "Tr" => m.dissolve = Some(1.0 - scalar(keyword, rest, UNIT)?),
        "illum" => {
            let v = scalar(keyword, rest, ("0 to 10", 0.0, 10.0))?;
            if v.fract() != 0.0 {
                return Err(out_of_range(keyword, v, "the integers 0 to 10"));
            }
            m.illumination = Some(v as u8);
        }
        _ => {
            if rest.is_empty() {
                return Err(Problem::MissingName { keyword });
            }
            let name = Some(lex::show(rest));
            if keyword == "bump" {
                m.bump_texture = name;
            } else {
                m.diffuse_texture = name;
            }
        }
    }
    Ok(())
}

fn out_of_range(keyword: &'static str, value: f32, range: &'static str) -> Problem {
    Problem::OutOfRange {
        keyword,
        value: f64::from(value),
        range,
    }
}

/// Finite values, each within `(words, lo, hi)`; returns how many were written into `out`.
fn values(
    keyword: &'static str,
    text: &[u8],
    (words, lo, hi): (&'static str, f32, f32),
    out: &mut [f32],
    expected: &'static str,
) -> Result<usize, Problem> {
    let mut n = 0;
    for token in lex::tokens(text) {
        let v = number(token, Element::Material)?;
        if !(lo..=hi).contains(&v) {
            return Err(out_of_range(keyword, v, words));
        }
        if let Some(slot) = out.get_mut(n) {
            *slot = v;
        }
        n += 1;
    }
    if n == 0 || n > out.len() {
        return Err(Problem::Arity {
            keyword,
            expected,
            found: n,
        });
    }
    Ok(n)
}

/// `r g b`, or one value for grey.
fn colour(
    keyword: &'static str,
    text: &[u8],
    range: (&'static str, f32, f32),
) -> Result<[f32; 3], Problem> {
    let mut c = [0.0; 3];
    match values(keyword, text, range, &mut c, "1 or 3 values (r [g b])")? {
        1 => Ok([c[0]; 3]),
        3 => Ok(c),
        found => Err(Problem::Arity {
            keyword,
            expected: "1 or 3 values (r [g b])",
            found,
        }),
    }
}

fn scalar(
    keyword: &'static str,
    text: &[u8],
    range: (&'static str, f32, f32),
) -> Result<f32, Problem> {
    let mut v = [0.0];
    values(keyword, text, range, &mut v, "1 value")?;
    Ok(v[0])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn err(text: &str) -> String {
        parse_mtl("m.mtl".as_ref(), text.as_bytes())
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn values_are_checked_with_their_line() {
        let cases = [
            (
                "newmtl a\nKd nan 0 0\n",
                "m.mtl:2: material value `nan` is not a finite number",
            ),
            (
                "newmtl a\n\nKe -1 0 0\n",
                "m.mtl:3: `Ke` value -1 is outside [0, ∞)",
            ),
            ("Kd 1 1 1\n", "m.mtl:1: `Kd` before any `newmtl`"),
            (
                "newmtl a\nKd 1 1\n",
                "m.mtl:2: `Kd` takes 1 or 3 values (r [g b]), found 2",
            ),
            (
                "newmtl a\nNi 0\n",
                "m.mtl:2: `Ni` value 0 is outside (0, ∞)",
            ),
            (
                "newmtl a\nillum 2.5\n",
                "m.mtl:2: `illum` value 2.5 is outside the integers 0 to 10",
            ),
            ("newmtl\n", "m.mtl:1: `newmtl` needs a name"),
            (
                "newmtl a\nd 0.5 \\\n 0.2\n",
                "m.mtl:2: `d` takes 1 value, found 2",
            ),
        ];
        for (text, want) in cases {
            assert_eq!(err(text), want, "{text:?}");
        }
    }

    #[test]
    fn later_definitions_replace_earlier_ones() {
        let lib = parse_mtl(
            "m.mtl".as_ref(),
            b"newmtl a\r\nKd 0.5\r\nnewmtl b\r\nTr 0.25\r\nnewmtl a\r\nKs 1 1 1\r\nmap_Kd tex/a b.png\r\n",
        )
        .unwrap();
        assert_eq!(lib.len(), 2);
        assert_eq!(
            (lib[0].name.as_str(), lib[0].line, lib[0].diffuse),
            ("a", 5, None)
        );
        assert_eq!(lib[0].specular, Some([1.0; 3]));
        assert_eq!(lib[0].diffuse_texture.as_deref(), Some("tex/a b.png"));
        assert_eq!(lib[1].dissolve, Some(0.75));
    }
}
