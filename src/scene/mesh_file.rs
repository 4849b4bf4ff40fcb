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
    /// The MTL definitions of every library that could be read, in `mtllib` order, each with
    /// the index in `mtl_files` of its library.
    pub mtl: Vec<(usize, Material)>,
    /// The MTL files named (read, or missing), resolved against the mesh file's folder.
    pub mtl_files: Vec<PathBuf>,
    /// The MTL libraries' warnings, each one located line `path:line: message`.
    pub warnings: Vec<String>,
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
/// triangles; a glTF file (a scene: see [`crate::scene::gltf`]).
pub fn load(path: &Path) -> Result<MeshFile, MeshError> {
    if let Some(e) = path
        .extension()
        .and_then(|e| e.to_str())
        .filter(|e| e.eq_ignore_ascii_case("gltf") || e.eq_ignore_ascii_case("glb"))
    {
        return Err(MeshError::File {
            path: path.to_owned(),
            problem: metarender_meshio::Problem::Ply(format!(
                "a glTF (.{e}) file is a scene, not a mesh: render it, or name it as the scene's `base` (meshes: .obj, .ply)"
            )),
        });
    }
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
    if buffers.uv_missing > 0 && buffers.uvs.is_some() {
        warnings.push(format!(
            "{}: {} triangle corners have no texture coordinate (`vt`); they read the texture at (0, 0)",
            path.display(),
            buffers.uv_missing
        ));
    }
    for lib in &buffers.mtllibs {
        // As written, else as a texture path is found (`\` separators, any case).
        let mtl_path = metarender_texture::resolve(dir, lib).unwrap_or_else(|| dir.join(lib));
        match metarender_meshio::load_mtl(&mtl_path) {
            Ok(library) => {
                let file = mtl_files.len();
                mtl.extend(library.materials.into_iter().map(|m| (file, m)));
                warnings.extend(
                    library
                        .warnings
                        .iter()
                        .map(|w| format!("{}:{}: {w}", mtl_path.display(), w.line)),
                );
            }
            // A missing library loses only its materials: the geometry is still right.
            Err(MeshError::Io { source, .. }) if source.kind() == std::io::ErrorKind::NotFound => {
                warnings.push(format!(
                    "{}: mtllib {lib:?}: {} not found; its materials are grey",
                    path.display(),
                    mtl_path.display()
                ));
            }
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
