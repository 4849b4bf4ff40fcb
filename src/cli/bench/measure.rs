//! Measuring one scene on several back-ends, interleaved: builds, resident memory, ray
//! throughput of the product's queries and of the raw engines, and `path` samples/s.

use std::sync::Arc;
use std::time::Instant;

use anyhow::{Context, Result};
use glam::{Vec2, Vec3};
use rayon::prelude::*;
use serde::Serialize;

use crate::accel::{Accel, AccelKind, Accelerator, Coherence, RawEngine};
use crate::geometry::{CustomPrimitives, Ray, Target};
use crate::geometry::{SceneGeometry, Shape, TriangleMesh};
use crate::render::sampling::{Frame, cosine_hemisphere};
use crate::scene::{IntegratorKind, SceneDesc};
use crate::transport::Volumes;
use crate::world::World;

/// Threads for tracing and rendering.
pub const THREADS: usize = 2;

/// Repetitions of every measurement (each back-end once per repetition, in turn).
pub const REPETITIONS: usize = 5;

/// Primary rays: a `RAYS_SIDE`² grid of pixel centres.
const RAYS_SIDE: u32 = 512;

/// Rays per parallel work item.
const CHUNK: usize = 2048;

/// The raw numbers of one back-end on one scene; throughputs in Mrays/s, one per repetition.
#[derive(Debug, Clone, Default, Serialize)]
pub struct Runs {
    /// The back-end's name.
    pub backend: String,
    /// Build time of the back-end's structure, seconds.
    pub build_s: Vec<f64>,
    /// Resident memory that the first build added (`/proc/self/statm`), bytes.
    pub build_rss_bytes: i64,
    /// Closest hits of the primary rays.
    pub primary_closest: Vec<f64>,
    /// Occlusion of the primary rays.
    pub primary_occluded: Vec<f64>,
    /// Closest hits of the diffuse rays.
    pub diffuse_closest: Vec<f64>,
    /// Occlusion of the diffuse rays.
    pub diffuse_occluded: Vec<f64>,
    /// The raw engine's closest hits of the primary rays (triangles only).
    pub raw_primary_closest: Vec<f64>,
    /// The raw engine's closest hits of the diffuse rays (triangles only).
    pub raw_diffuse_closest: Vec<f64>,
    /// Closest hits of the primary rays in packets of 16 ([`Accel::intersect_packet`], the
    /// wavefront's camera rays).
    pub primary_packets: Vec<f64>,
    /// The raw engine's closest hits of the primary rays in its packets of 16.
    pub raw_primary_packets: Vec<f64>,
    /// Closest hits of the diffuse rays in packets of 16 flagged incoherent (the wavefront's
    /// bounce rays), against `diffuse_closest`'s single rays.
    pub diffuse_packets: Vec<f64>,
    /// `path` integrator, Msamples/s.
    pub path_msamples: Vec<f64>,
    /// Primary and diffuse rays that hit something (product queries), for cross-checking.
    pub hits: [usize; 2],
}

/// The raw numbers of one scene.
#[derive(Debug, Clone, Serialize)]
pub struct SceneRuns {
    /// The scene's name.
    pub name: String,
    /// Triangles drawn (each placement of a mesh counted).
    pub triangles: usize,
    /// Metamaterial volumes (custom primitives).
    pub media: usize,
    /// Primary and diffuse rays traced per measurement.
    pub rays: [usize; 2],
    /// Size of the `path` render: width, height, spp.
    pub render: [u32; 3],
    /// Per back-end, in the order measured.
    pub backends: Vec<Runs>,
}

/// The resident set size of this process, bytes.
fn rss_bytes() -> i64 {
    // statm: size resident shared text lib data dt, in pages; pages are 4 KiB on Linux x86_64.
    std::fs::read_to_string("/proc/self/statm")
        .ok()
        .and_then(|s| s.split_whitespace().nth(1)?.parse::<i64>().ok())
        .map_or(0, |pages| pages * 4096)
}

