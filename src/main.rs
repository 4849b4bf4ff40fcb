//! The `metarender` command line: a thin layer over the library (ripgrep style).

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{CommandFactory, Parser, Subcommand};
use glam::DVec3;
use metarender::accel::AccelKind;
use metarender::batch::progress::Mode;
use metarender::batch::shard::Shard;
use metarender::scene::IntegratorKind;
use metarender::scene::overrides::Override;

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
        /// The scene file (TOML, pbrt-v4 or glTF 2.0).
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
        /// Light transport: path, direct, sppm or path-scalar (overrides render.integrator).
        #[arg(long, value_enum)]
        integrator: Option<Integrator>,
        /// Longest path in bounces, 0 to 1000 (overrides render.max_depth).
        #[arg(long, value_parser = parse_max_depth)]
        max_depth: Option<u32>,
        #[command(flatten)]
        opts: SceneOpts,
        /// Also print memory per unique triangle (buffers, BVH, peak RSS) and load/build times,
        /// and after a `path` render the wavefront's stage shares and packet occupancy.
        #[arg(long)]
        stats: bool,
        /// Show the image in a running tev viewer (tev's TCP protocol; tev listens on
        /// 127.0.0.1:14158 by default). A viewer that cannot be reached is one warning.
        #[arg(long, value_name = "HOST:PORT", value_parser = parse_display)]
        display: Option<String>,
        /// Also write an Open Image Denoise layer (EXR channels denoised.R/G/B) and OUT.denoised.png; the unbiased image stays as it is.
        #[arg(long)]
        denoise: bool,
        #[command(flatten)]
        passes: PassOpts,
    },
    /// Combine the shares of one frame (render --passes I/N) into its EXR and PNG.
    Merge {
        /// The share files (OUT.exr.share-I-of-N), in any order.
        #[arg(required = true)]
        shares: Vec<PathBuf>,
        /// The EXR file to write (the PNG preview goes beside it).
        #[arg(short, long)]
        output: PathBuf,
    },
    /// Write the TOML scene a pbrt-v4 or glTF 2.0 file translates to, its meshes beside it.
    Convert {
        /// The pbrt-v4 (.pbrt) or glTF 2.0 (.gltf, .glb) file.
        input: PathBuf,
        /// The TOML file to write.
        #[arg(short, long)]
        output: PathBuf,
    },
    /// Check a scene file and everything it refers to, without rendering.
    Validate {
        /// The scene file (TOML, pbrt-v4 or glTF 2.0).
        scene: PathBuf,
        #[command(flatten)]
        opts: SceneOpts,
        /// Also print memory per unique triangle (buffers, BVH, peak RSS) and load/build times.
        #[arg(long)]
        stats: bool,
    },
    /// Trace one ray through the scene as the renderer does and print its path as JSON.
    Trace {
        /// The scene file (TOML, pbrt-v4 or glTF 2.0).
        scene: PathBuf,
        /// Ray origin as X,Y,Z.
        #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true)]
        origin: DVec3,
        /// Ray direction as X,Y,Z (need not be unit length).
        #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true)]
        direction: DVec3,
        /// Give the media the tolerances `render` gives them (from the camera's pixel footprint)
        /// instead of trace's own, tighter ones.
        #[arg(long)]
        as_rendered: bool,
        #[command(flatten)]
        opts: SceneOpts,
    },
    /// Render the jobs of a batch manifest (animations, sweeps), resumably (see docs/batch.md).
    Batch {
        /// The manifest (TOML).
        manifest: PathBuf,
        /// List the expanded jobs of this shard and whether each is finished, render nothing.
        #[arg(long)]
        dry_run: bool,
        /// Render the jobs whose index is I modulo N (default: from SLURM_ARRAY_TASK_*, else all).
        #[arg(long, value_name = "I/N", value_parser = parse_shard)]
        shard: Option<Shard>,
        /// Stop at the first failed job.
        #[arg(long)]
        fail_fast: bool,
        /// Progress on the terminal (bars) or as NDJSON events on stdout (json).
        #[arg(long, value_enum, default_value = "bars")]
        progress: ProgressArg,
        /// Append one JSON line per job to this file.
        #[arg(long, value_name = "FILE")]
        log: Option<PathBuf>,
        /// Worker threads per render, 0 for one per core (overrides render.threads).
        #[arg(long)]
        threads: Option<usize>,
        /// Override a scene value: a dotted key (objects, lights, materials by name) and a TOML value, e.g. render.spp=64, objects.cloak.outer_radius=1.5 (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE", value_parser = parse_set)]
        set: Vec<Override>,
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
    /// Print the shell's completion script, e.g. `metarender completions bash > ~/.local/share/bash-completion/completions/metarender`.
    Completions {
        /// The shell.
        #[arg(value_enum)]
        shell: clap_complete::Shell,
    },
    /// Write the man pages (metarender.1 and one per subcommand) into a directory and list them.
    Man {
        /// The directory, which must exist.
        #[arg(short, long, value_name = "DIR", default_value = ".")]
        output: PathBuf,
    },
}

