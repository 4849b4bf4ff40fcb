//! One load, many renders: a [`Reuse`] keeps the last job's [`World`] and every mesh read, and
//! builds for the next job only what it changes.
//!
//! The decision compares the jobs' resolved documents (overrides applied):
//! - the same scene file, the same `[[objects]]` and the same `render.accel` and `render.bvh`:
//!   the built back-end is kept; the new description (camera, settings, lights, materials)
//!   replaces the old one ([`Rebuilt::Nothing`]);
//! - only `type = "medium"` objects differ: the back-end is rebuilt over the same meshes
//!   (their triangles are not read again), with the new media as its custom primitives
//!   ([`Rebuilt::Media`]);
//! - anything else: the back-end is built anew, still from the meshes in the cache
//!   ([`Rebuilt::All`]).
//!
//! A back-end reads only the surfaces' shapes, their meshes' alpha cut-outs and the media,
//! never materials or lights otherwise, so the first case is exact: a job renders the same
//! image as a fresh `render` of its scene. A cut-out is made of its materials' alpha, which a
//! `materials` change may alter: the mesh cache then makes a new mesh ([`MadeFor`]), and the
//! first case also needs the meshes to be the very ones the kept back-end was built over.
//!
//! [`MadeFor`]: crate::scene::cache::MadeFor
//!
//! A mesh placed once by a transform is traced in world space, as a `render` traces it
//! ([`crate::geometry::SceneGeometry::bake_single_placements`]). Its moved copy is kept
//! ([`PlacedMeshes`]), by the cached mesh and the transform, so the jobs of a moving camera
//! share one copy, and the back-end kept for them was built over the very triangles their
//! descriptions hold.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::{Affine3A, Mat3};
use toml::{Table, Value};

use crate::accel::BuildError;
use crate::geometry::Mesh;
use crate::scene::cache::MeshCache;
use crate::scene::error::SceneError;
use crate::scene::overrides::{Override, Resolved};
use crate::scene::{Purpose, SceneDesc};
use crate::world::World;

/// What a job's world took to build.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rebuilt {
    /// Nothing: the previous job's back-end was kept.
    Nothing,
    /// The back-end again over the same meshes, for new media.
    Media,
    /// Everything from the scene file (meshes still come from the cache).
    All,
}

/// Why a job's world could not be made.
#[derive(Debug, thiserror::Error)]
pub enum ReuseError {
    /// The scene (or an override) has a problem.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// The back-end failed.
    #[error("{path}: {source}")]
    Build {
        /// The scene file.
        path: String,
        /// What failed.
        source: BuildError,
    },
}

/// The previous job's world and what it was made from.
struct Last {
    scene: PathBuf,
    doc: Table,
    world: World,
}

/// Meshes and the last world, kept across the jobs of a batch.
#[derive(Default)]
pub struct Reuse {
    cache: MeshCache,
    placed: PlacedMeshes,
    last: Option<Last>,
}

/// The world-space copies of the cached meshes that the last job placed once, by the mesh
/// (its address, which the entry keeps alive) and the transform's bits.
#[derive(Default)]
struct PlacedMeshes {
    entries: HashMap<Placement, (Arc<Mesh>, Arc<Mesh>)>,
}

/// A cached mesh (its address) placed by a transform (its bits).
type Placement = (usize, [u32; 12]);

impl PlacedMeshes {
    /// Moves the meshes of `desc` that one surface places into world space, handing out the
    /// copy an earlier job moved where the mesh and the transform are the same; keeps only
    /// the copies this job uses.
    fn place(&mut self, desc: &mut SceneDesc) {
        let mut kept = HashMap::new();
        desc.geometry.bake_single_placements_with(
            |mesh: &mut Arc<Mesh>, m: &Affine3A, n: &Mat3| {
                let key = (
                    Arc::as_ptr(mesh) as usize,
                    m.to_cols_array().map(f32::to_bits),
                );
                let (source, placed) = match self.entries.remove(&key) {
                    Some(entry) => entry,
                    None => {
                        let mut placed = mesh.clone();
                        if !Mesh::move_to_world(&mut placed, m, n) {
                            return false;
                        }
                        (mesh.clone(), placed)
                    }
                };
                *mesh = placed.clone();
                kept.insert(key, (source, placed));
                true
            },
        );
        self.entries = kept;
    }
}

