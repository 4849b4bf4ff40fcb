//! Wavefront OBJ at disk speed: the file is memory-mapped, cut into chunks on line boundaries,
//! and parsed in parallel straight into the final [`MeshBuffers`].
//!
//! Two parallel passes over the chunks: the first counts each chunk's lines, vertices, texture
//! coordinates, normals and triangles (and notes its `usemtl`, `mtllib`, `g` and `o`
//! statements); prefix sums then give every chunk its first line number, its first global index
//! of each kind (to resolve negative, relative indices) and its slice of the final buffers, which
//! the second pass fills in place. Errors name the file and the 1-based line; of several, the
//! first in the file is reported.
//!
//! Semantics follow `tobj` with `triangulate` and `single_index` (what the renderer used): faces
//! are triangulated as fans `(0, i, i + 1)`; a triangle corner gets the position, texture
//! coordinate and normal its face vertex names; normals are kept only when every corner has one;
//! `v x y z w` divides by `w`; vertex colours are ignored. Where the
//! indices of texture coordinates and normals equal the position indices (or are absent), the
//! positions are the file's `v` statements in file order, unreferenced ones included; otherwise
//! each distinct (position, texture coordinate, normal) triple becomes one vertex, in order of
//! first use. Beyond `tobj`: `\` line continuations, `#` comments after a statement, `vt u`
//! with one value; texture coordinates are kept when any corner has one, the corners without
//! one get (0, 0) (as distinct vertices) and are counted in [`MeshBuffers::uv_missing`]; a bare
//! `usemtl` (no name, as in assimp's `empty_mat.obj`) means no material from there on
//! ([`NO_MATERIAL`]); a UTF-8 byte-order mark is skipped and UTF-16 text (with its byte-order
//! mark) is read as its UTF-8 equivalent. Stricter than `tobj`: NaN and infinite values, index 0, faces with one or two
//! vertices, and faces naming texture coordinates or normals that the file lacks are errors.
//! `l` and `p` statements and unknown keywords are ignored.
//!
//! ```
//! use metarender_meshio::parse_obj;
//! let mesh = parse_obj("q.obj".as_ref(), b"v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nusemtl red\nf 1 2 3 -1\n").unwrap();
//! assert_eq!(mesh.indices, vec![[0, 1, 2], [0, 2, 3]]);
//! assert_eq!(mesh.material_of(1), Some("red"));
//! ```

use std::collections::HashMap;
use std::ops::Range;
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering::Relaxed};

use rayon::prelude::*;

use crate::buffers::{GroupStart, MeshBuffers, NO_MATERIAL, Positions};
use crate::error::{Element, MeshError, Problem};
use crate::lex::{self, Lines};
use crate::source::Source;

mod plain;

/// A missing texture-coordinate or normal index of a triangle corner.
const MISSING: u32 = u32::MAX;

/// Reads the OBJ file at `path` (a regular file, memory-mapped).
///
/// # Errors
/// [`MeshError`] for a file that cannot be mapped or is not a regular file, and for the first
/// malformed line, with its number.
pub fn load_obj(path: &Path) -> Result<MeshBuffers, MeshError> {
    let source = Source::open(path)?;
    parse_obj(path, source.bytes())
}

