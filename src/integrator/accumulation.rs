//! The film's running state between passes ([`FilmState`]) and the loop that renders a frame
//! in passes ([`run_passes`]).
//!
//! A pass renders samples `[a, b)` of every pixel and adds them to the pixel's running sums, in
//! sample order. A pixel's sums after passes `[0, a)` and `[a, b)` are therefore the sums of
//! one pass `[0, b)` bit for bit, whatever the passes' sizes: which is what lets a checkpoint
//! (the state after some passes, [`super::checkpoint`]) resume to the bytes of an uninterrupted
//! render, and lets the pass size follow the clock.
//!
//! The pass size: one sample first, then as many as should take [`PASS_TARGET`] at the rate of
//! the last pass (at most twice the last), unless `--pass-spp` fixes it. `sppm` passes count
//! iterations the same way.

use std::ops::Range;
use std::time::{Duration, Instant};

use glam::{DVec3, UVec2, Vec3};

use super::{LostPaths, TILE};
use crate::render::film::{Aovs, Film};

/// How long a pass should take when its size follows the clock: long enough that the
/// per-pass costs (a checkpoint check, the live view's image) are small, short enough that
/// SIGTERM is answered within seconds (Slurm's `--signal=TERM@120` leaves two minutes).
pub const PASS_TARGET: Duration = Duration::from_secs(2);

/// What one pixel keeps across iterations ([HJ09]'s per-hit-point statistics): what a
/// checkpoint of an `sppm` render holds.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PixelState {
    /// Gather radius.
    pub r: f32,
    /// Accumulated photon count N.
    pub n: f64,
    /// Accumulated flux τ.
    pub tau: DVec3,
    /// Sum of the emission the camera paths saw.
    pub le: DVec3,
    /// AOV sums of the first hits (`hits` counts them).
    pub aov: AovSums,
}

/// The AOV sums of one pixel (`path`), kept only when the scene asks for an AOV.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct AovSums {
    /// Sum of the first hits' albedos.
    pub albedo: Vec3,
    /// Sum of their shading normals.
    pub normal: Vec3,
    /// Sum of their depths along the view axis.
    pub depth: f32,
    /// Samples whose camera ray hit something (for the mean depth).
    pub hits: u32,
}

/// The first lost path of a tile, with its place in the tile's order (row, sample, column):
/// the order of a tile rendered in one pass, so the first loss does not depend on the passes.
pub type FirstLoss = ((u32, u32, u32), String);

/// One tile's running sums (`path`), its pixels row-major within the tile.
#[derive(Debug, Clone, PartialEq)]
pub struct TileSums {
    /// The tile's top-left pixel.
    pub origin: UVec2,
    /// Its width and height (smaller at the image's right and bottom edges).
    pub size: UVec2,
    /// Radiance sums, in f64: finite f32 samples near f32::MAX would overflow an f32 sum.
    pub l: Vec<DVec3>,
    /// AOV sums (empty when the scene asks for none).
    pub aov: Vec<AovSums>,
    /// Camera paths lost in this tile.
    pub lost: u64,
    /// The first of them.
    pub first: Option<FirstLoss>,
}

/// The running sums of an `sppm` render: each pixel's statistics, and the paths lost.
#[derive(Debug, Clone, PartialEq)]
pub struct SppmSums {
    /// Each pixel's statistics, row-major.
    pub pixels: Vec<PixelState>,
    /// Camera paths lost, over the iterations summed.
    pub lost: LostPaths,
    /// Photon paths lost, over the iterations summed.
    pub lost_photons: LostPaths,
}

/// The per-pixel sums of either integrator.
#[derive(Debug, Clone, PartialEq)]
pub enum Sums {
    /// `path` and `direct`: the image's tiles, in row-major tile order.
    Tiles(Vec<TileSums>),
    /// `sppm`: each pixel's statistics and the paths lost.
    Sppm(SppmSums),
}

