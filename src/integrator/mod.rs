//! Rendering an image: the parallel tile loop ([`render`]) over the integrators of
//! [`radiance`], or stochastic progressive photon mapping ([`sppm`]).

pub mod photon_grid;
pub mod radiance;
pub mod sppm;

use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use glam::{DVec3, UVec2, Vec2, Vec3};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;

use crate::accel::Accel;
use crate::geometry::{Hit, Ray};
use crate::render::film::Film;
use crate::render::multijitter::Pattern;
use crate::render::sampler::Sampler;
use crate::scene::IntegratorKind;
use crate::transport::{Loss, TransportError};
use crate::world::World;

/// Side of the square tiles the image is cut into for the worker threads.
const TILE: u32 = 16;

/// How a render went.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderStats {
    /// Wall-clock time of the tile loop.
    pub time: Duration,
    /// Camera samples taken.
    pub samples: u64,
    /// Rays traced (camera, bounce and shadow rays).
    pub rays: u64,
    /// Samples whose radiance was NaN or infinite, dropped (counted as black).
    pub dropped: u64,
    /// Camera paths that met a ray a medium could not carry.
    pub lost: LostPaths,
}

/// The largest fraction of the camera paths that may meet a ray a medium cannot carry: up to it
/// the render goes on (each such path ends there, black from there on, and the summary counts
/// them); past it the render fails ([`RenderError::Lost`]), as the image would be visibly wrong.
/// One path in a thousand is below the noise of a few samples per pixel.
pub const MAX_LOST_FRACTION: f64 = 1e-3;

/// The camera paths that met a ray a medium could not carry ([`crate::transport::Loss`]).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LostPaths {
    /// How many.
    pub paths: u64,
    /// The first one's loss, in the order of the tiles and of the samples in a tile (so the
    /// same whatever the number of threads).
    pub first: Option<Loss>,
}

impl LostPaths {
    /// Counts one path, lost if `loss` is given.
    fn add(&mut self, loss: Option<Loss>) {
        if let Some(loss) = loss {
            self.paths += 1;
            self.first.get_or_insert(loss);
        }
    }

    /// Adds the paths of `later`, counted after these.
    fn merge(&mut self, later: LostPaths) {
        self.paths += later.paths;
        if self.first.is_none() {
            self.first = later.first;
        }
    }

    /// Fails past [`MAX_LOST_FRACTION`] of `samples` camera paths.
    fn check(&self, samples: u64) -> Result<(), RenderError> {
        if self.paths as f64 <= MAX_LOST_FRACTION * samples as f64 {
            return Ok(());
        }
        Err(RenderError::Lost {
            paths: self.paths,
            samples,
            first: self
                .first
                .clone()
                .map_or_else(String::new, |l| l.to_string()),
        })
    }
}

/// One pixel's result: radiance and the extra channels.
#[derive(Debug, Clone, Copy, Default)]
struct PixelValue {
    l: Vec3,
    albedo: Vec3,
    normal: Vec3,
    depth: f32,
}

/// Why a render failed.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// A ray query failed, or a medium failed on a ray.
    #[error(transparent)]
    Transport(#[from] TransportError),
    /// Too many camera paths met a ray that a medium could not carry.
    #[error(
        "{paths} of {samples} camera paths met a ray that a medium could not carry, more than \
         the {MAX_LOST_FRACTION:e} allowed; the first: {first}"
    )]
    Lost {
        /// The paths lost.
        paths: u64,
        /// The camera paths traced.
        samples: u64,
        /// The first loss.
        first: String,
    },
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
/// sampler, so the number of threads changes nothing. `integrator = "sppm"` runs
/// [`sppm::render`] on the same threads, one iteration per `spp`.
///
/// # Errors
/// [`RenderError`] when a ray query fails, the threads cannot start, or more than
/// [`MAX_LOST_FRACTION`] of the camera paths met a ray that a medium could not carry.
pub fn render(world: &World, threads: usize) -> Result<(Film, RenderStats), RenderError> {
    let bar = progress_bar(0);
    let result = render_observed(world, threads, &|done, total| {
        bar.set_length(total);
        bar.set_position(done);
    });
    bar.finish_and_clear();
    result
}

