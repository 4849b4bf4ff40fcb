//! `--stats` on `render` and `validate`: what the scene costs, per unique triangle.
//!
//! One line on stderr: the unique and instanced triangle counts; the bytes of the mesh buffers
//! (positions, indices, normals, texture coordinates, per-triangle materials), of the textures, of the back-end's BVHs (Embree: what
//! its device's memory monitor counts) and the process's peak resident memory (`VmHWM`), each
//! per unique triangle and in total; and the load and build times.

use std::time::Duration;

use crate::util::sys::{bytes, peak_rss};
use crate::world::World;

/// The `--stats` line for `world`, loaded in `load`.
pub fn line(world: &World, load: Duration) -> String {
    let g = &world.scene.geometry;
    let unique = g.unique_triangles().max(1) as f64;
    let per = |n: u64| format!("{:.1} B/triangle ({})", n as f64 / unique, bytes(n));
    let b = g.buffer_bytes();
    let part = |n: usize| format!("{:.1}", n as f64 / unique);
    let build = world.accel.build_stats();
    let na = || "unknown".to_string();
    format!(
        "stats: {} unique triangles, {} instanced; buffers {} = positions {} + indices {} + \
         normals {} + uvs {} + materials {}; textures {}; BVH {}; peak RSS {}; loaded in {:.3} s, \
         BVH built in {:.3} s ({} CPU)",
        g.unique_triangles(),
        g.triangles(),
        per(b.total() as u64),
        part(b.positions),
        part(b.indices),
        part(b.normals),
        part(b.uvs),
        part(b.materials),
        bytes(world.scene.texture_bytes() as u64),
        build.bvh_bytes.map_or_else(na, per),
        peak_rss().map_or_else(na, per),
        load.as_secs_f64(),
        build.time.as_secs_f64(),
        build
            .cpu
            .map_or_else(na, |c| format!("{:.2} s", c.as_secs_f64())),
    )
}