/// The film's running state: what a render has summed so far, enough to go on from there
/// (a checkpoint) or to combine with the states of other sample ranges (`metarender merge`).
#[derive(Debug, Clone, PartialEq)]
pub struct FilmState {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// The extra channels summed.
    pub aovs: Aovs,
    /// The frame's samples per pixel (the film patterns' count, and `sppm`'s normalisation).
    pub spp: u32,
    /// The samples this state is to sum: all of `0..spp`, or a share (`--passes I/N`).
    pub range: Range<u32>,
    /// The samples summed so far: `range.start..next`.
    pub next: u32,
    /// The sums.
    pub sums: Sums,
    /// Rays traced.
    pub rays: u64,
    /// Samples dropped as non-finite.
    pub dropped: u64,
}

impl FilmState {
    /// The bytes per pixel of the running sums a render of this kind keeps in memory (`sppm`:
    /// [`PixelState`]; else the radiance sum, and [`AovSums`] when an AOV is asked for): what
    /// the memory estimate adds to the image's buffers (`crate::budget`).
    pub fn bytes_per_pixel(aovs: Aovs, sppm: bool) -> u64 {
        let any_aov = aovs.albedo || aovs.normal || aovs.depth;
        let size = if sppm {
            std::mem::size_of::<PixelState>()
        } else {
            std::mem::size_of::<DVec3>() + usize::from(any_aov) * std::mem::size_of::<AovSums>()
        };
        size as u64
    }

    /// The empty state of samples `range` of a `width` × `height` frame at `spp`, for `path`
    /// tiles (`sppm = None`) or for `sppm` pixels starting at radius `r0`.
    pub fn new(
        (width, height): (u32, u32),
        aovs: Aovs,
        spp: u32,
        range: Range<u32>,
        sppm_r0: Option<f32>,
    ) -> FilmState {
        let any_aov = aovs.albedo || aovs.normal || aovs.depth;
        let sums = match sppm_r0 {
            Some(r) => Sums::Sppm(SppmSums {
                pixels: vec![
                    PixelState {
                        r,
                        ..PixelState::default()
                    };
                    width as usize * height as usize
                ],
                lost: LostPaths::default(),
                lost_photons: LostPaths::default(),
            }),
            None => Sums::Tiles(
                tile_origins(width, height)
                    .map(|origin| {
                        let size =
                            UVec2::new(TILE.min(width - origin.x), TILE.min(height - origin.y));
                        let n = (size.x * size.y) as usize;
                        TileSums {
                            origin,
                            size,
                            l: vec![DVec3::ZERO; n],
                            aov: if any_aov {
                                vec![AovSums::default(); n]
                            } else {
                                Vec::new()
                            },
                            lost: 0,
                            first: None,
                        }
                    })
                    .collect(),
            ),
        };
        FilmState {
            width,
            height,
            aovs,
            spp,
            next: range.start,
            range,
            sums,
            rays: 0,
            dropped: 0,
        }
    }

    /// Samples per pixel summed so far.
    pub fn samples(&self) -> u32 {
        self.next - self.range.start
    }

    /// Whether every sample of the range is summed.
    pub fn is_complete(&self) -> bool {
        self.next == self.range.end
    }

    /// Camera samples summed so far over the whole image.
    pub fn camera_samples(&self) -> u64 {
        u64::from(self.width) * u64::from(self.height) * u64::from(self.samples())
    }

    /// The lost camera paths (tile order, then each tile's own order; `sppm`: iteration
    /// order, then pixel order).
    pub fn lost(&self) -> LostPaths {
        match &self.sums {
            Sums::Tiles(tiles) => {
                let mut lost = LostPaths::default();
                for t in tiles {
                    lost.merge(LostPaths {
                        paths: t.lost,
                        first: t.first.as_ref().map(|(_, f)| f.clone()),
                    });
                }
                lost
            }
            Sums::Sppm(s) => s.lost.clone(),
        }
    }

    /// The lost photon paths (`sppm`; none for `path`).
    pub fn lost_photons(&self) -> LostPaths {
        match &self.sums {
            Sums::Tiles(_) => LostPaths::default(),
            Sums::Sppm(s) => s.lost_photons.clone(),
        }
    }