/// [`render`] without a progress bar: `on_tile(done, total)` is called after each tile (each
/// iteration for `sppm`), from the render threads.
///
/// # Errors
/// As [`render`].
pub fn render_observed(
    world: &World,
    threads: usize,
    on_tile: &(dyn Fn(u64, u64) + Sync),
) -> Result<(Film, RenderStats), RenderError> {
    let s = &world.scene.settings;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .start_handler(|_| crate::accel::backend::prepare_thread())
        .build()
        .map_err(|e| RenderError::Threads {
            threads,
            message: e.to_string(),
        })?;
    if s.integrator == IntegratorKind::Sppm {
        let (film, stats) = pool.install(|| sppm::render(world, on_tile))?;
        stats.lost.check(stats.samples)?;
        return Ok((film, stats));
    }
    let tiles: Vec<UVec2> = (0..s.height.div_ceil(TILE))
        .flat_map(|ty| (0..s.width.div_ceil(TILE)).map(move |tx| UVec2::new(tx, ty) * TILE))
        .collect();
    let done = AtomicU64::new(0);
    let total = tiles.len() as u64;
    let start = Instant::now();
    let results: Vec<(UVec2, Vec<PixelValue>, TileCounts)> = pool.install(|| {
        tiles
            .par_iter()
            .map(|&origin| {
                let r = render_tile(world, origin);
                on_tile(done.fetch_add(1, Ordering::Relaxed) + 1, total);
                r.map(|(pixels, counts)| (origin, pixels, counts))
            })
            .collect::<Result<_, _>>()
    })?;
    let mut film = Film::with_aovs(s.width, s.height, s.aovs);
    let (mut rays, mut dropped, mut lost) = (0, 0, LostPaths::default());
    for (origin, pixels, n) in results {
        rays += n.rays;
        dropped += n.dropped;
        lost.merge(n.lost);
        let w = TILE.min(s.width - origin.x);
        for (i, p) in pixels.into_iter().enumerate() {
            let (x, y) = (origin.x + i as u32 % w, origin.y + i as u32 / w);
            let k = (y * s.width + x) as usize;
            film.pixels[k] = p.l;
            if let Some(a) = &mut film.albedo {
                a[k] = p.albedo;
            }
            if let Some(n) = &mut film.normal {
                n[k] = p.normal;
            }
            if let Some(d) = &mut film.depth {
                d[k] = p.depth;
            }
        }
    }
    let samples = u64::from(s.width) * u64::from(s.height) * u64::from(s.spp);
    lost.check(samples)?;
    Ok((
        film,
        RenderStats {
            time: start.elapsed(),
            samples,
            rays,
            dropped,
            lost,
        },
    ))
}

/// The progress bar on stderr, for `len` steps (hidden when stderr is not a terminal).
fn progress_bar(len: u64) -> ProgressBar {
    ProgressBar::new(len).with_style(
        ProgressStyle::with_template(
            "{spinner} rendering [{bar:40}] {percent}% {elapsed}/{duration}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> "),
    )
}

/// What one tile counted.
#[derive(Debug, Clone, Default)]
struct TileCounts {
    rays: u64,
    dropped: u64,
    lost: LostPaths,
}

/// One pixel's sums over its samples, in sample order.
#[derive(Debug, Clone, Copy, Default)]
struct PixelSums {
    px: PixelValue,
    /// Radiance, summed in f64: finite f32 samples near f32::MAX would overflow an f32 sum.
    l: DVec3,
    /// Samples whose camera ray hit something (for the mean depth).
    hits: u32,
}

