//! PLY meshes, pbrt's mesh format, through the `ply-rs-bw` crate: binary (either byte order)
//! and ASCII, read record by record straight into [`MeshBuffers`], and written for tests and
//! benchmark files.
//!
//! Read: element `vertex` with `x y z` and optionally `nx ny nz` and `u v` (or `s t`,
//! `texture_u texture_v`), any numeric type; element `face` with a list `vertex_indices` (or
//! `vertex_index`) of any integer type; polygons are triangulated as fans, as in pbrt. Other
//! elements and properties are skipped. Values must be finite and indices in range; errors name
//! the record (binary) or line (ASCII and header).
//!
//! ```
//! use metarender_meshio::{MeshBuffers, Positions, PlyEncoding, parse_ply, write_ply};
//! let quad = MeshBuffers::new(
//!     Positions::from_points(&[[0., 0., 0.], [1., 0., 0.], [1., 1., 0.], [0., 1., 0.]]),
//!     vec![[0, 1, 2], [0, 2, 3]],
//! );
//! let mut bytes = Vec::new();
//! write_ply(&mut bytes, &quad, PlyEncoding::BinaryLittleEndian).unwrap();
//! assert_eq!(parse_ply("q.ply".as_ref(), &bytes).unwrap(), quad);
//! ```

use std::io::{BufRead, Write};
use std::path::Path;

use ply_rs_bw::parser::{Parser, Reader};
use ply_rs_bw::ply::{
    Addable, ElementDef, Encoding, Header, PropertyAccess, PropertyAccessResult, PropertyDef,
    PropertyType, ScalarType,
};
use ply_rs_bw::writer::Writer;

use crate::buffers::{MeshBuffers, Positions};
use crate::error::{Element, MeshError, Problem};
use crate::source::Source;

mod bulk;

/// Checks the header's element counts against the `have` bytes that follow it, before anything
/// is allocated or read for them: a binary record takes at least the size of its scalars and of
/// its lists' counts, an ASCII record at least one byte per value. A record without properties
/// takes no byte, yet reading it is a step (and the face reader reserves a triangle for it), so
/// such an element may have at most one record per byte: `element face 1099511627776` with no
/// property would otherwise reserve 13 TB, and 2⁶⁴ empty records would never finish.
fn least_payload(header: &Header, have: usize) -> Result<(), Problem> {
    let ascii = header.encoding == Encoding::Ascii;
    let mut need = 0u128;
    for element in header.elements.values() {
        let record: u64 = element
            .properties
            .values()
            .map(|p| match (&p.data_type, ascii) {
                (_, true) => 1,
                (PropertyType::Scalar(ty) | PropertyType::List(ty, _), false) => {
                    bulk::Scalar::of(ty).size() as u64
                }
            })
            .sum();
        let count = element.count as u128;
        if record == 0 && count > have as u128 {
            return Err(Problem::PlyLayout(format!(
                "the header declares {count} `{}` records without properties, more than the \
                 {have} bytes that follow it",
                element.name
            )));
        }
        need += u128::from(record) * count;
        if need > have as u128 {
            return Err(Problem::PlyLayout(format!(
                "the header declares {count} `{}` records, at least {need} bytes, but only \
                 {have} bytes follow it",
                element.name
            )));
        }
    }
    Ok(())
}

/// How [`write_ply`] encodes the payload.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlyEncoding {
    /// Text, one record a line.
    Ascii,
    /// Binary, little-endian (what pbrt writes).
    BinaryLittleEndian,
}

/// Reads the PLY file at `path` (a regular file, memory-mapped).
///
/// # Errors
/// [`MeshError`] for a file that cannot be mapped or is not a regular file, a malformed header
/// or payload, a mesh without `x y z` or `vertex_indices`, non-finite values, and indices out of
/// range.
pub fn load_ply(path: &Path) -> Result<MeshBuffers, MeshError> {
    let source = Source::open(path)?;
    parse_ply(path, source.bytes())
}