    /// The image a stop now would give: each pixel's mean over the samples summed (for
    /// `sppm`, [HJ09]'s estimate after the iterations done). Once the state is complete, the
    /// image of an uninterrupted render, bit for bit.
    pub fn film(&self, sppm_photons: u64) -> Film {
        let mut film = Film::with_aovs(self.width, self.height, self.aovs);
        let n = self.samples().max(1);
        let mean_depth = |depth: f32, hits: u32| {
            if hits > 0 { depth / hits as f32 } else { 0.0 }
        };
        let mut put = |k: usize, l: Vec3, a: Option<(Vec3, Vec3, f32)>| {
            film.pixels[k] = l;
            let Some((albedo, normal, depth)) = a else {
                return;
            };
            if let Some(v) = &mut film.albedo {
                v[k] = albedo;
            }
            if let Some(v) = &mut film.normal {
                v[k] = normal;
            }
            if let Some(v) = &mut film.depth {
                v[k] = depth;
            }
        };
        match &self.sums {
            Sums::Tiles(tiles) => {
                for t in tiles {
                    for (i, l) in t.l.iter().enumerate() {
                        let (x, y) = (
                            t.origin.x + i as u32 % t.size.x,
                            t.origin.y + i as u32 / t.size.x,
                        );
                        let k = (y * self.width + x) as usize;
                        let a = t.aov.get(i).map(|a| {
                            (
                                a.albedo / n as f32,
                                a.normal.normalize_or_zero(),
                                mean_depth(a.depth, a.hits),
                            )
                        });
                        // The mean of finite f32 values is a finite f32.
                        put(k, (*l / f64::from(n)).as_vec3(), a);
                    }
                }
            }
            Sums::Sppm(SppmSums { pixels, .. }) => {
                let k = f64::from(n);
                let total = k * sppm_photons as f64;
                for (i, px) in pixels.iter().enumerate() {
                    let r2 = f64::from(px.r) * f64::from(px.r);
                    let l = px.le / k + px.tau / (total * std::f64::consts::PI * r2);
                    let a = (
                        px.aov.albedo / k as f32,
                        px.aov.normal.normalize_or_zero(),
                        mean_depth(px.aov.depth, px.aov.hits),
                    );
                    put(i, l.as_vec3(), Some(a));
                }
            }
        }
        film
    }

    /// Adds `later`, the state of the samples that follow this one's (`metarender merge`):
    /// each pixel's sums are added, so the result equals one render of both ranges up to the
    /// rounding of that one addition per sum (the order of the terms differs).
    ///
    /// # Errors
    /// A message when the two are not of the same frame, or `later` does not start where
    /// this one ends, or either is incomplete.
    pub fn append(&mut self, later: &FilmState) -> Result<(), String> {
        if (self.width, self.height, self.aovs, self.spp)
            != (later.width, later.height, later.aovs, later.spp)
        {
            return Err("not of the same frame (size, AOVs or spp differ)".into());
        }
        if !self.is_complete() || !later.is_complete() {
            return Err("a share is unfinished (resume it first)".into());
        }
        let (a, b) = (&self.range, &later.range);
        if b.start != a.end {
            return Err(if b.start < a.end {
                format!(
                    "samples {}..{} overlap samples {}..{}",
                    b.start, b.end, a.start, a.end
                )
            } else {
                format!("samples {}..{} are missing", a.end, b.start)
            });
        }
        let Sums::Tiles(tiles) = &mut self.sums else {
            return Err("sppm renders cannot be merged".into());
        };
        let Sums::Tiles(more) = &later.sums else {
            return Err("sppm renders cannot be merged".into());
        };
        for (t, u) in tiles.iter_mut().zip(more) {
            for (l, m) in t.l.iter_mut().zip(&u.l) {
                *l += *m;
            }
            for (a, b) in t.aov.iter_mut().zip(&u.aov) {
                a.albedo += b.albedo;
                a.normal += b.normal;
                a.depth += b.depth;
                a.hits += b.hits;
            }
            t.lost += u.lost;
            if t.first.is_none() {
                t.first.clone_from(&u.first);
            }
        }
        self.range.end = b.end;
        self.next = b.end;
        self.rays += later.rays;
        self.dropped += later.dropped;
        Ok(())
    }
}

