//! Rendering an image: the parallel tile loop ([`render`]) over the integrators of
//! [`radiance`] (one path at a time, or as a [`wavefront`]), or stochastic progressive photon
//! mapping ([`sppm`]).

pub mod accumulation;
pub mod checkpoint;
pub mod photon_grid;
pub mod radiance;
pub mod sppm;
pub mod wavefront;

use std::ops::Range;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use glam::Vec2;
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;

use crate::accel::{Accel, Coherence};
use crate::geometry::{Hit, Ray};
use crate::render::film::Film;
use crate::render::multijitter::Pattern;
use crate::render::sampler::Sampler;
use crate::scene::IntegratorKind;
use crate::transport::TransportError;
use crate::world::World;
use accumulation::{Control, FilmState, PassCount, Sums, TileSums, run_passes};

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
    /// Photon paths traced (`sppm`; 0 for `path` and `direct`).
    pub photons: u64,
    /// Photon paths that met a ray a medium could not carry (`sppm`).
    pub lost_photons: LostPaths,
    /// The wavefront's stage times and queries, summed over threads (`path`; `None` for the
    /// other integrators).
    pub wavefront: Option<wavefront::Profile>,
}

impl RenderStats {
    /// The first loss (medium, cause and place): of the camera paths, else of the photons;
    /// `None` when no path was lost.
    pub fn first_loss(&self) -> Option<&str> {
        self.lost
            .first
            .as_deref()
            .or(self.lost_photons.first.as_deref())
    }

    /// The summary's words for the lost paths (camera paths, then photons, with the first
    /// loss), as `render` and `batch` print them; `None` when no path was lost.
    pub fn lost_summary(&self) -> Option<String> {
        let part = |lost: &LostPaths, traced: u64, what: &str| {
            (lost.paths > 0).then(|| format!("{} of {traced} {what}", lost.paths))
        };
        let parts: Vec<String> = [
            part(&self.lost, self.samples, "camera paths"),
            part(&self.lost_photons, self.photons, "photon paths"),
        ]
        .into_iter()
        .flatten()
        .collect();
        let first = self.first_loss()?;
        Some(format!(
            "lost {} to rays that media could not carry (ended there, black from there on), \
             the first: {first}",
            parts.join(" and ")
        ))
    }
}

/// The largest fraction of the camera paths that may meet a ray a medium cannot carry: up to it
/// the render goes on (each such path ends there, black from there on, and the summary counts
/// them); past it the render fails ([`RenderError::Lost`]), as the image would be visibly wrong.
/// One path in a thousand is below the noise of a few samples per pixel.
pub const MAX_LOST_FRACTION: f64 = 1e-3;

/// The camera paths (or `sppm`'s photon paths) that met a ray a medium could not carry
/// ([`crate::transport::Loss`]).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LostPaths {
    /// How many.
    pub paths: u64,
    /// The first one's loss ([`crate::transport::Loss`]), in the order of the tiles and of
    /// the samples in a tile (`sppm`: of the iterations, then of the pixels or photons), so
    /// the same whatever the number of threads and passes.
    pub first: Option<String>,
}

impl LostPaths {
    /// Adds the paths of `later`, counted after these (associative, so a parallel reduce
    /// in order gives the sequential first).
    fn merge(&mut self, later: LostPaths) {
        self.paths += later.paths;
        if self.first.is_none() {
            self.first = later.first;
        }
    }

    /// Fails past [`MAX_LOST_FRACTION`] of `traced` paths, named `what` ("camera paths").
    fn check(&self, traced: u64, what: &'static str) -> Result<(), RenderError> {
        if self.paths as f64 <= MAX_LOST_FRACTION * traced as f64 {
            return Ok(());
        }
        Err(RenderError::Lost {
            what,
            paths: self.paths,
            traced,
            first: self.first.clone().unwrap_or_default(),
        })
    }
}

/// Why a render failed.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// A ray query failed, or a medium failed on a ray.
    #[error(transparent)]
    Transport(#[from] TransportError),
    /// Too many camera paths (or photon paths) met a ray that a medium could not carry.
    #[error(
        "{paths} of {traced} {what} met a ray that a medium could not carry, more than \
         the {MAX_LOST_FRACTION:e} allowed; the first: {first}"
    )]
    Lost {
        /// Which paths: "camera paths" or "photon paths".
        what: &'static str,
        /// The paths lost.
        paths: u64,
        /// The paths of that kind traced.
        traced: u64,
        /// The first loss.
        first: String,
    },
    /// A checkpoint to resume from is of another frame, range or integrator.
    #[error("the checkpoint is of another frame, sample range or integrator")]
    Resume,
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
/// [`MAX_LOST_FRACTION`] of the camera paths (or of `sppm`'s photon paths) met a ray that a
/// medium could not carry.
pub fn render(world: &World, threads: usize) -> Result<(Film, RenderStats), RenderError> {
    let bar = progress_bar(0);
    let result = render_observed(world, threads, &|done, total| {
        bar.set_length(total);
        bar.set_position(done);
    });
    bar.finish_and_clear();
    result
}

