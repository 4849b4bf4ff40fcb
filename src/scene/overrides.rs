//! `--set KEY=VALUE`: overrides spliced into a scene file's TOML text before it is read.
//!
//! A key is a dotted path into the scene: `render.spp`, `camera.eye`, and, in the arrays of
//! tables, an element by its `name` (or its 0-based index): `objects.cloak.outer_radius`,
//! `lights.key.intensity`, `materials.red.reflectance`. The value is a TOML value (`64`,
//! `[1, 2, 3]`, `"direct"`); a bare word such as `direct` is taken as a string.
//!
//! Each override replaces the value that is there, or inserts `key = value` into the deepest
//! table of its path that exists. The resulting text is then read like any scene file, so every
//! check applies; [`Resolved::error`] maps a position back to the file, or names the override
//! when the position lies in text an override wrote:
//! `scene.toml: --set render.spp=0: render.spp must be positive`, or, in a table an importer
//! translated ([`resolve_translated`], [`Resolved::append`]), locates it at the directive or
//! element it came from: `scene.pbrt:7:1: Texture "t" "spectrum" "imagemap": … corrupt image`.
//!
//! [`Resolved::hash`] hashes the resolved document's values (not its layout or comments), the
//! settings hash that outputs record.
//!
//! ```
//! use metarender::scene::overrides::{Override, resolve_text};
//! let set = Override::parse("render.spp=64").unwrap();
//! let r = resolve_text("s.toml".as_ref(), "[render]\nspp = 4\n".into(), &[set]).unwrap();
//! assert_eq!(r.text, "[render]\nspp = 64\n");
//! ```

use std::ops::Range;
use std::path::Path;

use sha2::{Digest, Sha256};
use toml::de::{DeTable, DeValue};

use super::error::{SceneError, line_col};
use super::translated::{Source, Translated};

/// The arrays of tables whose elements a key addresses by name, with the noun for one element.
const NAMED: [(&str, &str); 3] = [
    ("objects", "object"),
    ("lights", "light"),
    ("materials", "material"),
];

/// One `KEY=VALUE` override.
#[derive(Debug, Clone, PartialEq)]
pub struct Override {
    /// The dotted key, split.
    pub key: Vec<String>,
    /// The value, as TOML text.
    pub value: String,
    /// How messages name it: `--set render.spp=64`, or where a batch job took it from.
    pub origin: String,
}

/// An override that cannot be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{origin}: {message}")]
pub struct OverrideError {
    /// The argument, as messages name it.
    pub origin: String,
    /// What is wrong.
    pub message: String,
}

impl Override {
    /// Reads a command line's `KEY=VALUE`.
    ///
    /// # Errors
    /// [`OverrideError`] when there is no `=`, the key has an empty part, or the value is not
    /// a TOML value.
    pub fn parse(arg: &str) -> Result<Override, OverrideError> {
        let origin = format!("--set {arg}");
        let Some((key, value)) = arg.split_once('=') else {
            return Err(OverrideError {
                origin,
                message: "expected KEY=VALUE, e.g. render.spp=64".into(),
            });
        };
        let value = parse_value(value.trim()).map_err(|message| OverrideError {
            origin: origin.clone(),
            message,
        })?;
        Override::new(key.trim(), &value, origin)
    }

    /// An override of `key` by `value`, named `origin` in messages.
    ///
    /// # Errors
    /// [`OverrideError`] when the key has an empty part.
    pub fn new(key: &str, value: &toml::Value, origin: String) -> Result<Override, OverrideError> {
        let parts: Vec<String> = key.split('.').map(str::to_owned).collect();
        if parts.iter().any(String::is_empty) {
            return Err(OverrideError {
                origin,
                message: format!("{key:?} is not a dotted key such as render.spp"),
            });
        }
        Ok(Override {
            key: parts,
            value: value.to_string(),
            origin,
        })
    }

    /// The dotted key.
    pub fn key(&self) -> String {
        self.key.join(".")
    }
}