/// The top-left pixels of the tiles of a `width` × `height` image, in row-major tile order.
pub fn tile_origins(width: u32, height: u32) -> impl Iterator<Item = UVec2> {
    (0..height.div_ceil(TILE))
        .flat_map(move |ty| (0..width.div_ceil(TILE)).map(move |tx| UVec2::new(tx, ty) * TILE))
}

/// Why a render stopped before the end of its range.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stop {
    /// The next pass would not have fit in `--time-limit`.
    TimeLimit,
    /// The caller's `between` asked (a signal).
    Asked,
}

/// How a render in passes is run: where it starts, how it sizes its passes, what it does
/// between them.
pub struct Control<'a> {
    /// Called after each tile (each iteration for `sppm`) with (done, total) of the pass.
    pub on_tile: &'a (dyn Fn(u64, u64) + Sync),
    /// Called after each pass with the image a stop now would give (the live view).
    pub on_pass: Option<&'a dyn Fn(&Film)>,
    /// The samples to render [default: all of `0..spp`].
    pub samples: Option<Range<u32>>,
    /// Samples per pass [default: by the clock, [`PASS_TARGET`]].
    pub pass_spp: Option<u32>,
    /// Render only the passes that fit in this time (at least one).
    pub time_limit: Option<Duration>,
    /// The state to go on from (a checkpoint of the same range).
    pub resume: Option<FilmState>,
    /// Called after each pass with the state: `true` stops the render there.
    pub between: Option<&'a mut dyn FnMut(&FilmState) -> bool>,
}

impl Control<'_> {
    /// A render of every sample in passes by the clock, with `on_tile` as progress.
    pub fn all(on_tile: &(dyn Fn(u64, u64) + Sync)) -> Control<'_> {
        Control {
            on_tile,
            on_pass: None,
            samples: None,
            pass_spp: None,
            time_limit: None,
            resume: None,
            between: None,
        }
    }
}

/// What [`run_passes`] did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PassCount {
    /// Passes rendered in this run.
    pub passes: u32,
    /// Samples per pixel the state held when this run started.
    pub resumed_at: u32,
    /// Why the range was not finished, if it was not.
    pub stop: Option<Stop>,
}

/// Renders `state` to the end of its range in passes, `pass(state, samples)` adding samples
/// to every pixel, with `control`'s pass size, time limit and hooks; `photons` is `sppm`'s
/// photons per iteration (for the live view's image).
///
/// # Errors
/// The first error of `pass`.
pub(super) fn run_passes<E>(
    state: &mut FilmState,
    control: &mut Control<'_>,
    photons: u64,
    mut pass: impl FnMut(&mut FilmState, Range<u32>) -> Result<(), E>,
) -> Result<PassCount, E> {
    let start = Instant::now();
    let resumed_at = state.samples();
    let mut count = PassCount {
        passes: 0,
        resumed_at,
        stop: None,
    };
    let mut size = 1u32;
    while !state.is_complete() {
        let left = state.range.end - state.next;
        let mut n = control.pass_spp.unwrap_or(size).min(left);
        if let (Some(limit), true) = (control.time_limit, count.passes > 0) {
            // The rate of this run's passes so far.
            let elapsed = start.elapsed();
            let per_sample = elapsed.as_secs_f64() / f64::from(state.samples() - resumed_at);
            let fit = ((limit.as_secs_f64() - elapsed.as_secs_f64()) / per_sample).floor();
            if control.pass_spp.is_none() {
                n = n.min(fit.max(0.0) as u32);
            }
            if f64::from(n) > fit || n == 0 {
                count.stop = Some(Stop::TimeLimit);
                break;
            }
        }
        let t = Instant::now();
        pass(state, state.next..state.next + n)?;
        state.next += n;
        count.passes += 1;
        // The next size: PASS_TARGET at this pass's rate, at most double.
        let rate = f64::from(n) / t.elapsed().as_secs_f64().max(1e-6);
        size = ((rate * PASS_TARGET.as_secs_f64()) as u32).clamp(1, n.saturating_mul(2));
        if let Some(show) = control.on_pass {
            show(&state.film(photons));
        }
        let asked = control.between.as_mut().is_some_and(|b| b(state));
        if asked && !state.is_complete() {
            count.stop = Some(Stop::Asked);
            break;
        }
    }
    Ok(count)
}