/// Parses PLY bytes; `path` only names the file in errors.
///
/// # Errors
/// As [`load_ply`], less the file's own.
pub fn parse_ply(path: &Path, bytes: &[u8]) -> Result<MeshBuffers, MeshError> {
    let file_err = |problem| MeshError::File {
        path: path.to_owned(),
        problem,
    };
    // Without it the reader takes the payload for header lines ("stream did not contain valid
    // UTF-8"): say what is missing instead.
    if !bytes
        .split(|&b| b == b'\n')
        .any(|l| l.trim_ascii_end() == b"end_header")
    {
        return Err(file_err(Problem::PlyLayout(
            "no `end_header` line: the header does not end".into(),
        )));
    }
    let mut reader = Reader::new(bytes);
    let header = Parser::<Record>::new()
        .read_header(&mut reader)
        .map_err(|e| crate_err(path, &e, ("header", 0)))?;
    least_payload(&header, reader.get_ref().len()).map_err(file_err)?;
    if let Some(mesh) = bulk::parse(&header, reader.get_ref()) {
        return Ok(mesh);
    }
    let layout = |name: &str| header.elements.get(name);
    let vertex = layout("vertex").ok_or_else(|| file_err(missing("no `vertex` element")))?;
    for axis in ["x", "y", "z"] {
        if !vertex.properties.contains_key(axis) {
            return Err(file_err(missing(
                "the `vertex` element has no `x`, `y` and `z`",
            )));
        }
    }
    // Without an index list every face would read as one with no vertices.
    if let Some(face) = layout("face") {
        let lists = |(name, p): (&String, &PropertyDef)| {
            is_index_list(name) && matches!(p.data_type, PropertyType::List(..))
        };
        if !face.properties.iter().any(lists) {
            return Err(file_err(missing(
                "the `face` element has no `vertex_indices` list",
            )));
        }
    }
    let count = u32::try_from(vertex.count).map_err(|_| {
        file_err(Problem::TooMany {
            what: Element::Vertex,
            count: vertex.count as u64,
        })
    })?;
    let has = |names: [&str; 2]| names.iter().all(|n| vertex.properties.contains_key(*n));
    let uv_names = [["u", "v"], ["s", "t"], ["texture_u", "texture_v"]]
        .into_iter()
        .find(|n| has(*n));

    let mut mesh = MeshBuffers::new(Positions::zeroed(count as usize), Vec::new());
    let mut normals = has(["nx", "ny"])
        .then(|| vec![[0.0f32; 3]; count as usize])
        .filter(|_| vertex.properties.contains_key("nz"));
    let mut uvs = uv_names.map(|_| vec![[0.0f32; 2]; count as usize]);
    let mut read = Records::new(&header, reader);
    for element in header.elements.values() {
        let at = |index: usize| {
            move |problem| MeshError::Record {
                path: path.to_owned(),
                element: element.name.clone(),
                index: index as u64,
                problem,
            }
        };
        match element.name.as_str() {
            "vertex" => {
                for i in 0..element.count {
                    let r = read
                        .next(element)
                        .map_err(|e| crate_err(path, &e, (&element.name, i)))?;
                    let value = |name: &str, what| {
                        let x = r.scalar(name);
                        if x.is_finite() {
                            Ok(x)
                        } else {
                            Err(Problem::NonFinite {
                                what,
                                token: x.to_string(),
                            })
                        }
                    };
                    let p = ["x", "y", "z"].map(|n| value(n, Element::Vertex));
                    mesh.positions.points_mut()[i] = lift(p).map_err(at(i))?;
                    if let Some(n) = normals.as_mut() {
                        n[i] = lift(["nx", "ny", "nz"].map(|n| value(n, Element::Normal)))
                            .map_err(at(i))?;
                    }
                    if let (Some(t), Some([u, v])) = (uvs.as_mut(), uv_names) {
                        t[i] = lift([u, v].map(|n| value(n, Element::TexCoord))).map_err(at(i))?;
                    }
                }
            }
            "face" => {
                mesh.indices.reserve(element.count);
                for f in 0..element.count {
                    let r = read
                        .next(element)
                        .map_err(|e| crate_err(path, &e, (&element.name, f)))?;
                    let c = &r.indices;
                    if c.len() < 3 {
                        return Err(at(f)(Problem::TooFewFaceVertices { found: c.len() }));
                    }
                    if let Some(&bad) = c.iter().find(|&&k| k < 0 || k >= i64::from(count)) {
                        return Err(at(f)(Problem::PlyIndexOutOfRange {
                            index: bad,
                            count: u64::from(count),
                        }));
                    }
                    let k = |i: usize| c[i] as u32;
                    mesh.indices
                        .extend((1..c.len() - 1).map(|i| [k(0), k(i), k(i + 1)]));
                }
            }
            _ => {
                for i in 0..element.count {
                    read.next(element)
                        .map_err(|e| crate_err(path, &e, (&element.name, i)))?;
                }
            }
        }
    }
    if mesh.indices.is_empty() {
        return Err(file_err(Problem::NoTriangles));
    }
    mesh.normals = normals;
    mesh.uvs = uvs;
    Ok(mesh)
}

/// The first error of three values, or the three values.
fn lift<const N: usize>(values: [Result<f32, Problem>; N]) -> Result<[f32; N], Problem> {
    let mut out = [0.0; N];
    for (slot, v) in out.iter_mut().zip(values) {
        *slot = v?;
    }
    Ok(out)
}

fn missing(what: &str) -> Problem {
    Problem::PlyLayout(format!(
        "{what} (a PLY mesh needs vertex x y z and face vertex_indices)"
    ))
}