/// The `--progress` values.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
enum ProgressArg {
    /// An overall and a per-image bar on stderr (hidden when it is not a terminal).
    Bars,
    /// NDJSON events on stdout.
    Json,
}

/// The options of every subcommand that reads one scene.
#[derive(Debug, clap::Args)]
struct SceneOpts {
    /// The ray-tracing back-end (overrides render.accel).
    #[arg(long, value_parser = parse_accel)]
    accel: Option<AccelKind>,
    /// Override a scene value: a dotted key (objects, lights, materials by name) and a TOML value, e.g. render.spp=64, objects.cloak.outer_radius=1.5 (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE", value_parser = parse_set)]
    set: Vec<Override>,
}

/// `render`'s options for long frames: checkpoints, time limits, shares (docs/batch.md).
#[derive(Debug, clap::Args)]
struct PassOpts {
    /// Write the film state to OUT.exr.checkpoint this often (e.g. 10m; 0s after every pass) and on SIGINT/SIGTERM, then exit 75 (overrides render.checkpoint).
    #[arg(long, value_name = "DURATION", value_parser = parse_duration)]
    checkpoint: Option<std::time::Duration>,
    /// Continue from OUT.exr.checkpoint if it exists (same settings and inputs only).
    #[arg(long)]
    resume: bool,
    /// Render share I of N of the samples (0 <= I < N) into OUT.exr.share-I-of-N, for metarender merge.
    #[arg(long, value_name = "I/N", value_parser = parse_shard)]
    passes: Option<Shard>,
    /// Render only the whole passes that fit in this time (e.g. 2h), at least one.
    #[arg(long, value_name = "DURATION", value_parser = parse_duration)]
    time_limit: Option<std::time::Duration>,
    /// Samples per pass [default: as many as take about 2 s].
    #[arg(long, value_name = "N", value_parser = parse_spp)]
    pass_spp: Option<u32>,
}

/// Parses a duration such as 10m, 2h or 0s.
fn parse_duration(s: &str) -> Result<std::time::Duration, String> {
    metarender::scene::settings::parse_duration(s)
}

/// Parses `--set KEY=VALUE`.
fn parse_set(s: &str) -> Result<Override, String> {
    Override::parse(s).map_err(|e| e.message)
}

/// Checks `--display HOST:PORT` (connecting is the render's business).
fn parse_display(s: &str) -> Result<String, String> {
    metarender::render::tev::parse_address(s).map(|_| s.to_string())
}

/// Parses `--shard I/N`.
fn parse_shard(s: &str) -> Result<Shard, String> {
    s.parse()
}

/// The `--integrator` values.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
enum Integrator {
    /// Unidirectional path tracing with next-event estimation and MIS, traced as a wavefront.
    Path,
    /// Direct lighting with shadow rays; specular chains followed (the paper's figures).
    Direct,
    /// Stochastic progressive photon mapping (caustics through media); --spp = iterations.
    Sppm,
    /// `path`'s estimator traced one path at a time (the reference the wavefront is tested against).
    PathScalar,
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
    whole(
        s,
        0,
        metarender::scene::settings::MAX_DEPTH,
        "render.max_depth",
    )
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
            opts,
            stats,
            display,
            denoise,
            passes,
        } => {
            let output = output.unwrap_or_else(|| {
                // The stem with `.exr` appended: `my.shot.toml` gives `my.shot.exr`, where
                // `with_extension` would replace `.shot`.
                let mut name = scene.file_stem().unwrap_or_default().to_owned();
                name.push(".exr");
                PathBuf::from(name)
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
                    Integrator::PathScalar => IntegratorKind::PathScalar,
                }),
                max_depth,
                accel: opts.accel,
                overrides: opts.set,
                stats,
                display,
                denoise,
                checkpoint: passes.checkpoint,
                resume: passes.resume,
                passes: passes.passes,
                time_limit: passes.time_limit,
                pass_spp: passes.pass_spp,
            })
        }
        Command::Merge { shares, output } => {
            metarender::cli::merge(&metarender::cli::MergeConfig { shares, output })
        }
        Command::Convert { input, output } => {
            metarender::cli::convert(&metarender::cli::ConvertConfig { input, output })
        }
        Command::Validate { scene, opts, stats } => {
            metarender::cli::validate(&metarender::cli::ValidateConfig {
                scene,
                accel: opts.accel,
                overrides: opts.set,
                stats,
            })
        }
        Command::Trace {
            scene,
            origin,
            direction,
            as_rendered,
            opts,
        } => {
            anyhow::ensure!(direction.length() > 0.0, "--direction must not be zero");
            metarender::cli::trace(&metarender::cli::TraceConfig {
                scene,
                origin,
                direction,
                accel: opts.accel,
                as_rendered,
                overrides: opts.set,
            })
        }
        Command::Batch {
            manifest,
            dry_run,
            shard,
            fail_fast,
            progress,
            log,
            threads,
            set,
        } => metarender::cli::batch(&metarender::cli::BatchConfig {
            manifest,
            dry_run,
            shard,
            fail_fast,
            progress: match progress {
                ProgressArg::Bars => Mode::Bars,
                ProgressArg::Json => Mode::Json,
            },
            log,
            threads,
            overrides: set,
        }),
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
        Command::Completions { shell } => metarender::cli::completions(Args::command(), shell),
        Command::Man { output } => {
            for page in metarender::cli::man(Args::command(), &output)? {
                metarender::util::stdio::print(&page.display().to_string())?;
            }
            Ok(())
        }
    }
}

