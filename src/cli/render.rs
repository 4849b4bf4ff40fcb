//! `metarender render SCENE [-o OUT.exr]`, in passes that can be checkpointed, resumed,
//! limited in time, or split over nodes (`--passes I/N`, combined by `metarender merge`).

use std::cell::RefCell;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{Context, Result};

use crate::accel::AccelKind;
use crate::batch::resume::Stamp;
use crate::batch::shard::Shard;
use crate::budget;
use crate::integrator::accumulation::{Control, FilmState, PassCount, Stop};
use crate::integrator::checkpoint::{self, Origin};
use crate::render::denoise::{self, DenoiseError};
use crate::render::film::{Film, ToneMap};
use crate::render::tev::LiveView;
use crate::scene::cache::MeshCache;
use crate::scene::overrides::Override;
use crate::scene::{IntegratorKind, Purpose};
use crate::util::hash::FileDigests;
use crate::util::output::OutputPair;
use crate::util::stdio::note;
use crate::world::World;

/// A checked `render` command line.
#[derive(Debug, Clone)]
pub struct RenderConfig {
    /// The scene file.
    pub scene: PathBuf,
    /// The EXR to write (ending in `.exr`); the PNG preview goes beside it.
    pub output: PathBuf,
    /// Overrides `render.spp` (at least 1).
    pub spp: Option<u32>,
    /// Overrides `render.threads` (0 = one per core).
    pub threads: Option<usize>,
    /// Overrides `render.integrator`.
    pub integrator: Option<IntegratorKind>,
    /// Overrides `render.max_depth` (at most [`crate::scene::settings::MAX_DEPTH`]).
    pub max_depth: Option<u32>,
    /// Overrides `render.accel`.
    pub accel: Option<AccelKind>,
    /// `--set KEY=VALUE` overrides, applied before the options above.
    pub overrides: Vec<Override>,
    /// Print the `--stats` line (memory per unique triangle, times) after the summary, and the
    /// wavefront's stages and packets after a `path` render.
    pub stats: bool,
    /// Overrides `render.checkpoint`: how often to write the checkpoint.
    pub checkpoint: Option<Duration>,
    /// Continue from the checkpoint beside the output, if there is one.
    pub resume: bool,
    /// Render only share I of N of the samples, written as a film state (`OUT.exr.share-I-of-N`).
    pub passes: Option<Shard>,
    /// Render only the passes that fit in this time.
    pub time_limit: Option<Duration>,
    /// Samples per pass [default: by the clock].
    pub pass_spp: Option<u32>,
    /// Also write a denoised layer and PNG (`crate::render::denoise`).
    pub denoise: bool,
    /// `--display HOST:PORT`: a tev viewer to show the image in.
    pub display: Option<String>,
}

/// The exit status of a render that a signal stopped after it wrote its checkpoint: EX_TEMPFAIL
/// of sysexits.h ("try again later"), what a requeueing Slurm script tests for (docs/batch.md).
pub const EXIT_CHECKPOINTED: u8 = 75;

/// A render stopped by a signal once its checkpoint was written (exit status
/// [`EXIT_CHECKPOINTED`]).
#[derive(Debug, thiserror::Error)]
#[error(
    "interrupted by {signal}: {path} holds {samples} of the {spp} samples per pixel; the same \
     command with --resume goes on from there"
)]
pub struct Checkpointed {
    /// The signal's name.
    pub signal: &'static str,
    /// The checkpoint.
    pub path: String,
    /// Samples per pixel it holds.
    pub samples: u32,
    /// Of how many.
    pub spp: u32,
}

/// The checkpoint of the film state file or EXR `out`: `out.checkpoint`.
pub fn checkpoint_path(out: &Path) -> PathBuf {
    let mut p = out.as_os_str().to_owned();
    p.push(".checkpoint");
    PathBuf::from(p)
}

