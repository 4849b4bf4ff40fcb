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
        /// Samples per pixel, at least 1 (overrides the scene's render.spp).
        #[arg(long, value_parser = parse_spp)]
        spp: Option<u32>,
        /// Worker threads, 0 for one per core, at most 4 per core (overrides render.threads).
        #[arg(long)]
        threads: Option<usize>,
        /// Light transport: path, direct or sppm (overrides render.integrator).
        #[arg(long, value_enum)]
        integrator: Option<Integrator>,
        /// Longest path in bounces, 0 to 1000 (overrides render.max_depth).
        #[arg(long, value_parser = parse_max_depth)]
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
}

/// The `--integrator` values.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
enum Integrator {
    /// Unidirectional path tracing with next-event estimation and MIS.
    Path,
    /// Direct lighting with shadow rays; specular chains followed (the paper's figures).
    Direct,
    /// Stochastic progressive photon mapping (caustics through media); --spp = iterations.
    Sppm,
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

/// Parses a whole number in `lo..=hi`, saying the range when it is not one.
fn whole(s: &str, lo: u32, hi: u32, same_as: &str) -> Result<u32, String> {
    s.trim()
        .parse::<u32>()
        .ok()
        .filter(|n| (lo..=hi).contains(n))
        .ok_or_else(|| format!("must be a whole number from {lo} to {hi} (as {same_as})"))
}

/// `--spp`: the range of `render.spp`.
fn parse_spp(s: &str) -> Result<u32, String> {
    whole(s, 1, u32::MAX, "render.spp")
}

/// `--max-depth`: the range of `render.max_depth`.
fn parse_max_depth(s: &str) -> Result<u32, String> {
    whole(s, 0, metarender::limits::MAX_DEPTH, "render.max_depth")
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
                    Integrator::Sppm => IntegratorKind::Sppm,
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
    }
}

/// Prints a command-line error as one line (clap's own take several), or help and version
/// text on stdout; exit status 2 for errors, as for every other error.
fn clap_exit(e: &clap::Error) -> ExitCode {
    use clap::error::ErrorKind;
    let text = e.render().to_string();
    if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) {
        return match metarender::cli::print(text.trim_end()) {
            Err(metarender::cli::StdoutError::Io(_)) => ExitCode::from(2),
            _ => ExitCode::SUCCESS,
        };
    }
    let lines: Vec<&str> = text.lines().map(str::trim).collect();
    let what = lines
        .iter()
        .find_map(|l| l.strip_prefix("error: "))
        .unwrap_or("a subcommand is needed (render, validate or trace)");
    let usage = lines
        .iter()
        .find_map(|l| l.strip_prefix("Usage: "))
        .map_or(" (see --help)".to_string(), |u| {
            format!(" (usage: {u}; see --help)")
        });
    metarender::cli::note(&format!(
        "error: {}{usage}",
        metarender::msg::one_line(what)
    ));
    ExitCode::from(2)
}

fn main() -> ExitCode {
    let args = match Args::try_parse() {
        Ok(args) => args,
        Err(e) => return clap_exit(&e),
    };
    match run(args) {
        Ok(()) => ExitCode::SUCCESS,
        // A reader that went away is not a failure (as in ripgrep).
        Err(e)
            if matches!(
                e.downcast_ref(),
                Some(metarender::cli::StdoutError::BrokenPipe)
            ) =>
        {
            ExitCode::SUCCESS
        }
        Err(e) => {
            metarender::cli::note(&format!(
                "error: {}",
                metarender::msg::one_line(&format!("{e:#}"))
            ));
            // STYLE §4: 1 when `validate` finds problems in the scene, 2 for every other error.
            if e.downcast_ref::<metarender::cli::Invalid>().is_some() {
                ExitCode::from(1)
            } else {
                ExitCode::from(2)
            }
        }
    }
}