impl Reuse {
    /// Loads `scene` with `overrides` and makes its world, rebuilding only what differs from
    /// the previous job. Returns the world, the resolved text and what was rebuilt; `check`
    /// sees the description before anything is built (the memory check).
    ///
    /// # Errors
    /// [`ReuseError`] for a scene problem, a failed `check` or a failed build.
    pub fn world(
        &mut self,
        scene: &Path,
        overrides: &[Override],
        check: impl FnOnce(&SceneDesc) -> Result<(), SceneError>,
    ) -> Result<(&World, Resolved, Rebuilt), ReuseError> {
        let (mut desc, source) =
            crate::scene::load_with(scene, Purpose::Render, overrides, &mut self.cache)?;
        check(&desc)?;
        desc.print_warnings();
        desc.prepare_for_rendering();
        self.placed.place(&mut desc);
        // The text loaded, so it parses.
        let doc: Table = toml::from_str(&source.text).unwrap_or_default();
        let last = self.last.take();
        let rebuilt = match &last {
            // The kept back-end must have been built over these very meshes: their cut-outs
            // read the materials' alpha, which a job's `materials` may change (the cache then
            // makes a new mesh).
            Some(l) if l.scene == scene => match change(&l.doc, &doc) {
                Rebuilt::Nothing if !same_meshes(&l.world.scene, &desc) => Rebuilt::All,
                r => r,
            },
            _ => Rebuilt::All,
        };
        let world = match (rebuilt, last) {
            (Rebuilt::Nothing, Some(l)) => l.world.with_scene(desc),
            _ => World::build(desc).map_err(|source| ReuseError::Build {
                path: scene.display().to_string(),
                source,
            })?,
        };
        let last = self.last.insert(Last {
            scene: scene.to_owned(),
            doc,
            world,
        });
        Ok((&last.world, source, rebuilt))
    }
}

/// Whether `a` and `b` hold the same meshes (the very ones, in the same order).
fn same_meshes(a: &SceneDesc, b: &SceneDesc) -> bool {
    let (a, b) = (&a.geometry.meshes, &b.geometry.meshes);
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| Arc::ptr_eq(x, y))
}

/// What going from document `a` to `b` (the same scene file) needs rebuilt.
fn change(a: &Table, b: &Table) -> Rebuilt {
    let render_key = |t: &Table, k: &str| t.get("render").and_then(|r| r.get(k)).cloned();
    if ["accel", "bvh"]
        .iter()
        .any(|k| render_key(a, k) != render_key(b, k))
    {
        return Rebuilt::All;
    }
    let objects = |t: &Table| match t.get("objects") {
        Some(Value::Array(o)) => o.clone(),
        _ => Vec::new(),
    };
    let (oa, ob) = (objects(a), objects(b));
    if oa.len() != ob.len() {
        return Rebuilt::All;
    }
    let is_medium = |v: &Value| v.get("type").and_then(Value::as_str) == Some("medium");
    let mut rebuilt = Rebuilt::Nothing;
    for (x, y) in oa.iter().zip(&ob) {
        if x == y {
            continue;
        }
        if is_medium(x) && is_medium(y) {
            rebuilt = Rebuilt::Media;
        } else {
            return Rebuilt::All;
        }
    }
    rebuilt
}

#[cfg(test)]
mod tests {
    use super::*;

    fn doc(s: &str) -> Table {
        toml::from_str(s).unwrap()
    }

    #[test]
    fn only_what_changed_is_rebuilt() {
        let base = "[render]\nspp = 1\n[camera]\neye = [0, 0, 1]\n\
            [[objects]]\ntype = \"sphere\"\nradius = 1\n\
            [[objects]]\ntype = \"medium\"\nmedium = \"luneburg\"\nradius = 1\n";
        let a = doc(base);
        let camera = doc(&base.replace("eye = [0, 0, 1]", "eye = [0, 1, 1]"));
        let spp = doc(&base.replace("spp = 1", "spp = 9"));
        let medium = doc(&base.replace("luneburg\"\nradius = 1", "luneburg\"\nradius = 2"));
        let sphere = doc(&base.replacen("radius = 1", "radius = 3", 1));
        let bvh = doc(&base.replace("spp = 1", "spp = 1\nbvh = \"fast\""));
        assert_eq!(change(&a, &camera), Rebuilt::Nothing);
        assert_eq!(change(&a, &spp), Rebuilt::Nothing);
        assert_eq!(change(&a, &medium), Rebuilt::Media);
        assert_eq!(change(&a, &sphere), Rebuilt::All);
        assert_eq!(change(&a, &bvh), Rebuilt::All);
    }
}
