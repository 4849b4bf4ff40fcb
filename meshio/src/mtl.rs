//! Wavefront MTL material libraries, read as carefully as OBJ files: regular files only,
//! memory-mapped, every number checked finite, errors with the MTL file's line.
//!
//! The renderer maps OBJ `usemtl` names to scene materials by name and falls back to these
//! colours. A colour with one value is grey (`Kd 0.5` = `Kd 0.5 0.5 0.5`); `Ka`, `Kd`, `Ks` and
//! `Tf` may also be written `xyz x y z` (CIE XYZ, kept as given) or `spectral file [factor]`
//! (ignored). `Tr` = 1 − `d`; `d -halo` reads as `d`. Read besides: `Ke`, `Ns`, `Ni`, `illum`,
//! the PBR extension's `Pr` (roughness) and `Pm` (metallic), and the texture maps `map_Ka`,
//! `map_Kd`, `map_Ks`, `map_Ns`, `map_Ke`, `map_d`, `map_bump` (also `map_Bump`, `bump`),
//! `norm` (also `map_Kn`: a normal map, kept apart from the bump map), `map_Pr` and `map_Pm`,
//! each a [`TextureMap`]: the file name as written (spaces and `\` included) after the options
//! `-clamp on|off`, `-bm mult`, `-s u [v [w]]`, `-o u [v [w]]` and `-imfchan r|g|b|m|l|z`;
//! `-blendu`, `-blendv`, `-cc`, `-boost`, `-texres`, `-type` (one value each), `-mm` (two) and
//! `-t` (one to three) are skipped. Unknown statements are ignored. When a name is defined twice,
//! the later definition wins (as in `tobj`). A UTF-8 byte-order mark is skipped, and UTF-16 text
//! (with its byte-order mark) is read as its UTF-8 equivalent.
//!
//! Real exporters write values outside the meaningful ranges, so a finite value out of range is
//! not an error but one [`Warning`] on its line, and is handled thus:
//! - colours `Ka`, `Kd`, `Ks`, `Tf`: each component clamped to [0, 1];
//! - emission `Ke`: components below 0 clamped to 0 (above 1 is fine: it is radiance);
//! - `Ns` below 0: clamped to 0;
//! - `Ni` ≤ 0 (exporters write `Ni 0`): dropped, the material has no index of refraction;
//! - `d` and `Tr` outside [0, 1]: clamped to [0, 1];
//! - `Pr` and `Pm` outside [0, 1]: clamped to [0, 1];
//! - `illum` other than an integer 0–10: dropped;
//! - a `newmtl` without a name: read, and no `usemtl` can use it.
//!
//! Errors remain for malformed numbers, NaN and infinite values, a statement without its values
//! (or with too many), a texture without a file name, a bad option value, a material statement
//! before any `newmtl`.
//!
//! ```
//! use metarender_meshio::parse_mtl;
//! let lib = parse_mtl("m.mtl".as_ref(), b"newmtl red\nKd 0.8 0.1 0.1\nd 0.5\nKs 1.5 0 0\n").unwrap();
//! assert_eq!(lib.materials[0].diffuse, Some([0.8, 0.1, 0.1]));
//! assert_eq!(lib.materials[0].dissolve, Some(0.5));
//! assert_eq!(lib.materials[0].specular, Some([1.0, 0.0, 0.0]));
//! assert_eq!(lib.warnings[0].line, 4);
//! assert_eq!(lib.warnings[0].to_string(), "`Ks` value 1.5 is outside [0, 1]; clamped to 1");
//! let e = parse_mtl("m.mtl".as_ref(), b"newmtl red\nKd 0.5 nan 0\n").unwrap_err();
//! assert_eq!(e.to_string(), "m.mtl:2: material value `nan` is not a finite number");
//! ```

use std::fmt;
use std::path::Path;

use crate::error::{Element, MeshError, Problem};
use crate::lex::{self, Lines};
use crate::obj::number;
use crate::source::Source;