/// The film state file of share `share` of the frame `exr`: `exr.share-I-of-N`.
pub fn share_path(exr: &Path, share: Shard) -> PathBuf {
    let mut p = exr.as_os_str().to_owned();
    p.push(format!(".share-{}-of-{}", share.index, share.count));
    PathBuf::from(p)
}

/// Samples `[spp·I/N, spp·(I+1)/N)`: share I of N, disjoint and together all of `0..spp`.
pub fn share_range(spp: u32, share: Shard) -> std::ops::Range<u32> {
    let at = |i: usize| (u64::from(spp) * i as u64 / share.count as u64) as u32;
    at(share.index)..at(share.index + 1)
}

impl RenderConfig {
    /// The overrides: `--set`, then the options that name a scene setting (as
    /// `render.spp` and so on, so they are checked, and hashed, like the file's values).
    fn all_overrides(&self) -> Vec<Override> {
        let mut all = self.overrides.clone();
        let mut add = |key: &str, flag: &str, value: toml::Value| {
            let origin = format!("--{flag} {value}");
            // Keys written here are dotted keys with no empty part.
            all.extend(Override::new(key, &value, origin));
        };
        if let Some(n) = self.spp {
            add("render.spp", "spp", n.into());
        }
        if let Some(k) = self.integrator {
            add("render.integrator", "integrator", k.as_str().into());
        }
        if let Some(d) = self.max_depth {
            add("render.max_depth", "max-depth", d.into());
        }
        if let Some(a) = self.accel {
            add("render.accel", "accel", a.as_str().into());
        }
        all
    }
}

