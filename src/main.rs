//! The `metarender` command line: a thin layer over the library (ripgrep style).

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use glam::DVec3;
use metarender::accel::AccelKind;
use metarender::scene::IntegratorKind;

/// A renderer for optical metamaterials inside large ordinary scenes.
#[derive(Debug, Parser)]
#[command(version, about)]
struct Args {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Render a scene to an EXR file (and a PNG preview beside it).
    Render {
        /// The scene file (TOML).
        scene: PathBuf,
        /// The EXR file to write [default: the scene's name with .exr, in the current directory].
        #[arg(short, long)]
        output: Option<PathBuf>,
        /// Samples per pixel (overrides the scene's render.spp).
        #[arg(long)]
        spp: Option<u32>,
        /// Worker threads, 0 for one per core (overrides render.threads).
        #[arg(long)]
        threads: Option<usize>,
        /// Light transport: path or direct (overrides render.integrator).
        #[arg(long, value_enum)]
        integrator: Option<Integrator>,
        /// Longest path in bounces (overrides render.max_depth).
        #[arg(long)]
        max_depth: Option<u32>,
        /// The ray-tracing back-end (overrides render.accel).
        #[arg(long, value_parser = parse_accel)]
        accel: Option<AccelKind>,
    },
    /// Check a scene file and everything it refers to, without rendering.
    Validate {
        /// The scene file (TOML).
        scene: PathBuf,
        /// The ray-tracing back-end (overrides render.accel).
        #[arg(long, value_parser = parse_accel)]
        accel: Option<AccelKind>,
    },
    /// Trace one ray through the scene's media and print its path as JSON.
    Trace {
        /// The scene file (TOML).
        scene: PathBuf,
        /// Ray origin as X,Y,Z.
        #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true)]
        origin: DVec3,
        /// Ray direction as X,Y,Z (need not be unit length).
        #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true)]
        direction: DVec3,
        /// The ray-tracing back-end (overrides render.accel).
        #[arg(long, value_parser = parse_accel)]
        accel: Option<AccelKind>,
    },
    /// Measure the back-ends side by side: builds, memory, ray throughput, path samples/s.
    Bench {
        /// Scene files [default: the built-in suite; run from the repository root].
        scenes: Vec<PathBuf>,
        /// The back-ends to measure, comma-separated [default: all].
        #[arg(long, value_parser = parse_accel, value_delimiter = ',')]
        accel: Vec<AccelKind>,
        /// Write every measurement as JSON.
        #[arg(long)]
        json: Option<PathBuf>,
        /// Draw the scaling plot (throughput against triangles) as PNG.
        #[arg(long)]
        plot: Option<PathBuf>,
    },
}

/// The `--integrator` values.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
enum Integrator {
    /// Unidirectional path tracing with next-event estimation and MIS.
    Path,
    /// Direct lighting with shadow rays; specular chains followed (the paper's figures).
    Direct,
}

/// Parses a back-end name.
fn parse_accel(s: &str) -> Result<AccelKind, String> {
    s.parse()
}

/// Parses `X,Y,Z`.
fn parse_vec3(s: &str) -> Result<DVec3, String> {
    let parts: Vec<&str> = s.split(',').collect();
    let [x, y, z] = parts.as_slice() else {
        return Err(format!("expected X,Y,Z, got {s:?}"));
    };
    let num = |t: &str| t.trim().parse::<f64>().map_err(|e| format!("{t:?}: {e}"));
    let v = DVec3::new(num(x)?, num(y)?, num(z)?);
    if v.is_finite() {
        Ok(v)
    } else {
        Err(format!("{s:?} is not finite"))
    }
}

fn run(args: Args) -> anyhow::Result<()> {
    match args.command {
        Command::Render {
            scene,
            output,
            spp,
            threads,
            integrator,
            max_depth,
            accel,
        } => {
            let output = output.unwrap_or_else(|| {
                let stem = scene.file_stem().unwrap_or_default();
                PathBuf::from(stem).with_extension("exr")
            });
            metarender::cli::render(&metarender::cli::RenderConfig {
                scene,
                output,
                spp,
                threads,
                integrator: integrator.map(|i| match i {
                    Integrator::Path => IntegratorKind::Path,
                    Integrator::Direct => IntegratorKind::Direct,
                }),
                max_depth,
                accel,
            })
        }
        Command::Validate { scene, accel } => {
            metarender::cli::validate(&metarender::cli::ValidateConfig { scene, accel })
        }
        Command::Trace {
            scene,
            origin,
            direction,
            accel,
        } => {
            anyhow::ensure!(direction.length() > 0.0, "--direction must not be zero");
            metarender::cli::trace(&metarender::cli::TraceConfig {
                scene,
                origin,
                direction,
                accel,
            })
        }
        Command::Bench {
            scenes,
            accel,
            json,
            plot,
        } => metarender::cli::bench(&metarender::cli::BenchConfig {
            scenes,
            accels: accel,
            json,
            plot,
        }),
    }
}

fn main() -> ExitCode {
    match run(Args::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            // STYLE §4: 1 when `validate` finds problems in the scene, 2 for every other error.
            if e.downcast_ref::<metarender::cli::Invalid>().is_some() {
                ExitCode::from(1)
            } else {
                ExitCode::from(2)
            }
        }
    }
}
