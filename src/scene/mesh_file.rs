//! Mesh files through `metarender-meshio`: OBJ (memory-mapped, parsed in parallel) with its MTL
//! libraries, and PLY (by the extension `.ply`).
//!
//! The readers write each mesh once, into the buffers that become the renderer's
//! [`crate::geometry::TriangleMesh`] without a copy. Every file is read only if it is a regular
//! file, and every error names the file and, in text files, the line. A missing MTL file loses
//! only its colours; any other problem in one is an error, like a problem in the OBJ. Values an
//! MTL reader accepts leniently (out of range, see [`metarender_meshio::mtl`]) become
//! [`MeshFile::warnings`].
//!
//! ```no_run
//! let file = metarender::scene::mesh_file::load("scenes/killeroo.obj".as_ref())?;
//! println!("{} triangles", file.buffers.triangle_count());
//! # Ok::<(), metarender_meshio::MeshError>(())
//! ```

use std::path::{Path, PathBuf};

use metarender_meshio::{Material, MeshBuffers, MeshError};

/// A mesh file as read: its buffers, and the materials of the MTL libraries it names.
#[derive(Debug)]
pub struct MeshFile {
    /// The mesh.
    pub buffers: MeshBuffers,
    /// The MTL definitions of every library that could be read, in `mtllib` order.
    pub mtl: Vec<Material>,
    /// The MTL files named (read, or missing), resolved against the mesh file's folder.
    pub mtl_files: Vec<PathBuf>,
    /// The MTL libraries' warnings, each one located line `path:line: message`.
    pub warnings: Vec<String>,
}

impl MeshFile {
    /// The MTL diffuse colour (`Kd`) of the `usemtl` name `name`, if a library defines one
    /// (the last definition wins, as within one library).
    pub fn mtl_diffuse(&self, name: &str) -> Option<[f32; 3]> {
        self.mtl.iter().rev().find(|m| m.name == name)?.diffuse
    }
}

/// Whether `path` names a PLY file (by its extension, in any case).
pub fn is_ply(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("ply"))
}

/// Reads the OBJ or PLY file `path` and, for an OBJ, its MTL libraries.
///
/// # Errors
/// [`MeshError`] naming the file (and line) for a file that is missing, unreadable or not a
/// regular file, the first malformed line of the mesh or of an MTL library, and a mesh without
/// triangles.
pub fn load(path: &Path) -> Result<MeshFile, MeshError> {
    if is_ply(path) {
        return Ok(MeshFile {
            buffers: metarender_meshio::load_ply(path)?,
            mtl: Vec::new(),
            mtl_files: Vec::new(),
            warnings: Vec::new(),
        });
    }
    let buffers = metarender_meshio::load_obj(path)?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let mut mtl = Vec::new();
    let mut mtl_files = Vec::new();
    let mut warnings = Vec::new();
    for lib in &buffers.mtllibs {
        let mtl_path = dir.join(lib);
        match metarender_meshio::load_mtl(&mtl_path) {
            Ok(library) => {
                mtl.extend(library.materials);
                warnings.extend(
                    library
                        .warnings
                        .iter()
                        .map(|w| format!("{}:{}: {w}", mtl_path.display(), w.line)),
                );
            }
            // A missing library loses only the colours: the geometry is still right.
            Err(MeshError::Io { source, .. }) if source.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => return Err(e),
        }
        mtl_files.push(mtl_path);
    }
    Ok(MeshFile {
        buffers,
        mtl,
        mtl_files,
        warnings,
    })
}
