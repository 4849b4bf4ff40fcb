//! `metarender merge SHARES... -o OUT.exr`: one frame from the shares that `render --passes
//! I/N` wrote on several nodes.

use std::ops::Range;
use std::path::{Path, PathBuf};

use anyhow::Result;

use crate::integrator::accumulation::FilmState;
use crate::integrator::checkpoint::{self, Origin};
use crate::util::output::OutputPair;
use crate::util::stdio::note;

/// A checked `merge` command line.
#[derive(Debug, Clone)]
pub struct MergeConfig {
    /// The share files (`OUT.exr.share-I-of-N`), in any order.
    pub shares: Vec<PathBuf>,
    /// The EXR to write; the PNG goes beside it.
    pub output: PathBuf,
}

/// Reads the shares, checks that they are of one frame (same settings and inputs) and that
/// their sample ranges cover all of `0..spp` with no overlap and no gap, adds their sums in
/// sample order and commits the EXR and PNG.
///
/// The shares are read twice, so that at most two states are in memory whatever their number
/// (a 3840×2160 share holds 200 MB): once to check each and learn its samples, then in sample
/// order to add it to the sum. A share that changed between the two reads is refused.
///
/// The merged image equals the one-node render up to float rounding: a pixel's sum is the sum
/// of the shares' sums, not the running sum of its samples in order, so its last bits may
/// differ (the radiance sums are in f64, so the f32 image almost never does; the AOV sums are
/// f32). The EXR records the same stamp as the one-node render's.
///
/// # Errors
/// A share that cannot be read, shares of different frames, overlapping or missing samples,
/// or a write error, naming the file.
pub fn merge(cfg: &MergeConfig) -> Result<()> {
    crate::util::output::install_signal_cleanup().map_err(anyhow::Error::msg)?;
    let pair = OutputPair::new(&cfg.output)?;
    pair.check_inputs(cfg.shares.iter().map(PathBuf::as_path))?;
    anyhow::ensure!(!cfg.shares.is_empty(), "merge needs at least one share");
    // First read: each share on its own, kept as its samples only.
    let mut shares: Vec<(Range<u32>, &Path)> = Vec::new();
    let mut first: Option<(&Path, Origin)> = None;
    for p in &cfg.shares {
        let (origin, state) = read_share(p)?;
        if let Some((first, o)) = &first {
            if let Some(why) = origin.differs(o) {
                anyhow::bail!(
                    "{}: not a share of the frame of {}: {why}",
                    p.display(),
                    first.display()
                );
            }
        } else {
            first = Some((p, origin));
        }
        shares.push((state.range.clone(), p));
    }
    shares.sort_by_key(|(r, _)| (r.start, r.end));
    let (_, origin) = first.expect("one share at least");
    let (range, p) = &shares[0];
    if range.start != 0 {
        anyhow::bail!(
            "{}: samples 0..{} are missing (no share starts at 0)",
            p.display(),
            range.start
        );
    }
    // Second read, in sample order; every share, the first too, must be as first read.
    let reread = |range: &Range<u32>, p: &Path| -> Result<FilmState> {
        let (o, s) = read_share(p)?;
        anyhow::ensure!(
            s.range == *range && o.differs(&origin).is_none(),
            "{}: changed while it was being merged",
            p.display()
        );
        Ok(s)
    };
    let mut all = reread(range, p)?;
    for (range, p) in &shares[1..] {
        all.append(&reread(range, p)?)
            .map_err(|e| anyhow::anyhow!("{}: {e}", p.display()))?;
    }
    let n = shares.len();
    if all.range.end != all.spp {
        anyhow::bail!(
            "samples {}..{} are missing (the shares end at {})",
            all.range.end,
            all.spp,
            all.range.end
        );
    }
    let film = all.film(origin.photons);
    let hash = origin.stamp.settings.clone();
    super::render::commit_stamped(
        &pair,
        &film,
        (origin.tonemap, origin.exposure),
        &hash,
        |png| crate::batch::resume::Stamp {
            png: crate::util::hash::sha256(png),
            ..origin.stamp.clone()
        },
    )?;
    note(&format!(
        "merged {n} shares ({}x{} at {} spp) into {} and {}",
        all.width,
        all.height,
        all.spp,
        pair.exr().display(),
        pair.png().display()
    ));
    Ok(())
}

/// Reads the finished share `p`.
///
/// # Errors
/// As [`checkpoint::read`], and a share with samples left to render.
fn read_share(p: &Path) -> Result<(Origin, FilmState)> {
    let (origin, state) = checkpoint::read(p)?;
    if !state.is_complete() {
        anyhow::bail!(
            "{}: an unfinished share ({} of its {} samples per pixel; a checkpoint?): \
             finish it with render --resume",
            p.display(),
            state.samples(),
            state.range.len()
        );
    }
    Ok((origin, state))
}
