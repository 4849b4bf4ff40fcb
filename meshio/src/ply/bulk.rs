//! The fast path of the PLY reader: binary payloads whose records all have one size.
//!
//! pbrt-v4, our `meshgen` and most exporters write binary PLY with fixed-size vertex records
//! (`x y z`, perhaps `nx ny nz` and `u v`, as `float` or `double`) and faces that are all
//! triangles (a count of 3 and three indices). Such a payload is a table: record `i` of an
//! element starts at a known offset, so every record is decoded independently, in parallel,
//! straight into the buffers the back-ends share (rayon's indexed `collect_into_vec` writes
//! each value once into fresh memory, with no zero fill first).
//!
//! [`parse`] takes a file only when this is certain from the header, and gives up (`None`)
//! whenever a record would need the general reader: a list in a vertex or other element, a
//! face that is not a triangle, a non-finite value, an index out of range, a payload shorter
//! than the header promises. The general reader then reads the whole file again and
//! triangulates or reports exactly as before; a valid file gives the same buffers either way
//! (tested below, against each file's ASCII twin).

use std::sync::atomic::{AtomicBool, Ordering};

use ply_rs_bw::ply::{ElementDef, Encoding, Header, PropertyType, ScalarType};
use rayon::prelude::*;

use crate::buffers::{MeshBuffers, Positions};

/// The mesh of a fixed-layout binary payload, or `None` where the general reader must decide
/// (see the module documentation).
pub(super) fn parse(header: &Header, payload: &[u8]) -> Option<MeshBuffers> {
    let big = match header.encoding {
        Encoding::BinaryLittleEndian => false,
        Encoding::BinaryBigEndian => true,
        Encoding::Ascii => return None,
    };
    let index_of = |name: &str| header.elements.get_index_of(name);
    let (v, f) = (index_of("vertex")?, index_of("face")?);
    let vertex = &header.elements[v];
    let count = u32::try_from(vertex.count).ok()?;
    if header.elements[f].count == 0 {
        return None;
    }
    let layout = Layout::of(vertex)?;
    let triangle = TriangleLayout::of(&header.elements[f], big)?;
    // Where each element's records start, and their size.
    let mut tables = Vec::new();
    let mut start = 0usize;
    for (i, element) in header.elements.values().enumerate() {
        let stride = match i {
            _ if i == v => layout.stride,
            _ if i == f => triangle.stride,
            _ => Layout::of(element)?.stride,
        };
        let end = start.checked_add(element.count.checked_mul(stride)?)?;
        tables.push(Table {
            records: payload.get(start..end)?,
            stride,
        });
        start = end;
    }
    let bad = AtomicBool::new(false);
    let vertices = &tables[v];
    let fields = |names: &[&str]| layout.fields(names, big);
    let positions = Floats::<3>::new(&fields(&["x", "y", "z"])?)?;
    let positions = Positions::par_from_fn(vertex.count, positions.checked(vertices, &bad));
    let normals = fields(&["nx", "ny", "nz"])
        .and_then(|f| Floats::<3>::new(&f))
        .map(|f| collect(vertex.count, f.checked(vertices, &bad)));
    let uvs = [["u", "v"], ["s", "t"], ["texture_u", "texture_v"]]
        .into_iter()
        .find_map(|names| fields(&names))
        .and_then(|f| Floats::<2>::new(&f))
        .map(|f| collect(vertex.count, f.checked(vertices, &bad)));
    let faces = &tables[f];
    let indices = collect(faces.len(), |t| {
        triangle.read(faces.record(t), count).unwrap_or_else(|| {
            bad.store(true, Ordering::Relaxed);
            [0; 3]
        })
    });
    if bad.into_inner() {
        return None;
    }
    let mut mesh = MeshBuffers::new(positions, indices);
    mesh.normals = normals;
    mesh.uvs = uvs;
    Some(mesh)
}

/// `n` values computed in parallel, each written once.
fn collect<T: Send>(n: usize, value: impl Fn(usize) -> T + Sync + Send) -> Vec<T> {
    let mut out = Vec::new();
    (0..n).into_par_iter().map(value).collect_into_vec(&mut out);
    out
}

/// The records of one element in the payload.
struct Table<'b> {
    records: &'b [u8],
    stride: usize,
}