/// A `ply-rs-bw` error, at its line when it has one, otherwise at the record being read.
fn crate_err(
    path: &Path,
    e: &ply_rs_bw::parser::ParseError,
    (element, record): (&str, usize),
) -> MeshError {
    // One line: the crate's messages span several, with tabs.
    let problem = Problem::Ply(
        e.to_string()
            .split_whitespace()
            .collect::<Vec<_>>()
            .join(" "),
    );
    match e.line() {
        Some(line) => MeshError::Line {
            path: path.to_owned(),
            line: line as u64,
            problem,
        },
        None => MeshError::Record {
            path: path.to_owned(),
            element: element.into(),
            index: record as u64,
            problem,
        },
    }
}

/// Reads one record after another, in the header's encoding.
struct Records<'h, 'b> {
    parser: Parser<Record>,
    header: &'h Header,
    reader: Reader<&'b [u8]>,
    line: String,
}

impl<'h, 'b> Records<'h, 'b> {
    fn new(header: &'h Header, reader: Reader<&'b [u8]>) -> Self {
        Records {
            parser: Parser::new(),
            header,
            reader,
            line: String::new(),
        }
    }

    fn next(&mut self, element: &ElementDef) -> Result<Record, ply_rs_bw::parser::ParseError> {
        let input = self.reader.get_mut();
        match self.header.encoding {
            Encoding::BinaryLittleEndian => self.parser.read_little_endian_element(input, element),
            Encoding::BinaryBigEndian => self.parser.read_big_endian_element(input, element),
            Encoding::Ascii => {
                self.line.clear();
                input.read_line(&mut self.line)?;
                self.parser.read_ascii_element(&self.line, element)
            }
        }
    }
}

/// One vertex or face record: the scalars this crate reads, and the face's indices.
#[derive(Debug, Default)]
struct Record {
    /// x y z nx ny nz and one texture-coordinate pair, in [`SCALARS`] order.
    scalars: [f32; SCALARS.len()],
    indices: Vec<i64>,
}

/// The scalar properties read; the texture coordinates under any of their usual names.
const SCALARS: [&str; 12] = [
    "x",
    "y",
    "z",
    "nx",
    "ny",
    "nz",
    "u",
    "v",
    "s",
    "t",
    "texture_u",
    "texture_v",
];

impl Record {
    fn scalar(&self, name: &str) -> f32 {
        SCALARS
            .iter()
            .position(|&n| n == name)
            .map_or(0.0, |i| self.scalars[i])
    }

    fn set(&mut self, name: &str, value: f32) -> PropertyAccessResult {
        match SCALARS.iter().position(|&n| n == name) {
            Some(i) => {
                self.scalars[i] = value;
                PropertyAccessResult::Set
            }
            None => PropertyAccessResult::Ignored,
        }
    }

    fn set_indices<T: Into<i64>>(&mut self, name: &str, list: Vec<T>) -> PropertyAccessResult {
        if is_index_list(name) {
            self.indices = list.into_iter().map(Into::into).collect();
            PropertyAccessResult::Set
        } else {
            PropertyAccessResult::Ignored
        }
    }
}

fn is_index_list(name: &str) -> bool {
    name == "vertex_indices" || name == "vertex_index"
}

/// The `PropertyAccess` setters of [`Record`]: every scalar type as `f32`, every integer list
/// as indices.
macro_rules! record_setters {
    ($($scalar:ident: $s:ty),* ; $($list:ident: $l:ty),*) => {
        $(fn $scalar(&mut self, name: &str, value: $s) -> PropertyAccessResult {
            self.set(name, value as f32)
        })*
        $(fn $list(&mut self, name: &str, value: Vec<$l>) -> PropertyAccessResult {
            self.set_indices(name, value)
        })*
    };
}

impl PropertyAccess for Record {
    fn new() -> Self {
        Record::default()
    }
    record_setters!(
        set_float: f32, set_double: f64, set_char: i8, set_uchar: u8,
        set_short: i16, set_ushort: u16, set_int: i32, set_uint: u32;
        set_list_char: i8, set_list_uchar: u8, set_list_short: i16,
        set_list_ushort: u16, set_list_int: i32, set_list_uint: u32
    );
    fn get_float(&self, name: &str) -> Option<f32> {
        Some(self.scalar(name))
    }
}

/// A face record for writing: its indices as `uint`s.
struct Face([u32; 3]);

impl PropertyAccess for Face {
    fn new() -> Self {
        Face([0; 3])
    }
    fn get_list_uint(&self, name: &str) -> Option<&[u32]> {
        is_index_list(name).then_some(&self.0[..])
    }
}