/// Reads a TOML value; a bare word that is not one is a string.
///
/// # Errors
/// A message when `text` is neither.
pub fn parse_value(text: &str) -> Result<toml::Value, String> {
    match toml::from_str::<toml::Table>(&format!("v = {text}")) {
        // More than `v`: text after a line break would be read as further keys and dropped.
        Ok(t) if t.len() > 1 => Err(format!(
            "{:?} is more than one value (text after a line break?)",
            crate::util::msg::clip(text)
        )),
        Ok(mut t) => t.remove("v").ok_or_else(|| "no value".to_string()),
        Err(_)
            if !text.is_empty()
                && text
                    .chars()
                    .all(|c| c.is_alphanumeric() || c == '-' || c == '_') =>
        {
            Ok(toml::Value::String(text.to_owned()))
        }
        Err(e) => Err(format!(
            "{:?} is not a TOML value ({})",
            crate::util::msg::clip(text),
            e.message().trim_end()
        )),
    }
}

/// A scene file's text with the overrides applied, and where each part of it came from.
#[derive(Debug, Clone, PartialEq)]
pub struct Resolved {
    /// The text as read, overrides applied.
    pub text: String,
    /// The file as written.
    original: String,
    /// The parts of `text`, in order, covering it.
    parts: Vec<Part>,
    /// The overrides' names, indexed by [`Origin::Set`].
    origins: Vec<String>,
    /// Where the translated tables came from, indexed by [`Origin::Translated`].
    sources: Vec<Source>,
}

/// A stretch of the resolved text.
#[derive(Debug, Clone, PartialEq)]
struct Part {
    /// Where it is in the resolved text.
    range: Range<usize>,
    origin: Origin,
}

/// Where a stretch of resolved text came from.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Origin {
    /// The file, from this offset on.
    File(usize),
    /// The override with this index.
    Set(usize),
    /// A translated table (or a part of one) from the source with this index.
    Translated(usize),
}

impl Resolved {
    /// A scene error at `span` of the resolved text: at its line and column in the file, or
    /// naming the override that wrote it (no position for an empty span: a default value).
    ///
    /// A span that holds text an override wrote (a whole table, as in "camera: eye, look_at
    /// and up must span a frame") names the overrides in it rather than the table's line: the
    /// file alone was not what was read there. A span in a translated table is located at its
    /// source, in that file, after the phrase naming what was translated.
    pub fn error(&self, path: &Path, span: Range<usize>, message: impl Into<String>) -> SceneError {
        let message = message.into();
        let at = span.start;
        let part = self
            .parts
            .iter()
            .find(|p| p.range.contains(&at))
            .or(self.parts.last());
        // The overrides, and then the translations, whose text lies within the span (a
        // table's: its header and body), as messages name them.
        let reach = self.table_extent(&span).unwrap_or(span.clone());
        let (mut sets, mut translated): (Vec<&str>, Vec<&Source>) = (Vec::new(), Vec::new());
        for p in &self.parts {
            if reach.start <= p.range.start && p.range.end <= reach.end {
                match p.origin {
                    Origin::Set(i) if !sets.contains(&self.origins[i].as_str()) => {
                        sets.push(&self.origins[i]);
                    }
                    Origin::Translated(k) if !translated.contains(&&self.sources[k]) => {
                        translated.push(&self.sources[k]);
                    }
                    _ => {}
                }
            }
        }
        let at_source = |s: &Source| SceneError {
            path: s.file.clone(),
            position: s.position,
            message: format!("{}: {message}", s.what),
        };
        let (position, message) = match part.map(|p| (p.range.start, p.origin)) {
            _ if span.end == 0 => (None, message),
            Some((_, Origin::Set(i))) => (None, format!("{}: {message}", self.origins[i])),
            _ if !sets.is_empty() => (None, format!("{}: {message}", sets.join(", "))),
            Some((_, Origin::Translated(k))) => return at_source(&self.sources[k]),
            _ if translated.len() == 1 => return at_source(translated[0]),
            _ if !translated.is_empty() => {
                let names: Vec<String> = translated.iter().map(ToString::to_string).collect();
                (None, format!("{}: {message}", names.join(", ")))
            }
            Some((start, Origin::File(o))) => {
                (Some(line_col(&self.original, o + at - start)), message)
            }
            None => (Some(line_col(&self.original, at)), message),
        };
        SceneError {
            path: path.to_owned(),
            position,
            message,
        }
    }

