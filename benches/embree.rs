//! Wrapper overhead: the same rays through `Scene::intersect` and through raw `rtcIntersect1`,
//! side by side in one run (alternating in chunks of 16k rays), on the Killeroo (33k triangles) and the Stanford dragon (871k, if
//! `../shared/data` is beside the checkout).
//!
//! It also compares single rays with 8-wide `rtcIntersect8` packets of neighbouring primary rays.
//!
//! `cargo bench --bench embree`. Prints Mrays/s of each path over 5 passes and their ratio
//! (wrapper / raw); the wrapper should keep ≥ 95 % of raw throughput.

use std::hint::black_box;
use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

use glam::Vec3;
use metarender::accel::embree::{BuildQuality, Device, Scene, SceneBuilder, SceneFlags};
use metarender::geometry::Ray;
use metarender::geometry::TriangleMesh;

/// Primary rays: a pinhole camera on a sphere around the mesh, looking at its centre.
fn primary_rays(scene: &Scene, n: usize) -> Vec<Ray> {
    let b = scene.bounds();
    let centre = (b.min + b.max) / 2.0;
    let extent = (b.max - b.min).length();
    let eye = centre + 0.8 * extent * Vec3::new(0.9, 0.3, 0.4).normalize();
    let forward = (centre - eye).normalize();
    let right = forward.cross(Vec3::Z).normalize();
    let up = right.cross(forward);
    let side = (n as f64).sqrt() as usize;
    (0..side * side)
        .map(|i| {
            let (x, y) = (
                (i % side) as f32 / side as f32,
                (i / side) as f32 / side as f32,
            );
            let d = forward + 0.35 * (2.0 * x - 1.0) * right + 0.35 * (1.0 - 2.0 * y) * up;
            Ray::new(eye, d.normalize())
        })
        .collect()
}

/// Diffuse-like secondary rays: from the primary hits, in hashed directions about the normal.
fn secondary_rays(scene: &Scene, primary: &[Ray]) -> Vec<Ray> {
    primary
        .iter()
        .enumerate()
        .filter_map(|(i, r)| {
            let h = scene.intersect(r).ok()??;
            let n = h.ng.normalize();
            let n = if n.dot(r.dir) > 0.0 { -n } else { n };
            let k = (i as u32).wrapping_mul(2_654_435_761);
            let rnd = Vec3::new(
                (k & 1023) as f32 / 512.0 - 1.0,
                ((k >> 10) & 1023) as f32 / 512.0 - 1.0,
                ((k >> 20) & 1023) as f32 / 512.0 - 1.0,
            );
            let d = (n + rnd.normalize_or_zero()).normalize_or(n);
            Some(Ray::new(r.at(h.t) + 1e-3 * n, d))
        })
        .collect()
}

fn wrapper_count(scene: &Scene, rays: &[Ray]) -> usize {
    rays.iter()
        .filter(|r| matches!(scene.intersect(r), Ok(Some(_))))
        .count()
}

/// Times both paths over the same rays, alternating chunk by chunk so that a change in the
/// machine's load hits both alike; reports the totals of `ROUNDS` passes.
fn compare(label: &str, scene: &Scene, rays: &[Ray]) {
    const ROUNDS: usize = 5;
    const CHUNK: usize = 1 << 14;
    let (mut raw, mut wrapped) = (0.0, 0.0);
    let mut hits = (0, 0);
    for _ in 0..ROUNDS {
        for chunk in rays.chunks(CHUNK) {
            let t = Instant::now();
            hits.0 += black_box(scene.raw_intersect_count(black_box(chunk)));
            raw += t.elapsed().as_secs_f64();
            let t = Instant::now();
            hits.1 += black_box(wrapper_count(scene, black_box(chunk)));
            wrapped += t.elapsed().as_secs_f64();
        }
    }
    assert_eq!(hits.0, hits.1, "both paths must find the same hits");
    let n = (ROUNDS * rays.len()) as f64 / 1e6;
    let (r, w) = (n / raw, n / wrapped);
    println!(
        "{label:<32} {:>8} rays  raw {r:6.2} Mrays/s  wrapper {w:6.2} Mrays/s  wrapper/raw {:.3}",
        rays.len(),
        w / r
    );
}

