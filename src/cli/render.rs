//! `metarender render SCENE [-o OUT.exr]`.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};

use crate::accel::AccelKind;
use crate::batch::resume::Stamp;
use crate::budget;
use crate::render::film::Film;
use crate::scene::cache::MeshCache;
use crate::scene::overrides::Override;
use crate::scene::{IntegratorKind, Purpose};
use crate::util::hash::FileDigests;
use crate::util::output::OutputPair;
use crate::util::stdio::note;
use crate::util::tev::LiveView;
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
    /// Print the `--stats` line (memory per unique triangle, times) after the summary.
    pub stats: bool,
    /// `--display HOST:PORT`: a tev viewer to show the image in.
    pub display: Option<String>,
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
/// one pair, then prints a summary on stderr.
///
/// SIGINT and SIGTERM remove the temporary files and exit with 130 or 143 (see
/// [`crate::util::output`]); the previous pair is left as it was.
///
/// # Errors
/// A bad output path (checked before loading), any load error, a render that does not fit in
/// memory, a render or write error, with its cause.
pub fn render(cfg: &RenderConfig) -> Result<()> {
    // First, so that no temporary file (not even the writability probe) can outlive a signal.
    crate::util::output::install_signal_cleanup().map_err(anyhow::Error::msg)?;
    let pair = OutputPair::new(&cfg.output)?;
    pair.check_inputs([cfg.scene.as_path()])?;
    let started = Instant::now();
    let (mut scene, source) = crate::scene::load_with(
        &cfg.scene,
        Purpose::Render,
        &cfg.all_overrides(),
        &mut MeshCache::default(),
    )?;
    scene.print_warnings();
    let loaded = started.elapsed();
    pair.check_inputs(scene.inputs.iter().map(PathBuf::as_path))?;
    let (threads, warning) = budget::threads(cfg.threads.unwrap_or(scene.settings.threads));
    if let Some(w) = warning {
        note(&w);
    }
    budget::check_memory(&scene, &cfg.scene, threads)?;
    scene.prepare_for_rendering();
    let world = World::build(scene).with_context(|| format!("{}", cfg.scene.display()))?;
    let (film, stats) = crate::integrator::render(&world, threads)
        .with_context(|| format!("{}: rendering failed", cfg.scene.display()))?;
    if let Some(addr) = &cfg.display {
        let name = pair.exr().file_name().unwrap_or_default().to_string_lossy();
        LiveView::connect(addr, &name, &film).show(&film);
    }
    commit(
        &pair,
        &film,
        &world,
        (&cfg.scene, &source.hash()),
        &mut FileDigests::default(),
    )?;
    let s = &world.scene.settings;
    let secs = stats.time.as_secs_f64().max(1e-9);
    let dropped = match stats.dropped {
        0 => String::new(),
        n => format!("; dropped {n} non-finite samples (counted as black)"),
    };
    let lost = match &stats.lost.first {
        None => String::new(),
        Some(first) => format!(
            "; lost {} of {} camera paths to rays that media could not carry (ended there, black \
             from there on), the first: {first}",
            stats.lost.paths, stats.samples
        ),
    };
    let g = &world.scene.geometry;
    note(&format!(
        "{} triangles ({} unique, {} surfaces), {} BVH built in {:.3} s; {}x{} at {} spp, {:?} integrator, \
         max depth {}, rendered in {:.3} s ({:.3} Msamples/s, {:.3} Mrays/s); wrote {} and {}{dropped}{lost}",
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
        stats.samples as f64 / secs / 1e6,
        stats.rays as f64 / secs / 1e6,
        pair.exr().display(),
        pair.png().display()
    ));
    if cfg.stats {
        note(&super::stats::line(&world, loaded));
    }
    Ok(())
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
    // The PNG first, in memory: the EXR records its digest.
    let mut png = Vec::new();
    film.encode_png(&mut png, s.tonemap, s.exposure, hash)
        .map_err(|message| crate::util::output::OutputError {
            path: pair.png().to_owned(),
            message,
        })?;
    let stamp = Stamp::new(hash, scene, &world.scene.inputs, &png, digests);
    pair.commit(
        |w| film.encode_exr(w, |pixels| stamp.text(pixels)),
        |w| w.write_all(&png).map_err(|e| e.to_string()),
    )
}
