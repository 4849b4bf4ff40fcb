//! pbrt-v4's grammar: directives, their positional arguments and their parameter lists
//! (`"type name" value` or `"type name" [ values ]`), with `Include` and `Import` read in place.
//!
//! As pbrt-v4's `parse` (src/pbrt/parser.cpp): a parameter's value is one token or a bracketed
//! list; `bool` values may be bare or quoted; the old type names `point`, `vector`, `normal` and
//! `color` mean `point3`, `vector3`, `normal3` and `rgb`. Included files are found against the
//! directory of the file the import started from (pbrt's search directory), not the including
//! file's. `Import` is read as `Include`: pbrt-v4 only parses it on another thread.

use std::cell::Cell;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use super::Loc;
use super::tokenizer::{self, Kind, Token};

/// Includes nested deeper than this are taken for a cycle.
const MAX_INCLUDE_DEPTH: usize = 32;

/// A parse failure: where, and why.
pub type Error = (Loc, String);

/// A parameter's values, as its type reads them.
#[derive(Debug, Clone, PartialEq)]
pub enum Values {
    /// `integer`, `float`, `point2`, `point3`, `rgb`, `blackbody`, sampled `spectrum`, ….
    Nums(Vec<f64>),
    /// `string`, `texture`, a named `spectrum`.
    Strs(Vec<String>),
    /// `bool`.
    Bools(Vec<bool>),
}

/// One `"type name" values` parameter.
#[derive(Debug, Clone)]
pub struct Param {
    /// The declared type (`float`, `rgb`, `point3`, …; old names read as pbrt-v4 reads them).
    pub ty: String,
    /// The parameter's name.
    pub name: String,
    /// Its values.
    pub values: Values,
    /// Where its declaration starts.
    pub loc: Loc,
    /// Whether the importer read it (the rest are warned about).
    pub used: Cell<bool>,
}

/// A directive as written.
#[derive(Debug, Clone)]
pub struct Directive {
    /// Its name (`Shape`, `LookAt`, …).
    pub name: String,
    /// Where it starts.
    pub loc: Loc,
    /// Positional numbers (`Translate 1 2 3`, `Transform [ … ]`).
    pub nums: Vec<f64>,
    /// Positional strings (`Shape "sphere"`, `Texture "name" "spectrum" "imagemap"`).
    pub strs: Vec<String>,
    /// The parameter list.
    pub params: Vec<Param>,
}

/// What each directive takes: positional numbers (`Some(n)`: exactly n, bracketed or not),
/// positional strings, and whether a parameter list follows.
fn signature(name: &str) -> Option<(Option<usize>, usize, bool)> {
    Some(match name {
        "AttributeBegin" | "AttributeEnd" | "TransformBegin" | "TransformEnd" | "WorldBegin"
        | "WorldEnd" | "ObjectEnd" | "ReverseOrientation" | "Identity" => (None, 0, false),
        "Translate" | "Scale" => (Some(3), 0, false),
        "Rotate" => (Some(4), 0, false),
        "LookAt" => (Some(9), 0, false),
        "Transform" | "ConcatTransform" => (Some(16), 0, false),
        "TransformTimes" => (Some(2), 0, false),
        "CoordinateSystem" | "CoordSysTransform" | "Include" | "Import" | "NamedMaterial"
        | "ObjectBegin" | "ObjectInstance" | "ColorSpace" => (None, 1, false),
        "Camera" | "Film" | "Sampler" | "Integrator" | "PixelFilter" | "Accelerator" | "Shape"
        | "Material" | "MakeNamedMaterial" | "LightSource" | "AreaLightSource"
        | "MakeNamedMedium" | "Attribute" => (None, 1, true),
        "Texture" => (None, 3, true),
        // `Option "type name" value` is one parameter; `MediumInterface` one or two strings
        // and `ActiveTransform` a bare word: read below.
        "Option" | "MediumInterface" | "ActiveTransform" => (None, 0, false),
        _ => return None,
    })
}