impl Table<'_> {
    fn len(&self) -> usize {
        self.records.len().checked_div(self.stride).unwrap_or(0)
    }

    #[inline(always)]
    fn record(&self, i: usize) -> &[u8] {
        &self.records[i * self.stride..(i + 1) * self.stride]
    }
}

/// An element whose properties are all scalars: the record size, and where each one is.
struct Layout<'h> {
    stride: usize,
    fields: Vec<(&'h str, usize, Scalar)>,
}

impl<'h> Layout<'h> {
    /// The layout of `element`, or `None` if a property is a list.
    fn of(element: &'h ElementDef) -> Option<Self> {
        let mut stride = 0;
        let mut fields = Vec::new();
        for (name, property) in &element.properties {
            let PropertyType::Scalar(ty) = &property.data_type else {
                return None;
            };
            let ty = Scalar::of(ty);
            fields.push((name.as_str(), stride, ty));
            stride += ty.size();
        }
        Some(Layout { stride, fields })
    }

    /// The fields of `names`, in that order, or `None` unless the element has them all.
    fn fields(&self, names: &[&str], big: bool) -> Option<Vec<Field>> {
        names
            .iter()
            .map(|name| {
                let &(_, offset, ty) = self.fields.iter().find(|(n, ..)| n == name)?;
                Some(Field { offset, ty, big })
            })
            .collect()
    }
}

/// A face element of scalars and one index list, every record a triangle.
struct TriangleLayout {
    stride: usize,
    /// The list's count, then its three indices.
    count: Field,
    index: [Field; 3],
    /// Where the list starts, for the common case of a `uchar` count and little-endian `int`
    /// or `uint` indices; and the bound an index must be below besides the vertex count (a
    /// negative `int` read as unsigned is at or above 2³¹).
    packed: Option<(usize, u32)>,
}

impl TriangleLayout {
    /// The layout of `element` if every face is a triangle, or `None` if it has other lists
    /// or no index list (then the general reader reports it).
    fn of(element: &ElementDef, big: bool) -> Option<Self> {
        let mut stride = 0;
        let mut list = None;
        for (name, property) in &element.properties {
            match &property.data_type {
                PropertyType::Scalar(ty) => stride += Scalar::of(ty).size(),
                PropertyType::List(count, index)
                    if list.is_none() && super::is_index_list(name) =>
                {
                    let (count, index) = (Scalar::of(count), Scalar::of(index));
                    list = Some((stride, count, index));
                    stride += count.size() + 3 * index.size();
                }
                PropertyType::List(..) => return None,
            }
        }
        let (offset, count, index) = list?;
        let at = |offset, ty| Field { offset, ty, big };
        let first = offset + count.size();
        let packed = match (count, index, big) {
            (Scalar::U8, Scalar::I32, false) => Some((offset, 1 << 31)),
            (Scalar::U8, Scalar::U32, false) => Some((offset, u32::MAX)),
            _ => None,
        };
        Some(TriangleLayout {
            packed,
            stride,
            count: at(offset, count),
            index: [0, 1, 2].map(|k| at(first + k * index.size(), index)),
        })
    }

    /// The triangle of `record`, or `None` if its count is not 3 or an index is not below
    /// `vertices`.
    #[inline(always)]
    fn read(&self, record: &[u8], vertices: u32) -> Option<[u32; 3]> {
        if let Some((at, bound)) = self.packed {
            let r = &record[at..at + 13];
            let index = |k: usize| u32::from_le_bytes([r[k], r[k + 1], r[k + 2], r[k + 3]]);
            let t = [index(1), index(5), index(9)];
            let ok = r[0] == 3 && t.iter().all(|&i| i < vertices && i < bound);
            return ok.then_some(t);
        }
        if self.count.integer(record) != 3 {
            return None;
        }
        let mut t = [0; 3];
        for (slot, field) in t.iter_mut().zip(&self.index) {
            *slot = u32::try_from(field.integer(record))
                .ok()
                .filter(|&i| i < vertices)?;
        }
        Some(t)
    }
}

/// `N` scalar properties of a record, read as `f32`: the common case of consecutive
/// little-endian `float`s without a dispatch per value.
enum Floats<const N: usize> {
    /// Consecutive little-endian `float`s from this offset.
    Packed(usize),
    /// Any types, anywhere in the record.
    Any([Field; N]),
}

