//! Loop subdivision with pbrt-v4's rules, the limit-surface projection and limit normals.
//!
//! \[Loop87\] C. Loop, Smooth Subdivision Surfaces Based on Triangles, MSc thesis, Utah, 1987.
//! \[PBR4\] Pharr, Jakob, Humphreys, Physically Based Rendering, 4th ed., `loopsubdiv` (the rules
//!        and their order, read from pbrt-v4's `util/loopsubdiv.cpp`).
//!
//! Each level splits every triangle into four. Even (old) vertices move by the one-ring rule,
//! weight β(n) = 3/16 for valence n = 3 and 3/(8n) otherwise (1/16 for the regular n = 6), or
//! on a boundary by 1/8 of each boundary neighbour; odd (new, edge) vertices take 3/8 of the
//! edge's ends and 1/8 of the two opposite vertices, or the edge's midpoint on a boundary.
//! After the last level every vertex goes to its limit position — one-ring weight
//! 1/(n + 3/(8β(n))), boundary weight 1/5 — and gets the unit limit normal from the tangent
//! masks S and T, oriented with the triangles' counter-clockwise winding (T × S; pbrt's S × T
//! points the other way). Texture coordinates are dropped (as pbrt does); materials and groups follow their
//! triangles.
//!
//! The mesh is held as arrays (triangles, the neighbour across each edge, a face at each
//! vertex) rather than pbrt's pointers, so each level's steps run in parallel; new vertices are
//! numbered in pbrt's order (old vertices first, then each edge's vertex in order of the first
//! triangle that has the edge).
//!
//! ```
//! use metarender_meshio::{MeshBuffers, Positions, subdivide};
//! let tetra = MeshBuffers::new(
//!     Positions::from_points(&[[0., 0., 0.], [1., 0., 0.], [0., 1., 0.], [0., 0., 1.]]),
//!     vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
//! );
//! let fine = subdivide(&tetra, 2).unwrap();
//! assert_eq!(fine.triangle_count(), 4 * 16);
//! assert!(fine.normals.is_some());
//! ```

use rayon::prelude::*;

use crate::buffers::{GroupStart, MeshBuffers, Positions};

/// "No face": a boundary edge's missing neighbour, or an isolated vertex's missing face.
const NONE: u32 = u32::MAX;

const fn next(i: usize) -> usize {
    (i + 1) % 3
}
const fn prev(i: usize) -> usize {
    (i + 2) % 3
}

/// A mesh that Loop subdivision cannot refine.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SubdivideError {
    /// A triangle names a vertex that does not exist.
    #[error("triangle {triangle} refers to vertex {vertex}, but there are only {count}")]
    IndexOutOfRange {
        /// The triangle.
        triangle: usize,
        /// The vertex index.
        vertex: u32,
        /// The number of vertices.
        count: usize,
    },
    /// A triangle that uses one vertex twice.
    #[error("triangle {triangle} uses vertex {vertex} twice")]
    DegenerateTriangle {
        /// The triangle.
        triangle: usize,
        /// The repeated vertex.
        vertex: u32,
    },
    /// An edge shared by more than two triangles.
    #[error("edge {a}–{b} is shared by more than two triangles")]
    NonManifoldEdge {
        /// One end.
        a: u32,
        /// The other end.
        b: u32,
    },
    /// Two triangles that traverse their shared edge in the same direction.
    #[error("triangles {first} and {second} are oriented inconsistently across edge {a}–{b}")]
    InconsistentOrientation {
        /// One end.
        a: u32,
        /// The other end.
        b: u32,
        /// One triangle.
        first: u32,
        /// The other.
        second: u32,
    },
    /// The refined mesh would need more than 32-bit indices.
    #[error("{levels} levels would make more than 2^32 vertices or triangles")]
    TooLarge {
        /// The levels asked for.
        levels: u32,
    },
}

