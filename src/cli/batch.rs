//! `metarender batch MANIFEST.toml`: render the jobs of a manifest (see `docs/batch.md`).
//!
//! Jobs run one after the other in one process, keeping meshes and the built back-end
//! ([`crate::batch::reuse`]); finished outputs are skipped ([`crate::batch::resume`]); a failed
//! job is logged and the others go on (unless `fail_fast`). Outputs are committed as pairs
//! ([`crate::util::output`]): SIGINT and SIGTERM leave nothing half-written, and temporary files of
//! a killed run are swept from every output directory before the first job.

use std::path::{Path, PathBuf};
use std::time::{Instant, SystemTime};

use anyhow::{Context, Result};

use crate::batch::expand::{Expansion, Job, expand};
use crate::batch::log::{Log, Lost, Record, Status, rfc3339};
use crate::batch::manifest::Manifest;
use crate::batch::progress::{Mode, Progress};
use crate::batch::reuse::{Rebuilt, Reuse};
use crate::batch::scenes::SceneFiles;
use crate::batch::shard::Shard;
use crate::budget;
use crate::scene::overrides::{Override, resolve, resolve_text};
use crate::util::hash::FileDigests;
use crate::util::output::OutputPair;

/// A checked `batch` command line.
#[derive(Debug, Clone)]
pub struct BatchConfig {
    /// The manifest.
    pub manifest: PathBuf,
    /// List the expanded jobs (of this shard) instead of rendering them.
    pub dry_run: bool,
    /// The share of the jobs to render [default: from Slurm's array variables, else all].
    pub shard: Option<Shard>,
    /// Stop at the first failed job.
    pub fail_fast: bool,
    /// Progress bars or NDJSON events.
    pub progress: Mode,
    /// The JSON-lines log to append to.
    pub log: Option<PathBuf>,
    /// Worker threads per render (0: one per core).
    pub threads: Option<usize>,
    /// `--set` overrides for every job (before the manifest's own).
    pub overrides: Vec<Override>,
}

/// Some jobs failed (each is in the log and on stderr): exit status 1.
#[derive(Debug, thiserror::Error)]
#[error("{failed} of {jobs} jobs failed")]
pub struct JobsFailed {
    /// How many failed.
    pub failed: usize,
    /// How many were run.
    pub jobs: usize,
}