/// Parses OBJ text; `path` only names the file in errors.
///
/// # Errors
/// [`MeshError::Line`] for the first malformed line, [`MeshError::File`] for a file without
/// triangles or with more vertices than 32-bit indices address.
pub fn parse_obj(path: &Path, bytes: &[u8]) -> Result<MeshBuffers, MeshError> {
    let text = lex::utf8(bytes);
    let bytes = &*text;
    let ranges = chunks(bytes);
    let census: Vec<Census> = ranges
        .par_iter()
        .map(|r| Census::of(&bytes[r.clone()]))
        .collect();
    let plan = Plan::new(path, &census)?;

    let len = |n: u64| usize::try_from(n).expect("counts fit the address space of the mapped file");
    let tris = len(plan.totals.tris);
    let mut positions = Positions::zeroed(len(plan.totals.v));
    let mut texcoords = vec![[0.0f32; 2]; len(plan.totals.vt)];
    let mut normals = vec![[0.0f32; 3]; len(plan.totals.vn)];
    let mut indices = vec![[0u32; 3]; tris];
    let sized = |present: bool| if present { tris } else { 0 };
    let mut corner_vt = vec![[MISSING; 3]; sized(plan.totals.vt > 0)];
    let mut corner_vn = vec![[MISSING; 3]; sized(plan.totals.vn > 0)];
    let mut face_material = vec![NO_MATERIAL; sized(!plan.material_names.is_empty())];

    let mut jobs = Vec::with_capacity(ranges.len());
    {
        let mut out = Out {
            positions: positions.points_mut(),
            texcoords: &mut texcoords,
            normals: &mut normals,
            indices: &mut indices,
            corner_vt: &mut corner_vt,
            corner_vn: &mut corner_vn,
            face_material: &mut face_material,
        };
        for ((range, c), start) in ranges.iter().zip(&census).zip(&plan.starts) {
            jobs.push((&bytes[range.clone()], *start, out.split_off_front(c)));
        }
    }
    // The index of the first chunk known to fail: the chunks after it need not finish.
    let first_failed = AtomicUsize::new(usize::MAX);
    let results: Vec<Result<(), MeshError>> = jobs
        .into_par_iter()
        .enumerate()
        .map(|(i, (text, start, out))| {
            let r = Chunk::parse(text, start, out, &plan, || first_failed.load(Relaxed) < i);
            if r.is_err() {
                first_failed.fetch_min(i, Relaxed);
            }
            r
        })
        .collect();
    results.into_iter().collect::<Result<(), _>>()?;
    if tris == 0 {
        return Err(MeshError::File {
            path: path.to_owned(),
            problem: Problem::NoTriangles,
        });
    }

    let mut mesh = MeshBuffers::new(positions, indices);
    mesh.face_material = face_material;
    mesh.material_names = plan.material_names;
    mesh.mtllibs = census.iter().flat_map(|c| c.mtllibs.clone()).collect();
    mesh.groups = plan.groups;
    single_index(&mut mesh, (texcoords, corner_vt), (normals, corner_vn));
    Ok(mesh)
}

/// Cuts `bytes` into chunks that end on (uncontinued) line breaks, a few per thread.
fn chunks(bytes: &[u8]) -> Vec<Range<usize>> {
    let target = (bytes.len() / (8 * rayon::current_num_threads())).clamp(1 << 16, 1 << 24);
    let mut ranges = Vec::new();
    let mut start = 0;
    while start < bytes.len() {
        let end = lex::line_boundary_after(bytes, start + target);
        ranges.push(start..end);
        start = end;
    }
    ranges
}

/// Counts of one chunk, or running totals.
#[derive(Debug, Clone, Copy, Default)]
struct Counts {
    lines: u64,
    v: u64,
    vt: u64,
    vn: u64,
    tris: u64,
}

/// What the first pass learns about one chunk.
#[derive(Debug, Default)]
struct Census {
    counts: Counts,
    /// Every `usemtl` name, in order (`None` for a bare `usemtl`).
    usemtl: Vec<Option<String>>,
    mtllibs: Vec<String>,
    /// `g`/`o` names with the chunk-local index of their first triangle.
    groups: Vec<(String, u64)>,
}

impl Census {
    fn of(text: &[u8]) -> Census {
        let mut c = Census::default();
        if memchr::memchr(b'\\', text).is_none() {
            c.count_plain(text);
            return c;
        }
        let mut lines = Lines::new(text, 0);
        for line in lines.by_ref() {
            c.statement(&line.text);
        }
        c.counts.lines = lines.next_number();
        c
    }

    /// Counts one logical line.
    fn statement(&mut self, text: &[u8]) {
        let Some((key, rest)) = lex::keyword(text) else {
            return;
        };
        let n = &mut self.counts;
        match key {
            b"v" => n.v += 1,
            b"vt" => n.vt += 1,
            b"vn" => n.vn += 1,
            b"f" => n.tris += (lex::tokens(rest).count() as u64).saturating_sub(2),
            b"usemtl" => self
                .usemtl
                .push((!rest.is_empty()).then(|| lex::show(rest))),
            b"mtllib" if !rest.is_empty() => self.mtllibs.push(lex::show(rest)),
            b"g" | b"o" => self.groups.push((lex::show(rest), n.tris)),
            _ => {}
        }
    }
}