    /// Appends `other.text[from..]` (a translation's tables, overrides applied: text that is
    /// all translated or written by overrides), keeping where each part of it came from.
    pub fn append(&mut self, other: &Resolved, from: usize) {
        let shift = self.text.len();
        self.text.push_str(&other.text[from..]);
        let (sets, sources) = (self.origins.len(), self.sources.len());
        for p in other.parts.iter().filter(|p| p.range.end > from) {
            let origin = match p.origin {
                Origin::Set(i) => Origin::Set(sets + i),
                Origin::Translated(k) => Origin::Translated(sources + k),
                // None past `from`: a translation's tables are translated throughout.
                Origin::File(_) => continue,
            };
            self.parts.push(Part {
                range: shift + p.range.start.max(from) - from..shift + p.range.end - from,
                origin,
            });
        }
        self.origins.extend(other.origins.iter().cloned());
        self.sources.extend(other.sources.iter().cloned());
    }

    /// The extent of the table of the resolved text whose span is `span`, from its header to
    /// the end of its last value; `None` when no table has that span. A `[camera]` table's span
    /// is its header alone, and an error about the whole table carries that span.
    fn table_extent(&self, span: &Range<usize>) -> Option<Range<usize>> {
        /// The end of `v` and of everything inside it.
        fn end(v: &toml::Spanned<DeValue<'_>>) -> usize {
            let inner = match v.get_ref() {
                DeValue::Table(t) => t.values().map(end).max(),
                DeValue::Array(a) => a.iter().map(end).max(),
                _ => None,
            };
            inner.unwrap_or(0).max(v.span().end)
        }
        /// The table among `values` and everything inside them whose span is `span`.
        fn find<'a, 'i>(
            values: impl IntoIterator<Item = &'a toml::Spanned<DeValue<'i>>>,
            span: &Range<usize>,
        ) -> Option<&'a toml::Spanned<DeValue<'i>>>
        where
            'i: 'a,
        {
            values.into_iter().find_map(|v| match v.get_ref() {
                DeValue::Table(_) if v.span() == *span => Some(v),
                DeValue::Table(t) => find(t.values(), span),
                DeValue::Array(a) => find(a.iter(), span),
                _ => None,
            })
        }
        let doc = DeTable::parse(&self.text).ok()?;
        find(doc.get_ref().values(), span).map(|t| span.start..end(t))
    }

    /// The settings hash: SHA-256 (hex) of the resolved document's values in a canonical
    /// form (keys sorted, numbers by value), so layout, comments and the order of overrides
    /// change nothing.
    pub fn hash(&self) -> String {
        let mut h = Sha256::new();
        h.update(b"metarender settings v1\n");
        match toml::from_str::<toml::Table>(&self.text) {
            Ok(t) => canonical(&mut h, &toml::Value::Table(t)),
            Err(_) => h.update(self.text.as_bytes()),
        }
        h.finalize().iter().map(|b| format!("{b:02x}")).collect()
    }
}

/// Feeds `v` to `h` in a canonical form: a type tag, then the value; tables by sorted key.
fn canonical(h: &mut Sha256, v: &toml::Value) {
    use toml::Value as V;
    match v {
        V::String(s) => {
            h.update(format!("s{}:", s.len()));
            h.update(s.as_bytes());
        }
        V::Integer(i) => h.update(format!("i{i};")),
        V::Float(f) => h.update(format!("f{:016x};", f.to_bits())),
        V::Boolean(b) => h.update(format!("b{b};")),
        V::Datetime(d) => h.update(format!("d{d};")),
        V::Array(a) => {
            h.update(format!("a{}[", a.len()));
            a.iter().for_each(|x| canonical(h, x));
            h.update("]");
        }
        V::Table(t) => {
            let mut keys: Vec<&String> = t.keys().collect();
            keys.sort();
            h.update(format!("t{}{{", t.len()));
            for k in keys {
                h.update(format!("{}:", k.len()));
                h.update(k.as_bytes());
                canonical(h, &t[k]);
            }
            h.update("}");
        }
    }
}