/// Reads the file `path` and everything it includes into its directives, in order.
///
/// # Errors
/// The location and cause of the first problem: an unreadable file (located at the `Include`
/// naming it), a token out of place, a bad number, an unknown directive.
pub fn parse_file(path: &Path) -> Result<Vec<Directive>, Error> {
    let search = path.parent().map_or_else(PathBuf::new, Path::to_path_buf);
    let mut out = Vec::new();
    let root = Loc {
        file: Arc::from(path),
        line: 0,
        col: 0,
    };
    read_into(path, &root, &search, 0, &mut out)?;
    Ok(out)
}

/// Reads `path` (named at `from`) and appends its directives to `out`.
fn read_into(
    path: &Path,
    from: &Loc,
    search: &Path,
    depth: usize,
    out: &mut Vec<Directive>,
) -> Result<(), Error> {
    let text = crate::util::input::read_text(path).map_err(|e| {
        if from.line == 0 {
            let loc = Loc {
                line: e.position.map_or(0, |p| p.0),
                col: e.position.map_or(0, |p| p.1),
                ..from.clone()
            };
            (loc, e.message)
        } else {
            (from.clone(), format!("{}: {}", e.path.display(), e.message))
        }
    })?;
    let file: Arc<Path> = Arc::from(path);
    let tokens = tokenizer::tokenize(&file, &text)?;
    let mut p = Parser { tokens, at: 0 };
    while let Some(d) = p.directive()? {
        if d.name == "Include" || d.name == "Import" {
            if depth >= MAX_INCLUDE_DEPTH {
                return Err((
                    d.loc,
                    format!(
                        "{}s nested deeper than {MAX_INCLUDE_DEPTH}: a cycle?",
                        d.name
                    ),
                ));
            }
            let name = Path::new(&d.strs[0]);
            let target = if name.is_absolute() {
                name.to_owned()
            } else {
                search.join(name)
            };
            read_into(&target, &d.loc, search, depth + 1, out)?;
        } else {
            out.push(d);
        }
    }
    Ok(())
}

/// A cursor over one file's tokens.
struct Parser {
    tokens: Vec<Token>,
    at: usize,
}

impl Parser {
    fn peek(&self) -> Option<&Token> {
        self.tokens.get(self.at)
    }

    fn next(&mut self) -> Option<Token> {
        let t = self.tokens.get(self.at).cloned();
        self.at += usize::from(t.is_some());
        t
    }

    /// Where the file ends (the last token), for errors of something missing there.
    fn end(&self) -> Loc {
        self.tokens
            .last()
            .map(|t| t.loc.clone())
            .expect("called after a token")
    }

    /// The next directive, or `None` at the end of the file.
    fn directive(&mut self) -> Result<Option<Directive>, Error> {
        let Some(tok) = self.next() else {
            return Ok(None);
        };
        let Kind::Word(name) = tok.kind else {
            return Err((
                tok.loc,
                format!("expected a directive, found {}", describe(&tok.kind)),
            ));
        };
        let Some((nums, strs, params)) = signature(&name) else {
            return Err((tok.loc, format!("unknown directive `{name}`")));
        };
        let mut d = Directive {
            name,
            loc: tok.loc,
            nums: Vec::new(),
            strs: Vec::new(),
            params: Vec::new(),
        };
        if let Some(n) = nums {
            d.nums = self.numbers(n, &d)?;
        }
        for _ in 0..strs {
            d.strs.push(self.string(&d.name)?);
        }
        match d.name.as_str() {
            "Option" => d.params.push(self.param()?),
            "MediumInterface" => {
                d.strs.push(self.string("MediumInterface")?);
                if matches!(self.peek().map(|t| &t.kind), Some(Kind::Str(_))) {
                    d.strs.push(self.string("MediumInterface")?);
                }
            }
            "ActiveTransform" => match self.next() {
                Some(Token {
                    kind: Kind::Word(w),
                    ..
                }) if matches!(w.as_str(), "StartTime" | "EndTime" | "All") => d.strs.push(w),
                t => {
                    let loc = t.map_or_else(|| self.end(), |t| t.loc);
                    return Err((
                        loc,
                        "ActiveTransform takes StartTime, EndTime or All".into(),
                    ));
                }
            },
            _ => {}
        }
        if params {
            while matches!(self.peek().map(|t| &t.kind), Some(Kind::Str(_))) {
                d.params.push(self.param()?);
            }
        }
        Ok(Some(d))
    }

