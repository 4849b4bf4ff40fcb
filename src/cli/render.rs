//! `metarender render SCENE [-o OUT.exr]`.

use std::path::PathBuf;

use anyhow::{Context, Result};

use super::note;
use crate::accel::AccelKind;
use crate::limits;
use crate::output::OutputPair;
use crate::scene::{IntegratorKind, Purpose};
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
    /// Overrides `render.max_depth` (at most [`limits::MAX_DEPTH`]).
    pub max_depth: Option<u32>,
    /// Overrides `render.accel`.
    pub accel: Option<AccelKind>,
}

/// Checks the output, loads the scene, checks its limits, renders, commits the EXR and PNG as
/// one pair, then prints a summary on stderr.
///
/// SIGINT and SIGTERM remove the temporary files and exit with 130 or 143 (see
/// [`crate::output`]); the previous pair is left as it was.
///
/// # Errors
/// A bad output path (checked before loading), any load error, a render that does not fit in
/// memory, a render or write error, with its cause.
pub fn render(cfg: &RenderConfig) -> Result<()> {
    // First, so that no temporary file (not even the writability probe) can outlive a signal.
    crate::output::install_signal_cleanup().map_err(anyhow::Error::msg)?;
    let pair = OutputPair::new(&cfg.output)?;
    pair.check_inputs([cfg.scene.as_path()])?;
    let mut scene = crate::scene::load(&cfg.scene, Purpose::Render)?;
    pair.check_inputs(scene.inputs.iter().map(PathBuf::as_path))?;
    let s = &mut scene.settings;
    if let Some(spp) = cfg.spp {
        s.spp = spp;
    }
    if let Some(k) = cfg.integrator {
        s.integrator = k;
    }
    if let Some(d) = cfg.max_depth {
        s.max_depth = d;
    }
    if let Some(a) = cfg.accel {
        s.accel = a;
    }
    let (threads, warning) = limits::threads(cfg.threads.unwrap_or(s.threads));
    if let Some(w) = warning {
        note(&w);
    }
    limits::check_memory(&scene, &cfg.scene, threads)?;
    let pixel = scene.camera.pixel_angle(scene.settings.height);
    scene.media = crate::media_bridge::for_rendering(&scene.media, pixel);
    let world = World::build(scene).with_context(|| format!("{}", cfg.scene.display()))?;
    let (film, stats) = crate::integrator::render(&world, threads)
        .with_context(|| format!("{}: rendering failed", cfg.scene.display()))?;
    let s = &world.scene.settings;
    pair.commit(
        |w| film.encode_exr(w),
        |w| film.encode_png(w, s.tonemap, s.exposure),
    )?;
    let secs = stats.time.as_secs_f64().max(1e-9);
    let dropped = match stats.dropped {
        0 => String::new(),
        n => format!("; dropped {n} non-finite samples (counted as black)"),
    };
    let g = &world.scene.geometry;
    note(&format!(
        "{} triangles ({} unique), {} BVH built in {:.3} s; {}x{} at {} spp, {:?} integrator, \
         max depth {}, rendered in {:.3} s ({:.3} Msamples/s, {:.3} Mrays/s); wrote {} and {}{dropped}",
        g.triangles(),
        g.unique_triangles(),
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
    Ok(())
}
