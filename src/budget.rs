//! The render budget: the thread count, and the memory a render of a loaded scene needs,
//! checked against what the machine has ([`crate::util::sys::memory_limit`]) before it starts.

use std::path::Path;

use crate::geometry::{BvhFlavor, SURFACE_BYTES};
use crate::integrator::accumulation::FilmState;
use crate::scene::IntegratorKind;
use crate::scene::SceneDesc;
use crate::scene::error::{SceneError, line_col};
use crate::util::sys::{MEMORY_LIMIT_VAR, bytes, cores, memory_limit};

/// Threads allowed per core; more only add overhead.
pub const THREADS_PER_CORE: usize = 4;

/// Bytes per pixel while rendering: the tile results (radiance, albedo, normal, depth).
const TILE_RESULT_BYTES: u64 = 40;
/// Bytes per stored triangle of Embree's BVH, as `--stats` reports them for each flavour
/// (docs/benchmarks.md), with a margin.
const fn bvh_bytes_per_triangle(flavor: BvhFlavor) -> u64 {
    match flavor {
        BvhFlavor::Balanced => 80,
        BvhFlavor::Fast => 60,
        BvhFlavor::Compact => 45,
    }
}
/// Stack of one render thread.
const THREAD_STACK_BYTES: u64 = 2 << 20;

/// The thread count to use for `requested` (0: one per core), and a warning when it had to
/// be lowered to [`THREADS_PER_CORE`] per core. Never 0, which rayon would read as "ask
/// `RAYON_NUM_THREADS`".
pub fn threads(requested: usize) -> (usize, Option<String>) {
    let cores = cores();
    let max = THREADS_PER_CORE * cores;
    if requested == 0 {
        (cores, None)
    } else if requested > max {
        let warning = format!(
            "warning: {requested} threads asked for, more than {THREADS_PER_CORE} per core \
             ({cores} cores): using {max}"
        );
        (max, Some(warning))
    } else {
        (requested, None)
    }
}

/// The memory a render of a loaded scene needs, in bytes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Estimate {
    /// The image: tile results, the running sums carried across passes, the film with its
    /// extra channels, and the EXR and PNG encoders' buffers; plus the render threads' stacks.
    pub image: u64,
    /// The loaded scene: its mesh buffers (already in memory when this is taken), the BVHs the
    /// back-end will build, and the surfaces.
    pub scene: u64,
}

/// The memory of `scene` once built: the geometry's buffers as loaded, per unique triangle the
/// BVH of its mesh's flavour, and the texture images.
fn scene_bytes(scene: &SceneDesc) -> u64 {
    let g = &scene.geometry;
    let bvh: u64 = g
        .meshes
        .iter()
        .map(|m| {
            let flavor = m.bvh.unwrap_or(scene.settings.bvh);
            m.triangles.triangle_count() as u64 * bvh_bytes_per_triangle(flavor)
        })
        .sum();
    g.buffer_bytes().total() as u64
        + bvh
        + g.surfaces.len() as u64 * SURFACE_BYTES
        + scene.texture_bytes() as u64
}

impl Estimate {
    /// The estimate for `scene` rendered on `threads` threads (0: one per core).
    pub fn of(scene: &SceneDesc, threads: usize) -> Estimate {
        let s = &scene.settings;
        let pixels = u64::from(s.width) * u64::from(s.height);
        let channels = 3
            + 3 * u64::from(s.aovs.albedo)
            + 3 * u64::from(s.aovs.normal)
            + u64::from(s.aovs.depth);
        // Film (4 B per channel), the EXR's copy of the channels and its compression
        // buffers (8 B per channel), and the PNG's bytes and their compressed copy (6 B).
        let sums = FilmState::bytes_per_pixel(s.aovs, s.integrator == IntegratorKind::Sppm);
        let per_pixel = TILE_RESULT_BYTES + sums + 12 * channels + 6;
        let threads = if threads == 0 { cores() } else { threads } as u64;
        Estimate {
            image: pixels.saturating_mul(per_pixel) + threads * THREAD_STACK_BYTES,
            scene: scene_bytes(scene),
        }
    }

    /// Image and scene together.
    pub fn total(&self) -> u64 {
        self.image.saturating_add(self.scene)
    }
}

/// Checks that a render of `scene` (loaded from `path`) fits: at most `u32::MAX` pixels, and
/// the [`Estimate`] within [`memory_limit`]. Returns the estimate and the limit.
///
/// # Errors
/// [`SceneError`] located at `render.width` with the estimate and the limit.
pub fn check_memory(
    scene: &SceneDesc,
    path: &Path,
    threads: usize,
) -> Result<(Estimate, Option<u64>), SceneError> {
    let s = &scene.settings;
    let est = Estimate::of(scene, threads);
    let located = |message: String| SceneError {
        path: path.to_owned(),
        position: width_position(path),
        message,
    };
    let resident = (scene.geometry.buffer_bytes().total() + scene.texture_bytes()) as u64;
    let limit = memory_limit(resident).map_err(|m| SceneError {
        path: path.to_owned(),
        position: None,
        message: m,
    })?;
    if let Some(limit) = limit.filter(|&l| est.total() > l) {
        return Err(located(format!(
            "render: needs about {} of memory ({} for the {}×{} image, {} for the scene), \
             more than the {} available (set {MEMORY_LIMIT_VAR} to change the limit)",
            bytes(est.total()),
            bytes(est.image),
            s.width,
            s.height,
            bytes(est.scene),
            bytes(limit)
        )));
    }
    let pixels = u64::from(s.width) * u64::from(s.height);
    if pixels > u64::from(u32::MAX) {
        return Err(located(format!(
            "render: {}×{} is {pixels} pixels, more than the {} an image may have",
            s.width,
            s.height,
            u32::MAX
        )));
    }
    Ok((est, limit))
}

/// Where `render.width` is in the scene file (else `[render]`), for the memory message.
fn width_position(path: &Path) -> Option<(usize, usize)> {
    let text = crate::util::input::read_text(path).ok()?;
    let doc = toml::de::DeTable::parse(&text).ok()?;
    let render = doc.get_ref().get("render")?;
    let span = render
        .get_ref()
        .get("width")
        .map_or_else(|| render.span(), |w| w.span());
    Some(line_col(&text, span.start))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn threads_are_bounded() {
        let max = THREADS_PER_CORE * cores();
        assert_eq!(threads(0), (cores(), None));
        assert_eq!(threads(max).0, max);
        let (n, warning) = threads(10_000);
        assert_eq!(n, max);
        assert!(warning.unwrap().contains("10000 threads asked for"));
    }
}