    /// A positional string argument of `directive`.
    fn string(&mut self, directive: &str) -> Result<String, Error> {
        match self.next() {
            Some(Token {
                kind: Kind::Str(s), ..
            }) => Ok(s),
            Some(t) => Err((
                t.loc,
                format!(
                    "{directive}: expected a quoted string, found {}",
                    describe(&t.kind)
                ),
            )),
            None => Err((
                self.end(),
                format!("{directive}: expected a quoted string at the end of the file"),
            )),
        }
    }

    /// Exactly `n` numbers, bracketed or not.
    fn numbers(&mut self, n: usize, d: &Directive) -> Result<Vec<f64>, Error> {
        let bracketed = matches!(self.peek().map(|t| &t.kind), Some(Kind::Open));
        if bracketed {
            self.next();
        }
        let mut out = Vec::with_capacity(n);
        while out.len() < n {
            match self.next() {
                Some(Token {
                    kind: Kind::Word(w),
                    loc,
                }) => out.push(number(&w, &loc)?),
                t => {
                    let loc = t.map_or_else(|| self.end(), |t| t.loc);
                    return Err((
                        loc,
                        format!("{} takes {n} numbers, found {}", d.name, out.len()),
                    ));
                }
            }
        }
        if bracketed {
            match self.next() {
                Some(Token {
                    kind: Kind::Close, ..
                }) => {}
                t => {
                    let loc = t.map_or_else(|| self.end(), |t| t.loc);
                    return Err((loc, format!("{} takes {n} numbers: expected `]`", d.name)));
                }
            }
        }
        Ok(out)
    }

    /// One `"type name" value` parameter.
    fn param(&mut self) -> Result<Param, Error> {
        let Some(Token {
            kind: Kind::Str(decl),
            loc,
        }) = self.next()
        else {
            let loc = self
                .tokens
                .get(self.at.saturating_sub(1))
                .map_or_else(|| self.end(), |t| t.loc.clone());
            return Err((loc, "expected a parameter declaration \"type name\"".into()));
        };
        let mut words = decl.split_whitespace();
        let (Some(ty), Some(name), None) = (words.next(), words.next(), words.next()) else {
            return Err((
                loc,
                format!("parameter declaration {decl:?} is not \"type name\""),
            ));
        };
        let ty = match ty {
            "point" => "point3",
            "vector" => "vector3",
            "normal" => "normal3",
            "color" => "rgb",
            t => t,
        };
        let raw = self.values(&loc, name)?;
        let values = match ty {
            "integer" | "float" | "point2" | "vector2" | "point3" | "vector3" | "normal3"
            | "rgb" | "blackbody" => Values::Nums(
                raw.iter()
                    .map(|(t, l)| as_number(t, l))
                    .collect::<Result<_, _>>()?,
            ),
            "bool" => Values::Bools(
                raw.iter()
                    .map(|(t, l)| as_bool(t, l))
                    .collect::<Result<_, _>>()?,
            ),
            "string" | "texture" => Values::Strs(
                raw.iter()
                    .map(|(t, l)| as_string(t, l))
                    .collect::<Result<_, _>>()?,
            ),
            "spectrum" if matches!(raw.first(), Some((Kind::Str(_), _))) => Values::Strs(
                raw.iter()
                    .map(|(t, l)| as_string(t, l))
                    .collect::<Result<_, _>>()?,
            ),
            "spectrum" => Values::Nums(
                raw.iter()
                    .map(|(t, l)| as_number(t, l))
                    .collect::<Result<_, _>>()?,
            ),
            other => return Err((loc, format!("unknown parameter type `{other}` in {decl:?}"))),
        };
        let per = match ty {
            "point2" | "vector2" => 2,
            "point3" | "vector3" | "normal3" | "rgb" => 3,
            _ => 1,
        };
        let n = match &values {
            Values::Nums(v) => v.len(),
            Values::Strs(v) => v.len(),
            Values::Bools(v) => v.len(),
        };
        if n == 0 || n % per != 0 {
            return Err((
                loc,
                format!("\"{ty} {name}\" needs a multiple of {per} values, found {n}"),
            ));
        }
        if ty == "integer"
            && matches!(&values, Values::Nums(v) if v.iter().any(|x| x.fract() != 0.0))
        {
            return Err((
                loc,
                format!("\"integer {name}\" has a value that is not an integer"),
            ));
        }
        Ok(Param {
            ty: ty.to_owned(),
            name: name.to_owned(),
            values,
            loc,
            used: Cell::new(false),
        })
    }

