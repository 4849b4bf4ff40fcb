//! Rendering: the camera, the film, and the parallel tile loop.

pub mod camera;
pub mod film;
pub mod sampler;

use std::time::{Duration, Instant};

use glam::{UVec2, Vec2, Vec3};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;

use crate::accel::{Accel, QueryError, Ray};
use crate::scene::World;
use film::Film;
use sampler::Sampler;

/// Side of the square tiles the image is cut into for the worker threads.
const TILE: u32 = 16;

/// How a render went.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RenderStats {
    /// Wall-clock time of the tile loop.
    pub time: Duration,
    /// Camera samples taken.
    pub samples: u64,
    /// Rays traced (camera and shadow rays).
    pub rays: u64,
}

/// Why a render failed.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// A ray query failed.
    #[error(transparent)]
    Query(#[from] QueryError),
    /// The thread pool could not be started.
    #[error("cannot start {threads} render threads: {message}")]
    Threads {
        /// How many were asked for.
        threads: usize,
        /// Why not.
        message: String,
    },
}

/// Renders `world` with a progress bar on stderr (hidden when stderr is not a terminal).
///
/// The image depends only on the scene and its seed: each pixel's samples come from its own
/// sampler, so the number of threads changes nothing.
///
/// # Errors
/// [`RenderError`] when a ray query fails or the threads cannot start.
pub fn render(world: &World, threads: usize) -> Result<(Film, RenderStats), RenderError> {
    let s = &world.settings;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .start_handler(|_| crate::accel::embree::set_flush_denormals())
        .build()
        .map_err(|e| RenderError::Threads {
            threads,
            message: e.to_string(),
        })?;
    let tiles: Vec<UVec2> = (0..s.height.div_ceil(TILE))
        .flat_map(|ty| (0..s.width.div_ceil(TILE)).map(move |tx| UVec2::new(tx, ty) * TILE))
        .collect();
    let bar = ProgressBar::new(tiles.len() as u64).with_style(
        ProgressStyle::with_template(
            "{spinner} rendering [{bar:40}] {percent}% {elapsed}/{duration}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    let start = Instant::now();
    let results: Vec<(UVec2, Vec<Vec3>, u64)> = pool.install(|| {
        tiles
            .par_iter()
            .map(|&origin| {
                let r = render_tile(world, origin);
                bar.inc(1);
                r.map(|(pixels, rays)| (origin, pixels, rays))
            })
            .collect::<Result<_, _>>()
    })?;
    bar.finish_and_clear();
    let mut film = Film::new(s.width, s.height);
    let mut rays = 0;
    for (origin, pixels, n) in results {
        rays += n;
        let w = TILE.min(s.width - origin.x);
        for (i, p) in pixels.into_iter().enumerate() {
            let (x, y) = (origin.x + i as u32 % w, origin.y + i as u32 / w);
            film.pixels[(y * s.width + x) as usize] = p;
        }
    }
    let samples = u64::from(s.width) * u64::from(s.height) * u64::from(s.spp);
    Ok((
        film,
        RenderStats {
            time: start.elapsed(),
            samples,
            rays,
        },
    ))
}

/// The pixels of the tile at `origin` (row-major within the tile) and the rays traced.
fn render_tile(world: &World, origin: UVec2) -> Result<(Vec<Vec3>, u64), QueryError> {
    let s = &world.settings;
    let (w, h) = (TILE.min(s.width - origin.x), TILE.min(s.height - origin.y));
    let mut out = Vec::with_capacity((w * h) as usize);
    let mut rays = 0;
    let size = Vec2::new(s.width as f32, s.height as f32);
    for y in origin.y..origin.y + h {
        for x in origin.x..origin.x + w {
            let mut sum = Vec3::ZERO;
            for i in 0..s.spp {
                let mut sampler = Sampler::new(s.seed, x, y, i);
                let film = (Vec2::new(x as f32, y as f32) + sampler.next_2d()) / size;
                let (l, n) = shade(world, &world.camera.ray(film))?;
                sum += l;
                rays += n;
            }
            out.push(sum / s.spp as f32);
        }
    }
    Ok((out, rays))
}

/// Radiance along a camera ray under the scene's point lights (with shadow rays), or under an
/// eye light when the scene has none; returns it and the number of rays traced.
fn shade(world: &World, ray: &Ray) -> Result<(Vec3, u64), QueryError> {
    let Some(hit) = world.accel.intersect(ray)? else {
        return Ok((Vec3::ZERO, 1));
    };
    let p = ray.at(hit.t);
    let mut n = hit.ng.normalize_or_zero();
    if n.dot(ray.dir) > 0.0 {
        n = -n;
    }
    let albedo = world.surfaces[hit.geom as usize].albedo(hit.prim);
    if world.lights.is_empty() {
        return Ok((albedo * n.dot(-ray.dir).max(0.0), 1));
    }
    let mut l = Vec3::ZERO;
    let mut rays = 1;
    let eps = 1e-4 * (1.0 + p.abs().max_element());
    for light in &world.lights {
        let to = light.position - p;
        let d2 = to.length_squared();
        let wi = to / d2.sqrt();
        let cos = n.dot(wi);
        if cos <= 0.0 {
            continue;
        }
        rays += 1;
        let shadow = Ray::new(p + eps * n, to).segment(0.0, 1.0 - 1e-4);
        if !world.accel.occluded(&shadow)? {
            // Lambertian BSDF albedo/π times E = I cosθ / d².
            l += albedo * std::f32::consts::FRAC_1_PI * light.intensity * cos / d2;
        }
    }
    Ok((l, rays))
}