/// Writes `mesh` as PLY: `vertex` with `x y z` (and `nx ny nz`, `u v` when present) as
/// `float`, `face` with `vertex_indices` as a `uchar`-counted `uint` list.
///
/// # Errors
/// What writing to `out` fails with.
pub fn write_ply<W: Write>(
    out: W,
    mesh: &MeshBuffers,
    encoding: PlyEncoding,
) -> std::io::Result<()> {
    let layout = PlyLayout {
        vertices: mesh.positions.len(),
        faces: mesh.indices.len(),
        normals: mesh.normals.is_some(),
        uvs: mesh.uvs.is_some(),
    };
    let mut w = PlyWriter::new(out, encoding, layout)?;
    for (i, &p) in mesh.positions.points().iter().enumerate() {
        let n = mesh.normals.as_ref().map(|n| n[i]);
        let uv = mesh.uvs.as_ref().map(|t| t[i]);
        w.vertex(p, n, uv)?;
    }
    for &t in &mesh.indices {
        w.face(t)?;
    }
    w.finish()
}

/// What a PLY file written by [`PlyWriter`] declares.
#[derive(Debug, Clone, Copy)]
pub struct PlyLayout {
    /// The number of vertices.
    pub vertices: usize,
    /// The number of triangles.
    pub faces: usize,
    /// Whether vertices carry `nx ny nz`.
    pub normals: bool,
    /// Whether vertices carry `u v`.
    pub uvs: bool,
}

/// Streams a PLY mesh: the header first, then every vertex, then every face.
pub struct PlyWriter<W: Write> {
    out: std::io::BufWriter<W>,
    encoding: PlyEncoding,
    vertex: ElementDef,
    face: ElementDef,
    record: Record,
}

impl<W: Write> PlyWriter<W> {
    /// Writes the header for `layout`.
    ///
    /// # Errors
    /// What writing to `out` fails with.
    pub fn new(out: W, encoding: PlyEncoding, layout: PlyLayout) -> std::io::Result<Self> {
        let mut header = Header::new();
        header.encoding = match encoding {
            PlyEncoding::Ascii => Encoding::Ascii,
            PlyEncoding::BinaryLittleEndian => Encoding::BinaryLittleEndian,
        };
        let mut vertex = ElementDef::new("vertex".into());
        vertex.count = layout.vertices;
        let mut names = vec!["x", "y", "z"];
        if layout.normals {
            names.extend(["nx", "ny", "nz"]);
        }
        if layout.uvs {
            names.extend(["u", "v"]);
        }
        for n in names {
            let float = PropertyType::Scalar(ScalarType::Float);
            vertex.properties.add(PropertyDef::new(n.into(), float));
        }
        let mut face = ElementDef::new("face".into());
        face.count = layout.faces;
        let list = PropertyType::List(ScalarType::UChar, ScalarType::UInt);
        face.properties
            .add(PropertyDef::new("vertex_indices".into(), list));
        header.elements.add(vertex.clone());
        header.elements.add(face.clone());
        let mut out = std::io::BufWriter::with_capacity(1 << 20, out);
        Writer::<Record>::new().write_header(&mut out, &header)?;
        Ok(PlyWriter {
            out,
            encoding,
            vertex,
            face,
            record: Record::default(),
        })
    }

    /// Writes the next vertex (`n` and `uv` as the layout declared).
    ///
    /// # Errors
    /// What writing fails with.
    pub fn vertex(
        &mut self,
        p: [f32; 3],
        n: Option<[f32; 3]>,
        uv: Option<[f32; 2]>,
    ) -> std::io::Result<()> {
        let r = &mut self.record;
        r.scalars[..3].copy_from_slice(&p);
        if let Some(n) = n {
            r.scalars[3..6].copy_from_slice(&n);
        }
        if let Some(uv) = uv {
            r.scalars[6..8].copy_from_slice(&uv);
        }
        let w = Writer::<Record>::new();
        match self.encoding {
            PlyEncoding::Ascii => w.write_ascii_element(&mut self.out, r, &self.vertex),
            PlyEncoding::BinaryLittleEndian => {
                w.write_little_endian_element(&mut self.out, r, &self.vertex)
            }
        }?;
        Ok(())
    }

    /// Writes the next triangle.
    ///
    /// # Errors
    /// What writing fails with.
    pub fn face(&mut self, t: [u32; 3]) -> std::io::Result<()> {
        let f = Face(t);
        let w = Writer::<Face>::new();
        match self.encoding {
            PlyEncoding::Ascii => w.write_ascii_element(&mut self.out, &f, &self.face),
            PlyEncoding::BinaryLittleEndian => {
                w.write_little_endian_element(&mut self.out, &f, &self.face)
            }
        }?;
        Ok(())
    }

    /// Flushes what is buffered.
    ///
    /// # Errors
    /// What flushing fails with.
    pub fn finish(mut self) -> std::io::Result<()> {
        self.out.flush()
    }
}