/// Checks the output, loads the scene, checks its limits, renders, commits the EXR and PNG as
/// one pair (or, with `--passes`, writes the share's film state), then prints a summary on
/// stderr.
///
/// SIGINT and SIGTERM remove the temporary files and exit with 130 or 143 (see
/// [`crate::util::output`]); the previous pair is left as it was. When checkpoints are on, the
/// first one instead ends the pass under way, writes the checkpoint and exits with
/// [`EXIT_CHECKPOINTED`].
///
/// # Errors
/// A bad output path (checked before loading), any load error, a render that does not fit in
/// memory, a checkpoint that cannot be resumed, a render or write error, with its cause.
pub fn render(cfg: &RenderConfig) -> Result<()> {
    // First, so that no temporary file (not even the writability probe) can outlive a signal.
    crate::util::output::install_signal_cleanup().map_err(anyhow::Error::msg)?;
    anyhow::ensure!(
        !cfg.denoise || denoise::AVAILABLE,
        DenoiseError::Unavailable
    );
    let mut pair = OutputPair::new(&cfg.output)?;
    if cfg.denoise {
        pair = pair.with_denoised()?;
    }
    pair.check_inputs([cfg.scene.as_path()])?;
    let started = Instant::now();
    let (mut scene, source) = crate::scene::load_with(
        &cfg.scene,
        Purpose::Render,
        &cfg.all_overrides(),
        &mut MeshCache::default(),
    )?;
    scene.print_warnings();
    // The denoiser's guides.
    scene.settings.aovs.albedo |= cfg.denoise;
    scene.settings.aovs.normal |= cfg.denoise;
    let loaded = started.elapsed();
    pair.check_inputs(scene.inputs.iter().map(PathBuf::as_path))?;
    if cfg.passes.is_some() && scene.settings.integrator == IntegratorKind::Sppm {
        anyhow::bail!(
            "{}: --passes cannot split an sppm render: each iteration shrinks the gather radii \
             by the photons of all the iterations before it, so no iteration can be rendered \
             without them (render it on one node, with --checkpoint to survive time limits)",
            cfg.scene.display()
        );
    }
    // What this run writes: the pair, or the share's film state; its checkpoint beside it.
    let share = cfg.passes.map(|p| share_path(&cfg.output, p));
    let target = share.clone().unwrap_or_else(|| cfg.output.clone());
    let ckpt = checkpoint_path(&target);
    let inputs: Vec<&Path> = std::iter::once(cfg.scene.as_path())
        .chain(scene.inputs.iter().map(PathBuf::as_path))
        .collect();
    crate::util::output::refuse_inputs(&[&ckpt, &target], "-o", inputs.iter().copied())?;
    let (threads, warning) = budget::threads(cfg.threads.unwrap_or(scene.settings.threads));
    if let Some(w) = warning {
        note(&w);
    }
    budget::check_memory(&scene, &cfg.scene, threads)?;
    scene.prepare_for_rendering();
    let world = World::build(scene).with_context(|| format!("{}", cfg.scene.display()))?;
    let s = &world.scene.settings;
    let hash = source.hash();
    let mut digests = FileDigests::default();
    let origin = Origin {
        stamp: Stamp {
            png: String::new(),
            ..Stamp::new(&hash, &cfg.scene, &world.scene.inputs, b"", &mut digests)
        },
        tonemap: s.tonemap,
        exposure: s.exposure,
        photons: if s.integrator == IntegratorKind::Sppm {
            crate::integrator::sppm::photons(&world)
        } else {
            0
        },
    };
    let resume = resume_from(&ckpt, cfg.resume, &origin)?;
    let interval = cfg.checkpoint.or(s.checkpoint);
    if interval.is_some() {
        crate::util::output::defer_interrupts();
    }
    let (state, stats, count) =
        render_with_checkpoints(cfg, &world, threads, resume, interval, (&ckpt, &origin))?;
    let samples = state.samples();
    match (&share, count.stop) {
        (_, Some(Stop::Asked)) => {
            let signal = crate::util::output::interrupted().unwrap_or(0);
            return Err(Checkpointed {
                signal: crate::util::output::signal_name(signal),
                path: ckpt.display().to_string(),
                samples,
                spp: state.range.len() as u32,
            }
            .into());
        }
        (Some(share), _) => {
            checkpoint::save(share, &origin, &state)?;
        }
        (None, _) => {
            let mut film = state.film(origin.photons);
            if cfg.denoise {
                film.denoised = Some(denoise::denoise(&film)?);
            }
            commit(&pair, &film, &world, (&cfg.scene, &hash), &mut digests)?;
        }
    }
    // A finished range needs its checkpoint no more; a time-limited one keeps it to go on.
    if count.stop == Some(Stop::TimeLimit) && interval.is_some() {
        checkpoint::save(&ckpt, &origin, &state)?;
    } else if state.is_complete() && ckpt.exists() {
        std::fs::remove_file(&ckpt)
            .with_context(|| format!("{}: cannot remove", ckpt.display()))?;
    }
    let secs = stats.time.as_secs_f64().max(1e-9);
    let run_samples =
        u64::from(s.width) * u64::from(s.height) * u64::from(samples - count.resumed_at);
    let dropped = match stats.dropped {
        0 => String::new(),
        n => format!("; dropped {n} non-finite samples (counted as black)"),
    };
    let lost = stats
        .lost_summary()
        .map_or(String::new(), |l| format!("; {l}"));
    let passes = passes_summary(&state, &count, cfg.time_limit);
    let wrote = match &share {
        Some(p) => format!(
            "wrote share {} (samples {}..{}) to {}",
            cfg.passes.unwrap_or(Shard::ALL),
            state.range.start,
            state.range.end,
            p.display()
        ),
        None => format!(
            "wrote {} and {}{}",
            pair.exr().display(),
            pair.png().display(),
            pair.denoised()
                .map_or(String::new(), |d| format!(" (denoised: {})", d.display()))
        ),
    };
    let g = &world.scene.geometry;
    note(&format!(
        "{} triangles ({} unique, {} surfaces), {} BVH built in {:.3} s; {}x{} at {} spp, {:?} integrator, \
         max depth {}, rendered in {:.3} s ({:.3} Msamples/s, {:.3} Mrays/s){passes}; {wrote}{dropped}{lost}",
        g.triangles(),
        g.unique_triangles(),
        g.surfaces.len(),
        world.accel.kind(),
        world.accel.build_stats().time.as_secs_f64(),
        s.width,
        s.height,
        s.spp,
        s.integrator,
        s.max_depth,
        secs,
        run_samples as f64 / secs / 1e6,
        stats.rays as f64 / secs / 1e6,
    ));
    if cfg.stats {
        note(&super::stats::line(&world, loaded));
        if let Some(p) = &stats.wavefront {
            note(&super::stats::wavefront_line(p));
        }
    }
    Ok(())
}