/// [`render`] without a progress bar: `on_tile(done, total)` is called after each tile of each
/// pass (each iteration for `sppm`), from the render threads.
///
/// # Errors
/// As [`render`].
pub fn render_observed(
    world: &World,
    threads: usize,
    on_tile: &(dyn Fn(u64, u64) + Sync),
) -> Result<(Film, RenderStats), RenderError> {
    let (state, stats, _) = render_passes(world, threads, &mut Control::all(on_tile))?;
    Ok((state.film(sppm::photons(world)), stats))
}

/// Renders `world` in passes as `control` says ([`accumulation`]): the samples of its range,
/// from its `resume` state if any, calling its hooks between passes. Returns the film state
/// (complete unless a [`Stop`] says why not), the stats of the samples summed, and the passes.
///
/// # Errors
/// As [`render`], and [`RenderError::Resume`] for a `resume` state of another range or
/// integrator.
pub fn render_passes(
    world: &World,
    threads: usize,
    control: &mut Control<'_>,
) -> Result<(FilmState, RenderStats, PassCount), RenderError> {
    let s = &world.scene.settings;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .start_handler(|_| crate::accel::backend::prepare_thread())
        .build()
        .map_err(|e| RenderError::Threads {
            threads,
            message: e.to_string(),
        })?;
    let range = control.samples.clone().unwrap_or(0..s.spp);
    let sppm = s.integrator == IntegratorKind::Sppm;
    let fresh = FilmState::new(
        (s.width, s.height),
        s.aovs,
        s.spp,
        range.clone(),
        sppm.then(|| sppm::initial_radius(world)),
    );
    let mut state = match control.resume.take() {
        Some(r) => {
            let same = (r.width, r.height, r.aovs, r.spp, &r.range)
                == (
                    fresh.width,
                    fresh.height,
                    fresh.aovs,
                    fresh.spp,
                    &fresh.range,
                )
                && matches!(
                    (&r.sums, &fresh.sums),
                    (Sums::Tiles(_), Sums::Tiles(_)) | (Sums::Sppm(_), Sums::Sppm(_))
                );
            if !same {
                return Err(RenderError::Resume);
            }
            r
        }
        None => fresh,
    };
    let start = Instant::now();
    let photons = sppm::photons(world);
    let on_tile = control.on_tile;
    let mut profile = wavefront::Profile::default();
    // The passes run on `pool`; the hooks between them on this thread.
    let count = if sppm {
        let mut run = sppm::Run::new(world);
        run_passes(&mut state, control, photons, |state, samples| {
            pool.install(|| run.iterations(state, samples, on_tile))
        })
    } else {
        run_passes(&mut state, control, photons, |state, samples| {
            pool.install(|| path_pass(world, state, samples, on_tile, &mut profile))
        })
    }?;
    let (lost, lost_photons) = (state.lost(), state.lost_photons());
    let samples = state.camera_samples();
    // The photons of the iterations summed (none without lights: `sppm::Run` skips the pass).
    let photon_paths = if sppm && !world.scene.lights.is_empty() {
        photons * u64::from(state.samples())
    } else {
        0
    };
    lost.check(samples, "camera paths")?;
    lost_photons.check(photon_paths, "photon paths")?;
    let stats = RenderStats {
        time: start.elapsed(),
        samples,
        rays: state.rays,
        dropped: state.dropped,
        lost,
        photons: photon_paths,
        lost_photons,
        wavefront: s.integrator.is_wavefront().then_some(profile),
    };
    Ok((state, stats, count))
}

/// One pass of samples `samples` over every tile of `state` (`path`, `direct` and
/// `path-scalar`), adding the wavefront's counters to `profile`.
fn path_pass(
    world: &World,
    state: &mut FilmState,
    samples: Range<u32>,
    on_tile: &(dyn Fn(u64, u64) + Sync),
    profile: &mut wavefront::Profile,
) -> Result<(), RenderError> {
    let Sums::Tiles(tiles) = &mut state.sums else {
        unreachable!("a path render's state has tiles");
    };
    // Progress in tile-samples over the whole range, so that a bar does not restart per pass.
    let n = samples.len() as u64;
    let before = u64::from(samples.start - state.range.start) * tiles.len() as u64;
    let total = state.range.len() as u64 * tiles.len() as u64;
    let done = AtomicU64::new(before);
    let counts: Vec<TileCounts> = tiles
        .par_iter_mut()
        .map_init(wavefront::Workspace::default, |ws, tile| {
            let r = if world.scene.settings.integrator.is_wavefront() {
                wavefront::render_tile(world, ws, tile, samples.clone())
            } else {
                render_tile(world, tile, samples.clone())
            };
            on_tile(done.fetch_add(n, Ordering::Relaxed) + n, total);
            r
        })
        .collect::<Result<_, _>>()?;
    for n in counts {
        state.rays += n.rays;
        state.dropped += n.dropped;
        *profile += &n.profile;
    }
    Ok(())
}