/// Refines `mesh` by `levels` levels of Loop subdivision and projects it to the limit surface.
///
/// The result has `4^levels` times the triangles, per-vertex limit normals, no texture
/// coordinates, and `mesh`'s materials and groups carried to the children of their triangles.
///
/// # Errors
/// [`SubdivideError`] for an index out of range, a degenerate triangle, an edge shared by more
/// than two triangles, inconsistent orientation, or a result too large for 32-bit indices.
pub fn subdivide(mesh: &MeshBuffers, levels: u32) -> Result<MeshBuffers, SubdivideError> {
    let grow = 4u64
        .checked_pow(levels)
        .ok_or(SubdivideError::TooLarge { levels })?;
    if (mesh.triangle_count() as u64).saturating_mul(grow) >= u64::from(NONE) {
        return Err(SubdivideError::TooLarge { levels });
    }
    let mut level = Level::new(mesh.positions.points().to_vec(), mesh.indices.clone())?;
    for _ in 0..levels {
        level = level.refine();
    }
    let (positions, normals) = level.limit();
    let children = grow as usize;
    let mut out = MeshBuffers::new(positions, level.tris);
    out.normals = Some(normals);
    out.face_material = mesh
        .face_material
        .iter()
        .flat_map(|&m| std::iter::repeat_n(m, children))
        .collect();
    out.material_names = mesh.material_names.clone();
    out.mtllibs = mesh.mtllibs.clone();
    out.groups = mesh
        .groups
        .iter()
        .map(|g| GroupStart {
            name: g.name.clone(),
            first_triangle: g.first_triangle * children,
        })
        .collect();
    Ok(out)
}

/// Per-corner data of the four children of one triangle.
type Quad = [[u32; 3]; 4];

/// One level of the subdivision mesh.
struct Level {
    p: Vec<[f32; 3]>,
    tris: Vec<[u32; 3]>,
    /// `nbr[f][k]`: the triangle across edge `(tris[f][k], tris[f][next(k)])`, or `NONE`.
    nbr: Vec<[u32; 3]>,
    /// A triangle that has the vertex, or `NONE` for an isolated vertex.
    start: Vec<u32>,
    boundary: Vec<bool>,
}

impl Level {
    /// The control mesh, with its adjacency found by sorting its half-edges.
    fn new(p: Vec<[f32; 3]>, tris: Vec<[u32; 3]>) -> Result<Level, SubdivideError> {
        let count = p.len();
        for (t, tri) in tris.iter().enumerate() {
            if let Some(&vertex) = tri.iter().find(|&&v| v as usize >= count) {
                return Err(SubdivideError::IndexOutOfRange {
                    triangle: t,
                    vertex,
                    count,
                });
            }
            if tri[0] == tri[1] || tri[0] == tri[2] || tri[1] == tri[2] {
                let vertex = if tri[0] == tri[1] || tri[0] == tri[2] {
                    tri[0]
                } else {
                    tri[1]
                };
                return Err(SubdivideError::DegenerateTriangle {
                    triangle: t,
                    vertex,
                });
            }
        }
        // Half-edges keyed by their unordered ends; a pair of equal keys is one edge.
        let mut half: Vec<(u32, u32, u32, u8)> = tris
            .par_iter()
            .enumerate()
            .flat_map_iter(|(f, tri)| {
                (0..3).map(move |k| {
                    let (a, b) = (tri[k], tri[next(k)]);
                    (a.min(b), a.max(b), f as u32, k as u8)
                })
            })
            .collect();
        half.par_sort_unstable();
        let mut nbr = vec![[NONE; 3]; tris.len()];
        let mut i = 0;
        while i < half.len() {
            let (a, b, f, k) = half[i];
            let run = half[i..]
                .iter()
                .take_while(|h| (h.0, h.1) == (a, b))
                .count();
            match run {
                1 => {}
                2 => {
                    let (_, _, g, j) = half[i + 1];
                    if tris[f as usize][k as usize] == tris[g as usize][j as usize] {
                        return Err(SubdivideError::InconsistentOrientation {
                            a,
                            b,
                            first: f,
                            second: g,
                        });
                    }
                    nbr[f as usize][k as usize] = g;
                    nbr[g as usize][j as usize] = f;
                }
                _ => return Err(SubdivideError::NonManifoldEdge { a, b }),
            }
            i += run;
        }
        let mut start = vec![NONE; count];
        for (f, tri) in tris.iter().enumerate() {
            for &v in tri {
                start[v as usize] = f as u32;
            }
        }
        let mut level = Level {
            p,
            tris,
            nbr,
            start,
            boundary: Vec::new(),
        };
        level.boundary = (0..count as u32)
            .into_par_iter()
            .map(|v| level.is_boundary(v))
            .collect();
        Ok(level)
    }