/// The summary's words on passes: how many, from where, and what a time limit left out.
fn passes_summary(state: &FilmState, count: &PassCount, limit: Option<Duration>) -> String {
    let plural = |n: u32| if n == 1 { "" } else { "es" };
    let mut t = format!(" in {} pass{}", count.passes, plural(count.passes));
    if count.resumed_at > 0 {
        t += &format!(" resumed at {} spp", count.resumed_at);
    }
    if count.stop == Some(Stop::TimeLimit) {
        t += &format!(
            "; the time limit {} let {} pass{} fit: the image is the mean of {} of the {} \
             samples per pixel",
            humantime::format_duration(limit.unwrap_or_default()),
            count.passes,
            plural(count.passes),
            state.samples(),
            state.range.len()
        );
    }
    t
}

/// The checkpoint `ckpt` to resume from, if `resume` and there is one; refused when it was
/// made by another `origin` or cannot be read. Without `resume`, an existing checkpoint is
/// refused rather than overwritten (it may hold hours of work).
///
/// # Errors
/// The checkpoint's path and why it cannot be used.
fn resume_from(ckpt: &Path, resume: bool, origin: &Origin) -> Result<Option<FilmState>> {
    if !ckpt.exists() {
        return Ok(None);
    }
    if !resume {
        anyhow::bail!(
            "{}: a checkpoint of this render exists: add --resume to go on from it, or remove it \
             to start again",
            ckpt.display()
        );
    }
    let (made_by, state) = checkpoint::read(ckpt)?;
    if let Some(why) = made_by.differs(origin) {
        anyhow::bail!(
            "{}: cannot resume from this checkpoint: {why}; remove it to start again",
            ckpt.display()
        );
    }
    Ok(Some(state))
}

/// Renders `world` as `cfg` says, from `resume`, writing the checkpoint `ckpt` (made by
/// `origin`) every `interval` (checked between passes) and when a deferred signal comes.
///
/// # Errors
/// A render error, or a checkpoint that could not be written when a signal asked for it.
fn render_with_checkpoints(
    cfg: &RenderConfig,
    world: &World,
    threads: usize,
    resume: Option<FilmState>,
    interval: Option<Duration>,
    (ckpt, origin): (&Path, &Origin),
) -> Result<(FilmState, crate::integrator::RenderStats, PassCount)> {
    let s = &world.scene.settings;
    let last = RefCell::new(Instant::now());
    let failed = RefCell::new(None);
    let mut between = |state: &FilmState| {
        let Some(every) = interval else {
            return false;
        };
        let signal = crate::util::output::interrupted().is_some();
        if signal || (last.borrow().elapsed() >= every && !state.is_complete()) {
            match checkpoint::save(ckpt, origin, state) {
                Ok(()) => *last.borrow_mut() = Instant::now(),
                // A periodic checkpoint that fails (a full disk) leaves the previous one and
                // the render goes on; one asked for by a signal is the run's error.
                Err(e) if signal => *failed.borrow_mut() = Some(e),
                Err(e) => note(&format!("warning: {e}; the render goes on")),
            }
        }
        signal
    };
    let bar = crate::integrator::progress_bar(0);
    let on_tile = |done, total| {
        bar.set_length(total);
        bar.set_position(done);
    };
    // The live view: connected at the first pass (tev's image is made with the film's size and
    // channels), shown after every pass.
    let view: RefCell<Option<LiveView>> = RefCell::new(None);
    let show = |film: &Film| {
        if let Some(addr) = &cfg.display {
            let name = cfg.output.file_name().unwrap_or_default().to_string_lossy();
            view.borrow_mut()
                .get_or_insert_with(|| LiveView::connect(addr, &name, film))
                .show(film);
        }
    };
    let mut control = Control {
        on_tile: &on_tile,
        on_pass: cfg.display.as_ref().map(|_| &show as &dyn Fn(&Film)),
        samples: cfg.passes.map(|p| share_range(s.spp, p)),
        pass_spp: cfg.pass_spp,
        time_limit: cfg.time_limit,
        resume,
        between: Some(&mut between),
    };
    let result = crate::integrator::render_passes(world, threads, &mut control);
    bar.finish_and_clear();
    let out = result.with_context(|| format!("{}: rendering failed", cfg.scene.display()))?;
    if let Some(e) = failed.into_inner() {
        return Err(e.into());
    }
    Ok(out)
}

