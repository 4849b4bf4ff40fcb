//! `metarender bench [SCENES…] [--accel …] [--json FILE] [--plot FILE]`: the back-ends side by
//! side on the same scenes and the same rays, in one process.
//!
//! For each scene ([`suite`]) and back-end, interleaved over [`REPETITIONS`] (every back-end
//! once per repetition, in turn, so that a change in the machine's load hits all alike):
//! build time; resident memory the first build added; closest-hit and occlusion throughput of
//! primary rays and of cosine-diffuse rays from the primary hits (tracing time only,
//! [`THREADS`] threads); the raw engines on the same rays ([`RawEngine`](crate::accel::RawEngine)); and
//! `path` samples/s. Prints medians with min and max and the Embree/obvhs ratios; `--json`
//! writes every number, `--plot` the scaling plot ([`plot`]).

mod measure;
mod plot;
mod suite;

use std::path::PathBuf;

use anyhow::{Context, Result};

use crate::accel::AccelKind;
use measure::{REPETITIONS, Runs, SceneRuns, THREADS};
use suite::{Case, default_suite};

/// A checked `bench` command line.
#[derive(Debug, Clone)]
pub struct BenchConfig {
    /// Scene files; empty for the default suite.
    pub scenes: Vec<PathBuf>,
    /// Back-ends to measure; empty for all.
    pub accels: Vec<AccelKind>,
    /// Where to write the raw numbers as JSON.
    pub json: Option<PathBuf>,
    /// Where to draw the scaling plot (PNG).
    pub plot: Option<PathBuf>,
}

/// The median of `xs` (0 for none).
pub fn median(xs: &[f64]) -> f64 {
    let mut v = xs.to_vec();
    v.sort_by(f64::total_cmp);
    match v.len() {
        0 => 0.0,
        n if n % 2 == 1 => v[n / 2],
        n => (v[n / 2 - 1] + v[n / 2]) / 2.0,
    }
}

/// `median [min–max]` of `xs`, scaled by `k`.
fn spread(xs: &[f64], k: f64) -> String {
    let (lo, hi) = xs
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &x| {
            (l.min(x), h.max(x))
        });
    format!("{:8.2} [{:.2}–{:.2}]", k * median(xs), k * lo, k * hi)
}