impl<const N: usize> Floats<N> {
    /// The group of `fields`, or `None` unless there are `N`.
    fn new(fields: &[Field]) -> Option<Self> {
        let fields: [Field; N] = fields.try_into().ok()?;
        let first = fields[0].offset;
        let packed = fields
            .iter()
            .enumerate()
            .all(|(k, f)| matches!(f.ty, Scalar::F32) && !f.big && f.offset == first + 4 * k);
        Some(if packed {
            Floats::Packed(first)
        } else {
            Floats::Any(fields)
        })
    }

    #[inline(always)]
    fn read(&self, record: &[u8]) -> [f32; N] {
        match self {
            Floats::Packed(at) => std::array::from_fn(|k| {
                let b = &record[at + 4 * k..at + 4 * k + 4];
                f32::from_le_bytes([b[0], b[1], b[2], b[3]])
            }),
            Floats::Any(fields) => fields.map(|f| f.read(record)),
        }
    }

    /// The reader of record `i` of `table`, which raises `bad` at a non-finite value.
    fn checked<'a>(
        &'a self,
        table: &'a Table<'_>,
        bad: &'a AtomicBool,
    ) -> impl Fn(usize) -> [f32; N] + Sync + Send + 'a {
        move |i| {
            let values = self.read(table.record(i));
            if values.iter().any(|v| !v.is_finite()) {
                bad.store(true, Ordering::Relaxed);
            }
            values
        }
    }
}

/// One scalar property of a record: where it is, its type and byte order.
#[derive(Clone, Copy)]
struct Field {
    offset: usize,
    ty: Scalar,
    big: bool,
}

impl Field {
    /// The value as `f32`, as the general reader converts it (`as f32`).
    #[inline(always)]
    fn read(self, record: &[u8]) -> f32 {
        match self.ty {
            Scalar::F32 => f32::from_bits(self.bits::<4>(record) as u32),
            Scalar::F64 => f64::from_bits(self.bits::<8>(record)) as f32,
            _ => self.integer(record) as f32,
        }
    }

    /// An integer property's value; -1, which no count or index accepts, for a `float` or
    /// `double` (a list of such values is left to the general reader).
    #[inline(always)]
    fn integer(self, record: &[u8]) -> i64 {
        match self.ty {
            Scalar::I8 => i64::from(self.bits::<1>(record) as u8 as i8),
            Scalar::U8 => self.bits::<1>(record) as i64,
            Scalar::I16 => i64::from(self.bits::<2>(record) as u16 as i16),
            Scalar::U16 => self.bits::<2>(record) as i64,
            Scalar::I32 => i64::from(self.bits::<4>(record) as u32 as i32),
            Scalar::U32 => self.bits::<4>(record) as i64,
            Scalar::F32 | Scalar::F64 => -1,
        }
    }

    /// The `N` bytes at the field, in its byte order, as an unsigned integer.
    #[inline(always)]
    fn bits<const N: usize>(self, record: &[u8]) -> u64 {
        let mut bytes = [0u8; 8];
        let raw = &record[self.offset..self.offset + N];
        if self.big {
            bytes[8 - N..].copy_from_slice(raw);
            u64::from_be_bytes(bytes)
        } else {
            bytes[..N].copy_from_slice(raw);
            u64::from_le_bytes(bytes)
        }
    }
}