    /// The value tokens of a parameter: one, or a bracketed list.
    fn values(&mut self, decl: &Loc, name: &str) -> Result<Vec<(Kind, Loc)>, Error> {
        match self.next() {
            Some(Token {
                kind: Kind::Open, ..
            }) => {
                let mut out = Vec::new();
                loop {
                    match self.next() {
                        Some(Token {
                            kind: Kind::Close, ..
                        }) => return Ok(out),
                        Some(Token {
                            kind: Kind::Open,
                            loc,
                        }) => return Err((loc, format!("parameter {name:?}: `[` inside a list"))),
                        Some(t) => out.push((t.kind, t.loc)),
                        None => {
                            return Err((
                                decl.clone(),
                                format!("parameter {name:?}: list not closed (missing `]`)"),
                            ));
                        }
                    }
                }
            }
            Some(Token {
                kind: Kind::Close,
                loc,
            }) => Err((loc, format!("parameter {name:?}: `]` without `[`"))),
            Some(t) => Ok(vec![(t.kind, t.loc)]),
            None => Err((decl.clone(), format!("parameter {name:?} has no value"))),
        }
    }
}

/// How errors name a token.
fn describe(k: &Kind) -> String {
    match k {
        Kind::Str(s) => format!("the string {s:?}"),
        Kind::Open => "`[`".into(),
        Kind::Close => "`]`".into(),
        Kind::Word(w) => format!("`{}`", crate::util::msg::clip(w)),
    }
}

/// A finite number (pbrt reads them as `double`, then as `Float`).
fn number(w: &str, loc: &Loc) -> Result<f64, Error> {
    match w.parse::<f64>() {
        Ok(x) if x.is_finite() && (x as f32).is_finite() => Ok(x),
        Ok(_) => Err((
            loc.clone(),
            format!(
                "{} is not a finite number in 32-bit floating point",
                crate::util::msg::clip(w)
            ),
        )),
        Err(_) => Err((
            loc.clone(),
            format!("expected a number, found `{}`", crate::util::msg::clip(w)),
        )),
    }
}

fn as_number(k: &Kind, loc: &Loc) -> Result<f64, Error> {
    match k {
        Kind::Word(w) => number(w, loc),
        other => Err((
            loc.clone(),
            format!("expected a number, found {}", describe(other)),
        )),
    }
}

fn as_bool(k: &Kind, loc: &Loc) -> Result<bool, Error> {
    match k {
        Kind::Word(w) | Kind::Str(w) if w == "true" => Ok(true),
        Kind::Word(w) | Kind::Str(w) if w == "false" => Ok(false),
        other => Err((
            loc.clone(),
            format!("expected true or false, found {}", describe(other)),
        )),
    }
}

fn as_string(k: &Kind, loc: &Loc) -> Result<String, Error> {
    match k {
        Kind::Str(s) => Ok(s.clone()),
        other => Err((
            loc.clone(),
            format!("expected a quoted string, found {}", describe(other)),
        )),
    }
}
