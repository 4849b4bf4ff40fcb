//! `metarender render SCENE [-o OUT.exr]`.

use std::path::PathBuf;

use anyhow::{Context, Result};

use crate::accel::AccelKind;
use crate::scene::{IntegratorKind, Purpose};
use crate::world::World;

/// A checked `render` command line.
#[derive(Debug, Clone)]
pub struct RenderConfig {
    /// The scene file.
    pub scene: PathBuf,
    /// The EXR to write; the PNG preview goes beside it.
    pub output: PathBuf,
    /// Overrides `render.spp`.
    pub spp: Option<u32>,
    /// Overrides `render.threads` (0 = one per core).
    pub threads: Option<usize>,
    /// Overrides `render.integrator`.
    pub integrator: Option<IntegratorKind>,
    /// Overrides `render.max_depth`.
    pub max_depth: Option<u32>,
    /// Overrides `render.accel`.
    pub accel: Option<AccelKind>,
}

/// Loads, renders and writes the image, then prints a summary on stderr.
///
/// # Errors
/// Any load, render or write error, with its cause.
pub fn render(cfg: &RenderConfig) -> Result<()> {
    let mut scene = crate::scene::load(&cfg.scene, Purpose::Render)?;
    let s = &mut scene.settings;
    if let Some(spp) = cfg.spp {
        anyhow::ensure!(spp > 0, "--spp must be positive");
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
    let threads = cfg.threads.unwrap_or(s.threads);
    let world = World::build(scene).with_context(|| format!("{}", cfg.scene.display()))?;
    let (film, stats) = crate::integrator::render(&world, threads)
        .with_context(|| format!("{}: rendering failed", cfg.scene.display()))?;
    let s = &world.scene.settings;
    let png = cfg.output.with_extension("png");
    film.write_exr(&cfg.output)?;
    film.write_png(&png, s.tonemap, s.exposure)?;
    let secs = stats.time.as_secs_f64().max(1e-9);
    let g = &world.scene.geometry;
    eprintln!(
        "{} triangles ({} unique), {} BVH built in {:.3} s; {}x{} at {} spp, {:?} integrator, \
         max depth {}, rendered in {:.3} s ({:.3} Msamples/s, {:.3} Mrays/s); wrote {} and {}",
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
        cfg.output.display(),
        png.display()
    );
    Ok(())
}