/// Runs the batch.
///
/// # Errors
/// A manifest problem (located), an unreadable Slurm shard, an unwritable log or stdout, or
/// [`JobsFailed`] when any job failed.
pub fn batch(cfg: &BatchConfig) -> Result<()> {
    crate::util::output::install_signal_cleanup().map_err(anyhow::Error::msg)?;
    let (manifest, text) = Manifest::read(&cfg.manifest)?;
    let all = expand(&cfg.manifest, &text, &manifest, &cfg.overrides)?;
    let shard = match cfg.shard {
        Some(s) => s,
        None => Shard::from_slurm(|k| std::env::var(k).ok())
            .map_err(anyhow::Error::msg)?
            .unwrap_or(Shard::ALL),
    };
    if cfg.dry_run {
        return dry_run(&all, shard);
    }
    if let Some(log) = &cfg.log {
        // The log is appended to: never onto the manifest, a scene, or an output. Each scene
        // once (a million frames usually share one); the outputs are made one at a time.
        let files = std::iter::once(cfg.manifest.clone())
            .chain(all.scenes().into_iter().map(PathBuf::from))
            .chain(all.outputs())
            .chain(all.outputs().map(|o| o.with_extension("png")));
        crate::util::output::plan_file(log, "--log", files).map_err(anyhow::Error::msg)?;
    }
    let mut log = Log::open(cfg.log.as_deref())
        .with_context(|| format!("{}: cannot open the log", display(cfg.log.as_ref())))?;
    let in_shard = all.shard(shard).count();
    let progress = Progress::new(cfg.progress, in_shard);
    // Before the first job, each output directory once: create it and sweep the temporary
    // files a killed run left in it (an error is the job's, when it comes).
    let mut dirs = std::collections::HashSet::new();
    for job in all.shard(shard) {
        let dir = directory(&job.output);
        if !dirs.contains(&dir) {
            let _ = std::fs::create_dir_all(&dir);
            crate::util::output::sweep_stale(&dir);
            dirs.insert(dir);
        }
    }
    let mut reuse = Reuse::default();
    // Each input file is hashed once in the run, however many jobs read it.
    let mut digests = FileDigests::default();
    // Rendered, skipped, failed.
    let mut counts = [0usize; 3];
    for job in all.shard(shard) {
        let job = &job;
        progress.start(job)?;
        let (start, clock) = (SystemTime::now(), Instant::now());
        let outcome =
            plan(job).and_then(|pair| run(cfg, job, &pair, (&mut reuse, &mut digests), &progress));
        let (status, settings, rate, lost, error) = match outcome {
            Ok(Outcome::Skipped(h)) => (Status::Skipped, Some(h), None, None, None),
            Ok(Outcome::Rendered(h, rate, lost)) => {
                (Status::Rendered, Some(h), Some(rate), lost, None)
            }
            Err(e) => (Status::Failed, None, None, None, Some(e)),
        };
        if let Some(e) = &error {
            progress.note(&format!(
                "error: job {:?} frame {}: {e}",
                job.name, job.frame
            ));
        }
        log.write(&Record {
            job: job.name.clone(),
            index: job.index,
            frame: job.frame,
            output: job.output.display().to_string(),
            settings,
            status,
            start: rfc3339(start),
            end: rfc3339(SystemTime::now()),
            seconds: clock.elapsed().as_secs_f64(),
            samples_per_second: rate,
            lost: lost.clone(),
            error,
        })
        .with_context(|| format!("{}: cannot write the log", display(cfg.log.as_ref())))?;
        progress.end(job, status, lost.as_ref())?;
        counts[match status {
            Status::Rendered => 0,
            Status::Skipped => 1,
            Status::Failed => 2,
        }] += 1;
        if status == Status::Failed && cfg.fail_fast {
            break;
        }
    }
    progress.finish(counts)?;
    let [rendered, skipped, failed] = counts;
    progress.note(&format!(
        "batch: {} of {} jobs (shard {shard}): {rendered} rendered, {skipped} skipped \
         (already finished), {failed} failed",
        in_shard,
        all.count()
    ));
    if failed > 0 {
        return Err(JobsFailed {
            failed,
            jobs: rendered + skipped + failed,
        }
        .into());
    }
    Ok(())
}

/// How a job went.
enum Outcome {
    /// Already finished (its settings hash).
    Skipped(String),
    /// Rendered (its settings hash, samples per second, the paths it lost if any).
    Rendered(String, f64, Option<Lost>),
}

/// The directory `output` goes in (`.` for a bare name).
fn directory(output: &Path) -> PathBuf {
    match output.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_owned(),
        _ => PathBuf::from("."),
    }
}

/// Creates the job's output directory and plans its pair (the directory was swept before the
/// first job).
fn plan(job: &Job) -> Result<OutputPair, String> {
    let dir = directory(&job.output);
    std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    OutputPair::unswept(&job.output).map_err(|e| e.to_string())
}