/// Prints one scene's table on stdout.
fn report(s: &SceneRuns) {
    println!(
        "\n{}: {} triangles, {} primary and {} diffuse rays, path {}x{} at {} spp",
        s.name, s.triangles, s.rays[0], s.rays[1], s.render[0], s.render[1], s.render[2]
    );
    let header: Vec<String> = s
        .backends
        .iter()
        .map(|r| format!("{:>28}", r.backend))
        .collect();
    println!(
        "{:<30}{}  {}/{}",
        "",
        header.join(""),
        AccelKind::Embree,
        AccelKind::Obvhs
    );
    type Metric = (&'static str, f64, fn(&Runs) -> Vec<f64>);
    let metrics: [Metric; 12] = [
        ("build (ms)", 1e3, |r| r.build_s.clone()),
        ("primary closest (Mrays/s)", 1.0, |r| {
            r.primary_closest.clone()
        }),
        ("primary occluded (Mrays/s)", 1.0, |r| {
            r.primary_occluded.clone()
        }),
        ("diffuse closest (Mrays/s)", 1.0, |r| {
            r.diffuse_closest.clone()
        }),
        ("diffuse occluded (Mrays/s)", 1.0, |r| {
            r.diffuse_occluded.clone()
        }),
        ("raw primary closest (Mrays/s)", 1.0, |r| {
            r.raw_primary_closest.clone()
        }),
        ("raw diffuse closest (Mrays/s)", 1.0, |r| {
            r.raw_diffuse_closest.clone()
        }),
        ("primary packets of 16 (Mrays/s)", 1.0, |r| {
            r.primary_packets.clone()
        }),
        ("raw primary packets (Mrays/s)", 1.0, |r| {
            r.raw_primary_packets.clone()
        }),
        ("diffuse packets of 16 (Mrays/s)", 1.0, |r| {
            r.diffuse_packets.clone()
        }),
        ("path (Msamples/s)", 1.0, |r| r.path_msamples.clone()),
        ("build memory (MB, RSS)", 1e-6, |r| {
            vec![r.build_rss_bytes as f64]
        }),
    ];
    let of = |kind: AccelKind| s.backends.iter().find(|r| r.backend == kind.as_str());
    for (name, k, get) in metrics {
        let cells: Vec<String> = s
            .backends
            .iter()
            .map(|r| format!("{:>28}", spread(&get(r), k)))
            .collect();
        let ratio = match (of(AccelKind::Embree), of(AccelKind::Obvhs)) {
            (Some(e), Some(o)) => format!("{:10.2}", median(&get(e)) / median(&get(o))),
            _ => String::new(),
        };
        println!("{name:<30}{}  {ratio}", cells.join(""));
    }
    // How much of its raw engine each back-end's query path keeps.
    for r in &s.backends {
        println!(
            "{}: closest hits keep {:.0} % (primary) and {:.0} % (diffuse) of the raw engine, \
             packets of 16 {:.0} % of its packets; diffuse rays in incoherent packets of 16 \
             {:.2}× its single rays; {} and {} rays hit",
            r.backend,
            100.0 * median(&r.primary_closest) / median(&r.raw_primary_closest),
            100.0 * median(&r.diffuse_closest) / median(&r.raw_diffuse_closest),
            100.0 * median(&r.primary_packets) / median(&r.raw_primary_packets),
            median(&r.diffuse_packets) / median(&r.diffuse_closest),
            r.hits[0],
            r.hits[1],
        );
    }
}

/// Runs the benchmark and prints its tables.
///
/// # Errors
/// A scene that does not load, a back-end that does not build, a failing query or render, or
/// an output file that cannot be written.
pub fn bench(cfg: &BenchConfig) -> Result<()> {
    let cases: Vec<Case> = if cfg.scenes.is_empty() {
        default_suite()
    } else {
        cfg.scenes.iter().cloned().map(Case::File).collect()
    };
    // The reports are checked before the minutes of measuring, not after.
    for (target, flag) in [(&cfg.json, "--json"), (&cfg.plot, "--plot")] {
        if let Some(target) = target {
            crate::util::output::plan_file(target, flag, cases.iter().filter_map(Case::path))
                .map_err(anyhow::Error::msg)?;
        }
    }
    let kinds = if cfg.accels.is_empty() {
        AccelKind::ALL.to_vec()
    } else {
        cfg.accels.clone()
    };
    println!(
        "bench: {} threads, {REPETITIONS} repetitions, back-ends interleaved: {}",
        THREADS,
        kinds
            .iter()
            .map(|k| k.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    );
    let mut results = Vec::new();
    for case in &cases {
        let name = case.name();
        let Some(mut scene) = case.load().with_context(|| format!("bench: {name}"))? else {
            continue;
        };
        scene.prepare_for_rendering();
        // As `World::build` does for `render`, so that the product measured here is the one
        // users run (the raw engines read the same, moved, geometry).
        scene.geometry.bake_single_placements();
        let runs =
            measure::measure(&name, scene, &kinds).with_context(|| format!("bench: {name}"))?;
        report(&runs);
        results.push(runs);
    }
    if let Some(path) = &cfg.json {
        let json = serde_json::json!({
            "threads": THREADS,
            "repetitions": REPETITIONS,
            "unix_time": std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0, |d| d.as_secs()),
            "scenes": results,
        });
        std::fs::write(path, serde_json::to_string_pretty(&json)?)
            .with_context(|| path.display().to_string())?;
    }
    if let Some(path) = &cfg.plot {
        plot::scaling_plot(path, &results)?;
    }
    Ok(())
}