    fn vnum(&self, f: u32, v: u32) -> usize {
        let tri = &self.tris[f as usize];
        // Invariant: the walks only visit faces around `v`.
        tri.iter()
            .position(|&w| w == v)
            .expect("face has the vertex")
    }

    fn next_face(&self, f: u32, v: u32) -> u32 {
        self.nbr[f as usize][self.vnum(f, v)]
    }

    /// Whether walking around `v` from its start face ends at a missing neighbour.
    fn is_boundary(&self, v: u32) -> bool {
        let first = self.start[v as usize];
        if first == NONE {
            return false;
        }
        let mut f = first;
        loop {
            f = self.next_face(f, v);
            if f == NONE {
                return true;
            }
            if f == first {
                return false;
            }
        }
    }

    /// The one-ring of `v` in pbrt's order (on a boundary: from one boundary neighbour to the
    /// other); its length is the valence.
    fn one_ring(&self, v: u32, ring: &mut Vec<u32>) {
        ring.clear();
        let first = self.start[v as usize];
        let mut f = first;
        if !self.boundary[v as usize] {
            loop {
                let k = self.vnum(f, v);
                ring.push(self.tris[f as usize][next(k)]);
                f = self.nbr[f as usize][k];
                if f == first {
                    return;
                }
            }
        }
        // Walk forward to the boundary, then back across every face to the other boundary.
        let mut k = self.vnum(f, v);
        while self.nbr[f as usize][k] != NONE {
            f = self.nbr[f as usize][k];
            k = self.vnum(f, v);
        }
        ring.push(self.tris[f as usize][next(k)]);
        loop {
            ring.push(self.tris[f as usize][prev(k)]);
            f = self.nbr[f as usize][prev(k)];
            if f == NONE {
                return;
            }
            k = self.vnum(f, v);
        }
    }

    /// `(1 − n w) p + w Σ ring` for an interior vertex, `(1 − 2 w) p + w (first + last)` on a
    /// boundary, where `w` is `interior(n)` or `boundary`.
    fn weighted(
        &self,
        p: &[[f32; 3]],
        v: u32,
        ring: &mut Vec<u32>,
        interior: fn(usize) -> f32,
        boundary: f32,
    ) -> [f32; 3] {
        let pv = p[v as usize];
        if self.start[v as usize] == NONE {
            return pv;
        }
        self.one_ring(v, ring);
        let ends;
        let (w, neighbours): (f32, &[u32]) = if self.boundary[v as usize] {
            ends = [ring[0], ring[ring.len() - 1]];
            (boundary, &ends)
        } else {
            (interior(ring.len()), ring)
        };
        let mut sum = scale(pv, 1.0 - neighbours.len() as f32 * w);
        for &u in neighbours {
            sum = add(sum, scale(p[u as usize], w));
        }
        sum
    }