/// Mrays/s of `rays` through `hit` on `pool` (tracing time only), and how many hit.
fn throughput(
    pool: &rayon::ThreadPool,
    rays: &[Ray],
    hit: impl Fn(&[Ray]) -> usize + Sync,
) -> (f64, usize) {
    let start = Instant::now();
    let hits = pool.install(|| rays.par_chunks(CHUNK).map(&hit).sum());
    let secs = start.elapsed().as_secs_f64().max(1e-9);
    (rays.len() as f64 / secs / 1e6, hits)
}

/// Counts the rays of `chunk` for which `q` holds.
fn count(chunk: &[Ray], q: impl Fn(&Ray) -> bool) -> usize {
    chunk.iter().filter(|r| q(r)).count()
}

/// The rays of `chunk` that hit something, traced as closest-hit queries in packets of 16
/// flagged `coherence` ([`Accel::intersect_packet`]); a failed query counts none of its packet.
fn packet_hits(accel: &Accelerator, chunk: &[Ray], coherence: Coherence) -> usize {
    let mut out = [None; 16];
    chunk
        .chunks(16)
        .map(
            |p| match accel.intersect_packet(p, &mut out[..p.len()], coherence) {
                Ok(()) => out[..p.len()].iter().flatten().count(),
                Err(_) => 0,
            },
        )
        .sum()
}

/// The primary rays: pixel centres of a square grid through the scene's camera.
fn primary_rays(scene: &SceneDesc) -> Vec<Ray> {
    let n = RAYS_SIDE;
    (0..n * n)
        .map(|i| {
            let p = (Vec2::new((i % n) as f32, (i / n) as f32) + 0.5) / n as f32;
            scene.camera.ray(p)
        })
        .collect()
}

/// Cosine-distributed rays about the surface normal from the primary rays' surface hits on
/// `accel`, in hashed directions (the same rays for every back-end).
fn diffuse_rays(geometry: &SceneGeometry, accel: &Accelerator, primary: &[Ray]) -> Vec<Ray> {
    primary
        .iter()
        .enumerate()
        .filter_map(|(i, r)| {
            let h = accel.intersect(r).ok()??;
            let Target::Surface(s) = h.target else {
                return None;
            };
            let si = geometry.interaction(s, r, &h);
            let n = if si.ng.dot(r.dir) > 0.0 {
                -si.ng
            } else {
                si.ng
            };
            let k = (i as u32).wrapping_mul(2_654_435_761);
            let u = Vec2::new((k & 0xffff) as f32, (k >> 16) as f32) / 65536.0;
            let dir = Frame::from_z(n).from_local(cosine_hemisphere(u));
            let eps = 1e-4 * (1.0 + si.p.abs().max_element());
            Some(Ray::new(si.p + eps * n, dir))
        })
        .collect()
}

/// All triangles of the scene's meshes and quads in world space, as one mesh (for the raw
/// engines, which know no instances).
fn world_triangles(geometry: &SceneGeometry) -> Result<TriangleMesh> {
    let mut positions: Vec<Vec3> = Vec::new();
    let mut indices = Vec::new();
    for s in &geometry.surfaces {
        let (mesh, world_from_object) = match &s.shape {
            Shape::Mesh {
                mesh,
                world_from_object,
                ..
            } => (geometry.meshes[*mesh].triangles.clone(), *world_from_object),
            Shape::Quad { .. } => match s.shape.quad_triangles() {
                Some(q) => (Arc::new(q), glam::Affine3A::IDENTITY),
                None => continue,
            },
            Shape::Sphere { .. } => continue,
        };
        let base = positions.len() as u32;
        positions.extend(
            (0..mesh.vertex_count() as u32)
                .map(|i| world_from_object.transform_point3(mesh.position(i))),
        );
        indices.extend(mesh.indices().iter().map(|t| t.map(|i| i + base)));
    }
    TriangleMesh::new(&positions, indices).context("the scene's triangles")
}

