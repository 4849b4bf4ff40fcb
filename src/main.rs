//! The `metarender` command line: a thin layer over the library (ripgrep style).

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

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
    },
}

fn run(args: Args) -> anyhow::Result<()> {
    match args.command {
        Command::Render {
            scene,
            output,
            spp,
            threads,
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
            })
        }
    }
}

fn main() -> ExitCode {
    match run(Args::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}