/// Where one chunk starts: its first line and the global counts before it.
#[derive(Debug, Clone, Copy)]
struct Start {
    before: Counts,
    material: u32,
}

/// The result of the first pass: totals, each chunk's start, the material and group tables.
struct Plan<'p> {
    path: &'p Path,
    totals: Counts,
    starts: Vec<Start>,
    material_names: Vec<String>,
    material_slots: HashMap<String, u32>,
    groups: Vec<GroupStart>,
}

impl<'p> Plan<'p> {
    fn new(path: &'p Path, census: &[Census]) -> Result<Plan<'p>, MeshError> {
        let mut plan = Plan {
            path,
            totals: Counts {
                lines: 1,
                ..Counts::default()
            },
            starts: Vec::with_capacity(census.len()),
            material_names: Vec::new(),
            material_slots: HashMap::new(),
            groups: Vec::new(),
        };
        let mut material = NO_MATERIAL;
        for c in census {
            plan.starts.push(Start {
                before: plan.totals,
                material,
            });
            for name in &c.usemtl {
                let Some(name) = name else {
                    material = NO_MATERIAL;
                    continue;
                };
                let next = plan.material_names.len() as u32;
                material = *plan.material_slots.entry(name.clone()).or_insert(next);
                if material == next {
                    plan.material_names.push(name.clone());
                }
            }
            for (name, first) in &c.groups {
                plan.groups.push(GroupStart {
                    name: name.clone(),
                    first_triangle: (plan.totals.tris + first) as usize,
                });
            }
            let t = &mut plan.totals;
            let n = c.counts;
            (t.lines, t.v, t.vt, t.vn, t.tris) = (
                t.lines + n.lines,
                t.v + n.v,
                t.vt + n.vt,
                t.vn + n.vn,
                t.tris + n.tris,
            );
        }
        for (what, count) in [
            (Element::Vertex, plan.totals.v),
            (Element::TexCoord, plan.totals.vt),
            (Element::Normal, plan.totals.vn),
        ] {
            if count >= u64::from(MISSING) {
                return Err(MeshError::File {
                    path: path.to_owned(),
                    problem: Problem::TooMany { what, count },
                });
            }
        }
        Ok(plan)
    }

    /// `problem` on line `line` of the file.
    fn located(&self, line: u64, problem: Problem) -> MeshError {
        MeshError::Line {
            path: self.path.to_owned(),
            line,
            problem,
        }
    }
}

/// The slices of the final buffers that one chunk fills.
struct Out<'a> {
    positions: &'a mut [[f32; 3]],
    texcoords: &'a mut [[f32; 2]],
    normals: &'a mut [[f32; 3]],
    indices: &'a mut [[u32; 3]],
    corner_vt: &'a mut [[u32; 3]],
    corner_vn: &'a mut [[u32; 3]],
    face_material: &'a mut [u32],
}

/// Splits the first `n` elements off `slice` (none from an empty, unallocated buffer).
fn front<'a, T>(slice: &mut &'a mut [T], n: u64) -> &'a mut [T] {
    let n = if slice.is_empty() { 0 } else { n as usize };
    let (head, tail) = std::mem::take(slice).split_at_mut(n);
    *slice = tail;
    head
}

impl<'a> Out<'a> {
    /// The part of the buffers for a chunk with census `c`; `self` keeps the rest.
    fn split_off_front(&mut self, c: &Census) -> Out<'a> {
        let n = c.counts;
        Out {
            positions: front(&mut self.positions, n.v),
            texcoords: front(&mut self.texcoords, n.vt),
            normals: front(&mut self.normals, n.vn),
            indices: front(&mut self.indices, n.tris),
            corner_vt: front(&mut self.corner_vt, n.tris),
            corner_vn: front(&mut self.corner_vn, n.tris),
            face_material: front(&mut self.face_material, n.tris),
        }
    }
}

/// The second pass over one chunk.
struct Chunk<'a, 'p> {
    plan: &'a Plan<'p>,
    out: Out<'a>,
    /// Global counts before the current line.
    at: Counts,
    /// Chunk-local counts of what has been written.
    done: Counts,
    material: u32,
    /// The current face's corners: position, texture-coordinate and normal indices.
    corners: Vec<[u32; 3]>,
}