/// The pixels of the tile at `origin` (row-major within the tile), the rays traced, the
/// samples dropped and the paths lost.
///
/// Row by row and sample by sample: the camera rays of sample `i` of a tile row are traced
/// together as packets ([`Accel::intersect_packet`]) when they all start outside every medium
/// (a pinhole outside the media, or no media): a medium a packet's ray meets carries it on from
/// its hit. Each pixel still sums its own samples in order, so the image is the one of tracing
/// each camera ray alone.
fn render_tile(
    world: &World,
    origin: UVec2,
) -> Result<(Vec<PixelValue>, TileCounts), TransportError> {
    let s = &world.scene.settings;
    let (w, h) = (TILE.min(s.width - origin.x), TILE.min(s.height - origin.y));
    let mut sums = vec![PixelSums::default(); (w * h) as usize];
    let mut counts = TileCounts::default();
    let size = Vec2::new(s.width as f32, s.height as f32);
    let forward = world.scene.camera.forward();
    let pinhole = world.scene.camera.is_pinhole();
    let packets = !world.has_media()
        || pinhole
            && world
                .media
                .containing(world.scene.camera.eye().as_dvec3())
                .is_none();
    let mut samplers: Vec<Sampler> = Vec::with_capacity(w as usize);
    let mut rays: Vec<Ray> = Vec::with_capacity(w as usize);
    let mut hits: Vec<Option<Hit>> = vec![None; w as usize];
    let mut patterns: Vec<Pattern> = Vec::with_capacity(w as usize);
    for (row, y) in (origin.y..origin.y + h).enumerate() {
        let row_sums = &mut sums[row * w as usize..][..w as usize];
        patterns.clear();
        patterns
            .extend((origin.x..origin.x + w).map(|x| Sampler::film_pattern(s.seed, x, y, s.spp)));
        for i in 0..s.spp {
            samplers.clear();
            rays.clear();
            for (x, pattern) in (origin.x..origin.x + w).zip(&patterns) {
                let mut sampler = Sampler::new(s.seed, x, y, i);
                // Dimensions 0 and 1 (radiance::CAMERA_DIMENSIONS); the bounces take the rest.
                let film = (Vec2::new(x as f32, y as f32) + sampler.film_2d(pattern)) / size;
                let lens = if pinhole {
                    Vec2::splat(0.5)
                } else {
                    sampler.next_2d()
                };
                rays.push(world.scene.camera.ray_lens(film, lens));
                samplers.push(sampler);
            }
            if packets {
                world.accel.intersect_packet(&rays, &mut hits)?;
            }
            for (k, sum) in row_sums.iter_mut().enumerate() {
                let (ray, sampler) = (rays[k], &mut samplers[k]);
                let (kind, depth) = (s.integrator, s.max_depth);
                let r = if packets {
                    radiance::li_hit(world, kind, depth, ray, hits[k], sampler)?
                } else {
                    radiance::li(world, kind, depth, ray, sampler)?
                };
                // A NaN or infinite sample would poison the pixel: drop it (counted as black).
                if r.l.is_finite() {
                    sum.l += r.l.as_dvec3();
                } else {
                    counts.dropped += 1;
                }
                sum.px.albedo += r.albedo;
                sum.px.normal += r.normal;
                if let Some(t) = r.t {
                    sum.px.depth += t * ray.dir.dot(forward);
                    sum.hits += 1;
                }
                counts.rays += r.rays;
                counts.lost.add(r.lost);
            }
        }
    }
    let n = s.spp as f32;
    let out = sums
        .into_iter()
        .map(|p| PixelValue {
            // The mean of finite f32 values is a finite f32.
            l: (p.l / f64::from(s.spp)).as_vec3(),
            albedo: p.px.albedo / n,
            normal: p.px.normal.normalize_or_zero(),
            depth: if p.hits > 0 {
                p.px.depth / p.hits as f32
            } else {
                0.0
            },
        })
        .collect();
    Ok((out, counts))
}