/// Reads the scene file `path` and applies `overrides` (the last of two with the same key
/// wins).
///
/// # Errors
/// [`SceneError`] for an unreadable file, or an override whose key does not fit the file.
pub fn resolve(path: &Path, overrides: &[Override]) -> Result<Resolved, SceneError> {
    let text = crate::util::input::read_text(path).map_err(|e| SceneError {
        path: e.path,
        position: e.position,
        message: e.message,
    })?;
    resolve_text(path, text, overrides)
}

/// [`resolve`] on the text of `path`.
///
/// # Errors
/// As [`resolve`].
pub fn resolve_text(
    path: &Path,
    original: String,
    overrides: &[Override],
) -> Result<Resolved, SceneError> {
    let unchanged = |original: String| Resolved {
        parts: vec![Part {
            range: 0..original.len(),
            origin: Origin::File(0),
        }],
        text: original.clone(),
        original,
        origins: Vec::new(),
        sources: Vec::new(),
    };
    // A file that does not parse gets its syntax error from the reader, at its position.
    let Ok(doc) = DeTable::parse(&original) else {
        return Ok(unchanged(original));
    };
    let (kept, mut edits) = edits(path, &original, doc.get_ref(), overrides)?;
    edits.sort_by_key(|(at, _, i)| (at.start, *i));
    let mut text = String::with_capacity(original.len() + 64);
    let mut parts = Vec::new();
    let mut from = 0;
    let mut push = |text: &mut String, s: &str, origin: Origin| {
        let start = text.len();
        text.push_str(s);
        if !s.is_empty() {
            parts.push(Part {
                range: start..text.len(),
                origin,
            });
        }
    };
    for (at, insert, i) in &edits {
        push(&mut text, &original[from..at.start], Origin::File(from));
        push(&mut text, insert, Origin::Set(*i));
        from = at.end;
    }
    push(&mut text, &original[from..], Origin::File(from));
    Ok(Resolved {
        text,
        original,
        parts,
        origins: kept.iter().map(|o| o.origin.clone()).collect(),
        sources: Vec::new(),
    })
}

/// [`resolve_text`] on the translation `t` of the file `path` of an imported format: its
/// tables are parts of [`Origin::Translated`], so that errors in them are located at their
/// [`Source`]s.
///
/// # Errors
/// As [`resolve_text`].
pub fn resolve_translated(
    path: &Path,
    t: &Translated,
    overrides: &[Override],
) -> Result<Resolved, SceneError> {
    let mut r = resolve_text(path, t.toml.clone(), overrides)?;
    // Each stretch of the file's text split where a source's range begins or ends.
    let mut parts = Vec::with_capacity(r.parts.len() + t.sources.len());
    for p in std::mem::take(&mut r.parts) {
        let Origin::File(o) = p.origin else {
            parts.push(p);
            continue;
        };
        let (mut at, end) = (o, o + p.range.len());
        let mut k = t.sources.partition_point(|(range, _)| range.end <= at);
        while at < end {
            let (stop, origin) = match t.sources.get(k) {
                Some((range, _)) if range.start <= at => {
                    (range.end.min(end), Origin::Translated(k))
                }
                Some((range, _)) => (range.start.min(end), Origin::File(at)),
                None => (end, Origin::File(at)),
            };
            parts.push(Part {
                range: p.range.start + at - o..p.range.start + stop - o,
                origin,
            });
            if stop == t.sources.get(k).map_or(usize::MAX, |(range, _)| range.end) {
                k += 1;
            }
            at = stop;
        }
    }
    r.parts = parts;
    r.sources = t.sources.iter().map(|(_, s)| s.clone()).collect();
    Ok(r)
}

/// Whether `overrides` fit the scene file `path` of text `original`, parsed once as `doc`:
/// [`resolve_text`]'s checks without writing the text, for a batch that checks many jobs
/// against one scene.
///
/// # Errors
/// As [`resolve_text`].
pub fn check_parsed(
    path: &Path,
    original: &str,
    doc: &DeTable<'_>,
    overrides: &[Override],
) -> Result<(), SceneError> {
    edits(path, original, doc, overrides).map(drop)
}

