//! Meshes kept across loads: a batch reads each mesh file once however many jobs use it.
//!
//! The main type is [`MeshCache`]. A load that finds a mesh in the cache takes its triangles
//! and normals as they are (shared, not copied) and only maps the file's `usemtl` names to the
//! materials of the scene being loaded; when those come out as before, the same [`Mesh`] is
//! returned, so a back-end built over it can be kept.

use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::Arc;

use metarender_meshio::{Material as MtlMaterial, NO_MATERIAL};
use rayon::prelude::*;

use crate::geometry::BvhFlavor;
use crate::geometry::cutout::AlphaMask;
use crate::geometry::{Mesh, MeshMaterials, OctNormal, TriangleMesh};
use crate::render::texture::ScalarTexture;

/// What identifies a loaded mesh: the same file with other settings is another mesh.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct MeshKey {
    /// The mesh file (canonical, in the loader's cache).
    pub(super) path: PathBuf,
    /// Facet normals instead of vertex normals.
    pub(super) flat: bool,
    /// Levels of Loop subdivision.
    pub(super) subdivide: u32,
    /// The mesh's own BVH flavour.
    pub(super) bvh: Option<BvhFlavor>,
}

/// Mesh files already read, by canonical path, shading, subdivision and BVH flavour, and the
/// textures their materials read.
#[derive(Debug, Default)]
pub struct MeshCache {
    entries: HashMap<MeshKey, CachedMesh>,
    /// The textures of the MTL materials, each image decoded once across materials, meshes
    /// and loads.
    pub textures: metarender_texture::TextureCache,
}

/// One mesh file as read, and the last mesh made from it.
#[derive(Debug)]
pub struct CachedMesh {
    /// The triangles.
    pub triangles: Arc<TriangleMesh>,
    /// The vertex normals to shade with (empty for flat shading).
    pub normals: Vec<OctNormal>,
    /// The file's texture coordinates, if it has any.
    pub uvs: Option<Arc<[[f32; 2]]>>,
    /// Per triangle, its index into `material_names` or [`NO_MATERIAL`]; empty when the file
    /// names no material at all.
    pub slots: Vec<u32>,
    /// Whether some triangle has no `usemtl` material.
    pub unnamed: bool,
    /// The file's `usemtl` names, in order of first use.
    pub material_names: Vec<String>,
    /// The materials of the file's MTL libraries (the fallback for `usemtl` names the scene
    /// file does not define), each with the index in `mtl_files` of the file defining it.
    pub mtl: Vec<(usize, MtlMaterial)>,
    /// The MTL files the mesh file names.
    pub mtl_files: Vec<PathBuf>,
    /// The reading's warnings (an MTL value read leniently, a missing library), for every
    /// load that uses the mesh.
    pub warnings: Vec<String>,
    /// The mesh's own BVH flavour.
    pub bvh: Option<BvhFlavor>,
    /// The meshes made most recently (at most [`MADE_KEPT`], the latest last), each with what
    /// it was made for: a load that makes the same ones again (a batch's next job) gets the
    /// very same meshes, so a back-end built over them can be kept.
    pub made: Vec<(MadeFor, Arc<Mesh>)>,
}

/// How many meshes made from one file a [`CachedMesh`] keeps: a load makes at most two per
/// object of the file (its materials' and the object's own), and a few objects share a file.
const MADE_KEPT: usize = 8;

/// What a mesh of a file is made for: the material of each `usemtl` name (`ids`) and of the
/// unnamed triangles (`default`), and those materials' alpha (`alphas`, in the order of `ids`
/// then `default`), which its cut-out is made of. Material ids alone do not say it: a batch's
/// job may give the same material another alpha (`--set materials.NAME.alpha=…`).
#[derive(Debug, Clone, PartialEq)]
pub struct MadeFor {
    /// The material of each `usemtl` name.
    pub ids: Vec<u32>,
    /// The material of the triangles under no name.
    pub default: Option<u32>,
    /// Those materials' alpha.
    pub alphas: Vec<Option<ScalarTexture>>,
}

impl CachedMesh {
    /// The mesh made for `made_for`, keeping the texture coordinates when `textured`: one
    /// made recently if it is the same, else a new one sharing the triangles.
    ///
    /// `cutout` makes the alpha mask of the new mesh's triangles, texture coordinates and
    /// materials, if its materials have one.
    pub fn mesh(
        &mut self,
        made_for: MadeFor,
        textured: bool,
        cutout: impl FnOnce(
            &Arc<TriangleMesh>,
            Option<&Arc<[[f32; 2]]>>,
            &MeshMaterials,
        ) -> Option<Arc<dyn AlphaMask>>,
    ) -> Arc<Mesh> {
        let keeps_uvs = textured && self.uvs.is_some();
        if let Some(i) = self
            .made
            .iter()
            .position(|(f, m)| *f == made_for && m.uvs.is_some() == keeps_uvs)
        {
            let entry = self.made.remove(i);
            let mesh = entry.1.clone();
            self.made.push(entry);
            return mesh;
        }
        let uvs = self.uvs.clone().filter(|_| textured);
        let materials = self.materials(&made_for.ids, made_for.default);
        let mesh = Arc::new(Mesh {
            cutout: cutout(&self.triangles, uvs.as_ref(), &materials),
            triangles: self.triangles.clone(),
            normals: self.normals.clone(),
            uvs,
            materials,
            bvh: self.bvh,
        });
        if self.made.len() == MADE_KEPT {
            self.made.remove(0);
        }
        self.made.push((made_for, mesh.clone()));
        mesh
    }

    /// The triangles' materials: one for all when they agree, else one per triangle.
    fn materials(&self, ids: &[u32], default: Option<u32>) -> MeshMaterials {
        // `NO_MATERIAL` (and only it) is past `ids`, and then `default` is set.
        let id_of = |slot: u32| {
            ids.get(slot as usize)
                .copied()
                .or(default)
                .unwrap_or_default()
        };
        let first = id_of(self.slots.first().copied().unwrap_or(NO_MATERIAL));
        if self.slots.par_iter().all(|&s| id_of(s) == first) {
            return MeshMaterials::Uniform(first);
        }
        MeshMaterials::PerTriangle(self.slots.par_iter().map(|&s| id_of(s)).collect())
    }
}

impl MeshCache {
    /// The entry for `key`, read by `read` the first time, and the texture cache beside it.
    ///
    /// # Errors
    /// What `read` returns.
    pub fn get_or_read<E>(
        &mut self,
        key: MeshKey,
        read: impl FnOnce() -> Result<CachedMesh, E>,
    ) -> Result<(&mut CachedMesh, &mut metarender_texture::TextureCache), E> {
        use std::collections::hash_map::Entry;
        let entry = match self.entries.entry(key) {
            Entry::Occupied(e) => e.into_mut(),
            Entry::Vacant(e) => e.insert(read()?),
        };
        Ok((entry, &mut self.textures))
    }
}