/// Prints a command-line error as one line (clap's own take several), or help and version
/// text on stdout; exit status 2 for errors, as for every other error.
fn clap_exit(e: &clap::Error) -> ExitCode {
    use clap::error::ErrorKind;
    let text = e.render().to_string();
    if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) {
        return match metarender::util::stdio::print(text.trim_end()) {
            Err(e @ metarender::util::stdio::StdoutError::Io(_)) => {
                metarender::util::stdio::note(&format!("error: {e}"));
                ExitCode::from(2)
            }
            _ => ExitCode::SUCCESS,
        };
    }
    let lines: Vec<&str> = text.lines().map(str::trim).collect();
    // The message and the lines that continue it (clap lists missing arguments below it).
    let what = lines
        .iter()
        .position(|l| l.starts_with("error: "))
        .map(|first| {
            let rest = lines[first + 1..]
                .iter()
                .take_while(|l| !l.is_empty() && !l.starts_with("Usage: "));
            std::iter::once(&lines[first]["error: ".len()..])
                .chain(rest.copied())
                .collect::<Vec<_>>()
                .join(" ")
        })
        .unwrap_or_else(|| "a subcommand is needed (render, merge, convert, validate, trace, batch, bench, completions or man)".into());
    let usage = lines
        .iter()
        .find_map(|l| l.strip_prefix("Usage: "))
        .map_or(" (see --help)".to_string(), |u| {
            format!(" (usage: {u}; see --help)")
        });
    metarender::util::stdio::note(&format!(
        "error: {}{usage}",
        metarender::util::msg::one_line(&what)
    ));
    ExitCode::from(2)
}

/// Builds rayon's global pool (what loading uses) with at most
/// [`THREADS_PER_CORE`](metarender::budget::THREADS_PER_CORE) threads per core, however many
/// `RAYON_NUM_THREADS` asks for.
fn global_pool() {
    let requested = std::env::var("RAYON_NUM_THREADS")
        .ok()
        .and_then(|v| v.trim().parse::<usize>().ok())
        .unwrap_or(0);
    let (threads, warning) = metarender::budget::threads(requested);
    if let Some(w) = warning {
        metarender::util::stdio::note(&format!("{w} (RAYON_NUM_THREADS)"));
    }
    // Fails only if the pool exists already, and then it is the one to use.
    let _ = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build_global();
}

fn main() -> ExitCode {
    let args = match Args::try_parse() {
        Ok(args) => args,
        // `--version` names the libraries, which takes an Embree device: made only when asked.
        Err(e) if e.kind() == clap::error::ErrorKind::DisplayVersion => {
            let long = Args::command().long_version(metarender::cli::long_version());
            return clap_exit(&long.try_get_matches().err().unwrap_or(e));
        }
        Err(e) => return clap_exit(&e),
    };
    global_pool();
    match run(args) {
        Ok(()) => ExitCode::SUCCESS,
        // A reader that went away is not a failure (as in ripgrep).
        Err(e)
            if matches!(
                e.downcast_ref(),
                Some(metarender::util::stdio::StdoutError::BrokenPipe)
            ) =>
        {
            ExitCode::SUCCESS
        }
        Err(e) => {
            metarender::util::stdio::note(&format!(
                "error: {}",
                metarender::util::msg::one_line(&format!("{e:#}"))
            ));
            // STYLE §4: 1 when `validate` finds problems in the scene or batch jobs failed
            // (each told on its own line), 75 when a signal stopped a render that wrote its
            // checkpoint (docs/batch.md), 2 for every other error.
            if e.downcast_ref::<metarender::cli::Checkpointed>().is_some() {
                ExitCode::from(metarender::cli::EXIT_CHECKPOINTED)
            } else if e.downcast_ref::<metarender::cli::Invalid>().is_some()
                || e.downcast_ref::<metarender::cli::JobsFailed>().is_some()
            {
                ExitCode::from(1)
            } else {
                ExitCode::from(2)
            }
        }
    }
}