/// One override's edit of a scene's text: the range replaced, the text written there, and the
/// override's place among those that apply.
type Edit = (Range<usize>, String, usize);

/// The overrides that apply (the last of two with the same key), and where each goes in
/// `original` (parsed as `doc`).
fn edits<'o>(
    path: &Path,
    original: &str,
    doc: &DeTable<'_>,
    overrides: &'o [Override],
) -> Result<(Vec<&'o Override>, Vec<Edit>), SceneError> {
    let fail = |o: &Override, message: String| SceneError {
        path: path.to_owned(),
        position: None,
        message: format!("{}: {message}", o.origin),
    };
    let mut kept: Vec<&Override> = Vec::new();
    for o in overrides {
        kept.retain(|k| k.key != o.key);
        if let Some(k) = kept.iter().find(|k| is_prefix(&k.key, &o.key)) {
            return Err(fail(o, format!("overlaps {}", k.origin)));
        }
        kept.push(o);
    }
    let mut edits = Vec::with_capacity(kept.len());
    for (i, o) in kept.iter().enumerate() {
        let (at, insert) = splice(original, doc, o).map_err(|m| fail(o, m))?;
        edits.push((at, insert, i));
    }
    Ok((kept, edits))
}

/// Whether `a` is a proper prefix of `b` or `b` of `a`.
fn is_prefix(a: &[String], b: &[String]) -> bool {
    a.len() != b.len() && a.iter().zip(b).all(|(x, y)| x == y)
}

/// Where in `text` override `o` goes (a range to replace, empty for an insertion) and what is
/// written there.
fn splice(text: &str, root: &DeTable<'_>, o: &Override) -> Result<(Range<usize>, String), String> {
    let key = &o.key;
    let mut table = root;
    let mut table_span: Option<Range<usize>> = None;
    let mut i = 0;
    while i < key.len() {
        let seg = key[i].as_str();
        let last = i + 1 == key.len();
        let named = NAMED.iter().find(|(k, _)| *k == seg);
        if let (Some((_, noun)), None) = (named, &table_span) {
            let Some(name) = key.get(i + 1).filter(|_| i + 2 < key.len()) else {
                return Err(format!("give a key inside the {noun}, e.g. {seg}.NAME.KEY"));
            };
            let (elem, span) = element(root, seg, noun, name)?;
            table = elem;
            table_span = Some(span);
            i += 2;
            continue;
        }
        let path = key[..=i].join(".");
        match table.get(seg) {
            Some(v) if last => {
                if v.get_ref().is_table() && !text[v.span()].starts_with('{') {
                    return Err(format!("{path} is a table: set its keys one by one"));
                }
                return Ok((v.span(), o.value.clone()));
            }
            Some(v) => match v.get_ref() {
                DeValue::Table(t) => {
                    table = t;
                    table_span = Some(v.span());
                }
                other => return Err(format!("{path} is a {}, not a table", other.type_str())),
            },
            None => return insertion(text, table, table_span, &key[i..], &o.value),
        }
        i += 1;
    }
    Err("the key names no value".into())
}

/// The table of the element of array `array` whose `name` is `name` (else whose index it is),
/// and its span.
fn element<'t, 'i>(
    root: &'t DeTable<'i>,
    array: &str,
    noun: &str,
    name: &str,
) -> Result<(&'t DeTable<'i>, Range<usize>), String> {
    let elems: &[toml::Spanned<DeValue<'i>>] = match root.get(array).map(|a| a.get_ref()) {
        Some(DeValue::Array(a)) => a,
        _ => &[],
    };
    let name_of = |e: &toml::Spanned<DeValue<'_>>| {
        e.get_ref()
            .get("name")
            .and_then(|n| n.get_ref().as_str())
            .map(str::to_owned)
    };
    let mut named = elems
        .iter()
        .enumerate()
        .filter(|(_, e)| name_of(e).as_deref() == Some(name));
    let first = named.next();
    if let (Some((i, _)), Some((j, _))) = (first, named.next()) {
        return Err(format!(
            "{name:?} names more than one {noun} (elements {i} and {j} of {array}); \
             address one by its index, e.g. {array}.{i}"
        ));
    }
    let found = first
        .map(|(_, e)| e)
        .or_else(|| elems.get(name.parse::<usize>().ok()?));
    match found.map(|e| (e.get_ref().as_table(), e.span())) {
        Some((Some(t), span)) => Ok((t, span)),
        _ => {
            // A name with a dot cannot be written in a dotted key: its index can.
            let known: Vec<String> = elems
                .iter()
                .enumerate()
                .filter_map(|(i, e)| {
                    let n = name_of(e)?;
                    Some(if n.contains('.') {
                        format!("{n} (as {array}.{i})")
                    } else {
                        n
                    })
                })
                .collect();
            Err(format!(
                "no {noun} named {name:?} (known: {})",
                if known.is_empty() {
                    "none".to_string()
                } else {
                    known.join(", ")
                }
            ))
        }
    }
}