/// One texture map statement (`map_Kd`, `bump`, `norm`, …).
#[derive(Debug, Clone, PartialEq)]
pub struct TextureMap {
    /// The file name as written, options removed (it may contain spaces and `\`).
    pub path: String,
    /// `-clamp on`.
    pub clamp: bool,
    /// `-bm mult` (1 when absent).
    pub bump_multiplier: f32,
    /// `-s u v w` (missing components 1).
    pub scale: [f32; 3],
    /// `-o u v w` (missing components 0).
    pub offset: [f32; 3],
    /// `-imfchan r|g|b|m|l|z`, as the byte.
    pub channel: Option<u8>,
}

impl TextureMap {
    /// The map of `path` with every option at its default.
    pub fn new(path: impl Into<String>) -> Self {
        TextureMap {
            path: path.into(),
            clamp: false,
            bump_multiplier: 1.0,
            scale: [1.0; 3],
            offset: [0.0; 3],
            channel: None,
        }
    }
}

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
    /// `Pr` (PBR extension).
    pub roughness: Option<f32>,
    /// `Pm` (PBR extension).
    pub metallic: Option<f32>,
    /// `map_Ka`.
    pub ambient_texture: Option<TextureMap>,
    /// `map_Kd`.
    pub diffuse_texture: Option<TextureMap>,
    /// `map_Ks`.
    pub specular_texture: Option<TextureMap>,
    /// `map_Ns`.
    pub shininess_texture: Option<TextureMap>,
    /// `map_Ke`.
    pub emission_texture: Option<TextureMap>,
    /// `map_d`.
    pub alpha_texture: Option<TextureMap>,
    /// `map_bump`, `map_Bump` or `bump`.
    pub bump_texture: Option<TextureMap>,
    /// `norm` or `map_Kn` (a tangent-space normal map).
    pub normal_texture: Option<TextureMap>,
    /// `map_Pr`.
    pub roughness_texture: Option<TextureMap>,
    /// `map_Pm`.
    pub metallic_texture: Option<TextureMap>,
}

/// A value that was read leniently: what was wrong on which line, and what was done instead.
/// It displays as the message alone; the caller prefixes the file (`path:line: message`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Warning {
    /// The 1-based line (the first physical line of a continued statement).
    pub line: u64,
    /// What was wrong and what was done, e.g. "`Ni` value 0 is outside (0, ∞); ignored".
    pub message: String,
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

/// The materials of one MTL file and the warnings about values read leniently.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MtlLibrary {
    /// The definitions, in file order (a name defined again replaces the earlier one in place).
    pub materials: Vec<Material>,
    /// One per out-of-range value, in line order.
    pub warnings: Vec<Warning>,
}

/// Reads the MTL file at `path` (a regular file, memory-mapped).
///
/// # Errors
/// [`MeshError`] for a file that cannot be mapped or is not a regular file, and for the first
/// malformed line, with its number.
pub fn load_mtl(path: &Path) -> Result<MtlLibrary, MeshError> {
    let source = Source::open(path)?;
    parse_mtl(path, source.bytes())
}

/// Parses MTL text; `path` only names the file in errors. Materials come in file order; a
/// name defined again replaces the earlier definition in place.
///
/// # Errors
/// [`MeshError::Line`] for the first malformed line.
pub fn parse_mtl(path: &Path, bytes: &[u8]) -> Result<MtlLibrary, MeshError> {
    let text = lex::utf8(bytes);
    let mut lib = MtlLibrary::default();
    let mut current = None;
    for line in Lines::new(&text, 1) {
        let warning = statement(&mut lib.materials, &mut current, &line.text, line.number)
            .map_err(|problem| MeshError::Line {
                path: path.to_owned(),
                line: line.number,
                problem,
            })?;
        if let Some(message) = warning {
            lib.warnings.push(Warning {
                line: line.number,
                message,
            });
        }
    }
    Ok(lib)
}

