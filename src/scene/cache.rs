//! Meshes kept across loads: a batch parses each OBJ file once however many jobs use it.
//!
//! The main type is [`MeshCache`]. A load that finds a file in the cache takes its triangles
//! and normals as they are (shared, not copied) and only maps the file's MTL colours to the
//! materials of the scene being loaded; when those come out as before, the same
//! [`Mesh`] is returned, so a back-end built over it can be kept.

use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::Arc;

use glam::Vec3;

use crate::geometry::{Mesh, TriangleMesh};

/// OBJ files already read, by canonical path and shading.
#[derive(Debug, Default)]
pub struct MeshCache {
    entries: HashMap<(PathBuf, bool), CachedMesh>,
}

/// One OBJ file as read, and the last mesh made from it.
#[derive(Debug, Clone)]
pub struct CachedMesh {
    /// The triangles.
    pub triangles: Arc<TriangleMesh>,
    /// Per-triangle index into `diffuse`, or `None` where no material applies.
    pub material_ids: Vec<Option<u32>>,
    /// The MTL `Kd` colours by material index.
    pub diffuse: Vec<Vec3>,
    /// The vertex normals to shade with (empty for flat shading).
    pub normals: Vec<Vec3>,
    /// The MTL files the OBJ names.
    pub mtl_files: Vec<PathBuf>,
    /// The mesh made last from this file.
    pub last: Option<Arc<Mesh>>,
}

impl CachedMesh {
    /// The mesh with per-triangle materials `ids`: the last one if they are the same.
    pub fn mesh(&mut self, ids: Vec<u32>) -> Arc<Mesh> {
        match &self.last {
            Some(m) if m.material_ids == ids => m.clone(),
            _ => {
                let m = Arc::new(Mesh {
                    triangles: self.triangles.clone(),
                    normals: self.normals.clone(),
                    material_ids: ids,
                });
                self.last = Some(m.clone());
                m
            }
        }
    }
}

impl MeshCache {
    /// The entry for `key`, read by `read` the first time.
    ///
    /// # Errors
    /// What `read` returns.
    pub fn get_or_read<E>(
        &mut self,
        key: (PathBuf, bool),
        read: impl FnOnce() -> Result<CachedMesh, E>,
    ) -> Result<&mut CachedMesh, E> {
        use std::collections::hash_map::Entry;
        match self.entries.entry(key) {
            Entry::Occupied(e) => Ok(e.into_mut()),
            Entry::Vacant(e) => Ok(e.insert(read()?)),
        }
    }
}
