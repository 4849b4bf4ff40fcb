//! `metarender render SCENE [-o OUT.exr]`.

use std::path::PathBuf;

use anyhow::{Context, Result};

use crate::accel::embree::Device;
use crate::render::integrator::IntegratorKind;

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
}

/// Loads, renders and writes the image, then prints a summary on stderr.
///
/// # Errors
/// Any load, render or write error, with its cause.
pub fn render(cfg: &RenderConfig) -> Result<()> {
    let device = Device::new().context("cannot start Embree")?;
    let mut world = crate::scene::load(&cfg.scene, &device)?;
    if let Some(spp) = cfg.spp {
        anyhow::ensure!(spp > 0, "--spp must be positive");
        world.settings.spp = spp;
    }
    if let Some(k) = cfg.integrator {
        world.settings.integrator = k;
    }
    if let Some(d) = cfg.max_depth {
        world.settings.max_depth = d;
    }
    let threads = cfg.threads.unwrap_or(world.settings.threads);
    let (film, stats) = crate::render::render(&world, threads)
        .with_context(|| format!("{}: rendering failed", cfg.scene.display()))?;
    let png = cfg.output.with_extension("png");
    film.write_exr(&cfg.output)?;
    film.write_png(&png, world.settings.tonemap, world.settings.exposure)?;
    let secs = stats.time.as_secs_f64().max(1e-9);
    let s = &world.settings;
    eprintln!(
        "{} triangles ({} unique), BVH built in {:.3} s; {}x{} at {} spp, {:?} integrator, \
         max depth {}, rendered in {:.3} s ({:.3} Msamples/s, {:.3} Mrays/s); wrote {} and {}",
        world.stats.triangles,
        world.stats.unique_triangles,
        world.stats.build_time.as_secs_f64(),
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
