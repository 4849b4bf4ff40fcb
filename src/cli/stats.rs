//! `--stats` on `render` and `validate`: what the scene costs, per unique triangle.
//!
//! One line on stderr: the unique and instanced triangle counts; the bytes of the mesh buffers
//! (positions, indices, normals, texture coordinates, per-triangle materials), of the textures, of the back-end's BVHs (Embree: what
//! its device's memory monitor counts) and the process's peak resident memory (`VmHWM`), each
//! per unique triangle and in total; and the load and build times. After a wavefront render
//! (`path`), a second line: each stage's share of the time in stages, and the queries of each
//! kind with the lanes occupied per packet (docs/design.md §3.9).

use std::time::Duration;

use crate::integrator::wavefront::{Profile, Stage};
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

/// The `--stats` line of a wavefront render's [`Profile`]: `wavefront: generate 3.1 %, …
/// of 2.951 s in stages (threads summed); packets of 16: camera 10000 × 16.0 lanes, …`.
pub fn wavefront_line(p: &Profile) -> String {
    let total: Duration = p.time.iter().sum();
    let share = |s: Stage| 100.0 * p.stage(s).as_secs_f64() / total.as_secs_f64().max(1e-12);
    let stages: Vec<String> = Stage::ALL
        .iter()
        .map(|&s| format!("{} {:.1} %", s.name(), share(s)))
        .collect();
    format!(
        "wavefront: {} of {:.3} s in stages (threads summed); packets of {}: camera {} × {:.1} \
         lanes, bounce {} × {:.1} lanes, shadow {} × {:.1} lanes; by the lanes' tracers: {} rays \
         of the media queue, {} shadow rays",
        stages.join(", "),
        total.as_secs_f64(),
        p.width,
        p.camera.packets,
        p.camera.occupancy(),
        p.bounce.packets,
        p.bounce.occupancy(),
        p.shadow.packets,
        p.shadow.occupancy(),
        p.media,
        p.carried_shadows,
    )
}