    /// One level of refinement.
    fn refine(&self) -> Level {
        let nv = self.p.len();
        let nf = self.tris.len();
        // Each edge belongs to its lower-numbered triangle, which numbers its vertex.
        let owned = |f: usize, k: usize| {
            let g = self.nbr[f][k];
            g == NONE || (f as u32) < g
        };
        let mut first_edge = Vec::with_capacity(nf);
        let mut edges = nv as u32;
        for f in 0..nf {
            first_edge.push(edges);
            edges += (0..3).filter(|&k| owned(f, k)).count() as u32;
        }
        let own_ids: Vec<[u32; 3]> = (0..nf)
            .into_par_iter()
            .map(|f| {
                let mut id = first_edge[f];
                [0, 1, 2].map(|k| {
                    if owned(f, k) {
                        id += 1;
                        id - 1
                    } else {
                        NONE
                    }
                })
            })
            .collect();
        // The edge's index in the neighbouring triangle across edge k of f.
        let across = |f: usize, k: usize| {
            let g = self.nbr[f][k] as usize;
            let (a, b) = (self.tris[f][k], self.tris[f][next(k)]);
            let j = (0..3)
                .find(|&j| self.tris[g][j] == b && self.tris[g][next(j)] == a)
                .expect("neighbours share the edge in opposite directions");
            (g, j)
        };
        let edge_id: Vec<[u32; 3]> = (0..nf)
            .into_par_iter()
            .map(|f| {
                [0, 1, 2].map(|k| {
                    if owned(f, k) {
                        own_ids[f][k]
                    } else {
                        let (g, j) = across(f, k);
                        own_ids[g][j]
                    }
                })
            })
            .collect();
        drop(own_ids);

        // Even vertices: the one-ring rule, or the boundary rule.
        let mut p: Vec<[f32; 3]> = (0..nv as u32)
            .into_par_iter()
            .map_init(Vec::new, |ring, v| {
                self.weighted(&self.p, v, ring, beta, 1.0 / 8.0)
            })
            .collect();
        // Odd vertices: 3/8 and 1/8 weights across an interior edge, the midpoint on a boundary.
        let odd: Vec<([f32; 3], u32, bool)> = (0..nf)
            .into_par_iter()
            .flat_map_iter(|f| {
                (0..3).filter(move |&k| owned(f, k)).map(move |k| {
                    let tri = self.tris[f];
                    let (a, b) = (self.p[tri[k] as usize], self.p[tri[next(k)] as usize]);
                    if self.nbr[f][k] == NONE {
                        return (scale(add(a, b), 0.5), 4 * f as u32 + 3, true);
                    }
                    let (g, j) = across(f, k);
                    let c = self.p[tri[prev(k)] as usize];
                    let d = self.p[self.tris[g][prev(j)] as usize];
                    let q = add(scale(add(a, b), 3.0 / 8.0), scale(add(c, d), 1.0 / 8.0));
                    (q, 4 * f as u32 + 3, false)
                })
            })
            .collect();
        p.extend(odd.iter().map(|o| o.0));

        // Children: child j keeps corner j, child 3 is the middle triangle.
        let children: Vec<(Quad, Quad)> = (0..nf)
            .into_par_iter()
            .map(|f| {
                let v = self.tris[f];
                let e = edge_id[f];
                let mut tris = [[0; 3]; 4];
                let mut nbr = [[NONE; 3]; 4];
                // The child of neighbour g that has vertex v[j].
                let child_at = |g: u32, j: usize| {
                    if g == NONE {
                        NONE
                    } else {
                        4 * g + self.vnum(g, v[j]) as u32
                    }
                };
                for j in 0..3 {
                    tris[j][j] = v[j];
                    tris[j][next(j)] = e[j];
                    tris[j][prev(j)] = e[prev(j)];
                    tris[3][j] = e[j];
                    nbr[3][j] = 4 * f as u32 + next(j) as u32;
                    nbr[j][next(j)] = 4 * f as u32 + 3;
                    nbr[j][j] = child_at(self.nbr[f][j], j);
                    nbr[j][prev(j)] = child_at(self.nbr[f][prev(j)], j);
                }
                (tris, nbr)
            })
            .collect();
        let (tris, nbr): (Vec<_>, Vec<_>) = children.into_iter().unzip();

        let mut start: Vec<u32> = (0..nv as u32)
            .into_par_iter()
            .map(|v| match self.start[v as usize] {
                NONE => NONE,
                s => 4 * s + self.vnum(s, v) as u32,
            })
            .collect();
        start.extend(odd.iter().map(|o| o.1));
        let mut boundary = self.boundary.clone();
        boundary.extend(odd.iter().map(|o| o.2));
        Level {
            p,
            tris: tris.into_flattened(),
            nbr: nbr.into_flattened(),
            start,
            boundary,
        }
    }