/// Measures `scene` on each of `kinds`, [`REPETITIONS`] times, the back-ends in turn.
///
/// # Errors
/// A back-end that does not build, a query or render that fails.
pub fn measure(name: &str, scene: SceneDesc, kinds: &[AccelKind]) -> Result<SceneRuns> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(THREADS)
        .start_handler(|_| crate::accel::backend::prepare_thread())
        .build()?;
    // The back-ends build from a copy of the geometry (its meshes are shared), so that the
    // scene itself can move into the `World` each render takes.
    let geometry = scene.geometry.clone();
    let media = scene.media.clone();
    let flavor = scene.settings.bvh;
    let build = |kind| {
        let custom = (!media.is_empty()).then(|| {
            Arc::new(Volumes {
                media: media.clone(),
            }) as Arc<dyn CustomPrimitives>
        });
        Accelerator::build(kind, &geometry, custom, flavor)
    };

    // Memory: each back-end's first build, all kept alive so none reuses another's pages.
    let mut runs: Vec<(AccelKind, Runs)> = Vec::new();
    let mut first = Vec::new();
    for &kind in kinds {
        let before = rss_bytes();
        let accel = build(kind)?;
        let build_rss_bytes = rss_bytes() - before;
        runs.push((
            kind,
            Runs {
                backend: kind.as_str().into(),
                build_rss_bytes,
                ..Runs::default()
            },
        ));
        first.push(accel);
    }
    let primary = primary_rays(&scene);
    let diffuse = diffuse_rays(&geometry, &first[0], &primary);
    drop(first);

    let flat = Arc::new(world_triangles(&geometry)?);
    let raw: Vec<RawEngine> = kinds
        .iter()
        .map(|&k| RawEngine::build(k, flat.clone(), flavor))
        .collect::<Result<_, _>>()?;

    let mut scene = scene;
    let s = &mut scene.settings;
    s.integrator = IntegratorKind::Path;
    let aspect = s.height as f32 / s.width as f32;
    (s.width, s.spp) = (128, 4);
    s.height = ((128.0 * aspect).round() as u32).max(1);
    let render = [s.width, s.height, s.spp];

    for _ in 0..REPETITIONS {
        for ((kind, r), raw) in runs.iter_mut().zip(&raw) {
            let accel = build(*kind)?;
            r.build_s.push(accel.build_stats().time.as_secs_f64());
            let closest = |c: &[Ray]| count(c, |r| matches!(accel.intersect(r), Ok(Some(_))));
            let occluded = |c: &[Ray]| count(c, |r| matches!(accel.occluded(r), Ok(true)));
            let (m, hits_p) = throughput(&pool, &primary, closest);
            r.primary_closest.push(m);
            r.primary_occluded
                .push(throughput(&pool, &primary, occluded).0);
            let (m, hits_d) = throughput(&pool, &diffuse, closest);
            r.diffuse_closest.push(m);
            r.diffuse_occluded
                .push(throughput(&pool, &diffuse, occluded).0);
            r.hits = [hits_p, hits_d];
            let raw_count = |c: &[Ray]| raw.intersect_count(c);
            r.raw_primary_closest
                .push(throughput(&pool, &primary, raw_count).0);
            r.raw_diffuse_closest
                .push(throughput(&pool, &diffuse, raw_count).0);
            let coherent = |c: &[Ray]| packet_hits(&accel, c, Coherence::Coherent);
            r.primary_packets
                .push(throughput(&pool, &primary, coherent).0);
            let incoherent = |c: &[Ray]| packet_hits(&accel, c, Coherence::Incoherent);
            r.diffuse_packets
                .push(throughput(&pool, &diffuse, incoherent).0);
            let raw_packets = |c: &[Ray]| raw.intersect_packet_count(c);
            r.raw_primary_packets
                .push(throughput(&pool, &primary, raw_packets).0);

            let world = World::new(scene, accel);
            let (_, stats) = crate::integrator::render(&world, THREADS)?;
            r.path_msamples
                .push(stats.samples as f64 / stats.time.as_secs_f64().max(1e-9) / 1e6);
            scene = world.scene;
        }
    }
    Ok(SceneRuns {
        name: name.into(),
        triangles: geometry.triangles(),
        media: media.len(),
        rays: [primary.len(), diffuse.len()],
        render,
        backends: runs.into_iter().map(|(_, r)| r).collect(),
    })
}