/// Single rays against 8-wide packets of neighbouring primary rays (4×2 pixel blocks).
fn compare_packets(label: &str, scene: &Scene, side: usize, rays: &[Ray]) {
    const ROUNDS: usize = 5;
    // Reorder the row-major grid into 4×2 blocks so that each packet is coherent.
    let mut blocks = Vec::with_capacity(rays.len());
    for by in (0..side).step_by(2) {
        for bx in (0..side).step_by(4) {
            for y in by..(by + 2).min(side) {
                for x in bx..(bx + 4).min(side) {
                    blocks.push(rays[y * side + x]);
                }
            }
        }
    }
    let (mut single, mut packet) = (0.0, 0.0);
    let mut hits = (0, 0);
    let mut out = [None; 8];
    for _ in 0..ROUNDS {
        for chunk in blocks.chunks(1 << 14) {
            let t = Instant::now();
            hits.0 += black_box(wrapper_count(scene, black_box(chunk)));
            single += t.elapsed().as_secs_f64();
            let t = Instant::now();
            for p in chunk.chunks(8) {
                scene
                    .intersect8(black_box(p), &mut out)
                    .expect("no callbacks here");
                hits.1 += out[..p.len()].iter().filter(|h| h.is_some()).count();
            }
            packet += t.elapsed().as_secs_f64();
        }
    }
    assert_eq!(
        hits.0, hits.1,
        "packets and single rays must find the same hits"
    );
    let n = (ROUNDS * blocks.len()) as f64 / 1e6;
    println!(
        "{label:<32} {:>8} rays  single {:6.2} Mrays/s  packet8 {:6.2} Mrays/s  packet8/single {:.3}",
        blocks.len(),
        n / single,
        n / packet,
        single / packet
    );
}

/// Benchmarks the mesh file `path` after `levels` of Loop subdivision.
fn bench_mesh(device: &Device, name: &str, path: &Path, levels: u32) {
    let Ok(file) = metarender::scene::mesh_file::load(path) else {
        println!("{name}: {} not found, skipped", path.display());
        return;
    };
    let buffers = match levels {
        0 => file.buffers,
        n => metarender_meshio::subdivide(&file.buffers, n).expect("a manifold mesh"),
    };
    let mesh = TriangleMesh::from_buffers(buffers).expect("a mesh the reader accepted");
    let triangles = mesh.triangle_count();
    let mut b =
        SceneBuilder::new(device, BuildQuality::High, SceneFlags::default()).expect("scene");
    b.add_triangles(Arc::new(mesh), u32::MAX).expect("mesh");
    let scene = b.commit().expect("commit");
    let primary = primary_rays(&scene, 1 << 20);
    let secondary = secondary_rays(&scene, &primary);
    compare(
        &format!("{name} ({triangles} tris) primary"),
        &scene,
        &primary,
    );
    compare(
        &format!("{name} ({triangles} tris) diffuse"),
        &scene,
        &secondary,
    );
    compare_packets(
        &format!("{name} ({triangles} tris) primary"),
        &scene,
        1 << 10,
        &primary,
    );
}

fn main() {
    metarender::accel::embree::set_flush_denormals();
    let device = Device::new().expect("Embree device");
    println!(
        "Embree {} — one thread, single-ray rtcIntersect1, 5 passes, alternating in chunks",
        device.version()
    );
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    // The shipped cage at the level the scenes use (33,264 triangles).
    bench_mesh(&device, "killeroo", &root.join("scenes/killeroo.obj"), 1);
    bench_mesh(
        &device,
        "dragon",
        &root.join("../shared/data/stanford-dragon.obj"),
        0,
    );
}
