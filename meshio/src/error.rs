//! Errors of mesh ingestion: every one names the file, and the 1-based line where there is one.
//!
//! [`MeshError`] is what every reader returns; a problem found on a line carries a [`Problem`]
//! that says precisely what is wrong, in the words of the format ("texture coordinate", not
//! "vertex", when a face refers to a texture coordinate that does not exist):
//!
//! ```
//! use metarender_meshio::{parse_obj, MeshError, Problem, Element};
//! let e = parse_obj("q.obj".as_ref(), b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/1 2/1 3/1\n").unwrap_err();
//! assert_eq!(e.to_string(), "q.obj:4: face refers to texture coordinate 1, but the file has none");
//! assert!(matches!(e, MeshError::Line { line: 4, problem: Problem::IndexOutOfRange { what: Element::TexCoord, .. }, .. }));
//! ```

use std::fmt;
use std::path::PathBuf;

/// A mesh or material file that could not be read.
#[derive(Debug, thiserror::Error)]
pub enum MeshError {
    /// The file could not be opened, inspected or mapped.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What the operating system said.
        source: std::io::Error,
    },
    /// The path names something other than a regular file (a device, a FIFO, a directory).
    #[error("{}: is {kind}, not a regular file", path.display())]
    NotRegularFile {
        /// The path.
        path: PathBuf,
        /// What it is instead.
        kind: &'static str,
    },
    /// A problem on one line of a text file (OBJ, MTL, ASCII PLY or a PLY header).
    #[error("{}:{line}: {problem}", path.display())]
    Line {
        /// The file.
        path: PathBuf,
        /// The 1-based line (the first physical line of a continued statement).
        line: u64,
        /// What is wrong there.
        problem: Problem,
    },
    /// A problem in one record of a binary PLY payload, which has no lines.
    #[error("{}: {element} {index}: {problem}", path.display())]
    Record {
        /// The file.
        path: PathBuf,
        /// The PLY element (`vertex`, `face`).
        element: String,
        /// The 0-based index of the record within its element.
        index: u64,
        /// What is wrong there.
        problem: Problem,
    },
    /// A problem of the file as a whole.
    #[error("{}: {problem}", path.display())]
    File {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        problem: Problem,
    },
}

/// The kind of data a number or an index belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Element {
    /// A position (`v`, PLY `x y z`).
    Vertex,
    /// A texture coordinate (`vt`, PLY `u v`).
    TexCoord,
    /// A normal (`vn`, PLY `nx ny nz`).
    Normal,
    /// A material value (MTL `Kd`, `Ns`, …).
    Material,
}

impl Element {
    /// The plural, for messages.
    pub fn plural(self) -> &'static str {
        match self {
            Element::Vertex => "vertices",
            Element::TexCoord => "texture coordinates",
            Element::Normal => "normals",
            Element::Material => "materials",
        }
    }
}

impl fmt::Display for Element {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Element::Vertex => "vertex",
            Element::TexCoord => "texture coordinate",
            Element::Normal => "normal",
            Element::Material => "material",
        })
    }
}

/// What is wrong, without where (the [`MeshError`] around it says where).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Problem {
    /// A token that should be a number is not one.
    #[error("malformed number `{token}` in a {what}")]
    MalformedNumber {
        /// What the number belongs to.
        what: Element,
        /// The token as written.
        token: String,
    },
    /// A number that parses but is NaN or infinite.
    #[error("{what} value `{token}` is not a finite number")]
    NonFinite {
        /// What the number belongs to.
        what: Element,
        /// The token as written.
        token: String,
    },
    /// A statement with the wrong number of values.
    #[error("`{keyword}` takes {expected}, found {found}")]
    Arity {
        /// The statement's keyword (`v`, `vt`, `Kd`, …).
        keyword: &'static str,
        /// What it takes, in words.
        expected: &'static str,
        /// How many values the line has.
        found: usize,
    },
    /// `v x y z w` with w = 0.
    #[error("vertex weight w is 0")]
    ZeroWeight,
    /// A face index that is not an integer.
    #[error("malformed face index `{token}` (expected v, v/vt, v//vn or v/vt/vn)")]
    MalformedIndex {
        /// The face vertex as written.
        token: String,
    },
    /// A face index of 0 (OBJ counts from 1; negative counts back from the last one defined).
    #[error("face refers to {what} 0 (indices start at 1, or count back from -1)")]
    ZeroIndex {
        /// Which index of the face vertex.
        what: Element,
    },
    /// A face index beyond what the file defines.
    #[error("face refers to {what} {index}, but {}", available(*what, *index, *count))]
    IndexOutOfRange {
        /// Which index of the face vertex.
        what: Element,
        /// The index as written (negative: relative).
        index: i64,
        /// How many exist: in the file for a positive index, before this line for a negative one.
        count: u64,
    },
    /// A PLY face index outside the file's vertices (PLY counts from 0, and has no relative
    /// indices).
    #[error("face refers to vertex {index}, but the file's vertices are {}", ply_range(*count))]
    PlyIndexOutOfRange {
        /// The index as written.
        index: i64,
        /// How many vertices the file has.
        count: u64,
    },
    /// A face with fewer than three vertices.
    #[error("face has {found} vertices; a face needs at least 3")]
    TooFewFaceVertices {
        /// How many it has.
        found: usize,
    },
    /// A statement that needs a name (`usemtl`, `newmtl`, `mtllib`) has none.
    #[error("`{keyword}` needs a name")]
    MissingName {
        /// The statement's keyword.
        keyword: &'static str,
    },
    /// A material value outside its meaningful range.
    #[error("`{keyword}` value {value} is outside {range}")]
    OutOfRange {
        /// The statement's keyword.
        keyword: &'static str,
        /// The value found.
        value: f64,
        /// The allowed range, in words.
        range: &'static str,
    },
    /// A texture option (`-clamp`, `-imfchan`, …) with a value it does not take.
    #[error("`{option}` takes {expected}, found `{found}`")]
    OptionValue {
        /// The option.
        option: &'static str,
        /// What it takes, in words.
        expected: &'static str,
        /// The value as written.
        found: String,
    },
    /// A material statement before any `newmtl`.
    #[error("`{keyword}` before any `newmtl`")]
    NoCurrentMaterial {
        /// The statement's keyword.
        keyword: String,
    },
    /// More elements than 32-bit indices can address.
    #[error("{count} {} do not fit 32-bit indices", what.plural())]
    TooMany {
        /// What there are too many of.
        what: Element,
        /// How many there are.
        count: u64,
    },
    /// A file with no triangles at all.
    #[error("no triangles")]
    NoTriangles,
    /// A PLY file whose header or payload the PLY reader refused, in its words.
    #[error("{0}")]
    Ply(String),
    /// A PLY file that lacks what a mesh needs, or declares it with types that do not fit.
    #[error("{0}")]
    PlyLayout(String),
}

fn ply_range(count: u64) -> String {
    match count {
        0 => "none".into(),
        1 => "only vertex 0".into(),
        n => format!("0 to {}", n - 1),
    }
}

fn available(what: Element, index: i64, count: u64) -> String {
    match (index < 0, count) {
        (false, 0) => "the file has none".into(),
        (false, 1) => format!("the file has only 1 {what}"),
        (false, n) => format!("the file has only {n} {}", what.plural()),
        (true, 0) => format!("no {what} precedes this line"),
        (true, 1) => format!("only 1 {what} precedes this line"),
        (true, n) => format!("only {n} {} precede this line", what.plural()),
    }
}