/// The progress bar on stderr, for `len` steps (hidden when stderr is not a terminal).
pub fn progress_bar(len: u64) -> ProgressBar {
    ProgressBar::new(len).with_style(
        ProgressStyle::with_template(
            "{spinner} rendering [{bar:40}] {percent}% {elapsed}/{duration}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> "),
    )
}

/// What one tile counted in one pass.
#[derive(Debug, Clone, Default)]
struct TileCounts {
    rays: u64,
    dropped: u64,
    /// The wavefront's (zero for the scalar tile loop).
    profile: wavefront::Profile,
}

/// Camera sample `i` of pixel (`x`, `y`): its ray and the pixel sample's sampler, which has
/// drawn the film and lens positions (dimensions 0 and 1, [`radiance::CAMERA_DIMENSIONS`]; the
/// bounces take the rest). `pattern` is the pixel's [`Sampler::film_pattern`].
fn camera_sample(world: &World, pattern: &Pattern, x: u32, y: u32, i: u32) -> (Ray, Sampler) {
    let s = &world.scene.settings;
    let camera = &world.scene.camera;
    let size = Vec2::new(s.width as f32, s.height as f32);
    let mut sampler = Sampler::new(s.seed, x, y, i);
    let film = (Vec2::new(x as f32, y as f32) + sampler.film_2d(pattern)) / size;
    let lens = if camera.is_pinhole() {
        Vec2::splat(0.5)
    } else {
        sampler.next_2d()
    };
    (camera.ray_lens(film, lens), sampler)
}

/// Adds sample `i` of the pixel at (`row`, `col`) of `tile`, radiance `r` along camera ray
/// `ray`, to the tile's sums and `counts`.
fn add_sample(
    world: &World,
    tile: &mut TileSums,
    (row, col): (usize, usize),
    i: u32,
    ray: &Ray,
    r: radiance::Radiance,
    counts: &mut TileCounts,
) {
    let at = row * tile.size.x as usize + col;
    // A NaN or infinite sample would poison the pixel: drop it (counted as black).
    if r.l.is_finite() {
        tile.l[at] += r.l.as_dvec3();
    } else {
        counts.dropped += 1;
    }
    if let Some(a) = tile.aov.get_mut(at) {
        a.albedo += r.albedo;
        a.normal += r.normal;
        if let Some(t) = r.t {
            a.depth += t * ray.dir.dot(world.scene.camera.forward());
            a.hits += 1;
        }
    }
    counts.rays += r.rays;
    if let Some(loss) = r.lost {
        tile.lost += 1;
        let key = (row as u32, i, col as u32);
        if tile.first.as_ref().is_none_or(|(first, _)| key < *first) {
            tile.first = Some((key, loss.to_string()));
        }
    }
}

/// Adds samples `samples` of every pixel of `tile` to its sums; returns the rays traced and
/// the samples dropped (and counts the lost paths in the tile).
///
/// Row by row and sample by sample: the camera rays of sample `i` of a tile row are traced
/// together as packets ([`Accel::intersect_packet`]) when they all start outside every medium
/// (a pinhole outside the media, or no media): a medium a packet's ray meets carries it on from
/// its hit. Each pixel still sums its own samples in order, so the image is the one of tracing
/// each camera ray alone, in one pass or many.
fn render_tile(
    world: &World,
    tile: &mut TileSums,
    samples: Range<u32>,
) -> Result<TileCounts, TransportError> {
    let s = &world.scene.settings;
    let (origin, w, h) = (tile.origin, tile.size.x, tile.size.y);
    let mut counts = TileCounts::default();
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
        patterns.clear();
        patterns
            .extend((origin.x..origin.x + w).map(|x| Sampler::film_pattern(s.seed, x, y, s.spp)));
        for i in samples.clone() {
            rays.clear();
            samplers.clear();
            for (x, pattern) in (origin.x..origin.x + w).zip(&patterns) {
                let (ray, sampler) = camera_sample(world, pattern, x, y, i);
                rays.push(ray);
                samplers.push(sampler);
            }
            if packets {
                world
                    .accel
                    .intersect_packet(&rays, &mut hits, Coherence::Coherent)?;
            }
            for (k, (&ray, sampler)) in rays.iter().zip(&mut samplers).enumerate() {
                let (kind, depth) = (s.integrator.estimator(), s.max_depth);
                let r = if packets {
                    radiance::li_hit(world, kind, depth, ray, hits[k], sampler)?
                } else {
                    radiance::li(world, kind, depth, ray, sampler)?
                };
                add_sample(world, tile, (row, k), i, &ray, r, &mut counts);
            }
        }
    }
    Ok(counts)
}