impl<'a, 'p> Chunk<'a, 'p> {
    /// Parses the chunk, or stops early (its result is then moot) once `moot()` says that an
    /// earlier chunk failed.
    fn parse(
        text: &[u8],
        start: Start,
        out: Out<'a>,
        plan: &'a Plan<'p>,
        moot: impl Fn() -> bool,
    ) -> Result<(), MeshError> {
        let mut chunk = Chunk {
            plan,
            out,
            at: start.before,
            done: Counts::default(),
            material: start.material,
            corners: Vec::new(),
        };
        if memchr::memchr(b'\\', text).is_none() {
            return chunk.parse_plain(text, start.before.lines, moot);
        }
        for line in Lines::new(text, start.before.lines) {
            if line.number.is_multiple_of(4096) && moot() {
                return Ok(());
            }
            chunk
                .statement(&line.text)
                .map_err(|problem| plan.located(line.number, problem))?;
        }
        Ok(())
    }

    /// Stores the next `v`.
    fn push_vertex(&mut self, p: [f32; 3]) {
        self.out.positions[self.done.v as usize] = p;
        self.done.v += 1;
        self.at.v += 1;
    }

    /// Stores the next `vt`.
    fn push_texcoord(&mut self, uv: [f32; 2]) {
        self.out.texcoords[self.done.vt as usize] = uv;
        self.done.vt += 1;
        self.at.vt += 1;
    }

    /// Stores the next `vn`.
    fn push_normal(&mut self, n: [f32; 3]) {
        self.out.normals[self.done.vn as usize] = n;
        self.done.vn += 1;
        self.at.vn += 1;
    }

    fn statement(&mut self, text: &[u8]) -> Result<(), Problem> {
        let Some((key, rest)) = lex::keyword(text) else {
            return Ok(());
        };
        match key {
            b"v" => self.push_vertex(vertex(rest)?),
            b"vt" => self.push_texcoord(fixed(
                rest,
                Element::TexCoord,
                ("vt", "1 to 3 values (u [v [w]])"),
                1..=3,
            )?),
            b"vn" => {
                self.push_normal(fixed(rest, Element::Normal, ("vn", "3 values"), 3..=3)?);
            }
            b"f" => self.face(rest)?,
            b"usemtl" if rest.is_empty() => self.material = NO_MATERIAL,
            b"usemtl" => {
                // The first pass entered every `usemtl` name, converted the same way.
                self.material = self.plan.material_slots[&*String::from_utf8_lossy(rest)];
            }
            b"mtllib" if rest.is_empty() => {
                return Err(Problem::MissingName { keyword: "mtllib" });
            }
            _ => {}
        }
        Ok(())
    }

    fn face(&mut self, rest: &[u8]) -> Result<(), Problem> {
        self.corners.clear();
        for token in lex::tokens(rest) {
            let written = lex::parse_slashed(token).ok_or_else(|| Problem::MalformedIndex {
                token: lex::show(token),
            })?;
            let corner = self.corner(written)?;
            self.corners.push(corner);
        }
        self.fan()
    }

    /// Triangulates the face of `self.corners` as a fan `(0, i, i + 1)`.
    fn fan(&mut self) -> Result<(), Problem> {
        if self.corners.len() < 3 {
            return Err(Problem::TooFewFaceVertices {
                found: self.corners.len(),
            });
        }
        let c = &self.corners;
        for i in 1..c.len() - 1 {
            let t = self.done.tris as usize;
            let fan = [c[0], c[i], c[i + 1]];
            self.out.indices[t] = fan.map(|k| k[0]);
            if let Some(slot) = self.out.corner_vt.get_mut(t) {
                *slot = fan.map(|k| k[1]);
            }
            if let Some(slot) = self.out.corner_vn.get_mut(t) {
                *slot = fan.map(|k| k[2]);
            }
            if let Some(slot) = self.out.face_material.get_mut(t) {
                *slot = self.material;
            }
            self.done.tris += 1;
        }
        Ok(())
    }

    /// Resolves one face vertex, as written (`v`, `v/vt`, `v//vn` or `v/vt/vn`), to 0-based
    /// indices.
    fn corner(&self, written: [Option<i64>; 3]) -> Result<[u32; 3], Problem> {
        self.resolve_corner(written, resolve)
    }

