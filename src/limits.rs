//! Resource limits: the ranges shared by the scene file and the command line, the thread
//! count, and the memory a render needs, checked before it starts.
//!
//! ```
//! use metarender::limits::{MAX_DEPTH, bytes};
//! assert_eq!(MAX_DEPTH, 1000);
//! assert_eq!(bytes(52_000_000), "52.0 MB");
//! ```

use std::path::Path;

use crate::accel::BvhFlavor;
use crate::scene::SceneDesc;
use crate::scene::file::{SceneError, line_col};

/// Longest path in bounces, in `render.max_depth` and `--max-depth`.
pub const MAX_DEPTH: u32 = 1000;

/// The most copies one surface's `instances` may make.
pub const MAX_INSTANCES: u64 = 1 << 24;

/// Threads allowed per core; more only add overhead.
pub const THREADS_PER_CORE: usize = 4;

/// Environment variable that replaces the available memory as the limit (bytes, or with a
/// K, M, G or T suffix in powers of 1024).
pub const MEMORY_LIMIT_VAR: &str = "METARENDER_MEMORY_LIMIT";

/// Bytes per pixel while rendering: the tile results (radiance, albedo, normal, depth).
const TILE_RESULT_BYTES: u64 = 40;
/// Bytes per stored triangle of Embree's BVH: 70 measured for `fast` and `balanced`, 38 for
/// `compact` (`--stats`, docs/benchmarks.md), with a margin.
const fn bvh_bytes_per_triangle(flavor: BvhFlavor) -> u64 {
    match flavor {
        BvhFlavor::Fast | BvhFlavor::Balanced => 80,
        BvhFlavor::Compact => 45,
    }
}
/// Bytes per surface: an Embree instance and the surface's description.
const SURFACE_BYTES: u64 = 512;
/// Stack of one render thread.
const THREAD_STACK_BYTES: u64 = 2 << 20;

/// The thread count to use for `requested` (0: one per core), and a warning when it had to
/// be lowered to [`THREADS_PER_CORE`] per core.
pub fn threads(requested: usize) -> (usize, Option<String>) {
    let cores = cores();
    let max = THREADS_PER_CORE * cores;
    if requested > max {
        let warning = format!(
            "warning: {requested} threads asked for, more than {THREADS_PER_CORE} per core \
             ({cores} cores): using {max}"
        );
        (max, Some(warning))
    } else {
        (requested, None)
    }
}

fn cores() -> usize {
    std::thread::available_parallelism().map_or(1, std::num::NonZero::get)
}

/// The memory a render of a loaded scene needs, in bytes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Estimate {
    /// The image: tile results, the film with its extra channels, and the EXR and PNG
    /// encoders' buffers; plus the render threads' stacks.
    pub image: u64,
    /// The loaded scene: its mesh buffers (already in memory when this is taken), the BVHs the
    /// back-end will build, and the surfaces.
    pub scene: u64,
}

/// The memory of `scene`'s geometry once built: buffers as loaded, and per unique triangle the
/// BVH of its mesh's flavour.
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
    g.buffer_bytes().total() as u64 + bvh + g.surfaces.len() as u64 * SURFACE_BYTES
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
        let per_pixel = TILE_RESULT_BYTES + 12 * channels + 6;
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

/// The memory a render may use: [`MEMORY_LIMIT_VAR`] if set, else what the system has
/// available (`MemAvailable`, or the cgroup's remaining limit if smaller) plus `resident`
/// (what the process already holds for the scene); `None` when neither can be read.
///
/// # Errors
/// A message when [`MEMORY_LIMIT_VAR`] is set but not a size.
pub fn memory_limit(resident: u64) -> Result<Option<u64>, String> {
    if let Some(v) = std::env::var_os(MEMORY_LIMIT_VAR) {
        let v = v.to_string_lossy();
        return parse_size(&v)
            .map(Some)
            .ok_or_else(|| format!("{MEMORY_LIMIT_VAR}={v:?} is not a size (like 512M or 8G)"));
    }
    let meminfo = std::fs::read_to_string("/proc/meminfo").ok();
    let available = meminfo.as_deref().and_then(|m| {
        let line = m.lines().find(|l| l.starts_with("MemAvailable:"))?;
        let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
        Some(kb * 1024)
    });
    let read = |f: &str| std::fs::read_to_string(Path::new("/sys/fs/cgroup").join(f)).ok();
    let cgroup = read("memory.max").and_then(|max| {
        let max: u64 = max.trim().parse().ok()?;
        let current: u64 = read("memory.current")?.trim().parse().ok()?;
        Some(max.saturating_sub(current))
    });
    Ok(match (available, cgroup) {
        (Some(a), Some(c)) => Some(a.min(c)),
        (a, c) => a.or(c),
    }
    .map(|a| a.saturating_add(resident)))
}