    /// Limit positions and normals of every vertex.
    fn limit(&self) -> (Positions, Vec<[f32; 3]>) {
        let mut positions = Positions::zeroed(self.p.len());
        positions
            .points_mut()
            .par_iter_mut()
            .enumerate()
            .for_each_init(Vec::new, |ring, (v, out)| {
                *out = self.weighted(&self.p, v as u32, ring, loop_gamma, 1.0 / 5.0);
            });
        let limit = positions.points();
        let normals = (0..self.p.len() as u32)
            .into_par_iter()
            .map_init(Vec::new, |ring, v| self.limit_normal(limit, v, ring))
            .collect();
        (positions, normals)
    }

    /// The unit limit normal from the tangent masks, oriented with the winding.
    fn limit_normal(&self, p: &[[f32; 3]], v: u32, ring: &mut Vec<u32>) -> [f32; 3] {
        if self.start[v as usize] == NONE {
            return [0.0; 3];
        }
        self.one_ring(v, ring);
        let n = ring.len();
        let r = |i: usize| p[ring[i] as usize];
        let pv = p[v as usize];
        let (s, t) = if !self.boundary[v as usize] {
            let mut s = [0.0; 3];
            let mut t = [0.0; 3];
            for j in 0..n {
                let theta = 2.0 * std::f32::consts::PI * j as f32 / n as f32;
                s = add(s, scale(r(j), theta.cos()));
                t = add(t, scale(r(j), theta.sin()));
            }
            (s, t)
        } else {
            let s = sub(r(n - 1), r(0));
            let t = match n {
                2 => sub(add(r(0), r(1)), scale(pv, 2.0)),
                3 => sub(r(1), pv),
                4 => {
                    let inner = add(scale(add(r(1), r(2)), 2.0), scale(add(r(0), r(3)), -1.0));
                    sub(inner, scale(pv, 2.0))
                }
                _ => {
                    let theta = std::f32::consts::PI / (n - 1) as f32;
                    let mut t = scale(add(r(0), r(n - 1)), theta.sin());
                    for k in 1..n - 1 {
                        let w = (2.0 * theta.cos() - 2.0) * (k as f32 * theta).sin();
                        t = add(t, scale(r(k), w));
                    }
                    scale(t, -1.0)
                }
            };
            (s, t)
        };
        // pbrt's S × T points against counter-clockwise winding; T × S points with it.
        normalize(cross(t, s))
    }
}

/// \[PBR4\] β(n): the one-ring weight of an even vertex of valence n.
fn beta(n: usize) -> f32 {
    if n == 3 {
        3.0 / 16.0
    } else {
        3.0 / (8.0 * n as f32)
    }
}

/// \[PBR4\] γ(n): the one-ring weight of the limit position.
fn loop_gamma(n: usize) -> f32 {
    1.0 / (n as f32 + 3.0 / (8.0 * beta(n)))
}

fn add(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
fn sub(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn scale(a: [f32; 3], s: f32) -> [f32; 3] {
    [a[0] * s, a[1] * s, a[2] * s]
}
fn cross(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
fn normalize(a: [f32; 3]) -> [f32; 3] {
    let len = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
    if len > 0.0 { scale(a, 1.0 / len) } else { a }
}