    /// Resolves each index that `written` has by `one(kind, index, before, total)`, where
    /// `before` is how many of that kind come before the current line and `total` how many
    /// the file has; the absent ones are [`MISSING`].
    fn resolve_corner<E>(
        &self,
        written: [Option<i64>; 3],
        one: impl Fn(Element, i64, u64, u64) -> Result<u32, E>,
    ) -> Result<[u32; 3], E> {
        let kinds = [
            (Element::Vertex, self.at.v, self.plan.totals.v),
            (Element::TexCoord, self.at.vt, self.plan.totals.vt),
            (Element::Normal, self.at.vn, self.plan.totals.vn),
        ];
        let mut corner = [MISSING; 3];
        for ((slot, index), (what, before, total)) in corner.iter_mut().zip(written).zip(kinds) {
            if let Some(index) = index {
                *slot = one(what, index, before, total)?;
            }
        }
        Ok(corner)
    }
}

/// A 1-based (or negative, relative) OBJ index as a 0-based one.
fn resolve(what: Element, index: i64, before: u64, total: u64) -> Result<u32, Problem> {
    zero_based(index, before, total).ok_or(match index {
        0 => Problem::ZeroIndex { what },
        i => Problem::IndexOutOfRange {
            what,
            index,
            count: if i > 0 { total } else { before },
        },
    })
}

/// The 0-based index of the 1-based (or negative, relative) `index`, with `before` items before
/// the current line and `total` in the file; `None` for 0 and out of range.
fn zero_based(index: i64, before: u64, total: u64) -> Option<u32> {
    let zero_based = match index {
        0 => None,
        i if i > 0 => Some(i.unsigned_abs() - 1).filter(|&i| i < total),
        i => before.checked_sub(i.unsigned_abs()),
    };
    // Totals were checked to fit u32 in `Plan::new`.
    zero_based.map(|i| i as u32)
}

fn arity(keyword: &'static str, expected: &'static str, found: usize) -> Problem {
    Problem::Arity {
        keyword,
        expected,
        found,
    }
}

/// Parses finite numbers into `out` (those beyond its length are only checked); returns how
/// many there are.
fn numbers(text: &[u8], what: Element, out: &mut [f32]) -> Result<usize, Problem> {
    let mut n = 0;
    for token in lex::tokens(text) {
        let value = number(token, what)?;
        if let Some(slot) = out.get_mut(n) {
            *slot = value;
        }
        n += 1;
    }
    Ok(n)
}

/// The first `N` of a statement's numbers (missing ones 0), whose count must lie in `allowed`.
fn fixed<const N: usize>(
    text: &[u8],
    what: Element,
    (keyword, expected): (&'static str, &'static str),
    allowed: std::ops::RangeInclusive<usize>,
) -> Result<[f32; N], Problem> {
    let mut values = [0.0; N];
    let n = numbers(text, what, &mut values)?;
    if allowed.contains(&n) {
        Ok(values)
    } else {
        Err(arity(keyword, expected, n))
    }
}

/// One finite number.
pub(crate) fn number(token: &[u8], what: Element) -> Result<f32, Problem> {
    let value = lex::parse_f32(token).ok_or_else(|| Problem::MalformedNumber {
        what,
        token: lex::show(token),
    })?;
    if !value.is_finite() {
        return Err(Problem::NonFinite {
            what,
            token: lex::show(token),
        });
    }
    Ok(value)
}

/// `v x y z [w | r g b]`.
fn vertex(text: &[u8]) -> Result<[f32; 3], Problem> {
    let mut values = [0.0f32; 4];
    let n = numbers(text, Element::Vertex, &mut values)?;
    let p = [values[0], values[1], values[2]];
    let w = values[3];
    match n {
        3 | 6 => Ok(p),
        4 if w == 0.0 => Err(Problem::ZeroWeight),
        4 => {
            let p = p.map(|x| x / w);
            if p.iter().all(|x| x.is_finite()) {
                Ok(p)
            } else {
                Err(Problem::NonFinite {
                    what: Element::Vertex,
                    token: format!(
                        "{} / {w}",
                        values[..3]
                            .iter()
                            .map(f32::to_string)
                            .collect::<Vec<_>>()
                            .join(" ")
                    ),
                })
            }
        }
        _ => Err(arity(
            "v",
            "3 coordinates, 4 with a weight or 6 with a colour",
            n,
        )),
    }
}