/// The process's peak resident memory so far (`VmHWM` of `/proc/self/status`), where the system
/// reports it.
pub fn peak_rss() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// The CPU time (user and system, all threads) the process has used so far, from
/// `/proc/self/stat` (in clock ticks of 10 ms), where the system reports it. On a shared,
/// loaded machine this tells work from waiting.
pub fn cpu_time() -> Option<std::time::Duration> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // The command name (field 2) may hold spaces; the fields after its `)` are plain.
    let fields: Vec<&str> = stat.rsplit_once(')')?.1.split_whitespace().collect();
    // utime and stime are fields 14 and 15 of the line, 12 and 13 after the name.
    let ticks = fields.get(11)?.parse::<u64>().ok()? + fields.get(12)?.parse::<u64>().ok()?;
    Some(std::time::Duration::from_millis(ticks * 10))
}

/// The CPU time the process spent since [`cpu_time`] gave `start`, where the system tells.
pub fn cpu_since(start: Option<std::time::Duration>) -> Option<std::time::Duration> {
    cpu_time()
        .zip(start)
        .map(|(end, start)| end.saturating_sub(start))
}

/// Parses `512`, `64K`, `512M`, `8G`, `1T` (powers of 1024; an optional trailing `B`).
fn parse_size(s: &str) -> Option<u64> {
    let s = s.trim().trim_end_matches(['b', 'B']);
    let (digits, shift) = match s.char_indices().last()? {
        (i, 'k' | 'K') => (&s[..i], 10),
        (i, 'm' | 'M') => (&s[..i], 20),
        (i, 'g' | 'G') => (&s[..i], 30),
        (i, 't' | 'T') => (&s[..i], 40),
        _ => (s, 0),
    };
    digits.trim().parse::<u64>().ok()?.checked_mul(1 << shift)
}

/// `n` bytes for a person: `820.0 GB`, `12.3 MB`, `512 B` (powers of 1000).
pub fn bytes(n: u64) -> String {
    let units = ["B", "kB", "MB", "GB", "TB", "PB", "EB"];
    let mut x = n as f64;
    let mut u = 0;
    while x >= 1000.0 && u + 1 < units.len() {
        x /= 1000.0;
        u += 1;
    }
    if u == 0 {
        format!("{n} B")
    } else {
        format!("{x:.1} {}", units[u])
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
    let resident = scene.geometry.buffer_bytes().total() as u64;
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
    let text = crate::input::read_text(path).ok()?;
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
    fn sizes_parse() {
        assert_eq!(parse_size("512"), Some(512));
        assert_eq!(parse_size("64K"), Some(64 << 10));
        assert_eq!(parse_size("8G"), Some(8 << 30));
        assert_eq!(parse_size("1tb"), Some(1 << 40));
        assert_eq!(parse_size("lots"), None);
        assert_eq!(parse_size(""), None);
    }

    #[test]
    fn threads_are_bounded() {
        let max = THREADS_PER_CORE * cores();
        assert_eq!(threads(0), (0, None));
        assert_eq!(threads(max).0, max);
        let (n, warning) = threads(10_000);
        assert_eq!(n, max);
        assert!(warning.unwrap().contains("10000 threads asked for"));
    }

    #[test]
    fn byte_counts_read_well() {
        assert_eq!(bytes(512), "512 B");
        assert_eq!(bytes(820_000_000_000), "820.0 GB");
    }
}
