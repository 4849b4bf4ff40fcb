//! Shared helpers: a temporary directory per test and the `metarender` binary (ripgrep's
//! `rgtest!` idea).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use glam::Vec3;
use metarender::geometry::{Aabb, CustomHit, CustomPrimitives, Ray};

/// A test's scratch directory, removed when the test ends.
pub struct Dir {
    tmp: tempfile::TempDir,
}

impl Dir {
    /// A fresh directory.
    pub fn new() -> Dir {
        Dir {
            tmp: tempfile::tempdir().expect("temp dir"),
        }
    }

    /// The path of `name` inside it.
    pub fn path(&self, name: &str) -> PathBuf {
        self.tmp.path().join(name)
    }

    /// Writes `text` to `name` and returns its path.
    pub fn write(&self, name: &str, text: &str) -> PathBuf {
        let p = self.path(name);
        std::fs::write(&p, text).expect("write test file");
        p
    }

    /// The names of the files in the directory, sorted.
    pub fn files(&self) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(self.tmp.path())
            .expect("read dir")
            .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }
}

/// Runs `metarender` with `args` in `cwd`.
pub fn metarender(cwd: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_metarender"))
        .current_dir(cwd)
        .args(args)
        .output()
        .expect("run metarender")
}

/// The repository root (where `scenes/` is).
pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Debian's `assimp-testmodels` models folder, or `None` (with a note) when it is not
/// unpacked and not required (`METARENDER_REQUIRE_ASSETS`).
pub fn assimp_models() -> Option<PathBuf> {
    let root = repo().join(".deps/assimp-testmodels/usr/share/assimp/models");
    if !root.is_dir() {
        assert!(
            std::env::var_os("METARENDER_REQUIRE_ASSETS").is_none(),
            "{} is missing (run scripts/test-assets.sh)",
            root.display()
        );
        eprintln!("note: {} absent; skipped", root.display());
        return None;
    }
    Some(root)
}

/// Asserts a failed run: exit code 2 and exactly one stderr line containing every `needle`.
pub fn assert_error(out: &Output, needles: &[&str]) {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "exit status; stderr:\n{stderr}");
    let lines: Vec<&str> = stderr.lines().collect();
    assert_eq!(lines.len(), 1, "want one line of stderr, got:\n{stderr}");
    assert!(lines[0].starts_with("error: "), "{stderr}");
    for n in needles {
        assert!(lines[0].contains(n), "missing {n:?} in:\n{stderr}");
    }
}

/// A small deterministic generator for test rays (SplitMix64).
pub struct Rng(pub u64);

impl Rng {
    /// A uniform number in [0, 1).
    pub fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Loads a scene for rendering and builds its default back-end, panicking with the message.
pub fn world(path: &Path) -> metarender::world::World {
    let scene = metarender::scene::load(path, metarender::scene::Purpose::Render)
        .unwrap_or_else(|e| panic!("{e}"));
    metarender::world::World::build(scene).unwrap_or_else(|e| panic!("{e}"))
}

/// A custom primitive whose code panics: in `bounds` if `in_bounds`, else in `intersect`
/// ("bounds exploded", "intersect exploded").
pub struct Panicky {
    /// Whether `bounds` panics.
    pub in_bounds: bool,
}

impl CustomPrimitives for Panicky {
    fn count(&self) -> u32 {
        1
    }
    fn bounds(&self, _: u32) -> Aabb {
        assert!(!self.in_bounds, "bounds exploded");
        Aabb {
            min: Vec3::splat(-1.0),
            max: Vec3::splat(1.0),
        }
    }
    fn intersect(&self, _: u32, _: &Ray) -> Option<CustomHit> {
        panic!("intersect exploded")
    }
}

/// The Killeroo cage as a scene's mesh: flat shaded, one material, the scene's BVH flavour.
pub fn killeroo_flat_mesh() -> std::sync::Arc<metarender::geometry::Mesh> {
    std::sync::Arc::new(metarender::geometry::Mesh {
        triangles: std::sync::Arc::new(killeroo_cage()),
        normals: Vec::new(),
        uvs: None,
        materials: metarender::geometry::MeshMaterials::Uniform(0),
        bvh: None,
        cutout: None,
    })
}

/// The shipped Killeroo mesh (pbrt's 8,316-triangle Loop cage), as the renderer loads it.
pub fn killeroo_cage() -> metarender::geometry::TriangleMesh {
    let file = metarender::scene::mesh_file::load(&repo().join("scenes/killeroo.obj"))
        .unwrap_or_else(|e| panic!("{e}"));
    metarender::geometry::TriangleMesh::from_buffers(file.buffers).unwrap_or_else(|e| panic!("{e}"))
}

/// The values of channel `name` (`R`, `albedo.G`, `Z`, …) of the EXR at `path`, row-major.
pub fn exr_channel(path: &Path, name: &str) -> Vec<f32> {
    let image = exr::prelude::read_all_flat_layers_from_file(path).expect("read EXR");
    let layer = &image.layer_data[0];
    let channel = layer
        .channel_data
        .list
        .iter()
        .find(|c| c.name.to_string() == name)
        .unwrap_or_else(|| panic!("no channel {name} in {}", path.display()));
    channel.sample_data.values_as_f32().collect()
}