/// How the corners of a triangle use one attribute (texture coordinates or normals).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Usage {
    /// The attribute is dropped: no corner has one (or, for normals, some corner has none).
    Dropped,
    /// Every corner uses the index of its position.
    Aligned,
    /// Some corner uses another index, or has none: vertices must be split.
    Split,
}

/// How the triangles `indices` use the attribute `corners`, and how many corners lack it;
/// `partial` keeps an attribute that only some corners have (those without get the default).
fn usage(indices: &[[u32; 3]], corners: &[[u32; 3]], partial: bool) -> (Usage, usize) {
    if corners.is_empty() {
        return (Usage::Dropped, 0);
    }
    let (missing, differs) = indices
        .par_iter()
        .zip(corners)
        .map(|(v, a)| {
            let missing = a.iter().filter(|&&i| i == MISSING).count();
            (
                missing,
                v.iter().zip(a).any(|(v, a)| *a != MISSING && v != a),
            )
        })
        .reduce(|| (0, false), |x, y| (x.0 + y.0, x.1 || y.1));
    let usage = match (missing, differs) {
        (0, false) => Usage::Aligned,
        (0, true) => Usage::Split,
        (m, _) if !partial || m == 3 * corners.len() => Usage::Dropped,
        _ => Usage::Split,
    };
    (usage, if usage == Usage::Dropped { 0 } else { missing })
}

/// Turns per-corner attribute indices into one index per vertex, as `tobj`'s `single_index`.
fn single_index(
    mesh: &mut MeshBuffers,
    (texcoords, corner_vt): (Vec<[f32; 2]>, Vec<[u32; 3]>),
    (normals, corner_vn): (Vec<[f32; 3]>, Vec<[u32; 3]>),
) {
    let (uv, uv_missing) = usage(&mesh.indices, &corner_vt, true);
    let (vn, _) = usage(&mesh.indices, &corner_vn, false);
    mesh.uv_missing = uv_missing;
    if uv != Usage::Split && vn != Usage::Split {
        let n = mesh.positions.len();
        mesh.uvs = aligned(texcoords, uv, n);
        mesh.normals = aligned(normals, vn, n);
        return;
    }
    // Split vertices: one per distinct (position, kept texture coordinate, kept normal).
    let keep = |u: Usage, corners: &[[u32; 3]], t: usize, k: usize| {
        if u == Usage::Dropped {
            MISSING
        } else {
            corners[t][k]
        }
    };
    let mut slots: HashMap<[u32; 3], u32> = HashMap::new();
    let mut keys: Vec<[u32; 3]> = Vec::new();
    for (t, tri) in mesh.indices.iter_mut().enumerate() {
        for (k, index) in tri.iter_mut().enumerate() {
            let key = [
                *index,
                keep(uv, &corner_vt, t, k),
                keep(vn, &corner_vn, t, k),
            ];
            let next = keys.len() as u32;
            *index = *slots.entry(key).or_insert_with(|| {
                keys.push(key);
                next
            });
        }
    }
    let points = mesh.positions.points();
    let split: Vec<[f32; 3]> = keys.iter().map(|k| points[k[0] as usize]).collect();
    mesh.positions = Positions::from_points(&split);
    mesh.uvs = gather(&texcoords, &keys, 1, uv);
    mesh.normals = gather(&normals, &keys, 2, vn);
}

/// An attribute whose corners use the position indices, as one value per position.
fn aligned<T: Clone + Default>(mut values: Vec<T>, usage: Usage, n: usize) -> Option<Vec<T>> {
    (usage == Usage::Aligned).then(|| {
        values.resize(n, T::default());
        values
    })
}

/// An attribute of split vertices: the value named by entry `i` of each key (the default for a
/// corner without one).
fn gather<T: Copy + Default>(
    values: &[T],
    keys: &[[u32; 3]],
    i: usize,
    usage: Usage,
) -> Option<Vec<T>> {
    (usage != Usage::Dropped).then(|| {
        keys.iter()
            .map(|k| values.get(k[i] as usize).copied().unwrap_or_default())
            .collect()
    })
}