/// Inserts `rest = value` (a dotted key) into `table`, whose span is `span` (`None`: the root).
fn insertion(
    text: &str,
    table: &DeTable<'_>,
    span: Option<Range<usize>>,
    rest: &[String],
    value: &str,
) -> Result<(Range<usize>, String), String> {
    let key: Vec<String> = rest.iter().map(|k| quote_key(k)).collect();
    let line = format!("{} = {value}", key.join("."));
    let Some(span) = span else {
        return Ok((0..0, format!("{line}\n")));
    };
    let header = &text[span.clone()];
    if header.starts_with('{') {
        let at = span.start + 1;
        let sep = if table.is_empty() { " " } else { "," };
        return Ok((at..at, format!(" {line}{sep}")));
    }
    if !header.starts_with('[') {
        return Err(format!(
            "cannot add {} here: the table is written with dotted keys",
            rest.join(".")
        ));
    }
    // After the header's line.
    Ok(match text[span.end..].find('\n') {
        Some(n) => {
            let at = span.end + n + 1;
            (at..at, format!("{line}\n"))
        }
        None => (text.len()..text.len(), format!("\n{line}\n")),
    })
}

/// A TOML key, quoted unless it is a bare key.
fn quote_key(k: &str) -> String {
    if k.chars()
        .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
    {
        k.to_owned()
    } else {
        toml::Value::String(k.to_owned()).to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SCENE: &str = "[render]\nspp = 4\n\n[camera]\neye = [0, 0, 5]\nlook_at = [0, 0, 0]\n\n\
        [[objects]]\ntype = \"sphere\"\nname = \"ball\"\ncenter = [0, 0, 0]\nradius = 1\n";

    fn apply(sets: &[&str]) -> Result<Resolved, SceneError> {
        let o: Vec<Override> = sets.iter().map(|s| Override::parse(s).unwrap()).collect();
        resolve_text(Path::new("s.toml"), SCENE.into(), &o)
    }

    #[test]
    fn values_are_replaced_and_keys_inserted() {
        let r = apply(&["render.spp=64", "objects.ball.radius=1.5", "camera.fov=30"]).unwrap();
        let t: toml::Table = toml::from_str(&r.text).unwrap();
        assert_eq!(t["render"]["spp"].as_integer(), Some(64));
        assert_eq!(t["camera"]["fov"].as_integer(), Some(30));
        assert_eq!(t["objects"][0]["radius"].as_float(), Some(1.5));
        // Untouched text keeps its place: the camera's eye is still on line 5.
        let at = r.text.find("eye").unwrap();
        assert_eq!(
            r.error(Path::new("s.toml"), at..at + 3, "x").position,
            Some((5, 1))
        );
    }

    #[test]
    fn an_error_over_a_span_an_override_wrote_into_names_it() {
        let r = apply(&["camera.look_at=[0,0,5]", "render.spp=2"]).unwrap();
        // The camera table, from its header to its last value: the override is inside it.
        let (from, to) = (
            r.text.find("[camera]").unwrap(),
            r.text.find("[[objects]]").unwrap(),
        );
        let e = r.error(Path::new("s.toml"), from..to, "camera: no frame");
        assert_eq!(
            e.to_string(),
            "s.toml: --set camera.look_at=[0,0,5]: camera: no frame"
        );
        // The whole document holds both.
        let e = r.error(Path::new("s.toml"), 0..r.text.len(), "x");
        assert_eq!(
            e.to_string(),
            "s.toml: --set render.spp=2, --set camera.look_at=[0,0,5]: x"
        );
        // A table's own span is its header alone; its body holds the override.
        let e = r.error(Path::new("s.toml"), from..from + 8, "camera: no frame");
        assert_eq!(
            e.to_string(),
            "s.toml: --set camera.look_at=[0,0,5]: camera: no frame"
        );
        // The file's own text beside an override keeps its line and column, and so does a
        // table that holds none (the object's).
        let eye = r.text.find("eye").unwrap();
        let e = r.error(Path::new("s.toml"), eye..eye + 3, "x");
        assert_eq!(e.to_string(), "s.toml:5:1: x");
        let objects = r.text.find("[[objects]]").unwrap();
        let e = r.error(Path::new("s.toml"), objects..objects + 11, "y");
        assert_eq!(e.to_string(), "s.toml:8:1: y");
    }

    #[test]
    fn missing_tables_and_inline_tables_get_keys() {
        let o = [Override::parse("render.width=32").unwrap()];
        let r = resolve_text(
            Path::new("s.toml"),
            "[camera]\neye = [1, 2, 3]\n".into(),
            &o,
        )
        .unwrap();
        assert_eq!(r.text, "render.width = 32\n[camera]\neye = [1, 2, 3]\n");
        let o = [Override::parse("render.x.y=1").unwrap()];
        let r = resolve_text(Path::new("s.toml"), "render = { a = 1 }\n".into(), &o).unwrap();
        assert_eq!(r.text, "render = { x.y = 1, a = 1 }\n");
    }

    #[test]
    fn unknown_names_and_bad_values_are_named() {
        let e = apply(&["objects.bal.radius=2"]).unwrap_err();
        assert_eq!(
            e.to_string(),
            "s.toml: --set objects.bal.radius=2: no object named \"bal\" (known: ball)"
        );
        let e = Override::parse("render.spp=[1,").unwrap_err();
        assert!(
            e.to_string()
                .starts_with("--set render.spp=[1,: \"[1,\" is not a TOML value"),
            "{e}"
        );
        let e = apply(&["render.spp.x=1"]).unwrap_err();
        assert!(
            e.message.ends_with("render.spp is a integer, not a table"),
            "{e}"
        );
        let e = apply(&["render=1"]).unwrap_err();
        assert!(
            e.message
                .ends_with("render is a table: set its keys one by one"),
            "{e}"
        );
    }

    #[test]
    fn an_ambiguous_name_or_a_second_line_is_refused() {
        let twice = format!(
            "{SCENE}[[objects]]\ntype = \"sphere\"\nname = \"ball\"\ncenter = [2, 0, 0]\nradius = 1\n"
        );
        let o = Override::parse("objects.ball.radius=0.1").unwrap();
        let e = resolve_text(Path::new("s.toml"), twice.clone(), &[o])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("more than one object") && e.contains("objects.0"),
            "{e}"
        );
        // By index, each is still reachable.
        let o = Override::parse("objects.1.radius=0.1").unwrap();
        let r = resolve_text(Path::new("s.toml"), twice, &[o]).unwrap();
        assert!(r.text.ends_with("radius = 0.1\n"), "{}", r.text);
        for arg in [
            "render.spp=1\nrender.width=8",
            "render.spp=1\n[render]\nwidth = 8",
        ] {
            let e = Override::parse(arg).unwrap_err();
            assert!(
                e.message.contains("more than one value"),
                "{arg:?}: {}",
                e.message
            );
        }
        assert!(Override::parse("render.spp=1 # a comment").is_ok());
        // A name with a dot is listed with the index that addresses it.
        let dotted = SCENE.replace("name = \"ball\"", "name = \"my.ball\"");
        let o = Override::parse("objects.my.ball.radius=2").unwrap();
        let e = resolve_text(Path::new("s.toml"), dotted.clone(), &[o])
            .unwrap_err()
            .to_string();
        assert!(e.ends_with("(known: my.ball (as objects.0))"), "{e}");
        let o = Override::parse("objects.0.radius=2").unwrap();
        assert!(resolve_text(Path::new("s.toml"), dotted, &[o]).is_ok());
    }

    #[test]
    fn errors_in_an_override_name_it() {
        let r = apply(&["render.spq=3"]).unwrap();
        let at = r.text.find("spq").unwrap();
        let e = r.error(Path::new("s.toml"), at..at + 3, "unknown field `spq`");
        assert_eq!(
            e.to_string(),
            "s.toml: --set render.spq=3: unknown field `spq`"
        );
    }

    #[test]
    fn errors_in_translated_tables_are_located_at_their_sources() {
        use crate::scene::translated::{Source, Table, Translated};
        let src = |what: &str, line| Source {
            file: "in.pbrt".into(),
            position: Some((line, 1)),
            what: what.into(),
        };
        let body = "name = \"m\"\ntex = { file = \"x\" }\n";
        let image = body.find('{').unwrap()..body.len() - 1;
        let m = Table {
            within: vec![(image, src("Texture", 2))],
            ..Table::new(body.into(), src("Material", 3))
        };
        let render = vec![("spp".into(), "4".into(), src("Sampler", 1))];
        let t = Translated::new("test", render, Vec::new(), [&[m], &[], &[]], Vec::new());
        let set = Override::parse("materials.m.x=1").unwrap();
        let r = resolve_translated(Path::new("in.pbrt"), &t, &[set]).unwrap();
        let error = |r: &Resolved, path: &str, needle: &str| {
            let i = r.text.rfind(needle).unwrap();
            r.error(Path::new(path), i..i + needle.len(), "bad")
                .to_string()
        };
        let cases = [
            ("spp = 4", "in.pbrt:1:1: Sampler: bad"),
            ("name", "in.pbrt:3:1: Material: bad"),
            ("{ file", "in.pbrt:2:1: Texture: bad"),
            ("}\n", "in.pbrt:2:1: Texture: bad"),
            ("x = 1", "in.pbrt: --set materials.m.x=1: bad"),
        ];
        for (needle, want) in cases {
            assert_eq!(error(&r, "in.pbrt", needle), want, "{needle:?}");
        }
        // Appended after a TOML file's own text, as a base's tables are: the file's text keeps
        // its positions, the tables their sources.
        let mut own = resolve_text(Path::new("s.toml"), "[render]\nspp = 2\n".into(), &[]).unwrap();
        own.append(&r, r.text.find("\n[[").unwrap());
        assert_eq!(error(&own, "s.toml", "spp = 2"), "s.toml:2:1: bad");
        for (needle, want) in &cases[1..] {
            let want = want.replace("in.pbrt: --set", "s.toml: --set");
            assert_eq!(error(&own, "s.toml", needle), want, "{needle:?}");
        }
    }

    #[test]
    fn the_hash_ignores_layout_and_order_but_not_values() {
        let a = apply(&["render.spp=8", "camera.fov=30"]).unwrap();
        let b = apply(&["camera.fov=30", "render.spp=8"]).unwrap();
        let c = apply(&["render.spp=9", "camera.fov=30"]).unwrap();
        assert_eq!(a.hash(), b.hash());
        let relaid = SCENE
            .replace("spp = 4", "spp=4 # a comment\n")
            .replace("[camera]", "\n[camera]");
        let r = resolve_text(Path::new("s.toml"), relaid, &[]).unwrap();
        assert_eq!(r.hash(), apply(&[]).unwrap().hash());
        assert_ne!(a.hash(), c.hash());
        assert_eq!(a.hash().len(), 64);
        assert_eq!(
            apply(&["render.spp=8", "render.spp=4"]).unwrap().hash(),
            apply(&[]).unwrap().hash()
        );
    }

    #[test]
    fn bare_words_are_strings() {
        assert_eq!(
            parse_value("direct"),
            Ok(toml::Value::String("direct".into()))
        );
        assert_eq!(parse_value("1.5"), Ok(toml::Value::Float(1.5)));
    }
}