/// Renders one job unless its output is finished; errors are one line.
fn run(
    cfg: &BatchConfig,
    job: &Job,
    pair: &OutputPair,
    (reuse, digests): (&mut Reuse, &mut FileDigests),
    progress: &Progress,
) -> Result<Outcome, String> {
    let line = |e: &dyn std::fmt::Display| crate::util::msg::one_line(&e.to_string());
    let hash = resolve(&job.scene, &job.overrides)
        .map_err(|e| line(&e))?
        .hash();
    if crate::batch::resume::check(pair.exr(), &hash, &job.scene, digests).is_ok() {
        return Ok(Outcome::Skipped(hash));
    }
    pair.check_inputs([job.scene.as_path()])
        .map_err(|e| line(&e))?;
    let mut threads = 0;
    let (world, source, rebuilt) = reuse
        .world(&job.scene, &job.overrides, |desc| {
            threads = budget::threads(cfg.threads.unwrap_or(desc.settings.threads)).0;
            budget::check_memory(desc, &job.scene, threads).map(drop)
        })
        .map_err(|e| line(&e))?;
    pair.check_inputs(world.scene.inputs.iter().map(PathBuf::as_path))
        .map_err(|e| line(&e))?;
    debug_assert_eq!(source.hash(), hash);
    let (film, stats) = crate::integrator::render_observed(world, threads, &|done, total| {
        progress.tiles(job.index, done, total);
    })
    .map_err(|e| line(&format!("{}: rendering failed: {e}", job.scene.display())))?;
    super::render::commit(pair, &film, world, (&job.scene, &hash), digests)
        .map_err(|e| line(&e))?;
    // A job that lost paths below the failing fraction says so, as `render`'s summary does.
    if let Some(summary) = stats.lost_summary() {
        progress.note(&format!(
            "batch: job {:?} frame {}: {summary}",
            job.name, job.frame
        ));
    }
    if rebuilt != Rebuilt::Nothing {
        progress.note(&format!(
            "batch: {} built ({rebuilt:?} rebuilt) in {:.3} s",
            job.scene.display(),
            world.accel.build_stats().time.as_secs_f64()
        ));
    }
    let lost = stats.first_loss().map(|first| Lost {
        camera_paths: stats.lost.paths,
        photon_paths: stats.lost_photons.paths,
        first: first.to_owned(),
    });
    Ok(Outcome::Rendered(
        hash,
        stats.samples as f64 / stats.time.as_secs_f64().max(1e-9),
        lost,
    ))
}

/// Lists the jobs of `shard`, one per line, tab-separated: index, job, frame, output, whether
/// it is finished (`done`, `todo`), then each override as `KEY=VALUE`; then a summary on
/// stderr with how many scene files were parsed.
///
/// Each scene file is read and parsed once ([`SceneFiles`]) and each job's overrides are
/// checked against it. Only a job whose output exists resolves its scene in full for the
/// settings hash: checking that pair reads it whole anyway.
fn dry_run(all: &Expansion, shard: Shard) -> Result<()> {
    let files = SceneFiles::read(all.scenes());
    let scenes = files.parse();
    let mut digests = FileDigests::default();
    let mut listed = 0;
    for job in all.shard(shard) {
        let pair_done = scenes.check(&job.scene, &job.overrides).and_then(|text| {
            if !job.output.exists() {
                return Ok(false);
            }
            let hash = resolve_text(&job.scene, text.to_owned(), &job.overrides)?.hash();
            Ok(crate::batch::resume::check(&job.output, &hash, &job.scene, &mut digests).is_ok())
        });
        let state = match pair_done {
            Ok(true) => "done".to_string(),
            Ok(false) => "todo".to_string(),
            Err(e) => format!("error: {}", crate::util::msg::one_line(&e.to_string())),
        };
        let sets: Vec<String> = job
            .overrides
            .iter()
            .map(|o| format!("{}={}", o.key(), o.value))
            .collect();
        crate::util::stdio::print(&format!(
            "{}\t{}\t{}\t{}\t{state}\t{}",
            job.index,
            job.name,
            job.frame,
            job.output.display(),
            sets.join("\t")
        ))?;
        listed += 1;
    }
    crate::util::stdio::note(&format!(
        "batch: {listed} of {} jobs in shard {shard} (scene files parsed: {})",
        all.count(),
        scenes.parsed()
    ));
    Ok(())
}

/// A log path for messages.
fn display(p: Option<&PathBuf>) -> String {
    p.map_or_else(String::new, |p| p.display().to_string())
}