/// A PLY scalar type.
#[derive(Clone, Copy)]
pub(super) enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    pub(super) fn of(ty: &ScalarType) -> Self {
        match ty {
            ScalarType::Char => Scalar::I8,
            ScalarType::UChar => Scalar::U8,
            ScalarType::Short => Scalar::I16,
            ScalarType::UShort => Scalar::U16,
            ScalarType::Int => Scalar::I32,
            ScalarType::UInt => Scalar::U32,
            ScalarType::Float => Scalar::F32,
            ScalarType::Double => Scalar::F64,
        }
    }

    /// The bytes of one value.
    pub(super) fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use ply_rs_bw::parser::{Parser, Reader};

    use super::super::{Record, parse_ply};

    /// A PLY file as its header's element lines and, per record, its values with their types.
    struct Ply {
        elements: &'static str,
        records: Vec<Vec<(&'static str, f64)>>,
    }

    impl Ply {
        fn bytes(&self, format: &str) -> Vec<u8> {
            let mut out =
                format!("ply\nformat {format} 1.0\n{}end_header\n", self.elements).into_bytes();
            for record in &self.records {
                if format == "ascii" {
                    let text: Vec<String> = record
                        .iter()
                        .map(|&(ty, v)| {
                            let mut bytes = Vec::new();
                            encode(ty, v, false, &mut bytes);
                            decode(ty, &bytes).to_string()
                        })
                        .collect();
                    out.extend(text.join(" ").bytes().chain([b'\n']));
                } else {
                    for &(ty, v) in record {
                        encode(ty, v, format == "binary_big_endian", &mut out);
                    }
                }
            }
            out
        }

        /// Whether the fast path takes the file in `format`.
        fn taken(&self, format: &str) -> bool {
            let bytes = self.bytes(format);
            let mut reader = Reader::new(&bytes[..]);
            let header = Parser::<Record>::new().read_header(&mut reader).unwrap();
            super::parse(&header, reader.get_ref()).is_some()
        }
    }

    fn encode(ty: &str, v: f64, big: bool, out: &mut Vec<u8>) {
        macro_rules! put {
            ($t:ty) => {{
                let x = v as $t;
                out.extend_from_slice(&if big {
                    x.to_be_bytes()
                } else {
                    x.to_le_bytes()
                })
            }};
        }
        match ty {
            "char" => put!(i8),
            "uchar" => put!(u8),
            "short" => put!(i16),
            "ushort" => put!(u16),
            "int" => put!(i32),
            "uint" => put!(u32),
            "float" => put!(f32),
            "double" => put!(f64),
            other => panic!("no type {other}"),
        }
    }

    /// The value `encode` wrote, exactly (as f64).
    fn decode(ty: &str, b: &[u8]) -> f64 {
        match ty {
            "char" => f64::from(b[0] as i8),
            "uchar" => f64::from(b[0]),
            "short" => f64::from(i16::from_le_bytes([b[0], b[1]])),
            "ushort" => f64::from(u16::from_le_bytes([b[0], b[1]])),
            "int" => f64::from(i32::from_le_bytes(b[..4].try_into().unwrap())),
            "uint" => f64::from(u32::from_le_bytes(b[..4].try_into().unwrap())),
            "float" => f64::from(f32::from_le_bytes(b[..4].try_into().unwrap())),
            _ => f64::from_le_bytes(b[..8].try_into().unwrap()),
        }
    }

    /// Vertex records of `types` (one per property), with values that no two vertices share.
    fn vertices(n: usize, types: &[&'static str]) -> Vec<Vec<(&'static str, f64)>> {
        (0..n)
            .map(|i| {
                let v = |k: usize| (i * 7 + k * 3) as f64 * 0.37 - 1.3;
                types.iter().enumerate().map(|(k, &t)| (t, v(k))).collect()
            })
            .collect()
    }

    fn face(
        prefix: &[(&'static str, f64)],
        count: &'static str,
        index: &'static str,
        corners: &[u32],
    ) -> Vec<(&'static str, f64)> {
        let mut r = prefix.to_vec();
        r.push((count, corners.len() as f64));
        r.extend(corners.iter().map(|&c| (index, f64::from(c))));
        r
    }

    const TRIANGLES: [[u32; 3]; 3] = [[0, 1, 2], [2, 3, 4], [4, 0, 2]];

    /// Layouts the fast path must read exactly as the general reader reads their ASCII twin.
    fn layouts() -> Vec<Ply> {
        let plain = {
            let mut records = vertices(5, &["float"; 3]);
            records.extend(TRIANGLES.map(|t| face(&[], "uchar", "int", &t)));
            Ply {
                elements: "element vertex 5\nproperty float x\nproperty float y\nproperty float z\nelement face 3\nproperty list uchar int vertex_indices\n",
                records,
            }
        };
        let rich = {
            let mut records = vertices(
                5,
                &[
                    "double", "double", "double", "float", "float", "float", "uchar", "float",
                    "float",
                ],
            );
            records.extend(TRIANGLES.map(|t| face(&[("short", -2.0)], "int", "uint", &t)));
            records.push(vec![("int", 7.0)]);
            Ply {
                elements: "element vertex 5\nproperty double x\nproperty double y\nproperty double z\nproperty float nx\nproperty float ny\nproperty float nz\nproperty uchar red\nproperty float s\nproperty float t\nelement face 3\nproperty short flags\nproperty list int uint vertex_index\nelement extra 1\nproperty int junk\n",
                records,
            }
        };
        vec![plain, rich]
    }

    #[test]
    fn fixed_layouts_read_as_the_general_reader_reads_them() {
        for ply in layouts() {
            let general = parse_ply(Path::new("a.ply"), &ply.bytes("ascii")).unwrap();
            for format in ["binary_little_endian", "binary_big_endian"] {
                assert!(ply.taken(format), "{format}: {}", ply.elements);
                let bulk = parse_ply(Path::new("b.ply"), &ply.bytes(format)).unwrap();
                assert_eq!(bulk, general, "{format}: {}", ply.elements);
            }
            assert!(!ply.taken("ascii"));
        }
        let rich = &layouts()[1];
        let mesh = parse_ply(Path::new("b.ply"), &rich.bytes("binary_big_endian")).unwrap();
        assert_eq!(mesh.indices, TRIANGLES.to_vec());
        assert_eq!(
            mesh.positions.points()[1],
            [
                (7.0 * 0.37 - 1.3) as f32,
                (10.0 * 0.37 - 1.3) as f32,
                (13.0 * 0.37 - 1.3) as f32
            ]
        );
        assert_eq!(
            mesh.uvs.as_ref().unwrap()[0],
            [(21.0 * 0.37 - 1.3) as f32, (24.0 * 0.37 - 1.3) as f32]
        );
        assert!(mesh.normals.is_some());
    }

    #[test]
    fn what_needs_the_general_reader_is_left_to_it() {
        let base = &layouts()[0];
        let with = |change: &dyn Fn(&mut Ply)| {
            let mut ply = Ply {
                elements: base.elements,
                records: base.records.clone(),
            };
            change(&mut ply);
            ply
        };
        let cases = [
            (
                "a quad",
                with(&|p| p.records[5] = face(&[], "uchar", "int", &[0, 1, 2, 3])),
            ),
            ("a NaN", with(&|p| p.records[2][1].1 = f64::NAN)),
            (
                "an infinite value",
                with(&|p| p.records[0][0].1 = f64::INFINITY),
            ),
            (
                "an index out of range",
                with(&|p| p.records[6] = face(&[], "uchar", "int", &[0, 1, 5])),
            ),
            (
                "a negative index",
                with(&|p| p.records[7] = face(&[], "uchar", "int", &[0, -1i32 as u32, 2])),
            ),
            (
                "a truncated payload",
                with(&|p| {
                    p.records.pop();
                }),
            ),
            (
                "a list in the vertices",
                with(&|p| {
                    p.elements = "element vertex 5\nproperty float x\nproperty float y\nproperty float z\nproperty list uchar float w\nelement face 3\nproperty list uchar int vertex_indices\n";
                }),
            ),
            (
                "float indices",
                with(&|p| {
                    p.elements = "element vertex 5\nproperty float x\nproperty float y\nproperty float z\nelement face 3\nproperty list uchar float vertex_indices\n";
                    for r in &mut p.records[5..] {
                        for v in &mut r[1..] {
                            v.0 = "float";
                        }
                    }
                }),
            ),
            (
                "no faces",
                with(&|p| {
                    p.elements = "element vertex 5\nproperty float x\nproperty float y\nproperty float z\nelement face 0\nproperty list uchar int vertex_indices\n";
                    p.records.truncate(5);
                }),
            ),
        ];
        for (what, ply) in &cases {
            assert!(!ply.taken("binary_little_endian"), "{what}");
        }
        // The general reader still reads the quad as a fan, and reports the rest.
        let quad = parse_ply(
            Path::new("q.ply"),
            &cases[0].1.bytes("binary_little_endian"),
        )
        .unwrap();
        assert_eq!(quad.indices[..2], [[0, 1, 2], [0, 2, 3]]);
        let error = |i: usize| {
            parse_ply(
                Path::new("q.ply"),
                &cases[i].1.bytes("binary_little_endian"),
            )
            .unwrap_err()
            .to_string()
        };
        assert_eq!(
            error(1),
            "q.ply: vertex 2: vertex value `NaN` is not a finite number"
        );
        assert!(
            error(3).starts_with("q.ply: face 1: face refers to vertex 5"),
            "{}",
            error(3)
        );
    }
}