/// A range in words and as inclusive bounds.
type Range = (&'static str, f32, f32);
const UNIT: Range = ("[0, 1]", 0.0, 1.0);
const NON_NEGATIVE: Range = ("[0, ∞)", 0.0, f32::INFINITY);
const ANY: Range = ("any", f32::NEG_INFINITY, f32::INFINITY);

/// A warning message, if any.
type Warned = Option<String>;

/// Applies one statement; `current` is the index of the material being defined.
fn statement(
    materials: &mut Vec<Material>,
    current: &mut Option<usize>,
    text: &[u8],
    line: u64,
) -> Result<Warned, Problem> {
    let Some((key, rest)) = lex::keyword(text) else {
        return Ok(None);
    };
    if key == b"newmtl" {
        // A nameless material (assimp's `empty_mat.mtl`) is read, and nothing can use it.
        let warned = rest
            .is_empty()
            .then(|| "`newmtl` without a name: no `usemtl` can use this material".to_string());
        let fresh = Material {
            name: lex::show(rest),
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
        return Ok(warned);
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
        b"Pr" => "Pr",
        b"Pm" => "Pm",
        b"map_Ka" => "map_Ka",
        b"map_Kd" => "map_Kd",
        b"map_Ks" => "map_Ks",
        b"map_Ns" => "map_Ns",
        b"map_Ke" => "map_Ke",
        b"map_d" => "map_d",
        b"map_bump" | b"map_Bump" | b"bump" => "bump",
        b"norm" | b"map_Kn" => "norm",
        b"map_Pr" => "map_Pr",
        b"map_Pm" => "map_Pm",
        _ => return Ok(None),
    };
    let Some(m) = current.and_then(|i| materials.get_mut(i)) else {
        return Err(Problem::NoCurrentMaterial {
            keyword: lex::show(key),
        });
    };
    let mut warned = None;
    let w = &mut warned;
    match keyword {
        "Ka" => set(&mut m.ambient, colour(keyword, rest, UNIT, w)?),
        "Kd" => set(&mut m.diffuse, colour(keyword, rest, UNIT, w)?),
        "Ks" => set(&mut m.specular, colour(keyword, rest, UNIT, w)?),
        "Tf" => set(&mut m.transmission, colour(keyword, rest, UNIT, w)?),
        "Ke" => set(&mut m.emission, colour(keyword, rest, NON_NEGATIVE, w)?),
        "Ns" => m.shininess = Some(scalar(keyword, rest, NON_NEGATIVE, w)?),
        "Ni" => {
            let ior = scalar(keyword, rest, ANY, w)?;
            m.index_of_refraction = (ior > 0.0).then_some(ior);
            if ior <= 0.0 {
                *w = Some(format!("`Ni` value {ior} is outside (0, ∞); ignored"));
            }
        }
        "d" => {
            let rest = rest.strip_prefix(b"-halo").unwrap_or(rest);
            m.dissolve = Some(scalar(keyword, rest, UNIT, w)?);
        }
        "Tr" => m.dissolve = Some(1.0 - scalar(keyword, rest, UNIT, w)?),
        "Pr" => m.roughness = Some(scalar(keyword, rest, UNIT, w)?),
        "Pm" => m.metallic = Some(scalar(keyword, rest, UNIT, w)?),
        "illum" => {
            let v = scalar(keyword, rest, ANY, w)?;
            let valid = (0.0..=10.0).contains(&v) && v.fract() == 0.0;
            // In range and integral: the conversion is exact.
            m.illumination = valid.then_some(v as u8);
            if !valid {
                *w = Some(format!(
                    "`illum` value {v} is outside the integers 0 to 10; ignored"
                ));
            }
        }
        _ => {
            let map = Some(texture(keyword, rest)?);
            let slot = match keyword {
                "map_Ka" => &mut m.ambient_texture,
                "map_Kd" => &mut m.diffuse_texture,
                "map_Ks" => &mut m.specular_texture,
                "map_Ns" => &mut m.shininess_texture,
                "map_Ke" => &mut m.emission_texture,
                "map_d" => &mut m.alpha_texture,
                "bump" => &mut m.bump_texture,
                "norm" => &mut m.normal_texture,
                "map_Pr" => &mut m.roughness_texture,
                _ => &mut m.metallic_texture,
            };
            *slot = map;
        }
    }
    Ok(warned)
}

/// Sets `slot` to `value` when there is one (a spectral colour leaves it as it was).
fn set(slot: &mut Option<[f32; 3]>, value: Option<[f32; 3]>) {
    if value.is_some() {
        *slot = value;
    }
}

/// Finite values into `out`; returns how many there are (at least 1 and at most `out.len()`).
fn values(
    keyword: &'static str,
    text: &[u8],
    out: &mut [f32],
    expected: &'static str,
) -> Result<usize, Problem> {
    let mut n = 0;
    for token in lex::tokens(text) {
        let v = number(token, Element::Material)?;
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

/// Clamps `values` into `(words, lo, hi)`; the warning names the first value outside.
fn clamp(keyword: &'static str, values: &mut [f32], (words, lo, hi): Range, warned: &mut Warned) {
    if let Some(&v) = values.iter().find(|v| !(lo..=hi).contains(*v)) {
        let to = v.clamp(lo, hi);
        *warned = Some(format!(
            "`{keyword}` value {v} is outside {words}; clamped to {to}"
        ));
        for v in values {
            *v = v.clamp(lo, hi);
        }
    }
}

/// `r g b`, one value for grey, `xyz x [y z]` (as given) or `spectral file [factor]` (`None`).
fn colour(
    keyword: &'static str,
    text: &[u8],
    range: Range,
    warned: &mut Warned,
) -> Result<Option<[f32; 3]>, Problem> {
    const EXPECTED: &str = "1 or 3 values (r [g b]), `xyz x [y z]` or `spectral file`";
    let (text, range) = match lex::tokens(text).next() {
        Some(b"spectral") => {
            return match lex::tokens(text).nth(1) {
                Some(_) => Ok(None),
                None => Err(Problem::MissingName { keyword }),
            };
        }
        Some(b"xyz") => (&text[3..], ANY),
        _ => (text, range),
    };
    let mut c = [0.0; 3];
    match values(keyword, text, &mut c, EXPECTED)? {
        1 => c = [c[0]; 3],
        3 => {}
        found => {
            return Err(Problem::Arity {
                keyword,
                expected: EXPECTED,
                found,
            });
        }
    }
    clamp(keyword, &mut c, range, warned);
    Ok(Some(c))
}

/// One value, clamped into `range`.
fn scalar(
    keyword: &'static str,
    text: &[u8],
    range: Range,
    warned: &mut Warned,
) -> Result<f32, Problem> {
    let mut v = [0.0];
    values(keyword, text, &mut v, "1 value")?;
    clamp(keyword, &mut v, range, warned);
    Ok(v[0])
}

/// The options of texture statements: name, fewest and most values, the count in words.
const OPTIONS: [(&str, usize, usize, &str); 13] = [
    ("-blendu", 1, 1, "on or off"),
    ("-blendv", 1, 1, "on or off"),
    ("-bm", 1, 1, "1 value"),
    ("-boost", 1, 1, "1 value"),
    ("-cc", 1, 1, "on or off"),
    ("-clamp", 1, 1, "on or off"),
    ("-imfchan", 1, 1, "one of r, g, b, m, l, z"),
    ("-mm", 2, 2, "2 values (base gain)"),
    ("-o", 1, 3, "1 to 3 values (u [v [w]])"),
    ("-s", 1, 3, "1 to 3 values (u [v [w]])"),
    ("-t", 1, 3, "1 to 3 values (u [v [w]])"),
    ("-texres", 1, 1, "1 value"),
    ("-type", 1, 1, "1 value"),
];

/// The first whitespace-separated token of `text` and the text after it.
fn split_token(text: &[u8]) -> Option<(&[u8], &[u8])> {
    let text = text.trim_ascii_start();
    let end = text
        .iter()
        .position(u8::is_ascii_whitespace)
        .unwrap_or(text.len());
    (end > 0).then(|| text.split_at(end))
}

/// `[options] file`: the options applied, the rest (trimmed) as the file name.
fn texture(keyword: &'static str, mut text: &[u8]) -> Result<TextureMap, Problem> {
    let mut map = TextureMap::new(String::new());
    while let Some((option, mut rest)) = split_token(text) {
        let Some(&(option, fewest, most, expected)) =
            OPTIONS.iter().find(|o| o.0.as_bytes() == option)
        else {
            break;
        };
        let mut args: Vec<&[u8]> = Vec::with_capacity(most);
        while args.len() < most {
            let Some((arg, after)) = split_token(rest) else {
                break;
            };
            // Beyond the required values, only numbers belong to the option.
            if args.len() >= fewest && lex::parse_f32(arg).is_none() {
                break;
            }
            args.push(arg);
            rest = after;
        }
        if args.len() < fewest {
            return Err(Problem::Arity {
                keyword: option,
                expected,
                found: args.len(),
            });
        }
        let bad = |arg: &[u8]| Problem::OptionValue {
            option,
            expected,
            found: lex::show(arg),
        };
        let on_off = |arg: &[u8]| match arg {
            b"on" => Ok(true),
            b"off" => Ok(false),
            _ => Err(bad(arg)),
        };
        let numbers = |out: &mut [f32; 3]| -> Result<(), Problem> {
            for (slot, arg) in out.iter_mut().zip(&args) {
                *slot = number(arg, Element::Material)?;
            }
            Ok(())
        };
        match option {
            "-clamp" => map.clamp = on_off(args[0])?,
            "-blendu" | "-blendv" | "-cc" => {
                on_off(args[0])?;
            }
            "-bm" => map.bump_multiplier = number(args[0], Element::Material)?,
            "-s" => numbers(&mut map.scale)?,
            "-o" => numbers(&mut map.offset)?,
            "-imfchan" => match args[0] {
                [c @ (b'r' | b'g' | b'b' | b'm' | b'l' | b'z')] => map.channel = Some(*c),
                other => return Err(bad(other)),
            },
            _ => {}
        }
        text = rest;
    }
    let path = text.trim_ascii();
    if path.is_empty() {
        return Err(Problem::MissingName { keyword });
    }
    map.path = lex::show(path);
    Ok(map)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> MtlLibrary {
        parse_mtl("m.mtl".as_ref(), text.as_bytes()).unwrap()
    }

    fn err(text: &str) -> String {
        parse_mtl("m.mtl".as_ref(), text.as_bytes())
            .unwrap_err()
            .to_string()
    }

    fn one(text: &str) -> Material {
        let lib = parse(text);
        assert!(lib.warnings.is_empty(), "{:?}", lib.warnings);
        lib.materials.into_iter().next().unwrap()
    }

    #[test]
    fn malformed_values_are_errors_with_their_line() {
        let cases = [
            (
                "newmtl a\nKd nan 0 0\n",
                "m.mtl:2: material value `nan` is not a finite number",
            ),
            (
                "newmtl a\nNi inf\n",
                "m.mtl:2: material value `inf` is not a finite number",
            ),
            (
                "newmtl a\n\nKe 1 x 0\n",
                "m.mtl:3: malformed number `x` in a material",
            ),
            ("Kd 1 1 1\n", "m.mtl:1: `Kd` before any `newmtl`"),
            (
                "newmtl a\nKd 1 1\n",
                "m.mtl:2: `Kd` takes 1 or 3 values (r [g b]), `xyz x [y z]` or `spectral file`, found 2",
            ),
            ("newmtl a\nNs\n", "m.mtl:2: `Ns` takes 1 value, found 0"),
            ("newmtl a\nPr\n", "m.mtl:2: `Pr` takes 1 value, found 0"),
            (
                "newmtl a\nd 0.5 \\\n 0.2\n",
                "m.mtl:2: `d` takes 1 value, found 2",
            ),
            ("newmtl a\nmap_Kd\n", "m.mtl:2: `map_Kd` needs a name"),
            (
                "newmtl a\nmap_Kd -s 2 2\n",
                "m.mtl:2: `map_Kd` needs a name",
            ),
            ("newmtl a\nTf spectral\n", "m.mtl:2: `Tf` needs a name"),
            (
                "newmtl a\nmap_Kd -clamp maybe t.png\n",
                "m.mtl:2: `-clamp` takes on or off, found `maybe`",
            ),
            (
                "newmtl a\nmap_Kd -imfchan q t.png\n",
                "m.mtl:2: `-imfchan` takes one of r, g, b, m, l, z, found `q`",
            ),
            (
                "newmtl a\nbump -bm x t.png\n",
                "m.mtl:2: malformed number `x` in a material",
            ),
            (
                "newmtl a\nmap_Kd -mm 1\n",
                "m.mtl:2: `-mm` takes 2 values (base gain), found 1",
            ),
            (
                "newmtl a\nmap_Kd -o\n",
                "m.mtl:2: `-o` takes 1 to 3 values (u [v [w]]), found 0",
            ),
        ];
        for (text, want) in cases {
            assert_eq!(err(text), want, "{text:?}");
        }
    }

    #[test]
    fn out_of_range_values_warn_once_and_are_fixed() {
        let lib = parse(
            "newmtl a\nKd 1.5 -0.5 0.5\nKa 2\nKs 0 0 -1\nTf 1 1 3\nKe -1 2 0.5\nNs -3\nNi 0\nd 1.25\nTr -0.5\nPr 2\nPm -1\nillum 12\n",
        );
        let m = &lib.materials[0];
        assert_eq!(m.diffuse, Some([1.0, 0.0, 0.5]));
        assert_eq!(m.ambient, Some([1.0; 3]));
        assert_eq!(m.specular, Some([0.0; 3]));
        assert_eq!(m.transmission, Some([1.0; 3]));
        assert_eq!(m.emission, Some([0.0, 2.0, 0.5]));
        assert_eq!(m.shininess, Some(0.0));
        assert_eq!(m.index_of_refraction, None);
        assert_eq!(m.dissolve, Some(1.0), "Tr -0.5 is Tr 0, d 1");
        assert_eq!(
            (m.roughness, m.metallic, m.illumination),
            (Some(1.0), Some(0.0), None)
        );
        let got: Vec<(u64, &str)> = lib
            .warnings
            .iter()
            .map(|w| (w.line, w.message.as_str()))
            .collect();
        assert_eq!(
            got,
            [
                (2, "`Kd` value 1.5 is outside [0, 1]; clamped to 1"),
                (3, "`Ka` value 2 is outside [0, 1]; clamped to 1"),
                (4, "`Ks` value -1 is outside [0, 1]; clamped to 0"),
                (5, "`Tf` value 3 is outside [0, 1]; clamped to 1"),
                (6, "`Ke` value -1 is outside [0, ∞); clamped to 0"),
                (7, "`Ns` value -3 is outside [0, ∞); clamped to 0"),
                (8, "`Ni` value 0 is outside (0, ∞); ignored"),
                (9, "`d` value 1.25 is outside [0, 1]; clamped to 1"),
                (10, "`Tr` value -0.5 is outside [0, 1]; clamped to 0"),
                (11, "`Pr` value 2 is outside [0, 1]; clamped to 1"),
                (12, "`Pm` value -1 is outside [0, 1]; clamped to 0"),
                (
                    13,
                    "`illum` value 12 is outside the integers 0 to 10; ignored"
                ),
            ]
        );
        let lib = parse("newmtl a\nNi -1.5\nillum 2.5\nKe 5 5 5\nNi 1.5\nillum 2\n");
        assert_eq!(lib.warnings.len(), 2);
        assert_eq!(
            lib.warnings[0].to_string(),
            "`Ni` value -1.5 is outside (0, ∞); ignored"
        );
        assert_eq!(lib.warnings[1].line, 3);
        let m = &lib.materials[0];
        assert_eq!(m.emission, Some([5.0; 3]), "radiance above 1 is fine");
        assert_eq!(
            (m.index_of_refraction, m.illumination),
            (Some(1.5), Some(2))
        );
    }

    #[test]
    fn scalar_keys_and_colour_forms() {
        let m = one(
            "newmtl a\nNs 96\nNi 1.45\nd -halo 0.25\nillum 7\nPr 0.3\nPm 1\nKs 0.5\nTf xyz 0.9 1.2 0.3\nKa xyz 2\nKd 0.1 0.2 0.3\nKd spectral ident.rfl 1.0\n",
        );
        assert_eq!(
            (
                m.shininess,
                m.index_of_refraction,
                m.dissolve,
                m.illumination
            ),
            (Some(96.0), Some(1.45), Some(0.25), Some(7))
        );
        assert_eq!((m.roughness, m.metallic), (Some(0.3), Some(1.0)));
        assert_eq!(m.specular, Some([0.5; 3]));
        assert_eq!(m.transmission, Some([0.9, 1.2, 0.3]), "xyz as given");
        assert_eq!(m.ambient, Some([2.0; 3]));
        assert_eq!(m.diffuse, Some([0.1, 0.2, 0.3]), "spectral is ignored");
        assert_eq!(one("newmtl a\nTf spectral t.rfl\n").transmission, None);
    }

    #[test]
    fn every_texture_key_has_its_slot() {
        let m = one(
            "newmtl a\nmap_Ka ka.png\nmap_Kd kd.png\nmap_Ks ks.png\nmap_Ns ns.png\nmap_Ke ke.png\n\
             map_d d.png\nbump b.png\nnorm n.png\nmap_Pr pr.png\nmap_Pm pm.png\n",
        );
        let path = |t: &Option<TextureMap>| t.as_ref().map(|t| t.path.clone());
        let got = [
            &m.ambient_texture,
            &m.diffuse_texture,
            &m.specular_texture,
            &m.shininess_texture,
            &m.emission_texture,
            &m.alpha_texture,
            &m.bump_texture,
            &m.normal_texture,
            &m.roughness_texture,
            &m.metallic_texture,
        ]
        .map(path);
        let want = [
            "ka.png", "kd.png", "ks.png", "ns.png", "ke.png", "d.png", "b.png", "n.png", "pr.png",
            "pm.png",
        ]
        .map(|s| Some(s.to_owned()));
        assert_eq!(got, want);
        assert_eq!(m.diffuse_texture, Some(TextureMap::new("kd.png")));
        for (text, bump, normal) in [
            ("map_bump x.png", Some("x.png"), None),
            ("map_Bump x.png", Some("x.png"), None),
            ("map_Kn x.png", None, Some("x.png")),
        ] {
            let m = one(&format!("newmtl a\n{text}\n"));
            assert_eq!(
                (path(&m.bump_texture), path(&m.normal_texture)),
                (bump.map(String::from), normal.map(String::from)),
                "{text}"
            );
        }
    }

    #[test]
    fn texture_options_are_read_or_skipped() {
        let m = one("newmtl a\nmap_Kd -clamp on -s 2 2 1 tex\\a b.png\n");
        let t = m.diffuse_texture.unwrap();
        assert_eq!(t.path, "tex\\a b.png");
        assert!(t.clamp);
        assert_eq!(t.scale, [2.0, 2.0, 1.0]);
        assert_eq!(
            (t.offset, t.bump_multiplier, t.channel),
            ([0.0; 3], 1.0, None)
        );

        let m = one("newmtl a\nbump -bm 0.3 -imfchan l -o 0.5 -s 3 -clamp off  b.tga \n");
        let t = m.bump_texture.unwrap();
        assert_eq!(t.path, "b.tga");
        assert_eq!(
            (t.bump_multiplier, t.channel, t.clamp),
            (0.3, Some(b'l'), false)
        );
        assert_eq!(t.offset, [0.5, 0.0, 0.0]);
        assert_eq!(t.scale, [3.0, 1.0, 1.0]);

        let m = one(
            "newmtl a\nmap_Ks -blendu off -blendv on -cc on -mm 0 1 -t 0.1 0.2 -texres 512 -boost 2 -type sphere -o 1 2 3 s.png\n",
        );
        let t = m.specular_texture.unwrap();
        assert_eq!((t.path.as_str(), t.offset), ("s.png", [1.0, 2.0, 3.0]));
        // A file name that follows fewer than three values is not taken for one.
        let t = one("newmtl a\nmap_d -s 2 2 1.png\n").alpha_texture.unwrap();
        assert_eq!((t.path.as_str(), t.scale), ("1.png", [2.0, 2.0, 1.0]));
        // Not an option: the start of the file name.
        let t = one("newmtl a\nnorm -x.png\n").normal_texture.unwrap();
        assert_eq!(t.path, "-x.png");
    }

    #[test]
    fn later_definitions_replace_earlier_ones_and_a_bom_is_skipped() {
        let lib = parse(
            "\u{feff}newmtl a\r\nKd 0.5\r\nnewmtl b\r\nTr 0.25\r\nnewmtl a\r\nKs 1 1 1\r\nmap_Kd tex/a b.png\r\n",
        );
        let lib = lib.materials;
        assert_eq!(lib.len(), 2);
        assert_eq!(
            (lib[0].name.as_str(), lib[0].line, lib[0].diffuse),
            ("a", 5, None)
        );
        assert_eq!(lib[0].specular, Some([1.0; 3]));
        assert_eq!(
            lib[0].diffuse_texture.as_ref().map(|t| t.path.as_str()),
            Some("tex/a b.png")
        );
        assert_eq!(lib[1].dissolve, Some(0.75));
    }
}