/// Commits `film` as `pair`, rendered from `scene`: both files record the settings hash
/// `hash`, and the EXR the [`Stamp`] that a resumed batch checks (`digests` hashes the inputs).
///
/// # Errors
/// As [`OutputPair::commit`].
pub(crate) fn commit(
    pair: &OutputPair,
    film: &Film,
    world: &World,
    (scene, hash): (&Path, &str),
    digests: &mut FileDigests,
) -> Result<(), crate::util::output::OutputError> {
    let s = &world.scene.settings;
    commit_stamped(pair, film, (s.tonemap, s.exposure), hash, |png| {
        Stamp::new(hash, scene, &world.scene.inputs, png, digests)
    })
}

/// Commits `film` as `pair` with the PNG's tone mapping and exposure, `hash` in the PNG and
/// `stamp(png)` in the EXR. Without a denoised layer, a `NAME.denoised.png` that a render
/// wrote is removed after the commit: it showed the image this pair replaces.
///
/// # Errors
/// As [`OutputPair::commit`].
pub(crate) fn commit_stamped(
    pair: &OutputPair,
    film: &Film,
    (tonemap, exposure): (ToneMap, f32),
    hash: &str,
    stamp: impl FnOnce(&[u8]) -> Stamp,
) -> Result<(), crate::util::output::OutputError> {
    // The PNG first, in memory: the EXR records its digest.
    let mut png = Vec::new();
    film.encode_png(&mut png, tonemap, exposure, hash)
        .map_err(|message| crate::util::output::OutputError {
            path: pair.png().to_owned(),
            message,
        })?;
    let stamp = stamp(&png);
    let stale_denoised = pair.exr().with_extension("denoised.png");
    pair.commit_with(
        |w| film.encode_exr(w, |pixels| stamp.text(pixels)),
        |w| w.write_all(&png).map_err(|e| e.to_string()),
        film.denoised.as_ref().map(|_| {
            |w: &mut std::io::BufWriter<&std::fs::File>| {
                film.encode_denoised_png(w, tonemap, exposure, hash)
            }
        }),
    )?;
    // A denoised PNG that an earlier `--denoise` render left beside this pair belongs to an
    // image that is gone: removed, so that no output pair is shown with a foreign preview.
    // Only a PNG that a render wrote (a file of another origin under that name is kept).
    if pair.denoised().is_none() && crate::render::film::is_rendered_png(&stale_denoised) {
        std::fs::remove_file(&stale_denoised).map_err(|e| crate::util::output::OutputError {
            path: stale_denoised,
            message: format!("cannot remove the stale denoised preview: {e}"),
        })?;
    }
    Ok(())
}
