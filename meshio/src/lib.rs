//! Mesh ingestion for metarender, independent of Embree and of the renderer.
//!
//! Every reader writes one copy of a mesh, straight into the plain buffers of [`MeshBuffers`]
//! that the triangle back-ends share:
//! - [`load_obj`]: Wavefront OBJ, memory-mapped and parsed in parallel ([`obj`]);
//! - [`load_mtl`]: its MTL material libraries, values checked ([`mtl`]);
//! - [`load_ply`] / [`write_ply`]: PLY, pbrt's mesh format, binary or ASCII ([`ply`]);
//! - [`subdivide()`]: pbrt-v4's Loop subdivision with the limit-surface projection ([`subdivide`](mod@subdivide));
//! - [`generate`]: large benchmark meshes written on demand.
//!
//! Files are read only if they are regular files, and never past their size; every error names
//! the file and, in text files, the 1-based line ([`MeshError`]).
//!
//! ```no_run
//! let mesh = metarender_meshio::load_obj("scene/dragon.obj".as_ref())?;
//! println!("{} triangles", mesh.triangle_count());
//! # Ok::<(), metarender_meshio::MeshError>(())
//! ```
#![deny(unsafe_code)]
#![warn(missing_docs, clippy::undocumented_unsafe_blocks)]

pub mod buffers;
pub mod error;
pub mod generate;
mod lex;
pub mod mtl;
pub mod obj;
pub mod ply;
pub mod source;
pub mod subdivide;
mod swar;

pub use buffers::{GroupStart, MeshBuffers, NO_MATERIAL, Positions};
pub use error::{Element, MeshError, Problem};
pub use mtl::{Material, MtlLibrary, TextureMap, Warning, load_mtl, parse_mtl};
pub use obj::{load_obj, parse_obj};
pub use ply::{PlyEncoding, PlyLayout, PlyWriter, load_ply, parse_ply, write_ply};
pub use source::Source;
pub use subdivide::{SubdivideError, subdivide};
